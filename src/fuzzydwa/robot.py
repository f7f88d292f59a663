"""Robot models: the kinematics of a robot, its limits and its footprint, in one place.

A robot model (registry :data:`ROBOT_MODELS`, chosen by ``RobotConfig.model``) owns everything
that depends on how the robot moves:

* :meth:`~DiffDrive.reachable`: the velocities one cycle of acceleration reaches (Vs ∩ Vd);
* :meth:`~DiffDrive.clamp`: a command limited to them (what the simulator applies);
* :meth:`~DiffDrive.step`: one simulator step (explicit Euler);
* :meth:`~DiffDrive.brake`: the braking command that keeps the path it is on;
* :meth:`~DiffDrive.rollout`: constant-command rollouts of many samples (compiled);
* :meth:`~DiffDrive.continuation`: the clearance along each sample's braking or evasive
  continuation (compiled), the admissibility check of :mod:`fuzzydwa.planning.core.window`;
* :attr:`~DiffDrive.footprint`: the :class:`~fuzzydwa.world.footprint.Footprint`.

The planners' window, the recovery layer and the simulator call these and nothing else about
motion, so another drive (an Ackermann car: commands (v, steering), a bicycle step, its own
continuation kernel) is one new class registered under a new name. Every model derives from
:class:`RobotModelBase`, which declares the hooks the rest of fuzzydwa reads (``command_axes``,
``feasible``, ``fused_motion``, ``mppi_motion_model``) with their defaults.

Commands and velocities are tuples in the model's own command space, named by its
:attr:`~RobotModelBase.command_axes`: ``(v, w)`` for ``diff-drive`` and ``ackermann``,
``(v, w, vy)`` for ``omni`` (the sideways speed last, so every reader of ``v`` and ``w`` reads
them where it always did); arrays of commands are ``(B, 2)`` or ``(B, 3)`` alike. A model with
three axes takes a two-axis command as one with ``vy = 0`` (a recovery behaviour's rotation,
say).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from fuzzydwa.compiled import specialised
from fuzzydwa.config import RobotConfig
from fuzzydwa.errors import ConfigError
from fuzzydwa.registry import Registry
from fuzzydwa.world.footprint import (
    Footprint,
    footprint_of,
    lookup_certificate,
    nearest_moving_reach,
    nearest_surface,
    static_reach,
)
from fuzzydwa.world.grid import bilinear_at

__all__ = ["RobotModelBase", "DiffDrive", "Ackermann", "Omni", "ROBOT_MODELS", "robot_model",
           "unicycle_rollout", "reachable_window", "stop_time", "braking_factor", "arc_brake",
           "unicycle_heading", "unicycle_step", "along", "turn", "rotate", "omni_step",
           "omni_stop_time", "sideways_window", "omni_brake", "planar_speed"]

FloatArray = NDArray[np.float64]

ROBOT_MODELS: Registry[Any] = Registry("robot model", error=ConfigError)
"""Robot model classes ``(config: RobotConfig)`` by name (``diff-drive``, ``ackermann``,
``omni``), each deriving from :class:`RobotModelBase`."""


@numba.njit(cache=True, inline="always")
def reachable_window(v_c: float, w_c: float, dt: float, v_min: float, v_max: float,
                     w_max: float, a_v: float, a_w: float
                     ) -> tuple[float, float, float, float]:
    """``(v_lo, v_hi, w_lo, w_hi)``: Vs ∩ Vd, the speeds one ``dt`` of acceleration reaches.

    The one definition of the window's edges: :meth:`DiffDrive.reachable`,
    :meth:`DiffDrive.clamp` and the fused cycle use it.
    """
    v_lo = max(v_min, v_c - a_v * dt)
    v_hi = min(v_max, v_c + a_v * dt)
    w_lo = max(-w_max, w_c - a_w * dt)
    w_hi = min(w_max, w_c + a_w * dt)
    return v_lo, v_hi, w_lo, w_hi


@numba.njit(cache=True, inline="always")
def stop_time(v: float, w: float, a_v: float, a_w: float) -> float:
    """``max(|v| / a_v, |w| / a_w)``: how long the arc-keeping brake takes to stop (s).

    Both speeds reach zero together, at the rate of the one that takes longer.
    """
    return max(abs(v) / a_v, abs(w) / a_w)


@numba.njit(cache=True, inline="always")
def braking_factor(elapsed: float, t_stop: float) -> float:
    """The share of the speeds left ``elapsed`` seconds into an arc-keeping brake of ``t_stop``.

    ``1 - elapsed / t_stop``, 0 once stopped: braking scales ``v`` and ``w`` down together,
    linearly, so the robot stops on the arc it was on.
    """
    return 1.0 - elapsed / t_stop if t_stop > elapsed else 0.0


@numba.njit(cache=True, inline="always")
def arc_brake(v: float, w: float, dt: float, a_v: float, a_w: float) -> tuple[float, float]:
    """One ``dt`` of the arc-keeping brake from ``(v, w)`` (:meth:`DiffDrive.brake`)."""
    s = braking_factor(dt, stop_time(v, w, a_v, a_w))
    if s == 0.0:
        return 0.0, 0.0
    return v * s, w * s


@numba.njit(cache=True, inline="always")
def along(p: float, v: float, u: float, dt: float) -> float:
    """A coordinate ``p`` moved for ``dt`` at speed ``v`` along direction cosine ``u``.

    ``p + v u dt``, in that order: the Euler position update of every rollout, continuation
    and simulator step (explicit Euler, the paper's eqs. (1)-(2)).
    """
    return p + v * u * dt


@numba.njit(cache=True, inline="always")
def unicycle_step(x: float, y: float, th: float, v: float, w: float, dt: float
                  ) -> tuple[float, float, float]:
    """One explicit Euler step of a unicycle at ``(v, w)`` (:meth:`DiffDrive.step`).

    ``x += v cos(theta) dt; y += v sin(theta) dt; theta += w dt``: the simulator's step and
    the continuations' (the rollouts advance the same positions with the heading's cosine and
    sine by rotation, :func:`rotate`).
    """
    return along(x, v, math.cos(th), dt), along(y, v, math.sin(th), dt), th + w * dt


@numba.njit(cache=True, inline="always")
def omni_step(x: float, y: float, th: float, v: float, w: float, vy: float, dt: float
              ) -> tuple[float, float, float]:
    """One explicit Euler step of an omnidirectional robot at body-frame ``(v, w, vy)``.

    ``x += (v cos(theta) - vy sin(theta)) dt; y += (v sin(theta) + vy cos(theta)) dt;
    theta += w dt``: the body-frame velocity turned into the world frame by the heading before
    the step (:meth:`Omni.step`, its continuations; its rollouts advance the heading's cosine
    and sine by rotation, :func:`rotate`).
    """
    c = math.cos(th)
    s = math.sin(th)
    return x + (v * c - vy * s) * dt, y + (v * s + vy * c) * dt, th + w * dt


@numba.njit(cache=True, inline="always")
def omni_stop_time(v: float, w: float, vy: float, a_v: float, a_w: float, a_vy: float
                   ) -> float:
    """``max(|v| / a_v, |w| / a_w, |vy| / a_vy)``: the brake of :meth:`Omni.brake` takes this long.

    The three speeds reach zero together, at the rate of the one that takes longest.
    """
    return max(max(abs(v) / a_v, abs(w) / a_w), abs(vy) / a_vy)


@numba.njit(cache=True, inline="always")
def sideways_window(vy_c: float, dt: float, vy_max: float, a_vy: float) -> tuple[float, float]:
    """``(vy_lo, vy_hi)``: the sideways speeds one ``dt`` reaches from ``vy_c``, within ``vy_max``.

    The third axis of :meth:`Omni.reachable` (and of :meth:`Omni.clamp` and the fused cycle's
    ``"omni"`` window), as :func:`reachable_window` is the first two.
    """
    return max(-vy_max, vy_c - a_vy * dt), min(vy_max, vy_c + a_vy * dt)


@numba.njit(cache=True, inline="always")
def omni_brake(v: float, w: float, vy: float, dt: float, a_v: float, a_w: float, a_vy: float
               ) -> tuple[float, float, float]:
    """One ``dt`` of :meth:`Omni.brake` from ``(v, w, vy)``: the three scaled down together."""
    s = braking_factor(dt, omni_stop_time(v, w, vy, a_v, a_w, a_vy))
    if s == 0.0:
        return 0.0, 0.0, 0.0
    return v * s, w * s, vy * s


@numba.njit(cache=True, inline="always")
def turn(w: float, dt: float) -> tuple[float, float]:
    """The cosine and sine of one step's turn, ``w dt``."""
    a = w * dt
    return math.cos(a), math.sin(a)


