"""Static obstacle shapes and moving obstacles with their motion models.

Static shapes are rasterised into occupancy grids (a cell is blocked when its centre lies inside
the shape). Moving obstacles are discs or axis-aligned squares whose centre follows a motion
model; every model answers ``position(t)`` and ``velocity(t)`` for an array of times at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numba
import numpy as np
from numpy.typing import NDArray

from fuzzydwa.errors import ConfigError
from fuzzydwa.world.grid import OccupancyGrid

__all__ = [
    "Rect",
    "Disc",
    "StaticShape",
    "rasterise",
    "ConstantVelocity",
    "BackAndForth",
    "WaypointLoop",
    "MotionModel",
    "DynamicObstacle",
    "shape_distance",
    "surface_distance",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Rect:
    """Axis-aligned rectangle ``[xmin, xmax] x [ymin, ymax]`` (m)."""

    xmin: float
    ymin: float
    xmax: float
    ymax: float

    def __post_init__(self) -> None:
        if not all(math.isfinite(v) for v in (self.xmin, self.ymin, self.xmax, self.ymax)):
            raise ConfigError("rectangle bounds must be finite", "rect")
        if self.xmax <= self.xmin or self.ymax <= self.ymin:
            raise ConfigError(f"rectangle needs xmax > xmin and ymax > ymin, got {self}", "rect")

    def contains(self, x: FloatArray, y: FloatArray) -> NDArray[np.bool_]:
        """Whether points lie inside (boundary included)."""
        return (x >= self.xmin) & (x <= self.xmax) & (y >= self.ymin) & (y <= self.ymax)


@dataclass(frozen=True)
class Disc:
    """Disc of centre ``(x, y)`` and ``radius`` (m)."""

    x: float
    y: float
    radius: float

    def __post_init__(self) -> None:
        if not all(math.isfinite(v) for v in (self.x, self.y, self.radius)) or self.radius <= 0:
            raise ConfigError(f"disc needs a finite centre and radius > 0, got {self}", "disc")

    def contains(self, x: FloatArray, y: FloatArray) -> NDArray[np.bool_]:
        """Whether points lie inside (boundary included)."""
        return (x - self.x) ** 2 + (y - self.y) ** 2 <= self.radius**2


StaticShape = Rect | Disc


def rasterise(grid: OccupancyGrid, shapes: list[StaticShape] | tuple[StaticShape, ...]
              ) -> NDArray[np.bool_]:
    """Cells of ``grid`` whose centre lies inside any of ``shapes`` (shape ``grid.shape``).

    A shape smaller than a cell still marks the cell that holds its centre, so no obstacle
    vanishes from a coarse grid.
    """
    h, w = grid.shape
    res = grid.resolution_m
    ox, oy = grid.origin_xy_m
    xs = ox + (np.arange(w) + 0.5) * res
    ys = oy + (np.arange(h) + 0.5) * res
    gx, gy = np.meshgrid(xs, ys)
    mask = np.zeros((h, w), dtype=bool)
    for s in shapes:
        mask |= s.contains(gx, gy)
        cx, cy = ((s.xmin + s.xmax) / 2, (s.ymin + s.ymax) / 2) if isinstance(s, Rect) else (s.x,
                                                                                             s.y)
        ix, iy = int(math.floor((cx - ox) / res)), int(math.floor((cy - oy) / res))
        if 0 <= ix < w and 0 <= iy < h:
            mask[iy, ix] = True
    return mask


def _as_xy(p: tuple[float, float] | list[float], where: str) -> FloatArray:
    a = np.asarray(p, dtype=float).reshape(-1)
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise ConfigError(f"expected a finite [x, y] point, got {p}", where)
    return a


@dataclass(frozen=True)
class ConstantVelocity:
    """Moves one way from ``start`` with constant ``velocity`` (m/s) forever."""

    start: tuple[float, float]
    velocity: tuple[float, float]

    def __post_init__(self) -> None:
        _as_xy(self.start, "constant_velocity.start")
        _as_xy(self.velocity, "constant_velocity.velocity")

    def position(self, t: FloatArray) -> FloatArray:
        """Centre at times ``t`` (shape ``t.shape + (2,)``)."""
        t = np.asarray(t, dtype=float)[..., None]
        return np.asarray(self.start) + np.asarray(self.velocity) * t

    def velocity_at(self, t: FloatArray) -> FloatArray:
        """Velocity at times ``t``."""
        t = np.asarray(t, dtype=float)
        return np.broadcast_to(np.asarray(self.velocity, dtype=float), t.shape + (2,)).copy()


def _validate_path(points: FloatArray, speed: float, where: str) -> FloatArray:
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2 or not np.all(np.isfinite(pts)):
        raise ConfigError("needs at least two finite [x, y] points", where)
    if np.all(np.hypot(*np.diff(pts, axis=0).T) == 0):
        raise ConfigError("points must not all coincide", where)
    if not math.isfinite(speed) or speed < 0:
        raise ConfigError(f"speed must be finite and >= 0, got {speed}", where)
    return pts


class _PolylineMotion:
    """A polyline walked at constant speed, cyclically or back and forth (shared by the two)."""

    def __init__(self, points: FloatArray, speed: float, phase_s: float, *, closed: bool,
                 pingpong: bool, where: str) -> None:
        pts = _validate_path(points, speed, where)
        self.speed = float(speed)
        self.phase_s = float(phase_s)
        self._pingpong = pingpong
        self._pts = np.vstack([pts, pts[:1]]) if closed else pts
        self._cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(self._pts, axis=0).T))])
        self._total = float(self._cum[-1])

    def _s_and_dir(self, t: FloatArray) -> tuple[FloatArray, FloatArray]:
        s = (np.asarray(t, dtype=float) + self.phase_s) * self.speed
        if self._pingpong:
            period = 2.0 * self._total
            u = np.mod(s, period)
            forward = u <= self._total
            return np.where(forward, u, period - u), np.where(forward, 1.0, -1.0)
        return np.mod(s, self._total), np.ones_like(s)

    def position(self, t: FloatArray) -> FloatArray:
        """Centre at times ``t`` (shape ``t.shape + (2,)``)."""
        s, _ = self._s_and_dir(t)
        x = np.interp(s, self._cum, self._pts[:, 0])
        y = np.interp(s, self._cum, self._pts[:, 1])
        return np.stack([x, y], axis=-1)

    def velocity_at(self, t: FloatArray) -> FloatArray:
        """Velocity at times ``t``."""
        s, direction = self._s_and_dir(t)
        idx = np.clip(np.searchsorted(self._cum, s, side="right") - 1, 0, len(self._cum) - 2)
        seg = self._pts[idx + 1] - self._pts[idx]
        n = np.hypot(seg[..., 0], seg[..., 1])[..., None]
        unit = np.divide(seg, n, out=np.zeros_like(seg), where=n > 0)
        return unit * (self.speed * direction)[..., None]


class BackAndForth(_PolylineMotion):
    """Shuttles between ``a`` and ``b`` at constant ``speed`` (m/s), starting ``phase_s`` in."""

    def __init__(self, a: tuple[float, float], b: tuple[float, float], speed: float,
                 phase_s: float = 0.0) -> None:
        super().__init__(np.array([a, b], dtype=float), speed, phase_s, closed=False,
                         pingpong=True, where="back_and_forth")
        self.a = (float(a[0]), float(a[1]))
        self.b = (float(b[0]), float(b[1]))

    def __repr__(self) -> str:
        return f"BackAndForth(a={self.a}, b={self.b}, speed={self.speed}, phase_s={self.phase_s})"


class WaypointLoop(_PolylineMotion):
    """Follows a closed loop through ``waypoints`` at constant ``speed`` (m/s)."""

    def __init__(self, waypoints: list[tuple[float, float]], speed: float,
                 phase_s: float = 0.0) -> None:
        super().__init__(np.asarray(waypoints, dtype=float), speed, phase_s, closed=True,
                         pingpong=False, where="waypoint_loop")
        self.waypoints = [(float(p[0]), float(p[1])) for p in waypoints]

    def __repr__(self) -> str:
        return f"WaypointLoop({self.waypoints}, speed={self.speed}, phase_s={self.phase_s})"


MotionModel = ConstantVelocity | BackAndForth | WaypointLoop


@dataclass(frozen=True)
class DynamicObstacle:
    """A moving disc or axis-aligned square.

    Attributes:
        shape: ``"disc"`` or ``"square"``.
        size_m: disc radius, or half the square's side (m).
        motion: where the centre is at each time.
        name: label for plots and records.
    """

    shape: Literal["disc", "square"]
    size_m: float
    motion: MotionModel
    name: str = "dynamic"

    def __post_init__(self) -> None:
        if self.shape not in ("disc", "square"):
            raise ConfigError(f"shape must be 'disc' or 'square', got {self.shape!r}", self.name)
        if not math.isfinite(self.size_m) or self.size_m <= 0:
            raise ConfigError(f"size_m must be > 0, got {self.size_m}", self.name)

    @property
    def is_square(self) -> bool:
        """True for squares."""
        return self.shape == "square"


@numba.njit(cache=True, inline="always")
def surface_distance(px: float, py: float, cx: float, cy: float, size: float,
                     is_square: bool) -> float:
    """Signed distance from one point to a disc or square surface (compiled; m).

    The scalar form of :func:`shape_distance`, shared by the planners' compiled kernels.
    """
    dx = abs(px - cx)
    dy = abs(py - cy)
    if is_square:
        qx = dx - size
        qy = dy - size
        ox = max(qx, 0.0)
        oy = max(qy, 0.0)
        return math.sqrt(ox * ox + oy * oy) + min(max(qx, qy), 0.0)
    return math.sqrt(dx * dx + dy * dy) - size


def shape_distance(px: FloatArray, py: FloatArray, cx: FloatArray, cy: FloatArray,
                   size: FloatArray, is_square: NDArray[np.bool_]) -> FloatArray:
    """Signed distance from points to disc or square surfaces (broadcasting; m).

    For squares the outside distance is exact; inside, it is minus the distance to the nearest
    edge.
    """
    dx = np.abs(px - cx)
    dy = np.abs(py - cy)
    disc = np.hypot(dx, dy) - size
    qx = dx - size
    qy = dy - size
    outside = np.hypot(np.maximum(qx, 0.0), np.maximum(qy, 0.0))
    inside = np.minimum(np.maximum(qx, qy), 0.0)
    return np.where(is_square, outside + inside, disc)
