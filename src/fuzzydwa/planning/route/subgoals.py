"""Key sub-goals along a global path, and tracking of the robot's position along that path.

Sun et al. (2023) steer the fuzzy DWA towards a sequence of *key sub-target points* taken from the
A* path instead of towards the far goal, and prefer path points far from obstacles. This module
turns a dense grid path into such a sequence (:func:`key_subgoals`) and follows the robot along the
path (:class:`PathTracker`: projection, monotone look-ahead point, batched distance to the path).

Collision checks here are exact on the grid: :func:`segments_collision_free` tests every cell a
segment touches (its supercover, boundaries included), not samples along it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray

from fuzzydwa.world.grid import DistanceField, OccupancyGrid, bilinear_at

__all__ = [
    "segments_collision_free",
    "key_subgoals",
    "Projection",
    "PathTracker",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

# Points closer than this (in cell units) to a cell boundary also test the cell on the other side.
_EDGE_EPS = 1e-9


def _as_points(points: NDArray[np.floating] | list[tuple[float, float]], name: str) -> FloatArray:
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"{name} must have shape (n, 2), got {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{name} must be finite")
    return p


def segments_collision_free(grid: OccupancyGrid, starts: NDArray[np.floating],
                            ends: NDArray[np.floating]) -> BoolArray:
    """Whether straight segments between world points avoid every occupied cell.

    A segment is blocked when it touches an occupied cell, including only along its boundary or
    at a corner, or leaves the grid. The test is exact (up to ``1e-9`` cell): the cells crossed
    are found from the parameters where the segment meets the grid lines, so no cell is skipped
    as with fixed-step sampling.

    Args:
        grid: the occupancy grid (pass the inflated grid for a robot of non-zero size).
        starts: ``(k, 2)`` (or ``(2,)``) segment start points in metres.
        ends: same shape as ``starts``, segment end points.

    Returns:
        ``(k,)`` bool (a scalar-shaped ``()`` array for ``(2,)`` input), True where free.
    """
    a = np.asarray(starts, dtype=np.float64)
    b = np.asarray(ends, dtype=np.float64)
    if a.shape != b.shape or a.shape[-1:] != (2,):
        raise ValueError(f"starts and ends must both be (k, 2), got {a.shape} and {b.shape}")
    single = a.ndim == 1
    a2 = a.reshape(-1, 2)
    b2 = b.reshape(-1, 2)
    out = np.empty(len(a2), dtype=bool)
    if len(a2) == 0:
        return out
    o = np.asarray(grid.origin_xy_m)
    ua = np.ascontiguousarray((a2 - o) / grid.resolution_m)
    ub = np.ascontiguousarray((b2 - o) / grid.resolution_m)
    _segments_free_kernel(grid.occupied, ua, ub, out)
    return out.reshape(()) if single else out


@numba.njit(cache=True)
def _segments_free_kernel(occ: BoolArray, ua: FloatArray, ub: FloatArray, out: BoolArray
                          ) -> None:
    """Supercover test of segments ``ua -> ub`` given in cell units (origin at cell (0, 0))."""
    for i in range(ua.shape[0]):
        out[i] = _segment_free(occ, ua[i, 0], ua[i, 1], ub[i, 0], ub[i, 1])


@numba.njit(cache=True, inline="always")
def _cell_blocked(occ: BoolArray, px: float, py: float) -> bool:
    # the cells at +-1e-9 cell of a point on both axes: occupied or off the grid
    h, w = occ.shape
    x_lo = int(math.floor(px - _EDGE_EPS))
    x_hi = int(math.floor(px + _EDGE_EPS))
    y_lo = int(math.floor(py - _EDGE_EPS))
    y_hi = int(math.floor(py + _EDGE_EPS))
    if x_lo < 0 or x_hi >= w or y_lo < 0 or y_hi >= h:
        return True
    for cy in range(y_lo, y_hi + 1):
        for cx in range(x_lo, x_hi + 1):
            if occ[cy, cx]:
                return True
    return False


@numba.njit(cache=True)
def _segment_free(occ: BoolArray, ax: float, ay: float, bx: float, by: float) -> bool:
    """Whether the segment ``a -> b`` (cell units) touches no blocked cell.

    The points tested: the segment's parameters where it meets the grid lines (clipped to
    ``[0, 1]``), its ends, and the midpoint between each two consecutive parameters in order;
    each point tests the cells within ``1e-9`` cell of it. The crossings of each axis come in
    order along the segment, so the two are merged instead of sorted. Non-finite: blocked.
    """
    if not (math.isfinite(ax) and math.isfinite(ay) and math.isfinite(bx)
            and math.isfinite(by)):
        return False
    dx = bx - ax
    dy = by - ay
    lox = math.floor(min(ax, bx))
    loy = math.floor(min(ay, by))
    nx = int(math.floor(max(ax, bx)) - lox)
    ny = int(math.floor(max(ay, by)) - loy)
    # the j-th crossing of each axis in order along the segment
    ix = 0
    iy = 0
    prev = 0.0
    if _cell_blocked(occ, ax + 0.0 * dx, ay + 0.0 * dy):
        return False
    # the next crossing of each axis, worked out again only once it is passed
    tx = _crossing(ix, nx, lox, ax, dx)
    ty = _crossing(iy, ny, loy, ay, dy)
    while True:
        if tx <= ty:
            t = tx
            ix += 1
            tx = _crossing(ix, nx, lox, ax, dx)
        else:
            t = ty
            iy += 1
            ty = _crossing(iy, ny, loy, ay, dy)
        last = t > 1.0  # both axes' crossings passed
        if last:
            t = 1.0  # the segment's end, the last point
        mid = 0.5 * (t + prev)
        if _cell_blocked(occ, ax + mid * dx, ay + mid * dy):
            return False
        if _cell_blocked(occ, ax + t * dx, ay + t * dy):
            return False
        if last:
            return True
        prev = t


@numba.njit(cache=True, inline="always")
def _crossing(i: int, n: int, lo: float, a: float, d: float) -> float:
    """The ``i``-th crossing of one axis's grid lines along the segment (:func:`_segment_free`).

    Its parameter clipped to ``[0, 1]``, in order along the segment; 2 once all ``n`` are
    passed.
    """
    if i >= n:
        return 2.0
    j = i + 1 if d > 0 else n - i
    return min(max(((lo + j) - a) / d, 0.0), 1.0)


@numba.njit(cache=True)
def _first_blocked(occ: BoolArray, ax: float, ay: float, ends: FloatArray) -> int:
    """Index of the first blocked segment from ``a`` to one of ``ends``, or ``len(ends)``.

    Cell units; the segments are tested in order, up to the first blocked one.
    """
    for i in range(ends.shape[0]):
        if not _segment_free(occ, ax, ay, ends[i, 0], ends[i, 1]):
            return i
    return ends.shape[0]


def _turn_deg(prev: FloatArray, cur: FloatArray, nxt: FloatArray) -> float:
    """Heading change at ``cur`` in degrees (0 = straight on, 180 = reversal)."""
    u = cur - prev
    v = nxt - cur
    nu = math.hypot(*u)
    nv = math.hypot(*v)
    if nu == 0.0 or nv == 0.0:
        return 0.0
    c = float(np.dot(u, v)) / (nu * nv)
    return math.degrees(math.acos(min(1.0, max(-1.0, c))))


def _string_pull(pts: FloatArray, grid: OccupancyGrid, batch: int = 64) -> list[int]:
    """Indices of the points kept by greedy line-of-sight simplification (first and last kept)."""
    n = len(pts)
    keep = [0]
    anchor = 0
    i = 1  # next candidate end
    # cell units, as segments_collision_free converts them
    u = np.ascontiguousarray((pts - np.asarray(grid.origin_xy_m)) / grid.resolution_m)
    while i < n - 1:
        hi = min(n, i + batch)
        cand = np.arange(i + 1, hi)  # test segments anchor -> cand, up to the first blocked
        bad = _first_blocked(grid.occupied, float(u[anchor, 0]), float(u[anchor, 1]),
                             u[i + 1:hi])
        if bad == len(cand):
            i = hi - 1 if hi < n else n - 1
            if hi >= n:
                break
            continue
        j = int(cand[bad])  # first end that is not visible from the anchor
        kept = max(j - 1, anchor + 1)
        keep.append(kept)
        anchor = kept
        i = kept + 1
    keep.append(n - 1)
    return sorted(set(keep))


def _drop_shallow_corners(pts: FloatArray, keep: list[int], grid: OccupancyGrid,
                          min_turn_deg: float) -> list[int]:
    """Remove kept vertices that turn less than ``min_turn_deg`` when that stays collision-free."""
    changed = True
    while changed and len(keep) > 2:
        changed = False
        out = [keep[0]]
        k = 1
        while k < len(keep) - 1:
            prev, cur, nxt = pts[out[-1]], pts[keep[k]], pts[keep[k + 1]]
            if _turn_deg(prev, cur, nxt) < min_turn_deg and bool(
                    segments_collision_free(grid, prev, nxt)):
                changed = True
            else:
                out.append(keep[k])
            k += 1
        out.append(keep[-1])
        keep = out
    return keep


def _fill_long_segment(a: FloatArray, b: FloatArray, originals: FloatArray, grid: OccupancyGrid,
                       clearance: DistanceField, max_spacing_m: float,
                       clearance_tol_m: float) -> list[FloatArray]:
    """Intermediate key points between ``a`` and ``b`` (both excluded), greedy by clearance."""
    out: list[FloatArray] = []
    prev = a
    step = 0.5 * grid.resolution_m
    slack = 1e-12 * max_spacing_m  # < 1e-9 pieces: each step strictly lowers ``pieces``
    max_steps = math.ceil(float(math.hypot(*(b - a))) / max_spacing_m) + 1
    n_s = max(2, math.ceil(max_spacing_m / step) + 1)
    t_s = np.linspace(0.0, max_spacing_m, n_s)
    b = np.ascontiguousarray(b, dtype=np.float64)
    originals = np.ascontiguousarray(originals, dtype=np.float64).reshape(-1, 2)
    ox, oy = grid.origin_xy_m
    cx, cy = clearance.origin_xy_m
    for _ in range(max_steps):
        rem = float(math.hypot(*(b - prev)))
        if rem <= max_spacing_m:
            break
        pieces = math.ceil(rem / max_spacing_m - 1e-9)
        ideal = rem / pieces
        best = _fill_point(np.ascontiguousarray(prev, dtype=np.float64), b, originals, t_s,
                           rem, ideal, 0.5 * ideal - slack, max_spacing_m + slack,
                           (pieces - 1) * max_spacing_m + slack, grid.occupied, float(ox),
                           float(oy), float(grid.resolution_m), clearance.values, float(cx),
                           float(cy), float(clearance.resolution_m), float(clearance_tol_m))
        prev = best
        out.append(prev)
    return out


@numba.njit(cache=True)
def _fill_point(prev: FloatArray, b: FloatArray, originals: FloatArray, t_s: FloatArray,
                rem: float, ideal: float, lo_prev: float, hi_prev: float, hi_goal: float,
                occ: BoolArray, ox: float, oy: float, res: float, values: FloatArray,
                cx: float, cy: float, cres: float, tol: float) -> FloatArray:
    """The next key point of :func:`_fill_long_segment` after ``prev`` (a new ``(2,)`` array).

    The candidates: ``prev + t (b - prev) / rem`` for the samples ``t_s`` and ``ideal`` (sorted,
    without repeats, inside ``(0, rem)``), then the original path points; those within
    ``[lo_prev, hi_prev]`` of ``prev`` and ``hi_goal`` of ``b`` qualify, the original points
    only when both ``prev`` and ``b`` see them (:func:`_segment_free` on ``occ``, in cells).
    Of those whose clearance (bilinear on ``values``) is within ``tol`` of the best, the first
    closest to ``ideal`` from ``prev`` wins.
    """
    n_t = t_s.shape[0]
    ts = np.empty(n_t + 1)
    m = 0
    placed = False
    for i in range(n_t + 1):  # t_s with ideal in order, once (np.unique of the two)
        if i < n_t:
            v = t_s[i]
            if not placed and ideal <= v:
                placed = True
                if ideal < v:
                    ts[m] = ideal
                    m += 1
            ts[m] = v
            m += 1
        elif not placed:
            ts[m] = ideal
            m += 1
    n_o = originals.shape[0]
    cand = np.empty((m + n_o, 2))
    fx = (b[0] - prev[0]) / rem
    fy = (b[1] - prev[1]) / rem
    n_seg = 0
    for i in range(m):
        t = ts[i]
        if t > 0 and t < rem:
            cand[n_seg, 0] = prev[0] + t * fx
            cand[n_seg, 1] = prev[1] + t * fy
            n_seg += 1
    n = n_seg + n_o
    for i in range(n_o):
        cand[n_seg + i, 0] = originals[i, 0]
        cand[n_seg + i, 1] = originals[i, 1]
    d_prev = np.empty(n)
    ok = np.empty(n, dtype=np.bool_)
    any_ok = False
    pax = (prev[0] - ox) / res
    pay = (prev[1] - oy) / res
    pbx = (b[0] - ox) / res
    pby = (b[1] - oy) / res
    for i in range(n):
        dp = math.hypot(cand[i, 0] - prev[0], cand[i, 1] - prev[1])
        dg = math.hypot(b[0] - cand[i, 0], b[1] - cand[i, 1])
        d_prev[i] = dp
        good = dp <= hi_prev and dp >= lo_prev and dg <= hi_goal
        if good and i >= n_seg:
            ux = (cand[i, 0] - ox) / res
            uy = (cand[i, 1] - oy) / res
            good = _segment_free(occ, pax, pay, ux, uy) and _segment_free(occ, ux, uy, pbx,
                                                                          pby)
        ok[i] = good
        any_ok = any_ok or good
    if not any_ok:  # cannot happen (the ideal on-segment sample qualifies); stay safe
        if n_seg == 0:
            raise ValueError("no candidate key point")
        j = 0
        for i in range(1, n_seg):
            if abs(d_prev[i] - ideal) < abs(d_prev[j] - ideal):
                j = i
        ok[j] = True
    c = np.empty(n)
    c_max = -np.inf
    nan = False
    for i in range(n):
        if ok[i]:
            c[i] = bilinear_at(values, cx, cy, cres, cand[i, 0], cand[i, 1])
            if c[i] != c[i]:
                nan = True
            elif c[i] > c_max:
                c_max = c[i]
    threshold = np.nan if nan else c_max - tol
    best = -1
    for i in range(n):
        if ok[i] and c[i] >= threshold:
            if best < 0 or abs(d_prev[i] - ideal) < abs(d_prev[best] - ideal):
                best = i
    if best < 0:
        raise ValueError("no candidate key point")
    out = np.empty(2)
    out[0] = cand[best, 0]
    out[1] = cand[best, 1]
    return out


def key_subgoals(path_points: NDArray[np.floating], grid: OccupancyGrid, *,
                 clearance_field: DistanceField | None = None, inflate_m: float = 0.0,
                 min_turn_deg: float = 15.0, max_spacing_m: float = 4.0,
                 clearance_tol_m: float | None = None) -> FloatArray:
    """Key sub-goal points of a global path.

    The rule, in order:

    1. **String pulling.** Walking from the start, a path point is kept only when the straight
       segment from the last kept point to the *next* path point is not collision-free on the grid
       (exact supercover test, see :func:`segments_collision_free`). This removes collinear and
       redundant nodes, e.g. the staircase of an 8-connected grid path.
    2. **Significant corners.** A remaining vertex whose heading change is below
       ``min_turn_deg`` is dropped if the segment joining its neighbours is collision-free; the
       other vertices (sharper corners, or shallow ones that are needed to stay clear) are kept.
    3. **Long runs.** A key segment longer than ``max_spacing_m`` gets intermediate points, chosen
       greedily from the previous key point: candidates are the original path points and points
       on the segment (half-cell spacing) that lie within ``max_spacing_m`` of the previous key
       point, at least half the ideal step (``remaining / ceil(remaining / max_spacing_m)``) away,
       see both the previous key point and the segment's end, and leave the rest coverable in the
       remaining number of steps. Among them the one with the largest clearance wins (the paper:
       "opt for path points that are distant from obstacles as sub-target points"); candidates
       within ``clearance_tol_m`` of the best are tied and the one closest to the ideal step wins.
       So consecutive key points are never more than ``max_spacing_m`` apart.
    4. **Goal.** The last key point is always the path's last point (the goal).

    The start (first path point) is not part of the output: the key points are the targets the
    robot heads for, in order. Every segment start -> first key point -> ... -> goal is
    collision-free on the (inflated) grid whenever the consecutive input points are.

    Args:
        path_points: ``(n, 2)`` path in metres, start first, goal last (e.g.
            :attr:`fuzzydwa.planning.route.astar.WorldPath.points`).
        grid: the grid the path was planned on. Line of sight is checked on
            ``grid.inflated(inflate_m)``, so pass the raw grid with the footprint radius, or an
            already inflated grid with ``inflate_m=0``.
        clearance_field: where clearance is looked up for step 3; default ``grid.distance`` (the
            grid as passed, before ``inflate_m``).
        inflate_m: footprint radius for the line-of-sight grid, metres.
        min_turn_deg: corners turning less than this are not kept for themselves, degrees.
        max_spacing_m: the largest distance between consecutive key points on straight runs.
        clearance_tol_m: clearance difference treated as a tie in step 3; default 1/20 cell.

    Returns:
        ``(m, 2)`` key points, ``m >= 1``, the last one equal to ``path_points[-1]``.

    Raises:
        ValueError: for an empty or malformed path, or non-positive ``max_spacing_m``.
    """
    pts = _as_points(path_points, "path_points")
    if len(pts) == 0:
        raise ValueError("path_points is empty")
    if not (math.isfinite(max_spacing_m) and max_spacing_m > 0):
        raise ValueError(f"max_spacing_m must be > 0, got {max_spacing_m}")
    if not (math.isfinite(min_turn_deg) and 0 <= min_turn_deg <= 180):
        raise ValueError(f"min_turn_deg must be in [0, 180], got {min_turn_deg}")
    if len(pts) == 1:
        return pts.copy()
    los_grid = grid.inflated(inflate_m) if inflate_m > 0 else grid
    field = clearance_field if clearance_field is not None else grid.distance
    tol = 0.05 * grid.resolution_m if clearance_tol_m is None else float(clearance_tol_m)

    # Drop exact duplicates (e.g. the start placed on its cell centre) before the geometry.
    step_len = np.hypot(*np.diff(pts, axis=0).T)
    pts = pts[np.concatenate([[True], step_len > 0])]
    if len(pts) == 1:
        return pts[-1:].copy()

    keep = _string_pull(pts, los_grid)
    keep = _drop_shallow_corners(pts, keep, los_grid, min_turn_deg)

    out: list[FloatArray] = []
    for k0, k1 in zip(keep[:-1], keep[1:], strict=True):
        a, b = pts[k0], pts[k1]
        out.extend(_fill_long_segment(a, b, pts[k0 + 1 : k1], los_grid, field, max_spacing_m,
                                      tol))
        out.append(b.copy())
    result = np.asarray(out, dtype=np.float64).reshape(-1, 2)
    result[-1] = pts[-1]
    return result


# ---------------------------------------------------------------------------------------------
# Path tracking ("position adjustment")
# ---------------------------------------------------------------------------------------------

class Projection(NamedTuple):
    """The closest point of a path to a query point.

    Attributes:
        s_m: arc length from the path start to the closest point, metres.
        lateral_m: (unsigned) distance from the query point to the path, metres.
        point: ``(2,)`` closest point on the path.
    """

    s_m: float
    lateral_m: float
    point: FloatArray


class PathTracker:
    """Follows a robot along a global path polyline.

    Stateless queries: :meth:`project`, :meth:`project_many`, :meth:`distance_to_path`,
    :meth:`point_at`. Stateful: :meth:`lookahead_point` keeps the robot's progress (arc length)
    along the path and never moves it backwards.

    Args:
        path_points: ``(n, 2)`` polyline in metres, ``n >= 1``.
        search_window_m: how far past the current progress :meth:`lookahead_point` searches for
            the robot's projection. ``None`` searches the whole rest of the path; on paths that
            fold back on themselves (U-turns around a thin wall) set a finite window, a few metres
            more than the robot can travel between calls, so the projection cannot jump to a later
            part of the path that happens to be nearer.
    """

    def __init__(self, path_points: NDArray[np.floating], *,
                 search_window_m: float | None = None) -> None:
        pts = _as_points(path_points, "path_points")
        if len(pts) == 0:
            raise ValueError("path_points is empty")
        if search_window_m is not None and not search_window_m > 0:
            raise ValueError(f"search_window_m must be > 0 or None, got {search_window_m}")
        self._pts = pts.copy()
        self._pts.setflags(write=False)
        seg = np.diff(pts, axis=0)
        self._seg = seg
        self._seg_len = np.hypot(seg[:, 0], seg[:, 1])
        self._s = np.concatenate([[0.0], np.cumsum(self._seg_len)])
        self._s.setflags(write=False)
        self._window = search_window_m
        self._progress = 0.0

    @property
    def points(self) -> FloatArray:
        """The polyline, ``(n, 2)`` (read-only)."""
        return self._pts

    @property
    def arc_lengths(self) -> FloatArray:
        """Arc length at each vertex, ``(n,)`` (read-only)."""
        return self._s

    @property
    def length_m(self) -> float:
        """Total path length in metres."""
        return float(self._s[-1])

    @property
    def progress_s(self) -> float:
        """Arc length reached by :meth:`lookahead_point` so far."""
        return self._progress

    def reset(self, s_m: float = 0.0) -> None:
        """Set the progress back (or forward) to ``s_m``, clipped to the path."""
        self._progress = float(np.clip(s_m, 0.0, self.length_m))

    def point_at(self, s_m: float | NDArray[np.floating]) -> FloatArray:
        """Path points ``(..., 2)`` at arc lengths ``s_m`` (clipped to ``[0, length]``)."""
        s = np.asarray(s_m, dtype=np.float64)
        if len(self._seg_len) == 0:
            return np.broadcast_to(self._pts[0], (*s.shape, 2)).copy()
        flat = np.ascontiguousarray(s).reshape(-1)
        out = np.empty((len(flat), 2))
        _point_at_kernel(self._pts, self._seg, self._seg_len, self._s, flat, out)
        return out.reshape((*s.shape, 2))

    def _project(self, q: FloatArray, s_lo: float = 0.0, s_hi: float = math.inf
                 ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Closest points for queries ``q`` (B, 2), restricted to arc lengths in [s_lo, s_hi]."""
        b = len(q)
        if len(self._seg_len) == 0:
            d = np.hypot(*(q - self._pts[0]).T)
            return np.zeros(b), d, np.repeat(self._pts[:1], b, axis=0)
        s_out = np.empty(b)
        d_out = np.empty(b)
        c_out = np.empty((b, 2))
        _project_kernel(self._pts, self._seg, self._seg_len, self._s,
                        np.ascontiguousarray(q, dtype=np.float64), float(s_lo), float(s_hi),
                        s_out, d_out, c_out)
        return s_out, d_out, c_out

    def project(self, xy: NDArray[np.floating] | tuple[float, float]) -> Projection:
        """Closest point of the whole path to ``xy`` (the earliest one on ties)."""
        return self.project_between(xy, 0.0, math.inf)

    def project_between(self, xy: NDArray[np.floating] | tuple[float, float], s_lo: float,
                        s_hi: float) -> Projection:
        """Closest point to ``xy`` among path points with arc length in ``[s_lo, s_hi]``.

        Cheaper than :meth:`project` on long paths when the caller knows roughly where the
        robot is along the path.
        """
        if type(xy) is tuple and len(xy) == 2:  # a point of floats (the route follower's)
            qx, qy = float(xy[0]), float(xy[1])
        else:
            q = np.asarray(xy, dtype=np.float64).reshape(2)
            qx, qy = float(q[0]), float(q[1])
        if len(self._seg_len) == 0:
            s, d, c = self._project(np.array([[qx, qy]]), s_lo, s_hi)
            return Projection(float(s[0]), float(d[0]), c[0])
        s_m, lateral, cx, cy = _project_one(self._pts, self._seg, self._seg_len, self._s,
                                            qx, qy, float(s_lo), float(s_hi))
        return Projection(s_m, lateral, np.array([cx, cy]))

    def project_many(self, points: NDArray[np.floating]
                     ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Vectorised :meth:`project`: ``(s (B,), lateral (B,), closest (B, 2))``."""
        q = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        return self._project(q)

    def distance_to_path(self, points: NDArray[np.floating]) -> FloatArray:
        """Distance of each of ``B`` points ``(B, 2)`` to the path polyline, ``(B,)`` metres.

        Exact point-to-segment distances, in one vectorised pass (memory is bounded by chunking
        the batch), e.g. for the end points of all DWA rollouts at once.
        """
        q = np.asarray(points, dtype=np.float64)
        flat = q.reshape(-1, 2)
        return self._project(flat)[1].reshape(q.shape[:-1])

    def lookahead_point(self, xy: NDArray[np.floating] | tuple[float, float],
                        lookahead_m: float) -> FloatArray:
        """The path point ``lookahead_m`` ahead of the robot's projection; updates the progress.

        The robot is projected onto the part of the path from the current progress on (within
        ``search_window_m`` if set); the progress becomes the larger of its old value and that
        projection, so it never decreases, and the returned point (at ``progress + lookahead_m``,
        clipped to the goal) never moves backwards along the path.

        Args:
            xy: robot position in metres.
            lookahead_m: look-ahead distance along the path, metres (>= 0).

        Returns:
            ``(2,)`` point on the path.
        """
        if not (math.isfinite(lookahead_m) and lookahead_m >= 0):
            raise ValueError(f"lookahead_m must be a finite number >= 0, got {lookahead_m}")
        q = np.asarray(xy, dtype=np.float64).reshape(1, 2)
        hi = math.inf if self._window is None else self._progress + self._window
        s, _, _ = self._project(q, self._progress, hi)
        self._progress = max(self._progress, min(float(s[0]), self.length_m))
        return self.point_at(self._progress + lookahead_m)


@numba.njit(cache=True)
def _point_at_kernel(pts: FloatArray, seg: FloatArray, seg_len: FloatArray, s_at: FloatArray,
                     s: FloatArray, out: FloatArray) -> None:
    # PathTracker.point_at: the segment holding each arc length, then along it.
    n = seg_len.shape[0]
    length = s_at[-1]
    for i in range(s.shape[0]):
        si = min(max(s[i], 0.0), length)
        k = min(max(np.searchsorted(s_at, si, side="right") - 1, 0), n - 1)
        t = (si - s_at[k]) / seg_len[k] if seg_len[k] > 0 else 0.0
        t = min(max(t, 0.0), 1.0)
        out[i, 0] = pts[k, 0] + t * seg[k, 0]
        out[i, 1] = pts[k, 1] + t * seg[k, 1]


@numba.njit(cache=True)
def _project_one(pts: FloatArray, seg: FloatArray, seg_len: FloatArray, s_at: FloatArray,
                 qx: float, qy: float, s_lo: float, s_hi: float
                 ) -> tuple[float, float, float, float]:
    # _project_kernel of one point, as a tuple (s, lateral, closest x, closest y).
    q = np.empty((1, 2))
    q[0, 0] = qx
    q[0, 1] = qy
    s_out = np.empty(1)
    d_out = np.empty(1)
    c_out = np.empty((1, 2))
    _project_kernel(pts, seg, seg_len, s_at, q, s_lo, s_hi, s_out, d_out, c_out)
    return s_out[0], d_out[0], c_out[0, 0], c_out[0, 1]


@numba.njit(cache=True)
def _project_kernel(pts: FloatArray, seg: FloatArray, seg_len: FloatArray, s_at: FloatArray,
                    q: FloatArray, s_lo: float, s_hi: float, s_out: FloatArray,
                    d_out: FloatArray, c_out: FloatArray) -> None:
    # PathTracker._project: the closest point of the segments overlapping [s_lo, s_hi] (the
    # last segment when none does), the earliest on ties.
    n = seg_len.shape[0]
    any_seg = False
    for k in range(n):
        if s_at[k + 1] >= s_lo and s_at[k] <= s_hi:
            any_seg = True
            break
    for i in range(q.shape[0]):
        qx = q[i, 0]
        qy = q[i, 1]
        best = np.inf
        bs = 0.0
        bx = 0.0
        by = 0.0
        for k in range(n):
            if any_seg:
                if not (s_at[k + 1] >= s_lo and s_at[k] <= s_hi):
                    continue
            elif k != n - 1:
                continue
            ln = seg_len[k]
            s0 = s_at[k]
            if ln > 0:
                t_lo = min(max((s_lo - s0) / ln, 0.0), 1.0)
                t_hi = min(max((s_hi - s0) / ln, 0.0), 1.0)
                ln2 = ln * ln
            else:
                t_lo = 0.0
                t_hi = 0.0
                ln2 = 1.0
            vx = seg[k, 0]
            vy = seg[k, 1]
            t = ((qx - pts[k, 0]) * vx + (qy - pts[k, 1]) * vy) / ln2
            t = min(max(t, t_lo), t_hi)
            cx = pts[k, 0] + t * vx
            cy = pts[k, 1] + t * vy
            ex = qx - cx
            ey = qy - cy
            d2 = ex * ex + ey * ey
            if d2 < best:
                best = d2
                bs = s0 + t * ln
                bx = cx
                by = cy
        s_out[i] = bs
        d_out[i] = math.sqrt(best)
        c_out[i, 0] = bx
        c_out[i, 1] = by