@numba.njit(cache=True, inline="always")
def rotate(c: float, s: float, cr: float, sr: float) -> tuple[float, float]:
    """``(c, s)``, a heading's cosine and sine, turned by the angle of cosine and sine ``(cr, sr)``.

    How the rollouts advance their heading at constant ``w`` (:func:`turn` per step) instead of
    two trigonometric calls per sample-step (the accumulated rounding after 30 steps ~1e-15).
    """
    return c * cr - s * sr, s * cr + c * sr


@numba.njit(cache=True, inline="always")
def unicycle_heading(th0: float, w: float, dt: float, j: int) -> float:
    """The heading after step ``j`` (0-based) of a constant-command rollout: ``th0 + w dt (j+1)``.

    Taken from the start, not accumulated, so every user of a rollout's heading (the rollout
    kernel, the critics, the fused cycle) has the same bits.
    """
    return th0 + w * dt * (j + 1)


@numba.njit(cache=True, inline="always")
def first_contact(fc: int, never: int, j: int, d_static: float, d_dynamic: float,
                  thr_s: float, thr_d: float) -> int:
    """The first contact step so far (``never`` if none yet), after step ``j``.

    Contact is a clearance below ``thr_s`` (the map) or ``thr_d`` (moving obstacles); the
    rollouts' clearance kernels and the continuations record it alike.
    """
    if fc == never and (d_static < thr_s or d_dynamic < thr_d):
        return j
    return fc


@numba.njit(cache=True)
def _unicycle_step(x: float, y: float, th: float, v: float, w: float, dt: float
                   ) -> tuple[float, float, float]:
    return unicycle_step(x, y, th, v, w, dt)


@numba.njit(cache=True)
def _reachable_window(v_c: float, w_c: float, dt: float, v_min: float, v_max: float,
                      w_max: float, a_v: float, a_w: float
                      ) -> tuple[float, float, float, float]:
    return reachable_window(v_c, w_c, dt, v_min, v_max, w_max, a_v, a_w)


