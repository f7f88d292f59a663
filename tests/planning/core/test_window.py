"""The dynamic window: sampling Vs ∩ Vd, rollouts, clearance along rollouts, admissibility."""

from __future__ import annotations

import math

import numpy as np
import pytest
from braking_oracle import (
    admissible_mask,
    continuation_clearance,
    continuation_steps,
    evasive_clearance,
    evasive_steps,
    judged,
)

from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.planning.core.window import (
    brake_command,
    clearance_along,
    continuation_check,
    evaluate_window,
    evasion_check,
    rollout,
    sample_window,
)
from fuzzydwa.world.grid import from_array
from fuzzydwa.world.obstacles import shape_distance
from fuzzydwa.world.world import ObstacleState

TOL = 1e-9


def _window_bounds(velocity, robot, window):
    v, w = velocity
    dt = window.dt_s
    return (max(robot.v_min_mps, v - robot.a_v_mps2 * dt),
            min(robot.v_max_mps, v + robot.a_v_mps2 * dt),
            max(-robot.w_max_radps, w - robot.a_w_radps2 * dt),
            min(robot.w_max_radps, w + robot.a_w_radps2 * dt))


def _check_axis(vals, lo, hi, res):
    vals = np.unique(np.round(vals, 12))
    assert vals[0] == pytest.approx(lo, abs=TOL)
    assert vals[-1] == pytest.approx(hi, abs=TOL)
    assert np.all(vals >= lo - TOL) and np.all(vals <= hi + TOL)
    gaps = np.diff(vals)
    if len(gaps):
        # Resolution spacing from the low edge; only the last gap (to the high edge) is shorter.
        np.testing.assert_allclose(gaps[:-1], res, atol=1e-9)
        assert 0 < gaps[-1] <= res + 1e-9
    expected_n = math.floor((hi - lo) / res + 1e-6) + 1
    if hi - (lo + (expected_n - 1) * res) > 1e-6:
        expected_n += 1
    assert len(vals) == expected_n


def test_default_window_is_5_by_11_at_cruise():
    robot, window = RobotConfig(), WindowConfig()
    cmds = sample_window((0.5, 0.0), robot, window)
    assert cmds.shape == (55, 2)
    grid = cmds.reshape(5, 11, 2)  # v-major order
    np.testing.assert_allclose(grid[:, 0, 0], [0.48, 0.49, 0.50, 0.51, 0.52], atol=1e-12)
    np.testing.assert_allclose(grid[0, :, 1], np.radians(np.arange(-5, 6)), atol=1e-12)
    assert np.all(grid[:, :, 0] == grid[:, :1, 0])
    assert np.all(grid[:, :, 1] == grid[:1, :, 1])


def test_window_at_rest_and_at_limits():
    robot, window = RobotConfig(), WindowConfig()
    cmds = sample_window((0.0, 0.0), robot, window)
    assert set(np.round(cmds[:, 0], 12)) == {0.0, 0.01, 0.02}
    cmds = sample_window((1.0, robot.w_max_radps), robot, window)
    assert cmds[:, 0].max() == pytest.approx(1.0) and cmds[:, 0].min() == pytest.approx(0.98)
    assert cmds[:, 1].max() == pytest.approx(robot.w_max_radps)
    assert cmds[:, 1].min() == pytest.approx(robot.w_max_radps - robot.a_w_radps2 * 0.1)


