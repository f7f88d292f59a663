name: corridor-crossing
description: "20 m x 10 m hall: known boxes, one unseen box on the way and two shuttling obstacles"
map: {size_m: [20, 10], resolution_m: 0.1, border: true}
start: {x: 1.5, y: 5.0, theta_deg: 0}
goal: {x: 18.5, y: 5.0}
obstacles:
  static:
    - rect: [5.0, 0.0, 5.6, 3.5]
    - rect: [5.0, 6.5, 5.6, 10.0]
    - disc: [9.0, 7.5, 0.6]
    - rect: [14.0, 0.0, 14.6, 2.5]
  new:
    - rect: [11.0, 4.2, 11.6, 5.8]
  dynamic:
    - {shape: square, size_m: 0.25, motion: {type: back_and_forth, a: [8.0, 1.0], b: [8.0, 9.0], speed_mps: 0.6}}
    - {shape: disc, size_m: 0.3, motion: {type: back_and_forth, a: [16.0, 9.0], b: [16.0, 1.0], speed_mps: 0.5}}
randomize: {start_jitter_m: 0.2, heading_jitter_deg: 5, phase_jitter_s: 4.0}
time_limit_s: 90
seed: 0
