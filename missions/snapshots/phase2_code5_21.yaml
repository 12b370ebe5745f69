# Thesis Code 5.21: uav_4's companion stops; after the beacon timeout the GCS drops it
# (Code 4.6), so it is not in the snapshot. Expected: uav_1, uav_2, uav_3, uav_5 [task_3].
agents:
  - {id: uav_1, pad: charging_station_1, type: physical,   position: [-1.21, 10.88, 3.85], battery: 0.85, queue: [{id: task_3, formation: circle, slot: 2}]}
  - {id: uav_2, pad: charging_station_2, type: inspection, position: [1.5, 10, 3.85],      battery: 0.95, queue: [{id: task_3, formation: circle, slot: 0}]}
  - {id: uav_3, pad: charging_station_3, type: safety,     position: [0.46, 8.57, 3.85],   battery: 0.95, queue: [{id: task_3, formation: circle, slot: 4}]}
  - {id: uav_5, pad: charging_station_5, type: safety,     position: [-1.21, 9.12, 3.85],  battery: 0.70, queue: [{id: task_3, formation: circle, slot: 3}]}
tasks:
  - {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 5}
