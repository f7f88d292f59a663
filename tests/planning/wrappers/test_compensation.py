import math

import numpy as np
import pytest

from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.errors import PlannerError
from fuzzydwa.planning.core.base import Decision, Observation, PlanStatus, Problem
from fuzzydwa.planning.presets.factory import make_planner
from fuzzydwa.planning.wrappers.compensation import (
    CompensatingPlanner,
    CompensationConfig,
    ObstacleFilter,
    PoseFilter,
    compensation_config,
)
from fuzzydwa.robot import robot_model
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.world import ObstacleState


class _Echo:
    """A planner that drives a fixed command and keeps what it was shown."""

    name = "echo"
    global_path = None
    subgoals = None

    def __init__(self, command=(0.5, 0.0)):
        self.command = command
        self.seen: list[Observation] = []

    def reset(self, problem):
        self.seen.clear()

    def plan(self, obs):
        self.seen.append(obs)
        return Decision(self.command, PlanStatus.OK, obs.goal_xy, ())


def _problem(grid):
    return Problem((1.0, 1.0, 0.0), (8.0, 1.0), grid, RobotConfig(), WindowConfig())


def _obs(t, pose, velocity, grid, obstacles=None, **kw):
    return Observation(t, pose, velocity, grid, 0, obstacles or ObstacleState.empty(),
                       (8.0, 1.0), **kw)


@pytest.fixture
def grid():
    occ = np.zeros((40, 100), dtype=bool)
    occ[:, 60:] = True  # a wall at x = 6 m
    return OccupancyGrid(occ, 0.1)


def test_latency_prediction_uses_the_commands_in_flight(grid):
    inner = _Echo((0.5, 0.0))
    layer = CompensatingPlanner(inner, CompensationConfig(latency_s=0.2, pose_filter=False,
                                                          static_margin_m=0.0))
    layer.reset(_problem(grid))
    layer.plan(_obs(0.0, (1.0, 1.0, 0.0), (0.5, 0.0), grid))
    layer.plan(_obs(0.1, (1.05, 1.0, 0.0), (0.5, 0.0), grid))
    seen = inner.seen[-1]
    # two commands of 0.5 m/s act over [0.1, 0.3]: the planner plans from 0.1 m further on
    assert seen.pose[0] == pytest.approx(1.05 + 0.5 * 0.2)
    assert seen.time_s == pytest.approx(0.3)
    assert seen.velocity == pytest.approx((0.5, 0.0))


def test_latency_prediction_clamps_with_the_robot_model(grid):
    inner = _Echo((1.0, 0.0))
    layer = CompensatingPlanner(inner, CompensationConfig(latency_s=0.1, pose_filter=False,
                                                          static_margin_m=0.0))
    layer.reset(_problem(grid))
    layer.plan(_obs(0.0, (1.0, 1.0, 0.0), (0.0, 0.0), grid))
    layer.plan(_obs(0.1, (1.0, 1.0, 0.0), (0.0, 0.0), grid))
    model = robot_model(RobotConfig())
    v = model.clamp((1.0, 0.0), (0.0, 0.0), 0.1)
    assert inner.seen[-1].velocity == pytest.approx(v)  # 0.02 m/s, not the commanded 1 m/s


def test_pose_filter_is_exact_when_the_report_is():
    f = PoseFilter(CompensationConfig(), dt=0.1)
    model = robot_model(RobotConfig())
    pose = (0.0, 0.0, 0.3)
    f.update(0.0, pose, (0.0, 0.0), model, None)
    for k in range(1, 30):
        pose = model.step(pose, (0.4, 0.1), 0.1)
        est, _ = f.update(k * 0.1, pose, (0.4, 0.1), model, None)
        assert est == pose  # bit for bit


def test_pose_filter_reduces_jitter():
    rng = np.random.default_rng(3)
    f = PoseFilter(CompensationConfig(), dt=0.1)
    model = robot_model(RobotConfig())
    pose = (0.0, 0.0, 0.0)
    raw, est = [], []
    for k in range(300):
        if k:
            pose = model.step(pose, (0.5, 0.05), 0.1)
        rep = (pose[0] + rng.normal(0, 0.03), pose[1] + rng.normal(0, 0.03),
               pose[2] + rng.normal(0, 0.02))
        e, _ = f.update(k * 0.1, rep, (0.5, 0.05), model, None)
        if k > 50:
            raw.append(math.hypot(rep[0] - pose[0], rep[1] - pose[1]))
            est.append(math.hypot(e[0] - pose[0], e[1] - pose[1]))
    assert np.sqrt(np.mean(np.square(est))) < 0.6 * np.sqrt(np.mean(np.square(raw)))


