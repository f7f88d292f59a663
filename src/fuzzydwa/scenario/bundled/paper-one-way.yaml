name: paper-one-way
description: "Paper sec. 4.2: 30 m x 30 m indoor map, new static obstacles on the route, squares crossing it one way at 1 m/s"
map: {size_m: [30, 30], resolution_m: 0.1, border: true}
start: {x: 2.5, y: 2.5, theta_deg: 45}
goal: {x: 27.0, y: 26.5}
obstacles:
  static:
    - rect: [6.0, 4.0, 9.0, 7.0]
    - rect: [3.5, 11.0, 7.0, 13.0]
    - rect: [12.0, 9.0, 15.0, 12.0]
    - rect: [10.0, 16.0, 12.0, 21.0]
    - rect: [17.0, 14.0, 20.0, 17.0]
    - rect: [20.0, 5.0, 23.0, 9.0]
    - rect: [15.5, 22.0, 18.5, 25.0]
    - rect: [23.0, 18.0, 26.0, 21.0]
    - disc: [7.5, 23.5, 1.2]
    - disc: [25.5, 12.5, 1.0]
  new:                                  # on the A* route; seen only within 5 m
    - rect: [10.8, 12.6, 11.8, 13.6]
    - rect: [19.3, 21.0, 20.3, 22.0]
  dynamic:                              # 0.5 m squares crossing the route one way at 1 m/s
    - {shape: square, size_m: 0.25, motion: {type: constant_velocity, start: [9.7, 26.4], velocity_mps: [0.0, -1.0]}}
    - {shape: square, size_m: 0.25, motion: {type: constant_velocity, start: [40.5, 17.5], velocity_mps: [-1.0, 0.0]}}
    - {shape: square, size_m: 0.25, motion: {type: constant_velocity, start: [-16.0, 25.5], velocity_mps: [1.0, 0.0]}}
randomize: {start_jitter_m: 0.3, heading_jitter_deg: 10, phase_jitter_s: 4.0}
time_limit_s: 150
seed: 0
