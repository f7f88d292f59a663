"""A local costmap from 2-D lidar scans, in the style of ROS costmap_2d's obstacle layer.

Each scan marks the cells its returns fall in and clears, by ray tracing, the cells its beams
passed through (ROS costmap_2d, obstacle layer: wiki.ros.org/costmap_2d/hydro/obstacles). The
marks are merged with the known static map into an :class:`~fuzzydwa.world.grid.OccupancyGrid`
on the known map's geometry; the planners take their clearance from its distance field, as
they do from the known map. A cell holds a hit counter and the time of its last hit:

* **marking**: a return within ``obstacle_max_m`` of the sensor counts one hit for its cell (one
  per scan however many beams land there); a cell is marked while its count is at least
  ``hit_threshold``. Returns explained by tracked moving obstacles can be left out
  (``exclude_mask``; ``mark_moving`` marks them anyway).
* **clearing** (``clearing``): every beam, with or without a return, takes one hit off the
  count of the cells it crossed within ``raytrace_max_m`` of the sensor (once a scan). The
  count is capped at ``hit_threshold - 1 + clear_scans``: with ``clear_scans`` 1 (the default)
  one crossing unmarks a cell, as ROS's clearing does; 2 adds hysteresis against stray
  crossings. As in ROS a scan's clearing comes before its marking, so a cell hit in this scan
  stays marked.
* **persistence**: a marked cell that no beam hits for more than ``persistence_s`` is unmarked
  (``inf``: it stays until a beam clears it).
* **known map**: cells occupied in the known map start occupied and never expire; with
  ``keep_known`` (the default) no beam clears them either.

Grazing beams. A beam that meets a wall at a shallow angle runs, before its endpoint, through
cells of the wall it is about to hit: a wall cell holds obstacle only in part, and the beam
passes its free part. Cleared, those cells would make a wall seen side-on flicker or vanish
(the classic obstacle-layer problem; Nav2 excludes the endpoint's own cell from the ray,
github.com/ros-navigation/navigation2/pull/5697, which does not cover the cells before it).
Here a beam with a return does not clear the endpoint's cell nor the *surface run* before it:
the run of cells, ending at the endpoint, that hold obstacle evidence (occupied, a hit
counted, or hit in this scan) is the surface the beam hit, whatever the angle. The run may
skip up to two cells without evidence (``_RUN_GAP``: a face seen side-on is marked sparsely,
its returns landing cells apart); three in a row end it, and everything the beam crossed
before them is cleared. So a moving obstacle's old cells are cleared by beams that pass them
and go on through free space to something farther, and a wall is not erased by beams grazing
it. The run cells are also kept from the other beams of the same scan, so the result does not
depend on the beams' order. What it costs: a marked cell within two cells of the surface a beam
hits is not cleared by that beam; beams from elsewhere, or ``persistence_s``, clear it. What it
does not cover: a beam that passes through the free part of a cell a face or a corner lies in
and goes on (past a corner, or threading along a face) clears that cell; it comes back with
the next return in it. ``clear_scans`` 2 halves that flicker (measured in
``benchmarks/bench_costmap.py``); a lidar simulated on the same grid has no such partial cells.

Returns exactly on a cell edge (a lidar simulated on a grid, a wall along a cell edge) mark
the cell behind the face they hit, whichever side the beam came from: each return's cell is
taken a millionth of a cell beyond it along its beam.

The grid is refreshed when the set of occupied cells changes: cells only added reuse
:meth:`OccupancyGrid.with_cells_occupied` (the distance field updated around them, the common
case); cleared cells update the field in a window around the changed cells
(:func:`field_with_changes`), exact wherever the clearance is below ``exact_within_m``, which
is the promise the project's incremental update makes for added cells.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, TypeVar

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from fuzzydwa.config import validate_values
from fuzzydwa.errors import ConfigError
from fuzzydwa.world.grid import DistanceField, OccupancyGrid, _clamped_step

__all__ = [
    "ScanView",
    "CostmapConfig",
    "LocalCostmap",
    "field_with_changes",
    "inflation_costs",
    "DEFAULT_EXACT_WITHIN_M",
    "LETHAL_OBSTACLE",
    "INSCRIBED_INFLATED_OBSTACLE",
]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]
IntArray = NDArray[np.int64]
_Array = TypeVar("_Array", bound=NDArray[Any])

LETHAL_OBSTACLE = 254
"""ROS costmap_2d's cost of an occupied cell."""
INSCRIBED_INFLATED_OBSTACLE = 253
"""ROS costmap_2d's cost of a cell within the inscribed radius of an obstacle."""

DEFAULT_EXACT_WITHIN_M = 3.5
"""Default range (m) below which the costmap's distance field is kept exact.

The simulator keeps its known map exact to ``max(clearance_cap_m, 3) + radius_m`` (3.3 m for
the paper's robot, 3.25 m for the Jackal); pass that as ``exact_within_m`` to match it.
"""

_MAX_COUNT = 1_000_000


def _real(value: object) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(
        value, bool | np.bool_)


