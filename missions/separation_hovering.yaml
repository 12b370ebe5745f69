# A vehicle left hovering at a waypoint by a dead companion (kill -9; PX4 keeps it where it
# was sent) is an obstacle: the GCS replans the dead agent's waypoints to the other drone but
# withholds the one the hovering vehicle occupies (docs/gcs.md, "Blockages"), the other
# drone never comes within clearance of it, and once the restarted companion has taken its
# vehicle to its layer and its pad, the point is clear and imaged. The invariant is the
# clearance itself (1 m).
name: separation_hovering
description: Companion kill -9 at a waypoint; its vehicle hovers there; nobody flies into it; imaged once clear.
vehicles: [uav_1, uav_2]
policy: default
speedup: 10
time_limit: 1500
invariants:
  clearance: true               # the companions' clearance (1 m across, 0.5 m up or down), not only 0.5 m

timeline:
  - at: 0
    add_task: {id: task_1, type: inspect, waypoints: [[-20, 0, 3], [-20, 30, 3], [20, 30, 3], [20, 0, 3], [0, -10, 3], [0, 35, 3]]}
  - wait_until: {task: task_1, assigned: 2}
    timeout: 120
  - name: uav_2 arrives at one of its waypoints
    wait_until:
      any:
        - {vehicle: uav_2, near: [-20, 0, 3], tolerance: 0.3}
        - {vehicle: uav_2, near: [-20, 30, 3], tolerance: 0.3}
        - {vehicle: uav_2, near: [20, 30, 3], tolerance: 0.3}
        - {vehicle: uav_2, near: [20, 0, 3], tolerance: 0.3}
        - {vehicle: uav_2, near: [0, -10, 3], tolerance: 0.3}
        - {vehicle: uav_2, near: [0, 35, 3], tolerance: 0.3}
    timeout: 300
  - name: kill -9 uav_2's companion at the waypoint
    kill_agent: uav_2
  - expect: {agent: uav_2, connected: false}
    within: 15
  - name: the GCS plans around the hovering vehicle
    expect: {gcs_event: waypoints_withheld}
    within: 30
  - after: 40
    restart_agent: uav_2
  - wait_until: {agent: uav_2, connected: true}
    timeout: 300
  - name: the restarted companion takes its vehicle home before any task
    wait_until: {agent: uav_2, log: "taking it to its layer and its pad first"}
    timeout: 120
  - name: the point is clear again and planned
    expect: {gcs_event: waypoints_withheld, match: {added: 0}}
    within: 240
  - wait_until: {task: task_1, state: succeeded}
    timeout: 600
  - mission_over: true
  - wait_until: {process: all, exited: 0}
    timeout: 300
  - expect:
      - {vehicle: uav_1, landed_on: station}
      - {vehicle: uav_2, landed_on: station}
