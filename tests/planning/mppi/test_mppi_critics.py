"""Nav2 MPPI's critics: the inputs and expected values of
nav2_mppi_controller/test/critics_tests.cpp (1000 samples x 30 steps, model_dt 0.1, the C++
default parameters), and CostCritic against the costmap formula."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzydwa.errors import PlannerError
from fuzzydwa.planning.mppi.critics import (
    ConstraintCritic,
    CostCritic,
    CriticData,
    GoalAngleCritic,
    GoalCritic,
    PathAlignCritic,
    PathAngleCritic,
    PathFollowCritic,
    PreferForwardCritic,
)
from fuzzydwa.planning.mppi.models import (
    AckermannMotionModel,
    Constraints,
    DiffDriveMotionModel,
    OmniMotionModel,
)
from fuzzydwa.planning.mppi.utils import CostGrid

B, T, DT = 1000, 30, 0.1
# Nav2's parent parameters as the tests see them: vx_max 0.5, vx_min -0.35, vy_max 0.3
LIMITS = Constraints(0.5, -0.35, 0.3, 1.9, 3.0, -3.0, 3.0, -3.0, 3.5)
FREE = CostGrid(np.zeros((50, 50), dtype=np.uint8), 0.1, (0.0, 0.0))  # Nav2's dummy costmap


def data(path_n: int = 10, model=None, costmap=FREE, **kw) -> CriticData:
    z = np.zeros((B, T))
    d = CriticData(vx=z.copy(), wz=z.copy(), vy=z.copy(), x=z.copy(), y=z.copy(),
                   yaws=z.copy(), path_x=np.zeros(path_n), path_y=np.zeros(path_n),
                   path_yaws=np.zeros(path_n), pose=(0.0, 0.0, 0.0), local_path_length=0.0,
                   model_dt=DT, costs=np.zeros(B),
                   motion_model=model or DiffDriveMotionModel(LIMITS, DT),
                   constraints=LIMITS, costmap=costmap)
    for k, v in kw.items():
        setattr(d, k, v)
    return d


def test_constraint_critic():
    d = data()
    d.vx[:] = 0.4
    d.wz[:] = 1.0
    c = ConstraintCritic()
    assert c.name == "mppi-constraint"
    c.add_costs(d)
    assert d.costs.sum() == pytest.approx(0.0, abs=1e-6)
    d.vx[999] = 0.6
    c.add_costs(d)
    assert d.costs[999] == pytest.approx(1.2, abs=0.01)  # 4 * 0.1 * 0.1 * 30
    d.costs[:] = 0
    d.vx[1] = -0.45
    c.add_costs(d)
    assert d.costs[1] == pytest.approx(1.2, abs=0.01)
    d.costs[:] = 0
    ConstraintCritic(cost_power=2).add_costs(d)
    assert d.costs[1] == pytest.approx(1.44, abs=0.01)
    # Ackermann (min turning radius 0.2)
    d = data(model=AckermannMotionModel(LIMITS, DT))
    d.vx[:] = 0.4
    d.wz[:] = 1.5
    c.add_costs(d)
    assert d.costs.sum() == pytest.approx(0.0, abs=1e-6)
    d.wz[:] = 2.5
    c.add_costs(d)
    assert d.costs[1] == pytest.approx(0.48, abs=0.01)  # 4 * 0.1 * (0.2 - 0.4 / 2.5) * 30
    d.costs[:] = 0
    ConstraintCritic(cost_power=2).add_costs(d)
    assert d.costs[1] == pytest.approx(0.23, abs=0.01)
    # Omni (vy_max 0.3)
    d = data(model=OmniMotionModel(LIMITS, DT))
    d.vx[999] = 0.6
    c.add_costs(d)
    assert d.costs[999] == pytest.approx(1.2, abs=0.01)
    d.costs[:] = 0
    d.vx[:] = 0.0
    d.vy[999] = 0.5
    c.add_costs(d)
    assert d.costs[999] == pytest.approx(2.4, abs=0.01)
    d.costs[:] = 0
    d.vx[999] = 0.6
    d.vy[999] = -0.5
    c.add_costs(d)
    assert d.costs[999] == pytest.approx(3.6, abs=0.01)
    d.costs[:] = 0
    ConstraintCritic(cost_power=2).add_costs(d)
    assert d.costs[999] == pytest.approx(12.96, abs=0.01)


def test_goal_angle_critic():
    d = data(pose=(1.0, 0.0, 0.0))
    d.path_x[9], d.path_yaws[9] = 10.0, 3.14
    c = GoalAngleCritic()
    d.local_path_length = 9.0
    c.add_costs(d)
    assert d.costs.sum() == pytest.approx(0.0, abs=1e-6)
    d.local_path_length = 0.8
    c.add_costs(d)
    assert d.costs.sum() == pytest.approx(0.0, abs=1e-6)
    d.local_path_length = 0.3
    c.add_costs(d)
    assert d.costs[0] == pytest.approx(9.42, abs=0.02)  # 3.14 * 3


def test_goal_angle_critic_symmetric():
    c = GoalAngleCritic(symmetric_yaw_tolerance=True)
    for yaw, expected in ((3.14, 0.0), (0.0, 0.0), (1.57, 4.71)):
        d = data(local_path_length=0.3)
        d.path_x[9], d.path_yaws[9] = 10.0, yaw
        c.add_costs(d)
        assert d.costs[0] == pytest.approx(expected, abs=0.02)


def test_goal_critic():
    d = data(pose=(1.0, 0.0, 0.0), local_path_length=9.0)
    d.path_x[9] = 10.0
    c = GoalCritic()
    c.add_costs(d)
    assert d.costs.sum() == pytest.approx(0.0, abs=1e-6)
    d.path_x[9] = 0.5
    d.local_path_length = 0.5
    c.add_costs(d)
    assert d.costs[2] == pytest.approx(2.5, abs=1e-6)  # 0.5 * 5
    assert d.costs.sum() == pytest.approx(2500.0, abs=1e-3)


def test_path_angle_critic():
    c = PathAngleCritic()
    d = data(local_path_length=0.15)
    d.path_x[9] = 0.15
    c.add_costs(d)
    assert d.costs.sum() == pytest.approx(0.0, abs=1e-6)
    d = data(local_path_length=0.95, furthest_reached_path_point=2)  # point 2 + 4 = 6
    d.path_x[9] = 0.95
    d.path_x[6], d.path_y[6] = 1.0, 0.0
    c.add_costs(d)
    assert d.costs.sum() == pytest.approx(0.0, abs=1e-6)
    d.path_x[6], d.path_y[6] = -1.0, 4.0
    c.add_costs(d)
    assert d.costs[0] == pytest.approx(3.9947, abs=1e-2)  # atan2(4, -1) * 2.2
    for mode in (1, 2):
        c = PathAngleCritic(mode=mode)
        d.costs[:] = 0
        for (px, py), expected in (((1.0, 0.0), 0.0), ((-1.0, 0.0), 0.0),
                                   ((-1.0, 4.0), 2.9167)):
            d.costs[:] = 0
            d.path_x[6], d.path_y[6] = px, py
            c.add_costs(d)
            assert d.costs[0] == pytest.approx(expected, abs=1e-2), (mode, px, py)
    assert PathAngleCritic.MODES == ("Forward Preference", "No Directional Preference",
                                     "Consider Feasible Path Orientations")
    with pytest.raises(PlannerError, match="mode"):
        PathAngleCritic(mode=4)


def test_path_angle_without_reversing_has_no_undirected_mode():
    d = data(local_path_length=0.95, furthest_reached_path_point=2,
             constraints=Constraints(0.5, 0.0, 0.0, 1.9, 3.0, -3.0, 3.0, -3.0, 3.5))
    d.path_x[6], d.path_y[6] = -1.0, 0.0  # behind: only a forward preference scores it
    PathAngleCritic(mode=1).add_costs(d)
    assert d.costs[0] == pytest.approx(math.pi * 2.2, abs=1e-2)


def test_prefer_forward_critic():
    c = PreferForwardCritic()
    d = data(local_path_length=9.0)
    c.add_costs(d)
    assert d.costs.sum() == pytest.approx(0.0, abs=1e-6)
    d.vx[:] = 1.0
    c.add_costs(d)
    assert d.costs.sum() == pytest.approx(0.0, abs=1e-6)
    d.vx[:] = -1.0
    c.add_costs(d)
    assert d.costs[0] == pytest.approx(15.0, abs=1e-3)  # 1 * 0.1 * 5 * 30


def test_path_follow_critic():
    c = PathFollowCritic()
    d = data(path_n=6, pose=(2.0, 0.0, 0.0), local_path_length=0.2)
    d.path_x[5] = 1.8
    c.add_costs(d)
    assert d.costs.sum() == pytest.approx(0.0, abs=1e-6)
    d = data(path_n=6, pose=(2.0, 0.0, 0.0), local_path_length=1.85)
    d.path_x[5] = 0.15
    c.add_costs(d)
    assert d.costs.sum() == pytest.approx(750.0, abs=1e-2)  # 0.15 * 5 * 1000


def test_path_align_critic():
    c = PathAlignCritic()
    d = data(pose=(1.0, 0.0, 0.0), local_path_length=0.15)
    d.path_x[9] = 0.85
    c.add_costs(d)
    assert d.costs.sum() == pytest.approx(0.0, abs=1e-6)
    d.path_x[9] = 0.15
    d.local_path_length = 0.85
    c.add_costs(d)  # furthest reached point 0 < offset 20
    assert d.costs.sum() == pytest.approx(0.0, abs=1e-6)
    d.furthest_reached_path_point = 21
    c.add_costs(d)  # all-zero trajectories on an all-zero path
    assert d.costs.sum() == pytest.approx(0.0, abs=1e-6)
    d = data(path_n=22, local_path_length=0.9, furthest_reached_path_point=21)
    d.path_x[:] = np.minimum(0.1 * np.arange(22), 0.9)
    d.x[:] = 0.66
    c.add_costs(d)
    assert d.costs.sum() == pytest.approx(6600.0, abs=1e-2)  # 0.66 * 1000 * 10
    costs = np.zeros((50, 50), dtype=np.uint8)
    costs[11:31, 11:31] = 254  # an island of lethal cost, 1.1-3 m
    blocked = CostGrid(costs, 0.1, (0.0, 0.0))
    d = data(path_n=22, local_path_length=1.5, furthest_reached_path_point=21, costmap=blocked)
    d.path_x[:] = 1.5
    d.path_y[:] = 1.5
    d.x[:] = 0.66
    c.add_costs(d)
    assert d.costs.sum() == pytest.approx(0.0, abs=1e-6)


def test_cost_critic_adds_the_costmap_costs_and_flags_collisions():
    costs = np.zeros((50, 50), dtype=np.uint8)
    costs[:, 20:23] = 100  # a band of cost 100 at x in [2.0, 2.3)
    costs[:, 30:35] = 254  # a wall at x in [3.0, 3.5)
    grid = CostGrid(costs, 0.1, (0.0, 0.0))
    d = data(costmap=grid, local_path_length=2.0)
    d.y[:] = 2.5
    d.x[0] = np.linspace(0.0, 2.9, T)  # crosses the band, stops short of the wall
    d.x[1] = np.linspace(0.0, 3.5, T)  # reaches the wall
    d.x[2:] = 1.0  # free
    c = CostCritic()  # trajectory_point_step 2: 15 points of 30
    c.add_costs(d)
    points = d.x[0, ::2]
    in_band = int(np.sum((points >= 2.0) & (points < 2.3)))
    assert in_band >= 1
    assert d.costs[0] == pytest.approx(in_band * 100 * 3.81 / 254 / 15)
    assert d.costs[1] == pytest.approx(1e6 * 3.81 / 254 / 15)
    assert d.costs[2] == 0.0
    assert d.in_collision[1] and not d.in_collision[0] and not d.fail_flag
    d2 = data(costmap=grid, local_path_length=0.2)  # near the goal: only critical costs
    d2.x[:] = d.x
    d2.y[:] = 2.5
    c.add_costs(d2)
    assert d2.costs[0] == 0.0
    d3 = data(costmap=grid)
    d3.x[:] = 3.25
    d3.y[:] = 2.5
    c.add_costs(d3)
    assert d3.fail_flag  # every trajectory collides


def test_critic_weights_and_powers_are_checked():
    with pytest.raises(PlannerError, match="cost_power"):
        GoalCritic(cost_power=0)
    with pytest.raises(Exception, match="cost_weight"):
        GoalCritic(cost_weight=-1.0)


def _random_samples(seed: int = 3) -> CriticData:
    # speeds beyond every limit and both signs, yaws over several turns
    rng = np.random.default_rng(seed)
    d = data(path_n=12, model=OmniMotionModel(LIMITS, DT))
    d.vx = rng.normal(0.1, 0.5, (B, T))
    d.vx[:5] = 0.0  # zero speeds: NumPy's maximum of -0.0 and 0.0
    d.wz = rng.normal(0.0, 1.5, (B, T))
    d.wz[5:10] = 0.0
    d.vy = rng.normal(0.0, 0.4, (B, T))
    d.x = rng.normal(1.0, 2.0, (B, T))
    d.y = rng.normal(-1.0, 2.0, (B, T))
    d.yaws = rng.uniform(-12.0, 12.0, (B, T))
    d.path_x = np.linspace(0.0, 1.1, 12)
    d.path_y = np.linspace(0.0, 0.5, 12)
    d.path_yaws = np.full(12, 2.5)
    return d


@pytest.mark.parametrize("model", ["diff", "omni", "ackermann"])
def test_constraint_kernel_is_nav2s_formula_bit_for_bit(model):
    d = _random_samples()
    d.motion_model = {"diff": DiffDriveMotionModel(LIMITS, DT), "omni": OmniMotionModel(LIMITS, DT),
                      "ackermann": AckermannMotionModel(LIMITS, DT, 0.3)}[model]
    c = LIMITS
    excess = np.maximum(d.vx - c.vx_max, 0.0) + np.maximum(c.vx_min - d.vx, 0.0)
    if model == "omni":
        excess = excess + np.maximum(np.abs(d.vy) - c.vy, 0.0)
    elif model == "ackermann":
        excess = excess + np.maximum(0.3 - np.abs(d.vx) / np.maximum(np.abs(d.wz), 1e-6), 0.0)
    ConstraintCritic(cost_weight=1.0).add_costs(d)
    assert np.array_equal(d.costs, (excess * DT).sum(axis=1))


def test_prefer_forward_kernel_is_nav2s_formula_bit_for_bit():
    d = _random_samples()
    d.local_path_length = 2.0
    term = PreferForwardCritic(cost_weight=1.0)
    term.add_costs(d)
    expected = (np.maximum(-d.vx, 0.0) * DT).sum(axis=1)
    assert np.array_equal(d.costs, expected)
    # the zero rows: NumPy's maximum(-0.0, 0.0) is +0.0, the sum +0.0
    from fuzzydwa.planning.mppi.critics import _prefer_forward_kernel
    got = _prefer_forward_kernel(d.vx, DT)
    assert np.array_equal(np.signbit(got), np.signbit(expected)) and not np.signbit(got[0])


def test_goal_kernels_are_nav2s_formulas_bit_for_bit():
    d = _random_samples()
    GoalCritic(cost_weight=1.0).add_costs(d)
    expected = np.hypot(d.x - d.path_x[-1], d.y - d.path_y[-1]).mean(axis=1)
    assert np.array_equal(d.costs, expected)
    for symmetric in (False, True):
        d.costs = np.zeros(B)
        GoalAngleCritic(cost_weight=1.0, symmetric_yaw_tolerance=symmetric).add_costs(d)
        r = np.fmod(2.5 - d.yaws + math.pi, 2 * math.pi)
        dist = np.abs(np.where(r < 0, r + math.pi, r - math.pi))
        if symmetric:
            flipped = 2.5 + math.pi - 2 * math.pi  # 2.5 + pi, normalised
            r = np.fmod(flipped - d.yaws + math.pi, 2 * math.pi)
            dist = np.minimum(dist, np.abs(np.where(r < 0, r + math.pi, r - math.pi)))
        assert np.array_equal(d.costs, dist.mean(axis=1))
