# fuzzy-dwa's anticipation (the crowd setting's ranking of samples whose straight way on meets a
# predicted mover, off by default) under realism 'typical', on development worlds (the random
# source and ROS maps of dynamic-dev.yaml, episode seeds 10 and 11):
#   fuzzydwa bench examples/campaigns/realism-anticipation.yaml --db ant.sqlite --workers 2
#   python benchmarks/realism_table.py ant.sqlite
# docs/performance.md, Realism, "Fourth pass": it did not lower the runs with a collision, so
# it stays off by default.
name: realism-anticipation
description: fuzzy-dwa's anticipation under realism typical on development worlds
seeds: [10, 11]
realism: typical
planners:
  - fuzzy-dwa
  - {name: fuzzy-dwa, label: ant3, params: {anticipation_s: 3, anticipation_penalty: 0.5, anticipation_growth_mps: 0.1}}
  - {name: fuzzy-dwa, label: ant5, params: {anticipation_s: 5, anticipation_penalty: 0.9, anticipation_growth_mps: 0.2}}
  - {name: fuzzy-dwa, label: ant8, params: {anticipation_s: 8, anticipation_penalty: 0.9, anticipation_growth_mps: 0.2}}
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
