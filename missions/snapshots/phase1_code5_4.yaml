# Thesis Code 5.4: uav_1 is monitoring (task_3) when a Tool Delivery arrives; the higher
# priority task displaces it. Expected [task_4, task_3].
agents:
  - {id: uav_1, pad: charging_station_1, type: physical, position: [1.5, 10, 3.85], battery: 0.8, queue: [{id: task_3, formation: line, slot: 0}]}
tasks:
  - {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 4}
  - {id: task_4, type: deliver, tool: hammer, human: human_target_1}
