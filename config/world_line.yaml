# A world of its own for a power-line inspection (missions/long_inspection.yaml): a straight
# medium-voltage line of 36 poles, 30 m apart, 1050 m from pole_01 at the origin to pole_36
# due east, in local East-North-Up metres from a geodetic origin.
#
# Why pads along the line: the energy model (config/planner.yaml) drains about 0.001 of a
# battery per metre flown at 2 m/s (0.0005 per metre, 0.001 per second in the air), so flying
# the line once costs a whole battery. Three pads, 350 m apart, 15 m south of the line: no
# point of it is more than 176 m (about 0.2 of a battery) from a pad. Five drones share them
# (docs/scenarios.md, "Shipped worlds"): fewer pads than drones.
origin: {lat: 38.138728, lon: -3.173825, alt: 0.0}

# Waypoints and slots must lie inside this box (metres, ENU).
bounds:
  min: [-40.0, -60.0, 0.0]
  max: [1090.0, 60.0, 40.0]

charging_pads:
  charging_pad_1: [175.0, -15.0, 0.0]
  charging_pad_2: [525.0, -15.0, 0.0]
  charging_pad_3: [875.0, -15.0, 0.0]

# Where each vehicle starts (config/fleet_line.yaml) and lands when the mission is over:
# vehicle instance i parks at the i-th station. Two beside pads 1 and 2, one beside pad 3,
# 8.5 m from the pad and 12 m from each other, so each drone's own pad (the nearest to its
# start) is close by.
parking_stations:
  station_1: [169.0, -21.0, 0.0]
  station_2: [181.0, -21.0, 0.0]
  station_3: [519.0, -21.0, 0.0]
  station_4: [531.0, -21.0, 0.0]
  station_5: [869.0, -21.0, 0.0]

# Workers, at least 1.5 m from every pad and station (a drone landing there must not come
# down onto a worker) and from every inspection waypoint: a lineman at the foot of pole_12,
# 1.5 m off the line (4.5 m from the nearest waypoint), and a ground crew member 15 m south of
# pad 2 (10.8 m from the stations beside it).
humans:
  lineman: [330.0, 1.5, 1.8]
  ground_crew: [525.0, -30.0, 1.8]

# The poles: 5.5 m high; the inspection images each cross-arm end 3 m either side of the pole
# and the conductors at mid-span, all at 6 m (missions/long_inspection.yaml).
towers:
  pole_01: {position: [0.0, 0.0, 0.0], height: 5.5}
  pole_02: {position: [30.0, 0.0, 0.0], height: 5.5}
  pole_03: {position: [60.0, 0.0, 0.0], height: 5.5}
  pole_04: {position: [90.0, 0.0, 0.0], height: 5.5}
  pole_05: {position: [120.0, 0.0, 0.0], height: 5.5}
  pole_06: {position: [150.0, 0.0, 0.0], height: 5.5}
  pole_07: {position: [180.0, 0.0, 0.0], height: 5.5}
  pole_08: {position: [210.0, 0.0, 0.0], height: 5.5}
  pole_09: {position: [240.0, 0.0, 0.0], height: 5.5}
  pole_10: {position: [270.0, 0.0, 0.0], height: 5.5}
  pole_11: {position: [300.0, 0.0, 0.0], height: 5.5}
  pole_12: {position: [330.0, 0.0, 0.0], height: 5.5}
  pole_13: {position: [360.0, 0.0, 0.0], height: 5.5}
  pole_14: {position: [390.0, 0.0, 0.0], height: 5.5}
  pole_15: {position: [420.0, 0.0, 0.0], height: 5.5}
  pole_16: {position: [450.0, 0.0, 0.0], height: 5.5}
  pole_17: {position: [480.0, 0.0, 0.0], height: 5.5}
  pole_18: {position: [510.0, 0.0, 0.0], height: 5.5}
  pole_19: {position: [540.0, 0.0, 0.0], height: 5.5}
  pole_20: {position: [570.0, 0.0, 0.0], height: 5.5}
  pole_21: {position: [600.0, 0.0, 0.0], height: 5.5}
  pole_22: {position: [630.0, 0.0, 0.0], height: 5.5}
  pole_23: {position: [660.0, 0.0, 0.0], height: 5.5}
  pole_24: {position: [690.0, 0.0, 0.0], height: 5.5}
  pole_25: {position: [720.0, 0.0, 0.0], height: 5.5}
  pole_26: {position: [750.0, 0.0, 0.0], height: 5.5}
  pole_27: {position: [780.0, 0.0, 0.0], height: 5.5}
  pole_28: {position: [810.0, 0.0, 0.0], height: 5.5}
  pole_29: {position: [840.0, 0.0, 0.0], height: 5.5}
  pole_30: {position: [870.0, 0.0, 0.0], height: 5.5}
  pole_31: {position: [900.0, 0.0, 0.0], height: 5.5}
  pole_32: {position: [930.0, 0.0, 0.0], height: 5.5}
  pole_33: {position: [960.0, 0.0, 0.0], height: 5.5}
  pole_34: {position: [990.0, 0.0, 0.0], height: 5.5}
  pole_35: {position: [1020.0, 0.0, 0.0], height: 5.5}
  pole_36: {position: [1050.0, 0.0, 0.0], height: 5.5}
