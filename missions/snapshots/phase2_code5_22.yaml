# Thesis Code 5.22: uav_4's companion is relaunched and connects again from its pad, as a
# new agent (the GCS forgot everything about it, Code 4.6). Expected: every agent [task_3].
agents:
  - {id: uav_1, pad: charging_station_1, type: physical,   position: [-1.21, 10.88, 3.85], battery: 0.83, queue: [{id: task_3, formation: square, slot: 2}]}
  - {id: uav_2, pad: charging_station_2, type: inspection, position: [1.5, 10, 3.85],      battery: 0.93, queue: [{id: task_3, formation: square, slot: 0}]}
  - {id: uav_3, pad: charging_station_3, type: safety,     position: [0.46, 8.57, 3.85],   battery: 0.93, queue: [{id: task_3, formation: square, slot: 3}]}
  - {id: uav_5, pad: charging_station_5, type: safety,     position: [-1.21, 9.12, 3.85],  battery: 0.68, queue: [{id: task_3, formation: square, slot: 1}]}
  - {id: uav_4, pad: charging_station_4, type: safety,     position: charging_station_4,   battery: 1.0, queue: []}
tasks:
  - {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 5}