@numba.njit(cache=True)
def _arc_brake(v: float, w: float, dt: float, a_v: float, a_w: float) -> tuple[float, float]:
    return arc_brake(v, w, dt, a_v, a_w)


@numba.njit(cache=True)
def _longest_stop_time(commands: FloatArray, a_v: float, a_w: float) -> float:
    t = 0.0
    for i in range(commands.shape[0]):
        t = max(t, stop_time(commands[i, 0], commands[i, 1], a_v, a_w))
    return t


def unicycle_rollout(pose: tuple[float, float, float], commands: FloatArray, dt: float,
                     steps: int) -> FloatArray:
    """Unicycle rollouts ``(B, T, 3)`` at constant command (see :meth:`DiffDrive.rollout`)."""
    return _rollout_kernel(float(pose[0]), float(pose[1]), float(pose[2]),
                           np.ascontiguousarray(commands, dtype=np.float64), float(dt), int(steps))


class RobotModelBase:
    """The declared hooks of a robot model, with their defaults; every model derives from it.

    A model's methods (:meth:`DiffDrive.reachable` ... :meth:`DiffDrive.continuation`, the
    reference implementations) are its own; these members say how the rest of fuzzydwa may
    treat it, and a model that leaves one alone gets the default written here.
    """

    command_axes: tuple[str, ...] = ("v", "w")
    """The components of a command and of a velocity, in order (the records' series)."""

    feasible: Callable[[FloatArray], FloatArray] | None = None
    """``commands`` ``(B, 2)`` as the robot can follow them, for a model whose command axes
    are coupled (a car's turning radius, :meth:`Ackermann.feasible`); the window's samples go
    through it (:func:`fuzzydwa.planning.core.window.sample_window`). Default None: every
    command in the box of :meth:`DiffDrive.reachable` is feasible."""

    fused_motion: str | None = None
    """The compiled motion of the fused cycle (:mod:`fuzzydwa.planning.fused.cycle`) the model
    moves by (``"unicycle"``: :class:`DiffDrive`'s). Default None: no compiled cycle, the
    model's planners run the named parts (its own methods). A subclass that overrides one of
    the motion methods loses a declared motion unless it declares it again
    (:func:`fuzzydwa.planning.fused.cycle.fused_motion`)."""

    mppi_motion_model: str = "diff_drive"
    """The motion model of Nav2's MPPI that moves like this robot
    (:data:`fuzzydwa.planning.mppi.models.MOTION_MODELS`; default: ``diff_drive``)."""


