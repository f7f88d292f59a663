# fuzzy-dwa's lane gap (lane_gap_m: how close a rollout's end may come to where a moving
# obstacle has been before the lane penalty starts) on the large development worlds of
# dynamic-dev-large.yaml (the same sources, seeds and obstacles; not the acceptance campaign).
# 3,192 runs, about 6 min on 2 cores:
#   fuzzydwa bench examples/campaigns/lane-gap.yaml --db lane-gap.sqlite --workers 2
#   fuzzydwa report lane-gap.sqlite --out out/lane-gap --baseline gap-0.5
name: lane-gap
description: fuzzy-dwa's lane gap on 150 random worlds and two ROS maps with moving obstacles
seeds: [20, 21, 22]
planners:
  - {name: fuzzy-dwa, label: gap-0.5, params: {lane_gap_m: 0.5}}
  - {name: fuzzy-dwa, label: gap-0.6, params: {lane_gap_m: 0.6}}
  - {name: fuzzy-dwa, label: gap-0.75, params: {lane_gap_m: 0.75}}
  - {name: fuzzy-dwa, label: gap-1.0, params: {lane_gap_m: 1.0}}
  - {name: fuzzy-dwa, label: gap-1.25, params: {lane_gap_m: 1.25}}
  - {name: fuzzy-dwa, label: gap-1.5, params: {lane_gap_m: 1.5}}
  - {name: fuzzy-dwa, label: gap-2.0, params: {lane_gap_m: 2.0}}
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
