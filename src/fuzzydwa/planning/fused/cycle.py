"""The fused cycle: one compiled pass over the window for planners whose critics all have kernels.

:class:`~fuzzydwa.planning.presets.local.SampledLocalPlanner` runs a cycle as named parts: the
window (:func:`~fuzzydwa.planning.core.window.evaluate_window`), then every critic's ``prepare``,
``score`` and ``reject``, then :func:`~fuzzydwa.planning.core.scoring.score`. At the paper's window
(55 samples) that is dominated by fixed costs (dozens of small numpy calls, Python per critic), and
the braking continuation of every sample, with two trigonometric calls per step, costs more than the
rollouts. When every critic of a planner has a compiled term
(:meth:`~fuzzydwa.planning.parts.critics.CriticBase.fused_term`), the planner runs the same cycle
here instead, in two compiled calls:

1. :func:`_window_phase`: sampling, rollouts fused with their clearance (nothing of shape
   ``(B, T, 3)`` is stored), the braking continuation of every candidate, the evasive one
   where it is needed, the admissibility tiers and the safety-margin factor;
2. NumPy's ``arctan2`` of the rollouts' end points, one call for both bearings (NumPy's
   vectorised ``arctan2`` and the C library's differ in the last bit for some inputs; the
   reference critics use NumPy's, so this call stays NumPy's);
3. :func:`_score_phase`: each critic's term through its own kernel (in
   :mod:`fuzzydwa.planning.parts.critics`; the passable heading's sectors probed there too), the
   normalisation by the sum over admissible samples (NumPy's pairwise summation, written out),
   the weights, the margin factor and the argmax.

Every value that reaches a decision is computed with the reference paths' arithmetic, in their
order, so a fused cycle returns exactly the :class:`~fuzzydwa.planning.core.base.Decision` of the
generic one (``tests/planning/fused/test_fused.py``, ``tests/test_golden.py``). Shortcuts are taken
only where they provably change nothing:

* **Braking continuations, bounded first.** Each candidate's continuation is first run with
  the heading's cosine and sine advanced by rotation instead of two library calls per step,
  with a rigorous bound on how far its positions, hence its clearances, can be from the exact
  ones (:func:`_continuation_error`). A candidate whose bounds decide every test the cycle
  applies (contact, safety margin) keeps them; one certainly clear and certainly inside the
  margin needs the exact clearance only for its margin factor, and gets it
  (:func:`_exact_band`) only if its best possible total can still win; the others (within the
  bound of a threshold) are run again at once by the exact kernel
  (:func:`fuzzydwa.robot._braking_disc_kernel`). Their values are then the reference's.
* **Lookups that cannot matter are skipped.** After a lookup, the map's Lipschitz certificate
  (:meth:`~fuzzydwa.world.grid.DistanceField.clamped_step`) and the distance to each moving
  obstacle (1 per metre of path, plus the track's own motion) bound how far the robot can go
  before a value could fall below what matters (the running clipped minimum of a rollout, the
  cut of a continuation's tests); the points in between are not looked up. Predicted tracks
  out of reach of a sample are not looked at; exact re-runs and the evasive continuation see
  every track. A continuation whose later steps all lie within every budget stops there (its
  bounds are final). A rollout looks up its end point first: the minimum over the looked-up
  steps does not depend on their order, and a low running minimum lets more steps go.
* **Bounds shared along a row, floors for continuations.** Samples of one ``v`` and
  neighbouring ``w`` roll out within millimetres of each other: each step keeps a lower bound
  from the last sample that looked it up, less the certificate's slope times the largest
  distance between the two rollouts there. A rollout's lower bounds also bound its braking
  continuation (the same curve, :func:`_continuation_floor`): where they clear its tests, it
  is not run at all.

A cycle with no admissible sample whose brake is not clear either (the fallback compares exact
continuation values of every candidate) is handed back to the generic path, which recomputes
it from scratch. Polygon footprints run the exact general continuation kernel (no bounds); a
robot model runs fused when it declares a compiled motion the cycle has
(:func:`fused_motion`, :data:`_PHASES`: ``DiffDrive.fused_motion = "unicycle"``,
``Omni.fused_motion = "omni"``); other models, and tracks that are not one per sensed
obstacle, run the parts.

The ``"omni"`` motion (commands ``(v, w, vy)``) is phase 1 compiled again with the switch
``_OMNI`` (:func:`fuzzydwa.compiled.specialised`, as :mod:`fuzzydwa.robot` compiles its
continuations): the window's third axis (:func:`~fuzzydwa.robot.sideways_window`, sampled as
``sample_window`` samples it), the omni brake, the tiers by the speed over the ground, the
evasive continuations by the omni kernel, and the rollouts and their clearance by the omni
model's own kernels (exact: none of the unicycle's row bounds and floors, which rest on its
geometry). Its braking and evasive continuations of a disc skip the lookups no test can
tell (:func:`_omni_disc_continuations`, exact positions); a polygon's run the exact kernel.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from fuzzydwa.compiled import specialised
from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.planning.core.base import (
    Decision,
    Observation,
    PlanStatus,
    nominal_decision,
    term_scores,
)
from fuzzydwa.planning.core.parts import Critic, FusedTerm, SampleScale
from fuzzydwa.planning.core.scoring import scaled_argmax, weighted_total
from fuzzydwa.planning.core.window import (
    Prediction,
    _clearance_disc_kernel,
    _clearance_kernel,
    axis_samples_into,
    contact_threshold,
    evasion_candidates,
    margin_factor,
    merge_evasion,
    prediction,
    tiers_kernel,
)
from fuzzydwa.planning.parts.critics import (
    KIND_CLEARANCE,
    KIND_DIST,
    KIND_HEADING,
    KIND_PASSABLE_HEADING,
    KIND_VELOCITY,
    _sectors_kernel,
    clearance_term_kernel,
    dist_term_kernel,
    heading_term_kernel,
    new_velocity_term_kernel,
    passable_heading_term_kernel,
    velocity_term_kernel,
)
from fuzzydwa.robot import (
    RobotModelBase,
    _braking_disc_kernel,
    _continuation_kernel,
    _omni_braking_disc_kernel,
    _omni_continuation_kernel,
    _omni_rollout_kernel,
    along,
    arc_brake,
    braking_factor,
    omni_brake,
    omni_step,
    omni_stop_time,
    reachable_window,
    robot_model,
    rotate,
    sideways_window,
    stop_time,
    turn,
    unicycle_heading,
)
from fuzzydwa.world.footprint import footprint_of, moving_reach, static_reach
from fuzzydwa.world.grid import (
    bilinear_at,
    bilinear_cell,
    bilinear_flat_low_at,
    edge_distance,
    lerp4,
    lerp4_clamped,
)
from fuzzydwa.world.obstacles import surface_distance
from fuzzydwa.world.world import nearest_shape_distance

__all__ = ["FusedCycle", "fused_terms", "fused_motion", "MOTION_METHODS"]

FloatArray = NDArray[np.float64]

_U = 2.0 ** -53
"""Unit roundoff of float64."""


def fused_terms(critics: Sequence[Critic]) -> tuple[FusedTerm, ...] | None:
    """The compiled terms of ``critics``, or None when any of them has none.

    A critic's ``fused_term()`` (:class:`~fuzzydwa.planning.core.parts.Critic`) is trusted only
    while the class that defines it also defines the ``score``, ``prepare`` and ``reject`` the
    critic uses: a subclass that overrides one of them (a user's variant of a built-in critic)
    runs through the generic path.
    """
    out = []
    for c in critics:
        owner = next((k for k in type(c).__mro__ if "fused_term" in vars(k)), None)
        if owner is None:
            return None
        for method in ("score", "prepare", "reject"):
            if getattr(type(c), method, None) is not getattr(owner, method, None):
                return None
        term = c.fused_term()
        if term is None:
            return None
        out.append(term)
    return tuple(out)


MOTION_METHODS = ("reachable", "feasible", "clamp", "step", "brake", "stop_time",
                  "longest_stop", "rollout", "continuation")
"""The robot model's members a fused motion stands for (:func:`fused_motion`): its methods and
its ``feasible`` hook (the cycle samples the whole box of the window)."""


def fused_motion(model: RobotModelBase) -> str | None:
    """The compiled motion ``model`` declares (its ``fused_motion``) and the cycle has, or None.

    Trusted only while the class that declares it also defines every method of
    :data:`MOTION_METHODS` the model uses: a subclass that overrides one (a drive whose wheels
    slip, say) moves otherwise, and runs the named parts.
    """
    cls = type(model)
    kind = cls.fused_motion
    if kind not in _PHASES:
        return None
    owner = next(k for k in cls.__mro__ if "fused_motion" in vars(k))
    for method in MOTION_METHODS:
        if getattr(cls, method) is not getattr(owner, method):
            return None
    return str(kind)


# ---------------------------------------------------------------------------------------------
# Phase 1: window, rollouts, clearance, continuations, tiers
# ---------------------------------------------------------------------------------------------

class Workspace(NamedTuple):
    """Named views of the float workspace, one value per candidate of the cycle.

    The storage is one ``(23, columns)`` array (columns: candidates, the brake command last),
    which is what crosses into compiled code; each compiled phase names its rows with
    :func:`_views` (the only place the row order is written). Blocks of neighbouring rows a
    kernel reads together have views of their own.
    """

    v: FloatArray
    """Linear speed of each candidate command (m/s)."""
    w: FloatArray
    """Turn rate of each candidate command (rad/s)."""
    mc: FloatArray
    """Rollout clearance (the clipped minimum over its steps, m)."""
    ex: FloatArray
    """x of the rollout's end point (m)."""
    ey: FloatArray
    """y of the rollout's end point (m)."""
    eth: FloatArray
    """Heading at the rollout's end (rad)."""
    cms: FloatArray
    """Braking continuation's clearance to the static map (m)."""
    cmd: FloatArray
    """Braking continuation's clearance to the moving obstacles (m)."""
    factor: FloatArray
    """Safety-margin factor (times the planner's sample scales once they are applied)."""
    los: FloatArray
    """Lower bound of ``cms`` (continuation bounds, :func:`_bounds_block`)."""
    his: FloatArray
    """Upper bound of ``cms``."""
    lod: FloatArray
    """Lower bound of ``cmd``."""
    hid: FloatArray
    """Upper bound of ``cmd``."""
    fhi: FloatArray
    """Upper bound of ``factor`` (equal to it where it is exact)."""
    band: FloatArray
    """1 where the margin factor is only bounded (its exact value computed if it can win)."""
    dyt: FloatArray
    """Target's y less the end point's: arctan2's first operand for the target's bearing."""
    dym: FloatArray
    """End point's y less the robot's: arctan2's first operand for the end point's bearing."""
    dxt: FloatArray
    """Target's x less the end point's (second operand of the target's bearing)."""
    dxm: FloatArray
    """End point's x less the robot's (second operand of the end point's bearing)."""
    rls: FloatArray
    """Lower bound the rollout gives on its continuation's static clearance
    (:func:`_continuation_floor`)."""
    rld: FloatArray
    """Lower bound the rollout gives on its continuation's moving clearance."""
    cert: FloatArray
    """1 where ``rls``/``rld`` already decide the continuation's tests (no bounds run)."""
    vw: FloatArray
    """``(2, columns)``: rows ``v``, ``w`` (the commands, as :func:`_bounds_block` reads them)."""
    bounds: FloatArray
    """``(4, columns)``: rows ``los``, ``his``, ``lod``, ``hid``."""
    dy: FloatArray
    """``(2, columns)``: rows ``dyt``, ``dym`` (NumPy's arctan2 of both bearings, one call)."""
    dx: FloatArray
    """``(2, columns)``: rows ``dxt``, ``dxm``."""
    vy: FloatArray
    """Sideways speed of each candidate command (m/s; 0 but for the ``"omni"`` motion)."""


_ROWS = 23


class Rollouts(NamedTuple):
    """How phase 1 rolls the samples out (:func:`_rollout_range`)."""

    dt: float
    """Step of the rollouts (s)."""
    steps: int
    """Steps of a rollout."""
    nw: int
    """Samples per row of the window (turn rates per speed)."""
    rot: FloatArray
    """``(2, steps, nw)``: the heading table's cosines and sines (:func:`_heading_table`)."""


class MapLookup(NamedTuple):
    """The map as the rollouts look it up: the distance field and its certificate."""

    field: FloatArray
    """The distance field (C order)."""
    flat: FloatArray
    """``field.ravel()``, for the disc footprint's lookups."""
    ox: float
    """x of the field's origin (m)."""
    oy: float
    """y of the field's origin (m)."""
    res: float
    """Cell size (m)."""
    clamp: float
    """The value the certificate's lookups clamp the field at (m)."""
    inv_lip: float
    """One over the certificate's slope, rounded down."""


class FootprintShape(NamedTuple):
    """The robot's footprint as the compiled reach functions take it (``static_reach``)."""

    kind: int
    """0: a disc, else the polygon's kind."""
    inradius: float
    """Radius of the polygon's inscribed disc (m)."""
    outline: FloatArray
    """The polygon's outline groups."""
    interior: FloatArray
    """The polygon's interior groups."""
    vertices: FloatArray
    """The polygon's vertices."""


class Tracks(NamedTuple):
    """The moving obstacles as the rollouts' clearance checks them (:func:`_track_reach`)."""

    xy: FloatArray
    """``(K, T, 2)``: each track's centre per step (``T = 1``: held where it is)."""
    size: FloatArray
    """Each track's size (radius or half side, m)."""
    square: NDArray[np.bool_]
    """Whether each track is a square."""
    gap: FloatArray
    """How close each track's surface comes to the start, less the radius and margin (m)."""
    spread: FloatArray
    """How far each track moves over a rollout's steps (m)."""
    step: FloatArray
    """How far each track moves in one step (m; 0 held)."""
    slack: float
    """Rounding of a surface distance anywhere a rollout reaches (m)."""


class Scratch(NamedTuple):
    """One thread's scratch of :func:`_rollout_range` (its own: ranges run on threads)."""

    idx: NDArray[np.int64]
    """The tracks in reach of the sample."""
    budget: FloatArray
    """Per track in reach: the step it is next due for a lookup."""
    used: FloatArray
    """Per track in reach: one over the most a step changes its distance."""
    px: FloatArray
    """x of a block of lanes' rollouts, step-major (:func:`_roll_lanes`)."""
    py: FloatArray
    """y of the same."""


@numba.njit(cache=True, inline="always")
def _views(ws: FloatArray) -> Workspace:
    """The named views of the workspace storage ``ws`` (:class:`Workspace`)."""
    return Workspace(ws[0], ws[1], ws[2], ws[3], ws[4], ws[5], ws[6], ws[7], ws[8], ws[9],
                     ws[10], ws[11], ws[12], ws[13], ws[14], ws[15], ws[16], ws[17], ws[18],
                     ws[19], ws[20], ws[21], ws[0:2], ws[9:13], ws[15:17], ws[17:19],
                     ws[22])


# Indices of the parameter vector ``p``.
(_P_VMIN, _P_VMAX, _P_WMAX, _P_AV, _P_AW, _P_DT, _P_VRES, _P_WRES, _P_RADIUS, _P_DYN,
 _P_MARGIN, _P_MSPEED, _P_CAP, _P_LONGEST, _P_FIELD_ROUND, _P_REST, _P_VYMAX, _P_AVY,
 _P_CAPVY) = range(19)
_NP = 19
# _P_REST: steps a braking continuation stands still beyond its stop against predicted tracks
# (continuation_check's rest_horizon_s). _P_VYMAX, _P_AVY, _P_CAPVY: the sideways axis of the
# "omni" motion (vy_max_mps, a_vy_mps2, max_samples_vy).
# Integer results of phase 1.
_R_B, _R_NADM, _R_NCONTACT, _R_NMARGIN, _R_BRAKE_OK, _R_NONE, _R_NEXACT, _R_N = range(8)


@numba.njit(cache=True, inline="always")
def _bilinear_bounds(values: FloatArray, ox: float, oy: float, res: float, inv_res: float,
                     x: float, y: float, eps: float, clamp: float
                     ) -> tuple[float, float, float]:
    """``(value, bound, clamped)``: the field near ``(x, y)``, and how far from it it may be.

    ``clamped`` is the interpolant of the values clamped at ``clamp`` there (within the same
    bound). The bound covers :func:`bilinear_at` at any point within ``eps`` of ``(x, y)`` per
    coordinate; it is inf where such a point may lie in another cell or off the grid (where
    the interpolant's slope changes or it jumps to ``-res``). Computed with
    ``inv_res = 1 / res`` (a product, not a quotient: the bound covers that too).
    """
    h, w = values.shape
    gx = (x - ox) * inv_res - 0.5
    gy = (y - oy) * inv_res - 0.5
    eg_x = eps * inv_res + 16.0 * _U * (abs(gx) + 2.0)
    eg_y = eps * inv_res + 16.0 * _U * (abs(gy) + 2.0)
    if not (gx >= -0.5 + eg_x and gy >= -0.5 + eg_y and gx <= w - 0.5 - eg_x
            and gy <= h - 0.5 - eg_y):
        if not (gx >= -0.5 - eg_x and gy >= -0.5 - eg_y and gx <= w - 0.5 + eg_x
                and gy <= h - 0.5 + eg_y):
            return -res, 0.0, -np.inf  # off the grid, and so is every point that near
        return -res, np.inf, -np.inf
    x0, y0, x1, y1, fx, fy = bilinear_cell(h, w, gx, gy)
    # Another cell is within reach: the interpolant's slope changes there.
    if (fx < eg_x and x0 > 0) or (fx > 1.0 - eg_x and x1 < w - 1) \
            or (fy < eg_y and y0 > 0) or (fy > 1.0 - eg_y and y1 < h - 1):
        return 0.0, np.inf, -np.inf
    v00 = values[y0, x0]
    v10 = values[y0, x1]
    v01 = values[y1, x0]
    v11 = values[y1, x1]
    val = lerp4(v00, v10, v01, v11, fx, fy)
    low = lerp4_clamped(v00, v10, v01, v11, fx, fy, clamp)
    dx = max(abs(v10 - v00), abs(v11 - v01))
    dy = max(abs(v01 - v00), abs(v11 - v10))
    big = max(max(abs(v00), abs(v10)), max(abs(v01), abs(v11)))
    return val, dx * eg_x + dy * eg_y + 32.0 * _U * (big + 1.0), low


@numba.njit(cache=True)
def _continuation_bounds(x0: float, y0: float, th0: float, v0: float, w0: float, dt: float,
                         n: int, a_v: float, a_w: float, field: FloatArray, ox: float,
                         oy: float, res: float, obs_xy: FloatArray, obs_size: FloatArray,
                         obs_square: NDArray[np.bool_], idx: NDArray[np.int64], m: int,
                         track_step: FloatArray, eps: float, eps_d: float, lip: float,
                         clamp: float, cut_s: float, cut_d: float, field_round: float,
                         budget_d: FloatArray, used_d: FloatArray
                         ) -> tuple[float, float, float, float]:
    """Bounds ``(lo_s, hi_s, lo_d, hi_d)`` along the braking continuation of ``(v0, w0)``.

    On the smallest field value and nearest-surface distance as
    :func:`fuzzydwa.robot._braking_disc_kernel` computes them (before the radius and margin
    are subtracted): the same steps, with the heading's cosine and sine advanced by rotation.
    ``eps`` bounds the resulting position error per coordinate. Only the ``m`` tracks of
    ``idx`` are looked at (the others are out of reach, see :func:`_window_phase`).

    Steps whose values are certainly at least ``cut_s`` (field) or ``cut_d`` (a track) are
    not looked up: after each lookup, the field (Lipschitz constant ``lip`` per metre for its
    values clamped at ``clamp``, see :meth:`~fuzzydwa.world.grid.DistanceField.clamped_step`)
    and each track's distance (1 per metre of the robot's path, plus the track's own
    ``track_step`` per step) cannot fall below the cut within the distance left. Such steps
    change no bound that can decide a test at or below the cuts.

    One candidate of :func:`_bounds_block` (tracks ``idx[:m]``).
    """
    vw = np.empty((2, 1))
    vw[0, 0] = v0
    vw[1, 0] = w0
    out = np.empty((4, 1))
    _bounds_block(0, 1, x0, y0, math.cos(th0), math.sin(th0), vw, dt, n, a_v, a_w, field,
                  ox, oy, res, obs_xy, obs_size, obs_square, obs_size, obs_size, 0.0, idx, m,
                  track_step, eps, eps_d, lip, clamp, cut_s, cut_d, field_round, budget_d,
                  used_d, out, np.zeros(1))
    return out[0, 0], out[1, 0], out[2, 0], out[3, 0]


@numba.njit(cache=True)
def _bounds_block(i_lo: int, i_hi: int, x0: float, y0: float, c0: float, s0: float,
                  vw: FloatArray, dt: float, n: int, a_v: float, a_w: float,
                  field: FloatArray, ox: float, oy: float, res: float, obs_xy: FloatArray,
                  obs_size: FloatArray, obs_square: NDArray[np.bool_], gap: FloatArray,
                  spr_c: FloatArray, near: float, idx: NDArray[np.int64], m_all: int,
                  track_step: FloatArray, eps: float, eps_d: float, lip: float,
                  clamp: float, cut_s: float, cut_d: float, field_round: float,
                  budget_d: FloatArray, used_d: FloatArray, out: FloatArray,
                  skip: FloatArray) -> None:
    """:func:`_continuation_bounds` of candidates ``i_lo .. i_hi - 1``, into ``out[:, i]``.

    Candidates with ``skip[i] != 0`` are passed over (``out[:, i]`` left as it is).

    Commands ``vw[:, i]``; ``c0``, ``s0`` the start heading's cosine and sine. The tracks
    looked at: ``idx[:m_all]`` where ``m_all >= 0``, else per candidate those whose surface
    (``gap``, ``spr_c``, see :func:`_window_phase`) its continuation can come within ``near``
    of. The candidates are looped over here, not in a caller of a per-candidate function:
    numba counts references to the arrays a function is handed, two atomic operations per
    array and call (inlined or not), about a tenth of a cycle in PythonRobotics' setting.
    """
    k = obs_xy.shape[0]
    for i in range(i_lo, i_hi):
        if skip[i] != 0.0:
            continue
        v0 = vw[0, i]
        w0 = vw[1, i]
        if m_all >= 0:
            m = m_all
        else:
            # the continuation's path length: |v0| dt (1 + sum of the braking factors)
            t_stop = stop_time(v0, w0, a_v, a_w)
            reach = abs(v0) * (dt + 0.5 * t_stop) * (1.0 + 1e-9)
            m = 0
            for q in range(k):
                if gap[q] - reach - spr_c[q] < near:
                    idx[m] = q
                    m += 1
        tk = obs_xy.shape[1]
        t_stop = stop_time(v0, w0, a_v, a_w)
        inv_t = 1.0 / t_stop if t_stop > 0.0 else 0.0
        inv_res = 1.0 / res
        inv_lip = (1.0 / lip) * (1.0 - 1e-12)
        x = x0
        y = y0
        c = c0  # cos and sin of the start heading (the same for every candidate of a cycle)
        sn = s0
        # The heading turns by w0 s dt per step, with s falling by dt / t_stop per step: the turn
        # itself is rotated by a fixed angle each step. Its cosines and sines are taken only when
        # a second step is reached (many continuations are decided at their first lookup).
        cd = sd = cb = sb = 0.0
        lo_s = np.inf
        hi_s = np.inf
        lo_d = np.inf
        hi_d = np.inf
        budget = -1.0
        since = 0.0
        for r in range(m):
            budget_d[r] = -1.0
            used_d[r] = 0.0
        # what the steps' lengths after step j can add up to at most, over (1 - j dt / t_stop)^2:
        # |v0| dt times the sum of the braking factors still to come, which is at most their
        # integral from j on (they fall linearly), inflated well beyond the rounding of the
        # factors and of the running sums
        rest_scale = abs(v0) * (1.0 + 1e-9) * (0.5 * t_stop) * (1.0 + 1e-6)
        for j in range(n):
            # the exact kernel's steps (its branches taken alike), s as a product
            if j == 0:
                s = 1.0
            elif t_stop > j * dt:
                s = 1.0 - j * dt * inv_t
            else:
                s = 0.0
            step = 0.0
            looked = False
            if s > 0.0:
                if j > 0:
                    # the previous step's rotations (s > 0 there too), as the kernel took them
                    if j == 1:
                        alpha = w0 * dt
                        beta = alpha * dt * inv_t
                        cd = math.cos(alpha)
                        sd = math.sin(alpha)
                        cb = math.cos(beta)
                        sb = math.sin(beta)
                    c, sn = rotate(c, sn, cd, sd)
                    cd, sd = rotate(cd, sd, cb, -sb)  # the turn itself turns back by beta
                v = v0 * s
                x = along(x, v, c, dt)
                y = along(y, v, sn, dt)
                step = abs(v) * dt * (1.0 + 1e-9)
                since += step
                if since > budget:
                    val, err, low = _bilinear_bounds(field, ox, oy, res, inv_res, x, y, eps, clamp)
                    if val - err < lo_s:
                        lo_s = val - err
                    if val + err < hi_s:
                        hi_s = val + err
                    since = 0.0
                    edge = edge_distance(field, ox, oy, res, x, y)
                    budget = min((low - err - field_round - cut_s) * inv_lip, edge) \
                        - 4.0 * eps - 1e-9 * (1.0 + abs(x) + abs(y))
                    looked = True
            elif m == 0 or tk == 1:
                break
            if m > 0:
                jj = j if tk > 1 else 0
                dd = np.inf
                for r in range(m):
                    q = idx[r]
                    used_d[r] += step + track_step[q]
                    if used_d[r] <= budget_d[r]:
                        continue
                    e = surface_distance(x, y, obs_xy[q, jj, 0], obs_xy[q, jj, 1], obs_size[q],
                                         obs_square[q])
                    used_d[r] = 0.0
                    budget_d[r] = e - eps_d - cut_d - 1e-9 * (1.0 + abs(e))
                    looked = True
                    if e < dd:
                        dd = e
                if dd - eps_d < lo_d:
                    lo_d = dd - eps_d
                if dd + eps_d < hi_d:
                    hi_d = dd + eps_d
            if looked:
                # Nothing left to look up (every later step within every budget): the bounds are
                # final, the remaining steps would change nothing.
                rest = 0.0
                if s > 0.0 and inv_t > 0.0:
                    f = max(1.0 - j * dt * inv_t, 0.0) + 1e-12
                    rest = rest_scale * f * f + 1e-12 * (1.0 + abs(v0) * dt * n)
                if (since + rest) * (1.0 + 1e-6) > budget:
                    continue
                done = True
                for r in range(m):
                    q = idx[r]
                    more = rest + (n - 1 - j) * track_step[q] if tk > 1 else rest
                    if (used_d[r] + more) * (1.0 + 1e-6) > budget_d[r]:
                        done = False
                        break
                if done:
                    break
        out[0, i] = lo_s
        out[1, i] = hi_s
        out[2, i] = lo_d
        out[3, i] = hi_d


_LANES = 32
"""Samples whose rollouts (continuations) are advanced together, step by step."""
@numba.njit(cache=True, inline="always")
def _padded(k: int) -> int:
    """``k`` rounded up to whole 64-byte cache lines of float64, plus one line.

    Per-thread scratch rows that threads update every step must not share a line (false
    sharing made two threads slower than one).
    """
    return ((k + 7) // 8 + 1) * 8


_DEAL = 64
"""Samples per block dealt to a thread (``window.threads`` > 1): a multiple of ``_LANES``, and
long enough that two threads seldom write the same cache line of a row of the workspace."""


@numba.njit(cache=True)
def _heading_table(axis_w: FloatArray, nw: int, c0: float, s0: float, dt: float, steps: int,
                   rot: FloatArray) -> None:
    """The heading's cosine and sine at each step of a rollout of each ``w`` of the window.

    ``rot[0, j, c]``, ``rot[1, j, c]``: those a rollout of ``w = axis_w[c]`` moves by at step
    ``j`` (:func:`fuzzydwa.robot._rollout_kernel`'s rotation from ``(c0, s0)`` by the cosine
    and sine of ``w dt``, the same bits). They do not depend on ``v``: every row of the window
    shares them (the window holds each ``w`` once per ``v``).
    """
    # Step by step, every column side by side (each column's own recurrence, the same bits):
    # contiguous stores a step, which LLVM vectorises, not one column's steps nw apart.
    cw = np.empty(nw)
    sw = np.empty(nw)
    ci = np.full(nw, c0)
    si = np.full(nw, s0)
    for c in range(nw):
        cw[c], sw[c] = turn(axis_w[c], dt)
    for j in range(steps):
        for c in range(nw):
            rot[0, j, c] = ci[c]
            rot[1, j, c] = si[c]
            ci[c], si[c] = rotate(ci[c], si[c], cw[c], sw[c])


@numba.njit(cache=True, inline="always")
def _roll_lanes(v: float, col0: int, nl: int, x0: float, y0: float, dt: float, steps: int,
                rot: FloatArray, px: FloatArray, py: FloatArray) -> None:
    """The rollout positions of ``nl`` samples of one ``v`` into ``px[j * _LANES + q]``, ...

    (``py`` the same): flat rows of ``_LANES``. The turn of lane ``q`` is that of column
    ``col0 + q`` of the heading table ``rot`` (:func:`_heading_table`).
    :func:`fuzzydwa.robot._rollout_kernel`'s arithmetic per sample (the heading's cosine and
    sine advanced by rotation, from the table), the samples side by side (``nl <= _LANES``).
    The rows are flat with a constant stride so that LLVM sees step ``j`` read row ``j - 1``
    ``_LANES`` values back: with 2-D rows (a stride it only knows at run time) its vector path
    for the steps after the first needed run-time overlap checks, hoisted over all the steps,
    where row ``j - 1`` and row ``j`` of one array always "overlap": the loop ran scalar.
    """
    c0 = np.uint64(col0)  # (unsigned: no index wrapping in the loops)
    lanes = np.uint64(_LANES)
    if steps > 0:
        for q in range(nl):
            uq = np.uint64(q)
            px[uq] = along(x0, v, rot[0, 0, c0 + uq], dt)
            py[uq] = along(y0, v, rot[1, 0, c0 + uq], dt)
    for j in range(1, steps):
        row = np.uint64(j) * lanes
        for q in range(nl):
            uq = np.uint64(q)
            px[row + uq] = along(px[row - lanes + uq], v, rot[0, j, c0 + uq], dt)
            py[row + uq] = along(py[row - lanes + uq], v, rot[1, j, c0 + uq], dt)


@numba.njit(cache=True, inline="always")
def _cut(m: float, cap: float, r: float) -> float:
    """The bar a lookup must go below to lower the running clipped minimum ``m``.

    ``min(m, cap) + r`` (``r``: what the lookups' values hold beyond the clearance, the radius
    or the radius and dynamic margin), raised by its rounding: a value at or above it cannot
    lower ``min(m, cap)``.
    """
    cut = min(m, cap) + r
    return cut + 8.0 * _U * (abs(cut) + r + 1.0)


@numba.njit(cache=True, inline="always")
def _looked_up(d: float, low: float, j: int, radius: float, rnd_r: float, lowest: float,
               ms: float, arg: int) -> tuple[float, float, float, int]:
    """A rollout's lookup at step ``j``: ``(bound, lowest, ms, arg)`` after it.

    ``d``, ``low``: the field and the clamped field there; ``bound`` the lower bound it gives
    on the clamped field (less its rounding ``rnd_r``), ``lowest`` the smallest of them so
    far; ``ms`` the running minimum of the static clearance (``d`` less the radius) and
    ``arg`` its step.
    """
    bound = low - rnd_r
    d -= radius
    if d < ms:
        return bound, min(lowest, bound), d, j
    return bound, min(lowest, bound), ms, arg


@numba.njit(cache=True, inline="always")
def _steps_within(budget: float, inv_step: float, limit: int) -> int:
    """The most steps ``k <= limit`` of length ``1 / inv_step`` whose path fits ``budget``."""
    kf = budget * inv_step * (1.0 - 1e-9)  # k * step <= budget for every k <= kf
    if not kf >= 1.0:  # (NaN too)
        return 0
    if kf >= limit:
        return limit
    return int(kf)


@numba.njit(cache=True, inline="always")
def _continuation_floor(v: float, w: float, dt: float, steps: int, a_v: float, a_w: float,
                        radius: float, rdm: float, field_round: float, edge: float, x0: float,
                        y0: float, floor_s: float, floor_d: float, held: bool, lip_r: float,
                        clamp_r: float, eps_c: float, slack_d: float) -> tuple[float, float]:
    """Lower bounds on a sample's braking continuation from its rollout (``rls``, ``rld``).

    ``floor_s`` bounds the field clamped at ``clamp_r`` from below at every step of the
    rollout and at the start, ``floor_d`` the nearest track's surface distance (tracks held
    still: ``held``). Both the rollout and the arc-keeping braking continuation of ``(v, w)``
    turn by ``w / |v|`` per metre of path: they are explicit Euler polygons of one curve ``C``
    (a circle, or a line), whose vertices lie within ``|kappa| / 2`` times the sum of their
    squared step lengths of ``C`` at the same arc length. With steps of ``|v| dt`` (rollout)
    and ``|v| s_j dt`` (braking, ``s_j <= 1`` falling linearly over ``t_stop``) every vertex of
    the continuation, of path at most ``|v| (dt + t_stop / 2)``, is then within

        ``|w| |v| dt^2 / 2 (1 + t_stop / (3 dt) + K) + |v| dt / 2`` (+ any path beyond the
        rollout's)

    of a vertex ``K <= steps`` of the rollout (or the start), and the field (slope ``lip_r``,
    clamped) and each surface distance (slope 1) can be at most that much lower there.
    ``edge``: how far the box of the rollout's vertices (the start's included) is from the
    grid's edge.
    Rounding (the continuation's cosines of the accumulated heading, the rollout's rotations,
    the lookups) is covered by ``eps_c`` and generous absolute terms. Written as lower bounds
    of the continuation kernel's values: the field less the radius, the nearest surface less
    the radius and dynamic margin (``-inf`` where no bound holds: moving tracks, the grid's
    edge within reach).
    """
    av = abs(v)
    aw = abs(w)
    t_stop = stop_time(av, aw, a_v, a_w)
    travel_c = av * (dt + 0.5 * t_stop) * (1.0 + 1e-9)  # the continuation's path, at most
    travel_r = av * dt * steps
    slack = 4.0 * eps_c + 1e-9 * (1.0 + abs(x0) + abs(y0) + travel_r + travel_c)
    delta = (0.5 * aw * dt * dt * (av * (1.0 + t_stop / (3.0 * dt))
                                   + min(steps * av, travel_c / dt + av))
             + 0.5 * av * dt + max(0.0, travel_c - travel_r)) * (1.0 + 1e-9) + slack
    # every point in question, and the segments between them, lie within delta of the box of
    # the rollout's vertices (``edge``: its distance to the grid's edge): inside the grid
    if not edge > delta + 1e-6 * (1.0 + abs(x0) + abs(y0)):
        return -np.inf, -np.inf
    floor_s = floor_s - lip_r * delta - field_round - radius \
        - 16.0 * _U * (abs(floor_s) + clamp_r + radius + 1.0)
    if held:
        return floor_s, floor_d - delta - 2.0 * slack_d - rdm - 16.0 * _U * (rdm + 1.0)
    return floor_s, -np.inf


@numba.njit(cache=True, inline="always")
def _lane_block(i: int, i_hi: int, nw: int, v: float, x0: float, y0: float, dt: float,
                steps: int, rot: FloatArray, px: FloatArray, py: FloatArray, edge0: float,
                v_top: float, ox: float, oy: float, res: float, fw: int, fh: int
                ) -> tuple[int, float]:
    """Roll out the block of lanes that starts at sample ``i``; ``(its end, its edge room)``.

    A block is the next samples of one row of the window (one ``v``, consecutive columns of
    the heading table), the rest of the row in blocks of even length (LLVM's vector path
    wants at least about 20 lanes; 81 -> 27, 27, 27 rather than 32, 32, 17). The edge room is
    how far these rollouts' vertices (and the start) keep from the grid's edge, where the
    field jumps (no certificate reaches across it): at least the start's edge distance less
    the longest path, else the box of the vertices decides.
    """
    col0 = i % nw
    rest = min(i_hi - i, nw - col0)
    parts = (rest + _LANES - 1) // _LANES
    nl = (rest + parts - 1) // parts
    _roll_lanes(v, col0, nl, x0, y0, dt, steps, rot, px, py)
    box_edge = edge0 - v_top * dt * steps * (1.0 + 1e-9) \
        - 1e-9 * (1.0 + abs(x0) + abs(y0))
    if not box_edge > 1e-6 * (1.0 + abs(x0) + abs(y0)):
        bx0 = bx1 = x0
        by0 = by1 = y0
        for j in range(steps):
            for q in range(nl):
                bx0 = min(bx0, px[j * _LANES + q])
                bx1 = max(bx1, px[j * _LANES + q])
                by0 = min(by0, py[j * _LANES + q])
                by1 = max(by1, py[j * _LANES + q])
        box_edge = min(min(bx0 - ox, ox + fw * res - bx1),
                       min(by0 - oy, oy + fh * res - by1))
    return i + nl, box_edge


@numba.njit(cache=True, inline="always")
def _tracks_in_reach(k: int, gap: FloatArray, spr_r: FloatArray, reach: float, cap: float,
                     idx: NDArray[np.int64]) -> int:
    """How many tracks a rollout of path ``reach`` can come within ``cap`` of (into ``idx``)."""
    m = 0
    for q in range(k):
        if gap[q] - reach - spr_r[q] < cap:
            idx[m] = q
            m += 1
    return m


@numba.njit(cache=True, inline="always")
def _track_budgets(m: int, step: float, track_step: FloatArray, idx: NDArray[np.int64],
                   budget_d: FloatArray, used_d: FloatArray) -> None:
    """Per track in reach: due at once, and one over the most a step changes its distance.

    Into ``budget_d`` and ``used_d`` (inf: neither the track nor the robot moves).
    """
    for r in range(m):
        budget_d[r] = 0.0
        span = step + track_step[idx[r]]
        used_d[r] = 1.0 / span if span > 0.0 else np.inf


@numba.njit(cache=True, inline="always")
def _nearest_track(x: float, y: float, jj: int, m: int, idx: NDArray[np.int64],
                   obs_xy: FloatArray, obs_size: FloatArray, obs_square: NDArray[np.bool_]
                   ) -> float:
    """The nearest surface of the tracks ``idx[:m]`` at their step ``jj`` (inf: none)."""
    dd = np.inf
    for r in range(m):
        q = idx[r]
        e = surface_distance(x, y, obs_xy[q, jj, 0], obs_xy[q, jj, 1], obs_size[q],
                             obs_square[q])
        if e < dd:
            dd = e
    return dd


@numba.njit(cache=True, inline="always")
def _polygon_step(x: float, y: float, pth: float, jj: int, ms: float, md: float, m: int,
                  idx: NDArray[np.int64], field: FloatArray, ox: float, oy: float, res: float,
                  kind: int, radius: float, inradius: float, rdm: float, outline: FloatArray,
                  interior: FloatArray, vertices: FloatArray, inv_lip_r: float,
                  clamp_r: float, obs_xy: FloatArray, obs_size: FloatArray,
                  obs_square: NDArray[np.bool_]) -> tuple[float, float]:
    """A polygon footprint's step at ``(x, y, pth)``: the running minima ``(ms, md)``.

    With its reach to the map and to the tracks in reach (no bounds: every step is looked up).
    """
    d = static_reach(field, ox, oy, res, x, y, pth, kind, radius, inradius, outline, interior,
                     1.0 / inv_lip_r, clamp_r)
    d -= radius
    if d < ms:
        ms = d
    if m > 0:
        dd = np.inf  # nearest_moving_reach over the tracks in reach
        for r in range(m):
            q = idx[r]
            e = moving_reach(x, y, pth, obs_xy[q, jj, 0], obs_xy[q, jj, 1], obs_size[q],
                             obs_square[q], kind, radius, vertices)
            if e < dd:
                dd = e
        dd -= rdm
        if dd < md:
            md = dd
    return ms, md


@numba.njit(cache=True, inline="always")
def _end_point(i: int, x: float, y: float, th: float, x0: float, y0: float, tx: float,
               ty: float, ws: FloatArray) -> None:
    """Sample ``i``'s rollout end ``(x, y, th)``, and its bearings' arctan2 operands."""
    wk = _views(ws)
    wk.ex[i] = x
    wk.ey[i] = y
    wk.eth[i] = th
    wk.dyt[i] = ty - y
    wk.dxt[i] = tx - x
    wk.dym[i] = y - y0
    wk.dxm[i] = x - x0


@numba.njit(cache=True)
def _rollout_range(i_lo: int, i_hi: int, start: tuple[float, float, float],
                   target: tuple[float, float], roll: Rollouts, p: FloatArray, grid: MapLookup,
                   shape: FootprintShape, tracks: Tracks, scratch: Scratch, eps_c: float,
                   ws: FloatArray) -> None:
    """Rollouts of samples ``i_lo .. i_hi - 1`` and their clearance (:func:`_window_phase`).

    From the pose ``start`` towards ``target`` (the end points' bearings). Ranges are
    independent: a range writes only its own columns of ``ws`` and uses only its own
    ``scratch``, so ranges may run on different threads (within a range a sample uses bounds
    of the samples before it). Each sample's rows ``rls``, ``rld`` get the floors of its
    braking continuation (:func:`_continuation_floor`; ``eps_c`` bounds the continuation's
    rounding, see :func:`_continuation_error`).
    """
    # The bundles' members by the names the rules below use (the same values: no arithmetic).
    x0, y0, th0 = start
    tx, ty = target
    dt, steps, nw, rot = roll.dt, roll.steps, roll.nw, roll.rot
    field, flat, ox, oy, res = grid.field, grid.flat, grid.ox, grid.oy, grid.res
    clamp_r, inv_lip_r = grid.clamp, grid.inv_lip
    kind, inradius = shape.kind, shape.inradius
    outline, interior, vertices = shape.outline, shape.interior, shape.vertices
    obs_xy, obs_size, obs_square = tracks.xy, tracks.size, tracks.square
    gap, spr_r, track_step, slack_d = tracks.gap, tracks.spread, tracks.step, tracks.slack
    idx, budget_d, used_d = scratch.idx, scratch.budget, scratch.used
    px, py = scratch.px, scratch.py
    wk = _views(ws)
    fh, fw = field.shape
    radius = p[_P_RADIUS]
    rdm = radius + p[_P_DYN]
    cap = p[_P_CAP]
    field_round = p[_P_FIELD_ROUND]
    a_v = p[_P_AV]
    a_w = p[_P_AW]
    k = obs_xy.shape[0]
    tk = obs_xy.shape[1]
    # Bounds carried from sample to sample along a row of the window (same v, neighbouring w;
    # see below): per step, a lower bound on the clamped field at that step of the
    # sample ``lbw`` (its w), and the step where the last sample had its minimum.
    lip_r = (1.0 / inv_lip_r) * (1.0 + 1e-9)  # at least the certificate's slope
    rnd_r = field_round + 16.0 * _U * (clamp_r + 1.0)  # rounding of a clamped lookup
    lbv = np.empty(max(steps, 1))
    lbw = np.empty(max(steps, 1))
    bnd = np.empty(max(steps, 1))  # this sample's bounds from them, per step
    # hv * j (j + 1) of the row of speed coef_v, per step (the bound's growth along a rollout;
    # the products the check below took per step, the same bits)
    coef = np.empty(max(steps, 1))
    coef_v = np.nan
    chain_v = np.nan
    prev_arg = -1
    box_edge = -np.inf
    edge0 = edge_distance(field, ox, oy, res, x0, y0)
    v_top = 0.0  # the fastest sample's speed
    for i in range(i_lo, i_hi):
        v_top = max(v_top, abs(wk.v[i]))
    # the start: the clamped field and the nearest surface there (the continuations' floors)
    low0 = bilinear_flat_low_at(flat, fh, fw, ox, oy, res, x0, y0, clamp_r)[1] - rnd_r
    e0 = np.inf
    for q in range(k):
        e0 = min(e0, surface_distance(x0, y0, obs_xy[q, 0, 0], obs_xy[q, 0, 1], obs_size[q],
                                      obs_square[q]))
    blk_lo = blk_hi = i_lo
    for i in range(i_lo, i_hi):
        if i == blk_hi:
            blk_lo = i
            blk_hi, box_edge = _lane_block(i, i_hi, nw, wk.v[i], x0, y0, dt, steps, rot, px, py,
                                           edge0, v_top, ox, oy, res, fw, fh)
        lane = i - blk_lo
        v = wk.v[i]
        w = wk.w[i]
        reach = abs(v) * dt * steps * (1.0 + 1e-9)
        m = _tracks_in_reach(k, gap, spr_r, reach, cap, idx)
        x = x0
        y = y0
        ms = np.inf
        md = np.inf
        lowest = np.inf
        arg = -1
        # Lookups that cannot lower the clipped minimum are skipped (as in
        # _continuation_bounds): the map by its certificate, each track by distance.
        step = abs(v) * dt * (1.0 + 1e-9)
        since = 0.0
        budget = -1.0
        cut_b = -np.inf
        misses = 0  # lookups in a row after which not even the next step could be skipped
        # can the rollout come near the grid's edge (where the field jumps)?
        near_edge = not (box_edge > 1e-6 * (1.0 + abs(x0) + abs(y0)))
        # Per track in reach: the step at which it is next due for a lookup (budget_d) and
        # one over the most a step changes its distance (used_d), see below.
        _track_budgets(m, step, track_step, idx, budget_d, used_d)
        next_due = 0
        # The static clearance through bounds carried from earlier samples of the row?
        chained = kind == 0 and steps > 0 and not near_edge and v == chain_v
        whole = False  # the end point's lookup alone decides the static clearance
        if kind == 0 and steps > 0:
            # The end point first: a rollout that closes in on an obstacle has its smallest
            # clearance there, and with it as the running minimum most of the steps before it
            # are certainly above it and are not looked up. The minimum over the looked-up
            # steps is the same whatever their order (below the cap, where it matters).
            x = px[(steps - 1) * _LANES + lane]
            y = py[(steps - 1) * _LANES + lane]
            d, low = bilinear_flat_low_at(flat, fh, fw, ox, oy, res, x, y, clamp_r)
            ms = d - radius
            arg = steps - 1
            lowest = low - rnd_r
            if not near_edge:
                cut = _cut(ms, cap, radius)
                if (low - rnd_r - cut) * inv_lip_r >= reach:
                    # Every step is within the path length of the end point, and the field is
                    # far enough there that none can lower the clipped minimum: nothing else is
                    # looked up (each step's bound is the cut).
                    for j in range(steps - 1):
                        lbv[j] = cut
                        lbw[j] = w
                    lowest = min(lowest, cut)
                    chained = whole = True
                elif not chained:
                    for j in range(steps):
                        lbv[j] = -np.inf
                lbv[steps - 1] = low - rnd_r
                lbw[steps - 1] = w
            if chained and not whole:
                # The static clearance from the bounds of earlier samples of the row. Two
                # rollouts of the same v from the same pose, with turns w and w', differ after
                # j + 1 steps by at most |v| dt^2 |w - w'| j (j + 1) / 2 (the headings of step
                # k differ by k |w - w'| dt, each step moves |v| dt); the recurrence's rounding
                # is far below pos_slack. lbv[j] bounds the clamped field from below at step j
                # of the rollout whose turn is lbw[j], so at this rollout's step j it is at least
                # lbv[j] less the certificate's slope times that distance: a step whose bound
                # is at least the running clipped minimum cannot lower it and is not looked up.
                # Looked-up steps renew their bound (the clamped value less its rounding). The
                # step of the previous sample's minimum first (likely this one's too). Written
                # out here, not as a function: numba counts the references of the arrays a
                # function is handed, inlined or not, two atomic operations each per call,
                # and that cost as much as the loop.
                if v != coef_v:
                    hv = 0.5 * abs(v) * dt * dt * (1.0 + 1e-9) * lip_r
                    for j in range(steps):
                        coef[j] = hv * float(j * (j + 1))
                    coef_v = v
                pos_slack = lip_r * 1e-9 * (1.0 + abs(x0) + abs(y0) + reach)
                # Every step's bound first, in a loop of its own: without the lookups in it
                # LLVM vectorises it, and the scan below is a load and a compare a step. (The
                # same values: a lookup renews only its own step's bound, and the first
                # step's, looked up before the others, is not read.)
                for j in range(steps - 1):
                    bnd[j] = lbv[j] - (coef[j] * abs(w - lbw[j]) + pos_slack)
                cut = _cut(ms, cap, radius)
                first = prev_arg if prev_arg >= 0 and prev_arg != arg else -1
                for q in range(-1, steps - 1):
                    if q < 0:  # the previous sample's step first, looked up in any case
                        if first < 0:
                            continue
                        j = first
                    else:
                        j = q
                        if j == first or bnd[j] >= cut:
                            continue
                    d, low = bilinear_flat_low_at(flat, fh, fw, ox, oy, res,
                                                  px[j * _LANES + lane],
                                                  py[j * _LANES + lane], clamp_r)
                    lbv[j], lowest, ms_j, arg = _looked_up(d, low, j, radius, rnd_r, lowest,
                                                           ms, arg)
                    lbw[j] = w
                    if ms_j < ms:
                        ms = ms_j
                        cut = _cut(ms, cap, radius)
                prev_arg = arg
            if m > 0:
                md = _nearest_track(x, y, steps - 1 if tk > 1 else 0, m, idx, obs_xy,
                                    obs_size, obs_square) - rdm
        for j in range(steps if not (chained and m == 0) else 0):
            x = px[j * _LANES + lane]
            y = py[j * _LANES + lane]
            jj = j if tk > 1 else 0
            if kind == 0:
                if chained:
                    pass  # the static clearance is done (_chained_static)
                elif misses >= 4:  # near obstacles all along: no step to skip, plain lookups
                    d, low = bilinear_flat_low_at(flat, fh, fw, ox, oy, res, x, y, clamp_r)
                    bound, lowest, ms, arg = _looked_up(d, low, j, radius, rnd_r, lowest, ms,
                                                        arg)
                    lbv[j] = max(lbv[j], bound)
                    lbw[j] = w
                else:
                    since += step
                    if since > budget:
                        d, low = bilinear_flat_low_at(flat, fh, fw, ox, oy, res, x, y,
                                                       clamp_r)
                        bound, lowest, ms, arg = _looked_up(d, low, j, radius, rnd_r, lowest,
                                                            ms, arg)
                        lbv[j] = max(lbv[j], bound)
                        since = 0.0
                        cut = _cut(ms, cap, radius)
                        cut_b = cut
                        budget = (low - rnd_r - cut) * inv_lip_r
                        if near_edge:
                            budget = min(budget, edge_distance(field, ox, oy, res, x, y)
                                         - 1e-9 * (1.0 + abs(x) + abs(y)))
                        misses = misses + 1 if budget < step else 0
                    else:
                        # skipped: the clamped field here is at least the cut its budget kept
                        lbv[j] = max(lbv[j], cut_b)
                    lbw[j] = w
                if m > 0 and j >= next_due:
                    # A track is looked up only where its distance (1 per metre of path, plus
                    # its own motion per step) could fall below the running clipped minimum:
                    # after a lookup it is next due after the steps its budget covers. Steps
                    # where no track is due are passed at once, not track by track (most
                    # track-steps of a wide window were such steps).
                    dd = np.inf  # nearest_surface over the tracks due
                    cut = _cut(md, cap, rdm)
                    next_due = steps
                    for r in range(m):
                        if budget_d[r] <= j:
                            q = idx[r]
                            e = surface_distance(x, y, obs_xy[q, jj, 0], obs_xy[q, jj, 1],
                                                 obs_size[q], obs_square[q])
                            budget_d[r] = j + 1 + _steps_within(e - cut - slack_d, used_d[r],
                                                                steps)
                            if e < dd:
                                dd = e
                        next_due = min(next_due, int(budget_d[r]))
                    dd -= rdm
                    if dd < md:
                        md = dd
            else:
                ms, md = _polygon_step(x, y, unicycle_heading(th0, w, dt, j), jj, ms, md, m,
                                       idx, field, ox, oy, res, kind, radius, inradius, rdm,
                                       outline, interior, vertices, inv_lip_r, clamp_r,
                                       obs_xy, obs_size, obs_square)
        if kind == 0 and steps > 0 and (whole or not chained):
            # this sample's bounds start a chain for the next one of its row (none beside the
            # grid's edge, where the field jumps)
            chain_v = np.nan if near_edge else v
            prev_arg = arg
        wk.mc[i] = min(ms, md)
        if kind == 0 and steps > 0:
            # Every step of the rollout has its clamped field at least the cut its lookups
            # kept, or was looked up; and every track in reach at least its cut, or was
            # measured (tracks out of reach are farther than the cap).
            cut = _cut(ms, cap, radius)
            cut_d = _cut(md, cap, rdm)
            floor_s = min(min(lowest, cut), low0)
            floor_d = np.inf
            if k > 0:
                floor_d = min(cut_d, e0)
                if md < np.inf:  # (none measured: every track out of reach, beyond its cut)
                    floor_d = min(floor_d, md + rdm - 8.0 * _U * (abs(md) + rdm + 1.0))
            wk.rls[i], wk.rld[i] = _continuation_floor(
                v, w, dt, steps, a_v, a_w, radius, rdm, field_round, box_edge, x0, y0, floor_s,
                floor_d, tk == 1 or k == 0, lip_r, clamp_r, eps_c, slack_d)
        else:
            wk.rls[i] = -np.inf
            wk.rld[i] = -np.inf
        _end_point(i, x, y, unicycle_heading(th0, w, dt, steps - 1), x0, y0, tx, ty, ws)


@numba.njit(cache=True)
def _continuation_range(i_lo: int, i_hi: int, x0: float, y0: float, th0: float, dt: float,
                        n: int, p: FloatArray, field: FloatArray, ox: float, oy: float,
                        res: float, obs_xy: FloatArray, obs_size: FloatArray,
                        obs_square: NDArray[np.bool_], gap: FloatArray, spr_c: FloatArray,
                        track_step: FloatArray, eps: float, eps_d: float, lip: float,
                        clamp: float, thr_s: float, thr_d: float, ws: FloatArray,
                        need: NDArray[np.bool_], idx: NDArray[np.int64], budget_d: FloatArray,
                        used_d: FloatArray) -> None:
    """Bounded braking continuations of candidates ``i_lo .. i_hi - 1`` (:func:`_window_phase`).

    Each candidate's bounds decide its tests or set ``need`` (its exact continuation must be
    run). Candidates are independent, as in :func:`_rollout_range`.
    """
    wk = _views(ws)
    a_v = p[_P_AV]
    a_w = p[_P_AW]
    radius = p[_P_RADIUS]
    dyn = p[_P_DYN]
    rdm = radius + dyn
    margin = p[_P_MARGIN]
    field_round = p[_P_FIELD_ROUND]
    hi_cut = max(margin, thr_s)
    hi_cut_d = max(margin, thr_d)
    # Candidates whose rollout's floors (_continuation_floor) already keep every step of the
    # continuation at least at the cuts: clear, outside the margin, for certain; no bounds.
    for i in range(i_lo, i_hi):
        wk.cert[i] = 1.0 if wk.rls[i] >= hi_cut and wk.rld[i] >= hi_cut_d else 0.0
    # every other candidate's bounds first, into the views los ... hid (one call for the block,
    # see _bounds_block), then the tests
    _bounds_block(i_lo, i_hi, x0, y0, math.cos(th0), math.sin(th0), wk.vw, dt, n,
                  a_v, a_w, field, ox, oy, res, obs_xy, obs_size, obs_square, gap, spr_c,
                  margin, idx, -1, track_step, eps, eps_d, lip, clamp, radius + hi_cut,
                  rdm + hi_cut_d, field_round, budget_d, used_d, wk.bounds,
                  wk.cert)
    for i in range(i_lo, i_hi):
        need[i] = False
        if wk.cert[i] != 0.0:
            wk.los[i] = wk.cms[i] = wk.rls[i]
            wk.lod[i] = wk.cmd[i] = wk.rld[i]
            wk.his[i] = np.inf
            wk.hid[i] = np.inf
            wk.band[i] = 0.0
            continue
        lo_s = wk.los[i] - radius
        hi_s = wk.his[i] - radius
        lo_d = wk.lod[i] - (radius + dyn)
        hi_d = wk.hid[i] - (radius + dyn)
        wk.los[i] = lo_s
        wk.his[i] = hi_s
        wk.lod[i] = lo_d
        wk.hid[i] = hi_d
        wk.band[i] = 0.0
        if hi_s < thr_s:  # touches the map for certain: no test can pass
            wk.cms[i] = hi_s
            wk.cmd[i] = hi_d
        elif lo_s >= hi_cut and (lo_d >= hi_cut_d or hi_d < thr_d):
            wk.cms[i] = lo_s
            wk.cmd[i] = lo_d if lo_d >= hi_cut_d else hi_d
        elif margin > 0 and lo_s >= thr_s and lo_d >= thr_d and min(hi_s, hi_d) < margin:
            # Clear, and inside the margin, for certain: every test is decided; only the
            # margin factor needs the exact clearance, and only if this sample can win
            # (_score_phase asks, _exact_band answers).
            wk.cms[i] = lo_s
            wk.cmd[i] = lo_d
            wk.band[i] = 1.0
        else:
            need[i] = True


@numba.njit(cache=True)
def _track_reach(obs_xy: FloatArray, obs_size: FloatArray, obs_square: NDArray[np.bool_],
                 x0: float, y0: float, rdm: float, steps: int, n: int
                 ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """``(gap, spr_r, spr_c, track_step)`` per track, for skipping tracks out of reach.

    How close its surface (less the radius and dynamic margin ``rdm``) comes to the robot's
    start, how far it moves over the rollout / continuation steps, and in one step (0 held).
    A sample's rollout (continuation) stays within its path length of the start, so a track
    farther than that plus the clearance cap (the safety margin) cannot change its clipped
    clearance (its continuation's tests).
    """
    k = obs_xy.shape[0]
    tk = obs_xy.shape[1]
    gap = np.empty(k)
    spr_r = np.zeros(k)
    spr_c = np.zeros(k)
    for q in range(k):
        cx = obs_xy[q, 0, 0]
        cy = obs_xy[q, 0, 1]
        if tk > 1:
            for j in range(min(tk, n)):
                dm = math.sqrt((obs_xy[q, j, 0] - cx) ** 2 + (obs_xy[q, j, 1] - cy) ** 2)
                if j < steps:
                    spr_r[q] = max(spr_r[q], dm)
                spr_c[q] = max(spr_c[q], dm)
        extent = obs_size[q] * (1.4142135623730951 * (1.0 + 1e-12) if obs_square[q] else 1.0)
        gap[q] = math.sqrt((cx - x0) ** 2 + (cy - y0) ** 2) - extent - rdm - 1e-6
    track_step = np.zeros(k)
    for q in range(k):
        for j in range(min(tk, n + 1) - 1):
            track_step[q] = max(track_step[q], math.sqrt(
                (obs_xy[q, j + 1, 0] - obs_xy[q, j, 0]) ** 2
                + (obs_xy[q, j + 1, 1] - obs_xy[q, j, 1]) ** 2) * (1.0 + 1e-9))
    return gap, spr_r, spr_c, track_step


@numba.njit(cache=True)
def _clearance_now(x0: float, y0: float, th0: float, field: FloatArray, ox: float, oy: float,
                   res: float, now_xy: FloatArray, now_size: FloatArray,
                   now_square: NDArray[np.bool_], radius: float, dyn: float, kind: int,
                   inradius: float, outline: FloatArray, interior: FloatArray,
                   vertices: FloatArray, lip: float, clamp: float) -> tuple[float, float]:
    """``(static, dynamic)`` clearance of the footprint now (window.current_clearance's)."""
    if kind == 0:
        now_s = bilinear_at(field, ox, oy, res, x0, y0) - radius
        now_d = np.inf
        if now_xy.shape[0] > 0:
            now_d = nearest_shape_distance(x0, y0, now_xy, now_size, now_square) - radius - dyn
        return now_s, now_d
    held = np.empty((now_xy.shape[0], 1, 2))
    for q in range(now_xy.shape[0]):
        held[q, 0, 0] = now_xy[q, 0]
        held[q, 0, 1] = now_xy[q, 1]
    r_s, r_d, _ = _clearance_kernel(np.full((1, 1), x0), np.full((1, 1), y0),
                                    np.full((1, 1), th0), field, ox, oy, res, held, now_size,
                                    now_square, radius, dyn, kind, inradius, outline, interior,
                                    vertices, lip, clamp)
    return r_s[0], r_d[0]


_OMNI = False
"""Compile-time switch of :func:`_window_phase_py` and :func:`_evasion_py`: True in their
``"omni"`` specialisations (commands ``(v, w, vy)``: the window's third axis, the omni brake,
rollouts and continuations by :class:`fuzzydwa.robot.Omni`'s kernels, the speed over the
ground in the tiers), as ``fuzzydwa.robot._OMNI`` is the continuations'."""


def _evasion_py(x0: float, y0: float, th0: float, vc: float, wc: float, uc: float,
                p: FloatArray, steps: int, nc: int, field: FloatArray, ox: float, oy: float,
                res: float, obs_xy: FloatArray, obs_size: FloatArray,
                obs_square: NDArray[np.bool_], kind: int, inradius: float,
                outline: FloatArray, interior: FloatArray, vertices: FloatArray, lip: float,
                clamp: float, thr_s: float, thr_d: float, ws: FloatArray) -> None:
    """The evasive continuations where braking keeps clear of the map but not of a mover.

    :func:`~fuzzydwa.planning.core.window.evasion_candidates` and
    :func:`~fuzzydwa.planning.core.window.merge_evasion`, as the reference's evaluate_window
    (with ``_OMNI``: the commands ``(v, w, vy)`` from the velocity ``(vc, wc, uc)``).
    """
    wk = _views(ws)
    need = np.empty(nc, dtype=np.int64)
    n_need = evasion_candidates(wk.cms[:nc], wk.cmd[:nc], nc, thr_s, thr_d, need)
    if n_need == 0:
        return
    dt = p[_P_DT]
    hold = steps
    n_e = hold + int(math.ceil(p[_P_LONGEST] / dt - 1e-9)) + 1
    width = 3 if _OMNI else 2
    sub = np.empty((n_need, width))
    acc = np.empty((n_need, width))
    for r in range(n_need):
        sub[r, 0] = wk.v[need[r]]
        sub[r, 1] = wk.w[need[r]]
        acc[r, 0] = sub[r, 0] - vc
        acc[r, 1] = sub[r, 1] - wc
        if _OMNI:
            sub[r, 2] = wk.vy[need[r]]
            acc[r, 2] = sub[r, 2] - uc
    if _OMNI and kind == 0:
        # a disc: lookups skipped where no test can tell (_omni_disc_continuations)
        e_ms = np.empty(n_need)
        e_md = np.empty(n_need)
        track_step = _track_reach(obs_xy, obs_size, obs_square, x0, y0,
                                  p[_P_RADIUS] + p[_P_DYN], steps, n_e)[3]
        _omni_disc_continuations(x0, y0, th0, sub, acc, hold, p, n_e, field, ox, oy, res,
                                 obs_xy, obs_size, obs_square, track_step, lip, clamp, thr_s,
                                 thr_d, e_ms, e_md)
    elif _OMNI:
        e_ms, e_md, _ = _omni_continuation_kernel(
            x0, y0, th0, sub, acc, hold, p[_P_VMIN], p[_P_VMAX], p[_P_WMAX], dt, n_e,
            p[_P_AV], p[_P_AW], field, ox, oy, res, _prefix(obs_xy, n_e), obs_size,
            obs_square, p[_P_RADIUS], p[_P_DYN], thr_s, thr_d, kind, inradius, outline,
            interior, vertices, lip, clamp, p[_P_VYMAX], p[_P_AVY])
    else:
        e_ms, e_md, _ = _continuation_kernel(
            x0, y0, th0, sub, acc, hold, p[_P_VMIN], p[_P_VMAX], p[_P_WMAX], dt, n_e, p[_P_AV],
            p[_P_AW], field, ox, oy, res, _prefix(obs_xy, n_e), obs_size, obs_square,
            p[_P_RADIUS], p[_P_DYN], thr_s, thr_d, kind, inradius, outline, interior, vertices,
            lip, clamp)
    merge_evasion(wk.cms, wk.cmd, need, n_need, e_ms, e_md, thr_s, thr_d)


_evasion = numba.njit(cache=True)(_evasion_py)
# (its "omni" specialisation, _omni_evasion, at the end of the module: a specialisation copies
# the module's globals when it is made, so after every function it calls)


@numba.njit(cache=True)
def _classify(b: int, p: FloatArray, thr_s: float, thr_d: float, speed: FloatArray,
              ws: FloatArray, ok: NDArray[np.bool_], out: NDArray[np.int64]) -> None:
    """The tiers (window.tiers_kernel) and the margin factor (window.margin_factor).

    ``speed``: each candidate's speed over the ground (``v``, or ``hypot(v, vy)``: the
    reference's ``window._speeds``).
    """
    wk = _views(ws)
    nc = b + 1
    margin = p[_P_MARGIN]
    contact = np.empty(nc, dtype=np.bool_)
    n_adm, n_contact, n_margin, tier = tiers_kernel(
        wk.cms[:nc], wk.cmd[:nc], speed, nc, thr_s, thr_d, margin, p[_P_MSPEED], ok,
        contact)
    out[_R_BRAKE_OK] = 1 if contact[b] else 0
    out[_R_NADM] = n_adm
    out[_R_NCONTACT] = n_contact
    out[_R_NMARGIN] = n_margin
    out[_R_NONE] = 1 if tier == 0 else 0
    if tier == 0:
        return
    for i in range(b):
        wk.factor[i] = margin_factor(min(wk.cms[i], wk.cmd[i]), margin)
        wk.fhi[i] = wk.factor[i]
        if wk.band[i] != 0.0:  # the factor lies between these (the bounds' clearances)
            wk.fhi[i] = margin_factor(min(wk.his[i], wk.hid[i]), margin)


@numba.njit(cache=True)
def _candidates(axis_v: FloatArray, axis_w: FloatArray, axis_u: FloatArray, nv: int, nw: int,
                nu: int, brake_v: float, brake_w: float, brake_u: float, ws: FloatArray
                ) -> tuple[float, float, float]:
    """The candidates' commands, and their largest ``|v|``, ``|w|`` and ``|vy|``.

    The window's samples row by row of ``v``, then of ``w``, then ``vy`` (``sample_window``'s
    order; one ``vy``, 0, but for the ``"omni"`` motion), then the brake.
    """
    wk = _views(ws)
    b = nv * nw * nu
    for i in range(nv):
        for j in range(nw):
            for q in range(nu):
                c = (i * nw + j) * nu + q
                wk.v[c] = axis_v[i]
                wk.w[c] = axis_w[j]
                wk.vy[c] = axis_u[q]
    wk.v[b] = brake_v
    wk.w[b] = brake_w
    wk.vy[b] = brake_u
    v_abs = 0.0
    w_abs = 0.0
    u_abs = 0.0
    for i in range(b + 1):
        v_abs = max(v_abs, abs(wk.v[i]))
        w_abs = max(w_abs, abs(wk.w[i]))
        u_abs = max(u_abs, abs(wk.vy[i]))
    return v_abs, w_abs, u_abs


@numba.njit(cache=True)
def _no_rollout(i: int, ws: FloatArray) -> None:
    """Candidate ``i`` has no rollout (the brake): no floors for its continuation."""
    wk = _views(ws)
    wk.rls[i] = -np.inf
    wk.rld[i] = -np.inf


@numba.njit(cache=True)
def _commands(nc: int, ws: FloatArray, width: int = 2) -> FloatArray:
    """The first ``nc`` candidates' commands ``(nc, width)`` (``(v, w)``, or ``(v, w, vy)``)."""
    wk = _views(ws)
    cmds = np.empty((nc, width))
    for i in range(nc):
        cmds[i, 0] = wk.v[i]
        cmds[i, 1] = wk.w[i]
        if width > 2:
            cmds[i, 2] = wk.vy[i]
    return cmds


@numba.njit(cache=True)
def _planar_speeds(nc: int, ws: FloatArray) -> FloatArray:
    """The first ``nc`` candidates' speeds over the ground, ``hypot(v, vy)``.

    ``window._speeds``' values (libm's hypot, which NumPy's calls too).
    """
    wk = _views(ws)
    out = np.empty(nc)
    for i in range(nc):
        out[i] = math.hypot(wk.v[i], wk.vy[i])
    return out


@numba.njit(cache=True)
def _omni_rollouts(b: int, x0: float, y0: float, th0: float, tx: float, ty: float,
                   p: FloatArray, steps: int, field: FloatArray, ox: float, oy: float,
                   res: float, obs_xy: FloatArray, obs_size: FloatArray,
                   obs_square: NDArray[np.bool_], kind: int, inradius: float,
                   outline: FloatArray, interior: FloatArray, vertices: FloatArray, lip: float,
                   clamp: float, ws: FloatArray) -> None:
    """Rollouts of the ``"omni"`` motion's ``b`` samples and their clearance (phase 1).

    The reference's own kernels (:meth:`fuzzydwa.robot.Omni.rollout`'s and
    ``window.clearance_along``'s) on the commands ``(v, w, vy)``, so their values bit for
    bit; none of the unicycle's bounds (the rollouts give their continuations no floors).
    """
    wk = _views(ws)
    rolls = _omni_rollout_kernel(x0, y0, th0, _commands(b, ws, 3), p[_P_DT], steps)
    radius = p[_P_RADIUS]
    dyn = p[_P_DYN]
    if kind == 0:
        ms, md, _ = _clearance_disc_kernel(rolls[:, :, 0], rolls[:, :, 1], field, ox, oy, res,
                                           obs_xy, obs_size, obs_square, radius, dyn)
    else:
        ms, md, _ = _clearance_kernel(rolls[:, :, 0], rolls[:, :, 1], rolls[:, :, 2], field,
                                      ox, oy, res, obs_xy, obs_size, obs_square, radius, dyn,
                                      kind, inradius, outline, interior, vertices, lip, clamp)
    last = steps - 1
    for i in range(b):
        wk.mc[i] = min(ms[i], md[i])
        wk.rls[i] = -np.inf
        wk.rld[i] = -np.inf
        _end_point(i, rolls[i, last, 0], rolls[i, last, 1], rolls[i, last, 2], x0, y0, tx, ty,
                   ws)


@numba.njit(cache=True)
def _omni_disc_continuations(x0: float, y0: float, th0: float, cmds: FloatArray,
                             accel: FloatArray, hold: int, p: FloatArray, n: int,
                             field: FloatArray, ox: float, oy: float, res: float,
                             obs_xy: FloatArray, obs_size: FloatArray,
                             obs_square: NDArray[np.bool_], track_step: FloatArray, lip: float,
                             clamp: float, thr_s: float, thr_d: float, ms_out: FloatArray,
                             md_out: FloatArray) -> None:
    """Continuations of the ``"omni"`` motion's commands ``cmds`` ``(m, 3)``, a disc.

    Their clearances (into ``ms_out``, ``md_out``) where a test of the cycle can tell, lookups
    skipped elsewhere: :func:`fuzzydwa.robot._omni_continuation_kernel`'s steps (``hold`` steps
    from the command, changed by ``accel`` per step within the limits, then the brake; the
    same :func:`~fuzzydwa.robot.omni_step` positions, bit for bit), its lookups skipped where
    they cannot lower a clearance below what the tiers, the evasion's merge and the margin
    factor compare it with (``max(margin, threshold)``, the cut of
    :func:`_continuation_range`): the map by its certificate ``lip`` of the field clamped at
    ``clamp`` (the path since the last lookup against its budget), each track by distance (the
    longest step plus the track's own ``track_step`` per step). A continuation whose later
    braking steps all lie within every budget stops there. So each clearance is the exact
    kernel's float where it is below the cut and at least the cut where that is, which every
    test of the cycle tells alike.
    """
    dt = p[_P_DT]
    a_v = p[_P_AV]
    a_w = p[_P_AW]
    a_vy = p[_P_AVY]
    v_lo = p[_P_VMIN]
    v_hi = p[_P_VMAX]
    w_hi = p[_P_WMAX]
    vy_hi = p[_P_VYMAX]
    radius = p[_P_RADIUS]
    rdm = radius + p[_P_DYN]
    margin = p[_P_MARGIN]
    hi_s = max(margin, thr_s)
    hi_d = max(margin, thr_d)
    fh, fw = field.shape
    flat = field.ravel()
    inv_lip = (1.0 / lip) * (1.0 - 1e-12)
    rnd = p[_P_FIELD_ROUND] + 16.0 * _U * (clamp + 1.0)  # rounding of a clamped lookup
    k = obs_xy.shape[0]
    tk = obs_xy.shape[1]
    m = cmds.shape[0]
    # the fastest step held (within the speed limits while the command changes)
    top = math.hypot(max(abs(v_lo), abs(v_hi)), vy_hi)
    reach = 0.0  # the longest path of a continuation
    for i in range(m):
        fastest = math.hypot(cmds[i, 0], cmds[i, 2])
        reach = max(reach, (fastest if hold <= 1 else max(fastest, top)) * dt * n)
    slack_d = 16.0 * _U * (abs(x0) + abs(y0) + reach + _largest(obs_xy)
                           + _largest_size(obs_size) + 1.0)
    due = np.empty(max(k, 1))
    for i in range(m):
        vb = cmds[i, 0]
        wb = cmds[i, 1]
        ub = cmds[i, 2]
        t_stop = omni_stop_time(vb, wb, ub, a_v, a_w, a_vy) if hold > 0 else 0.0
        fastest = math.hypot(vb, ub)
        step_max = (fastest if hold <= 1 else max(fastest, top)) * dt * (1.0 + 1e-9)
        x = x0
        y = y0
        th = th0
        ms = np.inf
        md = np.inf
        since = 0.0
        budget = -1.0
        for q in range(k):
            due[q] = 0.0
        for j in range(n):
            if j < hold:
                if j > 0:
                    vb = min(max(vb + accel[i, 0], v_lo), v_hi)
                    wb = min(max(wb + accel[i, 1], -w_hi), w_hi)
                    ub = min(max(ub + accel[i, 2], -vy_hi), vy_hi)
                    t_stop = omni_stop_time(vb, wb, ub, a_v, a_w, a_vy)
                s = 1.0
            else:
                s = braking_factor((j - hold + 1) * dt, t_stop)
            # a step at factor s is at most hypot(vb, ub) s dt long
            hyp = math.hypot(vb, ub) * (1.0 + 1e-9)
            if s > 0.0:
                x, y, th = omni_step(x, y, th, vb * s, wb * s, ub * s, dt)
                since += hyp * s * dt
                if since > budget:
                    d, low = bilinear_flat_low_at(flat, fh, fw, ox, oy, res, x, y, clamp)
                    d -= radius
                    if d < ms:
                        ms = d
                    since = 0.0
                    cut = _cut(ms, hi_s, radius)
                    budget = min((low - rnd - cut) * inv_lip,
                                 edge_distance(field, ox, oy, res, x, y)) \
                        - 1e-9 * (1.0 + abs(x) + abs(y))
            elif k == 0 or tk == 1:
                break  # stopped: nothing changes any more
            tracks_done = True
            if k > 0:
                jj = j if tk > 1 else 0
                cut_d = _cut(md, hi_d, rdm)
                dd = np.inf
                for q in range(k):
                    if due[q] <= j:
                        e = surface_distance(x, y, obs_xy[q, jj, 0], obs_xy[q, jj, 1],
                                             obs_size[q], obs_square[q])
                        span = step_max + track_step[q]
                        due[q] = j + 1 + (_steps_within(e - cut_d - slack_d, 1.0 / span, n)
                                          if span > 0.0 else n)
                        if e < dd:
                            dd = e
                    if due[q] < n:
                        tracks_done = False
                dd -= rdm
                if dd < md:
                    md = dd
            if tracks_done and j >= hold - 1:
                # braking from here on: the path after step j is at most hyp dt times the
                # factors still to come, at most their integral (they fall linearly)
                rest = 0.0
                if s > 0.0 and t_stop > 0.0:
                    f = max(1.0 - (j - hold + 1) * dt / t_stop, 0.0) + 1e-12
                    rest = hyp * (0.5 * t_stop) * (1.0 + 1e-6) * f * f \
                        + 1e-12 * (1.0 + hyp * dt * n)
                if s == 0.0 or (since + rest) * (1.0 + 1e-6) <= budget:
                    break  # every later step within every budget
        ms_out[i] = ms
        md_out[i] = md


@numba.njit(cache=True)
def _omni_braking_disc(nc: int, x0: float, y0: float, th0: float, p: FloatArray, n: int,
                       field: FloatArray, ox: float, oy: float, res: float,
                       obs_xy: FloatArray, obs_size: FloatArray,
                       obs_square: NDArray[np.bool_], track_step: FloatArray, lip: float,
                       clamp: float, thr_s: float, thr_d: float, ws: FloatArray) -> None:
    """The braking continuations of the ``"omni"`` motion's ``nc`` candidates, a disc.

    :func:`_omni_disc_continuations` with ``hold = 1``, no acceleration (the braking
    continuation, :func:`fuzzydwa.robot._omni_braking_disc_kernel`'s steps), into ``cms``,
    ``cmd``.
    """
    wk = _views(ws)
    _omni_disc_continuations(x0, y0, th0, _commands(nc, ws, 3), np.zeros((nc, 3)), 1, p, n,
                             field, ox, oy, res, obs_xy, obs_size, obs_square, track_step,
                             lip, clamp, thr_s, thr_d, wk.cms, wk.cmd)
    for i in range(nc):
        wk.band[i] = 0.0


@numba.njit(cache=True)
def _omni_braking(nc: int, x0: float, y0: float, th0: float, p: FloatArray, n: int,
                  field: FloatArray, ox: float, oy: float, res: float, obs_xy: FloatArray,
                  obs_size: FloatArray, obs_square: NDArray[np.bool_], thr_s: float,
                  thr_d: float, kind: int, inradius: float, outline: FloatArray,
                  interior: FloatArray, vertices: FloatArray, lip: float, clamp: float,
                  ws: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The exact braking continuations of the ``"omni"`` motion's ``nc`` candidates.

    :meth:`fuzzydwa.robot.Omni.continuation`'s kernels (the braking disc's for a disc), ``n``
    steps: ``(min_static, min_dynamic)``.
    """
    cmds = _commands(nc, ws, 3)
    none2 = np.empty((0, 2))
    none3 = np.empty((0, 3))
    radius = p[_P_RADIUS]
    if kind == 0:
        ms, md, _ = _omni_braking_disc_kernel(
            x0, y0, th0, cmds, none3, 1, 0.0, 0.0, 0.0, p[_P_DT], n, p[_P_AV], p[_P_AW],
            field, ox, oy, res, obs_xy, obs_size, obs_square, radius, p[_P_DYN], thr_s, thr_d,
            0, radius, none3, none3, none2, np.inf, np.inf, p[_P_VYMAX], p[_P_AVY])
    else:
        ms, md, _ = _omni_continuation_kernel(
            x0, y0, th0, cmds, np.zeros((nc, 3)), 1, p[_P_VMIN], p[_P_VMAX], p[_P_WMAX],
            p[_P_DT], n, p[_P_AV], p[_P_AW], field, ox, oy, res, obs_xy, obs_size, obs_square,
            radius, p[_P_DYN], thr_s, thr_d, kind, inradius, outline, interior, vertices, lip,
            clamp, p[_P_VYMAX], p[_P_AVY])
    return ms, md


@numba.njit(cache=True)
def _exact_continuations(nc: int, e_ms: FloatArray, e_md: FloatArray, ws: FloatArray) -> None:
    """The exact continuation values of the first ``nc`` candidates (no bands)."""
    wk = _views(ws)
    for i in range(nc):
        wk.cms[i] = e_ms[i]
        wk.cmd[i] = e_md[i]
        wk.band[i] = 0.0


def _window_phase_py(x0: float, y0: float, th0: float, vc: float, wc: float, uc: float,
                  p: FloatArray, steps: int, cap_v: int, cap_w: int, field: FloatArray,
                  ox: float, oy: float, res: float, obs_xy: FloatArray, obs_size: FloatArray,
                  obs_square: NDArray[np.bool_], now_xy: FloatArray, now_size: FloatArray,
                  now_square: NDArray[np.bool_], kind: int, inradius: float,
                  outline: FloatArray, interior: FloatArray, vertices: FloatArray,
                  axis_v: FloatArray, axis_w: FloatArray, axis_u: FloatArray, lip: float,
                  clamp: float, lip_r: float, clamp_r: float, tx: float, ty: float,
                  ws: FloatArray, ok: NDArray[np.bool_], out: NDArray[np.int64],
                  threads: int) -> None:
    """Phase 1 of a fused cycle: sample, roll out, check, classify (module docstring).

    Writes the candidates and their per-sample values into ``ws`` (:class:`Workspace`), the
    admissible mask into ``ok`` and the counts into ``out``. ``out[_R_B]`` is the number of
    samples B, or ``-needed`` columns when ``ws`` is too small (nothing else is written then).

    With ``_OMNI`` (the ``"omni"`` motion, :func:`_omni_window_phase`) the window has the
    third axis ``vy`` (from the current ``uc``; ``axis_u`` holds its samples) and the samples
    are rolled out and their braking continuations run by the omni model's own kernels, exact
    (:func:`_omni_rollouts`, :func:`_omni_braking`); the window, the tiers, the evasive
    continuations and the scoring are the same rules.
    """
    v_min = p[_P_VMIN]
    v_max = p[_P_VMAX]
    w_max = p[_P_WMAX]
    a_v = p[_P_AV]
    a_w = p[_P_AW]
    dt = p[_P_DT]
    radius = p[_P_RADIUS]
    dyn = p[_P_DYN]
    # -- the window (robot.reachable_window, window.axis_samples_into) -----------------------
    v_lo, v_hi, w_lo, w_hi = reachable_window(vc, wc, dt, v_min, v_max, w_max, a_v, a_w)
    nv = axis_samples_into(v_lo, v_hi, p[_P_VRES], cap_v, axis_v)
    nw = axis_samples_into(w_lo, w_hi, p[_P_WRES], cap_w, axis_w)
    if _OMNI:  # the third axis (Omni.reachable; sample_window samples it at v's resolution)
        u_lo, u_hi = sideways_window(uc, dt, p[_P_VYMAX], p[_P_AVY])
        nu = axis_samples_into(u_lo, u_hi, p[_P_VRES], int(p[_P_CAPVY]), axis_u)
    else:
        axis_u[0] = 0.0
        nu = 1
    b = nv * nw * nu
    if b + 1 > ws.shape[1]:
        out[_R_B] = -(b + 1)
        return
    out[_R_B] = b
    if _OMNI:
        brake_v, brake_w, brake_u = omni_brake(vc, wc, uc, dt, a_v, a_w, p[_P_AVY])
    else:
        brake_v, brake_w = arc_brake(vc, wc, dt, a_v, a_w)
        brake_u = 0.0
    v_abs, w_abs, u_abs = _candidates(axis_v, axis_w, axis_u, nv, nw, nu, brake_v, brake_w,
                                      brake_u, ws)
    nc = b + 1
    k = obs_xy.shape[0]
    tk = obs_xy.shape[1]
    # -- tracks that can reach a rollout / a continuation within what matters ------------------
    # the longest stop: the largest of the samples' max(|v| / a_v, |w| / a_w), two divisions
    # in all (a correctly rounded quotient by a positive number is monotone in the dividend:
    # the same float as the largest of the quotients); with _OMNI |vy| / a_vy too
    if _OMNI:
        t_max = omni_stop_time(v_abs, w_abs, u_abs, a_v, a_w, p[_P_AVY])
    else:
        t_max = stop_time(v_abs, w_abs, a_v, a_w)
    n = max(steps, int(math.ceil(t_max / dt - 1e-9)) + 1)
    if k > 0 and tk > 1:
        n += int(p[_P_REST])  # continuation_check's rest horizon (predicted tracks only)
    gap, spr_r, spr_c, track_step = _track_reach(obs_xy, obs_size, obs_square, x0, y0,
                                                 radius + dyn, steps, n)
    # rounding of a surface distance anywhere a rollout or continuation reaches
    slack_d = 16.0 * _U * (abs(x0) + abs(y0) + v_abs * dt * n + _largest(obs_xy)
                           + _largest_size(obs_size) + 1.0)
    # rounding of the continuations' positions (bounds and floors)
    eps = _continuation_error(x0, y0, th0, v_abs, w_max, dt, n)
    # -- rollouts and their clearance (unicycle_rollout + the clearance kernels, fused) -------
    if _OMNI:
        _omni_rollouts(b, x0, y0, th0, tx, ty, p, steps, field, ox, oy, res, obs_xy, obs_size,
                       obs_square, kind, inradius, outline, interior, vertices, lip_r,
                       clamp_r, ws)
    else:
        inv_lip_r = (1.0 / lip_r) * (1.0 - 1e-12)
        flat = field.ravel()  # a view of a C-ordered field (a copy of any other)
        c0 = math.cos(th0)
        s0 = math.sin(th0)
        # The rollouts' positions, a block of up to _LANES samples of one row at a time, step by
        # step (the samples' recurrences are independent: the CPU overlaps them), their headings'
        # cosines and sines from one table for every row (_heading_table: one sincos per w, not
        # per sample, and no rotation per sample-step); then each sample's lookups over its
        # stored positions. With threads, blocks of samples are dealt round the
        # threads, each with its own scratch.
        nt = max(1, min(threads, b))
        kp = _padded(k)  # each thread's scratch rows in cache lines of their own
        idx_t = np.empty((nt, kp), dtype=np.int64)
        bud_t = np.empty((nt, kp))
        use_t = np.empty((nt, kp))
        rot = np.empty((2, max(steps, 1), max(nw, 1)))  # read by every thread
        _heading_table(axis_w, nw, c0, s0, dt, steps, rot)
        px_t = np.empty((nt, max(steps, 1) * _LANES))  # flat rows (see _roll_lanes)
        py_t = np.empty((nt, max(steps, 1) * _LANES))
        # On one thread the whole window is one range: each call of a range kernel counts the
        # references of its arrays (two atomic operations each, some twenty arrays) and allocates
        # its scratch, which cost more than the blocks saved.
        deal = _DEAL if nt > 1 else max(b, 1)
        blocks = (b + deal - 1) // deal
        start = (x0, y0, th0)
        roll = Rollouts(dt, steps, nw, rot)
        grid = MapLookup(field, flat, ox, oy, res, clamp_r, inv_lip_r)
        shape = FootprintShape(kind, inradius, outline, interior, vertices)
        tracks = Tracks(obs_xy, obs_size, obs_square, gap, spr_r, track_step, slack_d)
        for t in numba.prange(nt):
            scratch = Scratch(idx_t[t], bud_t[t], use_t[t], px_t[t], py_t[t])
            for blk in range(t, blocks, nt):  # blocks dealt round, so costs even out
                _rollout_range(blk * deal, min(b, (blk + 1) * deal), start, (tx, ty), roll, p,
                               grid, shape, tracks, scratch, eps, ws)
    # -- the clearance now, as current_clearance computes it -----------------------------------
    now_s, now_d = _clearance_now(x0, y0, th0, field, ox, oy, res, now_xy, now_size,
                                  now_square, radius, dyn, kind, inradius, outline, interior,
                                  vertices, lip, clamp)
    thr_s = contact_threshold(now_s, 0.0)
    thr_d = contact_threshold(now_d, 0.0)
    # -- braking continuations --------------------------------------------------------------------
    n_exact = 0
    exact_rows = np.empty(nc, dtype=np.int64)
    if _OMNI and kind == 0:
        _omni_braking_disc(nc, x0, y0, th0, p, n, field, ox, oy, res, obs_xy, obs_size,
                           obs_square, track_step, lip, clamp, thr_s, thr_d, ws)
    elif _OMNI:
        e_ms, e_md = _omni_braking(nc, x0, y0, th0, p, n, field, ox, oy, res,
                                   _prefix(obs_xy, n), obs_size, obs_square, thr_s, thr_d, kind,
                                   inradius, outline, interior, vertices, lip, clamp, ws)
        _exact_continuations(nc, e_ms, e_md, ws)
        n_exact = nc
    elif kind == 0:
        _no_rollout(b, ws)  # the brake's
        eps_d = 2.0 * eps + 16.0 * _U * (abs(x0) + abs(y0) + v_abs * dt * n + 1.0
                                         + _largest(obs_xy))
        need = np.empty(nc, dtype=np.bool_)
        nt = max(1, min(threads, nc))
        kp = _padded(k)
        idx_t = np.empty((nt, kp), dtype=np.int64)
        bud_t = np.empty((nt, kp))
        use_t = np.empty((nt, kp))
        deal = _DEAL if nt > 1 else nc  # (one range on one thread, as the rollouts)
        blocks = (nc + deal - 1) // deal
        for t in numba.prange(nt):
            for blk in range(t, blocks, nt):
                _continuation_range(blk * deal, min(nc, (blk + 1) * deal), x0, y0, th0,
                                    dt, n, p, field, ox, oy, res, obs_xy, obs_size,
                                    obs_square, gap, spr_c, track_step, eps, eps_d, lip,
                                    clamp, thr_s, thr_d, ws, need, idx_t[t], bud_t[t],
                                    use_t[t])
        for i in range(nc):
            if need[i]:
                exact_rows[n_exact] = i
                n_exact += 1
        if n_exact > 0:
            _exact_braking(x0, y0, th0, p, n, field, ox, oy, res, obs_xy, obs_size,
                           obs_square, exact_rows[:n_exact], ws)
    else:
        e_ms, e_md, _ = _continuation_kernel(
            x0, y0, th0, _commands(nc, ws), np.zeros((nc, 2)), 1, v_min, v_max, w_max, dt, n,
            a_v, a_w, field, ox, oy, res, _prefix(obs_xy, n), obs_size, obs_square, radius,
            dyn, thr_s, thr_d, kind, inradius, outline, interior, vertices, lip, clamp)
        _exact_continuations(nc, e_ms, e_md, ws)
        n_exact = nc
    out[_R_NEXACT] = n_exact
    out[_R_N] = n
    # -- evasive continuations where braking keeps clear of the map but not of a mover -------
    if now_xy.shape[0] > 0:
        if _OMNI:
            _omni_evasion(x0, y0, th0, vc, wc, uc, p, steps, nc, field, ox, oy, res, obs_xy,
                          obs_size, obs_square, kind, inradius, outline, interior, vertices,
                          lip, clamp, thr_s, thr_d, ws)
        else:
            _evasion(x0, y0, th0, vc, wc, uc, p, steps, nc, field, ox, oy, res, obs_xy,
                     obs_size, obs_square, kind, inradius, outline, interior, vertices, lip,
                     clamp, thr_s, thr_d, ws)
    # -- the tiers (by the speed over the ground) and the margin factor -------------------------
    if _OMNI:
        _classify(b, p, thr_s, thr_d, _planar_speeds(nc, ws), ws, ok, out)
    else:
        _classify(b, p, thr_s, thr_d, ws[0, :nc], ws, ok, out)


_window_phase = numba.njit(cache=True)(_window_phase_py)
"""Phase 1, serial (``numba.prange`` runs as ``range``)."""
# The same function with its blocks of samples on threads, under a name of its own (its own
# cache entry: numba's cache does not key by ``parallel``, see fuzzydwa.compiled.specialised).
_window_phase_threads_py = specialised(_window_phase_py, "_window_phase_threads_py")
_window_phase_threads = numba.njit(cache=True, parallel=True)(_window_phase_threads_py)

# (_PHASES, phase 1 by the robot model's fused motion, at the end of the module)


@numba.njit(cache=True)
def _exact_braking(x0: float, y0: float, th0: float, p: FloatArray, n: int, field: FloatArray,
                   ox: float, oy: float, res: float, obs_xy: FloatArray, obs_size: FloatArray,
                   obs_square: NDArray[np.bool_], rows: NDArray[np.int64], ws: FloatArray
                   ) -> None:
    """The exact braking continuations of the candidates ``rows`` into ``cms``, ``cmd``.

    :func:`fuzzydwa.robot._braking_disc_kernel` (the reference's), ``n`` steps.
    """
    wk = _views(ws)
    m = rows.shape[0]
    sub = np.empty((m, 2))
    for r in range(m):
        sub[r, 0] = wk.v[rows[r]]
        sub[r, 1] = wk.w[rows[r]]
    e_ms, e_md, _ = _braking_disc_kernel(x0, y0, th0, sub, p[_P_DT], n, p[_P_AV], p[_P_AW],
                                         field, ox, oy, res, _prefix(obs_xy, n), obs_size,
                                         obs_square, p[_P_RADIUS], p[_P_DYN], -np.inf, -np.inf)
    for r in range(m):
        wk.cms[rows[r]] = e_ms[r]
        wk.cmd[rows[r]] = e_md[r]


@numba.njit(cache=True)
def _exact_band(x0: float, y0: float, th0: float, p: FloatArray, n: int, field: FloatArray,
                ox: float, oy: float, res: float, obs_xy: FloatArray, obs_size: FloatArray,
                obs_square: NDArray[np.bool_], rows: NDArray[np.int64], ws: FloatArray) -> None:
    """The exact margin factor of the samples ``rows`` (see :func:`_score_phase`)."""
    wk = _views(ws)
    _exact_braking(x0, y0, th0, p, n, field, ox, oy, res, obs_xy, obs_size, obs_square, rows,
                   ws)
    margin = p[_P_MARGIN]
    for r in range(rows.shape[0]):
        i = rows[r]
        wk.factor[i] = margin_factor(min(wk.cms[i], wk.cmd[i]), margin)
        wk.fhi[i] = wk.factor[i]
        wk.band[i] = 0.0


@numba.njit(cache=True, inline="always")
def _prefix(obs_xy: FloatArray, n: int) -> FloatArray:
    # The first n predicted steps (the reference kernels get exactly that many).
    if obs_xy.shape[1] > 1:
        return obs_xy[:, :n, :]
    return obs_xy


@numba.njit(cache=True)
def _largest(obs_xy: FloatArray) -> float:
    m = 0.0
    for q in range(obs_xy.shape[0]):
        for j in range(obs_xy.shape[1]):
            m = max(m, abs(obs_xy[q, j, 0]) + abs(obs_xy[q, j, 1]))
    return m


@numba.njit(cache=True)
def _largest_size(size: FloatArray) -> float:
    m = 0.0
    for q in range(size.shape[0]):
        m = max(m, abs(size[q]))
    return m


@numba.njit(cache=True)
def _continuation_error(x0: float, y0: float, th0: float, v_abs: float, w_max: float,
                        dt: float, n: int) -> float:
    """A bound on the position error of :func:`_continuation_bounds` after ``n`` steps.

    Per coordinate, against the exact kernel. The exact kernel takes cos and sin of the
    accumulated heading (each within an ulp). The bounds advance them by a rotation per step,
    the turn of each step itself advanced by a rotation: after j steps the turn is within
    ``4 j u`` of its cosine and sine and the heading's within ``j (8 + Theta + 2 j) u``
    (rotations' rounding, the heading's own rounding, the braking factor taken as a product).
    Each step adds ``|v| dt`` times that, plus the rounding of the position sums. Four times
    that.
    """
    travel = v_abs * dt * n
    theta = abs(th0) + n * w_max * dt + 1.0
    scale = abs(x0) + abs(y0) + travel + 1.0
    return 4.0 * _U * n * (travel * (8.0 + theta + 2.0 * n) + 4.0 * scale + 1.0)


# ---------------------------------------------------------------------------------------------
# Phase 2: terms, normalisation, weights, choice
# ---------------------------------------------------------------------------------------------

@numba.njit(cache=True)
def _score_phase(b: int, kinds: NDArray[np.int64], params: FloatArray, weights: FloatArray,
                 ws: FloatArray, bearings: FloatArray, ok: NDArray[np.bool_], x0: float,
                 y0: float, th0: float, tx: float, ty: float, dt: float, steps: int,
                 field: FloatArray, ox: float, oy: float, res: float, sec: FloatArray,
                 obs_pos: FloatArray, obs_vel: FloatArray, obs_size: FloatArray,
                 obs_square: NDArray[np.bool_], raw: FloatArray, norm: FloatArray,
                 total: FloatArray, need: NDArray[np.int64], best_terms: FloatArray) -> int:
    """Phase 2 of a fused cycle; returns the best index, -1 or ``-2 - count``.

    Every term, then :func:`~fuzzydwa.planning.core.scoring.score`'s normalisation, weights,
    margin factor and argmax. Samples whose margin factor is only bounded (``band``) are
    compared by their bounds: those whose best possible total reaches the best certain one
    could win, and their indices are written to ``need`` (``-2 - count`` returned) for
    :func:`_exact_band`; the others cannot, whatever their exact factor. The best sample's raw
    and normalised terms are written to ``best_terms``. ``bearings`` are NumPy's arctan2 of
    the workspace's ``dy`` / ``dx`` rows; ``sec`` the passable sectors' certificate (lip,
    clamp, slack).
    """
    wk = _views(ws)
    nt = kinds.shape[0]
    bearing_t = bearings[0, :b]
    bearing_m = bearings[1, :b]
    v = wk.v[:b]
    w = wk.w[:b]
    for t in range(nt):
        kd = kinds[t]
        row = raw[t, :b]
        pr = params[t]
        if kd == KIND_HEADING:
            heading_term_kernel(bearing_t, wk.eth[:b], row)
        elif kd == KIND_CLEARANCE:
            clearance_term_kernel(wk.mc[:b], pr[0], row)
        elif kd == KIND_VELOCITY:
            velocity_term_kernel(v, row)
        elif kd == KIND_PASSABLE_HEADING:
            # passable_sectors, as the critic's prepare probes them
            sectors = _sectors_kernel(x0, y0, field, ox, oy, res, obs_pos, obs_size,
                                      obs_square, int(pr[2]), pr[0], pr[3], max(res, 0.05),
                                      sec[0], sec[1], sec[2])
            passable_heading_term_kernel(bearing_t, bearing_m, wk.ex[:b], wk.ey[:b],
                                         wk.eth[:b], x0, y0, sectors, pr[0], pr[1], row)
        elif kd == KIND_DIST:
            dist_term_kernel(wk.mc[:b], wk.ex[:b], wk.ey[:b], x0, y0, tx, ty, pr[0],
                             pr[1], pr[2], pr[3], row)
        else:  # KIND_NEW_VELOCITY
            # the heading after the critic's step, as the rollouts have it
            j = min(int(pr[3]), steps - 1)
            th = np.empty(b)
            for i in range(b):
                th[i] = unicycle_heading(th0, w[i], dt, j)
            new_velocity_term_kernel(v, th, obs_pos, obs_vel, obs_size, x0, y0, pr[0], pr[1],
                                     pr[2], pr[4], row)
    any_ok = weighted_total(raw, ok, weights, b, np.empty(b), norm, total)
    if not any_ok:
        return -1
    floor = -np.inf
    for i in range(b):
        if ok[i]:
            floor = max(floor, total[i] * wk.factor[i])
    count = 0
    for i in range(b):
        if ok[i] and wk.band[i] != 0.0 and total[i] * wk.fhi[i] >= floor:
            need[count] = i
            count += 1
    if count:
        return -2 - count
    best = scaled_argmax(total, wk.factor, ok, b)
    for t in range(nt):
        best_terms[0, t] = raw[t, best]
        best_terms[1, t] = norm[t, best]
    return best


# ---------------------------------------------------------------------------------------------
# The Python side
# ---------------------------------------------------------------------------------------------

class FusedCycle:
    """One planner's fused cycle (see the module docstring); reused every cycle.

    Args:
        robot, window: the planner's configs.
        terms: the critics' compiled terms, in critic order (:func:`fused_terms`).
        predict: how moving obstacles are advanced along rollouts (``evaluate_window``'s
            ``predict``: False, True or a predictor).
        dynamic_margin_m: clearance kept from moving obstacles beyond the footprint (m).
        rest_horizon_s: how long a stop must stay clear of predicted obstacles (s).
    """

    def __init__(self, robot: RobotConfig, window: WindowConfig, terms: tuple[FusedTerm, ...],
                 *, predict: Prediction, dynamic_margin_m: float,
                 rest_horizon_s: float = 0.0) -> None:
        self.robot = robot
        self.window = window
        self.terms = terms
        self.predict = predict
        model = robot_model(robot)
        motion = fused_motion(model)
        self._phases = _PHASES[motion] if motion is not None else None
        self.supported = self._phases is not None
        fp = footprint_of(robot)
        self._fp = fp
        self._kind = int(fp.kind)
        self._inradius = float(fp.inradius_m)
        self._outline = np.ascontiguousarray(fp.outline_groups, dtype=np.float64)
        self._interior = np.ascontiguousarray(fp.interior_groups, dtype=np.float64)
        self._vertices = np.ascontiguousarray(fp.vertices, dtype=np.float64)
        p = np.zeros(_NP)
        p[_P_VMIN] = robot.v_min_mps
        p[_P_VMAX] = robot.v_max_mps
        p[_P_WMAX] = robot.w_max_radps
        p[_P_AV] = robot.a_v_mps2
        p[_P_AW] = robot.a_w_radps2
        p[_P_DT] = window.dt_s
        p[_P_VRES] = window.v_resolution_mps
        p[_P_WRES] = window.w_resolution_radps
        p[_P_RADIUS] = float(robot.radius_m)
        p[_P_DYN] = float(dynamic_margin_m)
        p[_P_MARGIN] = robot.safety_margin_m
        p[_P_MSPEED] = robot.margin_speed_mps
        p[_P_CAP] = window.clearance_cap_m
        p[_P_LONGEST] = model.longest_stop() if self.supported else 0.0
        rest = (int(math.ceil(rest_horizon_s / window.dt_s - 1e-9))
                if rest_horizon_s > 0 and predict is not False else 0)
        p[_P_REST] = rest
        p[_P_VYMAX] = robot.vy_max_mps
        p[_P_AVY] = robot.a_vy_mps2
        p[_P_CAPVY] = window.max_samples_vy
        self._p = p
        # a decision's command: (v, w), or (v, w, vy) for the "omni" motion
        self._width = 3 if motion == "omni" else 2
        # Clamp of the map's certificate: a metre above the margin the continuations are
        # checked against (well below where locally updated fields may jump).
        self._clamp = float(robot.radius_m) + robot.safety_margin_m + 1.0
        # and a wider one, taken where the map's certificate is as good there: above the
        # longest braking path, so a lookup far from obstacles can clear the whole rest of a
        # continuation at once (_continuation_bounds stops there)
        v_top = max(robot.v_max_mps, abs(robot.v_min_mps))
        self._clamp_far = self._clamp + v_top * (0.5 * p[_P_LONGEST] + window.dt_s)
        # and of the rollouts' (their clearance matters up to the cap)
        self._clamp_r = float(robot.radius_m) + window.clearance_cap_m + 0.5
        self._steps = int(window.steps)
        self._threads = int(window.threads)
        dt = window.dt_s
        self._times = dt * np.arange(1, self._steps + 1, dtype=float)
        n_e = self._steps + int(math.ceil(p[_P_LONGEST] / dt - 1e-9)) + 1
        # Every continuation (braking, with its rest horizon, or evasive) is at most this long.
        self._times_all = dt * np.arange(1, max(n_e, self._steps) + rest + 1, dtype=float)
        self._cap_v = int(window.max_samples_v)
        self._cap_w = int(window.max_samples_w)
        self._axis_v = np.empty(self._cap_v)
        self._axis_w = np.empty(self._cap_w)
        cap_u = int(window.max_samples_vy) if self._width > 2 else 1
        self._axis_u = np.zeros(max(cap_u, 1))
        self._out = np.zeros(8, dtype=np.int64)
        self._kinds = np.asarray([t.kind for t in terms], dtype=np.int64)
        width = max([len(t.params) for t in terms] + [1])
        self._params = np.zeros((len(terms), width))
        for i, t in enumerate(terms):
            self._params[i, :len(t.params)] = t.params
        # arctan2 rows needed: the target's bearing (heading terms), and the end points' (the
        # passable heading)
        self._bearings = 2 if any(t.kind == KIND_PASSABLE_HEADING for t in terms) else (
            1 if any(t.kind == KIND_HEADING for t in terms) else 0)
        self._sectors = any(t.kind == KIND_PASSABLE_HEADING for t in terms)
        radius = [t.params[3] for t in terms if t.kind == KIND_PASSABLE_HEADING]
        # the passable sectors' certificate, as passable_sectors computes it
        self._sec_clamp = float(radius[0]) + 1.0 if radius else 1.0
        self._sec = np.array([1.0, self._sec_clamp, 0.0])
        self._sec_of: object = None
        self._best_terms = np.zeros((2, len(terms)))
        self._lip_of: object = None
        self._lip = self._lip_r = 1.0
        self._clamp_c = self._clamp
        self._lip_c = 1.0
        self._empty2 = np.zeros((0, 2))
        self._empty3 = np.zeros((0, 1, 2))
        self._empty1 = np.zeros(0)
        self._emptyb = np.zeros(0, dtype=bool)
        self._grow(max(64, min(self._cap_v * self._cap_w * cap_u, 4096)) + 1)

    def _command(self, i: int) -> tuple[float, ...]:
        """Candidate ``i``'s command (``command_tuple`` of its row)."""
        wk = self._wk
        if self._width > 2:
            return (float(wk.v[i]), float(wk.w[i]), float(wk.vy[i]))
        return (float(wk.v[i]), float(wk.w[i]))

    def _grow(self, columns: int) -> None:
        self._ws = np.zeros((_ROWS, columns))
        self._wk = _views.py_func(self._ws)  # (the same views, for the steps here)
        self._ok = np.zeros(columns, dtype=bool)
        nt = len(self.terms)
        self._raw = np.zeros((nt, columns))
        self._norm = np.zeros((nt, columns))
        self._total = np.zeros(columns)
        self._need = np.zeros(columns, dtype=np.int64)
        self._bear = np.zeros((2, columns))
        # NumPy's arctan2 operands by sample count (views of the arrays above; slicing them
        # anew every cycle cost about as much as the call)
        self._atan_views: dict[int, tuple[FloatArray, FloatArray, FloatArray]] = {}

    def run(self, obs: Observation, target: tuple[float, float], weights: tuple[float, ...],
            info: Mapping[str, float], names: tuple[str, ...], *,
            scales: Sequence[SampleScale] = (),
            anticipate: Callable[[FloatArray, FloatArray], FloatArray | None] | None = None
            ) -> Decision | None:
        """The cycle's decision, or None where the generic path must decide (fallback).

        ``scales``: the planner's sample scales; their factors of each sample's end point
        multiply the margin factor (both bounds of a banded one), in order, as the generic
        path's ``scale``. ``anticipate``: a factor of each sample's end pose ``(B, 3)`` and
        speed ``(B,)`` applied the same way after them (the planner's
        :class:`~fuzzydwa.planning.core.prediction.Anticipation`).
        """
        phases = self._phases
        if phases is None:
            return None
        field = obs.known_grid.distance
        ob = obs.obstacles
        k = len(ob)
        if k:
            obs_xy = prediction(ob, self._times_all if self.predict is not False
                                else self._times, predict=self.predict)
            if obs_xy.shape[0] != k:
                return None  # tracks that are not one per obstacle: the generic path
            size = np.asarray(ob.size, dtype=np.float64)
            square = ob.is_square
            pos = np.ascontiguousarray(ob.position, dtype=np.float64)
        else:
            obs_xy, size, square, pos = self._empty3, self._empty1, self._emptyb, self._empty2
        pose = obs.pose
        x0, y0, th0 = float(pose[0]), float(pose[1]), float(pose[2])
        vc, wc = float(obs.velocity[0]), float(obs.velocity[1])
        uc = float(obs.velocity[2]) if len(obs.velocity) > 2 else 0.0
        out = self._out
        values = field.values
        tx, ty = float(target[0]), float(target[1])
        if field is not self._lip_of:
            # the map's Lipschitz certificates (see _continuation_bounds); a flat field has
            # none: any positive constant bounds its slope
            step, mag = field.certificate(self._clamp)
            step_r, mag_r = field.certificate(self._clamp_r)
            self._lip = max(math.sqrt(2.0) * step / field.resolution_m * (1.0 + 1e-9), 1e-300)
            self._clamp_c, self._lip_c = self._clamp, self._lip
            if self._clamp_far > self._clamp:
                step_f, mag_f = field.certificate(self._clamp_far)
                mag = max(mag, mag_f)
                lip_f = max(math.sqrt(2.0) * step_f / field.resolution_m * (1.0 + 1e-9), 1e-300)
                if lip_f <= self._lip * (1.0 + 1e-6):
                    # (about) the same slope up to farther: larger budgets, same bounds
                    self._clamp_c, self._lip_c = self._clamp_far, lip_f
            self._lip_r = max(math.sqrt(2.0) * step_r / field.resolution_m * (1.0 + 1e-9),
                              1e-300)
            # rounding of any lookup of this field
            self._p[_P_FIELD_ROUND] = 32.0 * _U * (max(mag, mag_r) + 1.0)
            self._lip_of = field
        lip, lip_r = self._lip_c, self._lip_r
        phase = phases[0] if self._threads <= 1 else phases[1]
        ox, oy = field.origin_xy_m
        res = field.resolution_m
        while True:
            phase(x0, y0, th0, vc, wc, uc, self._p, self._steps, self._cap_v, self._cap_w,
                  values, ox, oy, res, obs_xy, size, square, pos, size, square, self._kind,
                  self._inradius, self._outline, self._interior, self._vertices, self._axis_v,
                  self._axis_w, self._axis_u, lip, self._clamp_c, lip_r, self._clamp_r, tx, ty,
                  self._ws, self._ok, out, self._threads)
            if out[_R_B] >= 0:
                break
            self._grow(int(-out[_R_B]))
        counts = out.tolist()  # (one conversion, not a NumPy scalar per count)
        b = counts[_R_B]
        ws = self._ws
        wk = self._wk
        rejected: dict[str, int] = {}
        if counts[_R_NONE]:
            if b:
                rejected["collision"] = b
        else:
            if counts[_R_NCONTACT]:
                rejected["collision"] = counts[_R_NCONTACT]
            if counts[_R_NMARGIN]:
                rejected["margin"] = counts[_R_NMARGIN]
        n_adm = counts[_R_NADM]
        if n_adm == 0:
            if not counts[_R_BRAKE_OK]:
                return None  # the fallback compares exact continuations: generic path
            return nominal_decision(self._command(b), PlanStatus.NO_ADMISSIBLE, target,
                                    weights, (), b, 0, rejected, -1, info, names)
        bear = self._bear
        nb = self._bearings
        if nb:  # NumPy's arctan2 (the reference's), both bearings in one call
            views = self._atan_views.get(b)
            if views is None:
                views = self._atan_views[b] = (wk.dy[:nb, :b], wk.dx[:nb, :b],
                                               bear[:nb, :b])
            np.arctan2(views[0], views[1], out=views[2])
        factors = []  # each scale's, applied in turn (the generic path's order)
        for sc in scales:
            f = sc.factor(wk.ex[:b], wk.ey[:b], self.robot.radius_m)
            if f is not None:
                factors.append(f)
                wk.factor[:b] *= f
                wk.fhi[:b] *= f
        if anticipate is not None:
            ahead = anticipate(np.stack((wk.ex[:b], wk.ey[:b], wk.eth[:b]), axis=1), wk.v[:b])
            if ahead is not None:
                wk.factor[:b] *= ahead
                wk.fhi[:b] *= ahead
        wts = np.asarray(weights, dtype=np.float64)
        vel = np.ascontiguousarray(ob.velocity, dtype=np.float64) if k else self._empty2
        if self._sectors and field is not self._sec_of:
            step, mag = field.certificate(self._sec_clamp)
            self._sec[0] = max(math.sqrt(2.0) * step / res * (1.0 + 1e-9), 1e-300)
            self._sec[2] = 32.0 * 2.0 ** -53 * (mag + self._sec_clamp + 1.0) + 1e-12
            self._sec_of = field
        while True:
            best = _score_phase(b, self._kinds, self._params, wts, ws, bear, self._ok, x0, y0,
                                th0, tx, ty, self.window.dt_s, self._steps, values, ox, oy, res,
                                self._sec, pos, vel, size, square, self._raw, self._norm,
                                self._total, self._need, self._best_terms)
            if best > -2:
                break
            # exact margin factors of the samples that can still win, then again
            rows = self._need[:-2 - best].copy()
            _exact_band(x0, y0, th0, self._p, counts[_R_N], values, ox, oy, res, obs_xy,
                        size, square, rows, ws)
            for f in factors:  # the exact margin factors, times the scales' again
                wk.factor[rows] *= f[rows]
            if factors:
                wk.fhi[rows] = wk.factor[rows]
        if best < 0:  # pragma: no cover - phase 1 found an admissible sample
            return None
        raw, nrm = self._best_terms.tolist()
        breakdown = term_scores(names, raw, nrm, weights)
        return nominal_decision(self._command(best), PlanStatus.OK,
                                target, weights, breakdown, b, n_adm, rejected,
                                best, info, names)


# The "omni" motion (fuzzydwa.robot.Omni): phase 1 and its evasive continuations specialised
# with _OMNI (fuzzydwa.compiled.specialised; made here, after every function they call, since a
# specialisation copies the module's globals when it is made). Its rollouts and continuations
# are the omni model's exact kernels, one sample after another: the threaded entry is the
# serial one.
_omni_evasion = numba.njit(cache=True)(specialised(_evasion_py, "_omni_evasion_py",
                                                   _OMNI=True))
_omni_window_phase = numba.njit(cache=True)(
    specialised(_window_phase_py, "_omni_window_phase_py", _OMNI=True))
"""Phase 1 of the ``"omni"`` motion."""

_PHASES = {"unicycle": (_window_phase, _window_phase_threads),
           "omni": (_omni_window_phase, _omni_window_phase)}
"""Phase 1 by the robot model's fused motion (:func:`fused_motion`): serial, threaded."""