@ROBOT_MODELS.register("diff-drive")
class DiffDrive(RobotModelBase):
    """A differential-drive (unicycle) robot: commands ``(v, w)``.

    Args:
        config: limits and footprint.
    """

    fused_motion: str | None = "unicycle"
    """Its window, brake, rollouts and continuations built from this module's compiled rules
    (:func:`reachable_window`, :func:`arc_brake`, :func:`stop_time`, :func:`braking_factor`,
    the unicycle step): the fused cycle's ``"unicycle"`` motion."""

    def __init__(self, config: RobotConfig) -> None:
        self.config = config
        self.footprint: Footprint = footprint_of(config)

    def reachable(self, velocity: tuple[float, ...], dt: float
                  ) -> tuple[tuple[float, float], ...]:
        """``((v_lo, v_hi), (w_lo, w_hi))``: Vs ∩ Vd, the speeds one ``dt`` reaches.

        One range per axis of :attr:`command_axes`.
        """
        r = self.config
        v_lo, v_hi, w_lo, w_hi = _reachable_window(
            float(velocity[0]), float(velocity[1]), float(dt), r.v_min_mps, r.v_max_mps,
            r.w_max_radps, r.a_v_mps2, r.a_w_radps2)
        return (v_lo, v_hi), (w_lo, w_hi)

    def clamp(self, command: tuple[float, ...], current: tuple[float, ...], dt: float, *,
              reverse_mps: float = 0.0) -> tuple[float, ...]:
        """The command limited to the speed range and one step of acceleration.

        ``reverse_mps`` lowers the speed range's floor to ``-reverse_mps`` for this step (a
        back-up recovery on a robot whose ``v_min_mps`` is 0). A non-finite command is a stop.
        """
        robot = self.config
        v, w = float(command[0]), float(command[1])
        if not (math.isfinite(v) and math.isfinite(w)):
            v, w = 0.0, 0.0
        v_lo, v_hi, w_lo, w_hi = _reachable_window(
            float(current[0]), float(current[1]), float(dt), min(robot.v_min_mps, -reverse_mps),
            robot.v_max_mps, robot.w_max_radps, robot.a_v_mps2, robot.a_w_radps2)
        return min(max(v, v_lo), v_hi), min(max(w, w_lo), w_hi)

    def step(self, pose: tuple[float, float, float], velocity: tuple[float, ...], dt: float
             ) -> tuple[float, float, float]:
        """The pose after ``dt`` at ``velocity`` (explicit Euler, the paper's eqs. (1)-(2)).

        ``x += v cos(theta) dt; y += v sin(theta) dt; theta += w dt``.
        """
        return _unicycle_step(float(pose[0]), float(pose[1]), float(pose[2]),
                              float(velocity[0]), float(velocity[1]), float(dt))

    def brake(self, velocity: tuple[float, ...], dt: float) -> tuple[float, ...]:
        """One ``dt`` of braking that keeps the arc: ``v`` and ``w`` scaled down together.

        Both speeds reach zero at the same time, ``T = max(|v| / a_v, |w| / a_w)``, so their
        ratio, the curvature, is kept and the robot stops on the arc it was on.
        """
        return _arc_brake(float(velocity[0]), float(velocity[1]), float(dt),
                          self.config.a_v_mps2, self.config.a_w_radps2)

    def stop_time(self, commands: FloatArray) -> float:
        """The longest time any of ``commands`` ``(B, 2)`` takes to brake to a stop (s)."""
        if not len(commands):
            return 0.0
        return float(_longest_stop_time(np.ascontiguousarray(commands, dtype=np.float64),
                                        self.config.a_v_mps2, self.config.a_w_radps2))

    def longest_stop(self) -> float:
        """The longest stop from any speed within the limits (s)."""
        r = self.config
        return float(stop_time(max(r.v_max_mps, abs(r.v_min_mps)), r.w_max_radps, r.a_v_mps2,
                               r.a_w_radps2))

    def rollout(self, pose: tuple[float, float, float], commands: FloatArray, dt: float,
                steps: int) -> FloatArray:
        """Rollouts ``(B, T, 3)`` of ``commands`` held for ``steps`` steps of ``dt``.

        The simulator's own Euler step, so step k uses the heading after k - 1 steps.
        """
        return unicycle_rollout(pose, commands, dt, steps)

    def continuation(self, pose: tuple[float, float, float], commands: FloatArray,
                     accel: FloatArray, hold: int, n: int, dt: float, field: Any,
                     obs_xy: FloatArray, obs_size: FloatArray, obs_square: NDArray[np.bool_],
                     dynamic_margin_m: float, thr_s: float, thr_d: float
                     ) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
        """Clearance along each command's continuation, ``n`` steps of ``dt``.

        ``hold`` steps starting at the command and changing it by ``accel`` per step (clipped
        to the limits), then the arc-keeping brake from the speeds reached, then standing
        still; ``hold = 1`` with zero ``accel`` is the braking continuation. Returns
        ``(min_static, min_dynamic, first_contact)`` per command; contact is a clearance below
        ``thr_s`` (map) or ``thr_d`` (moving obstacles at ``obs_xy``, ``(K, n or 1, 2)``).
        """
        r, fp = self.config, self.footprint
        if fp.is_disc and hold == 1 and not np.any(accel):
            return _braking_disc_kernel(
                float(pose[0]), float(pose[1]), float(pose[2]),
                np.ascontiguousarray(commands, dtype=np.float64), dt, n, r.a_v_mps2,
                r.a_w_radps2, field.values, field.origin_xy_m[0], field.origin_xy_m[1],
                field.resolution_m, obs_xy, obs_size, obs_square, float(r.radius_m),
                float(dynamic_margin_m), thr_s, thr_d)
        return _continuation_kernel(
            float(pose[0]), float(pose[1]), float(pose[2]),
            np.ascontiguousarray(commands, dtype=np.float64),
            np.ascontiguousarray(accel, dtype=np.float64), int(hold), float(r.v_min_mps),
            float(r.v_max_mps), float(r.w_max_radps), dt, n, r.a_v_mps2, r.a_w_radps2,
            field.values, field.origin_xy_m[0], field.origin_xy_m[1], field.resolution_m,
            obs_xy, obs_size, obs_square, float(r.radius_m), float(dynamic_margin_m), thr_s,
            thr_d, fp.kind, fp.inradius_m, fp.outline_groups, fp.interior_groups, fp.vertices,
            *lookup_certificate(field, fp))


