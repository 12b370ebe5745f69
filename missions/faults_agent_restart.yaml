# A companion is killed with -9 in the middle of its inspection (its drone keeps hovering
# under PX4's offboard-loss failover) and started again: the GCS times the agent out and
# replans its waypoints to the other inspector (Code 5.21); the restarted companion takes
# its drone over in the air, rejoins as a new agent (Code 5.22) and the mission completes.
# Two vehicles and six waypoints, so that both inspect (2 agents for 4-6 waypoints).
name: faults_agent_restart
description: Companion kill -9 mid-inspection, then restarted.
vehicles: [uav_1, uav_2]
policy: default
speedup: 10
time_limit: 1200

timeline:
  - at: 0
    add_task: {id: task_1, type: inspect, waypoints: [[-20, 0, 3], [-20, 30, 3], [20, 30, 3], [20, 0, 3], [0, -10, 3], [0, 35, 3]]}
  - wait_until: {task: task_1, assigned: 2}
    timeout: 120
  - wait_until: {agent: uav_2, executing: task_1}
    timeout: 60
  - after: 5
    name: kill -9 uav_2's companion mid-inspection
    kill_agent: uav_2
  - expect: {agent: uav_2, connected: false}
    within: 15
  - name: its waypoints are replanned to uav_1
    expect: {queue: {uav_1: [task_1]}}
    within: 15
  - after: 10
    restart_agent: uav_2
  - expect: {agent: uav_2, connected: true}
    within: 60
  - wait_until: {task: task_1, state: succeeded}
    timeout: 600
  - mission_over: true
  - wait_until: {process: all, exited: 0}
    timeout: 300
  - expect:
      - {vehicle: uav_1, landed_on: station}
      - {vehicle: uav_2, landed_on: station}
