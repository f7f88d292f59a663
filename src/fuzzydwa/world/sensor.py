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


_OUTLINE_ANGLES = tuple(float(a) for a in np.radians([0.0, 45.0, -45.0, 80.0, -80.0]))
"""Where the sensor looks for a moving obstacle's outline, from the bearing to the robot."""
_OUTLINE = np.asarray(_OUTLINE_ANGLES, dtype=np.float64)
_OUTLINE.flags.writeable = False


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


@numba.njit(cache=True)
def _sense_kernel(occ: NDArray[np.bool_], ox: float, oy: float, res: float, x: float, y: float,
                  new_xy: FloatArray, seen: NDArray[np.bool_], range_m: float, half: float,
                  out: NDArray[np.int64]) -> int:
    # RangeSensor.sense_static: the unseen candidates within range whose face toward the
    # robot (either of the two) is in line of sight; marks them seen, writes their indices to
    # the front of ``out`` and returns how many.
    n = new_xy.shape[0]
    near = np.empty(n, dtype=np.int64)
    m = 0
    for i in range(n):
        if not seen[i] and math.hypot(new_xy[i, 0] - x, new_xy[i, 1] - y) <= range_m:
            near[m] = i
            m += 1
    face_x = np.empty((m, 2))
    face_y = np.empty((m, 2))
    for r in range(m):
        cx = new_xy[near[r], 0]
        cy = new_xy[near[r], 1]
        ex = x - cx
        ey = y - cy
        sx = 1.0 if ex > 0 else (-1.0 if ex < 0 else 0.0)
        sy = 1.0 if ey > 0 else (-1.0 if ey < 0 else 0.0)
        face_x[r, 0] = cx + sx * half
        face_x[r, 1] = cy + 0.0
        face_y[r, 0] = cx + 0.0
        face_y[r, 1] = cy + sy * half
    if m == 0:
        return 0
    los_x = _los_kernel(occ, ox, oy, res, x, y, face_x)
    los_y = _los_kernel(occ, ox, oy, res, x, y, face_y)
    k = 0
    for r in range(m):
        if los_x[r] or los_y[r]:
            seen[near[r]] = True
            out[k] = near[r]
            k += 1
    return k


@numba.njit(cache=True)
def _visible_obstacles(occ: NDArray[np.bool_], ox: float, oy: float, res: float, x: float,
                       y: float, pos: FloatArray, size: FloatArray, range_m: float,
                       outline: FloatArray, mask: NDArray[np.bool_]) -> int:
    # RangeSensor.sense_dynamic: surface within range, and the centre or one of the outline
    # points turned toward the robot (_OUTLINE_ANGLES) in line of sight. Writes the mask
    # (K,), returns how many are seen.
    k = pos.shape[0]
    mask[:] = False
    near = np.empty(k, dtype=np.int64)
    m = 0
    for q in range(k):
        if math.hypot(pos[q, 0] - x, pos[q, 1] - y) - size[q] <= range_m:
            near[m] = q
            m += 1
    if m:
        targets = np.empty((m, 2))
        for r in range(m):
            targets[r, 0] = pos[near[r], 0]
            targets[r, 1] = pos[near[r], 1]
        seen = _los_kernel(occ, ox, oy, res, x, y, targets)
        one = np.empty((1, 2))
        for r in range(m):
            q = near[r]
            if not seen[r]:
                toward = math.atan2(y - pos[q, 1], x - pos[q, 0])  # obstacle to robot
                reach = 0.9 * size[q]
                for off in outline:
                    a = toward + off
                    one[0, 0] = pos[q, 0] + reach * math.cos(a)
                    one[0, 1] = pos[q, 1] + reach * math.sin(a)
                    if _los_kernel(occ, ox, oy, res, x, y, one)[0]:
                        seen[r] = True
                        break
            mask[q] = seen[r]
    count = 0
    for q in range(k):
        count += mask[q]
    return count


_NO_CELLS = np.zeros((0, 2), dtype=np.int64)
_NO_CELLS.flags.writeable = False
"""What sense_static returns when no new cell is seen (immutable)."""
_NONE_SEEN = ObstacleState.empty()
"""What sense_dynamic returns when no moving obstacle is in view (immutable: empty arrays)."""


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
        self._visible = np.empty(len(ix), dtype=np.int64)  # sense_static's indices
        self._all_seen = not len(ix)

    def reset(self) -> None:
        """Forget every new obstacle seen so far."""
        self._seen[:] = False
        self._all_seen = not len(self._seen)

    @property
    def n_new_cells(self) -> int:
        """Number of new static obstacle cells a beam can reach (the boundary cells)."""
        return int(self._seen.shape[0])

    def sense_static(self, xy: FloatArray) -> NDArray[np.int64]:
        """Cells ``(M, 2)`` as ``(ix, iy)`` of new obstacles first seen from ``xy`` now.

        A range sensor sees a cell when its beam reaches the cell's surface: it aims at the
        middle of each of the (up to two) faces turned toward the robot, just inside the cell,
        not at its centre, so a face seen at a grazing angle is not hidden by its neighbours.
        """
        if self._all_seen:
            return _NO_CELLS
        p = np.asarray(xy, dtype=float).reshape(2)
        grid = self.world.true
        half = 0.5 * grid.resolution_m * (1.0 - 1e-3)
        buf = self._visible
        n = _sense_kernel(grid.occupied, grid.origin_xy_m[0], grid.origin_xy_m[1],
                          grid.resolution_m, float(p[0]), float(p[1]), self._new_xy, self._seen,
                          float(self.config.range_m), half, buf)
        if n == 0:
            return _NO_CELLS
        self._all_seen = bool(self._seen.all())
        return self._new_cells[buf[:n]]

    def sense_dynamic(self, xy: FloatArray, t: float, state: ObstacleState | None = None
                      ) -> ObstacleState:
        """Moving obstacles visible from ``xy`` at time ``t``.

        ``state``: the world's obstacles at ``t``, when the caller has them already. An
        obstacle in range is seen when a beam reaches its centre or one of the points of
        its outline turned toward the robot (straight ahead, and 45 and 80 degrees to either
        side, just inside the outline): one that comes round a corner is seen by its edge, as
        a range sensor sees it, not only once its centre is in view.
        """
        if state is None:
            state = self.world.obstacles_at(t)
        if len(state) == 0:
            return state
        p = np.asarray(xy, dtype=float).reshape(2)
        grid = self.world.true
        mask = np.empty(len(state), dtype=bool)
        seen = _visible_obstacles(grid.occupied, grid.origin_xy_m[0], grid.origin_xy_m[1],
                                  grid.resolution_m, float(p[0]), float(p[1]),
                                  np.ascontiguousarray(state.position, dtype=np.float64),
                                  np.asarray(state.size, dtype=np.float64),
                                  float(self.config.range_m), _OUTLINE, mask)
        if seen == len(mask):
            return state
        return state.subset(mask) if seen else _NONE_SEEN
