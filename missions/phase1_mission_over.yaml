# Thesis §5.1, Code 5.9 and Fig. 5.9: mission over during a monitoring. The tree halts
# the monitoring, BackToStation empties the queue and lands the ACW on its parking
# station, the companion stops its tree and exits 0; the GCS waits for every agent to
# disconnect and exits 0 too.
name: phase1_mission_over
description: Mission over during a monitoring (Code 5.9).
vehicles: [uav_1]
policy: thesis
speedup: 10
time_limit: 600

timeline:
  - wait_until: {agent: uav_1, connected: true}
    timeout: 120
  - add_task: {id: task_3, type: monitor, human: human_target_1, distance: 1.5, number: 4}
  - wait_until: {agent: uav_1, executing: task_3}
    timeout: 30
  - expect: {agent: uav_1, branch: Monitor}
    within: 60
  - after: 5
    mission_over: true
  - expect: {agent: uav_1, branch: BackToStation}
    within: 15
  - wait_until: {process: uav_1, exited: 0}
    timeout: 180
  - expect: {vehicle: uav_1, landed_on: station}
  - wait_until: {process: gcs, exited: 0}
    timeout: 60
