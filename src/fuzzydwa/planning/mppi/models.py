"""Nav2 MPPI's motion models (``include/nav2_mppi_controller/motion_models.hpp``).

A motion model turns the sampled control velocities ``cvx, cvy, cwz`` ``(B, T)`` into the
velocities the vehicle reaches, ``vx, vy, wz``: column 0 is the current speed, column ``i``
the control of column ``i - 1`` limited to one ``model_dt`` of acceleration from column
``i - 1`` (:meth:`MotionModel.predict`); it may also impose hard constraints on a control
sequence (:meth:`MotionModel.apply_constraints`: Ackermann's minimum turning radius).
:func:`integrate` rolls the velocities out into poses; :meth:`MotionModel.rollout` does both
in one compiled pass over the samples (what the optimiser runs), from the same step functions.
Models are registered by Nav2's names in :data:`MOTION_MODELS` (``diff_drive``, ``omni``,
``ackermann``); a robot model says which one it is
(:attr:`fuzzydwa.robot.RobotModelBase.mppi_motion_model`).

The integration is compiled without ``fastmath``: each step's products and sums are rounded as
written, so the fused rollout and :func:`integrate` agree to the bit (with ``fastmath`` the
compiler contracts and reorders them differently in different loops; the poses of the build
that had it differ from these by at most a few 1e-15 m).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import validate_values
from fuzzydwa.errors import PlannerError
from fuzzydwa.registry import Registry

__all__ = ["Constraints", "MotionModel", "DiffDriveMotionModel", "OmniMotionModel",
           "AckermannMotionModel", "MOTION_MODELS", "integrate"]

FloatArray = NDArray[np.float64]

MOTION_MODELS: Registry[type] = Registry("MPPI motion model", error=PlannerError)
"""Motion model classes by Nav2's names (``diff_drive``, ``omni``, ``ackermann``)."""


@dataclass(frozen=True)
class Constraints:
    """Nav2's ``ControlConstraints``: speed and acceleration limits (m/s, rad/s, per s)."""

    vx_max: float
    vx_min: float
    vy: float
    wz: float
    ax_max: float
    ax_min: float
    ay_max: float
    ay_min: float
    az_max: float


