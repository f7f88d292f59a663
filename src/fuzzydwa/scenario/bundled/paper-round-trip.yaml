name: paper-round-trip
description: "Paper sec. 4.3: another 30 m x 30 m layout, a new static obstacle and four squares shuttling across the route"
map: {size_m: [30, 30], resolution_m: 0.1, border: true}
start: {x: 2.5, y: 27.5, theta_deg: -45}
goal: {x: 27.5, y: 2.5}
obstacles:
  static:
    - rect: [5.0, 21.0, 8.0, 24.0]
    - rect: [2.0, 14.0, 6.0, 16.0]
    - rect: [11.0, 22.5, 14.0, 26.0]
    - rect: [10.0, 13.0, 13.0, 17.0]
    - rect: [17.0, 17.0, 21.0, 19.5]
    - rect: [15.0, 8.0, 18.0, 11.0]
    - rect: [22.0, 11.0, 25.0, 14.0]
    - rect: [8.0, 4.0, 12.0, 7.0]
    - rect: [21.0, 2.5, 23.0, 6.5]
    - disc: [24.5, 22.5, 1.5]
  new:                                  # on the A* route; seen only within 5 m
    - rect: [15.5, 16.1, 16.5, 17.1]
  dynamic:                              # 0.5 m squares shuttling across the route, slower than the robot
    - {shape: square, size_m: 0.25, motion: {type: back_and_forth, a: [9.5, 19.0], b: [9.5, 27.0], speed_mps: 0.5}}
    - {shape: square, size_m: 0.25, motion: {type: back_and_forth, a: [9.0, 20.0], b: [17.0, 20.0], speed_mps: 0.6}}
    - {shape: square, size_m: 0.25, motion: {type: back_and_forth, a: [19.5, 8.5], b: [19.5, 16.0], speed_mps: 0.4}}
    - {shape: square, size_m: 0.25, motion: {type: back_and_forth, a: [19.0, 8.5], b: [28.0, 8.5], speed_mps: 0.5}}
randomize: {start_jitter_m: 0.3, heading_jitter_deg: 10, phase_jitter_s: 10.0}
time_limit_s: 150
seed: 0
