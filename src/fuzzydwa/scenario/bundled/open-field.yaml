name: open-field
description: "15 m x 15 m field of known pillars and one robot crossing it diagonally (no moving obstacles)"
map: {size_m: [15, 15], resolution_m: 0.1, border: true}
start: {x: 1.5, y: 1.5, theta_deg: 45}
goal: {x: 13.5, y: 13.5}
obstacles:
  static:
    - disc: [4.0, 3.0, 0.5]
    - disc: [6.5, 7.5, 0.6]
    - disc: [3.0, 9.0, 0.5]
    - disc: [10.0, 5.0, 0.7]
    - disc: [11.0, 11.0, 0.5]
    - rect: [7.5, 10.5, 8.5, 12.5]
randomize: {start_jitter_m: 0.2, heading_jitter_deg: 10}
time_limit_s: 80
seed: 0
