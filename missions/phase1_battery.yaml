# Thesis §5.1, Codes 5.6 and 5.7, Fig. 5.8: the battery faker drops the level while the
# ACW monitors; the companion empties its queue, advertises battery_enough = false and
# flies to a pad (the halt comes from the emptied queue, not from IsBatteryEnough). The
# GCS replans (0 tasks for uav_1). Setting the battery back to full makes the companion
# advertise battery_enough = true and the GCS gives the monitoring back (Code 5.7).
name: phase1_battery
description: Low battery during a monitoring (Code 5.6), then battery restored (Code 5.7).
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
    name: the faker holds the battery where it is set
    battery_mode: {vehicle: uav_1, mode: static}
  - name: battery drops (Code 5.6)
    set_battery: {vehicle: uav_1, level: 0.18}
  - expect: {agent: uav_1, battery_enough: false}
    within: 10
  - expect: {queue: {uav_1: []}}
    within: 10
  - expect: {agent: uav_1, branch: Recharge}
    within: 10
  - expect: {task: task_3, state: pending}
    within: 10
  - expect: {vehicle: uav_1, landed_on: pad}
    within: 120
  - after: 5
    name: battery restored (Code 5.7)
    set_battery: {vehicle: uav_1, level: 1.0}
  - battery_mode: {vehicle: uav_1, mode: pad}
  - expect: {agent: uav_1, battery_enough: true}
    within: 15
  - expect: {queue: {uav_1: [task_3]}}
    within: 15
  - expect: {agent: uav_1, branch: Monitor}
    within: 60
  - mission_over: true
  - wait_until: {process: all, exited: 0}
    timeout: 240
