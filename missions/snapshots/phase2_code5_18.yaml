# Thesis Code 5.18: task_3's monitoring number is updated to 5 (same id, same type: the
# parameters are replaced, Code 4.2) while it is the only task; uav_1 is back on its pad.
# Expected: every agent [task_3].
agents:
  - {id: uav_1, pad: charging_station_1, type: physical,   position: charging_station_1, battery: 0.97, queue: []}
  - {id: uav_2, pad: charging_station_2, type: inspection, position: [1.5, 10, 3.85],  battery: 0.82, queue: [{id: task_3, formation: square, slot: 0}]}
  - {id: uav_3, pad: charging_station_3, type: safety,     position: [0, 8.5, 3.85],   battery: 0.82, queue: [{id: task_3, formation: square, slot: 3}]}
  - {id: uav_4, pad: charging_station_4, type: safety,     position: [0, 11.5, 3.85],  battery: 0.80, queue: [{id: task_3, formation: square, slot: 1}]}
  - {id: uav_5, pad: charging_station_5, type: safety,     position: [-1.5, 10, 3.85], battery: 0.80, queue: [{id: task_3, formation: square, slot: 2}]}
tasks:
  - {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 5}
