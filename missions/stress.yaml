# 20 vehicles (acw.config.synthetic_fleet: types cycle Physical, Inspection, Safety x3;
# the first five start on the five pads, the others beside them), 100 tasks arriving every
# 5 s in three waves (inspections of 1-6 random waypoints and tool deliveries, generated
# from the seed), and a battery drop on three vehicles after each of the first two waves. Completes with every invariant held: no empty battery, separation, no task
# lost, clean exits.
name: stress
description: 20 vehicles, 100 tasks over time, battery events.
synthetic_fleet: 20
# One flight layer per vehicle (4.0-15.4 m at the planner config's 0.6 m spacing): with its
# 9 layers for 20 vehicles, two drones of one layer crossing broke the 0.5 m separation.
# base 4.0 keeps layer 0 a metre above the 3 m inspection waypoints.
flight: {count: 20, base: 4.0}
policy: default
speedup: 4
seed: 7
time_limit: 3000
auto_permit_after: 1

timeline:
  - wait_until: {agent: all, connected: true}
    timeout: 300
  - at: 5
    name: first wave
    generate_tasks: {count: 30, every: 5, types: [inspect, deliver, inspect], prefix: s1_}
  - name: three batteries drop
    set_battery: {vehicle: [uav_3, uav_7, uav_11], level: 0.2}
  - after: 5
    name: second wave
    generate_tasks: {count: 30, every: 5, types: [inspect, deliver, inspect], prefix: s2_}
  - name: three more batteries drop
    set_battery: {vehicle: [uav_12, uav_15, uav_18], level: 0.2}
  - after: 5
    name: third wave
    generate_tasks: {count: 40, every: 5, types: [inspect, deliver, inspect], prefix: s3_}
  - wait_until: {task: all, state: succeeded}
    timeout: 2400
  - mission_over: true
  - wait_until: {process: all, exited: 0}
    timeout: 400
