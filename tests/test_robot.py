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


class _Narrow(DiffDrive):
    """A drive that declares ``feasible``: it cannot turn faster than 0.05 rad/s."""

    def feasible(self, commands):
        out = np.array(commands, dtype=float, copy=True)
        out[:, 1] = np.clip(out[:, 1], -0.05, 0.05)
        return out


class _Bare:
    """A model class that does not derive from RobotModelBase."""

    def __init__(self, config):
        self.config = config


def test_the_declared_hooks_are_read_and_a_model_without_one_gets_its_default():
    from fuzzydwa.planning.core.window import sample_window
    from fuzzydwa.planning.fused.cycle import fused_motion
    from fuzzydwa.planning.mppi.critics import motion_model_for, robot_constraints
    from fuzzydwa.planning.mppi.models import DiffDriveMotionModel
    from fuzzydwa.robot import RobotModelBase

    assert (RobotModelBase.command_axes, RobotModelBase.feasible, RobotModelBase.fused_motion,
            RobotModelBase.mppi_motion_model) == (("v", "w"), None, None, "diff_drive")
    win, velocity = WindowConfig(), (0.3, 0.0)
    plain = sample_window(velocity, RobotConfig(), win)
    assert np.abs(plain[:, 1]).max() > 0.05
    for name, cls in (("test-slip", _Slip), ("test-narrow", _Narrow)):
        ROBOT_MODELS.add(name, cls)
        try:
            robot = RobotConfig(model=name)
            model = robot_model(robot)
            cmds = sample_window(velocity, robot, win)
            mppi = motion_model_for(robot, robot_constraints(robot), 0.1)
            assert type(mppi) is DiffDriveMotionModel  # the default, inherited
            assert model.command_axes == ("v", "w")
            if cls is _Slip:  # no feasible of its own: every command of the box
                assert model.feasible is None and np.array_equal(cmds, plain)
                assert fused_motion(model) is None  # it moves otherwise: no compiled cycle
            else:  # its own feasible: the window holds what it can follow, once each
                assert np.abs(cmds[:, 1]).max() == pytest.approx(0.05)
                assert len(np.unique(cmds, axis=0)) == len(cmds) < len(plain)
                assert fused_motion(model) is None  # the compiled window samples the box
        finally:
            ROBOT_MODELS.remove(name)
    ROBOT_MODELS.add("test-bare", _Bare)
    try:
        with pytest.raises(ConfigError, match="'test-bare' .* does not derive from"):
            robot_model(RobotConfig(model="test-bare"))
    finally:
        ROBOT_MODELS.remove("test-bare")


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


# --- omni: body-frame (v, w, vy) --------------------------------------------------------------

OMNI = RobotConfig(model="omni", v_min_mps=-0.5, vy_max_mps=0.5, a_vy_mps2=0.4)


def _euler_closed_form(pose, cmd, dt, k):
    """Position after k Euler steps of (v, w, vy): p0 + dt (v + i vy) e^{i th0} sum e^{i j w dt}.

    The geometric sum in closed form, (1 - e^{i k phi}) / (1 - e^{i phi}), phi = w dt (k when 0).
    """
    v, w, vy = cmd
    phi = w * dt
    total = k if phi == 0 else (1 - np.exp(1j * k * phi)) / (1 - np.exp(1j * phi))
    p = complex(pose[0], pose[1]) + dt * complex(v, vy) * np.exp(1j * pose[2]) * total
    return p.real, p.imag, pose[2] + k * phi


@pytest.mark.parametrize("cmd", [(0.0, 0.0, 0.4),      # straight sideways
                                 (0.0, 0.7, 0.0),      # a pure rotation
                                 (0.3, -0.5, 0.2)])    # all three at once
