# 30 % packet loss on every companion ↔ GCS link (each direction) for the whole mission.
# Beacons, queues (including a 40-waypoint inspection), results, battery-enough changes
# and mission over must all get through the link layer's retries and reliable transfer;
# a lost beacon streak may make an agent drop out and rejoin, but every task completes.
name: faults_packet_loss
description: 30 % loss on the companion-GCS links from start to mission over.
policy: default
speedup: 10
time_limit: 1500
auto_permit_after: 2

timeline:
  - at: 0
    name: 30 % loss on every GCS link, before the agents join
    packet_loss: {percent: 30, vehicle: all, link: gcs}
  - add_task:
      - {id: task_1, type: deliver, tool: hammer, human: human_target_2}
      - {id: task_2, type: inspect, waypoints: [[0, 0, 2], [10, 10, 2], [0, 10, 4], [10, 0, 2]]}
      - {id: task_3, type: monitor, human: human_target_1, distance: 2, number: 2}
  - wait_until:
      all:
        - {agent: uav_1, connected: true}
        - {agent: uav_2, connected: true}
        - {agent: uav_3, connected: true}
        - {agent: uav_4, connected: true}
        - {agent: uav_5, connected: true}
    timeout: 120
  - expect: {agent: uav_1, executing: task_1}
    within: 40
  - wait_until: {task: task_2, state: succeeded}
    timeout: 500
  - wait_until: {task: task_1, state: succeeded}
    timeout: 500
  - name: a long inspection crosses the lossy link whole
    add_task:
      id: task_4
      type: inspect
      waypoints: [[-20, -20, 3], [-16, -20, 3], [-12, -20, 3], [-8, -20, 3], [-4, -20, 3], [0, -20, 3], [4, -20, 3], [8, -20, 3],
                  [12, -20, 3], [16, -20, 3], [16, -16, 3], [12, -16, 3], [8, -16, 3], [4, -16, 3], [0, -16, 3], [-4, -16, 3],
                  [-8, -16, 3], [-12, -16, 3], [-16, -16, 3], [-20, -16, 3], [-20, -12, 3], [-16, -12, 3], [-12, -12, 3], [-8, -12, 3],
                  [-4, -12, 3], [0, -12, 3], [4, -12, 3], [8, -12, 3], [12, -12, 3], [16, -12, 3], [16, -8, 3], [12, -8, 3],
                  [8, -8, 3], [4, -8, 3], [0, -8, 3], [-4, -8, 3], [-8, -8, 3], [-12, -8, 3], [-16, -8, 3], [-20, -8, 3]]
  - expect: {task: task_4, state: running}
    within: 60
  - wait_until: {task: task_4, state: succeeded}
    timeout: 900
  - expect: {task: task_3, state: running}
    within: 60
  - mission_over: true
  - wait_until: {process: all, exited: 0}
    timeout: 400
