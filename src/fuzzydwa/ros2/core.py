"""The controller node's cycle, without ROS: scans and odometry in, a command out.

:class:`ControllerCore` is what :mod:`fuzzydwa.ros2.controller` runs each cycle, on plain
arrays the node has read from its messages (:class:`ScanData`, :class:`OdomData`), so it is
tested and benchmarked without rclpy. It builds the observation the simulator builds under
``perception: lidar`` (:meth:`fuzzydwa.sim.simulator.SimRun.observe`): the scan through the
project's lidar pipeline (:class:`~fuzzydwa.perception.pipeline.LidarPerception`: a local
costmap over the known map, tracks of what moves), the odometry's pose, velocity and
covariance, and hands it to a planner built by
:func:`~fuzzydwa.planning.presets.factory.make_planner`
(the recovery and compensation layers around it). Fed what ``fuzzydwa ros2 sim`` publishes, it
makes the decisions ``fuzzydwa run`` makes on the same seed.

The watchdog: when the scan or the odometry is older than ``watchdog_s`` the command is zero
velocity (mode ``watchdog``) and the planner is not asked, as Nav2's controller server stops
the robot on stale data; the base brakes with its own limits.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.errors import FuzzyDWAError
from fuzzydwa.perception.pipeline import LidarPerception, Perceived
from fuzzydwa.planning.core.base import Decision, Observation, Planner, Problem
from fuzzydwa.planning.presets.factory import make_planner
from fuzzydwa.planning.presets.local import record_rollouts
from fuzzydwa.robot import robot_model
from fuzzydwa.ros2.params import NODE_NAME, ControllerSettings
from fuzzydwa.sim.simulator import exact_clearance_m
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.lidar import LidarConfig, Scan, lidar_preset, sensor_pose
from fuzzydwa.world.world import ObstacleState, World

__all__ = ["ScanData", "OdomData", "ScanError", "CycleResult", "ControllerCore",
           "scan_ranges", "lidar_for_scan"]

FloatArray = NDArray[np.float64]


class ScanError(FuzzyDWAError):
    """A scan the controller cannot read (its size does not match its angles, ...)."""


@dataclass(frozen=True)
class ScanData:
    """A ``sensor_msgs/LaserScan`` as arrays.

    Attributes:
        time_s: its stamp (s).
        ranges: ``(n,)`` ranges as sent (m; values outside the range limits are invalid).
        angle_min, angle_max, angle_increment: the beams (rad).
        range_min, range_max: the valid range (m).
    """

    time_s: float
    ranges: FloatArray
    angle_min: float
    angle_max: float
    angle_increment: float
    range_min: float
    range_max: float


@dataclass(frozen=True)
class OdomData:
    """A ``nav_msgs/Odometry`` as numbers.

    Attributes:
        time_s: its stamp (s).
        pose: ``(x, y, theta)`` in the global frame.
        velocity: ``(v, w)`` or ``(v, w, vy)`` in the robot frame (``vy``: the twist's
            ``linear.y``; the controller reads as many axes as its robot model commands).
        covariance: ``(3, 3)`` of ``(x, y, theta)`` (None: not given).
    """

    time_s: float
    pose: tuple[float, float, float]
    velocity: tuple[float, ...]
    covariance: FloatArray | None = None


@dataclass(frozen=True)
class CycleResult:
    """One cycle.

    Attributes:
        command: ``(v, w)`` to publish; ``(v, w, vy)`` for an omni robot (its model's
            ``command_axes``; ``vy`` is the Twist's ``linear.y``).
        mode: ``nominal`` or a recovery's, ``watchdog``, ``goal_reached``.
        time_s: the cycle's time (s).
        age_s: age of the oldest of scan and odometry (s).
        cycle_ms: perception and planning time (ms).
        decision: the planner's decision (None: the planner was not asked).
        perceived: the lidar pipeline's output this cycle.
        local_plan: ``(K, 2)`` the chosen command rolled out over the horizon.
    """

    command: tuple[float, ...]
    mode: str
    time_s: float
    age_s: float
    cycle_ms: float
    decision: Decision | None
    perceived: Perceived | None
    local_plan: FloatArray


def scan_ranges(scan: ScanData, where: str = "scan") -> FloatArray:
    """The scan's ranges in REP 117's convention: ``+inf`` no return, ``-inf`` too close.

    A value above ``range_max`` (or NaN) is no return, one below ``range_min`` too close.

    Raises:
        ScanError: the number of ranges does not match the angles, or the angles are not
            finite.
    """
    inc, a0, a1 = scan.angle_increment, scan.angle_min, scan.angle_max
    if not all(math.isfinite(v) for v in (inc, a0, a1, scan.range_min, scan.range_max)):
        raise ScanError("angles and range limits must be finite", where)
    n = len(scan.ranges)
    expected = 1 if inc == 0 else int(round((a1 - a0) / inc)) + 1
    if n != expected or n == 0:
        raise ScanError(f"{n} ranges do not match the angles: angle_min {a0:.6g}, angle_max "
                        f"{a1:.6g}, angle_increment {inc:.6g} make {expected} beams", where)
    r = np.asarray(scan.ranges, dtype=np.float64).copy()
    r[np.isnan(r) | (r > scan.range_max)] = np.inf
    r[r < scan.range_min] = -np.inf
    return r


def lidar_for_scan(scan: ScanData, preset: str) -> LidarConfig:
    """The lidar of a scan: its beams and range limits, the preset's noise and mounting.

    A scan of the preset's own beams (to a LaserScan's float32 precision) gets the preset's
    exact geometry, so the pipeline runs bit for bit as the simulator's.
    """
    base = lidar_preset(preset)
    n = len(scan.ranges)
    inc = float(scan.angle_increment)
    full = n > 1 and abs(n * inc - 2.0 * math.pi) < 1e-5
    fov = 360.0 if full else (math.degrees((n - 1) * inc) if n > 1 else base.fov_deg)
    if n == base.n_beams and abs(fov - base.fov_deg) < 1e-3:
        fov = base.fov_deg
    lo, hi = float(scan.range_min), float(scan.range_max)
    if abs(lo - base.min_range_m) < 1e-5 and abs(hi - base.max_range_m) < 1e-4:
        lo, hi = base.min_range_m, base.max_range_m
    return replace(base, fov_deg=fov, n_beams=n, min_range_m=lo, max_range_m=hi)


class ControllerCore:
    """The controller's state between cycles (see the module docstring).

    Args:
        settings: the node's validated parameters.
        clock: the timer of :attr:`CycleResult.cycle_ms`.
    """

    def __init__(self, settings: ControllerSettings, *, clock: object = time.perf_counter
                 ) -> None:
        self.settings = settings
        self._clock = clock
        self.scan: ScanData | None = None
        self._ranges: FloatArray | None = None
        self.odom: OdomData | None = None
        self.goal: tuple[float, float] | None = None
        self.known: OccupancyGrid | None = None
        self.planner: Planner | None = None
        self.perception: LidarPerception | None = None
        self._lidar: LidarConfig | None = None
        self._perceived: Perceived | None = None
        self._perceived_t = -math.inf
        self._version = 0
        self._lidar_version = 0
        self._reset_needed = True
        self._model = robot_model(settings.robot)
        self.cycles = 0
        self.given_obstacles: ObstacleState | None = None
        """Moving obstacles known otherwise (a simulator's list), planned with instead of
        the tracks; None: the tracks."""

    # -- inputs -------------------------------------------------------------------------------
    def configure(self, settings: ControllerSettings) -> None:
        """New parameters: the planner is rebuilt and reset before the next cycle."""
        self.settings = settings
        self._model = robot_model(settings.robot)
        self.planner = None
        self._reset_needed = True

    def set_map(self, grid: OccupancyGrid) -> None:
        """A new known map: the costmap starts again on it and the planner is reset."""
        self.known = grid
        self.perception = None
        self._perceived = None
        self._perceived_t = -math.inf
        self._version += 1
        self._reset_needed = True

    def set_goal(self, goal_xy: tuple[float, float]) -> None:
        """A new goal: the planner is reset (a route to it is planned).

        The same goal again changes nothing (a simulator sends its goal every cycle).
        """
        goal = (float(goal_xy[0]), float(goal_xy[1]))
        if goal != self.goal:
            self.goal = goal
            self._reset_needed = True

    def on_scan(self, scan: ScanData, where: str = "scan") -> None:
        """Keep a scan for the next cycle.

        Raises:
            ScanError: the scan cannot be read, or its beams differ from the first scan's
                (the earlier scan is kept).
        """
        ranges = scan_ranges(scan, where)
        if self._lidar is not None and len(ranges) != self._lidar.n_beams:
            raise ScanError(f"{len(ranges)} beams where the first scan had "
                            f"{self._lidar.n_beams}", where)
        if self._lidar is None:
            self._lidar = lidar_for_scan(scan, str(self.settings["lidar"]))
        self.scan, self._ranges = scan, ranges

    def on_odom(self, odom: OdomData) -> None:
        """Keep the odometry for the next cycle."""
        self.odom = odom

    # -- the cycle ----------------------------------------------------------------------------
    @property
    def ready(self) -> bool:
        """Whether a cycle can run: a goal, a scan and odometry."""
        return self.goal is not None and self.scan is not None and self.odom is not None

    def data_age(self, now: float) -> float:
        """Age of the oldest of the scan and the odometry at ``now`` (s; inf: none yet)."""
        if self.scan is None or self.odom is None:
            return math.inf
        return max(0.0, now - min(self.scan.time_s, self.odom.time_s))

    def _grid(self, pose: tuple[float, float, float]) -> OccupancyGrid:
        if self.known is None:  # map unknown: an empty local map around the start
            size = float(self.settings["map_size_m"])
            res = float(self.settings["map_resolution_m"])
            n = max(1, int(round(size / res)))
            self.known = OccupancyGrid(np.zeros((n, n), dtype=bool), res,
                                       (pose[0] - 0.5 * n * res, pose[1] - 0.5 * n * res),
                                       f"{NODE_NAME}: unknown map")
        return self.known

    def _build(self, pose: tuple[float, float, float]) -> None:
        s = self.settings
        grid = self._grid(pose)
        if self.perception is None:
            assert self._lidar is not None
            self.perception = LidarPerception(
                World.static(grid), self._lidar, exact_within_m=exact_clearance_m(s.robot,
                                                                                  s.window),
                dt_s=s.window.dt_s)
            self._lidar_version = 0
        if self.planner is None:
            if s.scenario is not None:  # the scenario's own parameters under these
                self.planner = s.scenario.planner(s.planner, dict(s.planner_params))
            else:
                self.planner = make_planner(s.planner, s.robot, s.window,
                                            dict(s.planner_params))
            if s["publish_rollouts"]:
                record_rollouts(self.planner)
        assert self.goal is not None
        self.planner.reset(Problem(pose, self.goal, grid, s.robot, s.window))
        self._reset_needed = False

    def _axes(self, values: tuple[float, ...]) -> tuple[float, ...]:
        """``values`` on the model's command axes: cut to them, missing ones 0 (``vy``)."""
        n = len(self._model.command_axes)
        return tuple([float(v) for v in values[:n]]) + (0.0,) * (n - len(values))

    def local_plan(self, pose: tuple[float, float, float], command: tuple[float, ...]
                   ) -> FloatArray:
        """``(K + 1, 2)`` the robot's path over the horizon at ``command`` (as rolled out)."""
        w = self.settings.window
        out = np.empty((w.steps + 1, 2))
        p = pose
        out[0] = p[:2]
        for k in range(w.steps):
            p = self._model.step(p, command, w.dt_s)
            out[k + 1] = p[:2]
        return out

    def cycle(self, now: float) -> CycleResult | None:
        """One cycle at ``now`` (the node's clock, s); None until :attr:`ready`."""
        if not self.ready:
            return None
        assert self.scan is not None and self.odom is not None and self.goal is not None
        t0 = self._clock()  # type: ignore[operator]
        odom = self.odom
        pose = odom.pose
        age = self.data_age(now)
        s = self.settings
        stop = self._axes(())
        if age > float(s["watchdog_s"]):
            return CycleResult(stop, "watchdog", now, age, 0.0, None, self._perceived,
                               np.asarray([pose[:2]], dtype=float))
        gx, gy = self.goal
        if math.hypot(gx - pose[0], gy - pose[1]) <= s.window.goal_tolerance_m:
            return CycleResult(stop, "goal_reached", now, age, 0.0, None,
                               self._perceived, np.asarray([pose[:2]], dtype=float))
        if self._reset_needed or self.planner is None:
            self._build(pose)
        assert self.perception is not None and self.planner is not None
        scan = self.scan
        if scan.time_s != self._perceived_t or self._perceived is None:
            assert self._ranges is not None and self._lidar is not None
            sp = sensor_pose(np.asarray(pose, dtype=float), self._lidar)
            p = self.perception.perceive(scan.time_s, Scan(self._ranges, self._lidar.angles(),
                                                           sp, scan.time_s), pose)
            if p.version != self._lidar_version:
                self._lidar_version = p.version
                self._version += 1
            self._perceived, self._perceived_t = p, scan.time_s
        p = self._perceived
        given = self.given_obstacles
        obs = Observation(now, pose, self._axes(odom.velocity), p.grid, self._version,
                          p.obstacles if given is None else given,
                          self.goal, pose_covariance=odom.covariance,
                          obstacle_covariance=p.covariance if given is None else None,
                          age_s=max(0.0, now - scan.time_s))
        decision = self.planner.plan(obs)
        cmd = self._axes(tuple(decision.command))  # a two-axis one on omni: vy = 0
        if not all(math.isfinite(c) for c in cmd):
            cmd = stop
        ms = (self._clock() - t0) * 1e3  # type: ignore[operator]
        self.cycles += 1
        return CycleResult(cmd, decision.mode, now, age, ms, decision, p,
                           self.local_plan(pose, cmd))


def diagnostics(result: CycleResult) -> Mapping[str, str]:
    """The cycle as key-value pairs: mode, status, weights, terms, timing (for the node)."""
    out = {"mode": result.mode, "cycle_ms": f"{result.cycle_ms:.3f}",
           "age_s": f"{result.age_s:.3f}", "v": f"{result.command[0]:.4f}",
           "w": f"{result.command[1]:.4f}"}
    if len(result.command) > 2:
        out["vy"] = f"{result.command[2]:.4f}"
    d = result.decision
    if d is not None:
        out["status"] = d.status.value
        out["n_admissible"] = str(d.n_admissible)
        names = d.weight_names or tuple(f"w{i}" for i in range(len(d.weights)))
        for n, v in zip(names, d.weights, strict=False):
            out[f"weight_{n}"] = f"{float(v):.4f}"
        for ts in d.terms:
            out[f"term_{ts.name}"] = f"{ts.weighted:.4f}"
        for k, v in d.info.items():
            out[f"input_{k}"] = f"{float(v):.4f}"
    return out