@dataclass(frozen=True)
class CostmapConfig:
    """How scans mark and clear the local costmap (ROS obstacle-layer parameters in brackets).

    Attributes:
        hit_threshold: hits (at most one per scan) a cell needs, with no beam clearing it in
            between, to be marked; 1 marks on the first return, 2 ignores a single stray one.
        clear_scans: how many scans whose beams cross a marked cell, with no hit in between,
            unmark a cell that was hit in that many scans or more. Each scan that crosses a
            cell takes one hit off its count, which is capped at
            ``hit_threshold - 1 + clear_scans``; the cell is marked while the count is at
            least ``hit_threshold``. 1 (the default) clears on the first crossing, as ROS
            does; 2 keeps a cell that is hit in most scans through one stray crossing (a
            beam through the free part of a cell a wall's face lies in), at the price of one
            more scan to clear a long-standing obstacle that has gone.
        persistence_s: how long (s) a marked cell stays without a new hit when no beam clears
            it; ``inf`` keeps it until cleared (ROS keeps marks until cleared). With the
            scan's view given to :meth:`LocalCostmap.update`, only for the cells that scan
            could see.
        hidden_persistence_s: how long (s) a marked cell that the scan could not see (outside
            its field of view, beyond its range, or behind a nearer return: no beam could hit
            it) stays without a new hit; ``inf`` (the default) until a beam clears it. A mark
            is forgotten for not being hit again only where it would have been hit.
        clearing: whether beams clear the cells they pass through (``clearing``).
        raytrace_max_m: beams clear cells up to this distance from the sensor (m)
            (``raytrace_range``).
        obstacle_max_m: returns farther than this from the sensor mark nothing (m)
            (``obstacle_range``); they still clear along their beam.
        mark_moving: whether returns flagged by ``exclude_mask`` (explained by tracked moving
            obstacles) are marked all the same; by default they are not (they still clear).
        keep_known: cells occupied in the known static map are never cleared.
        mark_beyond_m: each return's cell is the one this far beyond it along its beam (m; at
            most half a cell is used), for returns placed off the surface they hit. A return
            lies on an obstacle's surface, so the obstacle is beyond it; a return placed a
            centimetre short of a face (a pose that has drifted since, a range error) marks
            the free cell in front of it, which on a coarse grid narrows a gap by a whole
            cell. What it costs: a face lying within this distance of a cell's far edge is
            marked in the next cell, this much farther than it is. 0 (the default): the
            cell the return falls in, as ROS's obstacle layer marks.
    """

    hit_threshold: int = 1
    clear_scans: int = 1
    persistence_s: float = math.inf
    hidden_persistence_s: float = math.inf
    clearing: bool = True
    raytrace_max_m: float = 6.0
    obstacle_max_m: float = 5.0
    mark_moving: bool = False
    keep_known: bool = True
    mark_beyond_m: float = 0.0

    @property
    def max_hits(self) -> int:
        """The cap on a cell's hit count: ``hit_threshold - 1 + clear_scans``."""
        return self.hit_threshold - 1 + self.clear_scans

    def __post_init__(self) -> None:
        where = "costmap"
        for name in ("clearing", "mark_moving", "keep_known"):
            value = getattr(self, name)
            if not isinstance(value, bool | np.bool_):
                raise ConfigError(f"{name} must be true or false, got {value!r}", where, name)
            object.__setattr__(self, name, bool(value))
        for name in ("hit_threshold", "clear_scans"):
            h = getattr(self, name)
            if not _real(h) or not float(h).is_integer() or not 1 <= h <= _MAX_COUNT:
                raise ConfigError(f"{name} must be a whole number from 1 to {_MAX_COUNT:,}, "
                                  f"got {h!r}", where, name)
            object.__setattr__(self, name, int(h))
        for name in ("persistence_s", "hidden_persistence_s"):
            p = getattr(self, name)
            if not _real(p) or math.isnan(p) or p < 0:
                raise ConfigError(f"{name} must be >= 0 seconds (inf: until cleared), "
                                  f"got {p!r}", where, name)
            object.__setattr__(self, name, float(p))
        for name in ("raytrace_max_m", "obstacle_max_m"):
            value = getattr(self, name)
            if not _real(value):
                raise ConfigError(f"{name} must be a number of metres, got {value!r}", where,
                                  name)
            object.__setattr__(self, name, float(value))
        if not _real(self.mark_beyond_m):
            raise ConfigError(f"mark_beyond_m must be a number of metres, got "
                              f"{self.mark_beyond_m!r}", where, "mark_beyond_m")
        object.__setattr__(self, "mark_beyond_m", float(self.mark_beyond_m))
        validate_values({"raytrace_max_m": self.raytrace_max_m,
                         "obstacle_max_m": self.obstacle_max_m,
                         "mark_beyond_m": self.mark_beyond_m}, where,
                        positive=("raytrace_max_m", "obstacle_max_m"),
                        non_negative=("mark_beyond_m",))


@dataclass(frozen=True)
class ScanView:
    """What one scan could see, for :meth:`LocalCostmap.update`.

    Attributes:
        angle_min_rad: the direction of its first beam, world frame (rad).
        angle_increment_rad: the angle from one beam to the next (rad, > 0).
        reach_m: ``(N,)`` how far each beam reached from the sensor (m): its return's range,
            or the range it cleared to without one (0 for a beam that read nothing).
        full_turn: the beams cover 360 degrees (the last one is next to the first).
    """

    angle_min_rad: float
    angle_increment_rad: float
    reach_m: FloatArray
    full_turn: bool = False


