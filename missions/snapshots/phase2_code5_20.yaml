# Thesis Code 5.20: uav_2 and uav_3 are fully charged again on their pads (battery_enough
# = true). Expected: every agent [task_3].
agents:
  - {id: uav_1, pad: charging_station_1, type: physical,   position: [-1.21, 10, 3.85],    battery: 0.88, queue: [{id: task_3, formation: triangle, slot: 1}]}
  - {id: uav_2, pad: charging_station_2, type: inspection, position: charging_station_2,   battery: 1.0, queue: []}
  - {id: uav_3, pad: charging_station_3, type: safety,     position: charging_station_3,   battery: 1.0, queue: []}
  - {id: uav_4, pad: charging_station_4, type: safety,     position: [0.46, 11.43, 3.85],  battery: 0.73, queue: [{id: task_3, formation: triangle, slot: 0}]}
  - {id: uav_5, pad: charging_station_5, type: safety,     position: [-1.21, 9.12, 3.85],  battery: 0.73, queue: [{id: task_3, formation: triangle, slot: 2}]}
tasks:
  - {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 5}
