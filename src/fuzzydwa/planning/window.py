"""The dynamic window: velocity sampling, rollouts and clearance along rollouts.

Array convention (used by every planner and scoring term):

* commands ``(B, 2)``: ``(v, w)`` per sample, m/s and rad/s;
* rollouts ``(B, T, 3)``: ``(x, y, theta)`` after each of the T steps of ``dt``;
* per-sample values ``(B,)``.

Samples are never looped over in Python: rollouts and clearance are compiled kernels (numba).
The clearance kernel fuses the bilinear distance-field lookup, the moving-obstacle distances and
the per-sample reductions, so nothing of shape ``(B, T, K)`` is materialised. At the paper's
window (about 55 samples x 30 steps) a cycle is dominated by numpy call overhead, which the
kernels remove; see docs/performance.md for the measured numbers.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.world.grid import DistanceField, bilinear_at
from fuzzydwa.world.obstacles import surface_distance
from fuzzydwa.world.world import ObstacleState

__all__ = ["sample_window", "rollout", "RolloutBatch", "clearance_along", "evaluate_window",
           "brake_command"]

FloatArray = NDArray[np.float64]


def _axis_samples(lo: float, hi: float, res: float, cap: int) -> FloatArray:
    if hi < lo:
        hi = lo
    n = int(math.floor((hi - lo) / res + 1e-9)) + 1
    vals = lo + res * np.arange(n)
    if hi - vals[-1] > 1e-9:
        vals = np.append(vals, hi)
    if len(vals) > cap:
        vals = np.linspace(lo, hi, cap)
    return np.asarray(vals, dtype=np.float64)


def sample_window(velocity: tuple[float, float], robot: RobotConfig, window: WindowConfig
                  ) -> FloatArray:
    """Samples of Vs ∩ Vd on the resolution grid: ``(B, 2)`` commands, v-major order.

    Vs is the robot's speed range; Vd what one ``dt`` of acceleration reaches from the current
    ``(v, w)``. Both window edges are always included. The admissible set Va is applied after
    rollout (:func:`evaluate_window`), since it needs the distance to contact.
    """
    v_c, w_c = velocity
    dt = window.dt_s
    v_lo = max(robot.v_min_mps, v_c - robot.a_v_mps2 * dt)
    v_hi = min(robot.v_max_mps, v_c + robot.a_v_mps2 * dt)
    w_lo = max(-robot.w_max_radps, w_c - robot.a_w_radps2 * dt)
    w_hi = min(robot.w_max_radps, w_c + robot.a_w_radps2 * dt)
    vs = _axis_samples(v_lo, v_hi, window.v_resolution_mps, window.max_samples_v)
    ws = _axis_samples(w_lo, w_hi, window.w_resolution_radps, window.max_samples_w)
    vv, ww = np.meshgrid(vs, ws, indexing="ij")
    return np.stack([vv.ravel(), ww.ravel()], axis=1)


def rollout(pose: tuple[float, float, float], commands: FloatArray, dt: float, steps: int
            ) -> FloatArray:
    """Unicycle rollouts ``(B, T, 3)`` at constant command, the paper's equations (1)-(2).

    One step: ``x += v cos(theta) dt; y += v sin(theta) dt; theta += w dt`` (explicit Euler,
    the same update the simulator applies), so step k uses the heading after k - 1 steps.
    """
    return _rollout_kernel(float(pose[0]), float(pose[1]), float(pose[2]),
                           np.ascontiguousarray(commands, dtype=np.float64), float(dt), int(steps))


@numba.njit(cache=True)
def _rollout_kernel(x0: float, y0: float, th0: float, commands: FloatArray, dt: float,
                    steps: int) -> FloatArray:
    # The heading advances by the same angle every step, so cos/sin are advanced with the
    # angle-addition formulas instead of two trigonometric calls per sample-step (the
    # accumulated rounding after 30 steps is ~1e-15).
    b = commands.shape[0]
    out = np.empty((b, steps, 3))
    c0 = math.cos(th0)
    s0 = math.sin(th0)
    for i in range(b):
        v = commands[i, 0]
        w = commands[i, 1]
        cw = math.cos(w * dt)
        sw = math.sin(w * dt)
        x = x0
        y = y0
        c = c0
        sn = s0
        for j in range(steps):
            x += v * c * dt
            y += v * sn * dt
            c, sn = c * cw - sn * sw, sn * cw + c * sw
            out[i, j, 0] = x
            out[i, j, 1] = y
            out[i, j, 2] = th0 + w * dt * (j + 1)
    return out


@numba.njit(cache=True, fastmath=False)
def _clearance_kernel(xs: FloatArray, ys: FloatArray, field: FloatArray, ox: float, oy: float,
                      res: float, obs_xy: FloatArray, obs_size: FloatArray,
                      obs_square: NDArray[np.bool_], radius: float, dyn_margin: float
                      ) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
    b, t = xs.shape
    k = obs_xy.shape[0]
    tk = obs_xy.shape[1]
    min_static = np.empty(b)
    min_dynamic = np.empty(b)
    first = np.empty(b, dtype=np.int64)
    for i in range(b):
        ms = np.inf
        md = np.inf
        fc = t
        for j in range(t):
            px = xs[i, j]
            py = ys[i, j]
            d = bilinear_at(field, ox, oy, res, px, py)
            d -= radius
            if d < ms:
                ms = d
            dd = np.inf
            jj = j if tk > 1 else 0
            for q in range(k):
                e = surface_distance(px, py, obs_xy[q, jj, 0], obs_xy[q, jj, 1], obs_size[q],
                                     obs_square[q])
                if e < dd:
                    dd = e
            dd -= radius + dyn_margin
            if dd < md:
                md = dd
            if fc == t and (d < 0.0 or dd < 0.0):
                fc = j
        min_static[i] = ms
        min_dynamic[i] = md
        first[i] = fc
    return min_static, min_dynamic, first


@dataclass(frozen=True)
class RolloutBatch:
    """All samples of one cycle, rolled out and checked against obstacles.

    Attributes:
        commands: ``(B, 2)``.
        rollouts: ``(B, T, 3)``.
        times: ``(T,)`` time of each rollout step from now (s).
        min_static: ``(B,)`` smallest footprint clearance to the static map along the rollout (m).
        min_dynamic: ``(B,)`` smallest footprint clearance to moving obstacles (m; inf if none).
        first_contact: ``(B,)`` first step whose footprint touches an obstacle (T if none).
        admissible: ``(B,)`` Va: the robot can brake to a stop before the first contact.
    """

    commands: FloatArray
    rollouts: FloatArray
    times: FloatArray
    min_static: FloatArray
    min_dynamic: FloatArray
    first_contact: NDArray[np.int64]
    admissible: NDArray[np.bool_]

    @property
    def min_clearance(self) -> FloatArray:
        """``(B,)`` smallest clearance to anything along the rollout (m)."""
        return np.minimum(self.min_static, self.min_dynamic)

    def __len__(self) -> int:
        return int(self.commands.shape[0])


def clearance_along(rollouts: FloatArray, field: DistanceField, obstacles: ObstacleState,
                    times: FloatArray, radius_m: float, *, predict: bool,
                    dynamic_margin_m: float = 0.0
                    ) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
    """Footprint clearance along rollouts: ``(min_static, min_dynamic, first_contact)``.

    ``dynamic_margin_m`` is kept from moving obstacles on top of the footprint: clearance to
    them is reduced by it, so coming closer than the margin counts as contact.

    With ``predict`` the moving obstacles are advanced at constant velocity to each rollout
    time; without it they are held where they are now (classic DWA).
    """
    if len(obstacles) and predict:
        obs_xy = obstacles.predict(times)
    else:
        obs_xy = obstacles.position[:, None, :]
    xs = np.ascontiguousarray(rollouts[..., 0])
    ys = np.ascontiguousarray(rollouts[..., 1])
    return _clearance_kernel(xs, ys, field.values, field.origin_xy_m[0], field.origin_xy_m[1],
                             field.resolution_m, np.ascontiguousarray(obs_xy, dtype=np.float64),
                             obstacles.size.astype(np.float64), obstacles.is_square,
                             float(radius_m), float(dynamic_margin_m))


def evaluate_window(pose: tuple[float, float, float], velocity: tuple[float, float],
                    field: DistanceField, obstacles: ObstacleState, robot: RobotConfig,
                    window: WindowConfig, *, predict: bool,
                    commands: FloatArray | None = None,
                    dynamic_margin_m: float = 0.0) -> RolloutBatch:
    """Sample the window, roll out, check clearance and apply the braking admissibility Va.

    Va (the paper's equation 5): a sample is admissible when
    ``v <= sqrt(2 * dist(v, w) * a_v)`` and ``|w| <= sqrt(2 * ang(v, w) * a_w)``, where dist and
    ang are the distance and angle travelled before the first step that touches an obstacle
    (infinite when the whole rollout is free).
    """
    if commands is None:
        commands = sample_window(velocity, robot, window)
    steps = window.steps
    dt = window.dt_s
    rolls = rollout(pose, commands, dt, steps)
    times = dt * np.arange(1, steps + 1, dtype=float)
    ms, md, first = clearance_along(rolls, field, obstacles, times, robot.radius_m,
                                    predict=predict, dynamic_margin_m=dynamic_margin_m)
    t_free = np.where(first >= steps, np.inf, first * dt)
    v = np.abs(commands[:, 0])
    w = np.abs(commands[:, 1])
    with np.errstate(invalid="ignore"):
        ok_v = v * v <= 2.0 * v * t_free * robot.a_v_mps2 + 1e-12
        ok_w = w * w <= 2.0 * w * t_free * robot.a_w_radps2 + 1e-12
    ok_v |= v == 0
    ok_w |= w == 0
    return RolloutBatch(commands, rolls, times, ms, md, first, ok_v & ok_w)


def brake_command(velocity: tuple[float, float], robot: RobotConfig, window: WindowConfig
                  ) -> tuple[float, float]:
    """Full braking for one ``dt``: both speeds move toward zero by their deceleration limit."""
    v, w = velocity
    dv = robot.a_v_mps2 * window.dt_s
    dw = robot.a_w_radps2 * window.dt_s
    v_new = max(0.0, v - dv) if v >= 0 else min(0.0, v + dv)
    w_new = max(0.0, w - dw) if w >= 0 else min(0.0, w + dw)
    return (v_new, w_new)
