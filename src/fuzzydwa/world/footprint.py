"""Robot footprints and their clearance: a disc, or a convex polygon, at a pose.

Every clearance in the project (the planners' rollouts and continuations, the simulator's
collision test, the fuzzy inputs) is the *footprint's* signed distance to the nearest obstacle
surface: positive apart, negative overlapping. One compiled function per obstacle kind,
:func:`static_clearance` (the known map's distance field) and :func:`moving_clearance` (a disc
or axis-aligned square obstacle), takes the footprint as plain arrays (:class:`Footprint`), so
the same code runs inside every kernel:

* **disc** (``kind 0``): centre distance minus the radius, exactly as before polygons existed
  (the arithmetic is unchanged, so disc results stay bit-identical);
* **convex polygon** (``kind 1``), vertices counter-clockwise in the body frame (x forward):
  against the map, the smallest field value over points along the outline (spacing
  :attr:`Footprint.spacing_m`) -- the outline's distance to the obstacles, exact up to half
  the spacing -- and, when that is below the polygon's inradius (only then can an obstacle lie
  inside it), the smallest negative value over interior points; against a moving disc, the
  exact signed distance from its centre to the polygon minus its radius; against a square,
  the exact distance between the two convex polygons (vertex to polygon both ways), or minus
  the smallest separating-axis overlap when they intersect.

Written by hand: shapely and friends are not callable from numba kernels, and the rollout
kernels evaluate thousands of poses per cycle.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numba
import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import RobotConfig
from fuzzydwa.errors import ConfigError
from fuzzydwa.world.grid import DistanceField, bilinear_at, bilinear_low_at, edge_distance
from fuzzydwa.world.obstacles import surface_distance

__all__ = ["Footprint", "disc_footprint", "polygon_footprint", "rectangle_footprint",
           "static_clearance", "moving_clearance", "static_reach", "moving_reach",
           "footprint_of", "nearest_moving_reach", "nearest_surface", "lookup_certificate",
           "grouped"]

FloatArray = NDArray[np.float64]

DISC = 0
POLYGON = 1


@dataclass(frozen=True, eq=False)
class Footprint:
    """A footprint as the compiled kernels take it.

    Attributes:
        kind: 0 disc, 1 convex polygon.
        radius_m: the disc's radius; for a polygon its circumradius about the body origin (the
            disc that contains it: used where a disc stands in, e.g. A* inflation).
        inradius_m: largest disc about the origin inside the footprint.
        vertices: ``(V, 2)`` counter-clockwise body-frame vertices (empty for a disc).
        outline: ``(M, 2)`` body-frame points along the outline, ``spacing_m`` apart.
        interior: ``(K, 2)`` body-frame interior points on a ``spacing_m`` grid.
        spacing_m: sample spacing of ``outline`` and ``interior``.
        outline_groups, interior_groups: the same points as the compiled kernels take them
            (:func:`grouped`): ``(N, 3)`` rows ``(x, y, distance)`` in groups of
            :data:`OUTLINE_GROUP` and :data:`INTERIOR_GROUP` points, each group's first row its
            representative (its ``distance``: the farthest member's from it), then the members,
            farthest first (their distance from the representative).
    """

    kind: int
    radius_m: float
    inradius_m: float
    vertices: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    outline: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    interior: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    spacing_m: float = 0.0
    outline_groups: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    interior_groups: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))

    @property
    def is_disc(self) -> bool:
        """Whether this is a disc."""
        return self.kind == DISC

    def at(self, pose: tuple[float, float, float]) -> FloatArray:
        """World-frame vertices ``(V, 2)`` at ``pose`` (a disc: 32 points on its circle)."""
        x, y, th = pose
        if self.is_disc:
            a = np.linspace(0.0, 2 * math.pi, 32, endpoint=False)
            return np.stack([x + self.radius_m * np.cos(a), y + self.radius_m * np.sin(a)], 1)
        c, s = math.cos(th), math.sin(th)
        v = self.vertices
        return np.stack([x + c * v[:, 0] - s * v[:, 1], y + s * v[:, 0] + c * v[:, 1]], 1)


def disc_footprint(radius_m: float) -> Footprint:
    """A disc of ``radius_m`` about the body origin."""
    r = float(radius_m)
    return Footprint(DISC, r, r)


def _cross(o: FloatArray, a: FloatArray, b: FloatArray) -> float:
    return float((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]))


def polygon_footprint(vertices: NDArray[np.floating] | Sequence[tuple[float, float]],
                      spacing_m: float = 0.02, where: str = "footprint") -> Footprint:
    """A convex polygon footprint from body-frame vertices (either winding).

    Raises:
        ConfigError: fewer than 3 vertices, non-finite values, a non-convex or degenerate
            polygon, or the body origin (the point the robot turns about) outside it.
    """
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 2 or len(v) < 3:
        raise ConfigError(f"a polygon needs at least 3 (x, y) vertices, got shape {v.shape}",
                          where)
    if not np.isfinite(v).all():
        raise ConfigError("polygon vertices must be finite", where)
    if not (math.isfinite(spacing_m) and spacing_m > 0):
        raise ConfigError(f"spacing_m must be > 0, got {spacing_m}", where)
    area = 0.5 * float(np.sum(v[:, 0] * np.roll(v[:, 1], -1) - np.roll(v[:, 0], -1) * v[:, 1]))
    if abs(area) < 1e-9:
        raise ConfigError("the polygon has no area", where)
    if area < 0:
        v = v[::-1].copy()
    n = len(v)
    for i in range(n):
        if _cross(v[i], v[(i + 1) % n], v[(i + 2) % n]) < -1e-12:
            raise ConfigError("the polygon must be convex", where)
    # signed distance of the origin to each edge (inside: positive)
    edges = np.roll(v, -1, axis=0) - v
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    inside = (edges[:, 0] * (0.0 - v[:, 1]) - edges[:, 1] * (0.0 - v[:, 0])) / lengths
    if inside.min() <= 0:
        raise ConfigError("the body origin (the turning centre) must lie inside the polygon",
                          where)
    outline = []
    for i in range(n):
        k = max(int(math.ceil(lengths[i] / spacing_m)), 1)
        t = np.arange(k) / k
        outline.append(v[i] + t[:, None] * edges[i])
    lo, hi = v.min(axis=0), v.max(axis=0)
    gx = np.arange(lo[0] + spacing_m / 2, hi[0], spacing_m)
    gy = np.arange(lo[1] + spacing_m / 2, hi[1], spacing_m)
    pts = np.stack(np.meshgrid(gx, gy, indexing="ij"), -1).reshape(-1, 2)
    inner = np.ones(len(pts), dtype=bool)
    for i in range(n):
        inner &= (edges[i, 0] * (pts[:, 1] - v[i, 1]) - edges[i, 1] * (pts[:, 0] - v[i, 0])) \
            >= 0
    ring = np.vstack(outline)
    body = pts[inner]
    return Footprint(POLYGON, float(np.hypot(v[:, 0], v[:, 1]).max()), float(inside.min()),
                     np.ascontiguousarray(v), np.ascontiguousarray(ring),
                     np.ascontiguousarray(body), float(spacing_m),
                     grouped(_runs(ring, OUTLINE_GROUP), OUTLINE_GROUP),
                     grouped(_tiles(body, spacing_m), INTERIOR_GROUP))


OUTLINE_GROUP = 12
"""Outline points per group of :func:`static_clearance`'s lookups (consecutive: 24 cm at the
default spacing; of 6, 8, 12 and 16, 12 gave the fastest Jackal-rectangle BARN cycle)."""

INTERIOR_GROUP = 16
"""Interior points per group (a 4 x 4 tile of the interior grid, where whole)."""

SKIP_TOLERANCE_M = 1e-9
"""What a group's bound must clear by before its lookups are skipped (m): far above the
rounding of a bilinear lookup (about 1e-14 m here), far below any clearance that matters."""


def _runs(ring: FloatArray, size: int) -> list[FloatArray]:
    """The outline's consecutive runs of ``size`` points."""
    return [ring[i:i + size] for i in range(0, len(ring), size)]