def test_omni_rollout_and_step_are_the_euler_motion_in_closed_form(cmd):
    m = robot_model(OMNI)
    pose, dt, steps = (1.0, -2.0, 0.6), 0.1, 30
    rolls = m.rollout(pose, np.array([cmd]), dt, steps)
    want = np.array([_euler_closed_form(pose, cmd, dt, k) for k in range(1, steps + 1)])
    np.testing.assert_allclose(rolls[0], want, atol=1e-12)
    p = pose
    for k in range(steps):  # the simulator's step: the same motion
        p = m.step(p, cmd, dt)
        np.testing.assert_allclose(p, rolls[0, k], atol=1e-12)
    if cmd[1] == 0.0:  # sideways: a straight line to the left of the heading, no turn
        left = np.array([-math.sin(pose[2]), math.cos(pose[2])])
        np.testing.assert_allclose(rolls[0, -1, :2] - pose[:2], left * cmd[2] * dt * steps,
                                   atol=1e-12)
    if cmd[0] == cmd[2] == 0.0:  # rotation in place
        np.testing.assert_allclose(rolls[0, :, :2], np.tile(pose[:2], (steps, 1)), atol=1e-15)


def test_omni_euler_steps_approach_the_circle_it_drives():
    # at constant (v, w, vy) the robot drives a circle of radius hypot(v, vy) / |w|
    v, w, vy, t = 0.3, 0.8, 0.2, 2.0
    exact = complex(v, vy) * (np.exp(1j * w * t) - 1) / (1j * w)
    for dt, tol in ((0.01, 4e-3), (0.001, 4e-4)):
        x, y, _ = _euler_closed_form((0.0, 0.0, 0.0), (v, w, vy), dt, int(round(t / dt)))
        assert abs(complex(x, y) - exact) < tol


def test_omni_window_is_the_box_of_three_axes():
    from fuzzydwa.planning.core.window import sample_window
    window = WindowConfig()
    cmds = sample_window((0.2, 0.0, 0.1), OMNI, window)
    m = robot_model(OMNI)
    (v_lo, v_hi), (w_lo, w_hi), (u_lo, u_hi) = m.reachable((0.2, 0.0, 0.1), window.dt_s)
    assert (u_lo, u_hi) == pytest.approx((0.06, 0.14))
    nv = len(np.unique(cmds[:, 0]))
    nw = len(np.unique(cmds[:, 1]))
    nu = len(np.unique(cmds[:, 2]))
    assert cmds.shape == (nv * nw * nu, 3) and (nv, nw, nu) == (5, 11, 9)
    assert cmds[:, 2].min() == pytest.approx(u_lo) and cmds[:, 2].max() == pytest.approx(u_hi)
    # v-major, then w, then vy
    np.testing.assert_array_equal(cmds[:nu, 2], np.unique(cmds[:, 2]))
    assert np.all(cmds[:nw * nu, 0] == cmds[0, 0])
    # the sideways axis is capped by max_samples_vy
    wide = sample_window((0.0, 0.0, 0.0), OMNI, WindowConfig(max_samples_vy=3))
    assert len(np.unique(wide[:, 2])) == 3
    # a diff drive's window stays two columns
    assert sample_window((0.2, 0.0), RobotConfig(), window).shape[1] == 2


def test_omni_clamps_per_axis_and_brakes_on_its_circle():
    m = robot_model(OMNI)
    r = m.config
    v, w, u = m.clamp((5.0, -5.0, 5.0), (0.0, 0.0, 0.48), 0.1)
    assert (v, w, u) == pytest.approx((r.a_v_mps2 * 0.1, -r.a_w_radps2 * 0.1, 0.5))
    assert m.clamp((0.1, 0.0), (0.0, 0.0, 0.2), 0.1)[2] == pytest.approx(0.16)  # (v, w): vy 0
    assert m.clamp((math.nan, 0.0, 0.1), (0.0, 0.0, 0.0), 0.1) == (0.0, 0.0, 0.0)
    bv, bw, bu = m.brake((0.4, 0.2, 0.3), 0.1)
    assert (bv / bw, bu / bw) == pytest.approx((2.0, 1.5))  # the ratios are kept
    t_stop = max(0.4 / r.a_v_mps2, 0.2 / r.a_w_radps2, 0.3 / r.a_vy_mps2)
    assert bu == pytest.approx(0.3 * (1 - 0.1 / t_stop))
    assert m.stop_time(np.array([[0.4, 0.2, 0.3]])) == pytest.approx(t_stop)
    assert m.brake((0.01, 0.0, 0.01), 0.1) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("seed", range(2))
