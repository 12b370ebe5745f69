# The scene and timeline of thesis §5.2 (missions/phase2.yaml) under the planner's default
# policy (docs/planner.md). Its allocations depend on where each ACW is at the moment of
# each replan, so instead of the thesis's exact queues this scenario checks what the
# default policy promises whatever the positions:
# - capabilities: only uav_1 (the Physical-ACW) ever delivers;
# - inspections get the agent count of their waypoints (4 waypoints → 2 inspectors) and the
#   monitoring always gets the agents it asks for while enough are free;
# - a low battery becomes a planned Recharge task at the front of the queue (the thesis's
#   future work), followed by the work the agent resumes after recharging;
# - the exact queues where the answer is forced (five monitors for five agents, a lost agent).
name: phase2_default
description: >
  Thesis Phase II scene and timeline under the default policy: capabilities, agent counts,
  planned recharges and the forced allocations hold at every event.
policy: default
speedup: 10
time_limit: 1500
agents_start_at: 10

timeline:
  - at: 0
    add_task:
      - {id: task_1, type: deliver, tool: hammer, human: human_target_2}
      - {id: task_2, type: inspect, waypoints: [[0, 0, 2], [10, 10, 2], [0, 10, 4], [10, 0, 2]]}
      - {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 4}
  - expect:
      - {task: task_1, state: pending}
      - {task: task_2, state: pending}
      - {task: task_3, state: pending}
    within: 5
  - wait_until:
      all:
        - {agent: uav_1, connected: true}
        - {agent: uav_2, connected: true}
        - {agent: uav_3, connected: true}
        - {agent: uav_4, connected: true}
        - {agent: uav_5, connected: true}
    timeout: 120
  - name: initial plan — only the Physical-ACW delivers, two inspectors, four monitors
    expect:
      - {agent: uav_1, executing: task_1}
      - {task: task_1, assigned: 1}
      - {task: task_2, assigned: 2}
      - {task: task_3, assigned: 4}
    within: 20
  - wait_until: {task: task_2, state: succeeded}
    timeout: 400
  - name: the monitoring keeps its four agents
    expect: {task: task_3, assigned: 4}
    within: 30
  - wait_until: {gcs_event: permission_requested, match: {agent: uav_1, id: task_1}}
    timeout: 200
  - permit: uav_1
  - wait_until: {task: task_1, state: succeeded}
    timeout: 120
  - expect: {task: task_3, assigned: 4}
    within: 30
  - after: 20
    name: two new tasks arrive (Code 5.16's events)
    add_task:
      - {id: task_4, type: deliver, tool: hammer, human: human_target_2}
      - {id: task_5, type: inspect, waypoints: [[0, 0, 2], [10, 10, 2], [0, 10, 4], [10, 0, 2]]}
  - expect:
      - {agent: uav_1, executing: task_4}
      - {task: task_4, assigned: 1}
      - {task: task_5, assigned: 2}
    within: 30
  - wait_until: {task: task_5, state: succeeded}
    timeout: 400
  - wait_until: {gcs_event: permission_requested, match: {agent: uav_1, id: task_4}}
    timeout: 200
  - permit: uav_1
  - wait_until: {task: task_4, state: succeeded}
    timeout: 120
  - expect: {task: task_3, assigned: 4}
    within: 30
  - after: 10
    name: the monitoring now asks for five ACWs (Code 5.18) — the only answer is all five
    change_task: {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 5}
  - expect:
      queue:
        uav_1: [task_3]
        uav_2: [task_3]
        uav_3: [task_3]
        uav_4: [task_3]
        uav_5: [task_3]
    within: 15
  - expect:
      - {agent: uav_1, branch: Monitor}
      - {agent: uav_2, branch: Monitor}
      - {agent: uav_3, branch: Monitor}
      - {agent: uav_4, branch: Monitor}
      - {agent: uav_5, branch: Monitor}
    within: 60
  - after: 10
    battery_mode: {vehicle: [uav_2, uav_3], mode: static}
  - name: two batteries run low (Code 5.19's event)
    set_battery: {vehicle: [uav_2, uav_3], level: 0.18}
  # No battery_enough = false expectation here: the default policy may already have planned
  # a recharge for one of them (its energy model looks ahead), and a companion flying to a
  # pad has battery enough for that.
  - name: the default policy plans the recharge, then the monitoring again
    expect:
      queue:
        uav_1: [task_3]
        uav_2: ["recharge*", task_3]
        uav_3: ["recharge*", task_3]
        uav_4: [task_3]
        uav_5: [task_3]
    within: 20
  - expect:
      - {agent: uav_2, branch: Recharge}
      - {agent: uav_3, branch: Recharge}
    within: 15
  - expect:
      - {vehicle: uav_2, landed_on: pad}
      - {vehicle: uav_3, landed_on: pad}
    within: 120
  - after: 5
    name: both batteries restored (Code 5.20's event)
    set_battery: {vehicle: [uav_2, uav_3], level: 1.0}
  - battery_mode: {vehicle: [uav_2, uav_3], mode: pad}
  - expect:
      - {agent: uav_2, battery_enough: true}
      - {agent: uav_3, battery_enough: true}
    within: 15
  - expect:
      queue:
        uav_1: [task_3]
        uav_2: [task_3]
        uav_3: [task_3]
        uav_4: [task_3]
        uav_5: [task_3]
    within: 60
  - after: 10
    kill_agent: uav_4
  - expect: {agent: uav_4, connected: false}
    within: 15
  - expect:
      queue:
        uav_1: [task_3]
        uav_2: [task_3]
        uav_3: [task_3]
        uav_5: [task_3]
    within: 10
  - after: 15
    restart_agent: uav_4
  - expect: {agent: uav_4, connected: true}
    within: 60
  - expect:
      queue:
        uav_1: [task_3]
        uav_2: [task_3]
        uav_3: [task_3]
        uav_4: [task_3]
        uav_5: [task_3]
    within: 15
  - after: 10
    mission_over: true
  - wait_until: {process: all, exited: 0}
    timeout: 300
  - expect:
      - {vehicle: uav_1, landed_on: station}
      - {vehicle: uav_2, landed_on: station}
      - {vehicle: uav_3, landed_on: station}
      - {vehicle: uav_4, landed_on: station}
      - {vehicle: uav_5, landed_on: station}
