"""The compensation layer: what a planner needs between a real robot's information and its rules.

Every planner rule (the window, the rollouts, the braking continuation, the lanes) assumes
that the robot is where the observation says, that the moving obstacles are where and as fast
as it says, and that a command acts at once. A robot has none of that: the pose comes from a
localiser that jitters by centimetres, a tracker's obstacle velocities are off by a tenth of a
metre per second, and a base applies a command 50-150 ms after the scan it came from. This
layer wraps any planner (outside the recovery layer, so every behaviour sees the same
estimate) and hands it an :class:`~fuzzydwa.planning.core.base.Observation` that is honest about
those three things; the rules themselves stay one definition each, unchanged (the layer
changes only the planner's inputs):

* **Pose filter** (a Kalman filter on ``(x, y, theta)``): the reported pose is fused with
  dead reckoning from the reported velocity (odometry), as ``robot_localization``'s EKF fuses
  odometry with AMCL. Its measurement noise is the observation's ``pose_covariance`` when it
  has one; otherwise it is learnt from the innovations (covariance matching, starting from
  ``pose_sigma_m`` / ``heading_sigma_rad``), so an exact report is soon taken as it is. Its
  process noise grows with the distance and turn driven (``odometry_sigma``). A jump larger
  than ``pose_gate_m`` (a relocalisation) resets it to the report. Where the report equals
  the prediction (the ideal simulator) the estimate is the report, bit for bit.
* **Obstacle filter**: where the observation's obstacles come without a covariance (raw
  detections), a constant-velocity Kalman filter per sensed obstacle (by its ``index``),
  position and velocity both measured, with a noise learnt like the pose's (from
  ``obstacle_sigma_m`` / ``obstacle_vsigma_mps``), white acceleration ``obstacle_accel_mps2``
  and a manoeuvre gate (a shuttle's reversal restarts it); the planner is given the filter's
  covariance with them (its history predictor widens its match tolerances by it: with the
  outside check's 0.1 m/s of velocity noise, runs with a collision 3 -> 1 of 40,
  docs/performance.md, Realism). Obstacles that come with a covariance are a tracker's
  estimates already and are used as they are. A filtered obstacle
  may be grown by ``inflate_sigmas`` standard deviations of its position estimate plus its
  velocity's over ``inflate_horizon_s`` (0 by default). Under ``realism: typical`` (lidar tracks) on
  dynamic.yaml's random worlds, filtering the tracks again and growing them with the tracker's
  covariance gave 13 and 16 runs with a collision of 60 where using them as they are gave 7
  (docs/performance.md, Realism).
* **Static margin**: while a latency is compensated, the map's distance field is lowered by
  ``static_margin_m`` (1 cm): a robot whose command acts late would otherwise creep, a
  millimetre a cycle, into a wall it stands at.
* **Latency compensation**: a command decided now acts ``latency_s`` later, after the commands
  already in flight. The layer keeps the commands it issued and predicts, with the robot
  model's own ``clamp`` and ``step``, the state at the moment the new command takes effect;
  the planner plans from there (the obstacles advanced to the same instant). A planner that
  assumes latency where there is none plans from one step ahead of the robot, whose braking
  then starts earlier than planned: conservative.
* **Watchdog**: sensor data older than ``watchdog_s`` (the observation's ``age_s``) stops the
  robot with the model's braking step (mode ``watchdog``), as Nav2's controller server stops
  on a stale costmap or odometry.

The defaults are set for a typical robot (docs/design.md, "Realism"): 0.1 s of latency,
localisation noise of 3 cm and 0.02 rad, a tracker's 5 cm and 0.1 m/s; the obstacle filter's
0.1 m/s^2 and the growth of one sigma were chosen on development worlds (docs/performance.md,
"Realism"). ``compensation: false`` in the planner parameters gives the bare planner.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import validate_values
from fuzzydwa.errors import ConfigError, PlannerError
from fuzzydwa.planning.core.base import Decision, Observation, PlannerLayer, PlanStatus, Problem
from fuzzydwa.registry import suggest
from fuzzydwa.robot import planar_speed, robot_model
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.world import ObstacleState

__all__ = ["CompensationConfig", "CompensatingPlanner", "compensation_config",
           "with_compensation", "ObstacleFilter", "PoseFilter", "predict_state"]

FloatArray = NDArray[np.float64]

_MANOEUVRE_GATE = 18.47
"""The chi-square 99.9 % quantile for 4 degrees of freedom: an obstacle's innovation beyond it
is a manoeuvre the constant-velocity filter does not follow."""

_EYE3 = np.eye(3)
_EYE3.flags.writeable = False
_EYE4 = np.eye(4)
_EYE4.flags.writeable = False
_FLOOR4 = np.full(4, 1e-8)
_FLOOR4.flags.writeable = False
"""The filters' identities and the obstacle filter's noise floor, made once (read only)."""


@dataclass(frozen=True)
class CompensationConfig:
    """What the compensation layer assumes about the robot (see the module docstring).

    Attributes:
        enabled: wrap the planner (False: the bare planner reads the observation as it is).
        latency_s: time from a decision to the command acting on the base (s); 0: none. With
            ``estimate_latency``, the assumption until the base's measured velocities show
            otherwise.
        estimate_latency: measure the latency: each cycle the reported velocity is compared
            with what each of the last commands, issued 0, 1, ... cycles earlier, would have
            made of the previous one (the robot model's clamp); the delay whose prediction has
            matched best over the last few seconds (ties to ``latency_s``) is the latency, in
            whole control periods up to ``max_latency_s``. A base that acts at once is then
            planned for as one (no prediction), a late one as late as it is.
        max_latency_s: the longest latency looked for (s).
        pose_filter: fuse the reported pose with odometry.
        pose_sigma_m, heading_sigma_rad: the reported pose's noise when the observation has no
            covariance (m, rad).
        odometry_sigma: odometry's error per metre driven and per radian turned (fraction).
        pose_gate_m: a report this far from the prediction resets the filter (m).
        adapt_noise: where the observation brings no covariance, the filters learn the
            reports' noise from their innovations (starting from the sigmas below).
        static_margin_m: while a latency is compensated, the static map's obstacles are given
            to the planner this much closer (its distance field lowered), for the latency
            prediction's error (m; 0: the map as it is).
        obstacle_filter: filter the sensed moving obstacles per index.
        obstacle_sigma_m, obstacle_vsigma_mps: their noise when the observation has no
            covariance (m, m/s).
        obstacle_accel_mps2: how hard they change velocity, the square root of the white
            acceleration's spectral density (a velocity change of about this much per second;
            m/s^2). A measurement that breaks with the filter by more than the 99.9 % gate
            of its innovation (an obstacle that reversed or turned sharply) restarts it there.
        obstacle_forget_s: an obstacle unseen this long starts a new filter (s).
        inflate_sigmas: filtered obstacles are grown by this many standard deviations (0, the
            default: not grown; on the paper's one-way layout one sigma sent fuzzy-dwa round
            the grown obstacles, 113 s and 64 m where it takes 51 s and 31 m, and it changed
            no safety number measurably: docs/performance.md, Realism).
        inflate_horizon_s: the velocity estimate's deviation counts over this long (s).
        watchdog_s: sensor data older than this stops the robot (s; ``inf``: never).
    """

    enabled: bool = True
    latency_s: float = 0.1
    estimate_latency: bool = True
    max_latency_s: float = 0.3
    pose_filter: bool = True
    pose_sigma_m: float = 0.03
    heading_sigma_rad: float = 0.02
    odometry_sigma: float = 0.02
    pose_gate_m: float = 0.5
    adapt_noise: bool = True
    static_margin_m: float = 0.01
    obstacle_filter: bool = True
    obstacle_sigma_m: float = 0.05
    obstacle_vsigma_mps: float = 0.1
    obstacle_accel_mps2: float = 0.1
    obstacle_forget_s: float = 1.0
    inflate_sigmas: float = 0.0
    inflate_horizon_s: float = 1.0
    watchdog_s: float = 0.5

    def __post_init__(self) -> None:
        for name in ("enabled", "pose_filter", "obstacle_filter", "adapt_noise",
                     "estimate_latency"):
            if not isinstance(getattr(self, name), bool):
                raise PlannerError(f"{name} must be true or false, got "
                                   f"{getattr(self, name)!r}", "compensation")
        for f in fields(self):
            v = getattr(self, f.name)
            if f.type in ("float", float) and (isinstance(v, bool)
                                                or not isinstance(v, int | float)):
                raise PlannerError(f"{f.name} must be a number, got {v!r}", "compensation")
        values = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "watchdog_s"}
        try:
            validate_values(values, "compensation",
                            positive=("pose_gate_m", "obstacle_accel_mps2",
                                      "obstacle_forget_s"),
                            non_negative=("latency_s", "max_latency_s", "pose_sigma_m",
                                          "heading_sigma_rad",
                                          "odometry_sigma", "obstacle_sigma_m",
                                          "static_margin_m",
                                          "obstacle_vsigma_mps", "inflate_sigmas",
                                          "inflate_horizon_s"))
        except ConfigError as exc:
            raise PlannerError(exc.message, "compensation") from None
        if math.isnan(self.watchdog_s) or self.watchdog_s <= 0:
            raise PlannerError(f"watchdog_s must be > 0 (inf: never), got {self.watchdog_s}",
                               "compensation")


def compensation_config(value: CompensationConfig | Mapping[str, Any] | bool | None
                        ) -> CompensationConfig:
    """A :class:`CompensationConfig` from a config, a mapping of its fields, a bool or None.

    Raises:
        PlannerError: an unknown key (with a suggestion) or an invalid value.
    """
    if value is None:
        return CompensationConfig()
    if isinstance(value, CompensationConfig):
        return value
    if isinstance(value, bool):
        return CompensationConfig(enabled=value)
    if not isinstance(value, Mapping):
        raise PlannerError(f"must be a mapping of compensation settings (e.g. "
                           f"{{latency_s: 0.15}}) or true/false, got {value!r}", "compensation")
    names = sorted(f.name for f in fields(CompensationConfig))
    for key in value:
        if key not in names:
            hint = suggest(str(key), names, f" (allowed: {', '.join(names)})")
            raise PlannerError(f"unknown key '{key}'{hint}", "compensation")
    kwargs: dict[str, Any] = {k: (float(v) if isinstance(v, int) and not isinstance(v, bool)
                                  else v) for k, v in value.items()}
    return CompensationConfig(**kwargs)


def predict_state(model: Any, pose: tuple[float, float, float], velocity: tuple[float, ...],
                  pieces: list[tuple[float, tuple[float, ...], float]]
                  ) -> tuple[tuple[float, float, float], tuple[float, ...]]:
    """The pose and velocity after ``pieces`` of ``(duration, command, reverse_mps)``.

    Each piece's command is clamped to what the robot model reaches from the velocity in that
    piece's duration and applied with the model's step: the motion the simulator gives the
    same commands.
    """
    for d, cmd, reverse in pieces:
        if d <= 0:
            continue
        velocity = model.clamp(cmd, velocity, d, reverse_mps=reverse)
        pose = model.step(pose, velocity, d)
    return pose, velocity


_ADAPT = 0.05
"""Forgetting factor of the noise estimates (about 20 cycles of memory)."""


def _adapt(noise: FloatArray, excess: FloatArray, floor: FloatArray) -> FloatArray:
    """The noise variances after one more innovation (Mehra's covariance matching).

    ``excess`` is the squared innovation less the prediction's own variance: what the report
    added. An exponential average of it estimates the report's noise (Mehra, IEEE TAC 1972,
    "Approaches to adaptive filtering"), floored; a filter told nothing about its sensor
    learns it, so exact reports (the ideal world) are soon taken as they are and noisy ones
    are smoothed as their noise asks.
    """
    return np.maximum((1.0 - _ADAPT) * noise + _ADAPT * np.maximum(excess, 0.0), floor)


class PoseFilter:
    """A Kalman filter of ``(x, y, theta)`` fusing reported poses with odometry (see module)."""

    def __init__(self, config: CompensationConfig, dt: float = 0.1) -> None:
        self.config = config
        self.dt = dt
        self.reset()

    def reset(self) -> None:
        """Forget the estimate (and start the noise estimate at the configured one)."""
        c = self.config
        self.x: FloatArray | None = None
        self.p = np.zeros((3, 3))
        self.t = 0.0
        self.noise = np.array([c.pose_sigma_m ** 2, c.pose_sigma_m ** 2,
                               c.heading_sigma_rad ** 2])
        """The report's noise variances the filter assumes (adapted when not reported)."""
        self._floor = np.array([1e-8, 1e-8, 1e-10])

    def update(self, t: float, pose: tuple[float, float, float], velocity: tuple[float, ...],
               model: Any, covariance: FloatArray | None) -> tuple[tuple[float, float, float],
                                                                   FloatArray]:
        """The estimate at ``t`` from the report ``pose`` and the velocity driven since."""
        c = self.config
        r = (np.asarray(covariance, dtype=float).reshape(3, 3) if covariance is not None
             else np.diag(self.noise))
        z = np.array(pose, dtype=float)
        if self.x is None or t <= self.t:
            self.x, self.p, self.t = z, r.copy(), t
            return pose, self.p
        dt = t - self.t
        if abs(dt - self.dt) < 1e-9:
            dt = self.dt  # one control period (k dt - (k - 1) dt is not dt in floating point)
        self.t = t
        x0 = (float(self.x[0]), float(self.x[1]), float(self.x[2]))
        pred = model.step(x0, velocity, dt)
        # odometry's error grows with the distance and the turn driven
        ds, dth = planar_speed(velocity) * dt, abs(velocity[1]) * dt
        q = (c.odometry_sigma * ds) ** 2 + 1e-8
        qth = (c.odometry_sigma * dth) ** 2 + 1e-8
        p = self.p + np.diag([q, q, qth])
        innov = z - np.asarray(pred)
        innov[2] = math.atan2(math.sin(innov[2]), math.cos(innov[2]))
        if math.hypot(innov[0], innov[1]) > c.pose_gate_m:
            self.x, self.p = z, r.copy()  # relocalised: start again from the report
            return pose, self.p
        if covariance is None and c.adapt_noise:  # learn the report's noise (see _adapt)
            self.noise = _adapt(self.noise, innov ** 2 - np.diag(p), self._floor)
        if not innov.any():  # the report is the prediction: nothing to fuse, exactly
            self.x, self.p = np.asarray(pred, dtype=float), p
            return pred, p
        s = p + r
        k = p @ np.linalg.inv(s)
        est = np.asarray(pred, dtype=float) + k @ innov
        self.x = est
        self.p = (_EYE3 - k) @ p
        return (float(est[0]), float(est[1]), float(est[2])), self.p


