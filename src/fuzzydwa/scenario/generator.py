"""Seeded random worlds: static obstacles, start-goal pairs with a free path, moving obstacles.

Every function takes a :class:`numpy.random.Generator`; nothing here touches the global random
generator. The guarantee a campaign relies on: :func:`sample_start_goal` only returns a pair whose
cells lie in one 4-connected component of the free space of the map *inflated by the robot
radius* (cells whose centre keeps at least ``radius_m`` from every obstacle surface), so a disc of
that radius can travel from one to the other (4-connected is stricter than the 8-connected
no-corner-cutting moves of A*, so A* on the inflated map finds a path too). Pairs that fail are
drawn again; when no pair exists the function says so with a :class:`ScenarioError`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

from fuzzydwa.errors import ScenarioError
from fuzzydwa.world.grid import OccupancyGrid, check_map_cells
from fuzzydwa.world.obstacles import (
    DEFAULT_CROSSING_MOTIONS,
    MOTIONS,
    Crossing,
    DynamicObstacle,
    Motion,
)

__all__ = [
    "StaticLayout",
    "grid_cells",
    "generate_static",
    "free_components",
    "sample_start_goal",
    "connected",
    "crossing_obstacles",
    "path_blocked_share",
]

BoolArray = NDArray[np.bool_]
FloatArray = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class StaticLayout:
    """A generated static map.

    Attributes:
        known: what the robot knows at the start (border and known obstacles).
        true: every static obstacle (``known`` plus the unknown ones).
        n_obstacles: obstacles drawn.
        n_unknown: obstacles only in ``true``.
    """

    known: OccupancyGrid
    true: OccupancyGrid
    n_obstacles: int
    n_unknown: int


def grid_cells(size_m: tuple[float, float], resolution_m: float) -> tuple[int, int]:
    """``(width, height)`` in cells of a generated map (at least 4 x 4)."""
    return (max(4, int(round(size_m[0] / resolution_m))),
            max(4, int(round(size_m[1] / resolution_m))))


def generate_static(rng: np.random.Generator, *, size_m: tuple[float, float] = (20.0, 20.0),
                    resolution_m: float = 0.1, density: float = 0.1,
                    obstacle_size_m: tuple[float, float] = (0.3, 1.2),
                    unknown_fraction: float = 0.0, border: bool = True,
                    source: str = "random") -> StaticLayout:
    """Boxes and discs dropped uniformly until they cover ``density`` of the map.

    Args:
        rng: the generator to draw from.
        size_m: ``(width, height)`` (m); origin (0, 0).
        resolution_m: cell size (m).
        density: target fraction of the cells covered by obstacles (the border not counted).
        obstacle_size_m: ``(low, high)`` box side / disc diameter, uniform (m).
        unknown_fraction: each obstacle is unknown to the robot with this probability.
        border: one cell of wall round the map.
        source: name for messages.

    Raises:
        MapError: the map would need more cells than the budget
            (:func:`fuzzydwa.world.grid.check_map_cells`).
    """
    w, h = grid_cells(size_m, resolution_m)
    check_map_cells(w, h, source)
    owner = np.full((h, w), -1, dtype=np.int64)
    xs = (np.arange(w) + 0.5) * resolution_m
    ys = (np.arange(h) + 0.5) * resolution_m
    lo, hi = obstacle_size_m
    target = density * h * w
    covered = 0
    n = 0
    for _ in range(100_000):
        if covered >= target:
            break
        size = float(rng.uniform(lo, hi))
        cx = float(rng.uniform(0.0, w * resolution_m))
        cy = float(rng.uniform(0.0, h * resolution_m))
        half = size / 2
        ix0 = max(0, int(math.floor((cx - half) / resolution_m)))
        ix1 = min(w, int(math.ceil((cx + half) / resolution_m)) + 1)
        iy0 = max(0, int(math.floor((cy - half) / resolution_m)))
        iy1 = min(h, int(math.ceil((cy + half) / resolution_m)) + 1)
        gx, gy = np.meshgrid(xs[ix0:ix1], ys[iy0:iy1])
        if rng.uniform() < 0.5:
            inside = (np.abs(gx - cx) <= half) & (np.abs(gy - cy) <= half)
        else:
            inside = (gx - cx) ** 2 + (gy - cy) ** 2 <= half**2
        if not inside.any():
            jx = min(max(int(cx / resolution_m), ix0), ix1 - 1) - ix0
            jy = min(max(int(cy / resolution_m), iy0), iy1 - 1) - iy0
            inside[jy, jx] = True
        block = owner[iy0:iy1, ix0:ix1]
        covered += int(np.count_nonzero(inside & (block < 0)))
        block[inside] = n
        n += 1
    hidden = np.flatnonzero(rng.uniform(size=n) < unknown_fraction) if n else np.zeros(0, int)
    true = owner >= 0
    known = true & ~np.isin(owner, hidden)
    if border:
        for occ in (true, known):
            occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    true_grid = OccupancyGrid(true, resolution_m, (0.0, 0.0), source)
    return StaticLayout(true_grid.with_occupied(known), true_grid, n, int(len(hidden)))


def free_components(grid: OccupancyGrid, radius_m: float) -> tuple[NDArray[np.int32], int]:
    """Labels of the 4-connected components of the free space inflated by ``radius_m``.

    Returns:
        ``(labels, count)``: ``labels[iy, ix]`` is 0 on cells the disc cannot occupy, else the
        component's number in ``1 .. count``.
    """
    free = grid.distance.cell_centre_distance_m >= radius_m
    labels, count = ndimage.label(free)
    return np.asarray(labels, dtype=np.int32), int(count)


def connected(grid: OccupancyGrid, radius_m: float, a_xy: Sequence[float],
              b_xy: Sequence[float]) -> bool:
    """Whether a disc of ``radius_m`` can travel between two points (same free component)."""
    labels, _ = free_components(grid, radius_m)
    cells = grid.world_to_cell(np.array([a_xy, b_xy], dtype=float))
    if not np.all(grid.in_bounds(cells)):
        return False
    la = labels[cells[0, 1], cells[0, 0]]
    lb = labels[cells[1, 1], cells[1, 0]]
    return bool(la > 0 and la == lb)


def sample_start_goal(grid: OccupancyGrid, radius_m: float, rng: np.random.Generator, *,
                      min_separation_m: float = 5.0, max_separation_m: float | None = None,
                      tries: int = 200, labels: NDArray[np.int32] | None = None
                      ) -> tuple[tuple[float, float], tuple[float, float]]:
    """A start and a goal (cell centres) with a free path between them for a disc robot.

    Both cells keep at least ``radius_m`` plus one cell from every obstacle; they lie in the
    same 4-connected component of the inflated free space; their distance is within
    ``[min_separation_m, max_separation_m]``. A start whose component holds no such goal is
    drawn again (at most ``tries`` times).

    Args:
        grid: the true static map.
        radius_m: robot radius (m).
        rng: the generator to draw from.
        min_separation_m: smallest start-goal distance (m).
        max_separation_m: largest start-goal distance (m); no bound when None.
        tries: start draws before giving up.
        labels: precomputed :func:`free_components` labels of ``grid`` (a speed-up).

    Raises:
        ScenarioError: no pair satisfies the constraints.
    """
    if labels is None:
        labels, _ = free_components(grid, radius_m)
    clear = grid.distance.cell_centre_distance_m >= radius_m + grid.resolution_m
    iy, ix = np.nonzero(clear & (labels > 0))
    if len(ix) < 2:
        raise ScenarioError(f"no free space for a robot of radius {radius_m:g} m", grid.source)
    xy = grid.cell_to_world(np.column_stack([ix, iy]))
    lab = labels[iy, ix]
    hi = math.inf if max_separation_m is None else max_separation_m
    for _ in range(tries):
        i = int(rng.integers(len(ix)))
        d = np.hypot(xy[:, 0] - xy[i, 0], xy[:, 1] - xy[i, 1])
        ok = np.flatnonzero((lab == lab[i]) & (d >= min_separation_m) & (d <= hi))
        if len(ok):
            j = int(ok[rng.integers(len(ok))])
            return (float(xy[i, 0]), float(xy[i, 1])), (float(xy[j, 0]), float(xy[j, 1]))
    raise ScenarioError(f"no start-goal pair {min_separation_m:g} to {hi:g} m apart with a free "
                        f"path for a robot of radius {radius_m:g} m ({tries} draws)", grid.source)


def crossing_obstacles(rng: np.random.Generator, start_xy: Sequence[float],
                       goal_xy: Sequence[float], count: int, *,
                       speed_mps: float | tuple[float, float] = (0.5, 1.0),
                       size_m: float = 0.25, shape: str = "square",
                       motions: Sequence[str] = DEFAULT_CROSSING_MOTIONS,
                       fraction: tuple[float, float] = (0.25, 0.75),
                       half_span_m: tuple[float, float] = (1.5, 4.0),
                       axis_xy: Sequence[float] | None = None, angle_jitter_deg: float = 30.0,
                       robot_speed_mps: float = 1.0, keep_clear_m: float = 1.0,
                       grid: OccupancyGrid | None = None, attempts: int = 50
                       ) -> tuple[DynamicObstacle, ...]:
    """Moving obstacles that cross the straight line from start to goal.

    Each crosses the line at a point drawn in ``fraction`` of the way, moving across it
    (perpendicular to it, or along ``axis_xy``, turned by up to ``angle_jitter_deg``); the
    motion named (drawn from ``motions``, names of :data:`fuzzydwa.world.obstacles.MOTIONS`)
    makes the rest with its :meth:`~fuzzydwa.world.obstacles.Motion.crossing`:

    * ``back_and_forth``: shuttles over ``2 * half_span`` centred on the crossing, random phase;
    * ``constant_velocity``: one pass, timed to reach the crossing about when a robot at
      ``robot_speed_mps`` would (0.5 to 1.5 times that);
    * ``waypoint_loop``: a rhombus round the crossing (``half_span`` across the line, half that
      along it), random phase;
    * ``orca``, ``sfm``: a person walking from ``half_span`` on one side to as far on the other,
      steering round the others, the robot and the walls (:mod:`fuzzydwa.world.crowd`); always
      a disc.

    At time 0 every obstacle keeps ``keep_clear_m`` plus its size from the start. With ``grid``
    (the true static map) its path round the crossing (within the half span plus its size) also
    stays in free space (:func:`path_blocked_share`): a moving obstacle does not pass through
    walls, where no sensor could see it coming and no real one could go. A draw that fails is
    redrawn, with a shorter span after each half of the ``attempts``; when none passes, the one
    that keeps the start clear with the least of its path in obstacles is kept (a map without
    room for the motion there).

    Args:
        rng: the generator to draw from.
        start_xy: the robot's start.
        goal_xy: the robot's goal.
        count: how many.
        speed_mps: speed or ``(low, high)`` (m/s).
        size_m: radius or half side (m).
        shape: ``square``, ``disc`` or ``mixed``.
        motions: motion model names drawn from (each must define ``crossing``).
        fraction: where along the line crossings fall.
        half_span_m: ``(low, high)`` half extent of the motion across the line (m).
        axis_xy: direction of motion (default: perpendicular to the line).
        angle_jitter_deg: the direction turns by up to this much.
        robot_speed_mps: for timing one-way passes.
        keep_clear_m: free distance round the start at time 0 (m).
        grid: the true static map the paths must keep out of (not checked when None).
        attempts: draws per obstacle before the best one is kept.
    """
    s = np.asarray(start_xy, dtype=float)
    g = np.asarray(goal_xy, dtype=float)
    line = g - s
    length = float(np.hypot(*line))
    u = line / length if length > 0 else np.array([1.0, 0.0])
    base = np.asarray(axis_xy, dtype=float) if axis_xy is not None else np.array([-u[1], u[0]])
    base = base / max(float(np.hypot(*base)), 1e-12)
    out: list[DynamicObstacle] = []
    for k in range(count):
        kind = str(motions[int(rng.integers(len(motions)))])
        model = MOTIONS.get(kind, "dynamic_motions")
        shp = shape if shape != "mixed" else ("square" if rng.uniform() < 0.5 else "disc")
        if getattr(model, "policy", ""):
            shp = "disc"  # a person (a reactive motion) is a disc whatever the shape asked
        sp = float(rng.uniform(*speed_mps)) if isinstance(speed_mps, tuple) else float(speed_mps)
        motion: Motion | None = None
        best: tuple[float, Motion] | None = None
        extent = size_m * (math.sqrt(2) if shp == "square" else 1.0)
        for attempt in range(attempts):
            f = float(rng.uniform(*fraction))
            c = s + f * line
            a = math.radians(float(rng.uniform(-angle_jitter_deg, angle_jitter_deg)))
            n = np.array([base[0] * math.cos(a) - base[1] * math.sin(a),
                          base[0] * math.sin(a) + base[1] * math.cos(a)])
            if rng.uniform() < 0.5:
                n = -n
            half = float(rng.uniform(*half_span_m)) * (0.5 ** (2 * attempt // attempts))
            motion = model.crossing(rng, Crossing(c, n, u, half, sp, f, length,
                                                  robot_speed_mps))
            p = np.asarray(motion.position(np.array(0.0)), dtype=float).reshape(2)
            if float(np.hypot(*(p - s))) < keep_clear_m + size_m * math.sqrt(2):
                continue
            blocked = 0.0 if grid is None else path_blocked_share(
                motion, grid, extent, near=((float(c[0]), float(c[1])), half + extent))
            if blocked == 0.0:
                break
            if best is None or blocked < best[0]:
                best = (blocked, motion)
        else:
            if best is not None:
                motion = best[1]
        assert motion is not None
        out.append(DynamicObstacle("square" if shp == "square" else "disc", size_m, motion,
                                   f"dynamic-{k}"))
    return tuple(out)


def path_blocked_share(motion: Motion, grid: OccupancyGrid, clearance_m: float, *,
                       near: tuple[tuple[float, float], float] | None = None) -> float:
    """Share of a motion's path where the obstacle would overlap ``grid``.

    The centre is sampled every half cell of travel from time 0 for twice the map's diagonal
    (a full period of any loop or shuttle that fits in the map, a whole pass of a constant
    velocity); a sample overlaps when the map's clearance there is below ``clearance_m`` (the
    obstacle's radius, or a square's half diagonal). Only samples inside the map count (outside,
    the obstacle has left the world) and, with ``near = (centre, radius)``, only those within
    ``radius`` of ``centre`` (where a one-way pass meets the robot, not where it enters and
    leaves the map). A motion with a ``planned_path`` (a person who reacts,
    :class:`~fuzzydwa.world.crowd.ReactiveMotion`, whose track is only known as it walks) is
    judged on that way instead.
    """
    h, w = grid.occupied.shape
    res = grid.resolution_m
    diag = math.hypot(w * res, h * res)
    n = int(math.ceil(2.0 * diag / (0.5 * res))) + 1
    planned = getattr(motion, "planned_path", None)
    if planned is not None:  # a person who reacts: the straight way it means to walk
        xy = np.asarray(planned(n), dtype=float).reshape(-1, 2)
    else:
        speed = float(np.hypot(*np.asarray(motion.velocity_at(np.array(0.0)), dtype=float)))
        if speed <= 0.0:
            speed = 1.0
        xy = np.asarray(motion.position(np.linspace(0.0, 2.0 * diag / speed, n)),
                        dtype=float).reshape(-1, 2)
    ox, oy = grid.origin_xy_m
    keep = ((xy[:, 0] >= ox) & (xy[:, 0] <= ox + w * res)
            & (xy[:, 1] >= oy) & (xy[:, 1] <= oy + h * res))
    if near is not None:
        (cx, cy), radius = near
        keep &= np.hypot(xy[:, 0] - cx, xy[:, 1] - cy) <= radius
    if not keep.any():
        return 0.0
    return float(np.mean(grid.distance.lookup(xy[keep]) < clearance_m))