def _tiles(body: FloatArray, spacing_m: float) -> list[FloatArray]:
    """The interior grid's points by 4 x 4 tiles of its cells."""
    if not len(body):
        return []
    key = np.floor((body - body.min(axis=0)) / (4.0 * spacing_m) + 1e-6).astype(np.int64)
    order = np.lexsort((key[:, 1], key[:, 0]))
    out: list[FloatArray] = []
    start = 0
    for i in range(1, len(order) + 1):
        if i == len(order) or (key[order[i]] != key[order[start]]).any():
            out.append(body[order[start:i]])
            start = i
    return out


def grouped(groups: Sequence[FloatArray], size: int) -> FloatArray:
    """Groups of points as :func:`static_clearance` takes them: ``(N, 3)`` rows.

    Each group becomes ``size`` rows ``(x, y, distance)``: first its point nearest the group's
    centroid (the representative; ``distance`` the largest from it to a member), then the
    others, farthest from it first (``distance`` theirs), a short group padded with copies of
    its last point (a point looked up twice cannot change a minimum). A larger group is split.
    """
    rows: list[FloatArray] = []
    for g in groups:
        for k in range(0, len(g), size):
            part = np.asarray(g[k:k + size], dtype=np.float64)
            rep = int(np.argmin(np.hypot(*(part - part.mean(axis=0)).T)))
            part = np.vstack([part[rep], np.delete(part, rep, axis=0)])
            if len(part) < size:
                part = np.vstack([part, np.repeat(part[-1:], size - len(part), axis=0)])
            dist = np.hypot(*(part - part[0]).T)
            order = np.concatenate([[0], 1 + np.argsort(-dist[1:], kind="stable")])
            block = np.zeros((size, 3))
            block[:, :2] = part[order]
            block[:, 2] = dist[order]
            block[0, 2] = float(dist.max())
            rows.append(block)
    if not rows:
        return np.zeros((0, 3))
    return np.ascontiguousarray(np.vstack(rows))