def test_pose_filter_follows_a_relocalisation():
    f = PoseFilter(CompensationConfig(pose_gate_m=0.5), dt=0.1)
    model = robot_model(RobotConfig())
    f.update(0.0, (0.0, 0.0, 0.0), (0.0, 0.0), model, None)
    est, _ = f.update(0.1, (2.0, 0.0, 0.0), (0.0, 0.0), model, None)
    assert est == (2.0, 0.0, 0.0)


def test_obstacle_filter_smooths_velocity_noise():
    rng = np.random.default_rng(0)
    f = ObstacleFilter(CompensationConfig())
    errs_raw, errs = [], []
    for k in range(100):
        t = 0.1 * k
        truth_p = np.array([[1.0 + 0.6 * t, 2.0 - 0.3 * t]])
        truth_v = np.array([[0.6, -0.3]])
        meas = ObstacleState(truth_p + rng.normal(0, 0.05, (1, 2)),
                             truth_v + rng.normal(0, 0.1, (1, 2)), np.array([0.3]),
                             np.array([False]), np.array([4]))
        out, cov = f.update(t, meas, None)
        assert cov.shape == (1, 4, 4)
        if k > 20:
            errs_raw.append(np.linalg.norm(meas.velocity - truth_v))
            errs.append(np.linalg.norm(out.velocity - truth_v))
    assert np.mean(errs) < 0.75 * np.mean(errs_raw)  # about a third less


def test_obstacles_are_grown_with_their_uncertainty(grid):
    inner = _Echo()
    layer = CompensatingPlanner(inner, CompensationConfig(latency_s=0.0, inflate_sigmas=2.0))
    layer.reset(_problem(grid))
    obs = ObstacleState(np.array([[4.0, 1.0]]), np.zeros((1, 2)), np.array([0.3]),
                        np.array([False]), np.array([0]))
    layer.plan(_obs(0.0, (1.0, 1.0, 0.0), (0.0, 0.0), grid, obs))
    grown = inner.seen[-1].obstacles.size[0]
    assert grown > 0.3 + 2 * 0.05  # at least two position sigmas


def test_filtered_obstacles_come_with_their_covariance(grid):
    # raw reports are filtered here: the planner (its history predictor) is told how
    # uncertain they are; a tracker's estimates keep the tracker's covariance
    inner = _Echo()
    layer = CompensatingPlanner(inner, CompensationConfig(latency_s=0.0))
    layer.reset(_problem(grid))
    obs = ObstacleState(np.array([[4.0, 1.0], [5.0, 2.0]]), np.zeros((2, 2)),
                        np.array([0.3, 0.3]), np.array([False, False]), np.array([0, 1]))
    layer.plan(_obs(0.0, (1.0, 1.0, 0.0), (0.0, 0.0), grid, obs))
    cov = inner.seen[-1].obstacle_covariance
    assert cov is not None and cov.shape == (2, 4, 4) and np.all(np.diagonal(cov, 0, 1, 2) > 0)
    given = np.broadcast_to(np.eye(4) * 0.01, (2, 4, 4)).copy()
    layer.plan(_obs(0.1, (1.0, 1.0, 0.0), (0.0, 0.0), grid, obs, obstacle_covariance=given))
    assert inner.seen[-1].obstacle_covariance is given


def test_static_margin_lowers_the_distance_field(grid):
    inner = _Echo()
    layer = CompensatingPlanner(inner, CompensationConfig(latency_s=0.1, static_margin_m=0.05,
                                                          pose_filter=False,
                                                          estimate_latency=False))
    layer.reset(_problem(grid))
    layer.plan(_obs(0.0, (1.0, 1.0, 0.0), (0.0, 0.0), grid))
    seen = inner.seen[-1].known_grid
    assert seen.distance.at(5.0, 2.0) == pytest.approx(grid.distance.at(5.0, 2.0) - 0.05)
    layer.plan(_obs(0.1, (1.0, 1.0, 0.0), (0.0, 0.0), grid))
    assert inner.seen[-1].known_grid is seen  # one copy per map


def test_watchdog_stops_the_robot_on_stale_data(grid):
    inner = _Echo((0.8, 0.0))
    layer = CompensatingPlanner(inner, CompensationConfig(watchdog_s=0.3))
    layer.reset(_problem(grid))
    d = layer.plan(_obs(0.0, (1.0, 1.0, 0.0), (0.5, 0.1), grid, age_s=0.5))
    assert d.mode == "watchdog"
    assert abs(d.command[0]) < 0.5 and abs(d.command[1]) < 0.1  # braking, on its arc
    assert not inner.seen  # the planner was not asked with stale data
    assert layer.watchdog_stops == 1


