# Thesis Code 5.2, second replan: task_2 succeeded at its last waypoint. Expected [task_3].
agents:
  - {id: uav_1, pad: charging_station_1, type: physical, position: [10, 0, 2], battery: 0.88, queue: [task_3]}
tasks:
  - {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 4}