@ROBOT_MODELS.register("ackermann")
class Ackermann(DiffDrive):
    """A car-like robot: commands ``(v, w)`` with ``|w| <= |v| / min_turning_radius_m``.

    The bicycle model's yaw rate ``w = v tan(steering) / wheelbase`` is bounded by the
    steering limit, i.e. by the minimum turning radius ``R``: ``|w| <= |v| / R``. The robot
    moves like a unicycle within that bound (same step, rollout and continuation kernels);
    :meth:`clamp` and :meth:`feasible` enforce it, so a sampling planner's window holds only
    curvatures the car can drive (and none at all when standing: it cannot turn in place).

    Raises:
        ConfigError: ``min_turning_radius_m`` is not > 0.
    """

    mppi_motion_model = "ackermann"

    def __init__(self, config: RobotConfig) -> None:
        if not config.min_turning_radius_m > 0:
            raise ConfigError(f"min_turning_radius_m must be > 0 for model 'ackermann', got "
                              f"{config.min_turning_radius_m}", "robot", "min_turning_radius_m")
        super().__init__(config)
        self.min_turning_radius_m = float(config.min_turning_radius_m)

    def _limit(self, v: float, w: float) -> float:
        lim = abs(v) / self.min_turning_radius_m
        return min(max(w, -lim), lim)

    def feasible(self, commands: FloatArray) -> FloatArray:
        """``commands`` with each ``w`` limited to the turning radius at its ``v``."""
        out = np.array(commands, dtype=np.float64, copy=True)
        lim = np.abs(out[:, 0]) / self.min_turning_radius_m
        out[:, 1] = np.clip(out[:, 1], -lim, lim)
        return out

    def reachable(self, velocity: tuple[float, ...], dt: float
                  ) -> tuple[tuple[float, float], ...]:
        """Vs ∩ Vd as :meth:`DiffDrive.reachable`, ``w`` within the turning radius.

        The radius at the fastest reachable speed.
        """
        (v_lo, v_hi), (w_lo, w_hi) = super().reachable(velocity, dt)
        lim = max(abs(v_lo), abs(v_hi)) / self.min_turning_radius_m
        w_lo, w_hi = max(w_lo, -lim), min(w_hi, lim)
        if w_lo > w_hi:  # the current turn is tighter than the slowest speed allows
            w_lo = w_hi = self._limit(v_hi, velocity[1])
        return (v_lo, v_hi), (w_lo, w_hi)

    def clamp(self, command: tuple[float, ...], current: tuple[float, ...], dt: float, *,
              reverse_mps: float = 0.0) -> tuple[float, ...]:
        """:meth:`DiffDrive.clamp`, then ``w`` limited to the turning radius at the new ``v``."""
        v, w = super().clamp(command, current, dt, reverse_mps=reverse_mps)
        return v, self._limit(v, w)

    def rollout(self, pose: tuple[float, float, float], commands: FloatArray, dt: float,
                steps: int) -> FloatArray:
        """Rollouts of the commands as the car follows them (:meth:`feasible`)."""
        return unicycle_rollout(pose, self.feasible(commands), dt, steps)


def planar_speed(velocity: Any) -> float:
    """The speed over the ground of a velocity ``(v, w)`` or ``(v, w, vy)`` (m/s).

    ``|v|``, or ``hypot(v, vy)``.
    """
    if len(velocity) > 2:
        return math.hypot(float(velocity[0]), float(velocity[2]))
    return abs(float(velocity[0]))


def _three(values: Any) -> tuple[float, float, float]:
    """A velocity or command ``(v, w)`` or ``(v, w, vy)`` as ``(v, w, vy)`` (``vy = 0``)."""
    return (float(values[0]), float(values[1]), float(values[2]) if len(values) > 2 else 0.0)


def _three_columns(commands: FloatArray) -> FloatArray:
    """Commands ``(B, 2)`` or ``(B, 3)`` as a contiguous ``(B, 3)`` (``vy = 0`` added)."""
    cmds = np.ascontiguousarray(commands, dtype=np.float64)
    if cmds.ndim == 2 and cmds.shape[1] == 2:
        cmds = np.ascontiguousarray(np.column_stack([cmds, np.zeros(len(cmds))]))
    return cmds


