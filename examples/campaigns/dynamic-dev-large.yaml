# A larger development campaign for moving obstacles (the safety issue), to tell signal from
# run-to-run spread: 150 random worlds and the two ROS maps, 3 seeds, 456 runs per label (about
# 50 s on two cores), fuzzy-dwa with and without its detours round the lanes. Not the
# acceptance campaign (dynamic.yaml) and not dynamic-dev.yaml's worlds.
#   fuzzydwa bench examples/campaigns/dynamic-dev-large.yaml --db dev-large.sqlite --workers 2
# Paths are relative to this file (the shared data lies beside the checkout).
name: dynamic-dev-large
description: fuzzy-dwa with and without detours on 150 random worlds and two ROS maps with moving obstacles, 3 seeds
seeds: [20, 21, 22]
planners:
  - fuzzy-dwa
  - {name: fuzzy-dwa, label: no-detours, params: {lane_detour_ratio: 0}}
sources:
  - type: random
    worlds: 150
    seed: 31
    size_m: [15, 15]
    density: 0.06
    dynamic: 4
    dynamic_speed_mps: [0.2, 0.8]
    min_separation_m: 9
    time_limit_s: 90
  - type: ros
    maps:
      - ../../../shared/data/ros_maps/turtlebot3_world/map.yaml
      - ../../../shared/data/ros_maps/nav2_depot/depot.yaml
    dynamic: 3
    dynamic_speed_mps: [0.2, 0.6]
    min_separation_m: 4
    time_limit_s: 90
