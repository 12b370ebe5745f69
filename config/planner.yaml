# Planner, energy model and protocol timings. Durations are sim seconds (scaled by
# --speedup). The stub simulates the same energy numbers by default.
policy: default            # thesis | default

energy:
  hover_per_s: 0.001       # battery fraction per second in the air
  per_metre: 0.0005        # extra per metre flown
  per_kg_s: 0.0004         # extra per second per kg carried
  charge_per_s: 0.01       # gained per second landed on a charging pad
  reserve: 0.15            # never plan below this level
  cruise_speed: 2.0        # m/s
  climb_speed: 1.0         # m/s
  work_time: 10.0          # faked low-level controllers (thesis §4.4)
  monitor_horizon: 60.0    # monitoring never ends; budget this much of it

# Code 4.7 cost = type × 20 + travel × 1 + interruption × 3.
weights: {type: 20.0, distance: 1.0, interruption: 3.0}

timing:
  beacon_period: 1.0
  beacon_timeout: 5.0
  faked_controller: 10.0
  delivery_permission_timeout: 60.0
  auto_permit_after: null  # seconds; campaigns set it to grant permission automatically

thresholds:
  near_waypoint: 2.0
  near_human_extra: 1.0
  near_pad: 0.5
  pad_radius: 1.0   # the pad's charging area: touching down within it is landing on the pad
  takeoff_altitude: 3.0

max_monitor_number: 8
# Code 4.7: 1 inspector up to 3 waypoints, 2 up to 6, 3 above; with fragmentation an inspection
# of more batteries gets up to one inspector per battery it needs, at most this many.
max_inspectors: 8
# A planned Recharge charges to `level` (target: full), or (target: needed) only to what the
# rest of that agent's queue needs plus the reserve and `margin`, when that is less: the
# work then ends sooner (docs/planner.md, "Recharges"). Monitoring after a recharge always
# gets the full level (it never ends: more battery is a longer watch).
recharge: {target: needed, level: 0.95, margin: 0.05}
# Cut an inspection route around recharges, so an inspection longer than the inspectors'
# batteries completes (docs/planner.md, "Fragmentation"). false: the route of each
# inspector must fit one battery (a longer inspection stays pending).
fragment: true
# Pads shared in time (docs/planner.md, "Pads"): more vehicles than pads, recharges booked one
# vehicle at a time on the pad free soonest; companions land only on a pad the traffic picture
# shows free, and spend idle time at their parking stations, not on a pad (docs/companion.md,
# "Pads"). Off (the default, the thesis): each vehicle recharges, and rests, on a pad of its
# own; vehicles beyond the pads get no planned recharge. A scenario sets it with its own
# `shared_pads:` (missions/long_inspection.yaml).
shared_pads: false

# Altitude-layered transit (docs/companion.md, "Flight scheme"): vehicle instance i cruises
# at base + (i mod count) * spacing metres, climbing/descending vertically at the ends of a
# leg (legs under direct_within metres horizontally are flown straight). The energy model
# budgets the layered legs (at the worst layer). count: 0 = straight lines at one altitude.
# 9 layers: coprime with the 5-vehicle type cycle of synthetic fleets, so vehicles of one
# type (the Physical-ACWs sharing the tool station) get different layers.
flight:
  base: 3.5
  spacing: 0.6
  count: 9
  direct_within: 1.0
  # Separation (docs/companion.md, "Separation"): each part of a leg is flown only once no
  # other vehicle's path (GCS-relayed ACW_TRAFFIC) comes within 1 m across and 0.5 m up or
  # down. A hold is never given up: after max_hold seconds it is reported to the GCS, which
  # resolves it (docs/gcs.md, "Blockages"), and again every max_hold while it lasts.
  clear_horizontal: 1.0
  clear_vertical: 0.5
  max_hold: 30.0
  # No drone is sent to an inspection waypoint closer than this (metres, 3-D) to a worker.
  clear_human: 1.0