def test_latency_compensation_keeps_a_late_robot_out_of_a_wall(grid):
    """A base one cycle late: with the layer the robot stops short of the wall."""
    robot, window = RobotConfig(), WindowConfig()
    model = robot_model(robot)
    results = {}
    for comp in (False, {"latency_s": 0.3, "pose_filter": False, "obstacle_filter": False,
                         "static_margin_m": 0.0}):
        planner = make_planner("dwa", robot, window, {"weights": (0.05, 0.0, 0.95),
                                                      "compensation": comp})
        planner.reset(Problem((3.0, 2.0, 0.0), (9.0, 2.0), grid, robot, window))
        pose, vel = (3.0, 2.0, 0.0), (1.0, 0.0)
        queue = [(1.0, 0.0)] * 3  # 0.3 s of latency
        worst = math.inf
        for k in range(120):
            d = planner.plan(Observation(0.1 * k, pose, vel, grid, 0, ObstacleState.empty(),
                                         (9.0, 2.0)))
            queue.append(d.command)
            vel = model.clamp(queue.pop(0), vel, 0.1)
            pose = model.step(pose, vel, 0.1)
            worst = min(worst, grid.distance.at(pose[0], pose[1]) - robot.radius_m)
        results[bool(comp)] = worst
    assert results[False] < 0  # the late robot hits the wall
    assert results[True] > 0  # the compensated one does not


def test_bad_settings_give_one_line():
    with pytest.raises(PlannerError, match="latency_s must be >= 0"):
        compensation_config({"latency_s": -0.1})
    with pytest.raises(PlannerError, match="did you mean 'latency_s'"):
        compensation_config({"latency": 0.1})
    with pytest.raises(PlannerError, match="watchdog_s must be > 0"):
        compensation_config({"watchdog_s": 0})
    with pytest.raises(PlannerError, match="enabled must be true or false"):
        compensation_config({"enabled": "yes"})
    with pytest.raises(PlannerError, match="must be a number"):
        compensation_config({"latency_s": "fast"})


def test_make_planner_wraps_when_asked_and_scenarios_ask_by_default():
    from fuzzydwa.scenario.build import load_scenario

    p = make_planner("fuzzy-dwa", RobotConfig(), WindowConfig(), {"compensation": {}})
    assert isinstance(p, CompensatingPlanner)
    for params in ({}, {"compensation": False}):
        bare = make_planner("fuzzy-dwa", RobotConfig(), WindowConfig(), params)
        assert not isinstance(bare, CompensatingPlanner)
    assert isinstance(load_scenario("open-field").planner("dwa"), CompensatingPlanner)
    assert not isinstance(load_scenario("open-field").planner("dwa", {"compensation": False}),
                          CompensatingPlanner)


@pytest.mark.parametrize("delay", [0, 1, 2])
def test_the_latency_is_measured_from_commands_and_velocities(delay):
    from fuzzydwa.planning.wrappers.compensation import LatencyEstimator

    robot = RobotConfig()
    model = robot_model(robot)
    est = LatencyEstimator(CompensationConfig(latency_s=0.1, max_latency_s=0.3), model, 0.1)
    rng = np.random.default_rng(delay)
    vel, queue, got = (0.0, 0.0), [(0.0, 0.0)] * delay, 0.1
    for _ in range(150):
        got = est.update(vel)
        cmd = (float(rng.uniform(0, 1)), float(rng.uniform(-0.3, 0.3)))
        est.issued(cmd, 0.0)
        queue.append(cmd)
        vel = model.clamp(queue.pop(0), vel, 0.1)  # the base acts `delay` cycles late
    assert got == pytest.approx(0.1 * delay)


def test_a_planner_assuming_latency_plans_for_none_where_the_base_acts_at_once(grid):
    inner = _Echo((0.5, 0.0))
    layer = CompensatingPlanner(inner, CompensationConfig(latency_s=0.1, pose_filter=False))
    layer.reset(_problem(grid))
    model = robot_model(RobotConfig())
    pose, vel = (1.0, 1.0, 0.0), (0.0, 0.0)
    rng = np.random.default_rng(0)
    for k in range(60):
        inner.command = (float(rng.uniform(0, 1)), float(rng.uniform(-0.3, 0.3)))
        d = layer.plan(_obs(0.1 * k, pose, vel, grid))
        vel = model.clamp(d.command, vel, 0.1)
        pose = model.step(pose, vel, 0.1)
    last = inner.seen[-1]
    assert last.time_s == pytest.approx(5.9)  # no time shift: the latency measured is 0
