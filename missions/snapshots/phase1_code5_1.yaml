# Thesis Code 5.1 (Phase I, §5.1): one Physical-ACW connects after three tasks arrived.
# Expected: uav_1 [task_1, task_2, task_3] (priority order; one agent for the monitoring
# task that asked for four, served by those available).
agents:
  - {id: uav_1, pad: charging_station_1, type: physical, position: charging_station_1, battery: 1.0, queue: []}
tasks:
  - {id: task_1, type: deliver, tool: hammer, human: human_target_1}
  - {id: task_2, type: inspect, waypoints: [[0, 0, 2], [10, 10, 2], [0, 10, 2], [10, 0, 2]]}
  - {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 4}
