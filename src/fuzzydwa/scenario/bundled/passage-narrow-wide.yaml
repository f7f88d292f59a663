name: passage-narrow-wide
description: "Paper Fig. 2b: a 1.1 m gap on the way to the goal and a 3.7 m gap beside it"
map: {size_m: [20, 16], resolution_m: 0.1, border: true}
start: {x: 6.5, y: 5.0, theta_deg: 45}
goal: {x: 17.0, y: 5.0}
obstacles:
  static:
    - rect: [9.7, 0.0, 10.3, 4.45]    # wall below the narrow gap
    - rect: [9.7, 5.55, 10.3, 6.8]    # narrow gap y 4.45-5.55 (1.1 m; footprint 0.6 m)
    - rect: [9.7, 10.5, 10.3, 16.0]   # wide gap y 6.8-10.5 (3.7 m)
planner_params:
  dwa: {weights: [0.1, 0.8, 0.1]}
randomize: {start_jitter_m: 0.1, heading_jitter_deg: 3}
time_limit_s: 120
seed: 0
