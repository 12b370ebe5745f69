# Thesis §5.1, Fig. 5.6: with a single inspection requested, the ACW executes it and,
# having nothing left to do, goes back to a charging pad to recharge while it waits.
name: phase1_idle_recharge
description: One inspection, then the idle ACW recharges on a pad (Fig. 5.6).
vehicles: [uav_1]
policy: thesis
speedup: 10
time_limit: 600

timeline:
  - wait_until: {agent: uav_1, connected: true}
    timeout: 120
  - add_task: {id: task_1, type: inspect, waypoints: [[0, 0, 2], [10, 10, 2], [0, 10, 4], [10, 0, 2]]}
  - expect: {queue: {uav_1: [task_1]}}
    within: 15
  - wait_until: {agent: uav_1, executing: task_1}
    timeout: 30
  - expect: {agent: uav_1, branch: Inspect}
    within: 20
  - wait_until: {task: task_1, state: succeeded}
    timeout: 400
  - expect: {queue: {uav_1: []}}
    within: 15
  - name: idle leads to the charging pad (Fig. 5.6)
    expect: {agent: uav_1, branch: Recharge}
    within: 30
  - expect: {vehicle: uav_1, landed_on: pad}
    within: 120
  - mission_over: true
  - wait_until: {process: all, exited: 0}
    timeout: 240
  - expect: {vehicle: uav_1, landed_on: station}
