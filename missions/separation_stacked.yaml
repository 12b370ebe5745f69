# Stacked waypoints: one tower inspection images the same points at 6 m and at 12 m, split
# between three drones. The 12 m points are above every flight layer, so a drone leaving one
# descends through the 6 m point below it, and a drone leaving a 6 m point climbs through
# nothing but its layer — while another may be working right there. Separation
# (docs/companion.md) must keep every pair apart by the clearance the whole time: the
# invariant here is the clearance itself (1 m), not the default 0.5 m.
name: separation_stacked
description: One inspection, the same points at two heights, three inspectors; nobody within clearance.
vehicles: [uav_1, uav_2, uav_3]
policy: default
speedup: 10
time_limit: 1500
invariants:
  clearance: true               # the companions' clearance (1 m across, 0.5 m up or down), not only 0.5 m

timeline:
  - at: 0
    add_task:
      id: tower
      type: inspect
      waypoints: [[4, 4, 6], [4, 4, 12], [-4, 4, 6], [-4, 4, 12], [4, -4, 6], [4, -4, 12],
                  [-4, -4, 6], [-4, -4, 12], [0, 30, 6], [0, 30, 12]]
  - wait_until: {task: tower, assigned: 3}
    timeout: 120
  - wait_until: {task: tower, state: succeeded}
    timeout: 900
  - mission_over: true
  - wait_until: {process: all, exited: 0}
    timeout: 300
  - expect:
      - {vehicle: uav_1, landed_on: station}
      - {vehicle: uav_2, landed_on: station}
      - {vehicle: uav_3, landed_on: station}
