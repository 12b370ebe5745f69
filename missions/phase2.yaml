# Thesis §5.2: five ACWs (uav_1 Physical, uav_2 Inspection, uav_3..5 Safety), one
# simulation, the thesis's order of events, the allocations of Codes 5.12-5.23 under the
# `thesis` policy (Code 4.7 with the original code's bugs fixed).
#
# Code 5.12 is corrected here. The thesis shows a single inspector (uav_2 [task_2, task_3])
# for the 4-waypoint task_2 only because the original code overwrote the task's stored
# waypoint list at every replan while the agents connected one by one, so by the fifth
# connection the list had shrunk to 2 waypoints (and 1 agent sufficed). With the list kept
# whole, 4 waypoints need 2 inspectors and the two cheapest idle agents are uav_2 and uav_3:
# uav_1 [task_1], uav_2 [task_2, task_3], uav_3 [task_2, task_3], uav_4 [task_3],
# uav_5 [task_3]. The later codes follow from this corrected start; 5.14 and 5.16 are
# adjusted the same way (two inspectors keep task_3 after task_2).
#
# Delivery permission is given by explicit `permit` steps so that the events happen in the
# thesis's order (the inspection ends before the delivery, Codes 5.14 then 5.15).
name: phase2
description: >
  Thesis Phase II with five ACWs: initial plan, task ends, new tasks, a changed task,
  two low batteries and their recovery, an agent killed and restarted, mission over.
policy: thesis
speedup: 10
time_limit: 1500
agents_start_at: 10          # Code 5.10: tasks are requested before any ACW connects
invariants:
  min_separation: 0.5

timeline:
  - at: 0
    name: tasks requested before any ACW connects (Code 5.10)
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
  - name: initial plan (Code 5.12, corrected)
    expect:
      queue:
        uav_1: [task_1]
        uav_2: [task_2, task_3]
        uav_3: [task_2, task_3]
        uav_4: [task_3]
        uav_5: [task_3]
    within: 15
  - expect:
      - {agent: uav_1, executing: task_1}
      - {agent: uav_2, executing: task_2}
      - {agent: uav_3, executing: task_2}
      - {agent: uav_4, executing: task_3}
      - {agent: uav_5, executing: task_3}
    within: 20
  - wait_until: {task: task_2, state: succeeded}
    timeout: 400
  - name: the inspection ends first (Code 5.14)
    expect:
      queue:
        uav_1: [task_1]
        uav_2: [task_3]
        uav_3: [task_3]
        uav_4: [task_3]
        uav_5: [task_3]
    within: 30
  - name: the operator lets uav_1 hand the hammer over
    wait_until: {gcs_event: permission_requested, match: {agent: uav_1}}
    timeout: 120
  - permit: uav_1
  - wait_until: {task: task_1, state: succeeded}
    timeout: 120
  - name: after the delivery (Code 5.15)
    expect:
      queue:
        uav_1: []
        uav_2: [task_3]
        uav_3: [task_3]
        uav_4: [task_3]
        uav_5: [task_3]
    within: 15
  - expect: {agent: uav_1, branch: Recharge}
    within: 30
  - after: 20
    name: two new tasks arrive (Code 5.16)
    add_task:
      - {id: task_4, type: deliver, tool: hammer, human: human_target_2}
      - {id: task_5, type: inspect, waypoints: [[0, 0, 2], [10, 10, 2], [0, 10, 4], [10, 0, 2]]}
  # Code 5.16: the Physical-ACW delivers, the Inspection-ACW and one Safety-ACW share the
  # inspection and go back to the monitoring after it. The thesis shows uav_3; which of the
  # three monitoring Safety-ACWs is cheapest depends on the formation slot each holds at
  # that moment (and so on the timing of the run), hence any one of them.
  - name: replan with the new tasks (Code 5.16)
    expect:
      all:
        - queue: {uav_1: [task_4], uav_2: [task_5, task_3]}
        - any:
            - queue: {uav_3: [task_5, task_3], uav_4: [task_3], uav_5: [task_3]}
            - queue: {uav_3: [task_3], uav_4: [task_5, task_3], uav_5: [task_3]}
            - queue: {uav_3: [task_3], uav_4: [task_3], uav_5: [task_5, task_3]}
    within: 15
  - wait_until: {task: task_5, state: succeeded}
    timeout: 400
  - name: after the second inspection (Code 5.17)
    expect:
      queue:
        uav_1: [task_4]
        uav_2: [task_3]
        uav_3: [task_3]
        uav_4: [task_3]
        uav_5: [task_3]
    within: 30
  - wait_until: {gcs_event: permission_requested, match: {agent: uav_1, id: task_4}}
    timeout: 120
  - permit: uav_1
  - wait_until: {task: task_4, state: succeeded}
    timeout: 120
  - expect: {queue: {uav_1: []}}
    within: 15
  - after: 10
    name: the monitoring now asks for five ACWs (Code 5.18)
    change_task: {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 5}
  - expect:
      queue:
        uav_1: [task_3]
        uav_2: [task_3]
        uav_3: [task_3]
        uav_4: [task_3]
        uav_5: [task_3]
    within: 15
  - expect: {agent: uav_1, branch: Monitor}
    within: 60
  - after: 10
    name: the faker holds uav_2's and uav_3's batteries where they are set
    battery_mode: {vehicle: [uav_2, uav_3], mode: static}
  - name: two batteries run low (Code 5.19)
    set_battery: {vehicle: [uav_2, uav_3], level: 0.18}
  - expect:
      - {agent: uav_2, battery_enough: false}
      - {agent: uav_3, battery_enough: false}
    within: 10
  - expect:
      queue:
        uav_1: [task_3]
        uav_2: []
        uav_3: []
        uav_4: [task_3]
        uav_5: [task_3]
    within: 15
  - expect:
      - {agent: uav_2, branch: Recharge}
      - {agent: uav_3, branch: Recharge}
    within: 15
  - expect:
      - {vehicle: uav_2, landed_on: pad}
      - {vehicle: uav_3, landed_on: pad}
    within: 120
  - after: 5
    name: both batteries restored (Code 5.20)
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
    within: 15
  - expect:
      - {agent: uav_2, branch: Monitor}
      - {agent: uav_3, branch: Monitor}
    within: 60
  - after: 10
    name: uav_4's companion is killed (Code 5.21)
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
    name: uav_4's companion is launched again (Code 5.22)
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
  - expect: {agent: uav_4, branch: Monitor}
    within: 60
  - after: 10
    name: mission over (Code 5.23)
    mission_over: true
  - expect:
      - {agent: uav_1, branch: BackToStation}
      - {agent: uav_5, branch: BackToStation}
    within: 15
  - wait_until: {process: all, exited: 0}
    timeout: 300
  - expect:
      - {vehicle: uav_1, landed_on: station}
      - {vehicle: uav_2, landed_on: station}
      - {vehicle: uav_3, landed_on: station}
      - {vehicle: uav_4, landed_on: station}
      - {vehicle: uav_5, landed_on: station}