def test_the_omni_disc_fast_path_equals_its_general_kernel(seed):
    rng = np.random.default_rng(seed)
    f = OccupancyGrid(rng.random((80, 80)) < 0.03, 0.1).distance
    obs = np.ascontiguousarray(rng.uniform(0, 8, (3, 40, 2)))
    size, square = rng.uniform(0.1, 0.3, 3), rng.random(3) < 0.5
    cmds = np.stack([rng.uniform(-0.5, 1, 60), rng.uniform(-0.3, 0.3, 60),
                     rng.uniform(-0.5, 0.5, 60)], 1)
    m = robot_model(OMNI)
    fast = m.continuation((4.0, 4.0, 0.3), cmds, np.zeros_like(cmds), 1, 40, 0.1, f, obs, size,
                          square, 0.2, -0.01, -0.01)
    # the general kernel: the same continuation through a polygon model's path
    general = robot_model(RobotConfig(model="omni", v_min_mps=-0.5, vy_max_mps=0.5,
                                      a_vy_mps2=0.4, footprint=((0.3, 0.0), (-0.15, 0.26),
                                                                (-0.15, -0.26))))
    from fuzzydwa.robot import _omni_continuation_kernel
    from fuzzydwa.world.footprint import disc_footprint
    fp = disc_footprint(0.3)
    r = m.config
    slow = _omni_continuation_kernel(
        4.0, 4.0, 0.3, np.ascontiguousarray(cmds), np.zeros_like(cmds), 1, r.v_min_mps,
        r.v_max_mps, r.w_max_radps, 0.1, 40, r.a_v_mps2, r.a_w_radps2, f.values, 0.0, 0.0, 0.1,
        obs, size, square, 0.3, 0.2, -0.01, -0.01, fp.kind, fp.inradius_m, fp.outline_groups,
        fp.interior_groups, fp.vertices, np.inf, np.inf, r.vy_max_mps, r.a_vy_mps2)
    assert general is not m
    for a, b in zip(fast, slow, strict=True):
        np.testing.assert_array_equal(a, b)


def test_omni_continuation_brakes_along_the_sideways_line():
    # a wall 1 m to the robot's left: sideways at 0.5 m/s brakes (0.4 m/s^2) within 0.3125 m
    occ = np.zeros((60, 60), dtype=bool)
    occ[40:, :] = True  # y >= 4.0
    f = OccupancyGrid(occ, 0.1).distance
    m = robot_model(OMNI)
    none = np.zeros((0, 1, 2))
    cmds = np.array([[0.0, 0.0, 0.5], [0.0, 0.0, -0.5]])
    ms, _, first = m.continuation((3.0, 2.7, 0.0), cmds, np.zeros_like(cmds), 1, 40, 0.1, f,
                                  none, np.zeros(0), np.zeros(0, bool), 0.0, 0.0, 0.0)
    # toward the wall (1.0 m of clearance) it drives one step (0.05 m) and brakes over about
    # v^2 / (2 a) = 0.3125 m; away from it the clearance only grows
    assert ms[0] == pytest.approx(1.0 - 0.05 - 0.5 ** 2 / (2 * 0.4), abs=0.03)
    assert ms[1] == pytest.approx(1.05) and first[0] == 40


