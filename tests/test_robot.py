"""Robot models: the kinematics of a robot in one place, used by the planners and the simulator."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzydwa.config import RobotConfig, SensorConfig, WindowConfig
from fuzzydwa.errors import ConfigError
from fuzzydwa.planning.core.base import Decision, PlanStatus
from fuzzydwa.planning.core.window import evaluate_window
from fuzzydwa.robot import ROBOT_MODELS, DiffDrive, robot_model
from fuzzydwa.sim import SimSetup, Simulator
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.world import ObstacleState, World


class _Slip(DiffDrive):
    """A drive whose wheels slip in turns: it turns at half the commanded rate."""

    def step(self, pose, velocity, dt):
        return super().step(pose, (velocity[0], 0.5 * velocity[1]), dt)

    def rollout(self, pose, commands, dt, steps):
        c = np.asarray(commands, dtype=float).copy()
        c[:, 1] *= 0.5
        return super().rollout(pose, c, dt, steps)


@pytest.fixture
def slip():
    ROBOT_MODELS.add("test-slip", _Slip)
    yield RobotConfig(model="test-slip")
    ROBOT_MODELS.remove("test-slip")


class _Turn:
    name = "turn"
    global_path = None
    subgoals = None

    def reset(self, problem):
        pass

    def plan(self, obs):
        return Decision((0.3, 0.3), PlanStatus.OK, obs.goal_xy, ())


def _setup(robot):
    occ = np.zeros((100, 100), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    return SimSetup(World.static(OccupancyGrid(occ, 0.1)), robot, WindowConfig(), SensorConfig(),
                    (5.0, 5.0, 0.0), (9.0, 9.0), 3.0)


def test_a_new_drive_is_one_class_and_both_planner_and_simulator_use_it(slip):
    plain = Simulator(_setup(RobotConfig())).run(_Turn())
    slipping = Simulator(_setup(slip)).run(_Turn())
    # same commanded turn rate; the slipping drive's heading changes half as much
    assert plain.series["w"][-1] == pytest.approx(slipping.series["w"][-1])
    assert slipping.series["theta"][-1] == pytest.approx(0.5 * plain.series["theta"][-1])
    occ = OccupancyGrid(np.zeros((100, 100), dtype=bool), 0.1)
    cmds = np.array([[0.5, 0.3]])
    a = evaluate_window((5.0, 5.0, 0.0), (0.5, 0.3), occ.distance, ObstacleState.empty(),
                        RobotConfig(), WindowConfig(), predict=False, commands=cmds)
    b = evaluate_window((5.0, 5.0, 0.0), (0.5, 0.3), occ.distance, ObstacleState.empty(),
                        slip, WindowConfig(), predict=False, commands=cmds)
    assert b.rollouts[0, -1, 2] == pytest.approx(0.5 * a.rollouts[0, -1, 2])


def test_diff_drive_clamps_steps_and_brakes_on_the_arc():
    m = robot_model(RobotConfig())
    r = m.config
    assert isinstance(m, DiffDrive) and robot_model(RobotConfig()) is m  # memoised
    v, w = m.clamp((5.0, -5.0), (0.5, 0.0), 0.1)
    assert v == pytest.approx(0.5 + r.a_v_mps2 * 0.1)
    assert w == pytest.approx(-r.a_w_radps2 * 0.1)
    assert m.clamp((math.nan, 0.1), (0.0, 0.0), 0.1) == (0.0, 0.0)
    assert m.clamp((-0.1, 0.0), (0.0, 0.0), 0.1, reverse_mps=0.05)[0] == pytest.approx(-0.02)
    x, y, th = m.step((0.0, 0.0, math.pi / 2), (1.0, 0.2), 0.1)
    assert (x, y, th) == pytest.approx((0.0, 0.1, math.pi / 2 + 0.02))
    bv, bw = m.brake((0.5, 0.2), 0.1)
    assert bv / bw == pytest.approx(0.5 / 0.2)  # the curvature is kept
    assert m.brake((0.01, 0.0), 0.1) == (0.0, 0.0)


def test_the_registry_forgets_the_models_of_a_removed_drive():
    config = RobotConfig(model="test-drive")
    ROBOT_MODELS.add("test-drive", _Slip)
    try:
        first = robot_model(config)
        assert isinstance(first, _Slip) and robot_model(config) is first  # built once
    finally:
        ROBOT_MODELS.remove("test-drive")
    with pytest.raises(ConfigError, match="unknown robot model 'test-drive'"):
        robot_model(config)  # nothing kept of a drive that is gone
    ROBOT_MODELS.add("test-drive", DiffDrive)  # the name again, another drive: its own model
    try:
        again = robot_model(config)
        assert type(again) is DiffDrive and again is not first
    finally:
        ROBOT_MODELS.remove("test-drive")


def test_an_unknown_model_is_a_clear_error():
    with pytest.raises(ConfigError, match="unknown robot model 'dif-drive'.*did you mean"):
        _setup(RobotConfig(model="dif-drive"))


@pytest.mark.parametrize("seed", range(3))
def test_the_disc_fast_paths_equal_the_general_kernels(seed):
    from fuzzydwa.planning.core import window as win
    from fuzzydwa.robot import _braking_disc_kernel, _continuation_kernel

    rng = np.random.default_rng(seed)
    occ = rng.random((80, 80)) < 0.03
    f = OccupancyGrid(occ, 0.1).distance
    k = 3
    obs = np.ascontiguousarray(rng.uniform(0, 8, (k, 40, 2)))
    size, square = rng.uniform(0.1, 0.3, k), rng.random(k) < 0.5
    cmds = np.ascontiguousarray(np.stack([rng.uniform(0, 1, 60), rng.uniform(-0.3, 0.3, 60)], 1))
    empty = np.zeros((0, 2))
    args = (4.0, 4.0, 0.3, cmds)
    fast = _braking_disc_kernel(*args, 0.1, 40, 0.2, 0.8, f.values, 0.0, 0.0, 0.1, obs, size,
                                square, 0.3, 0.2, -0.01, -0.01)
    general = _continuation_kernel(*args, np.zeros_like(cmds), 1, 0.0, 1.0, 0.35, 0.1, 40, 0.2,
                                   0.8, f.values, 0.0, 0.0, 0.1, obs, size, square, 0.3, 0.2,
                                   -0.01, -0.01, 0, 0.3, empty, empty, empty, np.inf, np.inf)
    for a, b in zip(fast, general, strict=True):
        np.testing.assert_array_equal(a, b)
    rolls = win.rollout((4.0, 4.0, 0.3), cmds, 0.1, 30)
    xs, ys = np.ascontiguousarray(rolls[..., 0]), np.ascontiguousarray(rolls[..., 1])
    ths = np.ascontiguousarray(rolls[..., 2])
    fast = win._clearance_disc_kernel(xs, ys, f.values, 0.0, 0.0, 0.1, obs[:, :30], size, square,
                                      0.3, 0.2)
    general = win._clearance_kernel(xs, ys, ths, f.values, 0.0, 0.0, 0.1, obs[:, :30], size,
                                    square, 0.3, 0.2, 0, 0.3, empty, empty, empty, np.inf,
                                    np.inf)
    for a, b in zip(fast, general, strict=True):
        np.testing.assert_array_equal(a, b)
