name: trap-c
description: "Paper Fig. 2a: a C-shaped trap opening toward the start on the straight line to the goal"
map: {size_m: [20, 20], resolution_m: 0.1, border: true}
start: {x: 3.0, y: 10.0, theta_deg: 0}
goal: {x: 17.0, y: 10.0}
obstacles:
  static:
    - rect: [11.0, 6.0, 11.6, 14.0]   # back of the C, across the straight line
    - rect: [7.5, 13.4, 11.6, 14.0]   # upper arm
    - rect: [7.5, 6.0, 11.6, 6.6]     # lower arm
planner_params:
  dwa: {weights: [0.8, 0.1, 0.1]}
randomize: {start_jitter_m: 0.2, heading_jitter_deg: 5}
time_limit_s: 90
seed: 0
