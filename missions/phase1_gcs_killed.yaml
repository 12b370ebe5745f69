# Thesis §5.1, Code 5.8: the GCS process dies while the ACW monitors. After the beacon
# time-out (5 s) the companion declares the disconnection, empties its queue and flies to a
# pad. Beyond the thesis: the GCS is restarted on the same database, the agent rejoins and
# the monitoring, still pending there, is given back to it.
name: phase1_gcs_killed
description: GCS killed during a monitoring (Code 5.8), then restarted on the same database.
vehicles: [uav_1]
policy: thesis
speedup: 10
time_limit: 700

timeline:
  - wait_until: {agent: uav_1, connected: true}
    timeout: 120
  - add_task: {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 4}
  - wait_until: {agent: uav_1, executing: task_3}
    timeout: 30
  - expect: {agent: uav_1, branch: Monitor}
    within: 60
  - after: 5
    name: the GCS process is killed (Code 5.8)
    kill_gcs: true
  - name: beacon time-out, queue emptied, recharge
    expect: {agent: uav_1, branch: Recharge}
    within: 20
  - expect: {vehicle: uav_1, landed_on: pad}
    within: 120
  - restart_gcs: true
  - expect: {agent: uav_1, connected: true}
    within: 30
  - expect: {queue: {uav_1: [task_3]}}
    within: 20
  - expect: {agent: uav_1, branch: Monitor}
    within: 60
  - mission_over: true
  - wait_until: {process: all, exited: 0}
    timeout: 240
