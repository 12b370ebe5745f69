# Thesis Code 5.15: task_1 (DeliverTool) has just succeeded, uav_1 is at human_target_2;
# uav_2..uav_5 hold task_3's square. Expected: uav_1 [], the others [task_3].
agents:
  - {id: uav_1, pad: charging_station_1, type: physical,   position: human_target_2,   battery: 0.95, queue: []}
  - {id: uav_2, pad: charging_station_2, type: inspection, position: [1.5, 10, 3.85],  battery: 0.93, queue: [{id: task_3, formation: square, slot: 0}]}
  - {id: uav_3, pad: charging_station_3, type: safety,     position: [0, 8.5, 3.85],   battery: 0.93, queue: [{id: task_3, formation: square, slot: 3}]}
  - {id: uav_4, pad: charging_station_4, type: safety,     position: [0, 11.5, 3.85],  battery: 0.93, queue: [{id: task_3, formation: square, slot: 1}]}
  - {id: uav_5, pad: charging_station_5, type: safety,     position: [-1.5, 10, 3.85], battery: 0.93, queue: [{id: task_3, formation: square, slot: 2}]}
tasks:
  - {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 4}
