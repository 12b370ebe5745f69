# Thesis §5.1, Codes 5.1-5.3 and Figs. 5.1-5.5: one ACW (the Physical uav_1) executes a
# delivery, an inspection and a monitoring in that order, without interruption.
# The three tasks are requested before the companion connects (Code 5.1: "No Agents
# connected yet. 3 pending tasks").
name: phase1_nominal
description: >
  Phase I nominal plan: task_1 Deliver, task_2 Inspect, task_3 Monitor requested before
  uav_1 connects; they are allocated in that order and executed one after the other.
vehicles: [uav_1]
policy: thesis
speedup: 10
time_limit: 900
agents_start_at: 10          # the thesis's companions waited ten seconds (§5.2)
auto_permit_after: 2         # the operator grants the hand-over two seconds after asking

timeline:
  - at: 0
    name: request the three tasks (Code 5.1)
    add_task:
      - {id: task_1, type: deliver, tool: hammer, human: human_target_1}
      - {id: task_2, type: inspect, waypoints: [[0, 0, 2], [10, 10, 2], [0, 10, 4], [10, 0, 2]]}
      - {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 4}
  - expect:
      - {task: task_1, state: pending}
      - {task: task_2, state: pending}
      - {task: task_3, state: pending}
    within: 5
  - wait_until: {agent: uav_1, connected: true}
    timeout: 120
  - name: first allocation (Code 5.1)
    expect: {queue: {uav_1: [task_1, task_2, task_3]}}
    within: 15
  - wait_until: {agent: uav_1, executing: task_1}
    timeout: 30
  - expect: {agent: uav_1, branch: DeliverTool}
    within: 15
  - wait_until: {task: task_1, state: succeeded}
    timeout: 300
  - name: replan after the delivery (Code 5.2)
    expect: {queue: {uav_1: [task_2, task_3]}}
    within: 15
  - wait_until: {task: task_2, state: succeeded}
    timeout: 400
  - name: replan after the inspection (Code 5.2)
    expect: {queue: {uav_1: [task_3]}}
    within: 15
  - expect: {agent: uav_1, branch: Monitor}
    within: 30
  - name: monitoring holds its slot near the worker (Fig. 5.5)
    expect: {vehicle: uav_1, near: human_target_1, tolerance: 4}
    within: 60
  - after: 20
    expect: {task: task_3, state: running}
  - name: end of the mission
    mission_over: true
  - wait_until: {process: all, exited: 0}
    timeout: 240
  - expect: {vehicle: uav_1, landed_on: station}
