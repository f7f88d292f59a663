# Held-out moving-obstacle campaign: worlds and seeds of the acceptance campaign's kind
# (dynamic.yaml) that no default was chosen on: 40 other random worlds (generator seed 99),
# seeds 7-9, the paper scenarios with seeds 10-19, the same ROS and Moving AI maps with seeds
# 7-9. fuzzy-dwa as it comes and without its detours round the lanes:
#   fuzzydwa bench examples/campaigns/dynamic-holdout.yaml --db holdout.sqlite --workers 2
# Paths are relative to this file.
name: dynamic-holdout
description: held-out moving-obstacle worlds and seeds (dynamic.yaml kind), fuzzy-dwa with and without detours
seeds: [7, 8, 9]
planners:
  - fuzzy-dwa
  - {name: fuzzy-dwa, label: no-detours, params: {lane_detour_ratio: 0}}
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
