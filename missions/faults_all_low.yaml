# Every battery drops to 18 % at the same moment while the fleet works: a busy companion
# finds its battery not enough, empties its queue and flies to a free pad; an idle one gets
# a planned Recharge task first (five pads for five drones). The GCS keeps answering: a
# task sent meanwhile is accepted and waits (pending, or planned after a recharge), nothing
# blocks, and the work resumes as the pads bring the batteries back up.
name: faults_all_low
description: All vehicles low at once; nothing blocks, tasks resume after recharging.
policy: default
speedup: 10
time_limit: 1500
auto_permit_after: 2

timeline:
  - at: 0
    add_task:
      - {id: task_1, type: inspect, waypoints: [[-15, 0, 3], [-15, 30, 3], [15, 30, 3], [15, 0, 3], [0, -10, 3], [0, 35, 3]]}
      - {id: task_2, type: monitor, human: human_target_1, distance: 2, number: 2}
  - wait_until: {task: task_1, state: running}
    timeout: 120
  - after: 5
    name: every battery drops at once
    set_battery: {vehicle: all, level: 0.18}
  - name: every agent goes to recharge (its own emergency or a planned Recharge task)
    expect: {agent: all, branch: Recharge}
    within: 20
  - name: the GCS still takes tasks; with no battery anywhere they wait
    add_task: {id: task_3, type: deliver, tool: wrench, human: human_target_2}
  - expect:
      any:
        - {task: task_3, state: pending}
        - {task: task_3, state: assigned}
    within: 10
  - expect: {vehicle: all, landed_on: pad}
    within: 150
  - name: recharged on the pads, every agent is back
    wait_until: {agent: all, battery_enough: true}
    timeout: 400
  - wait_until: {task: task_3, state: succeeded}
    timeout: 400
  - wait_until: {task: task_1, state: succeeded}
    timeout: 600
  - expect: {task: task_2, state: running}
    within: 60
  - mission_over: true
  - wait_until: {process: all, exited: 0}
    timeout: 300
