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

from fuzzydwa.compiled import specialised
from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.planning.core.prediction import Predictor
from fuzzydwa.robot import first_contact, robot_model, unicycle_rollout
from fuzzydwa.world.footprint import (
    Footprint,
    disc_footprint,
    footprint_of,
    lookup_certificate,
    nearest_moving_reach,
    nearest_surface,
    static_reach,
)
from fuzzydwa.world.grid import DistanceField, bilinear_at
from fuzzydwa.world.world import ObstacleState

__all__ = ["sample_window", "rollout", "RolloutBatch", "clearance_along", "evaluate_window",
           "brake_command", "continuation_check", "ContinuationCheck", "fallback_command",
           "current_clearance", "evasion_check", "CONTACT_TOLERANCE_M", "axis_samples_into",
           "tiers_kernel", "margin_factor", "contact_threshold", "evasion_candidates",
           "merge_evasion", "command_tuple"]

CONTACT_TOLERANCE_M = 1e-6
"""Slack of the "does not reduce clearance" rule: a motion that keeps the footprint's clearance
within this of the clearance it has now counts as not coming closer (m)."""

FloatArray = NDArray[np.float64]
Prediction = bool | Predictor
"""How moving obstacles are advanced along rollouts: False (held), True (constant velocity) or
a :class:`~fuzzydwa.planning.core.prediction.Predictor`."""


@numba.njit(cache=True)
def axis_samples_into(lo: float, hi: float, res: float, cap: int, out: FloatArray) -> int:
    """One axis of the window into ``out[:m]``; returns ``m``, the number of samples.

    The resolution grid ``lo, lo + res, ...`` up to ``hi``, with ``hi`` itself appended when the
    grid falls short of it by more than 1e-9; thinned to ``cap`` evenly spaced values (NumPy's
    ``linspace(lo, hi, cap)``, written out to its bits) when it holds more. ``out`` holds at
    least ``cap`` values. The one definition of the window's axes: :func:`sample_window` and the
    fused cycle (:mod:`fuzzydwa.planning.fused.cycle`) both sample through it.
    """
    if hi < lo:
        hi = lo
    n = int(math.floor((hi - lo) / res + 1e-9)) + 1
    last = lo + res * float(n - 1)
    m = n + 1 if hi - last > 1e-9 else n
    if m > cap:
        div = cap - 1
        delta = hi - lo
        if div > 0:
            step = delta / div
            if step == 0:
                for i in range(cap):
                    out[i] = (float(i) / div) * delta + lo
            else:
                for i in range(cap):
                    out[i] = float(i) * step + lo
            out[cap - 1] = hi
        else:
            out[0] = 0.0 * delta + lo
        return cap
    for i in range(n):
        out[i] = lo + res * float(i)
    if m > n:
        out[n] = hi
    return m


def _axis_samples(lo: float, hi: float, res: float, cap: int) -> FloatArray:
    """The samples of one axis (:func:`axis_samples_into`)."""
    out = np.empty(max(int(cap), 1))
    m = axis_samples_into(float(lo), float(hi), float(res), int(cap), out)
    return out[:m]


def sample_window(velocity: tuple[float, ...], robot: RobotConfig, window: WindowConfig
                  ) -> FloatArray:
    """Samples of Vs ∩ Vd on the resolution grid: ``(B, 2)`` commands, v-major order.

    ``(B, 3)`` ``(v, w, vy)`` for a model with a third axis (``omni``, see
    :class:`~fuzzydwa.robot.Omni`).

    Vs is the robot's speed range; Vd what one ``dt`` of acceleration reaches from the current
    ``(v, w)``. Both window edges are always included. The admissible set Va is applied after
    rollout (:func:`evaluate_window`), since it needs the distance to contact.
    """
    model = robot_model(robot)
    ranges = model.reachable(velocity, window.dt_s)
    (v_lo, v_hi), (w_lo, w_hi) = ranges[0], ranges[1]
    vs = _axis_samples(v_lo, v_hi, window.v_resolution_mps, window.max_samples_v)
    ws = _axis_samples(w_lo, w_hi, window.w_resolution_radps, window.max_samples_w)
    if len(ranges) > 2:
        # a holonomic model's third axis, vy (its command space (v, w, vy); v-major, then w)
        us = _axis_samples(ranges[2][0], ranges[2][1], window.v_resolution_mps,
                           window.max_samples_vy)
        v3, w3, u3 = np.meshgrid(vs, ws, us, indexing="ij")
        return np.stack([v3.ravel(), w3.ravel(), u3.ravel()], axis=1)
    vv, ww = np.meshgrid(vs, ws, indexing="ij")
    cmds = np.stack([vv.ravel(), ww.ravel()], axis=1)
    # A model whose commands are coupled (a car's turning radius) keeps the ones it can follow.
    if model.feasible is None:
        return cmds
    cmds = model.feasible(cmds)
    _, first = np.unique(cmds, axis=0, return_index=True)
    return np.ascontiguousarray(cmds[np.sort(first)])


