# uav_2's companion ↔ GCS link is cut for 20 s, four times the beacon time-out, while it
# inspects: the companion declares the planner lost, empties its queue and recharges
# (thesis §3.3); the GCS drops the agent and replans. When the link comes back the agent
# rejoins, takes a new queue, and the inspection completes.
name: faults_link_cut
description: A link cut longer than the beacon time-out, then restored.
vehicles: [uav_2, uav_3]      # two inspectors for six waypoints: uav_2 surely inspects
policy: default
speedup: 10
time_limit: 1200

timeline:
  - at: 0
    add_task: {id: task_1, type: inspect, waypoints: [[-20, 0, 3], [-20, 30, 3], [20, 30, 3], [20, 0, 3], [0, -10, 3], [0, 35, 3]]}
  - wait_until: {agent: uav_2, executing: task_1}
    timeout: 120
  - after: 3
    name: cut uav_2's link to the GCS
    cut_link: {vehicle: uav_2, link: gcs}
  - name: beacon time-out on the companion's side
    expect: {agent: uav_2, branch: Recharge}
    within: 15
  - name: and on the GCS's side
    expect: {agent: uav_2, connected: false}
    within: 15
  - name: uav_3 takes the whole inspection over
    expect: {queue: {uav_3: [task_1]}}
    within: 15
  - after: 12
    restore_link: {vehicle: uav_2, link: gcs}
  - expect: {agent: uav_2, connected: true}
    within: 30
  - wait_until: {task: task_1, state: succeeded}
    timeout: 600
  - mission_over: true
  - wait_until: {process: all, exited: 0}
    timeout: 300
