"""Realism: the information a real robot has, and a base that is not the planner's model.

One switch, ``realism: ideal | typical | harsh`` (scenario files, campaign entries, ``--realism``
on ``run``, ``compare``, ``bench``, ``tune`` and the Gymnasium environment), or a mapping of
:class:`RealismConfig` fields over a preset (``realism: {preset: typical, latency_s: 0.15}``).
The simulator keeps the truth and gives the planner only what the parts below make of it; the
imperfections draw from the episode's seed, so the same seed gives the same run.

* **Localisation** (:class:`PoseModel`): the reported pose is the truth plus an odometry drift
  (noise on the distance and turn driven, integrated) that a global localiser pulls back
  toward the truth with time constant ``correction_s`` and bounds at ``max_drift_m``, as AMCL
  corrects odometry, plus plain jitter (``pose_noise_m``, ``heading_noise_rad``). The planner
  gets the estimate and its covariance.
* **Perception** (``perception``): ``ideal`` gives the true moving obstacles and reveals true
  map cells in line of sight; ``lidar`` runs the robot's own pipeline
  (:mod:`fuzzydwa.perception.pipeline`): a 2D lidar (``lidar``, a preset of
  :data:`fuzzydwa.world.lidar.LIDAR_PRESETS`, with ``lidar_dropout``) scanned from the true
  pose and read at the estimated one, a local costmap as the known map and tracks from the
  scan's clusters as the moving obstacles; ``tracked`` is a cheaper stand-in for a tracker's
  output (the true states with Gaussian errors ``track_noise_m``, ``track_vnoise_mps``, missed
  with probability ``miss_prob``, inside ``fov_deg``), the map as ``ideal`` reveals it.
* **Sensor data loss**: with probability ``data_loss`` a cycle's sensor data does not arrive
  and the planner gets the last observation's again, older (``Observation.age_s``).
* **Actuation** (:class:`Actuator`): a command acts ``latency_s`` after it is decided; the base
  tracks it with first-order lags (``tau_v_s``, ``tau_w_s``) under its own acceleration
  limits (``base_accel_scale`` times the robot's), with Gaussian noise on the executed
  velocity (``velocity_noise``, a fraction); the simulator integrates at ``substep_s``, so the
  world no longer moves exactly as the planner's rollouts.

Where the presets' values come from is in docs/design.md, "Realism".
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import RobotConfig, validate_values
from fuzzydwa.errors import ConfigError
from fuzzydwa.registry import suggest
from fuzzydwa.world.world import ObstacleState

__all__ = ["RealismConfig", "REALISM_PRESETS", "PERCEPTION_MODES", "realism_config",
           "PoseModel", "ObstaclePerception", "Actuator", "IDEAL"]

FloatArray = NDArray[np.float64]

PERCEPTION_MODES = ("ideal", "tracked", "lidar")
"""How moving obstacles reach the planner (see the module docstring)."""


@dataclass(frozen=True)
class RealismConfig:
    """The imperfections of one run (see the module docstring; all zero: the ideal world).

    Attributes:
        name: the preset this came from (for records).
        pose_noise_m, heading_noise_rad: jitter of the reported pose (m, rad; standard
            deviations, every cycle).
        drift_per_m, drift_per_rad: odometry drift: standard deviation of the position error
            per metre driven and of the heading error per radian turned (fractions).
        correction_s: the localiser pulls the drift back toward the truth with this time
            constant (s; ``inf``: never).
        max_drift_m: the drift's position error never exceeds this (m).
        perception: ``ideal``, ``lidar`` or ``tracked`` (:data:`PERCEPTION_MODES`).
        lidar: the lidar preset of ``perception: lidar``.
        lidar_dropout: probability that a beam returns nothing (over the preset's).
        track_noise_m, track_vnoise_mps: a track's position and velocity error (m, m/s).
        miss_prob: probability that an obstacle in view is missed in a cycle.
        fov_deg: the obstacle sensor's field of view, centred on the heading (deg, <= 360).
        data_loss: probability that a cycle's sensor data does not arrive.
        latency_s: from decision to the command acting on the base (s).
        tau_v_s, tau_w_s: the base's first-order lag on v and w (s; 0: none).
        base_accel_scale: the base's acceleration limits, as a fraction of the robot's.
        velocity_noise: Gaussian noise on the executed v and w (fraction of the command).
        substep_s: the simulator's integration step (s; 0: one control period).
    """

    name: str = "ideal"
    pose_noise_m: float = 0.0
    heading_noise_rad: float = 0.0
    drift_per_m: float = 0.0
    drift_per_rad: float = 0.0
    correction_s: float = math.inf
    max_drift_m: float = math.inf
    perception: str = "ideal"
    lidar: str = "rplidar-a2"
    lidar_dropout: float = 0.0
    track_noise_m: float = 0.0
    track_vnoise_mps: float = 0.0
    miss_prob: float = 0.0
    fov_deg: float = 360.0
    data_loss: float = 0.0
    latency_s: float = 0.0
    tau_v_s: float = 0.0
    tau_w_s: float = 0.0
    base_accel_scale: float = 1.0
    velocity_noise: float = 0.0
    substep_s: float = 0.0

    def __post_init__(self) -> None:
        where = "realism"
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name in ("name", "perception", "lidar"):
                if not isinstance(v, str):
                    raise ConfigError(f"{f.name} must be a string, got {v!r}", where, f.name)
                continue
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise ConfigError(f"{f.name} must be a number, got {v!r}", where, f.name)
        finite = {f.name: getattr(self, f.name) for f in fields(self)
                  if f.name not in ("name", "perception", "lidar", "correction_s",
                                    "max_drift_m")}
        validate_values(finite, where, positive=("fov_deg", "base_accel_scale"),
                        non_negative=tuple(k for k in finite
                                           if k not in ("fov_deg", "base_accel_scale")))
        for name in ("correction_s", "max_drift_m"):
            v = getattr(self, name)
            if math.isnan(v) or v <= 0:
                raise ConfigError(f"{name} must be > 0 (inf: none), got {v}", where, name)
        if self.fov_deg > 360.0:
            raise ConfigError(f"fov_deg must be in (0, 360], got {self.fov_deg:g}", where,
                              "fov_deg")
        for name in ("miss_prob", "data_loss", "lidar_dropout"):
            if getattr(self, name) >= 1.0:
                raise ConfigError(f"{name} must be in [0, 1), got {getattr(self, name)}",
                                  where, name)
        if self.perception not in PERCEPTION_MODES:
            hint = suggest(self.perception, PERCEPTION_MODES,
                           f" (known: {', '.join(PERCEPTION_MODES)})")
            raise ConfigError(f"unknown perception {self.perception!r}{hint}", where,
                              "perception")
        from fuzzydwa.world.lidar import lidar_preset

        lidar_preset(self.lidar, "realism.lidar")  # an unknown preset: with a suggestion
        if self.velocity_noise > 0.5:
            raise ConfigError(f"velocity_noise must be <= 0.5, got {self.velocity_noise}",
                              where, "velocity_noise")

    @property
    def is_ideal(self) -> bool:
        """Whether nothing is imperfect (the simulator then runs its exact ideal path)."""
        skip = ("name",) if self.perception == "lidar" else ("name", "lidar", "lidar_dropout")
        return all(getattr(self, f.name) == getattr(IDEAL, f.name) for f in fields(self)
                   if f.name not in skip)

    def check_run(self, time_limit_s: float, dt_s: float, where: str = "realism") -> None:
        """Settings that cannot work with a run's time limit or control period.

        Raises:
            ConfigError: a latency not below the time limit, a substep longer than the period.
        """
        if self.latency_s >= time_limit_s:
            raise ConfigError(f"latency_s ({self.latency_s:g} s) must be below the time limit "
                              f"({time_limit_s:g} s)", where, "latency_s")
        if self.substep_s > dt_s + 1e-12:
            raise ConfigError(f"substep_s ({self.substep_s:g} s) must not exceed the control "
                              f"period ({dt_s:g} s)", where, "substep_s")


IDEAL = RealismConfig()
"""Perfect information and a base that moves exactly as the planner's model."""

REALISM_PRESETS: Mapping[str, RealismConfig] = MappingProxyType({
    "ideal": IDEAL,
    "typical": RealismConfig(
        name="typical", pose_noise_m=0.03, heading_noise_rad=0.02, drift_per_m=0.01,
        drift_per_rad=0.005, correction_s=1.0, max_drift_m=0.05, perception="lidar",
        lidar="rplidar-a2", lidar_dropout=0.01,
        track_noise_m=0.05, track_vnoise_mps=0.1, miss_prob=0.05, fov_deg=270.0,
        data_loss=0.02, latency_s=0.1, tau_v_s=0.05, tau_w_s=0.05, base_accel_scale=1.0,
        velocity_noise=0.02, substep_s=0.01),
    "harsh": RealismConfig(
        name="harsh", pose_noise_m=0.05, heading_noise_rad=0.035, drift_per_m=0.05,
        drift_per_rad=0.05, correction_s=3.0, max_drift_m=0.2, perception="lidar",
        lidar="rplidar-a2", lidar_dropout=0.05,
        track_noise_m=0.1, track_vnoise_mps=0.25, miss_prob=0.15, fov_deg=270.0,
        data_loss=0.05, latency_s=0.15, tau_v_s=0.15, tau_w_s=0.1, base_accel_scale=0.8,
        velocity_noise=0.05, substep_s=0.01),
})
"""The presets of ``realism:`` (values and sources: docs/design.md, "Realism")."""


def realism_config(value: RealismConfig | str | Mapping[str, Any] | None,
                   where: str = "realism") -> RealismConfig:
    """A :class:`RealismConfig` from a preset name, a mapping over a preset, or None (ideal).

    A mapping's ``preset`` (default ``ideal``) is the base its other keys override:
    ``{preset: typical, latency_s: 0.15}``.

    Raises:
        ConfigError: an unknown preset or key (with a suggestion) or an invalid value.
    """
    if value is None:
        return IDEAL
    if isinstance(value, RealismConfig):
        return value
    names = list(REALISM_PRESETS)
    if isinstance(value, str):
        if value not in REALISM_PRESETS:
            hint = suggest(value, names, f" (known: {', '.join(names)})")
            raise ConfigError(f"unknown realism preset {value!r}{hint}", where)
        return REALISM_PRESETS[value]
    if not isinstance(value, Mapping):
        raise ConfigError(f"must be a preset name ({', '.join(names)}) or a mapping of "
                          f"settings, got {value!r}", where)
    data = dict(value)
    base = realism_config(str(data.pop("preset", "ideal")), where)
    allowed = sorted(f.name for f in fields(RealismConfig) if f.name != "name")
    for key in data:
        if key not in allowed:
            hint = suggest(str(key), allowed, f" (allowed: preset, {', '.join(allowed)})")
            raise ConfigError(f"unknown key {key!r}{hint}", where)
    if not data:
        return base
    try:
        return replace(base, name=f"{base.name}+custom", **data)
    except ConfigError as exc:
        raise ConfigError(exc.message, where, exc.field) from None


class PoseModel:
    """The localiser's estimate of the true pose: drift corrected toward the truth, and jitter."""

    def __init__(self, config: RealismConfig, rng: np.random.Generator) -> None:
        self.config = config
        self.rng = rng
        self.drift = np.zeros(3)

    def covariance(self) -> FloatArray:
        """The estimate's covariance as the localiser reports it (diagonal)."""
        c = self.config
        # the drift's spread after about one correction time of driving at 1 m/s, bounded
        span = c.correction_s if math.isfinite(c.correction_s) else 10.0
        d = min(c.max_drift_m, c.drift_per_m * math.sqrt(span)) if c.drift_per_m > 0 else 0.0
        dth = c.drift_per_rad * math.sqrt(span) if c.drift_per_rad > 0 else 0.0
        return np.diag([c.pose_noise_m ** 2 + d ** 2 + 1e-8, c.pose_noise_m ** 2 + d ** 2 + 1e-8,
                        c.heading_noise_rad ** 2 + dth ** 2 + 1e-8])

    def advance(self, ds: float, dth: float, dt: float) -> None:
        """Integrate the drift over a step that drove ``ds`` metres and turned ``dth``."""
        c = self.config
        if c.drift_per_m > 0 or c.drift_per_rad > 0:
            sd = c.drift_per_m * math.sqrt(abs(ds)) if ds else 0.0
            sth = c.drift_per_rad * math.sqrt(abs(dth)) if dth else 0.0
            self.drift += self.rng.normal(0.0, 1.0, 3) * np.array([sd, sd, sth])
            if math.isfinite(c.correction_s):
                self.drift *= math.exp(-dt / c.correction_s)
            n = math.hypot(self.drift[0], self.drift[1])
            if n > c.max_drift_m:
                self.drift[:2] *= c.max_drift_m / n

    def odometry(self, pose: tuple[float, float, float]) -> tuple[float, float, float]:
        """The smooth odometry-frame pose of the true ``pose``: the truth and the drift."""
        d = self.drift
        return (pose[0] + float(d[0]), pose[1] + float(d[1]), pose[2] + float(d[2]))

    def estimate(self, pose: tuple[float, float, float]) -> tuple[float, float, float]:
        """The reported pose for the true ``pose``."""
        c = self.config
        j = self.rng.normal(0.0, 1.0, 3) * np.array([c.pose_noise_m, c.pose_noise_m,
                                                     c.heading_noise_rad])
        e = self.drift + j
        return (pose[0] + float(e[0]), pose[1] + float(e[1]), pose[2] + float(e[2]))


class ObstaclePerception:
    """What a tracker reports of the moving obstacles sensed (``perception: tracked``)."""

    def __init__(self, config: RealismConfig, rng: np.random.Generator) -> None:
        self.config = config
        self.rng = rng

    def perceive(self, obstacles: ObstacleState, pose: tuple[float, float, float]
                 ) -> tuple[ObstacleState, FloatArray]:
        """The reported obstacles (some missed, out of view dropped, errors added), covariances.

        ``pose`` is the true pose (the sensor sees from where the robot is).
        """
        c = self.config
        k = len(obstacles)
        if k == 0:
            return obstacles, np.zeros((0, 4, 4))
        keep = np.ones(k, dtype=bool)
        if c.fov_deg < 360.0:
            d = obstacles.position - np.array(pose[:2])
            bearing = np.arctan2(d[:, 1], d[:, 0]) - pose[2]
            bearing = np.arctan2(np.sin(bearing), np.cos(bearing))
            keep &= np.abs(bearing) <= math.radians(c.fov_deg) / 2.0
        miss = self.rng.random(k)  # drawn for every obstacle, so draws do not depend on view
        noise = self.rng.normal(0.0, 1.0, (k, 4))
        if c.miss_prob > 0:
            keep &= miss >= c.miss_prob
        pos = obstacles.position + noise[:, :2] * c.track_noise_m
        vel = obstacles.velocity + noise[:, 2:] * c.track_vnoise_mps
        seen = ObstacleState(pos, vel, obstacles.size, obstacles.is_square,
                             obstacles.index).subset(keep)
        cov = np.zeros((int(keep.sum()), 4, 4))
        cov[:, 0, 0] = cov[:, 1, 1] = max(c.track_noise_m, 1e-3) ** 2
        cov[:, 2, 2] = cov[:, 3, 3] = max(c.track_vnoise_mps, 1e-3) ** 2
        return seen, cov


class Actuator:
    """The base: latency, first-order tracking, its own acceleration limits, velocity noise.

    Args:
        config: the realism settings.
        robot: the robot (its model's ``clamp`` and ``step`` move the base).
        model: the robot model.
        rng: the episode's generator.
    """

    def __init__(self, config: RealismConfig, robot: RobotConfig, model: Any,
                 rng: np.random.Generator) -> None:
        self.config = config
        self.model = model
        self.rng = rng
        scale = config.base_accel_scale
        self.base = type(model)(replace(robot, a_v_mps2=robot.a_v_mps2 * scale,
                                        a_w_radps2=robot.a_w_radps2 * scale,
                                        a_vy_mps2=robot.a_vy_mps2 * scale))
        self._axes = len(model.command_axes)
        self._queue: deque[tuple[float, tuple[float, ...], float]] = deque()
        self._active: tuple[tuple[float, ...], float] = ((0.0,) * self._axes, 0.0)

    def command(self, t: float, command: tuple[float, ...], reverse_mps: float) -> None:
        """A command decided at ``t``: it acts from ``t + latency_s``."""
        self._queue.append((t + self.config.latency_s, command, reverse_mps))

    def run(self, t: float, dt: float, pose: tuple[float, float, float],
            velocity: tuple[float, ...]
            ) -> tuple[tuple[float, float, float], tuple[float, ...], float, float]:
        """Move the base over ``[t, t + dt]``: the pose, velocity, distance and turn driven.

        A holonomic model's sideways speed ``vy`` (the third component) lags like ``v``
        (``tau_v_s``) and has its own noise draw; the distance driven is over the ground.
        """
        c = self.config
        h = c.substep_s if c.substep_s > 0 else dt
        n = max(1, int(round(dt / h)))
        h = dt / n
        a_v = 1.0 - math.exp(-h / c.tau_v_s) if c.tau_v_s > 0 else 1.0
        a_w = 1.0 - math.exp(-h / c.tau_w_s) if c.tau_w_s > 0 else 1.0
        ds = dth = 0.0
        if self._axes > 2:
            return self._run_holonomic(t, h, n, a_v, a_w, pose, velocity)
        v, w = velocity
        for i in range(n):
            s = t + i * h
            while self._queue and self._queue[0][0] <= s + 1e-9:
                _, cmd, rev = self._queue.popleft()
                self._active = (cmd, rev)
            cmd, rev = self._active
            # the lag moves toward the command; the base's acceleration limits cap the change
            want = (v + (cmd[0] - v) * a_v, w + (cmd[1] - w) * a_w)
            v, w = self.base.clamp(want, (v, w), h, reverse_mps=rev)
            ev, ew = v, w
            if c.velocity_noise > 0:
                e = self.rng.normal(0.0, c.velocity_noise, 2)
                ev, ew = v * (1.0 + float(e[0])), w * (1.0 + float(e[1]))
            pose = self.model.step(pose, (ev, ew), h)
            ds += abs(ev) * h
            dth += abs(ew) * h
        return pose, (v, w), ds, dth

    def _run_holonomic(self, t: float, h: float, n: int, a_v: float, a_w: float,
                       pose: tuple[float, float, float], velocity: tuple[float, ...]
                       ) -> tuple[tuple[float, float, float], tuple[float, ...], float, float]:
        """:meth:`run` for a model with commands ``(v, w, vy)``."""
        c = self.config
        ds = dth = 0.0
        v, w, u = (float(velocity[0]), float(velocity[1]),
                   float(velocity[2]) if len(velocity) > 2 else 0.0)
        for i in range(n):
            s = t + i * h
            while self._queue and self._queue[0][0] <= s + 1e-9:
                _, cmd, rev = self._queue.popleft()
                self._active = (cmd, rev)
            cmd, rev = self._active
            cu = float(cmd[2]) if len(cmd) > 2 else 0.0
            want = (v + (cmd[0] - v) * a_v, w + (cmd[1] - w) * a_w, u + (cu - u) * a_v)
            v, w, u = self.base.clamp(want, (v, w, u), h, reverse_mps=rev)
            ev, ew, eu = v, w, u
            if c.velocity_noise > 0:
                e = self.rng.normal(0.0, c.velocity_noise, 3)
                ev, ew, eu = (v * (1.0 + float(e[0])), w * (1.0 + float(e[1])),
                              u * (1.0 + float(e[2])))
            pose = self.model.step(pose, (ev, ew, eu), h)
            ds += math.hypot(ev, eu) * h
            dth += abs(ew) * h
        return pose, (v, w, u), ds, dth
