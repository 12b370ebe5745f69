# The thesis world (chapter 5), in local East-North-Up metres from a geodetic origin.
# The original Gazebo simulation used this origin; every acw process converts with it.
origin: {lat: 38.138728, lon: -3.173825, alt: 0.0}

# Waypoints and slots must lie inside this box (metres, ENU).
bounds:
  min: [-60.0, -60.0, 0.0]
  max: [60.0, 60.0, 40.0]

charging_pads:
  charging_station_1: [-10.0, 10.0, 0.0]
  charging_station_2: [0.0, 20.0, 0.0]
  charging_station_3: [10.0, 10.0, 0.0]
  charging_station_4: [-10.0, 20.0, 0.0]
  charging_station_5: [10.0, 20.0, 0.0]

# Where each vehicle lands when the mission is over (BackToStation).
parking_stations:
  station_1: [-5.0, 5.0, 0.0]
  station_2: [0.0, 15.0, 0.0]
  station_3: [5.0, 10.0, 0.0]
  station_4: [-5.0, 20.0, 0.0]
  station_5: [5.0, 20.0, 0.0]

tool_stations:
  tool_station_1: [-2.0, 5.0, 0.9]

# Tools of the original configuration; mass in kg.
tools:
  hammer: {mass: 1.5, station: tool_station_1}
  wrench: {mass: 0.7, station: tool_station_1}
  allen_wrench: {mass: 0.05, station: tool_station_1}
  fixed_wrench: {mass: 0.15, station: tool_station_1}
  multimeter: {mass: 0.25, station: tool_station_1}
  pliers: {mass: 0.25, station: tool_station_1}
  tweezers: {mass: 0.2, station: tool_station_1}

# Human workers; positions can be moved at run time (`acw human move`). Kept at least 1.5 m
# from every pad and station (a drone landing there must not come down onto a worker).
humans:
  human_target_1: [0.0, 10.0, 1.85]
  human_target_2: [-5.0, 15.0, 1.8]
  human_target_3: [5.0, 23.0, 1.8]

towers:
  tower_1: {position: [0.0, 0.0, 0.0], height: 20.0}
