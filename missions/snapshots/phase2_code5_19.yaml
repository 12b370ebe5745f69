# Thesis Code 5.19: the batteries of uav_2 and uav_3 unexpectedly run low while all five
# hold task_3's circle (monitoring number 5); their companions report battery_enough =
# false and fly to their pads. Expected: uav_2 [] and uav_3 [], the others [task_3].
agents:
  - {id: uav_1, pad: charging_station_1, type: physical,   position: [-1.21, 10.88, 3.85], battery: 0.90, queue: [{id: task_3, formation: circle, slot: 2}]}
  - {id: uav_2, pad: charging_station_2, type: inspection, position: [1.5, 10, 3.85],      battery: 0.12, battery_enough: false, queue: [{id: task_3, formation: circle, slot: 0}]}
  - {id: uav_3, pad: charging_station_3, type: safety,     position: [0.46, 8.57, 3.85],   battery: 0.12, battery_enough: false, queue: [{id: task_3, formation: circle, slot: 4}]}
  - {id: uav_4, pad: charging_station_4, type: safety,     position: [0.46, 11.43, 3.85],  battery: 0.75, queue: [{id: task_3, formation: circle, slot: 1}]}
  - {id: uav_5, pad: charging_station_5, type: safety,     position: [-1.21, 9.12, 3.85],  battery: 0.75, queue: [{id: task_3, formation: circle, slot: 3}]}
tasks:
  - {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 5}
