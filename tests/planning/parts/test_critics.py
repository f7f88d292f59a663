"""Scoring terms (critics) and the one place where they become a decision (scoring)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzydwa.planning.core.scoring import normalise, score
from fuzzydwa.planning.core.window import rollout
from fuzzydwa.planning.parts import critics
from fuzzydwa.world.grid import from_array
from fuzzydwa.world.world import ObstacleState


def _end_pose_rollouts(ends):
    """Rollouts of one step whose end poses are ``ends`` (B, 3)."""
    return np.asarray(ends, dtype=float)[:, None, :]


def _obstacles(pos, vel, size=0.3, square=False):
    pos = np.atleast_2d(np.asarray(pos, dtype=float))
    vel = np.atleast_2d(np.asarray(vel, dtype=float))
    k = len(pos)
    return ObstacleState(pos, vel, np.full(k, size), np.full(k, square), np.arange(k))


# ---------------------------------------------------------------------------------------------
# Classic terms
# ---------------------------------------------------------------------------------------------

def test_heading_is_180_facing_target_and_0_facing_away():
    ends = [(0.0, 0.0, 0.0), (0.0, 0.0, math.pi), (0.0, 0.0, math.pi / 2),
            (0.0, 0.0, -math.pi / 2), (0.0, 0.0, 2 * math.pi), (0.0, 0.0, -3 * math.pi / 4)]
    h = critics.heading(_end_pose_rollouts(ends), (5.0, 0.0))
    np.testing.assert_allclose(h, [180.0, 0.0, 90.0, 90.0, 180.0, 45.0], atol=1e-9)


def test_heading_uses_direction_from_the_end_point():
    # Ending at (2, 0) heading +y, the target (2, 3) is straight ahead, although from the
    # start it would be 56 degrees to the left.
    h = critics.heading(_end_pose_rollouts([(2.0, 0.0, math.pi / 2)]), (2.0, 3.0))
    assert h[0] == pytest.approx(180.0)


def test_heading_range_on_random_rollouts():
    rng = np.random.default_rng(0)
    cmds = np.column_stack([rng.uniform(0, 1, 300), rng.uniform(-3, 3, 300)])
    rolls = rollout((0.0, 0.0, rng.uniform(-10, 10)), cmds, 0.1, 30)
    h = critics.heading(rolls, (3.0, -2.0))
    assert h.shape == (300,)
    assert np.all(h >= 0.0) and np.all(h <= 180.0)
    # Matches a scalar reference for each rollout.
    for i in range(0, 300, 37):
        x, y, th = rolls[i, -1]
        diff = math.atan2(-2.0 - y, 3.0 - x) - th
        diff = math.atan2(math.sin(diff), math.cos(diff))
        assert h[i] == pytest.approx(180.0 - math.degrees(abs(diff)), abs=1e-9)


def test_clearance_is_clipped_to_zero_and_cap():
    c = critics.clearance(np.array([-0.5, 0.0, 0.7, 2.0, 5.0, np.inf]), 2.0)
    np.testing.assert_allclose(c, [0.0, 0.0, 0.7, 2.0, 2.0, 2.0])


def test_velocity_is_linear_speed():
    np.testing.assert_allclose(critics.velocity(np.array([[0.3, 1.0], [0.8, -1.0]])),
                               [0.3, 0.8])


# ---------------------------------------------------------------------------------------------
# Normalisation and the choice
# ---------------------------------------------------------------------------------------------

def test_normalise_sums_to_one_over_admissible():
    rng = np.random.default_rng(1)
    raw = rng.uniform(0, 10, 50)
    adm = rng.random(50) < 0.6
    n = normalise(raw, adm)
    assert n.sum() == pytest.approx(1.0)
    assert np.all(n[~adm] == 0)
    np.testing.assert_allclose(n[adm], raw[adm] / raw[adm].sum())
    assert np.all(normalise(np.zeros(5), np.ones(5, bool)) == 0)
    assert np.all(normalise(raw[:5], np.zeros(5, bool)) == 0)


def test_score_never_chooses_inadmissible_and_breakdown_matches():
    terms = {"heading": np.array([180.0, 90.0, 170.0, 10.0]),
             "clearance": np.array([2.0, 1.0, 0.5, 2.0]),
             "velocity": np.array([1.0, 0.5, 0.9, 0.2])}
    adm = np.array([False, True, True, True])
    weights = (0.8, 0.1, 0.1)
    best, total, breakdown = score(terms, weights, adm)
    # Sample 0 is best on every term but inadmissible.
    assert best == 2
    assert total[0] == -np.inf
    sums = {k: v[adm].sum() for k, v in terms.items()}
    expected = [sum(w * terms[k][i] / sums[k] for k, w in zip(terms, weights, strict=True))
                for i in range(1, 4)]
    np.testing.assert_allclose(total[1:], expected)
    assert [t.name for t in breakdown] == ["heading", "clearance", "velocity"]
    for t, w in zip(breakdown, weights, strict=True):
        assert t.raw == terms[t.name][2]
        assert t.normalised == pytest.approx(terms[t.name][2] / sums[t.name])
        assert t.weight == w
    assert sum(t.weighted for t in breakdown) == pytest.approx(total[best])


def test_score_ties_go_to_lowest_index():
    terms = {"a": np.array([1.0, 3.0, 3.0, 3.0]), "b": np.array([1.0, 1.0, 1.0, 1.0])}
    best, _, _ = score(terms, (1.0, 1.0), np.array([True, False, True, True]))
    assert best == 2


def test_score_with_nothing_admissible():
    best, total, breakdown = score({"a": np.ones(3)}, (1.0,), np.zeros(3, bool))
    assert best == -1 and breakdown == () and np.all(total == -np.inf)


def test_score_weight_count_must_match():
    with pytest.raises(ValueError):
        score({"a": np.ones(3), "b": np.ones(3)}, (1.0,), np.ones(3, bool))


def test_weights_change_the_choice():
    terms = {"heading": np.array([180.0, 100.0]), "velocity": np.array([0.1, 1.0])}
    adm = np.ones(2, bool)
    assert score(terms, (1.0, 0.0), adm)[0] == 0
    assert score(terms, (0.0, 1.0), adm)[0] == 1


# ---------------------------------------------------------------------------------------------
# Improved terms
# ---------------------------------------------------------------------------------------------

def _open_field(with_wall: bool):
    occ = np.zeros((100, 100), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    if with_wall:
        occ[40:60, 60:63] = True  # x in [6.0, 6.3], y in [4, 6]: 1 m ahead of (5, 5)
    return from_array(occ, 0.1)


def _sector_of(angle: float, n: int) -> int:
    return int(((angle + math.pi) / (2 * math.pi)) * n) % n


def test_passable_sectors_wall_ahead_is_short():
    n, rng_m, radius, step = 12, 4.0, 0.3, 0.05
    pose = (5.0, 5.0, 0.0)
    open_free = critics.passable_sectors(pose, _open_field(False).distance,
                                         ObstacleState.empty(), n_sectors=n, range_m=rng_m,
                                         radius_m=radius, step_m=step)
    wall_free = critics.passable_sectors(pose, _open_field(True).distance,
                                         ObstacleState.empty(), n_sectors=n, range_m=rng_m,
                                         radius_m=radius, step_m=step)
    assert open_free.shape == (n,)
    assert np.all(open_free == rng_m)  # the border is 4.9 m away, beyond the range
    ahead = _sector_of(math.radians(15.0), n)  # sector [0, 30) deg, centred on 15 deg
    # The ray at 15 deg meets the wall face (x = 6.0) at 1.035 m; the footprint touches it
    # 0.3 m / cos(15 deg) earlier.
    expected = (1.0 - radius) / math.cos(math.radians(15.0))
    assert wall_free[ahead] == pytest.approx(expected, abs=2 * step)
    behind = _sector_of(math.radians(-165.0), n)
    assert wall_free[behind] == rng_m
    assert np.all(wall_free <= open_free)
    assert np.all(wall_free >= 0.0)


def test_passable_sectors_see_moving_obstacles():
    pose = (5.0, 5.0, 0.0)
    field = _open_field(False).distance
    obs = _obstacles([[5.0, 7.0]], [[0.0, 0.0]], size=0.5)
    free = critics.passable_sectors(pose, field, obs, n_sectors=8, range_m=3.0, radius_m=0.3,
                                    step_m=0.05)
    # Sector centres at -157.5, -112.5, ..., 112.5, 157.5 deg: the obstacle is straight up
    # (90 deg), between the sectors centred on 67.5 and 112.5 deg; each of their rays passes
    # 2 sin(22.5 deg) = 0.77 m from its centre, within 0.5 + 0.3 m.
    up = [_sector_of(math.radians(67.5), 8), _sector_of(math.radians(112.5), 8)]
    assert np.all(free[up] < 3.0)
    down = _sector_of(math.radians(-67.5), 8)
    assert free[down] == 3.0


def test_passable_heading_penalises_rollout_into_blocked_sector():
    # Target straight ahead along +x; two mirror-image rollouts at +-30 deg have the same
    # classic heading. A wall only on the +30 deg side must lower that one.
    occ = np.zeros((100, 100), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[58:64, 60:66] = True  # around (6.3, 6.1): 1.5 m away at about +30 deg from (5, 5)
    field = from_array(occ, 0.1).distance
    pose = (5.0, 5.0, 0.0)
    target = (15.0, 5.0)
    a = math.radians(30.0)
    ends = [(5.0 + 1.0 * math.cos(a), 5.0 + 1.0 * math.sin(a), a),
            (5.0 + 1.0 * math.cos(a), 5.0 - 1.0 * math.sin(a), -a)]
    rolls = _end_pose_rollouts(ends)
    base = critics.heading(rolls, target)
    assert base[0] == pytest.approx(base[1])
    n, range_m = 12, 4.0
    free = critics.passable_sectors(pose, field, ObstacleState.empty(), n_sectors=n,
                                    range_m=range_m, radius_m=0.3, step_m=0.05)
    ph = critics.passable_heading(rolls, target, pose, free, range_m=range_m, floor=0.2)
    assert ph[0] < ph[1]
    assert ph[1] == pytest.approx(base[1])  # open space keeps its whole heading score
    assert ph[0] >= 0.2 * base[0] - 1e-9  # a blocked sector keeps at least the floor
    assert np.all((ph >= 0) & (ph <= 180))


def test_goal_progress_prefers_rollouts_ending_nearer_the_target():
    pose = (0.0, 0.0, 0.0)
    target = (5.0, 0.0)
    ends = [(1.0, 0.0, 0.0), (0.5, 0.0, 0.0), (0.0, 1.0, 0.0), (-1.0, 0.0, 0.0), (0.0, 0.0, 0.0)]
    g = critics.goal_progress(_end_pose_rollouts(ends), target, pose)
    d_end = np.array([4.0, 4.5, math.hypot(5, 1), 6.0, 5.0])
    progress = 5.0 - d_end
    # Measured from the worst sample, so the term is never negative and the worst scores 0.
    np.testing.assert_allclose(g, progress - progress.min())
    assert list(np.argsort(-g)) == [0, 1, 4, 2, 3]
    assert g.min() == 0.0 and np.all(g >= 0)
    # Only differences matter: moving the robot's current position along does not change it.
    g2 = critics.goal_progress(_end_pose_rollouts(ends), target, (-3.0, 0.0, 0.0))
    np.testing.assert_allclose(g2, g)


def test_relative_velocity_prefers_slower_approach_to_oncoming_obstacle():
    pose = (0.0, 0.0, 0.0)
    cmds = np.array([[0.2, 0.0], [0.5, 0.0], [0.8, 0.0]])
    rolls = rollout(pose, cmds, 0.1, 30)
    oncoming = _obstacles([[3.0, 0.0]], [[-1.0, 0.0]])
    rv = critics.relative_velocity(rolls, cmds, pose, oncoming, range_m=5.0, step=0)
    assert rv[0] > rv[1] > rv[2]
    # Closing speed v + 1 along +x; the term is the largest closing speed minus this one.
    closing = cmds[:, 0] + 1.0
    np.testing.assert_allclose(rv, closing.max() - closing)
    assert np.all(rv >= 0)
    # Moving away from an obstacle behind the robot, faster scores higher.
    behind = _obstacles([[-3.0, 0.0]], [[0.0, 0.0]])
    rb = critics.relative_velocity(rolls, cmds, pose, behind, range_m=5.0, step=0)
    assert rb[0] < rb[1] < rb[2]
    # Only the nearest obstacle counts.
    both = _obstacles([[3.0, 0.0], [-4.5, 0.0]], [[-1.0, 0.0], [0.0, 0.0]])
    np.testing.assert_allclose(critics.relative_velocity(rolls, cmds, pose, both, range_m=5.0,
                                                         step=0), rv)


def test_relative_velocity_uses_heading_after_step():
    pose = (0.0, 0.0, 0.0)
    # Same speed, one turning left towards an obstacle on the left: after 15 steps at 1 rad/s
    # it heads 1.5 rad left and closes in faster than the one going straight.
    cmds = np.array([[0.5, 0.0], [0.5, 1.0]])
    rolls = rollout(pose, cmds, 0.1, 30)
    left = _obstacles([[0.0, 3.0]], [[0.0, 0.0]])
    rv = critics.relative_velocity(rolls, cmds, pose, left, range_m=5.0, step=15)
    assert rv[0] > rv[1]


def test_relative_velocity_constant_without_obstacle_in_range():
    pose = (0.0, 0.0, 0.0)
    cmds = np.array([[0.2, 0.0], [0.5, 0.3], [0.8, -0.3]])
    rolls = rollout(pose, cmds, 0.1, 30)
    for obs in (ObstacleState.empty(), _obstacles([[20.0, 0.0]], [[-1.0, 0.0]])):
        rv = critics.relative_velocity(rolls, cmds, pose, obs, range_m=5.0, step=5)
        assert rv.shape == (3,)
        assert np.all(rv == rv[0])
        # A constant term adds the same to every sample's score: it cannot change the choice.
        terms = {"v": cmds[:, 0], "dv": rv}
        adm = np.ones(3, bool)
        assert score(terms, (1.0, 0.5), adm)[0] == score({"v": cmds[:, 0]}, (1.0,), adm)[0]
