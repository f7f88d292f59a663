"""Nav2 MPPI's helpers: the expectations of nav2_mppi_controller/test/utils_test.cpp."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzydwa.planning.mppi import utils
from fuzzydwa.planning.mppi.utils import CostGrid


def test_angles_stay_in_range():
    i = np.arange(100, dtype=float)
    angles = np.where(i % 2 == 0, -(i * i), i * i)
    norm = utils.normalize_angles(angles)
    assert np.all((norm >= -math.pi) & (norm <= math.pi))
    dist = utils.shortest_angular_distance(angles, np.zeros(100))
    assert np.all((dist >= -math.pi) & (dist <= math.pi))


def test_pose_point_angle():
    pose = (0.0, 0.0, 0.0)
    assert utils.pose_point_angle(pose, 1.0, 0.0, True) == pytest.approx(0.0, abs=1e-6)
    assert utils.pose_point_angle(pose, 1.0, 0.0, False) == pytest.approx(0.0, abs=1e-6)
    assert utils.pose_point_angle(pose, -1.0, 0.0, False) == pytest.approx(0.0, abs=1e-6)
    assert utils.pose_point_angle(pose, -1.0, 0.0, True) == pytest.approx(math.pi, abs=1e-6)
    assert utils.pose_point_angle_yaw(pose, 1.0, 0.0, 0.0) == pytest.approx(0.0, abs=1e-6)
    assert utils.pose_point_angle_yaw(pose, 1.0, 0.0, math.pi) == pytest.approx(math.pi,
                                                                               abs=1e-6)
    assert utils.pose_point_angle_yaw(pose, 1.0, 0.0, 0.1) == pytest.approx(0.0, abs=1e-3)
    assert utils.pose_point_angle_yaw(pose, 1.0, 0.0, 3.04159) == pytest.approx(math.pi,
                                                                              abs=1e-3)


def test_furthest_reached_point():
    tx = np.zeros((100, 2))
    tx[:, 1] = 1.0
    px = 0.2 * np.arange(10)
    assert utils.find_furthest_reached_point(px, np.zeros(10), tx, np.zeros((100, 2))) == 5
    assert utils.find_furthest_reached_point(np.zeros(0), np.zeros(0), tx, tx) == 0


def test_furthest_reached_point_stops_at_the_reachable_arc_length():
    # U-turn path (0,0)..(8,0),(8,1)..(0,1); trajectories (0,0) -> (5,1), arc length ~5.1 m
    px = np.array([0, 1, 2, 3, 4, 5, 6, 7, 8, 8, 7, 6, 5, 4, 3, 2, 1, 0], dtype=float)
    py = np.array([0] * 9 + [1] * 9, dtype=float)
    tx = np.tile([0.0, 5 / 3, 10 / 3, 5.0], (10, 1))
    ty = np.tile([0.0, 1 / 3, 2 / 3, 1.0], (10, 1))
    assert utils.find_furthest_reached_point(px, py, tx, ty) <= 6


def test_path_costs_mark_off_map_and_lethal_points_invalid():
    costs = np.zeros((50, 50), dtype=np.uint8)  # Nav2's dummy costmap: 5 m x 5 m at 0.1 m
    costs[10:31, 10:31] = 254  # setCost(i, j) for i, j in 10..30: costs[j, i]
    costs[45, 40:46] = 253
    grid = CostGrid(costs, 0.1, (0.0, 0.0))
    px, py = np.zeros(50), np.zeros(50)
    px[1] = py[1] = 9999999  # off the costmap
    px[10] = py[10] = 1.5  # lethal
    px[20] = py[20] = 4.2  # next to the inscribed cells, not on them
    valid = utils.find_path_costs(px, py, grid)
    assert len(valid) == 49
    assert not valid[1] and not valid[10]
    assert valid[[i for i in range(49) if i not in (1, 10)]].all()


def test_smoother_moves_history_and_smooths():
    rng = np.random.default_rng(0)
    noise = rng.normal(0.0, 0.2, 30)
    seq = np.stack([0.2 + noise, noise, 0.3 + noise], axis=1)
    init = seq.copy()
    history = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.3], [0.1, 0.0, 0.3], [0.1, 0.0, 0.3]])
    before = history.copy()
    utils.savitzky_golay_filter(seq, history, 2, shift=False)
    assert np.allclose(history[2], before[3])  # history propagated backward
    assert np.allclose(history[3], seq[0])  # the first command is the newest
    target = np.array([0.2, 0.0, 0.3])
    smoothed = np.abs(seq[1:-1] - target).sum()
    original = np.abs(init[1:-1] - target).sum()
    assert smoothed < original


def test_smoother_keeps_a_quadratic_inside_the_window():
    # A 9-point quadratic Savitzky-Golay filter reproduces any quadratic exactly where its whole
    # window lies on the quadratic (history included).
    t = np.arange(-4, 30, dtype=float)
    q = 0.01 * t ** 2 - 0.1 * t + 0.5
    seq = np.stack([q[4:], q[4:], q[4:]], axis=1)
    history = np.stack([q[:4]] * 3, axis=1)
    utils.savitzky_golay_filter(seq, history, 2, shift=True)
    assert np.allclose(seq[:25, 0], q[4:29], atol=1e-12)
    short = np.ones((20, 3))
    utils.savitzky_golay_filter(short, np.zeros((4, 3)))  # fewer than 21 steps: untouched
    assert np.array_equal(short, np.ones((20, 3)))


def test_shift_columns_by_one_place():
    one = np.array([5.0])
    utils.shift_columns_by_one_place(one, 1)
    assert one.tolist() == [5.0]
    a = np.array([1.0, 2, 3, 4])
    utils.shift_columns_by_one_place(a, 1)
    assert a.tolist() == [1, 1, 2, 3]
    a[1] = 5
    utils.shift_columns_by_one_place(a, -1)
    assert a.tolist() == [5, 2, 3, 3]
    m = np.arange(1.0, 13).reshape(3, 4)
    utils.shift_columns_by_one_place(m, 1)
    assert m.tolist() == [[1, 1, 2, 3], [5, 5, 6, 7], [9, 9, 10, 11]]
    m[:, 0] = 0
    utils.shift_columns_by_one_place(m, -1)
    assert m.tolist() == [[1, 2, 3, 3], [5, 6, 7, 7], [9, 10, 11, 11]]
    with pytest.raises(ValueError):
        utils.shift_columns_by_one_place(m, -2)


def test_normalize_yaws_between_points():
    last = np.zeros(10)
    assert np.allclose(utils.normalize_yaws_between_points(last, np.zeros(10)), 0.0)
    quarter = np.full(10, math.pi / 4)
    assert np.allclose(utils.normalize_yaws_between_points(last, quarter), quarter)
    ybp = np.full(10, math.pi / 4)
    ybp[1] = 1.2 * math.pi / 2
    out = utils.normalize_yaws_between_points(last, ybp)
    assert out[1] == pytest.approx(-0.8 * math.pi / 2, abs=1e-3)
    assert out[0] == pytest.approx(ybp[0]) and out[9] == pytest.approx(ybp[9])
    assert utils.normalize_yaws_to_goal(0.0, ybp)[1] == pytest.approx(-0.8 * math.pi / 2,
                                                                     abs=1e-3)


def test_clamp_velocity_by_accel_mirrors_when_reversing():
    assert utils.clamp_velocity_by_accel(0.5, 2.0, -0.1, 0.2) == pytest.approx(0.7)
    assert utils.clamp_velocity_by_accel(0.5, 0.0, -0.1, 0.2) == pytest.approx(0.4)
    assert utils.clamp_velocity_by_accel(-0.5, -2.0, -0.1, 0.2) == pytest.approx(-0.7)
    assert utils.clamp_velocity_by_accel(-0.5, 0.0, -0.1, 0.2) == pytest.approx(-0.4)


def test_closest_path_point():
    vec = np.array([0.0, 0.1, 0.2, 0.3])
    assert utils.find_closest_path_pt(vec, 0.0, 0) == 0
    assert utils.find_closest_path_pt(vec, 0.16, 0) == 2
    assert utils.find_closest_path_pt(vec, 0.14, 0) == 1
    assert utils.find_closest_path_pt(vec, 9.0, 0) == 3


def test_compiled_angle_and_maximum_rules_are_numpys():
    a = np.concatenate([np.random.default_rng(2).uniform(-40.0, 40.0, 5000),
                        [0.0, -0.0, math.pi, -math.pi, 3 * math.pi, -7 * math.pi, 1e6]])
    r = np.fmod(a + math.pi, 2 * math.pi)
    expected = np.where(r < 0, r + math.pi, r - math.pi)
    got = utils.normalize_angles(a)
    assert np.array_equal(got, expected) and np.array_equal(np.signbit(got),
                                                           np.signbit(expected))
    assert all(utils.normalize_angle(v) == e for v, e in zip(a[-7:], expected[-7:], strict=True))
    pairs = [(-0.0, 0.0), (0.0, -0.0), (1.0, 2.0), (2.0, 1.0), (math.nan, 1.0), (1.0, math.nan)]
    for x, y in pairs:
        for mine, ref in ((utils.np_maximum, np.maximum), (utils.np_minimum, np.minimum)):
            got, want = mine(x, y), float(ref(x, y))
            assert (math.isnan(got) and math.isnan(want)) or (
                got == want and math.copysign(1, got) == math.copysign(1, want))


def _furthest_by_the_rule(px, py, tx, ty):
    # Nav2's findPathFurthestReachedPoint written out: every trajectory, no shortcut
    integrated = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(px), np.diff(py)))])
    best_all = 0
    for r in range(tx.shape[0]):
        length = 0.0
        for c in range(1, tx.shape[1]):
            length += math.hypot(tx[r, c] - tx[r, c - 1], ty[r, c] - ty[r, c - 1])
        reach = min(int(np.searchsorted(integrated, length)), len(px) - 1)
        d = (px[:reach + 1] - tx[r, -1]) ** 2 + (py[:reach + 1] - ty[r, -1]) ** 2
        best_all = max(best_all, int(np.argmin(d)))
    return best_all


@pytest.mark.parametrize("seed", range(6))
def test_furthest_reached_point_skips_no_sample_that_matters(seed):
    # random walks from the start of a curved path, of every length: the samples the kernel
    # skips (their arc length's bound reaches no further than the furthest so far) change
    # nothing; rows of equal length (ties at the reach) included
    rng = np.random.default_rng(seed)
    s = np.linspace(0.0, 3.0, 61)
    px, py = s, 0.4 * np.sin(2 * s)
    b, t = 400, 30
    steps = rng.uniform(0.0, 0.08, (b, 1)) * np.ones((1, t - 1))
    heading = np.cumsum(rng.normal(0.0, 0.3, (b, t - 1)), axis=1)
    tx = np.concatenate([np.zeros((b, 1)), np.cumsum(steps * np.cos(heading), axis=1)], axis=1)
    ty = np.concatenate([np.zeros((b, 1)), np.cumsum(steps * np.sin(heading), axis=1)], axis=1)
    tx[b // 2:] = tx[:b // 2]
    ty[b // 2:] = ty[:b // 2]
    expected = _furthest_by_the_rule(px, py, tx, ty)
    assert 0 < expected < len(px) - 1
    assert utils.find_furthest_reached_point(px, py, tx, ty) == expected
