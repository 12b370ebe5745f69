# Thesis Code 5.14: task_2 (Inspect) has just succeeded on uav_2 and uav_3, at their last
# waypoints; uav_1 is at the tool station with the hammer (task_1 running); uav_4 and uav_5
# hold their slots of task_3's square. Expected: nothing changes.
agents:
  - {id: uav_1, pad: charging_station_1, type: physical,   position: tool_station_1, battery: 0.97, holding: hammer, queue: [task_1]}
  - {id: uav_2, pad: charging_station_2, type: inspection, position: [0, 10, 2],     battery: 0.95, queue: [{id: task_3, formation: square, slot: 0}]}
  - {id: uav_3, pad: charging_station_3, type: safety,     position: [10, 0, 2],     battery: 0.96, queue: [{id: task_3, formation: square, slot: 3}]}
  - {id: uav_4, pad: charging_station_4, type: safety,     position: [0, 11.5, 3.85], battery: 0.95, queue: [{id: task_3, formation: square, slot: 1}]}
  - {id: uav_5, pad: charging_station_5, type: safety,     position: [-1.5, 10, 3.85], battery: 0.95, queue: [{id: task_3, formation: square, slot: 2}]}
tasks:
  - {id: task_1, type: deliver, tool: hammer, human: human_target_2}
  - {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 4}
