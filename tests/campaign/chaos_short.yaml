# A short chaos run for the default test suite (tests/campaign/test_chaos.py): three drones,
# an inspection and a delivery, and one fault of every kind in a 60-second window, each
# undone within 12 s. missions/chaos.yaml is the full-size one.
name: chaos_short
description: Three drones, an inspection and a delivery, one fault of every kind.
vehicles: [uav_1, uav_2, uav_3]
policy: default
speedup: 10
seed: 1
time_limit: 500
auto_permit_after: 2

chaos:
  window: [15, 75]
  faults:
    kill_agent: {down: [4, 10]}
    kill_gcs: {down: [4, 8]}
    cut_link: {duration: [4, 10]}
    packet_loss: {percent: [20, 50], duration: [4, 10]}
    set_battery: {level: [0.25, 0.4]}
    move_human: {distance: [1, 2], speed: 0.5}
    add_task: {types: [inspect]}

timeline:
  - at: 0
    add_task:
      - {id: task_1, type: inspect, waypoints: [[-10, 0, 3], [10, 0, 3], [10, 30, 3]]}
      - {id: task_2, type: deliver, tool: wrench, human: human_target_2}
  - wait_until: {chaos: done}
    timeout: 300
  - name: every task the run added is over
    wait_until: {task: all, state: final}
    timeout: 300
  - mission_over: true
  - wait_until: {process: all, exited: 0}
    timeout: 200
  - expect: {vehicle: all, landed_on: station}
