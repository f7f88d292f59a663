"""The lidar pipeline: scans -> local costmap and moving-obstacle tracks, what a planner reads.

``perception: lidar`` (:mod:`fuzzydwa.sim.realism`): each cycle the lidar
(:mod:`fuzzydwa.world.lidar`) scans the true world from where the robot truly is; the robot
places the returns with its odometry pose (the truth and the odometry's drift: smooth, as
Nav2's local costmap lives in the ``odom`` frame), marks them in the costmap
(:mod:`fuzzydwa.perception.costmap`), which clears along every beam, and the tracker
(:mod:`fuzzydwa.perception.tracking`) follows the clusters that are not on the static map
(in a frame where the localiser's jumps would read as velocity, nobody tracks). The planner
then gets the costmap's grid as its known map, the moving tracks as its obstacles and the
localiser's estimate as its pose (drift and jitter): the jitter is the error of the pose
against everything the robot senses. It never reads the simulator's truth.

A return within ``prior_tolerance_m`` of the known map's obstacles is that obstacle seen through
the localisation's error: it marks nothing (it still clears along its beam), so a slow error of
a few centimetres does not draw every known wall twice, a cell apart.

A return marks the cell ``4 sigma`` (and a millimetre) of the lidar's range noise beyond it
along its beam, inside
the surface: the worlds here are grids, whose faces lie exactly on cell edges, and a return a
millimetre short of a face would otherwise mark the free cell in front of it, growing every
obstacle by a cell.

Which returns are whose:

* the tracker drops returns on the static map it is given: the known map plus the cells the
  costmap has held marked for ``static_after_s`` (a moving obstacle's fresh marks are not yet
  "static", so it is still detected the first time it is seen);
* a track is handed to the planner once it has travelled ``moving_m`` from where it was
  born or been estimated faster than ``moving_mps``: a cluster that never went anywhere is a
  static obstacle, and the costmap holds it;
* returns within the radius plus ``exclude_margin_m`` of a track that has *travelled*
  ``moving_m`` mark nothing in the costmap (they still clear along their beams), so a person
  does not leave a wall behind. A track handed over for its speed alone still marks: a static
  obstacle whose fitted centre jitters must never vanish from the map when its track dies.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from fuzzydwa.perception.costmap import (
    CostmapConfig,
    LocalCostmap,
    ScanView,
    field_with_changes,
)
from fuzzydwa.perception.tracking import Tracker, TrackerConfig
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.lidar import Lidar, LidarConfig, Scan
from fuzzydwa.world.world import ObstacleState, World

__all__ = ["LidarPerception", "Perceived"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Perceived:
    """One cycle of the pipeline.

    Attributes:
        grid: the costmap's merged grid (known map and marked cells).
        version: increases when ``grid`` changes.
        obstacles: the moving tracks handed to the planner.
        covariance: ``(K, 4, 4)`` their state covariances.
        scan: the scan.
        points: ``(M, 2)`` its returns, placed with the estimated pose (world frame).
    """

    grid: OccupancyGrid
    version: int
    obstacles: ObstacleState
    covariance: FloatArray
    scan: Scan
    points: FloatArray


class LidarPerception:
    """Scans to costmap and tracks (see the module docstring).

    Args:
        world: the world (its true map and obstacles are what the lidar sees; its known map
            is the costmap's prior).
        lidar: the lidar's settings.
        exact_within_m: the costmap's distance field is exact below this clearance (m).
        static_after_s: a marked cell counts as static for the tracker after this long (s).
        exclude_margin_m: returns this close to a moving track's surface mark nothing (m).
        moving_m: a track is handed to the planner once this far from where it was born (m).
        moving_mps: or once its speed is estimated above this (m/s).
        prior_tolerance_m: returns this close to the known map's obstacles mark nothing (m).
        keep_prior: the known map's cells are never cleared.
        tracker_settings: :class:`~fuzzydwa.perception.tracking.TrackerConfig` fields over
            the ones this pipeline sets: an IMM of a cruising (``accel_std_mps2`` 0.5) and a
            manoeuvring (``manoeuvre_accel_std_mps2`` 4.0) constant-velocity model, since
            moving obstacles turn and reverse at once where a single model must choose
            between lag and noise (docs/performance.md, Realism, "The tracker's
            manoeuvres"), and ``meas_std_m`` 0.06 (a partly seen disc's fitted centre under
            a 2 cm range noise).
        persistence_s: a marked cell not hit again for this long is forgotten (s). The marks
            are placed with the pose of their time, whose slow error changes: marks kept for
            ever smear an obstacle over the error's whole range. On ten BARN worlds under
            ``typical`` (every 15th, Jackal, map unknown) fuzzy-dwa reached 4 of 10 goals
            with ``inf``, 9 with 1 s, 8 with 3 s (a one-off script during development, not in
            the repo; the full campaign, ``examples/campaigns/barn-jackal-typical.yaml``, is
            what docs/performance.md reports). What is in view is hit again every scan.
        mark_beyond_m: each return marks the cell this far beyond it along its beam
            (:attr:`~fuzzydwa.perception.costmap.CostmapConfig.mark_beyond_m`). The returns
            are placed with the odometry pose, whose drift changes between scans (1-2 cm per
            second of driving under ``typical``), so a return short of a wall's face by that
            much marked the free cell in front of it: on the 0.15 m BARN grid a gap narrowed
            by a cell, and the robot stood before gaps the ideal world passes. On the 150 BARN
            worlds under ``typical`` (Jackal, map unknown), 0.03 m took fuzzy-dwa from 140 to
            146 successes and its BARN score from 0.344 to 0.417 (docs/performance.md,
            Realism, "Fourth pass"); twice that let it graze faces marked a cell too far.
    """

    def __init__(self, world: World, lidar: LidarConfig, *, exact_within_m: float,
                 persistence_s: float = 1.0, hidden_persistence_s: float = math.inf,
                 static_after_s: float = 1.0, exclude_margin_m: float = 0.15,
                 moving_m: float = 0.4, moving_mps: float = 0.3, dt_s: float = 0.1,
                 prior_tolerance_m: float = 0.15, keep_prior: bool = True,
                 tracker_settings: Mapping[str, Any] | None = None,
                 mark_beyond_m: float = 0.03) -> None:
        self.world = world
        self.lidar = Lidar(lidar)
        self.costmap = LocalCostmap(world.known, CostmapConfig(
            raytrace_max_m=min(lidar.max_range_m, 8.0),
            obstacle_max_m=min(lidar.max_range_m, 6.0), persistence_s=persistence_s,
            hidden_persistence_s=hidden_persistence_s,
            keep_known=keep_prior, mark_beyond_m=mark_beyond_m),
            exact_within_m=exact_within_m)
        c = self.lidar.config
        settings: dict[str, Any] = {"accel_std_mps2": 0.5, "manoeuvre_accel_std_mps2": 4.0,
                                    "meas_std_m": 0.06, **dict(tracker_settings or {})}
        self.tracker = Tracker(TrackerConfig(angle_increment_rad=c.angle_increment,
                                             n_beams=c.n_beams, full_turn=c.full_turn,
                                             **settings), dt_hint=dt_s)
        self.static_after_s = float(static_after_s)
        self.exclude_margin_m = float(exclude_margin_m)
        self.moving_m = float(moving_m)
        self.moving_mps = float(moving_mps)
        self.prior_tolerance_m = float(prior_tolerance_m)
        self._prior = (world.known.distance if world.known.occupied.any()
                       and prior_tolerance_m > 0 else None)
        h, w = world.known.shape
        self._since = np.full(h * w, np.inf)  # when each marked cell was first marked
        self._old = np.zeros(h * w, dtype=np.bool_)  # marked for static_after_s
        self._seen = np.zeros(h * w, dtype=np.bool_)  # scratch of _age_marks
        self._changed = np.empty(h * w, dtype=np.int64)
        self._prev = np.empty(0, dtype=np.int64)  # the cells marked at the last scan
        self._static_grid = world.known
        # the tracker reads the field only below static_tol_cells (bilinearly: its corners lie
        # within a cell diagonal of the point); the local updates keep it exact that far
        res = world.known.resolution_m
        self._static_exact_m = (self.tracker.config.static_tol_cells + 2.0) * res
        self._moved: set[int] = set()
        self._travelled: set[int] = set()
        self._born: dict[int, tuple[float, float]] = {}

    @property
    def static_map(self) -> OccupancyGrid:
        """The map the tracker read at the last scan: known cells and marks held for long."""
        return self._static_grid

    def _tracker_map(self, t: float) -> OccupancyGrid:
        """The known map plus the cells marked for ``static_after_s``.

        Updated where cells joined or left that set (the field by a local exact transform,
        :func:`~fuzzydwa.perception.costmap.field_with_changes`): a full transform of the map
        each time a mark ages cost more than the rest of the perception cycle.
        """
        marked = self.costmap.marked_cells
        w = self.world.known.shape[1]
        flat = np.ascontiguousarray(marked[:, 1] * w + marked[:, 0], dtype=np.int64)
        n = _age_marks(flat, self._prev, self._since, self._old, self._seen, t,
                       self.static_after_s, self._changed)
        self._prev = flat
        if n:
            cells = self._changed[:n]
            grid = self._static_grid
            occ = grid.occupied.copy()
            occ.flat[cells] = self.world.known.occupied.flat[cells] | self._old[cells]
            new = grid.with_occupied(occ)
            object.__setattr__(new, "_dist", field_with_changes(
                grid.distance, occ, np.stack([cells % w, cells // w], axis=1),
                self._static_exact_m))
            self._static_grid = new
        return self._static_grid

    def step(self, t: float, true_pose: tuple[float, float, float],
             est_pose: tuple[float, float, float], rng: np.random.Generator | None,
             odom_pose: tuple[float, float, float] | None = None) -> Perceived:
        """One scan at ``t`` from ``true_pose``, read at ``est_pose`` (map frame).

        ``odom_pose``: the odometry frame's pose, where the tracker runs (``est_pose``
        when None).
        """
        scan = self.lidar.scan_world(self.world, true_pose, t, rng)
        return self.perceive(t, scan, est_pose if odom_pose is None else odom_pose)

    def perceive(self, t: float, scan: Scan, odom_pose: tuple[float, float, float]
                 ) -> Perceived:
        """One cycle on a scan taken elsewhere (a robot's, a ROS ``LaserScan``'s) at ``t``.

        ``scan``: ranges of this pipeline's lidar's beams (its ``angles`` are not read);
        ``odom_pose``: the robot's pose where the tracker and the costmap run (the odometry
        frame's). :meth:`step` is the simulator's scan followed by this.
        """
        odom = odom_pose
        sensor = self.lidar.sensor_pose(np.asarray(odom, dtype=float))
        ranges = scan.ranges
        ok = np.isfinite(ranges)
        ang = sensor[2] + scan.angles
        r_ok = ranges[ok]
        cos, sin = np.cos(ang[ok]), np.sin(ang[ok])
        pts = np.stack([sensor[0] + r_ok * cos, sensor[1] + r_ok * sin], axis=1)
        beams = np.flatnonzero(ok)
        tracks = self.tracker.update(t, pts, sensor[:2], self._tracker_map(t), beams)
        obs = tracks.obstacles
        fast = np.hypot(obs.velocity[:, 0], obs.velocity[:, 1]) > self.moving_mps
        for i, (px, py), f in zip(obs.index.tolist(), obs.position.tolist(), fast.tolist(),
                                  strict=True):
            bx, by = self._born.setdefault(int(i), (px, py))
            if (px - bx) ** 2 + (py - by) ** 2 > self.moving_m ** 2:
                self._travelled.add(int(i))
                self._moved.add(int(i))
            elif f:
                self._moved.add(int(i))
        keep = np.array([int(i) in self._moved for i in obs.index.tolist()], dtype=bool)
        moving = obs.subset(keep)
        cov = tracks.covariance[keep]
        exclude = None
        if self._prior is not None and len(pts):
            exclude = self._prior.lookup(pts) < self.prior_tolerance_m
        gone = np.array([int(i) in self._travelled for i in moving.index.tolist()], dtype=bool)
        if gone.any() and len(pts):
            m = moving.subset(gone)
            d = np.hypot(pts[:, None, 0] - m.position[None, :, 0],
                         pts[:, None, 1] - m.position[None, :, 1])
            near = (d <= m.size[None, :] + self.exclude_margin_m).any(axis=1)
            exclude = near if exclude is None else exclude | near
        c = self.lidar.config
        reach = no_return_reach(ranges, min(c.max_range_m, self.costmap.config.raytrace_max_m),
                                4.0 * c.range_noise_m + 1.5 * self.costmap.known.resolution_m,
                                c.full_turn)
        free = None
        miss = np.isposinf(ranges)
        if miss.any():
            free = np.stack([sensor[0] + reach[miss] * np.cos(ang[miss]),
                             sensor[1] + reach[miss] * np.sin(ang[miss])], axis=1)
        depth = 4.0 * c.range_noise_m + 1e-3
        marks = np.stack([pts[:, 0] + depth * cos, pts[:, 1] + depth * sin], axis=1)
        view = ScanView(float(ang[0]), c.angle_increment, reach, c.full_turn)
        self.costmap.update(t, sensor[:2], marks, free, exclude, view)
        return Perceived(self.costmap.grid, self.costmap.version, moving, cov, scan, pts)


@numba.njit(cache=True)
def _age_marks(marked: NDArray[np.int64], prev: NDArray[np.int64], since: NDArray[np.float64],
               old: NDArray[np.bool_], seen: NDArray[np.bool_], t: float, after: float,
               changed: NDArray[np.int64]) -> int:
    """Age the marks: ``since`` and ``old`` of the cells ``marked`` now (flat), in place.

    A cell marked again keeps its first time; one no longer marked is forgotten. ``old``: marked
    for at least ``after`` s. Writes the cells whose ``old`` flipped to ``changed`` and returns
    how many; touches only the cells marked now or at the last scan (``prev``).
    """
    for f in marked:
        seen[f] = True
    n = 0
    for f in prev:
        if not seen[f]:
            since[f] = np.inf
            if old[f]:
                old[f] = False
                changed[n] = f
                n += 1
    for f in marked:
        if not np.isfinite(since[f]):
            since[f] = t
        if not old[f] and t - since[f] >= after:
            old[f] = True
            changed[n] = f
            n += 1
    for f in marked:
        seen[f] = False
    return n


def no_return_reach(ranges: NDArray[np.float64], max_reach_m: float, surface_m: float,
                    full_turn: bool) -> NDArray[np.float64]:
    """How far each beam saw (m): its range, and for one without a return a bounded reach.

    A beam without a return (``+inf``, REP 117) cleared everything up to ``max_reach_m`` only
    if nothing was there; a dropout (a return lost: dark or glancing surfaces, sunlight) reads
    the same. Between beams that hit something, a beam without a return is taken to have seen
    only up to ``surface_m`` short of the nearer neighbour's return, so a dropout does not
    clear a hole through the wall its neighbours see (ROS's obstacle layer ignores ``inf``
    readings altogether by default, ``inf_is_valid: false``, and clears nothing with them);
    with no return beside it either, up to ``max_reach_m``. Beams too close to read
    (``-inf``) saw nothing (0).
    """
    r = np.asarray(ranges, dtype=np.float64)
    finite = np.isfinite(r)
    near = np.where(finite, r, np.inf)
    left = np.roll(near, 1)
    right = np.roll(near, -1)
    if not full_turn and len(r):
        left[0] = right[-1] = np.inf
    bound = np.fmin(left, right)
    none = np.where(np.isfinite(bound), np.clip(bound - surface_m, 0.0, max_reach_m),
                    max_reach_m)
    return np.where(finite, r, np.where(np.isposinf(r), none, 0.0))


def lidar_with(config: LidarConfig, dropout: float | None) -> LidarConfig:
    """``config`` with another dropout rate (None: its own)."""
    return config if dropout is None else replace(config, dropout=float(dropout))
