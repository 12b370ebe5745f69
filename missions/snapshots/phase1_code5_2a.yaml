# Thesis Code 5.2, first replan: task_1 succeeded at human_target_1. Expected [task_2, task_3].
agents:
  - {id: uav_1, pad: charging_station_1, type: physical, position: human_target_1, battery: 0.95, queue: [task_2, task_3]}
tasks:
  - {id: task_2, type: inspect, waypoints: [[0, 0, 2], [10, 10, 2], [0, 10, 2], [10, 0, 2]]}
  - {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 4}