def rollout(pose: tuple[float, float, float], commands: FloatArray, dt: float, steps: int
            ) -> FloatArray:
    """Unicycle rollouts ``(B, T, 3)`` at constant command, the paper's equations (1)-(2).

    One step: ``x += v cos(theta) dt; y += v sin(theta) dt; theta += w dt`` (explicit Euler,
    the same update the simulator applies), so step k uses the heading after k - 1 steps.
    """
    return unicycle_rollout(pose, commands, dt, steps)


_CLEARANCE_DISC = False
"""Compile-time switch of :func:`_clearance_py`: False in :func:`_clearance_kernel`, True in
its disc specialisation (:func:`_clearance_disc_kernel`)."""


def _clearance_py(xs: FloatArray, ys: FloatArray, ths: FloatArray, field: FloatArray,
                  ox: float, oy: float, res: float, obs_xy: FloatArray, obs_size: FloatArray,
                  obs_square: NDArray[np.bool_], radius: float, dyn_margin: float,
                  kind: int, inradius: float, outline: FloatArray, interior: FloatArray,
                  vertices: FloatArray, lip: float, clamp: float
                  ) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
    # The footprint's clearance along rollouts ``(B, T)`` of positions (and headings). With
    # _CLEARANCE_DISC (a global, so a constant of the compilation) the same loop is compiled
    # for a disc: the field and the surfaces looked up directly (static_reach and
    # nearest_moving_reach of a disc, by value); the polygon branches made this every-cycle
    # check 3-4x slower (docs/performance.md).
    b, t = xs.shape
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
            if _CLEARANCE_DISC:
                d = bilinear_at(field, ox, oy, res, px, py)
                dd = nearest_surface(px, py, obs_xy, j if tk > 1 else 0, obs_size, obs_square)
            else:
                pth = ths[i, j]
                d = static_reach(field, ox, oy, res, px, py, pth, kind, radius, inradius,
                                 outline, interior, lip, clamp)
                dd = nearest_moving_reach(px, py, pth, obs_xy, j if tk > 1 else 0, obs_size,
                                          obs_square, kind, radius, vertices)
            d -= radius
            if d < ms:
                ms = d
            dd -= radius + dyn_margin
            if dd < md:
                md = dd
            fc = first_contact(fc, t, j, d, dd, 0.0, 0.0)
        min_static[i] = ms
        min_dynamic[i] = md
        first[i] = fc
    return min_static, min_dynamic, first


_clearance_kernel = numba.njit(cache=True)(_clearance_py)
"""Footprint clearance along rollouts (:func:`clearance_along`)."""
# The disc specialisation: the same code with _CLEARANCE_DISC True (fuzzydwa.compiled).
_clearance_disc_py = specialised(_clearance_py, "_clearance_disc_py", _CLEARANCE_DISC=True)
_clearance_disc_general = numba.njit(cache=True)(_clearance_disc_py)


