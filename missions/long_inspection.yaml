# A power-line inspection longer than the inspectors' batteries (docs/scenarios.md): 107
# waypoints along the 1050 m line of config/world_line.yaml — both cross-arm ends of each of
# its 36 poles and the conductors at each of the 35 mid-spans, at 6 m — for five drones and
# three charging pads.
#
# What it costs (acw.energy with config/planner.yaml, flying the waypoints in this order):
#   107 images × 10 s hover                          1.07 of a battery
#   106 legs: 36 across a cross-arm (6 m, 0.0135)    2.08
#     and 70 to or from a mid-span (15.3 m, 0.0228),
#     each climbing to a transit layer (3.5-8.3 m)
#     and descending from it
#   the tour alone                                   3.15 batteries, 2243 s of flight and hover
# without the flights from the stations and to the pads. The default policy shares it among
# the five drones and cuts four of the shares around a recharge (docs/planner.md, "Long
# inspections"), booking the three pads for the five drones one vehicle at a time.
#
# Under faults: 15 % loss on every companion ↔ GCS link for the whole mission; the companion
# of uav_5 (the only drone at the east end) killed with -9 mid-route and restarted; the GCS
# killed with -9 later and restarted on its database. The inspection must still complete
# with all 107 waypoints done, none imaged again once the GCS had it (no_image_repeated), no
# drone within the companions' clearance of another (clearance) or 0.5 m of one
# (min_separation), none out of battery, every process exiting 0.
name: long_inspection
description: >
  A 107-waypoint power-line inspection (3.2 batteries) for five drones and three pads, under
  15 % link loss, a companion kill -9 and a GCS kill -9.
world: config/world_line.yaml
fleet: config/fleet_line.yaml
policy: default
# Five drones, three pads: the pads are booked in time (docs/planner.md, "Pads"), and idle
# drones rest at their parking stations.
shared_pads: true
# 5x, not 10x: at 10x on two cores a replan of this scene (107 waypoints cut around
# recharges, 5 agents) took 145 ms wall (median; up to 0.7 s) on the GCS's event loop, up
# to 7 s sim without beacons against a 5 s time-out, and the agents dropped out and rejoined
# in a storm (8 of 107 waypoints in 1500 s sim). At 5x the inspection completes.
speedup: 5
time_limit: 3600
invariants:
  clearance: true
  no_image_repeated: true

timeline:
  - at: 0
    name: 15 % loss on every GCS link, before the agents join
    packet_loss: {percent: 15, vehicle: all, link: gcs}
  - name: the whole line, one inspection
    add_task:
      id: line_1
      type: inspect
      waypoints: [[0, -3, 6], [0, 3, 6], [15, 0, 6], [30, 3, 6], [30, -3, 6], [45, 0, 6], [60, -3, 6], [60, 3, 6], [75, 0, 6],
                  [90, 3, 6], [90, -3, 6], [105, 0, 6], [120, -3, 6], [120, 3, 6], [135, 0, 6], [150, 3, 6], [150, -3, 6], [165, 0, 6],
                  [180, -3, 6], [180, 3, 6], [195, 0, 6], [210, 3, 6], [210, -3, 6], [225, 0, 6], [240, -3, 6], [240, 3, 6], [255, 0, 6],
                  [270, 3, 6], [270, -3, 6], [285, 0, 6], [300, -3, 6], [300, 3, 6], [315, 0, 6], [330, 3, 6], [330, -3, 6], [345, 0, 6],
                  [360, -3, 6], [360, 3, 6], [375, 0, 6], [390, 3, 6], [390, -3, 6], [405, 0, 6], [420, -3, 6], [420, 3, 6], [435, 0, 6],
                  [450, 3, 6], [450, -3, 6], [465, 0, 6], [480, -3, 6], [480, 3, 6], [495, 0, 6], [510, 3, 6], [510, -3, 6], [525, 0, 6],
                  [540, -3, 6], [540, 3, 6], [555, 0, 6], [570, 3, 6], [570, -3, 6], [585, 0, 6], [600, -3, 6], [600, 3, 6], [615, 0, 6],
                  [630, 3, 6], [630, -3, 6], [645, 0, 6], [660, -3, 6], [660, 3, 6], [675, 0, 6], [690, 3, 6], [690, -3, 6], [705, 0, 6],
                  [720, -3, 6], [720, 3, 6], [735, 0, 6], [750, 3, 6], [750, -3, 6], [765, 0, 6], [780, -3, 6], [780, 3, 6], [795, 0, 6],
                  [810, 3, 6], [810, -3, 6], [825, 0, 6], [840, -3, 6], [840, 3, 6], [855, 0, 6], [870, 3, 6], [870, -3, 6], [885, 0, 6],
                  [900, -3, 6], [900, 3, 6], [915, 0, 6], [930, 3, 6], [930, -3, 6], [945, 0, 6], [960, -3, 6], [960, 3, 6], [975, 0, 6],
                  [990, 3, 6], [990, -3, 6], [1005, 0, 6], [1020, -3, 6], [1020, 3, 6], [1035, 0, 6], [1050, 3, 6], [1050, -3, 6]]
  - wait_until:
      all:
        - {agent: uav_1, connected: true}
        - {agent: uav_2, connected: true}
        - {agent: uav_3, connected: true}
        - {agent: uav_4, connected: true}
        - {agent: uav_5, connected: true}
    timeout: 120
  - expect: {task: line_1, state: running}
    within: 120
  - name: uav_5 inspects the east end of the line
    wait_until: {agent: uav_5, executing: line_1}
    timeout: 300
  - name: uav_5 takes its first image
    wait_until: {agent: uav_5, log: "[TakeImage] Calling"}
    timeout: 300
  - after: 40
    name: kill -9 uav_5's companion mid-route
    kill_agent: uav_5
  - expect: {agent: uav_5, connected: false}
    within: 15
  - after: 10
    restart_agent: uav_5
  - expect: {agent: uav_5, connected: true}
    within: 60
  - name: a planned recharge done while the inspection goes on
    wait_until:
      all:
        - {task: line_1, state: running}
        - any:
            - {agent: uav_1, log: "RECHARGE FINISHED"}
            - {agent: uav_2, log: "RECHARGE FINISHED"}
            - {agent: uav_3, log: "RECHARGE FINISHED"}
            - {agent: uav_4, log: "RECHARGE FINISHED"}
            - {agent: uav_5, log: "RECHARGE FINISHED"}
    timeout: 1500
  - name: half the line imaged
    wait_until: {task: line_1, waypoints_done: 54}
    timeout: 1500
  - name: kill -9 the GCS mid-inspection
    kill_gcs: true
  - after: 10
    restart_gcs: true
  - name: the inspection and its progress survived the crash
    expect: {task: line_1, waypoints_done: 54}
    within: 15
  - expect:
      all:
        - {agent: uav_1, connected: true}
        - {agent: uav_2, connected: true}
        - {agent: uav_3, connected: true}
        - {agent: uav_4, connected: true}
        - {agent: uav_5, connected: true}
    within: 60
  - wait_until: {task: line_1, state: succeeded}
    timeout: 2400
  - name: every waypoint imaged
    expect: {task: line_1, waypoints_done: 107}
    within: 10
  - name: the drones are down on pads or stations before mission over
    wait_until: {vehicle: all, landed_on: any}
    timeout: 600
  - expect: {vehicle: all, alive: true}
    within: 5
  - mission_over: true
  - wait_until: {process: all, exited: 0}
    timeout: 400
  - expect: {vehicle: all, landed_on: station}
