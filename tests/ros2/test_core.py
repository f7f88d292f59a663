"""The controller's cycle without ROS: fed what the sim node publishes, it drives as run does."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from fuzzydwa.planning.core.base import Decision, PlanStatus
from fuzzydwa.ros2.core import ControllerCore, OdomData, ScanData, ScanError
from fuzzydwa.ros2.params import controller_settings
from fuzzydwa.scenario.build import load_scenario, with_realism
from fuzzydwa.sim.simulator import SimRun, Simulator
from fuzzydwa.study.run import simulate

LIDAR = {"perception": "lidar"}


def scan_of(run: SimRun) -> ScanData:
    """The LaserScan the sim node publishes for this cycle (float32 fields, as on the wire)."""
    assert run.scan is not None and run._lidar is not None
    c = run._lidar.lidar.config
    f = np.float32
    return ScanData(run.t, run.scan.ranges.astype(f).astype(float), float(f(c.angle_min)),
                    float(f(c.angle_max)), float(f(c.angle_increment)),
                    float(f(c.min_range_m)), float(f(c.max_range_m)))


def drive(scenario: str, seed: int, values: dict | None = None):
    """An episode of ``scenario`` whose commands come from a ControllerCore."""
    sc = with_realism(load_scenario(scenario), LIDAR)
    setup = sc.setup(seed)
    core = ControllerCore(controller_settings({"scenario": scenario, **(values or {})}))
    core.set_map(setup.world.known)
    core.set_goal(setup.goal_xy)
    run = Simulator(setup).start()
    while not run.done:
        run.observe()
        core.on_scan(scan_of(run))
        assert run.odometry is not None
        core.on_odom(OdomData(run.t, run.odometry, run.velocity, run._pose_model.covariance()))
        r = core.cycle(run.t)
        assert r is not None
        cmd = r.command
        run.advance(Decision(cmd, PlanStatus.OK, setup.goal_xy, (),
                             reverse_mps=max(0.0, -cmd[0])))
    return run.episode("core"), sc, setup


def test_core_drives_the_tiny_room_as_run_does(tiny_room: Callable[..., Path]) -> None:
    path = str(tiny_room("core-room"))
    ours, sc, _ = drive(path, 3)
    ref, _ = simulate(sc, None, 3)
    assert ours.outcome == ref.outcome
    for k in ("time_s", "path_length_m", "collisions", "min_clearance_m"):
        assert ours.metrics[k] == ref.metrics[k], k
    np.testing.assert_array_equal(ours.series["x"], ref.series["x"])
    np.testing.assert_array_equal(ours.series["y"], ref.series["y"])


def _scan(n: int, t: float = 0.0) -> ScanData:
    inc = 2 * math.pi / 800
    return ScanData(t, np.full(n, 5.0), -math.pi, -math.pi + 799 * inc, inc, 0.15, 12.0)


def test_scan_whose_size_does_not_match_its_angles_is_one_line() -> None:
    core = ControllerCore(controller_settings({}))
    with pytest.raises(ScanError) as err:
        core.on_scan(_scan(500), "/scan")
    msg = str(err.value)
    assert msg == ("/scan: 500 ranges do not match the angles: angle_min -3.14159, angle_max "
                   "3.13374, angle_increment 0.00785398 make 800 beams")
    assert core.scan is None  # nothing kept


def test_ranges_outside_the_limits_follow_rep_117() -> None:
    core = ControllerCore(controller_settings({}))
    s = _scan(800)
    r = s.ranges.copy()
    r[:3] = [0.05, 20.0, np.nan]
    core.on_scan(ScanData(0.0, r, s.angle_min, s.angle_max, s.angle_increment, 0.15, 12.0))
    assert core._ranges is not None
    assert core._ranges[0] == -np.inf and core._ranges[1] == np.inf and core._ranges[2] == np.inf


def test_watchdog_zero_velocity_when_scan_is_older_than_the_limit() -> None:
    core = ControllerCore(controller_settings({"watchdog_s": 0.3}))
    core.set_goal((10.0, 0.0))
    core.on_scan(_scan(800, t=1.0))
    core.on_odom(OdomData(1.0, (0.0, 0.0, 0.0), (0.5, 0.1)))
    fresh = core.cycle(1.0)
    assert fresh is not None and fresh.mode != "watchdog"
    core.on_odom(OdomData(1.25, (0.05, 0.0, 0.0), (0.5, 0.1)))
    within = core.cycle(1.25)  # 0.25 s old: within the limit
    assert within is not None and within.mode != "watchdog"
    core.on_odom(OdomData(1.4, (0.1, 0.0, 0.0), (0.5, 0.1)))
    stale = core.cycle(1.4)
    assert stale is not None and stale.mode == "watchdog" and stale.command == (0.0, 0.0)


def _seen_velocity(values: dict, odom_velocity: tuple[float, ...]) -> tuple[tuple, tuple]:
    """The velocity a core's planner is given for ``odom_velocity``, and its command."""
    core = ControllerCore(controller_settings(values))
    core.set_goal((0.0, 3.0))
    seen: list[tuple[float, ...]] = []
    core.on_scan(_scan(800, t=0.0))
    core.on_odom(OdomData(0.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)))
    assert core.cycle(0.0) is not None  # builds the planner
    assert core.planner is not None
    plan = core.planner.plan
    core.planner.plan = lambda obs: (seen.append(obs.velocity), plan(obs))[1]  # type: ignore
    core.on_scan(_scan(800, t=0.1))
    core.on_odom(OdomData(0.1, (0.0, 0.0, 0.0), odom_velocity))
    r = core.cycle(0.1)
    assert r is not None
    return seen[0], r.command


def test_an_omni_core_reads_vy_from_odometry_and_commands_three_axes() -> None:
    seen, cmd = _seen_velocity({"robot.preset": "ridgeback"}, (0.1, 0.0, 0.2))
    assert seen == (0.1, 0.0, 0.2)
    assert len(cmd) == 3
    # a two-axis robot keeps (v, w) of an odometry that has a linear.y
    seen, cmd = _seen_velocity({}, (0.1, 0.0, 0.2))
    assert seen == (0.1, 0.0) and len(cmd) == 2
