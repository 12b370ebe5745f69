# Task intakes the GCS must drop: one unsigned, one signed with a foreign key (MAVLink 2
# signing, docs/design.md §3). Neither gets an answer or changes anything; the signed operator's
# tasks keep working.
name: faults_rogue_intake
description: A rogue unsigned intake and one with a wrong key are ignored.
vehicles: [uav_1, uav_2]
policy: default
speedup: 10
time_limit: 600

timeline:
  - wait_until:
      all:
        - {agent: uav_1, connected: true}
        - {agent: uav_2, connected: true}
    timeout: 120
  - add_task: {id: task_1, type: inspect, waypoints: [[0, 0, 2], [10, 10, 2]]}
  - name: an unsigned intake
    rogue_intake:
      signing: none
      task: {id: rogue_1, type: inspect, waypoints: [[50, 50, 5]]}
  - name: an intake signed with another key
    rogue_intake:
      signing: wrong_key
      task: {id: rogue_2, type: deliver, tool: hammer, human: human_target_1}
  - expect:
      - {task: rogue_1, state: absent}
      - {task: rogue_2, state: absent}
      - {process: gcs, running: true}
  - wait_until: {task: task_1, state: succeeded}
    timeout: 300
  - expect:
      - {task: rogue_1, state: absent}
      - {task: rogue_2, state: absent}
  - mission_over: true
  - wait_until: {process: all, exited: 0}
    timeout: 200
