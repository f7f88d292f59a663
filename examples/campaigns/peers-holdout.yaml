# dynamic-holdout.yaml with Nav2's MPPI beside the paper planners (issue 25): the held-out
# moving-obstacle worlds and seeds no default was chosen on.
#   fuzzydwa bench examples/campaigns/peers-holdout.yaml --db peers-holdout.sqlite --workers 2
#   fuzzydwa report peers-holdout.sqlite --out out/peers-holdout --baseline mppi
# Paths are relative to this file.
name: peers-holdout
description: held-out moving-obstacle worlds and seeds x mppi, fuzzy-dwa, astar-dwa, dwa
seeds: [7, 8, 9]
planners: [mppi, fuzzy-dwa, astar-dwa, dwa]
sources:
  - type: random
    worlds: 40
    seed: 99
    size_m: [15, 15]
    density: 0.06
    dynamic: 4
    dynamic_speed_mps: [0.2, 0.8]
    min_separation_m: 9
    time_limit_s: 90
  - type: scenario
    refs: [paper-one-way, paper-round-trip]
    seeds: [10, 11, 12, 13, 14, 15, 16, 17, 18, 19]
  - type: ros
    maps:
      - ../../../shared/data/ros_maps/turtlebot3_world/map.yaml
      - ../../../shared/data/ros_maps/nav2_depot/depot.yaml
    dynamic: 3
    dynamic_speed_mps: [0.2, 0.6]
    min_separation_m: 4
    time_limit_s: 90
  - type: movingai
    maps:
      - ../../../shared/data/movingai/maps/arena.map
      - ../../../shared/data/movingai/maps/den312d.map
    dynamic: 2
    dynamic_speed_mps: [0.2, 0.6]
    min_separation_m: 8
    max_separation_m: 20
    time_limit_s: 90
