# Five drones at work under random faults of every kind, drawn from the seed (docs/scenarios.md,
# "Chaos runs"): `acw campaign missions/chaos.yaml --repeat 10` plays seeds 1..10; a failing
# run is played again with `acw campaign missions/chaos.yaml --seed S`.
#
# The work: two inspections, a monitoring of human_target_1 by two drones and a delivery to
# human_target_2, then two more tasks the chaos section adds. In the window 30-240 s: two
# companions killed (-9) and restarted, the GCS killed and restarted on its database, three
# link cuts and two packet-loss bursts (each on a drone's link to the GCS or to its
# autopilot), two battery drops, three walks of the workers and two new tasks; every fault
# is undone within 20 s (plus a restarted process's start-up). The timeline waits for the
# chaos to end and the work to be done, cancels the monitoring, and ends with mission over:
# every process exits 0 and every drone lands on its parking station.
name: chaos
description: >
  Five drones (two inspections, a monitoring, a delivery) under random kills of companions
  and of the GCS, link cuts, loss bursts, battery drops, walking workers and new tasks.
policy: default
speedup: 10
seed: 1
time_limit: 1100
agents_start_at: 10
auto_permit_after: 2
invariants:
  clearance: true   # the companions' own clearance too (docs/scenarios.md, "Invariants")

chaos:
  window: [30, 240]
  faults:
    kill_agent: {count: 2, down: [5, 20]}
    kill_gcs: {count: 1, down: [5, 15]}
    cut_link: {count: 3, link: [gcs, autopilot], duration: [5, 20]}
    packet_loss: {count: 2, link: [gcs, autopilot], percent: [20, 60], duration: [5, 20]}
    set_battery: {count: 2, level: [0.2, 0.4]}
    move_human: {count: 3, humans: [human_target_1, human_target_2], distance: [1, 3], speed: 0.5}
    add_task: {count: 2, types: [inspect, deliver]}

timeline:
  - at: 0
    name: the work
    add_task:
      - {id: inspect_north, type: inspect, waypoints: [[-20, 30, 3], [0, 35, 3], [20, 30, 3]]}
      - {id: inspect_south, type: inspect, waypoints: [[-15, -10, 3], [15, -10, 3], [15, -3, 3], [-15, -3, 3]]}
      - {id: monitor_1, type: monitor, human: human_target_1, distance: 2, number: 2}
      - {id: deliver_1, type: deliver, tool: wrench, human: human_target_2}
  - wait_until: {chaos: done}
    timeout: 500
  - name: the work survived the faults
    wait_until:
      all:
        - {task: inspect_north, state: succeeded}
        - {task: inspect_south, state: succeeded}
        - {task: deliver_1, state: succeeded}
    timeout: 500
  - cancel_task: monitor_1
  - name: every task of the run is over, the chaos section's too
    wait_until: {task: all, state: final}
    timeout: 300
  - mission_over: true
  - wait_until: {process: all, exited: 0}
    timeout: 300
  - expect: {vehicle: all, landed_on: station}
