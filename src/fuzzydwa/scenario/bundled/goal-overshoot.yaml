name: goal-overshoot
description: "Paper Fig. 2c: a goal 0.9 m in front of a wall; a robot that keeps its speed turns away and circles"
map: {size_m: [20, 20], resolution_m: 0.1, border: true}
start: {x: 3.0, y: 10.0, theta_deg: 0}
goal: {x: 15.0, y: 10.0}
obstacles:
  static:
    - rect: [15.9, 6.0, 16.5, 14.0]   # wall behind the goal: reaching it needs slowing down
planner_params:
  dwa: {weights: [0.1, 0.1, 0.8]}
randomize: {start_jitter_m: 0.1, heading_jitter_deg: 3}
time_limit_s: 90
seed: 0