@ROBOT_MODELS.register("omni")
class Omni(DiffDrive):
    """An omnidirectional (holonomic) robot, e.g. on mecanum wheels: commands ``(v, w, vy)``.

    Body-frame speeds: ``v`` forward, ``vy`` to the left, ``w`` the yaw rate, each within its
    own limits and accelerations (``v_min_mps..v_max_mps`` at ``a_v_mps2``,
    ``+-vy_max_mps`` at ``a_vy_mps2``, ``+-w_max_radps`` at ``a_w_radps2``), as a mecanum
    base's controller and Nav2's Omni motion model limit them. One step (explicit Euler, the
    heading before the step, :func:`omni_step`)::

        x     += (v cos(theta) - vy sin(theta)) dt
        y     += (v sin(theta) + vy cos(theta)) dt
        theta += w dt

    The window is the box Vs ∩ Vd of the three axes (:meth:`reachable`); braking scales the
    three speeds down together, so the robot stops on the circle (or line) it was on; the
    sampled planners' window gets a third axis (``vy``, sampled every ``v_resolution_mps``, at
    most ``max_samples_vy`` values); MPPI uses Nav2's ``OmniMotionModel``
    (``vy_std`` 0.2, ``vy_max`` the robot's).

    Raises:
        ConfigError: ``vy_max_mps`` or ``a_vy_mps2`` is not > 0.
    """

    mppi_motion_model = "omni"
    command_axes = ("v", "w", "vy")
    fused_motion: str | None = "omni"
    """Its window (:func:`reachable_window`, :func:`sideways_window`), brake
    (:func:`omni_brake`), rollouts and continuations (its kernels, the continuations' rule
    compiled with ``_OMNI``): the fused cycle's ``"omni"`` motion, the same rules specialised
    there."""

    def __init__(self, config: RobotConfig) -> None:
        for name in ("vy_max_mps", "a_vy_mps2"):
            if not getattr(config, name) > 0:
                raise ConfigError(f"{name} must be > 0 for model 'omni', got "
                                  f"{getattr(config, name)}", "robot", name)
        super().__init__(config)

    def reachable(self, velocity: tuple[float, ...], dt: float
                  ) -> tuple[tuple[float, float], ...]:
        """``((v_lo, v_hi), (w_lo, w_hi), (vy_lo, vy_hi))``: Vs ∩ Vd of the three axes."""
        r = self.config
        v, w, u = _three(velocity)
        v_lo, v_hi, w_lo, w_hi = _reachable_window(
            v, w, float(dt), r.v_min_mps, r.v_max_mps, r.w_max_radps, r.a_v_mps2, r.a_w_radps2)
        u_lo, u_hi = _sideways_window(u, float(dt), r.vy_max_mps, r.a_vy_mps2)
        return (v_lo, v_hi), (w_lo, w_hi), (u_lo, u_hi)

    def clamp(self, command: tuple[float, ...], current: tuple[float, ...], dt: float, *,
              reverse_mps: float = 0.0) -> tuple[float, ...]:
        """The command limited to the speed ranges and one step of acceleration, per axis.

        ``reverse_mps`` lowers the floor of ``v`` as :meth:`DiffDrive.clamp`'s does; a
        non-finite command is a stop; a command ``(v, w)`` has ``vy = 0``.
        """
        r = self.config
        v, w, u = _three(command)
        if not (math.isfinite(v) and math.isfinite(w) and math.isfinite(u)):
            v, w, u = 0.0, 0.0, 0.0
        v, w = DiffDrive.clamp(self, (v, w), current, dt, reverse_mps=reverse_mps)
        u_lo, u_hi = _sideways_window(_three(current)[2], float(dt), r.vy_max_mps,
                                      r.a_vy_mps2)
        return v, w, min(max(u, u_lo), u_hi)

    def step(self, pose: tuple[float, float, float], velocity: tuple[float, ...], dt: float
             ) -> tuple[float, float, float]:
        """The pose after ``dt`` at body-frame ``velocity`` (:func:`omni_step`)."""
        v, w, u = _three(velocity)
        return _omni_step(float(pose[0]), float(pose[1]), float(pose[2]), v, w, u, float(dt))

    def brake(self, velocity: tuple[float, ...], dt: float) -> tuple[float, ...]:
        """One ``dt`` of braking that keeps the path: ``v``, ``w``, ``vy`` scaled down together.

        All three reach zero at ``T = max(|v| / a_v, |w| / a_w, |vy| / a_vy)``; their ratios
        are kept, so the robot stops on the circle it was on (a line when ``w = 0``).
        """
        r = self.config
        v, w, u = _three(velocity)
        return _omni_brake(v, w, u, float(dt), r.a_v_mps2, r.a_w_radps2, r.a_vy_mps2)

    def stop_time(self, commands: FloatArray) -> float:
        """The longest time any of ``commands`` ``(B, 2 or 3)`` takes to brake to a stop (s)."""
        if not len(commands):
            return 0.0
        r = self.config
        return float(_longest_omni_stop_time(_three_columns(commands), r.a_v_mps2,
                                             r.a_w_radps2, r.a_vy_mps2))

    def longest_stop(self) -> float:
        """The longest stop from any speed within the limits (s)."""
        r = self.config
        return float(omni_stop_time(max(r.v_max_mps, abs(r.v_min_mps)), r.w_max_radps,
                                    r.vy_max_mps, r.a_v_mps2, r.a_w_radps2, r.a_vy_mps2))

    def rollout(self, pose: tuple[float, float, float], commands: FloatArray, dt: float,
                steps: int) -> FloatArray:
        """Rollouts ``(B, T, 3)`` of ``(v, w, vy)`` commands held for ``steps`` steps of ``dt``."""
        return _omni_rollout_kernel(float(pose[0]), float(pose[1]), float(pose[2]),
                                    _three_columns(commands), float(dt), int(steps))

    def continuation(self, pose: tuple[float, float, float], commands: FloatArray,
                     accel: FloatArray, hold: int, n: int, dt: float, field: Any,
                     obs_xy: FloatArray, obs_size: FloatArray, obs_square: NDArray[np.bool_],
                     dynamic_margin_m: float, thr_s: float, thr_d: float
                     ) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
        """:meth:`DiffDrive.continuation` of ``(v, w, vy)`` commands (the omni step, brake)."""
        r, fp = self.config, self.footprint
        cmds = _three_columns(commands)
        if fp.is_disc and hold == 1 and not np.any(accel):
            none2, none3 = np.empty((0, 2)), np.empty((0, 3))
            return _omni_braking_disc_kernel(
                float(pose[0]), float(pose[1]), float(pose[2]), cmds, none3, 1, 0.0, 0.0, 0.0,
                dt, n, r.a_v_mps2, r.a_w_radps2, field.values, field.origin_xy_m[0],
                field.origin_xy_m[1], field.resolution_m, obs_xy, obs_size, obs_square,
                float(r.radius_m), float(dynamic_margin_m), thr_s, thr_d, 0, float(r.radius_m),
                none3, none3, none2, np.inf, np.inf, float(r.vy_max_mps), float(r.a_vy_mps2))
        return _omni_continuation_kernel(
            float(pose[0]), float(pose[1]), float(pose[2]), cmds,
            _three_columns(accel), int(hold), float(r.v_min_mps), float(r.v_max_mps),
            float(r.w_max_radps), dt, n, r.a_v_mps2, r.a_w_radps2, field.values,
            field.origin_xy_m[0], field.origin_xy_m[1], field.resolution_m, obs_xy, obs_size,
            obs_square, float(r.radius_m), float(dynamic_margin_m), thr_s, thr_d, fp.kind,
            fp.inradius_m, fp.outline_groups, fp.interior_groups, fp.vertices,
            *lookup_certificate(field, fp), float(r.vy_max_mps), float(r.a_vy_mps2))


