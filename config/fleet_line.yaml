# The power-line fleet (missions/long_inspection.yaml, world config/world_line.yaml): five
# inspection and safety drones for three charging pads. Instance i (0-based, in list order)
# is PX4 instance i (sysid i+1, ports as in config/fleet.yaml) and starts on, and parks at, the
# i-th parking station of the world; its own pad is the nearest one (two drones each at pads
# 1 and 2, one at pad 3).
gcs: {host: 127.0.0.1, port: 14550}
vehicles:
  - {id: uav_1, type: inspection, start: station_1}
  - {id: uav_2, type: safety, start: station_2}
  - {id: uav_3, type: inspection, start: station_3}
  - {id: uav_4, type: safety, start: station_4}
  - {id: uav_5, type: inspection, start: station_5}