def rectangle_footprint(length_m: float, width_m: float, *, offset_m: float = 0.0,
                        spacing_m: float = 0.02) -> Footprint:
    """A ``length x width`` rectangle, centred ``offset_m`` ahead of the body origin."""
    if not (length_m > 0 and width_m > 0):
        raise ConfigError(f"length and width must be > 0, got {length_m} x {width_m}",
                          "footprint")
    hl, hw = 0.5 * float(length_m), 0.5 * float(width_m)
    o = float(offset_m)
    return polygon_footprint([(o - hl, -hw), (o + hl, -hw), (o + hl, hw), (o - hl, hw)],
                             spacing_m)


# -- compiled clearance ----------------------------------------------------------------------

@numba.njit(cache=True, inline="always")
def static_clearance(field: FloatArray, ox: float, oy: float, res: float, x: float, y: float,
                     th: float, kind: int, radius: float, inradius: float, outline: FloatArray,
                     interior: FloatArray, lip: float, clamp: float) -> float:
    """Footprint clearance to the map of ``field`` at pose ``(x, y, th)`` (m, signed).

    A polygon's value is the smallest lookup over its outline points and, when that is below
    the inradius, the smallest negative one over its interior points. ``outline`` and
    ``interior`` are :attr:`Footprint.outline_groups` and :attr:`Footprint.interior_groups`.
    With a Lipschitz certificate of the field (``lip`` per metre for its interpolant clamped
    at ``clamp``, :meth:`~fuzzydwa.world.grid.DistanceField.certificate`; ``inf``: none) a
    group's other points are not looked up when its representative shows that none of them
    can lower the result: the value is the same float either way, only found with fewer
    lookups (a group near no obstacle costs one lookup instead of 8 or 16).
    """
    if kind == DISC:
        return bilinear_at(field, ox, oy, res, x, y) - radius
    c = math.cos(th)
    s = math.sin(th)
    skip = lip < np.inf
    m = np.inf
    n_out = outline.shape[0]
    for r in range(0, n_out, OUTLINE_GROUP):  # the representatives first: a low bar early
        bx = outline[r, 0]
        by = outline[r, 1]
        d = bilinear_at(field, ox, oy, res, x + c * bx - s * by, y + s * bx + c * by)
        if d < m:
            m = d
    for r in range(0, n_out, OUTLINE_GROUP):
        # A member at distance e from the representative is looked up unless lip * e < bar:
        # then its value is above the smallest so far.
        bar = -np.inf
        low = 0.0
        bounded = False
        if skip:
            bx = outline[r, 0]
            by = outline[r, 1]
            px = x + c * bx - s * by
            py = y + s * bx + c * by
            if edge_distance(field, ox, oy, res, px, py) > outline[r, 2]:
                _, low = bilinear_low_at(field, ox, oy, res, px, py, clamp)
                low -= SKIP_TOLERANCE_M
                bounded = True
                bar = low - m
        for i in range(r + 1, r + OUTLINE_GROUP):
            if lip * outline[i, 2] < bar:
                break  # the members left are nearer the representative: all above too
            bx = outline[i, 0]
            by = outline[i, 1]
            d = bilinear_at(field, ox, oy, res, x + c * bx - s * by, y + s * bx + c * by)
            if d < m:
                m = d
                if bounded:
                    bar = low - m
    if m < inradius:
        for r in range(0, interior.shape[0], INTERIOR_GROUP):
            bx = interior[r, 0]
            by = interior[r, 1]
            px = x + c * bx - s * by
            py = y + s * bx + c * by
            d, low = bilinear_low_at(field, ox, oy, res, px, py, clamp)
            if d < 0.0 and d < m:
                m = d
            bar = -np.inf  # as for the outline, against the smaller of the result and 0
            bounded = False
            if skip and edge_distance(field, ox, oy, res, px, py) > interior[r, 2]:
                low -= SKIP_TOLERANCE_M
                bounded = True
                bar = low - min(m, 0.0)
            for i in range(r + 1, r + INTERIOR_GROUP):
                if lip * interior[i, 2] < bar:
                    break
                bx = interior[i, 0]
                by = interior[i, 1]
                d = bilinear_at(field, ox, oy, res, x + c * bx - s * by, y + s * bx + c * by)
                if d < 0.0 and d < m:
                    m = d
                    if bounded:
                        bar = low - m
    return m


