# Thesis §5.1, Code 5.5: an inspection sent with the id of the unfinished delivery task_4
# replaces it ("Duplicated ID. An unfinished task is going to be deleted"); the tree halts
# PickTool, inspects, and returns to the monitoring requested first.
name: phase1_reused_id
description: A task id reused with another type replaces the unfinished task (Code 5.5).
vehicles: [uav_1]
policy: thesis
speedup: 10
time_limit: 800
# no auto_permit_after: the delivery must still be unfinished when it is replaced

timeline:
  - wait_until: {agent: uav_1, connected: true}
    timeout: 120
  - add_task: {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 4}
  - wait_until: {agent: uav_1, executing: task_3}
    timeout: 30
  - add_task: {id: task_4, type: deliver, tool: hammer, human: human_target_1}
  - wait_until: {agent: uav_1, executing: task_4}
    timeout: 30
  - expect: {agent: uav_1, branch: DeliverTool}
    within: 15
  - name: same id, another type (Code 5.5)
    add_task: {id: task_4, type: inspect, waypoints: [[0, 0, 2], [10, 10, 2], [0, 10, 4], [10, 0, 2]]}
  - expect: {queue: {uav_1: [task_4, task_3]}}
    within: 10
  - expect: {agent: uav_1, branch: Inspect}
    within: 30
  - wait_until: {task: task_4, state: succeeded}
    timeout: 400
  - expect: {queue: {uav_1: [task_3]}}
    within: 15
  - expect: {agent: uav_1, branch: Monitor}
    within: 60
  - mission_over: true
  - wait_until: {process: all, exited: 0}
    timeout: 240
