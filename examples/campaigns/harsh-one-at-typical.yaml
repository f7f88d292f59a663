# Realism 'harsh' with one of its imperfections set to typical's value at a time, on
# development worlds (30 random worlds of seed 7, episode seeds 10 and 11), fuzzy-dwa only:
#   fuzzydwa bench examples/campaigns/harsh-one-at-typical.yaml --db hot.sqlite --workers 2
#   python benchmarks/realism_table.py hot.sqlite
# docs/performance.md, Realism, "Fourth pass".
name: harsh-one-at-typical
description: realism harsh with one imperfection at typical value at a time, fuzzy-dwa on development worlds
seeds: [10, 11]
planners: [fuzzy-dwa]
sources:
  - type: random
    name: harsh
    realism: harsh
    worlds: 30
    seed: 7
    size_m: [15, 15]
    density: 0.06
    dynamic: 4
    dynamic_speed_mps: [0.2, 0.8]
    min_separation_m: 9
    time_limit_s: 90
  - type: random
    name: accel1
    realism: {preset: harsh, base_accel_scale: 1.0}
    worlds: 30
    seed: 7
    size_m: [15, 15]
    density: 0.06
    dynamic: 4
    dynamic_speed_mps: [0.2, 0.8]
    min_separation_m: 9
    time_limit_s: 90
  - type: random
    name: lag-typ
    realism: {preset: harsh, tau_v_s: 0.05, tau_w_s: 0.05}
    worlds: 30
    seed: 7
    size_m: [15, 15]
    density: 0.06
    dynamic: 4
    dynamic_speed_mps: [0.2, 0.8]
    min_separation_m: 9
    time_limit_s: 90
  - type: random
    name: lat-typ
    realism: {preset: harsh, latency_s: 0.1}
    worlds: 30
    seed: 7
    size_m: [15, 15]
    density: 0.06
    dynamic: 4
    dynamic_speed_mps: [0.2, 0.8]
    min_separation_m: 9
    time_limit_s: 90
  - type: random
    name: pose-typ
    realism: {preset: harsh, pose_noise_m: 0.03, heading_noise_rad: 0.02, drift_per_m: 0.01, drift_per_rad: 0.005, correction_s: 1.0, max_drift_m: 0.05}
    worlds: 30
    seed: 7
    size_m: [15, 15]
    density: 0.06
    dynamic: 4
    dynamic_speed_mps: [0.2, 0.8]
    min_separation_m: 9
    time_limit_s: 90
  - type: random
    name: lidar-typ
    realism: {preset: harsh, lidar_dropout: 0.01, data_loss: 0.02}
    worlds: 30
    seed: 7
    size_m: [15, 15]
    density: 0.06
    dynamic: 4
    dynamic_speed_mps: [0.2, 0.8]
    min_separation_m: 9
    time_limit_s: 90
