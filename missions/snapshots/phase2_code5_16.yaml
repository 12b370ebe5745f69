# Thesis Code 5.16: task_4 (DeliverTool) and task_5 (Inspect) arrive while uav_2..uav_5
# hold task_3's square and uav_1 charges on its pad. Expected: uav_1 [task_4], uav_2 and
# uav_3 [task_5, task_3], uav_4 and uav_5 [task_3].
agents:
  - {id: uav_1, pad: charging_station_1, type: physical,   position: charging_station_1, battery: 0.98, queue: []}
  - {id: uav_2, pad: charging_station_2, type: inspection, position: [1.5, 10, 3.85],  battery: 0.90, queue: [{id: task_3, formation: square, slot: 0}]}
  - {id: uav_3, pad: charging_station_3, type: safety,     position: [0, 8.5, 3.85],   battery: 0.90, queue: [{id: task_3, formation: square, slot: 3}]}
  - {id: uav_4, pad: charging_station_4, type: safety,     position: [0, 11.5, 3.85],  battery: 0.88, queue: [{id: task_3, formation: square, slot: 1}]}
  - {id: uav_5, pad: charging_station_5, type: safety,     position: [-1.5, 10, 3.85], battery: 0.88, queue: [{id: task_3, formation: square, slot: 2}]}
tasks:
  - {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 4}
  - {id: task_4, type: deliver, tool: hammer, human: human_target_2}
  - {id: task_5, type: inspect, waypoints: [[0, 0, 2], [10, 10, 2], [0, 10, 2], [10, 0, 2]]}
