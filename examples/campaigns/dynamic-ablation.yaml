# What each safety step gives fuzzy-dwa on the acceptance campaign's worlds (dynamic.yaml):
#   fuzzydwa bench examples/campaigns/dynamic-ablation.yaml --db ablation.sqlite --workers 2
name: dynamic-ablation
description: fuzzy-dwa with and without the history predictor, the rest horizon, lane memory, its patience and the detours round lanes
seeds: [0, 1, 2]
planners:
  - {name: fuzzy-dwa, label: cv-rest-0, params: {prediction: constant-velocity, rest_horizon_s: 0,
                                                 lane_penalty: 0, lane_detour_ratio: 0}}
  - {name: fuzzy-dwa, label: cv-rest-6,
     params: {prediction: constant-velocity, lane_penalty: 0, lane_detour_ratio: 0}}
  - {name: fuzzy-dwa, label: history-rest-0,
     params: {rest_horizon_s: 0, lane_penalty: 0, lane_detour_ratio: 0}}
  - {name: fuzzy-dwa, label: history-rest-6, params: {lane_penalty: 0, lane_detour_ratio: 0}}
  - {name: fuzzy-dwa, label: history-rest-6-lanes,
     params: {lane_patience_s: .inf, lane_detour_ratio: 0}}
  - {name: fuzzy-dwa, label: history-rest-6-lanes-patience, params: {lane_detour_ratio: 0}}
  - {name: fuzzy-dwa, label: history-rest-6-lanes-patience-detours}
  # the detours without the lane memory: round the sensed obstacles' way ahead alone
  - {name: fuzzy-dwa, label: history-rest-6-detours, params: {lane_penalty: 0}}
  - {name: fuzzy-dwa, label: cv-rest-0-detours,
     params: {prediction: constant-velocity, rest_horizon_s: 0, lane_penalty: 0}}
sources:
  - type: random
    worlds: 20
    size_m: [15, 15]
    density: 0.06
    dynamic: 4
    dynamic_speed_mps: [0.2, 0.8]
    min_separation_m: 9
    time_limit_s: 90
  - type: scenario
    refs: [paper-one-way, paper-round-trip]
    seeds: 10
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