class ObstacleFilter:
    """Constant-velocity Kalman filters of the sensed obstacles, one per index, batched."""

    def __init__(self, config: CompensationConfig) -> None:
        self.config = config
        self.reset()

    def reset(self) -> None:
        """Forget every obstacle (and start the noise estimate at the configured one)."""
        c = self.config
        self._x: dict[int, FloatArray] = {}
        self._p: dict[int, FloatArray] = {}
        self._t: dict[int, float] = {}
        self.noise = np.array([c.obstacle_sigma_m ** 2] * 2 + [c.obstacle_vsigma_mps ** 2] * 2)
        """The reports' noise variances the filters assume (adapted when not reported)."""

    def update(self, t: float, obstacles: ObstacleState, covariance: FloatArray | None
               ) -> tuple[ObstacleState, FloatArray]:
        """Filtered obstacles and their ``(K, 4, 4)`` covariances."""
        c = self.config
        k = len(obstacles)
        if k == 0:
            return obstacles, np.zeros((0, 4, 4))
        z = np.concatenate([obstacles.position, obstacles.velocity], axis=1)  # (K, 4)
        if covariance is not None:
            r = np.asarray(covariance, dtype=float).reshape(k, 4, 4)
        else:
            r = np.broadcast_to(np.diag(self.noise), (k, 4, 4)).copy()
        x = z.copy()
        p = r.copy()
        known = np.zeros(k, dtype=bool)
        dts = np.zeros(k)
        for i, idx in enumerate(obstacles.index.tolist()):
            last = self._t.get(idx)
            if last is not None and 0.0 < t - last <= c.obstacle_forget_s:
                known[i] = True
                dts[i] = t - last
                x[i] = self._x[idx]
                p[i] = self._p[idx]
        if known.any():
            # every obstacle known (the usual cycle): whole arrays, not a boolean selection
            # of all of them (the same values, without the copies)
            sel: slice | NDArray[np.bool_] = slice(None) if known.all() else known
            d = dts[sel]
            f = np.broadcast_to(_EYE4, (len(d), 4, 4)).copy()
            f[:, 0, 2] = d
            f[:, 1, 3] = d
            xk = np.einsum("kij,kj->ki", f, x[sel])
            qa = c.obstacle_accel_mps2 ** 2
            q = np.zeros((len(d), 4, 4))
            q[:, 0, 0] = q[:, 1, 1] = qa * d ** 3 / 3.0
            q[:, 0, 2] = q[:, 2, 0] = q[:, 1, 3] = q[:, 3, 1] = qa * d ** 2 / 2.0
            q[:, 2, 2] = q[:, 3, 3] = qa * d
            pk = f @ p[sel] @ np.transpose(f, (0, 2, 1)) + q
            s = pk + r[sel]
            s_inv = np.linalg.inv(s)
            innov = z[sel] - xk
            nis = np.einsum("ki,kij,kj->k", innov, s_inv, innov)
            gain = pk @ s_inv
            fused = xk + np.einsum("kij,kj->ki", gain, innov)
            p_fused = (_EYE4[None] - gain) @ pk
            # a manoeuvre (chi-square, 4 degrees of freedom, 99.9 %): start again from it
            jump = nis > _MANOEUVRE_GATE
            if covariance is None and c.adapt_noise and (~jump).any():
                excess = innov[~jump] ** 2 - np.diagonal(pk[~jump], axis1=1, axis2=2)
                self.noise = _adapt(self.noise, excess.mean(axis=0), _FLOOR4)
            x[sel] = np.where(jump[:, None], z[sel], fused)
            p[sel] = np.where(jump[:, None, None], r[sel], p_fused)
        for i, idx in enumerate(obstacles.index.tolist()):
            self._x[idx] = x[i].copy()
            self._p[idx] = p[i].copy()
            self._t[idx] = t
        state = ObstacleState(np.ascontiguousarray(x[:, :2]), np.ascontiguousarray(x[:, 2:]),
                              obstacles.size, obstacles.is_square, obstacles.index)
        return state, p