def robot_model(config: RobotConfig) -> Any:
    """The model of ``config`` (its ``model`` name in :data:`ROBOT_MODELS`).

    Built once per config and kept by the registry (:meth:`fuzzydwa.registry.Registry.memo`):
    the planners ask for it every cycle, a config is frozen and a model holds nothing but
    what the config gives it; registering or removing a model forgets the models built by it.

    Raises:
        ConfigError: an unknown model name (with the closest known one), or a model that
            does not derive from :class:`RobotModelBase` (whose hooks are read directly).
    """
    model = ROBOT_MODELS.memo(config.model, config, where="robot.model")
    if not isinstance(model, RobotModelBase):
        raise ConfigError(f"robot model '{config.model}' ({type(model).__name__}) does not "
                          f"derive from fuzzydwa.robot.RobotModelBase", "robot.model")
    return model


@numba.njit(cache=True)
def _rollout_kernel(x0: float, y0: float, th0: float, commands: FloatArray, dt: float,
                    steps: int) -> FloatArray:
    # The heading advances by the same angle every step, so cos/sin are advanced by rotation
    # (:func:`rotate`) instead of two trigonometric calls per sample-step.
    b = commands.shape[0]
    out = np.empty((b, steps, 3))
    c0 = math.cos(th0)
    s0 = math.sin(th0)
    for i in range(b):
        v = commands[i, 0]
        w = commands[i, 1]
        cw, sw = turn(w, dt)
        x = x0
        y = y0
        c = c0
        sn = s0
        for j in range(steps):
            x = along(x, v, c, dt)
            y = along(y, v, sn, dt)
            c, sn = rotate(c, sn, cw, sw)
            out[i, j, 0] = x
            out[i, j, 1] = y
            out[i, j, 2] = unicycle_heading(th0, w, dt, j)
    return out



_BRAKING_DISC = False
"""Compile-time switch of :func:`_continuation_py`: False in :func:`_continuation_kernel`, True
in its braking-disc specialisation (:func:`_braking_disc_kernel`)."""
_OMNI = False
"""Compile-time switch of :func:`_continuation_py`: True in its omnidirectional specialisation
(:func:`_omni_continuation_kernel`: commands ``(v, w, vy)``, the :func:`omni_step`)."""


def _continuation_py(x0: float, y0: float, th0: float, commands: FloatArray,
                     accel: FloatArray, hold: int, v_lo: float, v_hi: float, w_hi: float,
                     dt: float, n: int, a_v: float, a_w: float, field: FloatArray, ox: float,
                     oy: float, res: float, obs_xy: FloatArray, obs_size: FloatArray,
                     obs_square: NDArray[np.bool_], radius: float, dyn_margin: float,
                     thr_s: float, thr_d: float, kind: int, inradius: float,
                     outline: FloatArray, interior: FloatArray, vertices: FloatArray,
                     lip: float, clamp: float, vy_hi: float = 0.0, a_vy: float = 1.0
                     ) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
    # Per sample: ``hold`` steps starting at its command and changing it by ``accel`` per step
    # (clipped to the speed limits), then the arc-keeping brake from the speeds reached, then
    # standing still. hold = 1 with zero accel is the braking continuation.
    # With _BRAKING_DISC (a global, so a constant of the compilation) the same loop is compiled
    # for the braking continuation of a disc: no acceleration, the field and the surfaces
    # looked up directly (static_reach and nearest_moving_reach of a disc, by value). It is
    # the check every cycle runs on every sample; the general branches (polygon footprints,
    # evasive continuations) made it 3-5x slower. With _OMNI the commands are (v, w, vy), the
    # sideways speed held within +-vy_hi and braked at a_vy, and the step is omni_step.
    b = commands.shape[0]
    k = obs_xy.shape[0]
    tk = obs_xy.shape[1]
    min_static = np.empty(b)
    min_dynamic = np.empty(b)
    first = np.empty(b, dtype=np.int64)
    for i in range(b):
        vb = commands[i, 0]
        wb = commands[i, 1]
        ub = commands[i, 2] if _OMNI else 0.0
        if _OMNI:
            t_stop = omni_stop_time(vb, wb, ub, a_v, a_w, a_vy) if hold > 0 else 0.0
        else:
            t_stop = stop_time(vb, wb, a_v, a_w) if hold > 0 else 0.0
        x = x0
        y = y0
        th = th0
        ms = np.inf
        md = np.inf
        fc = n
        ds = 0.0
        for j in range(n):
            if j < hold:
                if j > 0 and not _BRAKING_DISC:
                    vb = min(max(vb + accel[i, 0], v_lo), v_hi)
                    wb = min(max(wb + accel[i, 1], -w_hi), w_hi)
                    if _OMNI:
                        ub = min(max(ub + accel[i, 2], -vy_hi), vy_hi)
                        t_stop = omni_stop_time(vb, wb, ub, a_v, a_w, a_vy)
                    else:
                        t_stop = stop_time(vb, wb, a_v, a_w)
                s = 1.0
            else:
                s = braking_factor((j - hold + 1) * dt, t_stop)
            if s > 0.0:
                if _OMNI:
                    x, y, th = omni_step(x, y, th, vb * s, wb * s, ub * s, dt)
                else:
                    x, y, th = unicycle_step(x, y, th, vb * s, wb * s, dt)
                if _BRAKING_DISC:
                    ds = bilinear_at(field, ox, oy, res, x, y) - radius
                else:
                    ds = static_reach(field, ox, oy, res, x, y, th, kind, radius, inradius,
                                      outline, interior, lip, clamp) - radius
                if ds < ms:
                    ms = ds
            elif k == 0 or tk == 1:
                break  # stopped: nothing changes any more
            if _BRAKING_DISC:
                dd = nearest_surface(x, y, obs_xy, j if tk > 1 else 0, obs_size, obs_square)
            else:
                dd = nearest_moving_reach(x, y, th, obs_xy, j if tk > 1 else 0, obs_size,
                                          obs_square, kind, radius, vertices)
            dd -= radius + dyn_margin
            if dd < md:
                md = dd
            fc = first_contact(fc, n, j, ds, dd, thr_s, thr_d)
        min_static[i] = ms
        min_dynamic[i] = md
        first[i] = fc
    return min_static, min_dynamic, first


