# examples/irsim/rvo.yaml as a fuzzydwa scenario: what fuzzydwa.irsim.world_scenario makes of
# it for seed 0 (positions rounded to mm). IR-SIM's six RVO obstacles (0.3 m discs, |vx|, |vy|
# <= 0.4 m/s) are ORCA people (world/crowd.py: CrowdNav's ORCA human, sees the robot) from
# IR-SIM's placement to the goal IR-SIM first draws for each, at 0.4 m/s; IR-SIM's `wander`
# draws a new goal on arrival, an ORCA person stays at its goal. The two boxes are `new`, the
# map unknown as in IR-SIM; lidar perception; no back-up in the recovery (the robot cannot
# reverse, vel_min v = 0). Each seed has its own layout in IR-SIM: `fuzzydwa irsim
# examples/irsim/rvo.yaml --simulator fuzzydwa` runs seed N on IR-SIM's layout for N; this
# file is seed 0's, for `fuzzydwa run examples/irsim/rvo-fuzzydwa.yaml --planner dwa`.
name: irsim-rvo
description: IR-SIM's rvo world (examples/irsim/rvo.yaml) as IR-SIM lays it out for seed 0; ORCA people.
seed: 0
map:
  size_m: [12.0, 12.0]
  resolution_m: 0.1
  origin_xy_m: [0.0, 0.0]
  border: false
robot: {radius_m: 0.25, v_min_mps: 0.0, v_max_mps: 1.0, w_max_radps: 1.0, a_v_mps2: 1.0, a_w_radps2: 2.0}
window: {dt_s: 0.1, horizon_s: 2.0, goal_tolerance_m: 0.3}
realism: {preset: ideal, perception: lidar, lidar: rplidar-a2}
sensor: {range_m: 6.0}
recovery:
  behaviours: [rotate, replan, wait]
start: {x: 1.0, y: 1.0, theta_deg: 44.98}
goal: {x: 11.0, y: 11.0}
time_limit_s: 100.0
obstacles:
  new:
  - rect: [2.5, 6.5, 3.5, 7.5]
  - rect: [7.5, 2.5, 8.5, 3.5]
  dynamic:
  - shape: disc
    size_m: 0.3
    name: obstacle_1
    motion:
      type: orca
      start: [6.822, 4.619]
      goal: [5.147, 6.429]
      v_pref_mps: 0.4
  - shape: disc
    size_m: 0.3
    name: obstacle_2
    motion:
      type: orca
      start: [3.099, 7.88]
      goal: [6.566, 5.027]
      v_pref_mps: 0.4
  - shape: disc
    size_m: 0.3
    name: obstacle_3
    motion:
      type: orca
      start: [6.64, 7.377]
      goal: [8.342, 4.363]
      v_pref_mps: 0.4
  - shape: disc
    size_m: 0.3
    name: obstacle_4
    motion:
      type: orca
      start: [8.61, 7.895]
      goal: [3.504, 7.996]
      v_pref_mps: 0.4
  - shape: disc
    size_m: 0.3
    name: obstacle_5
    motion:
      type: orca
      start: [8.144, 3.202]
      goal: [4.436, 8.259]
      v_pref_mps: 0.4
  - shape: disc
    size_m: 0.3
    name: obstacle_6
    motion:
      type: orca
      start: [4.054, 8.179]
      goal: [5.017, 3.902]
      v_pref_mps: 0.4
