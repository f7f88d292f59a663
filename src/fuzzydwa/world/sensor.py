"""Range sensor with line of sight on the true static map."""

from __future__ import annotations

import math

import numba
import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import SensorConfig
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.world import ObstacleState, World

__all__ = ["RangeSensor", "line_of_sight"]

FloatArray = NDArray[np.float64]


_OUTLINE_ANGLES = tuple(np.radians([0.0, 45.0, -45.0, 80.0, -80.0]))
"""Where the sensor looks for a moving obstacle's outline, from the bearing to the robot."""


def line_of_sight(grid: OccupancyGrid, origin_xy: FloatArray, targets: FloatArray) -> (
        NDArray[np.bool_]):
    """Whether each target point ``(N, 2)`` is visible from ``origin_xy`` through ``grid``.

    Every cell the segment crosses is tested (exact traversal); the ray is blocked by any
    occupied cell other than the one holding the target (so the face of an obstacle is seen,
    the cells behind it are not), and by leaving the grid. Compiled (numba) with an early exit
    per ray, which numpy cannot express.
    """
    targets = np.ascontiguousarray(np.asarray(targets, dtype=float).reshape(-1, 2))
    o = np.asarray(origin_xy, dtype=float).reshape(2)
    return _los_kernel(grid.occupied, grid.origin_xy_m[0], grid.origin_xy_m[1],
                       grid.resolution_m, float(o[0]), float(o[1]), targets)


@numba.njit(cache=True)
def _los_kernel(occ: NDArray[np.bool_], ox: float, oy: float, res: float, x0: float, y0: float,
                targets: FloatArray) -> NDArray[np.bool_]:
    # Exact grid traversal (Amanatides & Woo 1987): every cell the segment passes through is
    # visited, so a ray cannot slip between two diagonal neighbours of a thin wall.
    h, w = occ.shape
    n = targets.shape[0]
    out = np.ones(n, dtype=np.bool_)
    sx = (x0 - ox) / res
    sy = (y0 - oy) / res
    for i in range(n):
        ex = (targets[i, 0] - ox) / res
        ey = (targets[i, 1] - oy) / res
        ix = int(math.floor(sx))
        iy = int(math.floor(sy))
        tix = int(math.floor(ex))
        tiy = int(math.floor(ey))
        dx = ex - sx
        dy = ey - sy
        step_x = 1 if dx > 0 else -1
        step_y = 1 if dy > 0 else -1
        if dx != 0:
            t_dx = abs(1.0 / dx)
            t_x = ((ix + 1 - sx) if dx > 0 else (sx - ix)) * t_dx
        else:
            t_dx = math.inf
            t_x = math.inf
        if dy != 0:
            t_dy = abs(1.0 / dy)
            t_y = ((iy + 1 - sy) if dy > 0 else (sy - iy)) * t_dy
        else:
            t_dy = math.inf
            t_y = math.inf
        max_steps = abs(tix - ix) + abs(tiy - iy) + 2
        for _ in range(max_steps):
            if ix == tix and iy == tiy:
                break
            if ix < 0 or iy < 0 or ix >= w or iy >= h or occ[iy, ix]:
                out[i] = False
                break
            if t_x < t_y:
                t_x += t_dx
                ix += step_x
            else:
                t_y += t_dy
                iy += step_y
    return out


class RangeSensor:
    """What the robot perceives each cycle.

    New static obstacle cells are learned once seen (within range, in line of sight); moving
    obstacles are observed (position and velocity) while within range and in line of sight.
    """

    def __init__(self, world: World, config: SensorConfig) -> None:
        self.world = world
        self.config = config
        # Only cells with a free 4-neighbour can ever be hit by a beam (the others are enclosed
        # by obstacle cells), so only those are candidates; the interior of a new obstacle stays
        # unknown, which changes no clearance outside it.
        occ = world.true.occupied
        padded = np.pad(occ, 1, constant_values=True)
        enclosed = padded[:-2, 1:-1] & padded[2:, 1:-1] & padded[1:-1, :-2] & padded[1:-1, 2:]
        iy, ix = np.nonzero(world.new_mask & ~enclosed)
        self._new_cells = np.stack([ix, iy], axis=1).astype(np.int64)
        self._new_xy = world.true.cell_to_world(self._new_cells) if len(ix) else np.zeros((0, 2))
        self._seen = np.zeros(len(ix), dtype=bool)

    def reset(self) -> None:
        """Forget every new obstacle seen so far."""
        self._seen[:] = False

    @property
    def n_new_cells(self) -> int:
        """Number of new static obstacle cells a beam can reach (the boundary cells)."""
        return int(self._seen.shape[0])

    def sense_static(self, xy: FloatArray) -> NDArray[np.int64]:
        """Cells ``(M, 2)`` as ``(ix, iy)`` of new obstacles first seen from ``xy`` now."""
        if self._seen.all():
            return np.zeros((0, 2), dtype=np.int64)
        cand = np.flatnonzero(~self._seen)
        d = self._new_xy[cand] - np.asarray(xy, dtype=float)
        near = cand[np.hypot(d[:, 0], d[:, 1]) <= self.config.range_m]
        if len(near) == 0:
            return np.zeros((0, 2), dtype=np.int64)
        # A range sensor sees a cell when its beam reaches the cell's surface: aim at the middle
        # of each of the (up to two) faces turned toward the robot, just inside the cell, not
        # at its centre, so a face seen at a grazing angle is not hidden by its neighbours.
        half = 0.5 * self.world.true.resolution_m * (1.0 - 1e-3)
        c = self._new_xy[near]
        side = np.sign(np.asarray(xy, dtype=float) - c)
        face_x = c + np.stack([side[:, 0] * half, np.zeros(len(c))], axis=1)
        face_y = c + np.stack([np.zeros(len(c)), side[:, 1] * half], axis=1)
        grid = self.world.true
        seen = line_of_sight(grid, xy, face_x) | line_of_sight(grid, xy, face_y)
        visible = near[seen]
        self._seen[visible] = True
        return self._new_cells[visible]

    def sense_dynamic(self, xy: FloatArray, t: float) -> ObstacleState:
        """Moving obstacles visible from ``xy`` at time ``t``.

        An obstacle in range is seen when a beam reaches its centre or one of the points of
        its outline turned toward the robot (straight ahead, and 45 and 80 degrees to either
        side, just inside the outline): one that comes round a corner is seen by its edge, as
        a range sensor sees it, not only once its centre is in view.
        """
        state = self.world.obstacles_at(t)
        if len(state) == 0:
            return state
        o = np.asarray(xy, dtype=float).reshape(2)
        d = state.position - o
        centre = np.hypot(d[:, 0], d[:, 1])
        mask = centre - state.size <= self.config.range_m
        if mask.any():
            idx = np.flatnonzero(mask)
            pos = state.position[idx]
            toward = np.arctan2(-d[idx, 1], -d[idx, 0])  # from each obstacle to the robot
            reach = 0.9 * state.size[idx]
            points = [pos]
            for off in _OUTLINE_ANGLES:
                a = toward + off
                points.append(pos + reach[:, None] * np.stack([np.cos(a), np.sin(a)], axis=1))
            seen = np.zeros(len(idx), dtype=bool)
            for pts in points:
                todo = ~seen
                if not todo.any():
                    break
                seen[todo] = line_of_sight(self.world.true, o, pts[todo])
            mask[idx] = seen
        return state.subset(mask)