_continuation_kernel = numba.njit(cache=True)(_continuation_py)
"""Clearance along each command's continuation (:meth:`DiffDrive.continuation`)."""
# The braking-disc specialisation: the same code with _BRAKING_DISC True (fuzzydwa.compiled).
_braking_disc_py = specialised(_continuation_py, "_braking_disc_py", _BRAKING_DISC=True)
_braking_disc_general = numba.njit(cache=True)(_braking_disc_py)


@numba.njit(cache=True)
def _braking_disc_kernel(x0: float, y0: float, th0: float, commands: FloatArray, dt: float,
                         n: int, a_v: float, a_w: float, field: FloatArray, ox: float,
                         oy: float, res: float, obs_xy: FloatArray, obs_size: FloatArray,
                         obs_square: NDArray[np.bool_], radius: float, dyn_margin: float,
                         thr_s: float, thr_d: float
                         ) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
    """The braking continuation of a disc (the specialisation of :func:`_continuation_py`).

    :func:`_continuation_kernel` with ``hold = 1``, no acceleration and a disc footprint,
    compiled from the same loop: the same results.
    """
    none2 = np.empty((0, 2))
    none3 = np.empty((0, 3))
    return _braking_disc_general(x0, y0, th0, commands, none2, 1, 0.0, 0.0, 0.0, dt, n, a_v,
                                 a_w, field, ox, oy, res, obs_xy, obs_size, obs_square, radius,
                                 dyn_margin, thr_s, thr_d, 0, radius, none3, none3, none2,
                                 np.inf, np.inf)


# The omnidirectional specialisation, likewise.
_omni_continuation_py = specialised(_continuation_py, "_omni_continuation_py", _OMNI=True)
_omni_continuation_kernel = numba.njit(cache=True)(_omni_continuation_py)
"""Clearance along each ``(v, w, vy)`` command's continuation (:meth:`Omni.continuation`)."""
_omni_braking_disc_py = specialised(_continuation_py, "_omni_braking_disc_py", _OMNI=True,
                                    _BRAKING_DISC=True)
_omni_braking_disc_kernel = numba.njit(cache=True)(_omni_braking_disc_py)
"""Its braking continuation of a disc (as :func:`_braking_disc_kernel` is the unicycle's)."""


@numba.njit(cache=True)
def _omni_rollout_kernel(x0: float, y0: float, th0: float, commands: FloatArray, dt: float,
                         steps: int) -> FloatArray:
    # :func:`omni_step` per step, the heading's cosine and sine advanced by rotation as in
    # :func:`_rollout_kernel`.
    b = commands.shape[0]
    out = np.empty((b, steps, 3))
    c0 = math.cos(th0)
    s0 = math.sin(th0)
    for i in range(b):
        v = commands[i, 0]
        w = commands[i, 1]
        u = commands[i, 2]
        cw, sw = turn(w, dt)
        x = x0
        y = y0
        c = c0
        sn = s0
        for j in range(steps):
            x = x + (v * c - u * sn) * dt
            y = y + (v * sn + u * c) * dt
            c, sn = rotate(c, sn, cw, sw)
            out[i, j, 0] = x
            out[i, j, 1] = y
            out[i, j, 2] = unicycle_heading(th0, w, dt, j)
    return out


@numba.njit(cache=True)
def _omni_step(x: float, y: float, th: float, v: float, w: float, vy: float, dt: float
               ) -> tuple[float, float, float]:
    return omni_step(x, y, th, v, w, vy, dt)


@numba.njit(cache=True)
def _sideways_window(vy_c: float, dt: float, vy_max: float, a_vy: float
                     ) -> tuple[float, float]:
    return sideways_window(vy_c, dt, vy_max, a_vy)


@numba.njit(cache=True)
def _omni_brake(v: float, w: float, vy: float, dt: float, a_v: float, a_w: float, a_vy: float
                ) -> tuple[float, float, float]:
    return omni_brake(v, w, vy, dt, a_v, a_w, a_vy)


@numba.njit(cache=True)
def _longest_omni_stop_time(commands: FloatArray, a_v: float, a_w: float, a_vy: float
                            ) -> float:
    t = 0.0
    for i in range(commands.shape[0]):
        t = max(t, omni_stop_time(commands[i, 0], commands[i, 1], commands[i, 2], a_v, a_w,
                                  a_vy))
    return t
