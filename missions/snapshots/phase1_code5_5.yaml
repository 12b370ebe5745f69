# Thesis Code 5.5: an Inspect task arrives with task_4's id while uav_1 picks the hammer
# for task_4 (DeliverTool): the delivery is deleted with a warning and the new task takes
# its id (Code 4.2), arriving after task_3. Expected [task_4 (Inspect), task_3].
agents:
  - {id: uav_1, pad: charging_station_1, type: physical, position: tool_station_1, battery: 0.75,
     queue: [{id: task_4, type: deliver, tool: hammer, human: human_target_1}, task_3]}
tasks:
  - {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 4}
  - {id: task_4, type: inspect, waypoints: [[0, 0, 2], [10, 10, 2], [0, 10, 2], [10, 0, 2]]}
