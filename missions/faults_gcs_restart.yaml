# The GCS is killed with -9 in the middle of a tool delivery (the tool picked, not yet
# handed over) and restarted on the same SQLite database two seconds later: every task it
# had acknowledged is still there (invariant no_task_lost), the agents carry on or rejoin,
# and the mission completes.
name: faults_gcs_restart
description: GCS kill -9 and restart on the same database in the middle of a delivery.
policy: default
speedup: 10
time_limit: 1200
auto_permit_after: 2

timeline:
  - at: 0
    add_task:
      - {id: task_1, type: deliver, tool: hammer, human: human_target_2}
      - {id: task_2, type: inspect, waypoints: [[0, 0, 2], [10, 10, 2], [0, 10, 4], [10, 0, 2], [5, 5, 2], [-5, 0, 2]]}
      - {id: task_3, type: monitor, human: human_target_1, distance: 2, number: 2}
  - wait_until: {agent: uav_1, executing: task_1}
    timeout: 120
  - name: the tool is picked, the delivery is under way
    wait_until: {agent: uav_1, log: "PICK TOOL FINISHED"}
    timeout: 120
  - name: kill -9 the GCS mid-delivery
    kill_gcs: true
  - after: 2
    restart_gcs: true
  - name: every acknowledged task survived the crash
    expect:
      - {task: task_1, state: known}
      - {task: task_2, state: known}
      - {task: task_3, state: known}
    within: 10
  - expect:
      all:
        - {agent: uav_1, connected: true}
        - {agent: uav_2, connected: true}
        - {agent: uav_3, connected: true}
        - {agent: uav_4, connected: true}
        - {agent: uav_5, connected: true}
    within: 30
  - wait_until: {task: task_1, state: succeeded}
    timeout: 300
  - wait_until: {task: task_2, state: succeeded}
    timeout: 400
  - expect: {task: task_3, state: running}
    within: 60
  - mission_over: true
  - wait_until: {process: all, exited: 0}
    timeout: 300
