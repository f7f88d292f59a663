import math

import numpy as np
import pytest

from fuzzydwa.config import RobotConfig
from fuzzydwa.errors import ConfigError, ScenarioError
from fuzzydwa.planning.core.base import PlannerLayer
from fuzzydwa.robot import robot_model
from fuzzydwa.scenario.build import load_scenario, with_realism
from fuzzydwa.sim.realism import (
    IDEAL,
    REALISM_PRESETS,
    Actuator,
    ObstaclePerception,
    PoseModel,
    RealismConfig,
    realism_config,
)
from fuzzydwa.sim.simulator import Simulator
from fuzzydwa.world.world import ObstacleState

WORLD = "random:3?size_m=10,10&density=0.04&dynamic=2&min_separation_m=6&time_limit_s=40"


def test_presets_and_overrides():
    assert realism_config(None) is IDEAL and IDEAL.is_ideal
    typical = realism_config("typical")
    assert not typical.is_ideal and typical.latency_s == pytest.approx(0.1)
    custom = realism_config({"preset": "typical", "latency_s": 0.15})
    assert custom.latency_s == 0.15 and custom.pose_noise_m == typical.pose_noise_m
    assert set(REALISM_PRESETS) == {"ideal", "typical", "harsh"}


@pytest.mark.parametrize("value, message", [
    ("typcal", "did you mean 'typical'"),
    ({"pose_noise_m": -0.1}, "pose_noise_m must be >= 0"),
    ({"fov_deg": 400}, r"fov_deg must be in \(0, 360\]"),
    ({"latency": 0.1}, "did you mean 'latency_s'"),
    ({"miss_prob": 1.0}, r"miss_prob must be in \[0, 1\)"),
    ({"perception": "lidr"}, "unknown perception"),
    ({"latency_s": "slow"}, "latency_s must be a number"),
    (3, "must be a preset name"),
])
def test_bad_settings_give_one_line(value, message):
    with pytest.raises(ConfigError, match=message) as err:
        realism_config(value)
    assert "\n" not in str(err.value)


def test_latency_over_the_time_limit_is_refused():
    sc = with_realism(load_scenario(WORLD), {"latency_s": 100.0})
    with pytest.raises(ScenarioError, match="latency_s .* must be below the time limit"):
        sc.setup(0)


def test_actuator_applies_a_command_after_its_latency():
    robot = RobotConfig()
    cfg = RealismConfig(latency_s=0.25, substep_s=0.01)
    act = Actuator(cfg, robot, robot_model(robot), np.random.default_rng(0))
    pose, vel = (0.0, 0.0, 0.0), (0.5, 0.0)
    act._active = ((0.5, 0.0), 0.0)  # the base is driving 0.5 m/s already
    act.command(0.0, (0.0, 0.0), 0.0)  # stop, decided at t = 0
    speeds = []
    for k in range(5):
        pose, vel, _, _ = act.run(0.1 * k, 0.1, pose, vel)
        speeds.append(vel[0])
    assert speeds[0] == pytest.approx(0.5) and speeds[1] == pytest.approx(0.5)
    assert speeds[2] < 0.5  # braking starts at 0.25 s
    assert speeds[4] < speeds[2]


def test_actuator_first_order_lag():
    robot = RobotConfig(a_v_mps2=100.0)
    cfg = RealismConfig(tau_v_s=0.2, substep_s=0.001)
    act = Actuator(cfg, robot, robot_model(robot), np.random.default_rng(0))
    act.command(0.0, (1.0, 0.0), 0.0)
    pose, vel = (0.0, 0.0, 0.0), (0.0, 0.0)
    pose, vel, _, _ = act.run(0.0, 0.2, pose, vel)
    assert vel[0] == pytest.approx(1.0 - math.exp(-1.0), abs=0.01)  # one time constant


def test_pose_model_error_is_bounded_and_jitters():
    cfg = RealismConfig(pose_noise_m=0.02, drift_per_m=0.1, correction_s=2.0, max_drift_m=0.1)
    model = PoseModel(cfg, np.random.default_rng(1))
    errs = []
    for _ in range(2000):
        model.advance(0.05, 0.01, 0.1)
        assert math.hypot(*model.drift[:2]) <= 0.1 + 1e-12
        est = model.estimate((1.0, 2.0, 0.0))
        errs.append(math.hypot(est[0] - 1.0, est[1] - 2.0))
    assert 0.01 < np.mean(errs) < 0.15


