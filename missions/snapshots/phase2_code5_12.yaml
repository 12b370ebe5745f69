# Thesis Code 5.12 (Phase II, §5.2): the five ACWs have just connected, idle on their pads
# with full batteries; three tasks arrived before them (Code 5.10).
# `acw plan missions/snapshots/phase2_code5_12.yaml --policy thesis` gives the corrected
# allocation: uav_1 [task_1], uav_2 and uav_3 [task_2, task_3], uav_4 and
# uav_5 [task_3] (the thesis printed one inspector only because the original code had
# shrunk the stored waypoint list while the agents connected one by one).
agents:
  - {id: uav_1, pad: charging_station_1, type: physical,   position: charging_station_1, battery: 1.0, battery_enough: true, queue: []}
  - {id: uav_2, pad: charging_station_2, type: inspection, position: charging_station_2, battery: 1.0, battery_enough: true, queue: []}
  - {id: uav_3, pad: charging_station_3, type: safety,     position: charging_station_3, battery: 1.0, battery_enough: true, queue: []}
  - {id: uav_4, pad: charging_station_4, type: safety,     position: charging_station_4, battery: 1.0, battery_enough: true, queue: []}
  - {id: uav_5, pad: charging_station_5, type: safety,     position: charging_station_5, battery: 1.0, battery_enough: true, queue: []}
tasks:  # in order of arrival
  - {id: task_1, type: deliver, tool: hammer, human: human_target_2}
  - {id: task_2, type: inspect, waypoints: [[0, 0, 2], [10, 10, 2], [0, 10, 2], [10, 0, 2]]}
  - {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 4}