@pytest.mark.parametrize("seed", range(12))
def test_samples_respect_limits_and_one_step_reach(seed):
    rng = np.random.default_rng(seed)
    robot = RobotConfig(v_min_mps=float(rng.choice([0.0, -0.2])),
                        v_max_mps=float(rng.uniform(0.5, 1.5)),
                        w_max_radps=float(rng.uniform(0.2, 1.0)),
                        a_v_mps2=float(rng.uniform(0.1, 1.0)),
                        a_w_radps2=float(rng.uniform(0.3, 2.0)))
    window = WindowConfig(dt_s=float(rng.choice([0.05, 0.1, 0.2])),
                          v_resolution_mps=float(rng.choice([0.01, 0.02, 0.03])),
                          w_resolution_radps=float(rng.choice([0.01, 0.0175, 0.03])),
                          max_samples_v=1000, max_samples_w=1000)
    v_c = float(rng.uniform(robot.v_min_mps, robot.v_max_mps))
    w_c = float(rng.uniform(-robot.w_max_radps, robot.w_max_radps))
    cmds = sample_window((v_c, w_c), robot, window)
    v_lo, v_hi, w_lo, w_hi = _window_bounds((v_c, w_c), robot, window)
    _check_axis(cmds[:, 0], v_lo, v_hi, window.v_resolution_mps)
    _check_axis(cmds[:, 1], w_lo, w_hi, window.w_resolution_radps)
    # Vs and Vd, edges included (only rounding slack).
    assert np.all(cmds[:, 0] >= robot.v_min_mps - TOL)
    assert np.all(cmds[:, 0] <= robot.v_max_mps + TOL)
    assert np.all(np.abs(cmds[:, 1]) <= robot.w_max_radps + TOL)
    assert np.all(np.abs(cmds[:, 0] - v_c) <= robot.a_v_mps2 * window.dt_s + TOL)
    assert np.all(np.abs(cmds[:, 1] - w_c) <= robot.a_w_radps2 * window.dt_s + TOL)
    # A full Cartesian product, no duplicates.
    nv = len(np.unique(np.round(cmds[:, 0], 12)))
    nw = len(np.unique(np.round(cmds[:, 1], 12)))
    assert len(cmds) == nv * nw
    assert len(np.unique(np.round(cmds, 12), axis=0)) == len(cmds)


def test_sample_caps_thin_the_grid_evenly():
    robot = RobotConfig(a_v_mps2=5.0, a_w_radps2=20.0, w_max_radps=2.0)
    window = WindowConfig(max_samples_v=7, max_samples_w=9)
    cmds = sample_window((0.5, 0.0), robot, window)
    assert cmds.shape == (63, 2)
    vs = np.unique(cmds[:, 0])
    np.testing.assert_allclose(vs, np.linspace(0.0, 1.0, 7))
    ws = np.unique(cmds[:, 1])
    np.testing.assert_allclose(ws, np.linspace(-2.0, 2.0, 9))


# ---------------------------------------------------------------------------------------------
# Rollout
# ---------------------------------------------------------------------------------------------

def _euler(pose, v, w, dt, steps):
    x, y, th = pose
    out = []
    for _ in range(steps):
        x = x + v * math.cos(th) * dt
        y = y + v * math.sin(th) * dt
        th = th + w * dt
        out.append((x, y, th))
    return np.array(out)


def test_rollout_equals_plain_euler_loop():
    rng = np.random.default_rng(3)
    cmds = np.stack([rng.uniform(-0.5, 1.5, 40), rng.uniform(-1.0, 1.0, 40)], axis=1)
    pose = (1.3, -0.7, 2.1)
    rolls = rollout(pose, cmds, 0.1, 30)
    assert rolls.shape == (40, 30, 3)
    for i, (v, w) in enumerate(cmds):
        np.testing.assert_allclose(rolls[i], _euler(pose, v, w, 0.1, 30), rtol=0, atol=1e-12)


def test_rollout_straight_and_circle():
    rolls = rollout((0.0, 0.0, 0.0), np.array([[1.0, 0.0], [0.0, 1.0]]), 0.5, 4)
    np.testing.assert_allclose(rolls[0, :, 0], [0.5, 1.0, 1.5, 2.0])
    np.testing.assert_allclose(rolls[0, :, 1:], 0.0)
    # Turning in place: position fixed, heading grows by w dt per step.
    np.testing.assert_allclose(rolls[1, :, :2], 0.0)
    np.testing.assert_allclose(rolls[1, :, 2], [0.5, 1.0, 1.5, 2.0])


# ---------------------------------------------------------------------------------------------
# Clearance along rollouts
# ---------------------------------------------------------------------------------------------