def test_omni_needs_its_sideways_limits():
    for bad in ({"vy_max_mps": 0.0, "a_vy_mps2": 1.0}, {"vy_max_mps": 1.0, "a_vy_mps2": 0.0}):
        with pytest.raises(ConfigError, match="must be > 0 for model 'omni'"):
            robot_model(RobotConfig(model="omni", **bad))


def test_omni_records_vy_and_a_diff_drive_records_none():
    class _Sideways(_Turn):
        def plan(self, obs):
            return Decision((0.0, 0.0, 0.3), PlanStatus.OK, obs.goal_xy, ())

    ep = Simulator(_setup(OMNI)).run(_Sideways())
    assert ep.series["vy"][-1] == pytest.approx(0.3) and ep.series["vy"][0] == 0.0
    assert ep.series["y"][-1] > 5.5 and ep.series["x"][-1] == pytest.approx(5.0)
    assert ep.series["theta"][-1] == 0.0
    plain = Simulator(_setup(RobotConfig())).run(_Turn())
    assert "vy" not in plain.series


_OPEN = """\
name: open
map: {size_m: [7, 5], resolution_m: 0.1, border: true}
start: {x: 1.0, y: 1.0, theta_deg: 0}
time_limit_s: 20
window: {v_resolution_mps: 0.05, w_resolution_radps: 0.05}
"""
_OMNI_ROBOT = ("robot: {model: omni, v_min_mps: -0.5, v_max_mps: 1.0, a_v_mps2: 1.0, "
               "vy_max_mps: 0.6, a_vy_mps2: 1.0, w_max_radps: %s, a_w_radps2: 2.0}\n")


@pytest.mark.parametrize("planner", ["dwa", "fuzzy-dwa", "mppi"])
def test_every_planner_drives_an_omni_robot_to_its_goal(tmp_path, planner):
    from fuzzydwa.study.run import run_episode
    path = tmp_path / "ahead.yaml"
    path.write_text(_OPEN + "goal: {x: 5.5, y: 1.0}\n" + _OMNI_ROBOT % "1.0")
    ep = run_episode(path, planner, 0)
    assert ep.metrics["success"], ep.metrics
    assert "vy" in ep.series


def test_mppi_drives_an_omni_robot_sideways_where_a_diff_drive_cannot_turn(tmp_path):
    from fuzzydwa.study.run import run_episode
    path = tmp_path / "side.yaml"
    text = _OPEN + "goal: {x: 1.0, y: 4.0}\n"
    path.write_text(text + _OMNI_ROBOT % "0.05")  # it can hardly turn: 0.05 rad/s
    ep = run_episode(path, "mppi", 0)
    assert ep.metrics["success"] and ep.metrics["heading_change_rad"] < 0.5, ep.metrics
    assert np.max(ep.series["vy"]) > 0.3  # it got there sideways
    car = tmp_path / "dd.yaml"
    car.write_text(text + "robot: {v_max_mps: 1.0, a_v_mps2: 1.0, w_max_radps: 0.05}\n")
    assert not run_episode(car, "mppi", 0).metrics["success"]


@pytest.mark.parametrize("robot,needle", [
    ("{model: omni}", "vy_max_mps must be > 0 for model 'omni'"),
    ("{model: omni, vy_max_mps: 0.5}", "a_vy_mps2 must be > 0 for model 'omni'"),
    ("{model: omni, vy_max_mps: -0.5, a_vy_mps2: 1}", "vy_max_mps"),
])
def test_bad_omni_settings_are_one_line_and_exit_2(tmp_path, robot, needle):
    from click.testing import CliRunner

    from fuzzydwa.cli import cli
    path = tmp_path / "bad.yaml"
    path.write_text(_OPEN + "goal: {x: 5.5, y: 1.0}\n" + f"robot: {robot}\n")
    for planner in ("dwa", "mppi"):
        result = CliRunner().invoke(cli, ["run", str(path), "--planner", planner])
        assert result.exit_code == 2, (result.output, result.exception)
        lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
        assert len(lines) == 1 and needle in lines[0], lines