def test_tracked_perception_noise_misses_and_field_of_view():
    cfg = RealismConfig(perception="tracked", track_noise_m=0.05, track_vnoise_mps=0.1,
                        miss_prob=0.2, fov_deg=180.0)
    per = ObstaclePerception(cfg, np.random.default_rng(2))
    truth = ObstacleState(np.array([[2.0, 0.0], [-2.0, 0.0]]), np.array([[0.5, 0.0]] * 2),
                          np.array([0.3, 0.3]), np.array([False, False]), np.array([0, 1]))
    seen_front = seen_back = 0
    dv = []
    for _ in range(500):
        out, cov = per.perceive(truth, (0.0, 0.0, 0.0))
        assert cov.shape == (len(out), 4, 4)
        seen_front += int((out.index == 0).sum())
        seen_back += int((out.index == 1).sum())
        dv.extend((out.velocity[out.index == 0] - [0.5, 0.0]).ravel())
    assert seen_back == 0  # behind the robot, out of a 180 deg view
    assert 0.72 < seen_front / 500 < 0.88  # missed a fifth of the time
    assert np.std(dv) == pytest.approx(0.1, rel=0.15)


def test_ideal_runs_are_untouched_and_realistic_runs_reproducible():
    sc = load_scenario(WORLD)
    a = Simulator(sc.setup(0)).run(sc.planner("fuzzy-dwa"))
    b = Simulator(with_realism(sc, "ideal").setup(0)).run(sc.planner("fuzzy-dwa"))
    assert np.array_equal(a.series["x"], b.series["x"])
    typ = with_realism(sc, "typical")
    c = Simulator(typ.setup(0)).run(typ.planner("fuzzy-dwa"))
    d = Simulator(typ.setup(0)).run(typ.planner("fuzzy-dwa"))
    assert np.array_equal(c.series["x"], d.series["x"])  # the same seed, the same run
    assert not np.array_equal(a.series["x"][:50], c.series["x"][:50])
    for key in ("pose_error_rmse_m", "track_pos_rmse_m", "track_vel_rmse_mps",
                "missed_track_share", "watchdog_time_s"):
        assert key in c.metrics
    assert 0.0 < c.metrics["pose_error_rmse_m"] < 0.2
    assert "est_x" in c.series and len(c.series["est_x"]) == len(c.series["x"])


def test_data_loss_triggers_the_watchdog():
    sc = with_realism(load_scenario(WORLD), {"preset": "typical", "data_loss": 0.9})
    ep = Simulator(sc.setup(0)).run(sc.planner("fuzzy-dwa", {"compensation":
                                                             {"watchdog_s": 0.3}}))
    assert ep.metrics["watchdog_time_s"] > 0
    assert np.any(ep.series["mode"] == 5)


class _Told(PlannerLayer):
    """Keeps the pose each observation gave the planner."""

    def __init__(self, inner):
        super().__init__(inner)
        self.poses = []

    def reset(self, problem):
        self.poses = []
        return self.inner.reset(problem)

    def plan(self, obs):
        self.poses.append(obs.pose)
        return self.inner.plan(obs)


def test_with_the_lidar_the_planner_reads_the_smooth_odometry_frame_pose():
    """The lidar costmap and tracks are in the odometry frame: the planner's pose is the
    odometry pose (the truth and the slow drift), not the localiser's jittering estimate,
    which the records keep as the pose error."""
    sc = with_realism(load_scenario(WORLD), {"preset": "typical", "data_loss": 0.0,
                                              "drift_per_m": 0.0, "drift_per_rad": 0.0})
    told = _Told(sc.planner("fuzzy-dwa"))
    ep = Simulator(sc.setup(0)).run(told)
    got = np.asarray(told.poses)
    n = len(got)
    truth = np.stack([ep.series["x"], ep.series["y"]], axis=1)[:n]
    # without drift the odometry pose is the truth (to rounding); the estimate jitters
    assert np.abs(got[:, :2] - truth).max() < 1e-9
    est = np.stack([ep.series["est_x"], ep.series["est_y"]], axis=1)[:n]
    assert np.sqrt(np.mean(np.sum((est - truth) ** 2, axis=1))) > 0.01
    assert ep.metrics["pose_error_rmse_m"] > 0.01