class LatencyEstimator:
    """The command latency, in whole control periods, from commands and measured velocities.

    See :class:`CompensationConfig`'s ``estimate_latency``. Each cycle's reported velocity
    ``v_k`` (the base's over the last period) is compared with ``clamp(c_{k-1-d}, v_{k-1})``
    for every delay ``d``: the command issued ``d`` periods before the last one, clamped by
    the robot model as the simulator and a base would. The errors (normalised by the speed
    limits) are averaged exponentially over about 30 cycles; cycles where every delay
    predicts the same (steady commands) teach nothing and leave them as they are.
    """

    def __init__(self, config: CompensationConfig, model: Any, dt: float) -> None:
        self.config = config
        self.model = model
        self.dt = dt
        n = int(round(config.max_latency_s / dt)) + 1 if dt > 0 else 1
        self.prior = min(int(round(config.latency_s / dt)) if dt > 0 else 0, n - 1)
        self.err = np.zeros(max(n, 1))
        self.err[:] = 1e-3
        self.err[self.prior] = 0.0  # the assumption wins ties until the data speak
        self._cmds: deque[tuple[tuple[float, ...], float]] = deque(maxlen=n + 1)
        self._last_v: tuple[float, ...] | None = None

    def issued(self, command: tuple[float, ...], reverse: float) -> None:
        """The command decided this cycle."""
        self._cmds.append((command, reverse))

    def update(self, velocity: tuple[float, ...]) -> float:
        """The latency (s) after this cycle's reported ``velocity``."""
        last, self._last_v = self._last_v, velocity
        cmds = self._cmds
        if self.model is None or last is None or not cmds:
            return self.prior * self.dt
        r = self.model.config
        sv, sw = 1.0 / r.v_max_mps, 1.0 / r.w_max_radps
        errs = np.full(len(self.err), np.nan)
        for d in range(len(self.err)):
            if d >= len(cmds):
                break
            cmd, rev = cmds[-1 - d]
            pred = self.model.clamp(cmd, last, self.dt, reverse_mps=rev)
            errs[d] = abs(pred[0] - velocity[0]) * sv + abs(pred[1] - velocity[1]) * sw
            if len(pred) > 2 and len(velocity) > 2:  # a holonomic model's vy
                errs[d] += abs(pred[2] - velocity[2]) / r.vy_max_mps
        ok = np.isfinite(errs)
        seen = errs[ok]
        if len(seen) >= 2 and seen.max() - seen.min() > 1e-9:  # np.ptp's arithmetic
            self.err[ok] = 0.95 * self.err[ok] + 0.05 * seen
        best = int(np.argmin(self.err))
        if self.err[best] >= self.err[self.prior] - 1e-12:
            best = self.prior
        return best * self.dt