@numba.njit(cache=True, inline="always")
def static_reach(field: FloatArray, ox: float, oy: float, res: float, x: float, y: float,
                 th: float, kind: int, radius: float, inradius: float, outline: FloatArray,
                 interior: FloatArray, lip: float, clamp: float) -> float:
    """:func:`static_clearance` plus the radius.

    For a disc exactly the field value at the centre, so kernels that subtract the radius
    themselves keep their arithmetic (and their results) unchanged.
    """
    if kind == DISC:
        return bilinear_at(field, ox, oy, res, x, y)
    return static_clearance(field, ox, oy, res, x, y, th, kind, radius, inradius, outline,
                            interior, lip, clamp) + radius


@numba.njit(cache=True, inline="always")
def _point_polygon(px: float, py: float, vx: FloatArray, vy: FloatArray) -> float:
    """Signed distance from a point to a convex CCW polygon given by vertex arrays."""
    n = vx.shape[0]
    best = np.inf
    inside = True
    for i in range(n):
        ax = vx[i]
        ay = vy[i]
        bx = vx[(i + 1) % n]
        by = vy[(i + 1) % n]
        ex = bx - ax
        ey = by - ay
        if ex * (py - ay) - ey * (px - ax) < 0.0:
            inside = False
        ll = ex * ex + ey * ey
        t = ((px - ax) * ex + (py - ay) * ey) / ll if ll > 0 else 0.0
        t = min(max(t, 0.0), 1.0)
        dx = px - (ax + t * ex)
        dy = py - (ay + t * ey)
        d = math.sqrt(dx * dx + dy * dy)
        if d < best:
            best = d
    return -best if inside else best


@numba.njit(cache=True, inline="always")
def moving_reach(x: float, y: float, th: float, cx: float, cy: float, size: float,
                 is_square: bool, kind: int, radius: float, vertices: FloatArray) -> float:
    """:func:`moving_clearance` plus the radius (for a disc the centre's surface distance)."""
    if kind == DISC:
        return surface_distance(x, y, cx, cy, size, is_square)
    return moving_clearance(x, y, th, cx, cy, size, is_square, kind, radius, vertices) + radius


