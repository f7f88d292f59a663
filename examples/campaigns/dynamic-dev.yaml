# Development campaign for the moving-obstacle safety parameters (not the acceptance campaign:
# other random worlds, other seeds). It chose fuzzy-dwa's rest horizon (without lane memory, as
# it was chosen), then its lane penalty (without patience) and then the lanes' patience
# (docs/design.md, Safety), all of them without the detours round the lanes, which came after
# (`lane_detour_ratio: 0`); `detours` is the default planner, with them:
#   fuzzydwa bench examples/campaigns/dynamic-dev.yaml --db dev.sqlite --workers 2
#   fuzzydwa report dev.sqlite --out out/dev
name: dynamic-dev
description: fuzzy-dwa's rest horizon, lane penalty, lanes' patience and detours on random worlds and ROS maps with moving obstacles
seeds: [10, 11, 12]
planners:
  - {name: fuzzy-dwa, label: rest-0,
     params: {rest_horizon_s: 0, lane_penalty: 0, lane_detour_ratio: 0}}
  - {name: fuzzy-dwa, label: rest-4,
     params: {rest_horizon_s: 4, lane_penalty: 0, lane_detour_ratio: 0}}
  - {name: fuzzy-dwa, label: rest-6,
     params: {rest_horizon_s: 6, lane_penalty: 0, lane_detour_ratio: 0}}
  - {name: fuzzy-dwa, label: rest-8,
     params: {rest_horizon_s: 8, lane_penalty: 0, lane_detour_ratio: 0}}
  - {name: fuzzy-dwa, label: rest-10,
     params: {rest_horizon_s: 10, lane_penalty: 0, lane_detour_ratio: 0}}
  - {name: fuzzy-dwa, label: lanes-0.3,
     params: {lane_penalty: 0.3, lane_patience_s: .inf, lane_detour_ratio: 0}}
  - {name: fuzzy-dwa, label: lanes-0.5, params: {lane_patience_s: .inf, lane_detour_ratio: 0}}
  - {name: fuzzy-dwa, label: lanes-0.8,
     params: {lane_penalty: 0.8, lane_patience_s: .inf, lane_detour_ratio: 0}}
  - {name: fuzzy-dwa, label: patience-3, params: {lane_patience_s: 3, lane_detour_ratio: 0}}
  - {name: fuzzy-dwa, label: patience-5, params: {lane_detour_ratio: 0}}
  - {name: fuzzy-dwa, label: patience-8, params: {lane_patience_s: 8, lane_detour_ratio: 0}}
  - {name: fuzzy-dwa, label: patience-10, params: {lane_patience_s: 10, lane_detour_ratio: 0}}
  - {name: fuzzy-dwa, label: detours}
sources:
  - type: random
    worlds: 50
    seed: 7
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