class CompensatingPlanner(PlannerLayer):
    """Any planner behind the pose filter, obstacle filter, latency compensation and watchdog.

    The layer offers the planner contract (:class:`~fuzzydwa.planning.core.base.PlannerLayer`);
    anything else of the wrapped planner is ``inner``'s.

    Args:
        inner: the planner to wrap (the recovery layer with its planner, usually).
        config: what the layer assumes.
    """

    def __init__(self, inner: Any, config: CompensationConfig) -> None:
        super().__init__(inner)
        self.config = config
        self._pose = PoseFilter(config)
        self._obstacles = ObstacleFilter(config)
        self._issued: deque[tuple[float, tuple[float, ...], float]] = deque()
        self._model: Any = None
        self._dt = 0.1
        self._latency = LatencyEstimator(config, None, self._dt)
        self._grid: tuple[OccupancyGrid, float, OccupancyGrid] | None = None
        self.watchdog_stops = 0
        self.estimate: Observation | None = None
        """The observation the wrapped planner was given last (the compensated one)."""

    def reset(self, problem: Problem) -> None:
        """Start an episode: the wrapped planner's reset, and empty filters."""
        self.inner.reset(problem)
        self._model = robot_model(problem.robot)
        self._dt = problem.window.dt_s
        self._pose.reset()
        self._pose.dt = self._dt
        self._latency = LatencyEstimator(self.config, self._model, self._dt)
        self._obstacles.reset()
        self._issued.clear()
        self._grid = None
        self.watchdog_stops = 0
        self.estimate = None

    def compensate(self, obs: Observation) -> Observation:
        """The observation the wrapped planner is given for ``obs`` (see the module)."""
        c = self.config
        pose = obs.pose
        if c.pose_filter:
            pose, _ = self._pose.update(obs.time_s, obs.pose, obs.velocity, self._model,
                                        obs.pose_covariance)
        obstacles, obstacle_cov = obs.obstacles, obs.obstacle_covariance
        if len(obstacles) and c.obstacle_filter and obs.obstacle_covariance is None:
            # raw reports: filtered here, and grown with the filter's uncertainty. A tracker's
            # estimates (they come with a covariance) are used as they are: filtering them again
            # only adds lag, and growing them with a covariance that still holds a new track's
            # unknown velocity (1 m/s) froze the robot in their way
            obstacles, cov = self._obstacles.update(obs.time_s, obstacles, None)
            obstacle_cov = cov  # the planner's predictor widens its matches with it
            if c.inflate_sigmas > 0:
                h = c.inflate_horizon_s
                sp = np.sqrt(np.maximum(0.5 * (cov[:, 0, 0] + cov[:, 1, 1]), 0.0))
                sv = np.sqrt(np.maximum(0.5 * (cov[:, 2, 2] + cov[:, 3, 3]), 0.0))
                grow = c.inflate_sigmas * (sp + sv * h)
                obstacles = dataclasses.replace(obstacles, size=obstacles.size + grow)
        t, velocity = obs.time_s, obs.velocity
        lat = self._latency.update(obs.velocity) if c.estimate_latency else c.latency_s
        grid = obs.known_grid
        # the floor is for the latency prediction's creep; no latency, no creep
        margin = c.static_margin_m if lat > 0 else 0.0
        if margin > 0:
            grid = self._closer(grid, margin)
        if lat > 0:
            pieces = self._in_flight(t, lat, velocity)
            pose, velocity = predict_state(self._model, pose, velocity, pieces)
            if len(obstacles):
                obstacles = dataclasses.replace(
                    obstacles, position=obstacles.position + obstacles.velocity * lat)
            t = t + lat
        if pose is obs.pose and obstacles is obs.obstacles and t == obs.time_s \
                and grid is obs.known_grid:
            return obs
        return dataclasses.replace(obs, time_s=t, pose=pose, velocity=velocity,
                                   obstacles=obstacles, known_grid=grid,
                                   obstacle_covariance=obstacle_cov)

    def _closer(self, grid: OccupancyGrid, margin: float) -> OccupancyGrid:
        """``grid`` with its distance field lowered by ``margin`` (one copy per grid, margin)."""
        cached = self._grid
        if cached is not None and cached[0] is grid and cached[1] == margin:
            return cached[2]
        out = grid.with_occupied(grid.occupied)
        object.__setattr__(out, "_dist", grid.distance.lowered(margin))
        self._grid = (grid, margin, out)
        return out

    def _in_flight(self, t: float, lat: float, velocity: tuple[float, ...]
                   ) -> list[tuple[float, tuple[float, ...], float]]:
        """``(duration, command, reverse)`` pieces acting over ``[t, t + lat)``."""
        issued = self._issued
        while len(issued) > 1 and issued[1][0] + lat <= t + 1e-9:
            issued.popleft()  # superseded before now
        pieces: list[tuple[float, tuple[float, ...], float]] = []
        now = t
        cmd: tuple[float, ...] = velocity
        reverse = 0.0
        for t_i, c_i, r_i in issued:
            start = t_i + lat
            if start <= now + 1e-9:
                cmd, reverse = c_i, r_i
                continue
            pieces.append((start - now, cmd, reverse))
            now, cmd, reverse = start, c_i, r_i
        pieces.append((t + lat - now, cmd, reverse))
        return pieces

    def plan(self, obs: Observation) -> Decision:
        """The wrapped planner's decision on the compensated observation."""
        c = self.config
        if obs.age_s > c.watchdog_s:
            self.watchdog_stops += 1
            cmd = self._model.brake(obs.velocity, self._dt)
            decision = Decision(cmd, PlanStatus.OK, obs.goal_xy, (), mode="watchdog")
        else:
            est = self.estimate = self.compensate(obs)
            decision = self.inner.plan(est)
        cmd = tuple([float(c) for c in decision.command])
        reverse = decision.reverse_floor_mps
        self._issued.append((obs.time_s, cmd, reverse))
        self._latency.issued(cmd, reverse)
        return decision


def with_compensation(planner: Any, config: CompensationConfig) -> Any:
    """``planner`` inside the compensation layer when ``config.enabled``, else itself."""
    return CompensatingPlanner(planner, config) if config.enabled else planner