@numba.njit(cache=True)
def _clearance_disc_kernel(xs: FloatArray, ys: FloatArray, field: FloatArray, ox: float,
                           oy: float, res: float, obs_xy: FloatArray, obs_size: FloatArray,
                           obs_square: NDArray[np.bool_], radius: float, dyn_margin: float
                           ) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
    """:func:`_clearance_kernel` for a disc footprint (its specialisation, the same loop)."""
    none3 = np.empty((0, 3))
    return _clearance_disc_general(xs, ys, xs, field, ox, oy, res, obs_xy, obs_size,
                                   obs_square, radius, dyn_margin, 0, radius, none3, none3,
                                   np.empty((0, 2)), np.inf, np.inf)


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
        admissible: ``(B,)`` Va: the robot can brake to a stop, on the arc, without contact
            (see :func:`evaluate_window` for the tiers).
        continuation: clearance along each candidate's braking continuation; ``B + 1`` rows,
            the last one is :attr:`brake`.
        tier: ``"clear"`` (some admissible sample keeps the safety margin), ``"margin"``
            (all enter it, at capped speed) or ``"none"``.
        rejected: samples rejected, per reason (``collision``: the continuation touches;
            ``margin``: it enters the safety margin too fast).
        brake: the arc-keeping brake command from the current velocity.
        brake_ok: whether braking keeps out of contact.
        margin_m: the robot's safety margin (m).
    """

    commands: FloatArray
    rollouts: FloatArray
    times: FloatArray
    min_static: FloatArray
    min_dynamic: FloatArray
    first_contact: NDArray[np.int64]
    admissible: NDArray[np.bool_]
    continuation: ContinuationCheck
    tier: str
    rejected: dict[str, int]
    brake: tuple[float, ...]
    brake_ok: bool
    margin_m: float = 0.0

    @property
    def min_clearance(self) -> FloatArray:
        """``(B,)`` smallest clearance to anything along the rollout (m)."""
        return np.minimum(self.min_static, self.min_dynamic)

    @property
    def margin_factor(self) -> FloatArray:
        """``(B,)`` penalty of the safety margin on each sample's score, in (0, 1].

        1 for a sample whose braking continuation keeps the margin; inside it, the share of
        the margin it keeps (``clearance / margin``, at least 0.05), so among motions into the
        margin the planner prefers those that stay farthest from contact. Like a costmap's
        inflation cost, it shapes the choice without closing a narrow passage.
        """
        c = self.continuation
        return _margin_factors(c.min_static, c.min_dynamic, len(self), float(self.margin_m))

    def __len__(self) -> int:
        return int(self.commands.shape[0])


def prediction(obstacles: ObstacleState, times: FloatArray, *, predict: Prediction
               ) -> FloatArray:
    """Moving-obstacle centres the kernels check against.

    With ``predict``, ``(K, T, 2)``: advanced to each of ``times`` by the predictor (``True``:
    at the sensed velocity); without it, ``(K, 1, 2)``: held where they are now (classic DWA).
    """
    if len(obstacles) and predict is not False:
        if predict is True:
            return np.ascontiguousarray(obstacles.predict(times), dtype=np.float64)
        return np.ascontiguousarray(predict.predict(obstacles, times), dtype=np.float64)
    return np.ascontiguousarray(obstacles.position[:, None, :], dtype=np.float64)


def clearance_along(rollouts: FloatArray, field: DistanceField, obstacles: ObstacleState,
                    times: FloatArray, radius_m: float, *, predict: Prediction,
                    dynamic_margin_m: float = 0.0, footprint: Footprint | None = None
                    ) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
    """Footprint clearance along rollouts: ``(min_static, min_dynamic, first_contact)``.

    ``dynamic_margin_m`` is kept from moving obstacles on top of the footprint: clearance to
    them is reduced by it, so coming closer than the margin counts as contact.

    With ``predict`` the moving obstacles are advanced at constant velocity to each rollout
    time; without it they are held where they are now (classic DWA).
    """
    obs_xy = prediction(obstacles, times, predict=predict)
    fp = footprint if footprint is not None else disc_footprint(radius_m)
    xs = np.ascontiguousarray(rollouts[..., 0])
    ys = np.ascontiguousarray(rollouts[..., 1])
    if fp.is_disc:
        return _clearance_disc_kernel(xs, ys, field.values, field.origin_xy_m[0],
                                      field.origin_xy_m[1], field.resolution_m, obs_xy,
                                      obstacles.size.astype(np.float64), obstacles.is_square,
                                      float(fp.radius_m), float(dynamic_margin_m))
    ths = np.ascontiguousarray(rollouts[..., 2])
    return _clearance_kernel(xs, ys, ths, field.values, field.origin_xy_m[0],
                             field.origin_xy_m[1], field.resolution_m, obs_xy,
                             obstacles.size.astype(np.float64), obstacles.is_square,
                             float(fp.radius_m), float(dynamic_margin_m), fp.kind,
                             fp.inradius_m, fp.outline_groups, fp.interior_groups, fp.vertices,
                             *lookup_certificate(field, fp))


def evaluate_window(pose: tuple[float, float, float], velocity: tuple[float, ...],
                    field: DistanceField, obstacles: ObstacleState, robot: RobotConfig,
                    window: WindowConfig, *, predict: Prediction,
                    commands: FloatArray | None = None,
                    dynamic_margin_m: float = 0.0, rest_horizon_s: float = 0.0
                    ) -> RolloutBatch:
    """Sample the window, roll out, check clearance and the braking admissibility Va.

    Va, the promise of Fox et al. (and the paper's equation 5) that the robot can stop before
    the obstacle, is checked along the motion the robot really follows when it brakes: the
    sample's command for one cycle, then braking that keeps the arc
    (:func:`continuation_check`). A sample is admissible when that continuation keeps out of
    contact and, if it enters the robot's ``safety_margin_m``, is no faster than
    ``margin_speed_mps`` (:func:`_tiers`). A motion that does not bring the footprint closer
    than it is now (turning in place, moving away) counts as keeping out of contact, so a robot
    already touching can always get out.

    With moving obstacles sensed, a sample whose braking continuation keeps clear of the
    static map but not of a moving obstacle is judged by its evasive continuation instead
    (:func:`evasion_check`): a robot that cannot stop out of an obstacle's way may still drive
    out of it. ``rest_horizon_s``: how long, once stopped, the braking continuation must stay
    clear of predicted moving obstacles beyond the horizon (:func:`continuation_check`).
    """
    if commands is None:
        commands = sample_window(velocity, robot, window)
    steps = window.steps
    dt = window.dt_s
    rolls = robot_model(robot).rollout(pose, commands, dt, steps)
    times = dt * np.arange(1, steps + 1, dtype=float)
    ms, md, first = clearance_along(rolls, field, obstacles, times, robot.radius_m,
                                    predict=predict, dynamic_margin_m=dynamic_margin_m,
                                    footprint=footprint_of(robot))
    brake = brake_command(velocity, robot, window)
    candidates = np.vstack([commands, np.asarray([brake], dtype=float)])
    check = continuation_check(pose, candidates, field, obstacles, robot, window,
                               predict=predict, dynamic_margin_m=dynamic_margin_m,
                               rest_horizon_s=rest_horizon_s)
    if len(obstacles):
        # Only candidates that braking keeps clear of the map but not of a moving obstacle can
        # be saved by evading (or be compared by when they are reached, in the fallback, which
        # only runs when no candidate's braking is clear): the others are not evaluated.
        thr_s, thr_d = _thresholds(check.now_static, check.now_dynamic, 0.0)
        rows = np.empty(len(candidates), dtype=np.int64)
        m = evasion_candidates(check.min_static, check.min_dynamic, len(candidates), thr_s,
                               thr_d, rows)
        if m:
            need = rows[:m]
            evade = evasion_check(pose, velocity, candidates[need], field, obstacles, robot,
                                  window, predict=predict, dynamic_margin_m=dynamic_margin_m)
            check = _with_evasion(check, evade, need)
    admissible, tier, counts = _tiers(check, candidates, robot)
    return RolloutBatch(commands, rolls, times, ms, md, first, admissible[:-1], check, tier,
                        counts, brake, bool(check.clear()[-1]), robot.safety_margin_m)


def _tiers(check: ContinuationCheck, commands: FloatArray, robot: RobotConfig
           ) -> tuple[NDArray[np.bool_], str, dict[str, int]]:
    """Admissible mask over ``commands`` (the last row is the brake command), its tier, counts.

    A continuation that touches (comes closer than now and overlaps) is never admissible. One
    that enters the safety margin is admissible only at no more than ``margin_speed_mps``: the
    margin slows the robot down, it does not close a passage narrower than the footprint plus
    twice the margin. When the robot is still faster than the cap, the slowest contact-free
    samples stay admissible (the robot slows down toward it). Tier: ``"clear"`` when some
    admissible sample keeps the margin, ``"margin"`` when all of them enter it, ``"none"``.
    The rule itself is :func:`tiers_kernel` (the fused cycle's too).
    """
    nc = len(commands)
    ok = np.empty(nc, dtype=np.bool_)
    contact = np.empty(nc, dtype=np.bool_)
    thr_s, thr_d = _thresholds(check.now_static, check.now_dynamic, 0.0)
    _, n_contact, n_margin, tier = tiers_kernel(
        check.min_static, check.min_dynamic, _speeds(commands), nc, thr_s,
        thr_d, robot.safety_margin_m, robot.margin_speed_mps, ok, contact)
    counts = {"collision": n_contact, "margin": n_margin}
    return ok, _TIER_NAMES[tier], {k: v for k, v in counts.items() if v}


def _speeds(commands: FloatArray) -> FloatArray:
    """The speed over the ground of each command: ``v``, or ``hypot(v, vy)`` with a ``vy``."""
    if commands.shape[1] > 2:
        return np.ascontiguousarray(np.hypot(commands[:, 0], commands[:, 2]))
    return np.ascontiguousarray(commands[:, 0])


_TIER_NAMES = ("none", "margin", "clear")
"""The tiers by :func:`tiers_kernel`'s code."""


@numba.njit(cache=True)
def tiers_kernel(ms: FloatArray, md: FloatArray, v: FloatArray, nc: int, thr_s: float,
                 thr_d: float, margin: float, speed_cap: float, ok: NDArray[np.bool_],
                 contact: NDArray[np.bool_]) -> tuple[int, int, int, int]:
    """The admissibility tiers of ``nc`` candidates (the last one the brake; see :func:`_tiers`).

    ``ms``, ``md``: each candidate's continuation clearances; ``v`` its speed command;
    ``thr_s``, ``thr_d``: the contact thresholds (:func:`contact_threshold`). Writes the
    admissible mask into ``ok`` and the contact-free one into ``contact``; returns
    ``(admissible, contact, margin, tier)``: the samples admissible, rejected for contact,
    rejected for entering the margin too fast (the brake not counted), and the tier (0 none,
    1 margin, 2 clear; :data:`_TIER_NAMES`).
    """
    b = nc - 1
    n_contact = 0
    any_clear = False
    for i in range(nc):
        clear = ms[i] >= thr_s and md[i] >= thr_d
        contact[i] = clear
        ok[i] = clear
        if i < b:
            if clear:
                any_clear = True
            else:
                n_contact += 1
    if not any_clear:
        return 0, b, 0, 0
    any_ok = False
    for i in range(nc):
        outside = ms[i] >= margin and md[i] >= margin
        ok[i] = contact[i] and (outside or abs(v[i]) <= speed_cap + 1e-12)
        if i < b and ok[i]:
            any_ok = True
    if not any_ok:
        slowest = np.inf
        for i in range(b):
            if contact[i]:
                slowest = min(slowest, abs(v[i]))
        for i in range(nc):
            ok[i] = contact[i] and abs(v[i]) <= slowest + 1e-12
    n_adm = 0
    n_margin = 0
    tier = 1
    for i in range(b):
        if ok[i]:
            n_adm += 1
            if ms[i] >= margin and md[i] >= margin:
                tier = 2
        elif contact[i]:
            n_margin += 1
    return n_adm, n_contact, n_margin, tier


@numba.njit(cache=True)
def evasion_candidates(ms: FloatArray, md: FloatArray, nc: int, thr_s: float, thr_d: float,
                       rows: NDArray[np.int64]) -> int:
    """The candidates evading may save, into ``rows[:m]``; returns ``m``.

    Those whose braking continuation (clearances ``ms``, ``md``) keeps clear of the static map
    but not of a moving obstacle (:func:`evaluate_window`); the fused cycle's too.
    """
    m = 0
    for i in range(nc):
        if ms[i] >= thr_s and not md[i] >= thr_d:
            rows[m] = i
            m += 1
    return m


@numba.njit(cache=True)
def merge_evasion(ms: FloatArray, md: FloatArray, rows: NDArray[np.int64], m: int,
                  e_ms: FloatArray, e_md: FloatArray, thr_s: float, thr_d: float) -> None:
    """The evasive continuations' clearances where they keep clear of both (:func:`_with_evasion`).

    Candidate ``rows[r]`` takes the evasive ``e_md[r]`` and the smaller static clearance of the
    two where ``e_ms[r]``, ``e_md[r]`` keep the contact thresholds.
    """
    for r in range(m):
        i = rows[r]
        if e_ms[r] >= thr_s and e_md[r] >= thr_d:
            ms[i] = min(ms[i], e_ms[r])
            md[i] = e_md[r]


@numba.njit(cache=True, inline="always")
def margin_factor(clearance: float, margin: float) -> float:
    """The safety margin's factor on a sample's score (:attr:`RolloutBatch.margin_factor`).

    1 without a margin; else the share of it the continuation's ``clearance`` keeps, in
    [0.05, 1].
    """
    if margin <= 0:
        return 1.0
    return min(max(clearance / margin, 0.05), 1.0)


@numba.njit(cache=True)
def _margin_factors(ms: FloatArray, md: FloatArray, b: int, margin: float) -> FloatArray:
    out = np.empty(b)
    for i in range(b):
        out[i] = margin_factor(min(ms[i], md[i]), margin)
    return out


@numba.njit(cache=True, inline="always")
def contact_threshold(now: float, margin_m: float) -> float:
    """Least clearance a continuation may reach: ``margin_m``, or just under ``now`` if less.

    A motion that does not come closer than the clearance ``now`` is never "contact"
    (:data:`CONTACT_TOLERANCE_M` of slack).
    """
    return min(margin_m, now - CONTACT_TOLERANCE_M)


def brake_command(velocity: tuple[float, ...], robot: RobotConfig, window: WindowConfig
                  ) -> tuple[float, ...]:
    """One ``dt`` of braking that keeps the arc: ``v`` and ``w`` scaled down together.

    Both speeds reach zero at the same time, ``T = max(|v| / a_v, |w| / a_w)``, so their ratio,
    the curvature, is kept and the robot stops on the arc it was on: the motion that the
    admissibility check (:func:`continuation_check`) assumed. Braking each speed at its own
    limit instead would cut a fast turn long before the forward speed, and the robot would
    coast straight off the arc (into the wall the arc was avoiding).
    """
    return robot_model(robot).brake(velocity, window.dt_s)


@dataclass(frozen=True)
class ContinuationCheck:
    """Clearance along each command's braking continuation (see :func:`continuation_check`).

    Attributes:
        min_static: ``(B,)`` smallest footprint clearance to the known map (m).
        min_dynamic: ``(B,)`` smallest footprint clearance to the moving obstacles, less the
            planner's dynamic margin (m; inf without obstacles).
        first_contact: ``(B,)`` first step of the continuation whose footprint comes closer
            than it is now *and* touches (T if none): how long the motion stays safe.
        now_static, now_dynamic: the footprint's clearances now (m), the same two ways.
        steps: continuation length (steps of ``dt``).
    """

    min_static: FloatArray
    min_dynamic: FloatArray
    first_contact: NDArray[np.int64]
    now_static: float
    now_dynamic: float
    steps: int

    def clear(self, margin_m: float = 0.0) -> NDArray[np.bool_]:
        """``(B,)`` continuations that keep ``margin_m`` or do not come closer than now."""
        thr_s, thr_d = _thresholds(self.now_static, self.now_dynamic, margin_m)
        return (self.min_static >= thr_s) & (self.min_dynamic >= thr_d)

    def clear_of_static(self) -> NDArray[np.bool_]:
        """``(B,)`` continuations that keep out of contact with the static map."""
        return self.min_static >= _thresholds(self.now_static, self.now_dynamic, 0.0)[0]

    def outside(self, margin_m: float) -> NDArray[np.bool_]:
        """``(B,)`` continuations that stay ``margin_m`` or more from everything."""
        return (self.min_static >= margin_m) & (self.min_dynamic >= margin_m)

    @property
    def min_clearance(self) -> FloatArray:
        """``(B,)`` smallest clearance along the continuation, static or moving (m)."""
        return np.minimum(self.min_static, self.min_dynamic)


def _thresholds(now_static: float, now_dynamic: float, margin_m: float) -> tuple[float, float]:
    """Least clearance a continuation may reach, to the static map and to moving obstacles.

    ``margin_m``, or just under the clearance the footprint has now when that is less: a motion
    that does not come closer than now is never "contact".
    """
    return (float(contact_threshold(now_static, margin_m)),
            float(contact_threshold(now_dynamic, margin_m)))


def current_clearance(pose: tuple[float, float, float], field: DistanceField,
                      obstacles: ObstacleState, radius_m: float, dynamic_margin_m: float = 0.0,
                      footprint: Footprint | None = None) -> tuple[float, float]:
    """``(static, dynamic)`` footprint clearance at ``pose`` now (m), as the kernels see it.

    ``footprint``: a polygon footprint (a disc of ``radius_m`` when None or a disc).
    """
    if footprint is not None and not footprint.is_disc:
        return _footprint_clearance_now(pose, field, obstacles, footprint, dynamic_margin_m)
    x, y = float(pose[0]), float(pose[1])
    c_s = field.at(x, y) - radius_m
    c_d = (obstacles.clearance_at(x, y) - radius_m - dynamic_margin_m
           if len(obstacles) else math.inf)
    return c_s, c_d


def _footprint_clearance_now(pose: tuple[float, float, float], field: DistanceField,
                             obstacles: ObstacleState, fp: Footprint, dynamic_margin_m: float
                             ) -> tuple[float, float]:
    one = np.asarray([[[pose[0], pose[1], pose[2]]]], dtype=np.float64)
    held = obstacles.position[:, None, :] if len(obstacles) else np.zeros((0, 1, 2))
    xs, ys, ths = one[..., 0].copy(), one[..., 1].copy(), one[..., 2].copy()
    ms, md, _ = _clearance_kernel(xs, ys, ths, field.values, field.origin_xy_m[0],
                                  field.origin_xy_m[1], field.resolution_m,
                                  np.ascontiguousarray(held, dtype=np.float64),
                                  obstacles.size.astype(np.float64), obstacles.is_square,
                                  float(fp.radius_m), float(dynamic_margin_m), fp.kind,
                                  fp.inradius_m, fp.outline_groups, fp.interior_groups,
                                  fp.vertices, *lookup_certificate(field, fp))
    return float(ms[0]), float(md[0])


def continuation_check(pose: tuple[float, float, float], commands: FloatArray,
                       field: DistanceField, obstacles: ObstacleState, robot: RobotConfig,
                       window: WindowConfig, *, predict: Prediction, dynamic_margin_m: float = 0.0,
                       rest_horizon_s: float = 0.0) -> ContinuationCheck:
    """Clearance along the motion each command really leads to if the robot then brakes.

    The continuation of a command ``(v, w)``: one step of ``dt`` at ``(v, w)`` (the cycle it is
    applied for), then :func:`brake_command` step after step (both speeds scaled down together,
    so the robot stops on the same arc), then standing still, for at least the rollout horizon
    (moving obstacles keep moving while the robot waits). Moving obstacles are advanced at their
    sensed velocity when ``predict`` is set, held where they are otherwise. Each step uses the
    simulator's own Euler update, so the continuation of the command a planner sends next cycle
    when it brakes is exactly the rest of this one: a robot that found one admissible command
    always has one more.

    With predicted moving obstacles, ``rest_horizon_s`` more of standing still is checked: a
    robot as sluggish as the paper's cannot get out of the way of an obstacle that arrives
    where it stopped soon after, so a stop is safe only where no predicted obstacle comes for
    a while (braking's promise, Fraichard & Asama's inevitable collision states, over a longer
    time). Held obstacles (no prediction) do not move, so nothing changes then.
    """
    dt = window.dt_s
    cmds = np.ascontiguousarray(commands, dtype=np.float64)
    t_stop = robot_model(robot).stop_time(cmds)
    n = max(window.steps, int(math.ceil(t_stop / dt - 1e-9)) + 1)
    if rest_horizon_s > 0 and predict is not False and len(obstacles):
        n += int(math.ceil(rest_horizon_s / dt - 1e-9))
    return _run_continuations(pose, cmds, np.zeros_like(cmds), 1, n, field, obstacles, robot,
                              window, predict=predict, dynamic_margin_m=dynamic_margin_m)


def evasion_check(pose: tuple[float, float, float], velocity: tuple[float, ...],
                  commands: FloatArray, field: DistanceField, obstacles: ObstacleState,
                  robot: RobotConfig, window: WindowConfig, *, predict: Prediction,
                  dynamic_margin_m: float = 0.0) -> ContinuationCheck:
    """Clearance along each command's *evasive* continuation, for moving obstacles.

    Braking to a stop is no escape from an obstacle that keeps coming: a robot standing in its
    path is hit all the same (an inevitable collision state under braking need not be one
    under every motion, Fraichard & Asama 2004). The evasive continuation of a command keeps
    the acceleration that leads to it from the current velocity (the change ``command -
    velocity`` per cycle, within the speed limits) for the rollout horizon, so a sample that
    starts to speed up and turn away goes on doing so, then brakes on its arc to a stop. A
    sample whose braking continuation keeps clear of the static map may count this
    continuation against the moving obstacles instead (:func:`evaluate_window`).
    """
    cmds = np.ascontiguousarray(commands, dtype=np.float64)
    accel = cmds - np.asarray(velocity, dtype=np.float64)[None, :]
    t_max = robot_model(robot).longest_stop()
    hold = window.steps
    n = hold + int(math.ceil(t_max / window.dt_s - 1e-9)) + 1
    return _run_continuations(pose, cmds, accel, hold, n, field, obstacles, robot, window,
                              predict=predict, dynamic_margin_m=dynamic_margin_m)


def _run_continuations(pose: tuple[float, float, float], cmds: FloatArray, accel: FloatArray,
                       hold: int, n: int, field: DistanceField, obstacles: ObstacleState,
                       robot: RobotConfig, window: WindowConfig, *, predict: Prediction,
                       dynamic_margin_m: float) -> ContinuationCheck:
    dt = window.dt_s
    times = dt * np.arange(1, n + 1, dtype=float)
    obs_xy = prediction(obstacles, times, predict=predict)
    fp = footprint_of(robot)
    now_s, now_d = current_clearance(pose, field, obstacles, robot.radius_m, dynamic_margin_m,
                                     footprint=fp)
    thr_s, thr_d = _thresholds(now_s, now_d, 0.0)
    ms, md, first = robot_model(robot).continuation(
        pose, cmds, accel, hold, n, dt, field, obs_xy, obstacles.size.astype(np.float64),
        obstacles.is_square, dynamic_margin_m, thr_s, thr_d)
    return ContinuationCheck(ms, md, first, now_s, now_d, n)


def _with_evasion(brake: ContinuationCheck, evade: ContinuationCheck,
                  rows: NDArray[np.int64]) -> ContinuationCheck:
    """One check per candidate: braking, or evading where braking meets a moving obstacle.

    ``evade`` holds the evasive continuations of the candidates ``rows`` (indices, rising), the
    ones whose braking keeps clear of the static map but not of a moving obstacle. The static
    map is always judged by the braking continuation (the one whose promise carries over from
    cycle to cycle); where the evasive continuation keeps clear of both, the candidate takes it
    (its clearances, static the smaller of the two). The contact step is the later of the two
    where evading keeps clear of the static map, so the fallback prefers the motion that is
    reached last.
    """
    ms, md, fc = brake.min_static.copy(), brake.min_dynamic.copy(), brake.first_contact.copy()
    thr_s, thr_d = _thresholds(evade.now_static, evade.now_dynamic, 0.0)
    merge_evasion(ms, md, rows, len(rows), evade.min_static, evade.min_dynamic, thr_s, thr_d)
    sub_fc = fc[rows]
    fc[rows] = np.where(evade.clear_of_static(), np.maximum(sub_fc, evade.first_contact), sub_fc)
    return ContinuationCheck(ms, md, fc, brake.now_static, brake.now_dynamic,
                             max(brake.steps, evade.steps))


def fallback_command(batch: RolloutBatch) -> tuple[float, ...]:
    """The least dangerous command when no sample is admissible.

    The arc-keeping brake when its continuation keeps out of contact (it always does after an
    admissible cycle among static obstacles); otherwise, among the candidates (samples and the
    brake) whose continuation keeps clear of static obstacles if there are any, the one whose
    continuation touches latest, ties to the one keeping the most clearance, then to the
    lowest index. Never a blind straight brake.
    """
    if batch.brake_ok:
        return batch.brake
    c = batch.continuation
    # Static obstacles stay out of reach whenever some candidate keeps clear of them: a moving
    # obstacle may still reach the robot, but it never drives into a wall to dodge one.
    static_ok = c.clear_of_static()
    first = np.where(static_ok, c.first_contact, -1) if static_ok.any() else c.first_contact
    order = np.lexsort((-np.arange(len(first)), c.min_clearance, first))
    best = int(order[-1])
    if best == len(batch.commands):
        return batch.brake
    return command_tuple(batch.commands[best])


def command_tuple(row: FloatArray) -> tuple[float, ...]:
    """One row of a commands array as the command tuple (``(v, w)`` or ``(v, w, vy)``)."""
    if len(row) == 2:
        return (float(row[0]), float(row[1]))
    return tuple([float(c) for c in row])
