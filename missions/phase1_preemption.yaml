# Thesis §5.1, Code 5.4 and Fig. 5.7: a delivery (higher priority) arriving while the ACW
# monitors a worker moves the monitoring down the queue; the tree halts MonitorHumanTarget
# and runs the DeliverTool subtree. The halted monitoring is reported as failed "but seems
# to be planned", which must not trigger another replan (Code 4.5).
name: phase1_preemption
description: A delivery preempts a running monitoring (Code 5.4).
vehicles: [uav_1]
policy: thesis
speedup: 10
time_limit: 700
auto_permit_after: 2

timeline:
  - wait_until: {agent: uav_1, connected: true}
    timeout: 120
  - add_task: {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 4}
  - wait_until: {agent: uav_1, executing: task_3}
    timeout: 30
  - expect: {agent: uav_1, branch: Monitor}
    within: 60
  - after: 10
    name: a delivery arrives (Code 5.4)
    add_task: {id: task_4, type: deliver, tool: hammer, human: human_target_1}
  - expect: {queue: {uav_1: [task_4, task_3]}}
    within: 10
  - expect: {agent: uav_1, executing: task_4}
    within: 15
  - expect: {agent: uav_1, branch: DeliverTool}
    within: 15
  - wait_until: {task: task_4, state: succeeded}
    timeout: 300
  - expect: {queue: {uav_1: [task_3]}}
    within: 15
  - name: back to the monitoring
    expect: {agent: uav_1, branch: Monitor}
    within: 60
  - mission_over: true
  - wait_until: {process: all, exited: 0}
    timeout: 240