class LocalCostmap:
    """Obstacle marks from lidar scans, merged with the known map into an occupancy grid.

    Args:
        known: the known static map; the costmap has its cells (shape, resolution, origin).
            When the map is unknown, an all-free grid of the area (:meth:`empty`).
        config: marking and clearing parameters; defaults when None.
        exact_within_m: the merged grid's distance field is exact wherever the clearance is
            below this (m); larger values are only known to be at least this. Use the
            largest clearance a planner reads (see :data:`DEFAULT_EXACT_WITHIN_M`).

    Raises:
        ConfigError: ``exact_within_m`` is not a positive finite number.
    """

    def __init__(self, known: OccupancyGrid, config: CostmapConfig | None = None, *,
                 exact_within_m: float = DEFAULT_EXACT_WITHIN_M) -> None:
        validate_values({"exact_within_m": exact_within_m}, "costmap",
                        positive=("exact_within_m",))
        self.known = known
        """The known static map."""
        self.config = config if config is not None else CostmapConfig()
        self.exact_within_m = float(exact_within_m)
        h, w = known.shape
        n = h * w
        self._shape = (h, w)
        self._known_flat = np.ascontiguousarray(known.occupied).reshape(-1)
        self._occ = np.empty(n, dtype=np.bool_)  # merged occupancy, flat (iy * w + ix)
        self._static = np.empty(n, dtype=np.bool_)  # known cells no beam has cleared
        self._hits = np.empty(n, dtype=np.int32)
        self._last = np.empty(n, dtype=np.float64)  # time of the last hit (+inf: static)
        self._keep = np.zeros(n, dtype=np.int64)  # scan stamp: not cleared by this scan
        self._cand = np.zeros(n, dtype=np.int64)  # scan stamp: listed for clearing
        self._cand_buf = np.empty(n, dtype=np.int64)
        self._removed_buf = np.empty(n, dtype=np.int64)
        self._pend = np.empty(w + h + 4, dtype=np.int64)  # a beam's evidence cells held back
        self._pend_t = np.empty(w + h + 4, dtype=np.float64)
        self._scan = 0
        self._grid = known
        self._version = 0
        self._costs: dict[tuple[float, float, float], NDArray[np.uint8]] = {}
        self.reset()

    @classmethod
    def empty(cls, shape: tuple[int, int], resolution_m: float,
              origin_xy_m: tuple[float, float] = (0.0, 0.0),
              config: CostmapConfig | None = None, *,
              exact_within_m: float = DEFAULT_EXACT_WITHIN_M) -> LocalCostmap:
        """A costmap over an unknown area: an all-free known map of ``shape`` ``(H, W)``."""
        free = OccupancyGrid(np.zeros(shape, dtype=bool), resolution_m, origin_xy_m,
                             "<unknown map>")
        return cls(free, config, exact_within_m=exact_within_m)

    def reset(self) -> None:
        """Forget every scan: the grid is the known map again (a change: the version increases)."""
        changed = self._grid is not self.known
        self._occ[:] = self._known_flat
        self._static[:] = self._known_flat
        self._hits[:] = 0
        self._hits[self._known_flat] = self.config.max_hits
        self._last[:] = -np.inf
        self._last[self._known_flat] = np.inf
        self._oldest = np.inf  # the oldest last hit of a marked cell (expiry sweep due)
        self._grid = self.known
        if changed:
            self._version += 1
            self._costs.clear()

    # -- results ------------------------------------------------------------------------------
    @property
    def grid(self) -> OccupancyGrid:
        """The merged map: the known map's occupied cells and the marked ones."""
        return self._grid

    @property
    def version(self) -> int:
        """Increases by one with each update that changes the set of occupied cells."""
        return self._version

    @property
    def marked_cells(self) -> IntArray:
        """Cells ``(N, 2)`` as ``(ix, iy)`` marked by scans (occupied, not from the known map)."""
        flat = np.flatnonzero(self._occ & ~self._static)
        w = self._shape[1]
        return np.stack([flat % w, flat // w], axis=1).astype(np.int64)

    # -- scans --------------------------------------------------------------------------------
    def update(self, t: float, sensor_xy: ArrayLike, hit_points: ArrayLike,
               free_endpoints: ArrayLike | None = None,
               exclude_mask: ArrayLike | None = None, view: ScanView | None = None) -> bool:
        """Mark and clear with one scan taken at time ``t`` (s; times should not decrease).

        Args:
            t: the scan's time (s), for persistence.
            sensor_xy: ``(2,)`` the sensor's position, world frame (m).
            hit_points: ``(M, 2)`` the returns, world frame (m), all of them (those beyond
                ``obstacle_max_m`` still clear); non-finite rows are skipped.
            free_endpoints: ``(F, 2)`` for beams without a return, the point at the sensor's
                range along each (m): they clear up to it (and ``raytrace_max_m``).
            exclude_mask: ``(M,)`` True for returns explained by tracked moving obstacles:
                they clear along their beam but mark nothing (unless ``mark_moving``).
            view: what the scan could see (its beams' directions and how far each reached):
                marks outside it are kept for ``hidden_persistence_s``. None: every mark
                counts as seen (``persistence_s`` for all).

        Returns:
            Whether the set of occupied cells changed (then :attr:`grid` is a new grid and
            :attr:`version` increased).

        Raises:
            ValueError: ``t`` or the sensor position is not finite, or an array has the wrong
                shape.
        """
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f"scan time must be finite, got {t}")
        s = np.asarray(sensor_xy, dtype=np.float64).reshape(-1)
        if s.shape != (2,) or not np.isfinite(s).all():
            raise ValueError(f"sensor_xy must be 2 finite numbers, got {sensor_xy!r}")
        pts = _points(hit_points, "hit_points")
        free = _points(() if free_endpoints is None else free_endpoints, "free_endpoints")
        cfg = self.config
        excl = _readonly(np.zeros(0, dtype=np.bool_))
        if exclude_mask is not None:
            mask = np.ascontiguousarray(exclude_mask, dtype=np.bool_).reshape(-1)
            if mask.shape[0] != pts.shape[0]:
                raise ValueError(f"exclude_mask has {mask.shape[0]} entries for "
                                 f"{pts.shape[0]} hit points")
            if not cfg.mark_moving:
                excl = _readonly(mask)
        if pts.shape[0] == 0 and free.shape[0] == 0 and not t - self._oldest > cfg.persistence_s:
            return False
        self._scan += 1
        grid = self.known
        h, w = self._shape
        if view is None:
            a0, inc, reach, full = 0.0, 1.0, _NO_VIEW, False
        else:
            a0, inc, full = view.angle_min_rad, view.angle_increment_rad, view.full_turn
            reach = np.ascontiguousarray(view.reach_m, dtype=np.float64).reshape(-1)
            if not (math.isfinite(a0) and math.isfinite(inc) and inc > 0):
                raise ValueError(f"view needs a finite first angle and a positive increment, "
                                 f"got {a0!r} and {inc!r}")
        n_added, n_removed, self._oldest = _update_kernel(
            self._occ, self._static, self._hits, self._last, self._keep, self._cand,
            self._scan, h, w, grid.origin_xy_m[0], grid.origin_xy_m[1], grid.resolution_m,
            float(s[0]), float(s[1]), pts, excl, free, t, cfg.hit_threshold, cfg.max_hits,
            cfg.persistence_s, cfg.clearing, cfg.keep_known, cfg.raytrace_max_m,
            cfg.obstacle_max_m, self._oldest, _RUN_GAP, self._pend, self._pend_t,
            self._cand_buf, self._removed_buf, float(a0), float(inc), reach, bool(full),
            cfg.hidden_persistence_s, _nudge_cells(cfg.mark_beyond_m, grid.resolution_m))
        if n_added == 0 and n_removed == 0:
            return False
        self._refresh(self._cand_buf[:n_added], self._removed_buf[:n_removed])
        return True

    def _refresh(self, added: IntArray, removed: IntArray) -> None:
        """The new merged grid after ``added`` and ``removed`` cells (flat indices)."""
        w = self._shape[1]
        old = self._grid
        if len(removed) == 0:
            cells = np.stack([added % w, added // w], axis=1)
            self._grid = old.with_cells_occupied(cells, exact_within_m=self.exact_within_m)
        else:
            new = old.with_occupied(self._occ.reshape(self._shape).copy())
            field = old._dist  # the field, when it was ever needed: updated, else left lazy
            if field is not None:
                flat = np.concatenate([added, removed])
                object.__setattr__(new, "_dist", field_with_changes(
                    field, new.occupied, np.stack([flat % w, flat // w], axis=1),
                    self.exact_within_m))
            self._grid = new
        self._version += 1
        self._costs.clear()

    # -- costs --------------------------------------------------------------------------------
    def inflated_cost(self, inscribed_m: float, inflation_radius_m: float,
                      cost_scaling_factor: float) -> NDArray[np.uint8]:
        """ROS costmap_2d inflation-layer costs of the merged grid, ``(H, W)`` uint8, read-only.

        As the inflation layer computes them (wiki.ros.org/costmap_2d/hydro/inflation;
        ``InflationLayer::computeCost``), from the distance ``d`` between a cell's centre and
        the centre of the nearest occupied cell: 254 (``LETHAL_OBSTACLE``) on occupied
        cells, 253 (``INSCRIBED_INFLATED_OBSTACLE``) where ``d <= inscribed_m``, else
        ``int(252 * exp(-cost_scaling_factor * (d - inscribed_m)))`` where
        ``d <= inflation_radius_m``, and 0 (free) beyond. ``d`` comes from the grid's distance
        field: its clearance to the obstacle *surface* plus half a cell, so it is exact below
        ``exact_within_m`` (an ``inflation_radius_m`` beyond that may see overestimates near
        its edge). Comparisons allow 1e-9 m of rounding. ROS rounds the inflation radius up
        to whole cells (``cellDistance``); here it is taken as given.

        Args:
            inscribed_m: the robot's inscribed radius (m), >= 0.
            inflation_radius_m: how far costs spread from obstacles (m), >= 0.
            cost_scaling_factor: the exponential decay rate (1/m), >= 0 (ROS default 10).

        Raises:
            ConfigError: a value is negative or not finite.
        """
        validate_values({"inscribed_m": inscribed_m, "inflation_radius_m": inflation_radius_m,
                         "cost_scaling_factor": cost_scaling_factor}, "costmap inflation",
                        non_negative=("inscribed_m", "inflation_radius_m",
                                      "cost_scaling_factor"))
        key = (float(inscribed_m), float(inflation_radius_m), float(cost_scaling_factor))
        hit = self._costs.get(key)
        if hit is not None:
            return hit
        cost = inflation_costs(self._grid, *key)
        if len(self._costs) >= 8:
            self._costs.pop(next(iter(self._costs)))
        self._costs[key] = cost
        return cost


def inflation_costs(grid: OccupancyGrid, inscribed_m: float, inflation_radius_m: float,
                    cost_scaling_factor: float) -> NDArray[np.uint8]:
    """The inflation layer's costs of ``grid``, ``(H, W)`` uint8, read-only.

    What :meth:`LocalCostmap.inflated_cost` computes for its merged grid (see there for the
    formula), for any occupancy grid (the MPPI planner's costmap,
    :mod:`fuzzydwa.planning.mppi.planner`). Arguments are not validated here.
    """
    cost = _inflation_kernel(grid.occupied, grid.distance.values, grid.resolution_m,
                             float(inscribed_m), float(inflation_radius_m),
                             float(cost_scaling_factor))
    cost.setflags(write=False)
    return cost


def _readonly(arr: _Array) -> _Array:
    # numba compiles a kernel once per kind of array, and read-only arrays are another kind
    # than writable ones: the inputs reach the kernels as read-only views, always
    view = arr.view()
    view.flags.writeable = False
    return view


def _points(value: ArrayLike, name: str) -> FloatArray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.size == 0:
        return _readonly(np.zeros((0, 2)))
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"{name} must have shape (N, 2), got {arr.shape}")
    return _readonly(np.ascontiguousarray(arr))


# ---------------------------------------------------------------------------------------------
# Scan kernel
# ---------------------------------------------------------------------------------------------

_RUN_GAP = 2
"""Cells without evidence a beam's surface run may skip (a face seen side-on is marked sparsely:
its returns land cells apart). See the module docstring."""
_NO_VIEW = np.zeros(0, dtype=np.float64)
"""No view given: every mark counts as seen."""
_NUDGE = 1e-6
"""How far beyond a return, along its beam, its cell is taken (cells): see _update_kernel."""


def _nudge_cells(beyond_m: float, res: float) -> float:
    """How far beyond a return its cell is taken, in cells.

    ``_NUDGE`` (a return exactly on a cell edge gives the cell behind the face), or
    ``beyond_m`` (CostmapConfig.mark_beyond_m) where that is more, at most half a cell.
    """
    return max(_NUDGE, min(beyond_m / res, 0.5))


@numba.njit(cache=True)
def _flush(pend: IntArray, pend_t: FloatArray, n_pend: int, clip_t: float, static: BoolArray,
           cand: IntArray, scan: int, keep_known: bool, cand_buf: IntArray, n_cand: int
           ) -> int:
    # The pending evidence cells of a beam are not its surface: list those within the
    # clearing range (once a scan; the protected known cells never).
    for j in range(n_pend):
        if pend_t[j] >= clip_t:
            break
        c = pend[j]
        if cand[c] == scan or (keep_known and static[c]):
            continue
        cand[c] = scan
        cand_buf[n_cand] = c
        n_cand += 1
    return n_cand


@numba.njit(cache=True, inline="always")
def _trace(hits: NDArray[np.int32], static: BoolArray, keep: IntArray, cand: IntArray,
           scan: int, h: int, w: int, sx: float, sy: float, ex: float, ey: float,
           clip_t: float, is_hit: bool, keep_known: bool, run_gap: int, pend: IntArray,
           pend_t: FloatArray, cand_buf: IntArray, n_cand: int) -> int:
    """One beam from ``(sx, sy)`` to ``(ex, ey)`` (cell units): lists the cells it clears.

    Exact grid traversal (Amanatides & Woo 1987) of the segment clipped to the grid, in one
    pass. A cell holds evidence when ``hits`` is not 0 (marked and known cells count at least
    one hit; cells hit in this scan -1). Evidence cells are held back until more than
    ``run_gap`` cells without evidence follow them (then they are not the surface: listed,
    when entered at ``t < clip_t``, the segment's parameter) or the beam ends: a beam with a
    return stops before its endpoint's cell, and the cells held then are its surface run,
    stamped kept for this scan; a beam without one lists them (it has no surface, no gap is
    allowed). Past ``clip_t`` only the run is followed. Returns the new number of listed
    cells (in ``cand_buf``).
    """
    dx = ex - sx
    dy = ey - sy
    t0 = 0.0
    t1 = 1.0
    inside = (0.0 <= sx <= w and 0.0 <= sy <= h and 0.0 <= ex <= w and 0.0 <= ey <= h)
    # Liang-Barsky clipping to [0, w] x [0, h]
    for k in range(0 if inside else 4):
        if k == 0:
            p, q = -dx, sx
        elif k == 1:
            p, q = dx, w - sx
        elif k == 2:
            p, q = -dy, sy
        else:
            p, q = dy, h - sy
        if p == 0.0:
            if q < 0.0:
                return n_cand
        else:
            r = q / p
            if p < 0.0:
                t0 = max(t0, r)
            else:
                t1 = min(t1, r)
    if t0 > t1 or t0 >= clip_t:
        return n_cand
    ix = min(max(int(math.floor(sx + t0 * dx)), 0), w - 1)
    iy = min(max(int(math.floor(sy + t0 * dy)), 0), h - 1)
    tix = int(math.floor(ex))
    tiy = int(math.floor(ey))
    if dx > 0.0:
        step_x, t_dx, t_x = 1, 1.0 / dx, (ix + 1 - sx) / dx
    elif dx < 0.0:
        step_x, t_dx, t_x = -1, -1.0 / dx, (ix - sx) / dx
    else:
        step_x, t_dx, t_x = 0, math.inf, math.inf
    if dy > 0.0:
        step_y, t_dy, t_y = 1, 1.0 / dy, (iy + 1 - sy) / dy
    elif dy < 0.0:
        step_y, t_dy, t_y = -1, -1.0 / dy, (iy - sy) / dy
    else:
        step_y, t_dy, t_y = 0, math.inf, math.inf
    t_in = t0
    n_pend = 0
    gap = 0  # cells without evidence since the last held one
    for _ in range(w + h + 2):
        at_end = ix == tix and iy == tiy
        if is_hit and at_end:
            break
        c = iy * w + ix
        if hits[c] != 0:
            pend[n_pend] = c
            pend_t[n_pend] = t_in
            n_pend += 1
            gap = 0
        else:
            gap += 1
            if gap > run_gap or not is_hit:
                if n_pend:
                    n_cand = _flush(pend, pend_t, n_pend, clip_t, static, cand, scan,
                                    keep_known, cand_buf, n_cand)
                    n_pend = 0
                if t_in >= clip_t:
                    break
        if at_end or (not is_hit and t_in >= clip_t):
            break
        if t_x < t_y:
            t_in = t_x
            t_x += t_dx
            ix += step_x
        else:
            t_in = t_y
            t_y += t_dy
            iy += step_y
        if ix < 0 or iy < 0 or ix >= w or iy >= h or t_in > t1 + 1e-9:
            break
    if is_hit:
        for j in range(n_pend):
            keep[pend[j]] = scan
    elif n_pend:
        n_cand = _flush(pend, pend_t, n_pend, clip_t, static, cand, scan, keep_known,
                        cand_buf, n_cand)
    return n_cand


@numba.njit(cache=True, inline="always")
def _in_view(c: int, w: int, ox: float, oy: float, res: float, sx: float, sy: float,
             a0: float, inc: float, reach: FloatArray, full_turn: bool) -> bool:
    """Whether flat cell ``c``'s centre lies where a beam of the view reached (no view: yes).

    The beam nearest its bearing must have reached to within a cell of it: a cell behind a
    nearer return, beyond the range or outside the field of view could not have been hit.
    """
    n = reach.shape[0]
    if n == 0:
        return True
    cx = ox + (c % w + 0.5) * res
    cy = oy + (c // w + 0.5) * res
    b = math.atan2(cy - sy, cx - sx) - a0
    b -= 2.0 * math.pi * math.floor(b / (2.0 * math.pi))
    k = int(math.floor(b / inc + 0.5))
    if k >= n:
        if not full_turn:
            return False
        k -= n
        if k >= n:
            return False
    return math.hypot(cx - sx, cy - sy) <= reach[k] + res


@numba.njit(cache=True)
def _update_kernel(occ: BoolArray, static: BoolArray, hits: NDArray[np.int32],
                   last: FloatArray, keep: IntArray, cand: IntArray, scan: int, h: int, w: int,
                   ox: float, oy: float, res: float, sx_m: float, sy_m: float, pts: FloatArray,
                   excl: BoolArray, free: FloatArray, t: float, threshold: int, max_hits: int,
                   persistence: float, clearing: bool, keep_known: bool, raytrace_max: float,
                   obstacle_max: float, oldest: float, run_gap: int, pend: IntArray,
                   pend_t: FloatArray, cand_buf: IntArray, removed: IntArray,
                   view_a0: float, view_inc: float, view_reach: FloatArray, full_turn: bool,
                   hidden_persistence: float, nudge_cells: float = _NUDGE
                   ) -> tuple[int, int, float]:
    """One scan (see :meth:`LocalCostmap.update`); returns ``(added, removed, oldest)``.

    The cells newly occupied are written to the front of ``cand_buf`` (after clearing has
    used it), those newly free to ``removed``; ``oldest`` is the oldest last hit of a marked
    cell now (the next expiry sweep is due when it is older than the persistence).

    A return lies on an obstacle's surface, so its cell is the one ``nudge_cells`` beyond it
    along its beam (at least a millionth of a cell, ``_NUDGE``): a return exactly on a cell
    edge (a lidar simulated on a grid, a wall along a cell edge) gives the cell behind the
    face it hit, not the free one in front of it, whichever side the beam came from; with
    ``CostmapConfig.mark_beyond_m`` also one placed that much short of the face.
    """
    m = pts.shape[0]
    has_excl = excl.shape[0] == m and m > 0
    sx = (sx_m - ox) / res
    sy = (sy_m - oy) / res
    # 1. the cells this scan's marking returns fall in: kept (marking wins within a scan);
    # those without a hit counted yet hold -1 for now (evidence for the beams)
    marks = np.empty(m, dtype=np.int64)
    n_marks = 0
    for i in range(m):
        x = pts[i, 0]
        y = pts[i, 1]
        if not (math.isfinite(x) and math.isfinite(y)) or (has_excl and excl[i]):
            continue
        length = math.hypot(x - sx_m, y - sy_m)
        if length > obstacle_max:
            continue
        nudge = nudge_cells / length if length > 0.0 else 0.0
        ix = int(math.floor((x - ox) / res + nudge * (x - sx_m)))
        iy = int(math.floor((y - oy) / res + nudge * (y - sy_m)))
        if ix < 0 or iy < 0 or ix >= w or iy >= h:
            continue
        c = iy * w + ix
        if keep[c] != scan:
            keep[c] = scan
            marks[n_marks] = c
            n_marks += 1
            if hits[c] == 0:
                hits[c] = -1
    # 2. beams: list the cells to clear (the state untouched: the order of beams is moot)
    n_cand = 0
    if clearing:
        for k in range(m + free.shape[0]):
            is_hit = k < m
            x = pts[k, 0] if is_hit else free[k - m, 0]
            y = pts[k, 1] if is_hit else free[k - m, 1]
            if not (math.isfinite(x) and math.isfinite(y)):
                continue
            length = math.hypot(x - sx_m, y - sy_m)
            clip_t = raytrace_max / length if length > 0.0 else 2.0
            nudge = nudge_cells / length if is_hit and length > 0.0 else 0.0
            n_cand = _trace(hits, static, keep, cand, scan, h, w, sx, sy,
                            (x - ox) / res + nudge * (x - sx_m),
                            (y - oy) / res + nudge * (y - sy_m), clip_t, is_hit, keep_known,
                            run_gap, pend, pend_t, cand_buf, n_cand)
    # 3. clear what no beam of this scan saw as a surface: one hit off
    n_removed = 0
    for j in range(n_cand):
        c = cand_buf[j]
        if keep[c] == scan:
            continue
        count = hits[c] - 1
        hits[c] = count
        if static[c]:  # a known cell, crossed: an ordinary one from now, hit up to now
            static[c] = False
            last[c] = t
            if count >= threshold:
                oldest = min(oldest, t)
        if count == 0:
            last[c] = -np.inf
        if occ[c] and count < threshold:
            occ[c] = False
            removed[n_removed] = c
            n_removed += 1
    # 4. count the hits, mark
    n_added = 0
    for j in range(n_marks):
        c = marks[j]
        if static[c]:
            continue
        count = hits[c]
        if count < 0 or t - last[c] > persistence:
            count = 0  # none yet, or the earlier hits are stale
        count = min(count + 1, max_hits)
        hits[c] = count
        last[c] = t
        if count >= threshold and not occ[c]:
            occ[c] = True
            cand_buf[n_added] = c
            n_added += 1
            oldest = min(oldest, t)
    # 5. expire marks not hit for longer than the persistence (where the scan could see
    # them; elsewhere the hidden persistence)
    if t - oldest > persistence:
        oldest = np.inf
        for c in range(occ.shape[0]):
            if occ[c] and not static[c]:
                age = t - last[c]
                if age > persistence and (age > hidden_persistence or _in_view(
                        c, w, ox, oy, res, sx_m, sy_m, view_a0, view_inc, view_reach,
                        full_turn)):
                    occ[c] = False
                    hits[c] = 0
                    last[c] = -np.inf
                    removed[n_removed] = c
                    n_removed += 1
                else:
                    oldest = min(oldest, last[c])
    return n_added, n_removed, oldest


@numba.njit(cache=True)
def _inflation_kernel(occ: BoolArray, values: FloatArray, res: float, inscribed: float,
                      radius: float, scaling: float) -> NDArray[np.uint8]:
    h, w = occ.shape
    out = np.zeros((h, w), dtype=np.uint8)
    tol = 1e-9
    for i in range(h):
        for j in range(w):
            if occ[i, j]:
                out[i, j] = 254
                continue
            d = values[i, j] + 0.5 * res  # centre to the nearest occupied centre
            if d <= inscribed + tol:
                out[i, j] = 253
            elif d <= radius + tol:
                out[i, j] = np.uint8(int(252.0 * math.exp(-scaling * (d - inscribed))))
    return out


# ---------------------------------------------------------------------------------------------
# Distance field after cells change
# ---------------------------------------------------------------------------------------------

def field_with_changes(field: DistanceField, occupied: BoolArray, cells_ixy: ArrayLike,
                       exact_within_m: float) -> DistanceField:
    """The distance field after ``cells_ixy`` ``(N, 2)`` changed to ``occupied``'s values.

    The counterpart of :meth:`DistanceField.with_obstacles` for cells that may also have been
    cleared: in the window of cells within ``exact_within_m`` of a changed cell (its bounding
    box, ``k = ceil(exact_within_m / res) + 1`` cells wider), the signed field is recomputed
    from the occupancy of that window widened by ``k`` again (every obstacle, and every free
    cell, that can be nearer than ``exact_within_m`` to a window cell). Inside the window the
    values are the full transform's wherever ``|value| < exact_within_m`` (bit for bit: the
    squared distances are exact integers, as in scipy's transform); beyond, at least that
    far. Outside the window nothing below ``exact_within_m`` can have changed (values at or
    above it there may stay below the full transform's after a clearing: so every value is
    exact below ``exact_within_m`` and at least that otherwise, ``min(value, cap)`` is exact
    for any ``cap <= exact_within_m``). A compiled
    separable exact transform (Felzenszwalb & Huttenlocher 2012, "Distance transforms of
    sampled functions"), for both signs. Certificates already computed carry over (the largest
    of the old one and of the pairs touching the window: an upper bound).

    Args:
        field: the field before the change (of a grid with ``occupied``'s shape).
        occupied: ``(H, W)`` the occupancy after the change.
        cells_ixy: the cells that changed, ``(ix, iy)``.
        exact_within_m: the exact range (m), > 0.
    """
    cells = np.asarray(cells_ixy, dtype=np.int64).reshape(-1, 2)
    if len(cells) == 0:
        return field
    occ = _readonly(np.ascontiguousarray(occupied, dtype=np.bool_))
    res = field.resolution_m
    h, w = field.values.shape
    k = int(math.ceil(exact_within_m / res)) + 1
    x0 = max(int(cells[:, 0].min()) - k, 0)
    x1 = min(int(cells[:, 0].max()) + k + 1, w)
    y0 = max(int(cells[:, 1].min()) - k, 0)
    y1 = min(int(cells[:, 1].max()) + k + 1, h)
    cx0, cx1 = max(x0 - k, 0), min(x1 + k, w)
    cy0, cy1 = max(y0 - k, 0), min(y1 + k, h)
    values = field.values.copy()
    far = math.hypot(h, w) * res + 1.0  # as DistanceField.from_grid without any obstacle
    _window_edt(occ, values, x0, x1, y0, y1, cx0, cx1, cy0, cy1, k, res, far)
    values.setflags(write=False)
    out = DistanceField(values, res, field.origin_xy_m)
    for cap, (step, mag) in field._steps.items():
        s2, m2 = _clamped_step(values, cap, max(y0 - 1, 0), min(y1 + 1, h), max(x0 - 1, 0),
                               min(x1 + 1, w))
        out._steps[cap] = (max(step, s2), max(mag, m2))
    return out


_FAR_CELLS = 1 << 29
"""A column distance standing for "none in the window" (cells)."""
_FEW_INSIDE = 16
"""Up to this many occupied cells in a window row, their depth is found by a scan outward."""


@numba.njit(cache=True)
def _column_pass(occ: BoolArray, cx0: int, cx1: int, cy0: int, cy1: int, cap: int,
                 go: NDArray[np.int32], gi: NDArray[np.int32]) -> None:
    # Distance (cells) along each column of the context to the nearest occupied (go) and free
    # (gi) cell of that column in the context; row by row (contiguous), over all columns at
    # once. Beyond ``cap`` cells, _FAR_CELLS (no parabola nearer than that counts).
    ch = cy1 - cy0
    cw = cx1 - cx0
    far = _FAR_CELLS
    for j in range(cw):
        o = occ[cy0, cx0 + j]
        go[0, j] = 0 if o else far
        gi[0, j] = far if o else 0
    for i in range(1, ch):
        for j in range(cw):
            if occ[cy0 + i, cx0 + j]:
                go[i, j] = 0
                gi[i, j] = min(gi[i - 1, j] + 1, far)
            else:
                go[i, j] = min(go[i - 1, j] + 1, far)
                gi[i, j] = 0
    for i in range(ch - 2, -1, -1):
        for j in range(cw):
            go[i, j] = min(go[i, j], go[i + 1, j] + 1)
            gi[i, j] = min(gi[i, j], gi[i + 1, j] + 1)
    for i in range(ch):
        for j in range(cw):
            if go[i, j] > cap:
                go[i, j] = far
            if gi[i, j] > cap:
                gi[i, j] = far


@numba.njit(cache=True)
def _envelope(g: NDArray[np.int32], v: IntArray, z: FloatArray) -> int:
    # Lower envelope of the parabolas (q - p)^2 + g[p]^2 over the sites with g < _FAR_CELLS
    # (Felzenszwalb & Huttenlocher): their sites to v, the boundaries to z; how many.
    k = -1
    for q in range(g.shape[0]):
        gq = g[q]
        if gq >= _FAR_CELLS:
            continue
        fq = float(gq * gq + q * q)
        if k < 0:
            k = 0
            v[0] = q
            z[0] = -np.inf
            z[1] = np.inf
            continue
        while True:
            p = v[k]
            s = (fq - float(g[p] * g[p] + p * p)) / (2.0 * (q - p))
            if s <= z[k]:
                k -= 1  # z[0] is -inf: never below 0
            else:
                break
        k += 1
        v[k] = q
        z[k] = s
        z[k + 1] = np.inf
    return k + 1


@numba.njit(cache=True)
def _window_edt(occ: BoolArray, values: FloatArray, x0: int, x1: int, y0: int, y1: int,
                cx0: int, cx1: int, cy0: int, cy1: int, cap: int, res: float, far: float
                ) -> None:
    """``values[y0:y1, x0:x1]``, in place: the signed field of ``occ`` within the context.

    Exact for distances up to ``cap`` cells; farther ones are at least that (``far`` when no
    cell of the other kind is that near).
    """
    ch = cy1 - cy0
    cw = cx1 - cx0
    go = np.empty((ch, cw), dtype=np.int32)
    gi = np.empty((ch, cw), dtype=np.int32)
    _column_pass(occ, cx0, cx1, cy0, cy1, cap, go, gi)
    v = np.empty(cw, dtype=np.int64)
    z = np.empty(cw + 1)
    half = 0.5 * res
    for y in range(y0, y1):
        i = y - cy0
        n_occ = 0
        for x in range(x0, x1):
            n_occ += occ[y, x]
        if n_occ < x1 - x0:  # free cells: the distance to the nearest occupied one
            g = go[i]
            n = _envelope(g, v, z)
            j = 0
            for x in range(x0, x1):
                if occ[y, x]:
                    continue
                if n == 0:
                    values[y, x] = far
                    continue
                q = x - cx0
                while z[j + 1] < q:
                    j += 1
                p = v[j]
                d2 = (q - p) * (q - p) + g[p] * g[p]
                values[y, x] = math.sqrt(float(d2)) * res - half
        if n_occ == 0:
            continue
        g = gi[i]
        if n_occ <= _FEW_INSIDE:
            # occupied cells (walls are thin): scan the columns outward from each, until no
            # farther column can hold a nearer free cell
            for x in range(x0, x1):
                if not occ[y, x]:
                    continue
                q = x - cx0
                best = g[q] * g[q] if g[q] < _FAR_CELLS else -1
                for d in range(1, cap + 1):
                    if 0 <= best <= d * d:
                        break
                    for qq in (q - d, q + d):
                        if 0 <= qq < cw and g[qq] < _FAR_CELLS:
                            d2 = d * d + g[qq] * g[qq]
                            if best < 0 or d2 < best:
                                best = d2
                if best < 0 or best > cap * cap:
                    values[y, x] = -far
                else:
                    values[y, x] = -(math.sqrt(float(best)) * res - half)
        else:
            n = _envelope(g, v, z)
            j = 0
            for x in range(x0, x1):
                if not occ[y, x]:
                    continue
                if n == 0:
                    values[y, x] = -far
                    continue
                q = x - cx0
                while z[j + 1] < q:
                    j += 1
                p = v[j]
                d2 = (q - p) * (q - p) + g[p] * g[p]
                values[y, x] = -(math.sqrt(float(d2)) * res - half)