def _random_world(rng, n_obstacles):
    occ = np.zeros((60, 70), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    for _ in range(6):
        x0, y0 = rng.integers(1, 60), rng.integers(1, 50)
        occ[y0:y0 + rng.integers(1, 8), x0:x0 + rng.integers(1, 8)] = True
    grid = from_array(occ, 0.1, (-1.0, 2.0))
    k = n_obstacles
    obstacles = ObstacleState(
        position=np.column_stack([rng.uniform(-1.0, 6.0, k), rng.uniform(2.0, 8.0, k)]),
        velocity=rng.uniform(-1.0, 1.0, (k, 2)),
        size=rng.uniform(0.1, 0.5, k),
        is_square=rng.random(k) < 0.5,
        index=np.arange(k),
    )
    return grid, obstacles


def _reference_clearance(rolls, field, obstacles, times, radius, predict):
    b, t, _ = rolls.shape
    ms = np.full(b, np.inf)
    md = np.full(b, np.inf)
    first = np.full(b, t)
    for i in range(b):
        for j in range(t):
            x, y = rolls[i, j, 0], rolls[i, j, 1]
            s = float(field.lookup(np.array([x, y]))) - radius
            d = math.inf
            for q in range(len(obstacles)):
                c = obstacles.position[q] + (obstacles.velocity[q] * times[j] if predict else 0.0)
                e = float(shape_distance(x, y, c[0], c[1], obstacles.size[q],
                                         obstacles.is_square[q])) - radius
                d = min(d, e)
            ms[i] = min(ms[i], s)
            md[i] = min(md[i], d)
            if first[i] == t and (s < 0 or d < 0):
                first[i] = j
    return ms, md, first


@pytest.mark.parametrize(("seed", "predict", "k"), [(0, False, 3), (1, True, 3), (2, True, 0),
                                                    (3, False, 0), (4, True, 6), (5, False, 1)])
def test_clearance_kernel_equals_per_sample_reference(seed, predict, k):
    rng = np.random.default_rng(seed)
    grid, obstacles = _random_world(rng, k)
    cmds = np.stack([rng.uniform(0.0, 1.5, 25), rng.uniform(-1.5, 1.5, 25)], axis=1)
    pose = (float(rng.uniform(0.5, 4.5)), float(rng.uniform(3.0, 7.0)),
            float(rng.uniform(-math.pi, math.pi)))
    steps, dt = 30, 0.1
    rolls = rollout(pose, cmds, dt, steps)
    times = dt * np.arange(1, steps + 1)
    radius = float(rng.uniform(0.1, 0.4))
    ms, md, first = clearance_along(rolls, grid.distance, obstacles, times, radius,
                                    predict=predict)
    rms, rmd, rfirst = _reference_clearance(rolls, grid.distance, obstacles, times, radius,
                                            predict)
    np.testing.assert_allclose(ms, rms, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(np.isinf(md), np.isinf(rmd))
    np.testing.assert_allclose(md[np.isfinite(md)], rmd[np.isfinite(rmd)], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(first, rfirst)
    # The random world makes both outcomes happen.
    assert (first < steps).any()
    if k == 0:
        assert np.all(np.isinf(md))


def test_rollouts_leaving_the_map_are_in_contact():
    grid = from_array(np.zeros((20, 20)), 0.1)
    rolls = rollout((1.05, 1.0, 0.0), np.array([[1.0, 0.0]]), 0.1, 30)
    ms, _, first = clearance_along(rolls, grid.distance, ObstacleState.empty(),
                                   0.1 * np.arange(1, 31), 0.0, predict=False)
    assert ms[0] < 0
    assert first[0] == 9  # x = 2.05 > 2.0 (the map's edge) after 10 steps, index 9


# ---------------------------------------------------------------------------------------------
# Admissibility (Va) and braking
# ---------------------------------------------------------------------------------------------

def test_evaluate_window_admissibility_matches_braking_rule():
    rng = np.random.default_rng(8)
    grid, obstacles = _random_world(rng, 4)
    # A disc 0.9 m ahead of the robot, so that fast samples meet it early.
    obstacles = ObstacleState(np.vstack([obstacles.position, [[2.9, 5.3]]]),
                              np.vstack([obstacles.velocity, [[0.0, 0.0]]]),
                              np.append(obstacles.size, 0.2), np.append(obstacles.is_square, False),
                              np.arange(5))
    robot = RobotConfig(a_v_mps2=0.5, a_w_radps2=2.0, radius_m=0.25)
    window = WindowConfig()
    cmds = np.stack([rng.uniform(0.0, 1.0, 200), rng.uniform(-0.35, 0.35, 200)], axis=1)
    cmds[:5, 0] = 0.0
    cmds[5:10, 1] = 0.0
    pose = (2.0, 5.0, 0.3)
    batch = evaluate_window(pose, (0.5, 0.0), grid.distance, obstacles, robot, window,
                            predict=True, commands=cmds)
    assert len(batch) == 200
    np.testing.assert_allclose(batch.times, 0.1 * np.arange(1, 31))
    np.testing.assert_allclose(batch.min_clearance, np.minimum(batch.min_static,
                                                               batch.min_dynamic))
    # Va along the motion the robot follows when it brakes (the plain reference of
    # braking_oracle), with the obstacles predicted over the whole continuation.
    field = grid.distance

    def stat(x, y):
        return float(field.lookup(np.array([[x, y]]))[0]) - robot.radius_m

    def dyn(x, y, t):
        xy = obstacles.position + obstacles.velocity * t
        moved = ObstacleState(xy, obstacles.velocity, obstacles.size, obstacles.is_square,
                              obstacles.index)
        return float(moved.clearance(np.array([[x, y]]))[0]) - robot.radius_m

    t_b = max(0.5 / robot.a_v_mps2, 0.0)
    brake = (0.5 * (1 - window.dt_s / t_b), 0.0)
    n = continuation_steps([*map(tuple, cmds), brake], robot.a_v_mps2, robot.a_w_radps2,
                           window.dt_s, window.steps)
    now = (stat(*pose[:2]), dyn(*pose[:2], 0.0))
    n_e = evasive_steps(robot.v_max_mps, robot.v_min_mps, robot.w_max_radps, robot.a_v_mps2,
                        robot.a_w_radps2, window.dt_s, window.steps)

    def cont(v, w):
        braking = continuation_clearance(pose, v, w, a_v=robot.a_v_mps2, a_w=robot.a_w_radps2,
                                         dt=window.dt_s, n=n, static=stat, dynamic=dyn)
        evading = evasive_clearance(pose, v, w, (0.5, 0.0), a_v=robot.a_v_mps2,
                                    a_w=robot.a_w_radps2, dt=window.dt_s, hold=window.steps,
                                    n=n_e, v_lo=robot.v_min_mps, v_hi=robot.v_max_mps,
                                    w_hi=robot.w_max_radps, static=stat, dynamic=dyn)
        return judged(braking, evading, now)

    conts = [cont(float(v), float(w)) for v, w in cmds]
    want = admissible_mask(conts, list(np.abs(cmds[:, 0])), now, robot.safety_margin_m,
                           robot.margin_speed_mps)
    np.testing.assert_array_equal(batch.admissible, want)
    np.testing.assert_allclose(batch.continuation.min_static[:-1], [c[0] for c in conts],
                               atol=1e-9)
    assert batch.admissible.any() and not batch.admissible.all()


@pytest.mark.parametrize("vel", [(0.5, 0.2), (0.01, -0.05), (0.0, 0.0), (-0.3, 0.5),
                                 (0.2, 0.349)])
def test_brake_command_keeps_the_arc_and_the_limits(vel):
    robot, window = RobotConfig(), WindowConfig()
    v, w = brake_command(vel, robot, window)
    dt = window.dt_s
    # Within one step of deceleration on each axis, toward zero, never past it.
    assert abs(v - vel[0]) <= robot.a_v_mps2 * dt + 1e-12
    assert abs(w - vel[1]) <= robot.a_w_radps2 * dt + 1e-12
    assert abs(v) <= abs(vel[0]) and abs(w) <= abs(vel[1])
    assert v * vel[0] >= 0 and w * vel[1] >= 0
    # The curvature w / v is kept, so the robot stops on the arc it was on.
    if abs(v) > 0:
        assert w / v == pytest.approx(vel[1] / vel[0])
    # The limiting axis brakes at its full rate (the stop is as early as the limits allow).
    t_stop = max(abs(vel[0]) / robot.a_v_mps2, abs(vel[1]) / robot.a_w_radps2)
    if t_stop > dt:
        assert max(abs(vel[0] - v) / robot.a_v_mps2,
                   abs(vel[1] - w) / robot.a_w_radps2) == pytest.approx(dt)
    else:
        assert (v, w) == (0.0, 0.0)


def test_straight_brake_of_old_would_leave_the_arc():
    # Turning at 20 deg/s with 0.5 m/s: braking each axis at its own limit stops the turn in
    # 0.4 s but the forward motion only after 2.5 s, a straight coast of about 0.4 m that the
    # admissibility check never looked at. The arc-keeping brake turns all the way down.
    robot, window = RobotConfig(), WindowConfig()
    v, w = 0.5, robot.w_max_radps
    heading_change = 0.0
    while v > 0:
        v, w = brake_command((v, w), robot, window)
        heading_change += w * window.dt_s
    # Kept curvature: the heading turns by (w / v) * stop distance, with the stop distance
    # v T / 2 = 0.5 * 2.5 / 2 m (discretised: within 5 %). Braking w alone at 50 deg/s^2
    # would turn it by w^2 / (2 a_w) = 0.07 rad only.
    curvature = robot.w_max_radps / 0.5
    assert heading_change == pytest.approx(curvature * 0.5 * 2.5 / 2, rel=0.05)
    assert heading_change > 5 * robot.w_max_radps ** 2 / (2 * robot.a_w_radps2)


def test_window_config_validation():
    from fuzzydwa.errors import ConfigError

    with pytest.raises(ConfigError):
        WindowConfig(dt_s=0.0)
    with pytest.raises(ConfigError):
        WindowConfig(horizon_s=0.05, dt_s=0.1)
    with pytest.raises(ConfigError):
        WindowConfig(v_resolution_mps=float("nan"))
    assert WindowConfig().steps == 30


def test_a_robot_that_cannot_stop_out_of_the_way_may_drive_out_of_it():
    # Robot at rest, an obstacle coming at it from behind at 0.6 m/s: standing still (every
    # braking continuation from rest) is hit; speeding up ahead escapes it. Before the evasive
    # continuation only the fallback was left, and the robot waited to be hit.
    occ = np.zeros((80, 200), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    grid = from_array(occ, 0.1, (0.0, 0.0))
    obstacles = ObstacleState(np.array([[3.0, 4.0]]), np.array([[0.6, 0.0]]), np.array([0.25]),
                              np.array([False]), np.arange(1))
    robot = RobotConfig(v_max_mps=1.0, a_v_mps2=0.5, a_w_radps2=2.0)
    window = WindowConfig()
    pose, vel = (5.0, 4.0, 0.0), (0.0, 0.0)
    cmds = sample_window(vel, robot, window)
    braking = continuation_check(pose, cmds, grid.distance, obstacles, robot, window,
                                 predict=True)
    assert not braking.clear().any()
    evading = evasion_check(pose, vel, cmds, grid.distance, obstacles, robot, window,
                            predict=True)
    batch = evaluate_window(pose, vel, grid.distance, obstacles, robot, window, predict=True)
    np.testing.assert_array_equal(batch.admissible, evading.clear()[:] & braking.clear_of_static())
    assert batch.admissible.any()
    # exactly the samples that speed up: the slowest (standing still) stays inadmissible
    assert batch.commands[batch.admissible, 0].min() > 0.0
    assert not batch.admissible[batch.commands[:, 0] == 0.0].any()
    # held obstacles (a planner that does not predict): nothing comes, so braking is fine
    held = evaluate_window(pose, vel, grid.distance, obstacles, robot, window, predict=False)
    assert held.admissible.all()


def test_a_stop_must_stay_clear_for_the_rest_horizon() -> None:
    # Robot cruising at 0.3 m/s toward x; an obstacle 7 m ahead coming at 0.8 m/s. Every
    # braking continuation stops within 1.5 s and keeps clear over the 3 s horizon, but the
    # obstacle reaches where the robot stops about 7 s from now: with a 6 s rest horizon no
    # stop there is safe, and evaluate_window says so.
    occ = np.zeros((80, 200), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    grid = from_array(occ, 0.1, (0.0, 0.0))
    obstacles = ObstacleState(np.array([[12.0, 4.0]]), np.array([[-0.8, 0.0]]),
                              np.array([0.25]), np.array([False]), np.arange(1))
    robot, window = RobotConfig(), WindowConfig()
    pose, vel = (5.0, 4.0, 0.0), (0.3, 0.0)
    cmds = sample_window(vel, robot, window)
    short = continuation_check(pose, cmds, grid.distance, obstacles, robot, window,
                               predict=True)
    assert short.clear().all()
    rest = continuation_check(pose, cmds, grid.distance, obstacles, robot, window,
                              predict=True, rest_horizon_s=6.0)
    assert rest.steps == short.steps + 60
    assert not rest.clear().any()
    # The contact it finds comes after the stop, in the rest phase.
    assert (rest.first_contact >= short.steps).all()
    np.testing.assert_array_equal(rest.min_static, short.min_static)
    assert evaluate_window(pose, vel, grid.distance, obstacles, robot, window,
                           predict=True).admissible.all()
    batch = evaluate_window(pose, vel, grid.distance, obstacles, robot, window, predict=True,
                            rest_horizon_s=6.0)
    # What is left is judged by evading (driving on, turning away), never by stopping there.
    assert batch.admissible.sum() < len(cmds)
    # Held obstacles never move: the rest horizon changes nothing for a planner that does not
    # predict.
    held = continuation_check(pose, cmds, grid.distance, obstacles, robot, window,
                              predict=False, rest_horizon_s=6.0)
    assert held.steps == short.steps