class MotionModel:
    """Nav2's motion model base: acceleration-limited velocity prediction, no hard constraint.

    Args:
        constraints: the limits ``predict`` applies.
        model_dt: one rollout step (s).
    """

    holonomic = False

    def __init__(self, constraints: Constraints, model_dt: float) -> None:
        self.constraints = constraints
        self.model_dt = float(model_dt)

    def predict(self, vx: FloatArray, wz: FloatArray, vy: FloatArray | None, cvx: FloatArray,
                cwz: FloatArray, cvy: FloatArray | None) -> None:
        """Fill columns ``1..T-1`` of ``vx, wz`` (and ``vy`` when holonomic) in place.

        Column 0 (the current speed) is the caller's.
        """
        c, dt = self.constraints, self.model_dt
        _predict_axis(vx, cvx, dt * c.ax_min, dt * c.ax_max)
        _predict_axis(wz, cwz, -dt * c.az_max, dt * c.az_max)
        if self.holonomic and vy is not None and cvy is not None:
            _predict_axis(vy, cvy, dt * c.ay_min, dt * c.ay_max)

    def rollout(self, state: FloatArray, cvx: FloatArray, cwz: FloatArray,
                cvy: FloatArray | None, vx: FloatArray, wz: FloatArray, vy: FloatArray | None,
                pose: tuple[float, float, float],
                out: tuple[FloatArray, FloatArray, FloatArray]
                ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """:meth:`predict` from the speed ``state`` ``(vx, vy, wz)``, then :func:`integrate`.

        In one compiled pass over the samples (each sample's velocities are rolled out while
        they are in the cache): column 0 of ``vx, wz`` (and ``vy``) is set to ``state``, the
        rest predicted from the controls, and the poses written to ``out``. The same values as
        the two calls, bit for bit (the same step functions, ``_predict_step`` and
        ``_integrate_step``).
        """
        c, dt = self.constraints, self.model_dt
        holo = bool(self.holonomic) and vy is not None and cvy is not None
        _rollout_kernel(cvx, cwz, cvx if cvy is None else cvy, vx, wz,
                        vx if vy is None else vy, holo, float(state[0]), float(state[1]),
                        float(state[2]), dt * c.ax_min, dt * c.ax_max, -dt * c.az_max,
                        dt * c.az_max, dt * c.ay_min, dt * c.ay_max, float(pose[0]),
                        float(pose[1]), float(pose[2]), dt, out[0], out[1], out[2])
        return out

    def apply_constraints(self, sequence: FloatArray) -> None:
        """Hard constraints on a ``(T, 3)`` control sequence (none for this model)."""


@MOTION_MODELS.register("diff_drive")
class DiffDriveMotionModel(MotionModel):
    """Differential drive: ``vx, wz``."""


@MOTION_MODELS.register("omni")
class OmniMotionModel(MotionModel):
    """Omnidirectional: ``vx, vy, wz``."""

    holonomic = True


@MOTION_MODELS.register("ackermann")
class AckermannMotionModel(MotionModel):
    """Car-like: ``vx, wz`` with ``|wz| <= |vx| / min_turning_r``.

    Args:
        min_turning_r: minimum turning radius (m), > 0 (Nav2's default 0.2).
    """

    def __init__(self, constraints: Constraints, model_dt: float, min_turning_r: float = 0.2
                 ) -> None:
        super().__init__(constraints, model_dt)
        validate_values({"min_turning_r": min_turning_r}, "mppi.ackermann",
                        positive=("min_turning_r",))
        self.min_turning_r = float(min_turning_r)

    def apply_constraints(self, sequence: FloatArray) -> None:
        """Limit ``wz`` to the turning radius at each step's ``vx``."""
        lim = np.abs(sequence[:, 0]) / self.min_turning_r
        sequence[:, 2] = np.minimum(np.maximum(sequence[:, 2], -lim), lim)


@numba.njit(cache=True, inline="always")
def _predict_step(last: float, c: float, min_delta: float, max_delta: float) -> float:
    # the control c within one step of acceleration of the last speed; the bounds mirror
    # when it is not positive (braking limits apply to reversing)
    if last > 0:
        lo = last + min_delta
        hi = last + max_delta
    else:
        lo = last - max_delta
        hi = last - min_delta
    if c < lo:
        c = lo
    if c > hi:
        c = hi
    return c


@numba.njit(cache=True)
def _predict_axis(v: FloatArray, cv: FloatArray, min_delta: float, max_delta: float) -> None:
    # v[:, i] = cv[:, i-1] within one step of acceleration of v[:, i-1]
    b, t = v.shape
    for r in range(b):
        last = v[r, 0]
        for i in range(1, t):
            last = _predict_step(last, cv[r, i - 1], min_delta, max_delta)
            v[r, i] = last


def integrate(vx: FloatArray, wz: FloatArray, vy: FloatArray | None,
              pose: tuple[float, float, float], model_dt: float,
              out: tuple[FloatArray, FloatArray, FloatArray] | None = None
              ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Poses ``(x, y, yaws)``, each ``(B, T)``, of velocities rolled out from ``pose``.

    Nav2's ``integrateStateVelocities``: ``yaw_i = yaw_0 + dt * sum_{k<=i} wz_k``; step ``i``
    moves by ``vx_i`` (and ``vy_i``) along the yaw *before* it (``yaw_{i-1}``, the start yaw for
    ``i = 0``), so column 0 is one step at the current speed from ``pose``.
    """
    b, t = vx.shape
    if out is None:
        out = (np.empty((b, t)), np.empty((b, t)), np.empty((b, t)))
    holo = vy is not None
    _integrate_kernel(vx, wz, vx if vy is None else vy, holo, float(pose[0]), float(pose[1]),
                      float(pose[2]), float(model_dt), out[0], out[1], out[2])
    return out


@numba.njit(cache=True, inline="always")
def _integrate_step(x: float, y: float, yaw: float, c: float, s: float, vx: float, vy: float,
                    wz: float, holo: bool, dt: float) -> tuple[float, float, float]:
    # one step along the yaw before it (c, s: its cosine and sine)
    dx = vx * c
    dy = vx * s
    if holo:
        dx -= vy * s
        dy += vy * c
    return x + dx * dt, y + dy * dt, yaw + wz * dt


@numba.njit(cache=True)
def _integrate_kernel(vx: FloatArray, wz: FloatArray, vy: FloatArray, holo: bool, x0: float,
                      y0: float, yaw0: float, dt: float, xs: FloatArray, ys: FloatArray,
                      yaws: FloatArray) -> None:
    b, t = vx.shape
    c0 = math.cos(yaw0)
    s0 = math.sin(yaw0)
    for r in range(b):
        x = x0
        y = y0
        yaw = yaw0
        c = c0
        s = s0
        for i in range(t):
            x, y, yaw = _integrate_step(x, y, yaw, c, s, vx[r, i], vy[r, i], wz[r, i], holo,
                                        dt)
            xs[r, i] = x
            ys[r, i] = y
            yaws[r, i] = yaw
            c = math.cos(yaw)
            s = math.sin(yaw)


@numba.njit(cache=True)
def _rollout_kernel(cvx: FloatArray, cwz: FloatArray, cvy: FloatArray, vx: FloatArray,
                    wz: FloatArray, vy: FloatArray, holo: bool, vx0: float, vy0: float,
                    wz0: float, ax_lo: float, ax_hi: float, az_lo: float, az_hi: float,
                    ay_lo: float, ay_hi: float, x0: float, y0: float, yaw0: float, dt: float,
                    xs: FloatArray, ys: FloatArray, yaws: FloatArray) -> None:
    # _predict_axis of each axis then _integrate_kernel, one step of one sample at a time
    # (the speeds' dependency chains overlap the trigonometry)
    b, t = vx.shape
    c0 = math.cos(yaw0)
    s0 = math.sin(yaw0)
    for r in range(b):
        lx = vx0
        lw = wz0
        ly = vy0 if holo else 0.0
        x = x0
        y = y0
        yaw = yaw0
        c = c0
        s = s0
        for i in range(t):
            if i > 0:
                lx = _predict_step(lx, cvx[r, i - 1], ax_lo, ax_hi)
                lw = _predict_step(lw, cwz[r, i - 1], az_lo, az_hi)
                if holo:
                    ly = _predict_step(ly, cvy[r, i - 1], ay_lo, ay_hi)
            vx[r, i] = lx
            wz[r, i] = lw
            if holo:
                vy[r, i] = ly
            x, y, yaw = _integrate_step(x, y, yaw, c, s, lx, ly, lw, holo, dt)
            xs[r, i] = x
            ys[r, i] = y
            yaws[r, i] = yaw
            c = math.cos(yaw)
            s = math.sin(yaw)