@numba.njit(cache=True, inline="always")
def moving_clearance(x: float, y: float, th: float, cx: float, cy: float, size: float,
                     is_square: bool, kind: int, radius: float, vertices: FloatArray) -> float:
    """Footprint clearance at pose ``(x, y, th)`` to one disc or axis-aligned square (m)."""
    if kind == DISC:
        return surface_distance(x, y, cx, cy, size, is_square) - radius
    c = math.cos(th)
    s = math.sin(th)
    n = vertices.shape[0]
    vx = np.empty(n)
    vy = np.empty(n)
    for i in range(n):
        vx[i] = x + c * vertices[i, 0] - s * vertices[i, 1]
        vy[i] = y + s * vertices[i, 0] + c * vertices[i, 1]
    if not is_square:
        return _point_polygon(cx, cy, vx, vy) - size
    # square: corners counter-clockwise
    qx = np.empty(4)
    qy = np.empty(4)
    qx[0] = cx - size
    qy[0] = cy - size
    qx[1] = cx + size
    qy[1] = cy - size
    qx[2] = cx + size
    qy[2] = cy + size
    qx[3] = cx - size
    qy[3] = cy + size
    # separating axes: the polygon's edge normals and the square's two axes
    overlap = np.inf
    separated = False
    for k in range(n + 2):
        if k < n:
            ax = vy[(k + 1) % n] - vy[k]
            ay = -(vx[(k + 1) % n] - vx[k])
            ll = math.sqrt(ax * ax + ay * ay)
            ax /= ll
            ay /= ll
        elif k == n:
            ax = 1.0
            ay = 0.0
        else:
            ax = 0.0
            ay = 1.0
        p_lo = np.inf
        p_hi = -np.inf
        for i in range(n):
            p = vx[i] * ax + vy[i] * ay
            p_lo = min(p_lo, p)
            p_hi = max(p_hi, p)
        q_lo = np.inf
        q_hi = -np.inf
        for i in range(4):
            q = qx[i] * ax + qy[i] * ay
            q_lo = min(q_lo, q)
            q_hi = max(q_hi, q)
        o = min(p_hi, q_hi) - max(p_lo, q_lo)
        if o <= 0.0:
            separated = True
            break
        overlap = min(overlap, o)
    if not separated:
        return -overlap
    best = np.inf
    for i in range(n):
        d = surface_distance(vx[i], vy[i], cx, cy, size, True)
        best = min(best, d)
    for i in range(4):
        d = _point_polygon(qx[i], qy[i], vx, vy)
        best = min(best, d)
    return best


@numba.njit(cache=True, inline="always")
def nearest_surface(x: float, y: float, obs_xy: FloatArray, j: int, obs_size: FloatArray,
                    obs_square: NDArray[np.bool_]) -> float:
    """Distance from a point to the nearest moving-obstacle surface at prediction step ``j``.

    Infinite without obstacles: the disc footprint's reach, used by the disc fast paths.
    """
    d = np.inf
    for q in range(obs_xy.shape[0]):
        e = surface_distance(x, y, obs_xy[q, j, 0], obs_xy[q, j, 1], obs_size[q], obs_square[q])
        if e < d:
            d = e
    return d


@numba.njit(cache=True, inline="always")
def nearest_moving_reach(x: float, y: float, th: float, obs_xy: FloatArray, j: int,
                     obs_size: FloatArray, obs_square: NDArray[np.bool_], kind: int,
                     radius: float, vertices: FloatArray) -> float:
    """Footprint reach to the nearest moving obstacle at prediction step ``j``.

    The footprint's clearance plus the radius (for a disc, the centre's distance to the nearest
    surface). Infinite without obstacles; shared by the rollout and the continuation kernels.
    """
    d = np.inf
    for q in range(obs_xy.shape[0]):
        e = moving_reach(x, y, th, obs_xy[q, j, 0], obs_xy[q, j, 1], obs_size[q],
                         obs_square[q], kind, radius, vertices)
        if e < d:
            d = e
    return d



def lookup_certificate(field: DistanceField, fp: Footprint) -> tuple[float, float]:
    """``(lip, clamp)`` for :func:`static_clearance` of ``fp`` on ``field``.

    The field's interpolant clamped at the footprint's circumradius plus 1 m changes by at
    most ``lip`` per metre (:meth:`DistanceField.certificate`); a disc takes none (``inf``).
    """
    if fp.is_disc:
        return math.inf, math.inf
    clamp = float(fp.radius_m) + 1.0
    step, _ = field.certificate(clamp)
    return max(math.sqrt(2.0) * step / field.resolution_m * (1.0 + 1e-9), 1e-300), clamp


def footprint_of(robot: RobotConfig) -> Footprint:
    """The footprint of ``robot``: its polygon, or the disc of ``radius_m`` (memoised)."""
    return _footprint(robot.footprint, float(robot.radius_m))


@functools.lru_cache(maxsize=64)
def _footprint(vertices: tuple[tuple[float, float], ...] | None, radius_m: float) -> Footprint:
    if vertices is not None:
        return polygon_footprint(vertices, where="robot.footprint")
    return disc_footprint(radius_m)
