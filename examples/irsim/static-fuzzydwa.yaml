# examples/irsim/static.yaml as a fuzzydwa scenario, to compare our simulator with IR-SIM on
# the same layout (docs/performance.md, "ROS 2 and IR-SIM"). IR-SIM's robot: a 0.25 m disc,
# v in [0, 1] m/s, |w| <= 1 rad/s, accelerations 1 m/s^2 and 2 rad/s^2, 0.1 s steps, goal
# within 0.3 m, 100 s (1000 steps); the controller's 2 s horizon (fuzzydwa.irsim's default).
# The map starts unknown as in IR-SIM: every obstacle is `new` and `perception: lidar` finds
# it (rplidar-a2: 360 deg, sigma 0.02 m as IR-SIM's lidar, but 800 beams to 12 m where
# IR-SIM's has 360 to 6 m). IR-SIM's 45-degree bar (4.0 x 0.4 m at (4, 5), 0.785 rad) and its
# triangle are rasterised to 0.1 m cells (a cell is in when its centre is inside the shape),
# one rect per row; the boxes and the disc are exact. No wall border: IR-SIM's world has none.
# IR-SIM's robot cannot reverse (vel_min v = 0), so the recovery layer has no back-up, as the
# IR-SIM behaviours have none there (fuzzydwa.irsim.reverse_limited). This is what
# fuzzydwa.irsim.world_scenario makes of static.yaml (tests/test_irsim.py checks it).
name: irsim-static
description: IR-SIM's static example layout (examples/irsim/static.yaml), map unknown, lidar.
map:
  size_m: [12, 12]
  resolution_m: 0.1
  border: false
robot:
  radius_m: 0.25
  v_min_mps: 0
  v_max_mps: 1.0
  w_max_radps: 1.0
  a_v_mps2: 1.0
  a_w_radps2: 2.0
window:
  dt_s: 0.1
  horizon_s: 2.0
  goal_tolerance_m: 0.3
realism: {preset: ideal, perception: lidar, lidar: rplidar-a2}
sensor: {range_m: 6}  # IR-SIM lidar range_max (the range sensor of realism: ideal)
start: {x: 1, y: 1, theta_deg: 44.98}
goal: {x: 11, y: 11}
time_limit_s: 100
recovery: {behaviours: [rotate, replan, wait]}
obstacles:
  new:
    - rect: [6.9, 6.4, 8.1, 7.6]
    - rect: [5.0, 8.5, 6.0, 9.5]
    - disc: [8.5, 4.5, 0.5]
    # bar: 30 rows
    - rect: [2.6, 3.5, 2.8, 3.6]
    - rect: [2.5, 3.6, 2.9, 3.7]
    - rect: [2.5, 3.7, 3.0, 3.8]
    - rect: [2.6, 3.8, 3.1, 3.9]
    - rect: [2.7, 3.9, 3.2, 4.0]
    - rect: [2.8, 4.0, 3.3, 4.1]
    - rect: [2.9, 4.1, 3.4, 4.2]
    - rect: [3.0, 4.2, 3.5, 4.3]
    - rect: [3.1, 4.3, 3.6, 4.4]
    - rect: [3.2, 4.4, 3.7, 4.5]
    - rect: [3.3, 4.5, 3.8, 4.6]
    - rect: [3.4, 4.6, 3.9, 4.7]
    - rect: [3.5, 4.7, 4.0, 4.8]
    - rect: [3.6, 4.8, 4.1, 4.9]
    - rect: [3.7, 4.9, 4.2, 5.0]
    - rect: [3.8, 5.0, 4.3, 5.1]
    - rect: [3.9, 5.1, 4.4, 5.2]
    - rect: [4.0, 5.2, 4.5, 5.3]
    - rect: [4.1, 5.3, 4.6, 5.4]
    - rect: [4.2, 5.4, 4.7, 5.5]
    - rect: [4.3, 5.5, 4.8, 5.6]
    - rect: [4.4, 5.6, 4.9, 5.7]
    - rect: [4.5, 5.7, 5.0, 5.8]
    - rect: [4.6, 5.8, 5.1, 5.9]
    - rect: [4.7, 5.9, 5.2, 6.0]
    - rect: [4.8, 6.0, 5.3, 6.1]
    - rect: [4.9, 6.1, 5.4, 6.2]
    - rect: [5.0, 6.2, 5.5, 6.3]
    - rect: [5.1, 6.3, 5.5, 6.4]
    - rect: [5.2, 6.4, 5.4, 6.5]
    # tri: 14 rows
    - rect: [3.4, 8.0, 3.5, 8.1]
    - rect: [3.2, 8.1, 3.5, 8.2]
    - rect: [3.0, 8.2, 3.5, 8.3]
    - rect: [2.8, 8.3, 3.5, 8.4]
    - rect: [2.6, 8.4, 3.5, 8.5]
    - rect: [2.6, 8.5, 3.5, 8.6]
    - rect: [2.6, 8.6, 3.5, 8.7]
    - rect: [2.7, 8.7, 3.5, 8.8]
    - rect: [2.8, 8.8, 3.5, 8.9]
    - rect: [3.0, 8.9, 3.5, 9.0]
    - rect: [3.1, 9.0, 3.5, 9.1]
    - rect: [3.1, 9.1, 3.5, 9.2]
    - rect: [3.2, 9.2, 3.5, 9.3]
    - rect: [3.3, 9.3, 3.5, 9.4]
