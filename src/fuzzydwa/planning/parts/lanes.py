"""Lanes: where the moving obstacles have been, kept out of the robot's stopping places.

Obstacles that patrol or shuttle come back along the ways they used; a person in a building
walks the same corridors again. No prediction from a track foresees the first reversal of a
shuttle or the first corner of a patrol (docs/performance.md, Safety: with three seconds of
true foresight fuzzy-dwa's runs with a collision on ``dynamic.yaml`` fall from 19 to 5 of 92),
and a robot with 0.2 m/s² and 20°/s cannot leave such a place once the obstacle turns back
towards it. So the planner remembers where each sensed moving obstacle has been and prefers
samples whose rollout ends away from those places: each sample's total is scaled by ::

    factor = 1 - penalty * clip((gap_m - c) / gap_m, 0, 1)

where ``c`` is the clearance between the footprint's circumscribed disc at the rollout's end
point and the nearest remembered obstacle surface (the obstacle's centre at that time and
its size). A factor, like the safety margin's, so it never makes a sample inadmissible: it
only ranks, and the robot still crosses a lane when nothing else gets it on. Written by hand
because no library keeps a per-obstacle trail of this kind; the distance loop is compiled
(a few hundred remembered points against the window's samples every cycle).

*Patience.* A robot this sluggish cannot get through a lane within one 3 s rollout: from a
standstill every way forward ends on it, so the factor holds it at the lane's edge for as long
as the lane is remembered (most of fuzzy-dwa's timeouts among moving obstacles). So the memory
is patient only for a while: once the robot has stayed within ``PROGRESS_M`` of one place
for ``patience_s``, the penalty fades out linearly over the next ``patience_s`` and the robot
crosses; it is back in full as soon as the robot has moved on. Crossing then is guarded by the
planner's own prediction of the obstacles in sight.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import validate_values
from fuzzydwa.errors import ConfigError, PlannerError
from fuzzydwa.planning.core.base import Observation, Problem
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.world import ObstacleState

__all__ = ["PROGRESS_M", "LaneMemory", "lane_memory"]

PROGRESS_M = 0.3
"""How far (m) the robot must move from where it was for its patience with the lanes to
start afresh (a displacement, so turning on the spot or edging to and fro does not)."""

FloatArray = NDArray[np.float64]


class LaneMemory:
    """Where each sensed moving obstacle has been, and the score factor it gives samples.

    A sample scale (:class:`~fuzzydwa.planning.core.parts.SampleScale`: :meth:`reset`,
    :meth:`update`, :meth:`factor`), the first of a planner's built with ``lane_*``.

    Args:
        penalty: how much of a sample's total is taken at most, for an end point on a lane
            (0 to 1; 0 turns the memory off).
        gap_m: the factor starts below 1 once the end point's clearance to a remembered
            obstacle surface is under this (m).
        spacing_s: a point of an obstacle's trail is kept every this many seconds.
        memory_s: points older than this are forgotten (s).
        patience_s: after this long within ``PROGRESS_M`` of one place the penalty fades out
            over as long again (s; ``inf``: never, the memory's behaviour before patience).
    """

    def __init__(self, *, penalty: float = 0.5, gap_m: float = 0.5, spacing_s: float = 0.5,
                 memory_s: float = 300.0, patience_s: float = math.inf,
                 where: str = "lanes") -> None:
        settings = {"penalty": penalty, "gap_m": gap_m, "spacing_s": spacing_s,
                    "memory_s": memory_s, "patience_s": patience_s}
        for name, value in settings.items():
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ConfigError(f"{name} must be a number, got {value!r}", where, name)
        del settings["patience_s"]  # inf is allowed: never runs out
        validate_values(settings, where, positive=("gap_m", "spacing_s", "memory_s"),
                        non_negative=("penalty",))
        if penalty > 1:
            raise ConfigError(f"penalty must be in [0, 1], got {penalty}", where, "penalty")
        if not patience_s > 0:  # NaN fails too
            raise ConfigError(f"patience_s must be > 0 or inf, got {patience_s}", where,
                              "patience_s")
        self.penalty = float(penalty)
        self.gap_m = float(gap_m)
        self.spacing_s = float(spacing_s)
        self.memory_s = float(memory_s)
        self.patience_s = float(patience_s)
        self.reset()

    name = "lanes"

    def reset(self, problem: Problem | None = None) -> None:
        """Forget every trail (at the start of an episode)."""
        self._last: dict[int, float] = {}
        self._t = np.empty(0)
        self._xys = np.empty((0, 3))  # x, y, size per kept point
        # where and when the robot last moved on (x, y, t)
        self._anchor: tuple[float, float, float] | None = None
        self._scale = 1.0  # the share of the penalty that applies this cycle
        self._now = 0.0
        self._detoured: tuple[float, float, float] | None = None  # anchor a detour was tried at

    @property
    def scale(self) -> float:
        """The share of the penalty that applies this cycle (1 until the patience runs out)."""
        return self._scale

    @property
    def waiting_s(self) -> float:
        """How long the robot has stayed within ``PROGRESS_M`` of one place (s; 0 at first)."""
        a = self._anchor
        return 0.0 if a is None else max(self._now - a[2], 0.0)

    def detour_due(self, after_s: float) -> bool:
        """Whether the robot has waited ``after_s`` at its place, and no detour was tried there.

        The planner's cue to look for a route around the lanes (:meth:`blocked_cells`) before
        the patience lets it cross one; a query only: :meth:`mark_detour_tried` records that
        one was tried (so it is due once per waiting place).
        """
        a = self._anchor
        return not (a is None or self.penalty <= 0 or self.waiting_s < after_s
                    or a == self._detoured)

    def mark_detour_tried(self) -> None:
        """Record that a detour was looked for at the place the robot waits at now."""
        self._detoured = self._anchor

    def blocked_cells(self, grid: OccupancyGrid, clearance_m: float,
                      free: tuple[tuple[float, float, float], ...] = (),
                      sensed: ObstacleState | None = None, ahead_s: float = 0.0
                      ) -> NDArray[np.bool_]:
        """``(H, W)`` cells of ``grid`` within ``clearance_m`` of a kept obstacle surface.

        A kept point blocks the cells whose centre is closer than its size plus
        ``clearance_m`` to it. ``sensed`` obstacles also block their straight way ahead for
        ``ahead_s`` at their velocity (every ``spacing_s``): a trail ends where its obstacle
        was last seen, not where its way ends, and a route round the end of a trail would meet
        the obstacle further on. The discs ``free`` (x, y, radius) stay unblocked (the robot's
        own place and the goal, which a route must be able to leave and reach).
        """
        h, w = grid.shape
        out = np.zeros((h, w), dtype=np.bool_)
        pts = self._xys
        if sensed is not None and len(sensed) and ahead_s > 0:
            taus = np.arange(1, int(math.ceil(ahead_s / self.spacing_s - 1e-9)) + 1) \
                * self.spacing_s
            ahead = sensed.position[:, None, :] + sensed.velocity[:, None, :] * taus[None, :,
                                                                                      None]
            size = np.broadcast_to(sensed.size[:, None], ahead.shape[:2])
            pts = np.vstack([pts, np.column_stack([ahead.reshape(-1, 2), size.reshape(-1)])])
        if len(pts):
            discs = np.asarray(free, dtype=np.float64).reshape(-1, 3)
            _stamp(np.ascontiguousarray(pts, dtype=np.float64), float(clearance_m), discs,
                   grid.origin_xy_m[0], grid.origin_xy_m[1], grid.resolution_m, out)
        return out

    @property
    def points(self) -> FloatArray:
        """The kept points ``(N, 3)``: centre x, y and the obstacle's size (m)."""
        return self._xys

    def update(self, obs: Observation) -> None:
        """See a planning cycle: :meth:`observe` its obstacles, with the robot's position."""
        self.observe(obs.time_s, obs.obstacles, (obs.pose[0], obs.pose[1]))

    def observe(self, t: float, obstacles: ObstacleState,
                xy: tuple[float, float] | None = None) -> None:
        """Keep each sensed obstacle's centre when its last kept point is ``spacing_s`` old.

        ``xy``: the robot's position, for the patience (None: the patience is not updated).
        """
        if self.penalty <= 0:
            return
        self._now = float(t)
        if xy is not None and math.isfinite(self.patience_s):
            self._scale = self._patience(float(t), float(xy[0]), float(xy[1]))
        rows = []
        for j, k in enumerate(obstacles.index):
            last = self._last.get(int(k))
            if last is None or t - last >= self.spacing_s - 1e-9:
                self._last[int(k)] = t
                rows.append((float(obstacles.position[j, 0]), float(obstacles.position[j, 1]),
                             float(obstacles.size[j])))
        if rows:
            self._xys = np.vstack([self._xys, np.asarray(rows, dtype=float)])
            self._t = np.concatenate([self._t, np.full(len(rows), float(t))])
        if len(self._t) and self._t[0] < t - self.memory_s:
            keep = self._t >= t - self.memory_s
            self._t, self._xys = self._t[keep], self._xys[keep]

    def _patience(self, t: float, x: float, y: float) -> float:
        """The share of the penalty that applies at ``t`` (see the module docstring)."""
        a = self._anchor
        if a is None or math.hypot(x - a[0], y - a[1]) > PROGRESS_M:
            self._anchor = a = (x, y, t)
        return min(max(2.0 - (t - a[2]) / self.patience_s, 0.0), 1.0)

    def factor(self, ex: FloatArray, ey: FloatArray, radius_m: float) -> FloatArray | None:
        """Each end point's factor in ``[1 - penalty * scale, 1]``; None when every one is 1."""
        if self.penalty <= 0 or not len(self._xys) or self._scale <= 0.0:
            return None
        out = np.empty(len(ex))
        touched = _lane_factor(np.ascontiguousarray(ex, dtype=np.float64),
                               np.ascontiguousarray(ey, dtype=np.float64), self._xys,
                               float(radius_m), self.gap_m, self.penalty * self._scale, out)
        return out if touched else None


@numba.njit(cache=True)
def _lane_factor(ex: FloatArray, ey: FloatArray, pts: FloatArray, radius: float, gap: float,
                 penalty: float, out: FloatArray) -> bool:
    # 1 - penalty * clip((gap - c) / gap, 0, 1), c the end point's disc clearance to the
    # nearest kept surface; True when some factor is below 1. Only the kept points inside the
    # end points' bounding box, grown by their reach, can matter: those are gathered first
    # (the trail of a long episode holds hundreds of points, the window's reach a few).
    reach = gap + radius
    b = ex.shape[0]
    x_lo, x_hi, y_lo, y_hi = math.inf, -math.inf, math.inf, -math.inf
    for i in range(b):
        x_lo = min(x_lo, ex[i])
        x_hi = max(x_hi, ex[i])
        y_lo = min(y_lo, ey[i])
        y_hi = max(y_hi, ey[i])
    near = np.empty(pts.shape[0], dtype=np.int64)
    m = 0
    for j in range(pts.shape[0]):
        lim = reach + pts[j, 2]
        if x_lo - lim < pts[j, 0] < x_hi + lim and y_lo - lim < pts[j, 1] < y_hi + lim:
            near[m] = j
            m += 1
    touched = False
    for i in range(b):
        c = math.inf
        for q in range(m):
            j = near[q]
            dx = ex[i] - pts[j, 0]
            dy = ey[i] - pts[j, 1]
            lim = reach + pts[j, 2]
            if abs(dx) >= lim or abs(dy) >= lim:
                continue
            d = math.sqrt(dx * dx + dy * dy) - pts[j, 2] - radius
            if d < c:
                c = d
        if c < gap:
            r = (gap - c) / gap
            out[i] = 1.0 - penalty * (r if r < 1.0 else 1.0)
            touched = True
        else:
            out[i] = 1.0
    return touched


@numba.njit(cache=True)
def _stamp(pts: FloatArray, clearance: float, free: FloatArray, ox: float, oy: float,
           res: float, out: NDArray[np.bool_]) -> None:
    # LaneMemory.blocked_cells: each kept point's disc (size + clearance) over the cell centres,
    # then the free discs cleared.
    for j in range(pts.shape[0]):
        _disc(pts[j, 0], pts[j, 1], pts[j, 2] + clearance, ox, oy, res, True, out)
    for q in range(free.shape[0]):
        _disc(free[q, 0], free[q, 1], free[q, 2], ox, oy, res, False, out)


@numba.njit(cache=True)
def _disc(x: float, y: float, r: float, ox: float, oy: float, res: float, value: bool,
          out: NDArray[np.bool_]) -> None:
    # Set the cells of ``out`` whose centre lies within ``r`` of (x, y) to ``value``.
    h, w = out.shape
    i0 = max(int(math.floor((x - r - ox) / res)), 0)
    i1 = min(int(math.floor((x + r - ox) / res)), w - 1)
    k0 = max(int(math.floor((y - r - oy) / res)), 0)
    k1 = min(int(math.floor((y + r - oy) / res)), h - 1)
    for iy in range(k0, k1 + 1):
        cy = oy + (iy + 0.5) * res - y
        for ix in range(i0, i1 + 1):
            cx = ox + (ix + 0.5) * res - x
            if cx * cx + cy * cy < r * r:
                out[iy, ix] = value


def lane_memory(penalty: float, gap_m: float, where: str, patience_s: float = math.inf
                ) -> LaneMemory:
    """A planner's lane memory from its ``lane_*`` parameters (the settings, prefixed).

    Raises:
        PlannerError: :class:`LaneMemory`'s check of a setting failed; the message names the
            planner's parameter (``lane_`` and the setting).
    """
    try:
        return LaneMemory(penalty=penalty, gap_m=gap_m, patience_s=patience_s, where=where)
    except ConfigError as exc:
        raise PlannerError(f"lane_{exc.message}", where) from None
