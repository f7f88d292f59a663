# Realism 'typical' with one of its imperfections removed at a time, and the lidar alone, on
# development worlds (the random source of dynamic-dev.yaml: 50 worlds of seed 7, episode
# seeds 10 and 11), fuzzy-dwa only:
#   fuzzydwa bench examples/campaigns/typical-minus-one.yaml --db tmo.sqlite --workers 2
#   python benchmarks/realism_table.py tmo.sqlite
# docs/performance.md, Realism, "Fourth pass".
name: typical-minus-one
description: realism typical with one imperfection removed at a time, fuzzy-dwa on development worlds
seeds: [10, 11]
planners: [fuzzy-dwa]
sources:
  - type: random
    name: ideal
    realism: ideal
    worlds: 50
    seed: 7
    size_m: [15, 15]
    density: 0.06
    dynamic: 4
    dynamic_speed_mps: [0.2, 0.8]
    min_separation_m: 9
    time_limit_s: 90
  - type: random
    name: typical
    realism: typical
    worlds: 50
    seed: 7
    size_m: [15, 15]
    density: 0.06
    dynamic: 4
    dynamic_speed_mps: [0.2, 0.8]
    min_separation_m: 9
    time_limit_s: 90
  - type: random
    name: no-lidar
    realism: {preset: typical, perception: tracked}
    worlds: 50
    seed: 7
    size_m: [15, 15]
    density: 0.06
    dynamic: 4
    dynamic_speed_mps: [0.2, 0.8]
    min_separation_m: 9
    time_limit_s: 90
  - type: random
    name: no-latency
    realism: {preset: typical, latency_s: 0}
    worlds: 50
    seed: 7
    size_m: [15, 15]
    density: 0.06
    dynamic: 4
    dynamic_speed_mps: [0.2, 0.8]
    min_separation_m: 9
    time_limit_s: 90
  - type: random
    name: no-pose
    realism: {preset: typical, pose_noise_m: 0, heading_noise_rad: 0, drift_per_m: 0, drift_per_rad: 0}
    worlds: 50
    seed: 7
    size_m: [15, 15]
    density: 0.06
    dynamic: 4
    dynamic_speed_mps: [0.2, 0.8]
    min_separation_m: 9
    time_limit_s: 90
  - type: random
    name: no-lag
    realism: {preset: typical, tau_v_s: 0, tau_w_s: 0, velocity_noise: 0}
    worlds: 50
    seed: 7
    size_m: [15, 15]
    density: 0.06
    dynamic: 4
    dynamic_speed_mps: [0.2, 0.8]
    min_separation_m: 9
    time_limit_s: 90
  - type: random
    name: no-loss
    realism: {preset: typical, data_loss: 0, lidar_dropout: 0}
    worlds: 50
    seed: 7
    size_m: [15, 15]
    density: 0.06
    dynamic: 4
    dynamic_speed_mps: [0.2, 0.8]
    min_separation_m: 9
    time_limit_s: 90
  - type: random
    name: lidar-only
    realism: {perception: lidar, lidar: rplidar-a2, lidar_dropout: 0.01, fov_deg: 270}
    worlds: 50
    seed: 7
    size_m: [15, 15]
    density: 0.06
    dynamic: 4
    dynamic_speed_mps: [0.2, 0.8]
    min_separation_m: 9
    time_limit_s: 90
