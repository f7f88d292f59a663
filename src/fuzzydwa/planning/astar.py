"""Global path planning: A* on an 8-connected occupancy grid without corner cutting.

Move model (the one the Moving AI benchmarks assume, Sturtevant 2012): from a free cell the robot
may step to any of its 8 neighbours; a straight step costs 1 cell, a diagonal step ``sqrt(2)``
cells, and a diagonal step is allowed only when *both* orthogonal neighbours it passes between are
free (no corner cutting). The heuristic is the octile distance, which is consistent for this move
model, so A* with a closed set returns optimal paths.

Why a hand-written numba kernel: a pure-Python ``heapq`` A* over the 262,144 cells of a 512 x 512
map is far too slow (seconds for the longest ``maze512-32-0`` query, which expands ~240,000
cells, against ~60 ms for this kernel on the same machine), and no well-kept library offers this
exact move model: :class:`skimage.graph.MCP` (Dijkstra on cost arrays) takes diagonal offsets
without checking the orthogonal neighbours, so it cuts corners, and
:func:`scipy.sparse.csgraph.dijkstra` needs the whole graph built as a sparse matrix per map and
has no goal-directed search. The kernel keeps its binary heap (with decrease-key) in preallocated
arrays and is compiled once with ``@njit(cache=True)``. The work arrays are kept per grid size
and reused (a generation stamp marks which entries belong to the current search), so a short
query on a large map costs microseconds instead of clearing O(H * W) arrays.

Ties are broken deterministically: among open cells with equal ``f = g + h`` the one with the
larger ``g`` (closer to the goal) is expanded first, then the one with the smaller linear index.
"""

from __future__ import annotations

import enum
import math
import threading
from collections import OrderedDict
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numba import njit
from numpy.typing import NDArray

if TYPE_CHECKING:
    from fuzzydwa.world.grid import OccupancyGrid

__all__ = [
    "PathStatus",
    "GridPath",
    "WorldPath",
    "astar_cells",
    "plan_path",
    "path_length_cells",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

_SQRT2 = math.sqrt(2.0)

# Kernel status codes (mapped onto PathStatus by the Python wrapper).
_K_FOUND = 0
_K_NO_PATH = 1


class PathStatus(enum.Enum):
    """Outcome of a path query."""

    FOUND = "found"
    NO_PATH = "no_path"
    START_BLOCKED = "start_blocked"
    GOAL_BLOCKED = "goal_blocked"
    OUT_OF_BOUNDS = "out_of_bounds"


def _empty_cells() -> IntArray:
    out = np.empty((0, 2), dtype=np.int64)
    out.setflags(write=False)
    return out


@dataclass(frozen=True, eq=False)
class GridPath:
    """An A* result on cells.

    Attributes:
        status: what happened; only :attr:`PathStatus.FOUND` carries a path.
        cells: ``(n, 2)`` int64 cells ``(ix, iy)`` from start to goal (inclusive); ``(0, 2)`` on
            failure. ``start == goal`` gives one cell.
        length_cells: path cost in cell units (1 straight, ``sqrt(2)`` diagonal); ``math.inf``
            on failure.
        expanded: number of cells taken off the open list (0 when the search did not run).
    """

    status: PathStatus
    cells: IntArray
    length_cells: float
    expanded: int

    @property
    def found(self) -> bool:
        """True when a path was found."""
        return self.status is PathStatus.FOUND

    @classmethod
    def failure(cls, status: PathStatus, expanded: int = 0) -> GridPath:
        """A result without a path."""
        if status is PathStatus.FOUND:
            raise ValueError("a failure cannot have status FOUND")
        return cls(status, _empty_cells(), math.inf, expanded)


# ---------------------------------------------------------------------------------------------
# numba kernel
# ---------------------------------------------------------------------------------------------

@njit(cache=True, inline="always")
def _before(fa: float, ga: float, na: int, fb: float, gb: float, nb: int) -> bool:
    """Heap order: smaller f, then larger g, then smaller node index."""
    if fa != fb:
        return fa < fb
    if ga != gb:
        return ga > gb
    return na < nb


@njit(cache=True)
def _sift_up(hn: NDArray[np.int32], hf: FloatArray, hg: FloatArray, pos: NDArray[np.int32],
             i: int) -> None:
    node = hn[i]
    f = hf[i]
    g = hg[i]
    while i > 0:
        parent = (i - 1) >> 1
        if _before(f, g, node, hf[parent], hg[parent], hn[parent]):
            hn[i] = hn[parent]
            hf[i] = hf[parent]
            hg[i] = hg[parent]
            pos[hn[i]] = i
            i = parent
        else:
            break
    hn[i] = node
    hf[i] = f
    hg[i] = g
    pos[node] = i


@njit(cache=True)
def _sift_down(hn: NDArray[np.int32], hf: FloatArray, hg: FloatArray, pos: NDArray[np.int32],
               size: int, i: int) -> None:
    node = hn[i]
    f = hf[i]
    g = hg[i]
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        right = child + 1
        if right < size and _before(hf[right], hg[right], hn[right],
                                    hf[child], hg[child], hn[child]):
            child = right
        if _before(hf[child], hg[child], hn[child], f, g, node):
            hn[i] = hn[child]
            hf[i] = hf[child]
            hg[i] = hg[child]
            pos[hn[i]] = i
            i = child
        else:
            break
    hn[i] = node
    hf[i] = f
    hg[i] = g
    pos[node] = i


@njit(cache=True)
def _astar_kernel(occ: NDArray[np.bool_], sx: int, sy: int, gx: int, gy: int,
                  g_cost: FloatArray, n_straight: NDArray[np.int32], n_diag: NDArray[np.int32],
                  parent: NDArray[np.int32], pos: NDArray[np.int32], stamp: NDArray[np.int32],
                  gen: int, hn: NDArray[np.int32], hf: FloatArray, hg: FloatArray
                  ) -> tuple[int, IntArray, float, int]:
    """A* from (sx, sy) to (gx, gy) on ``occ[iy, ix]``; both cells are in bounds and free.

    The work arrays (length ``H * W``) are reused between searches: a cell's entries are valid
    only where ``stamp == gen``, so nothing is cleared per query. ``pos`` is the cell's heap slot
    (>= 0), -1 when unseen, -2 when closed. ``hn``, ``hf``, ``hg`` are the heap's node, f and g
    columns.

    Costs are kept exact: a cell's best cost is the integer pair (``n_straight``, ``n_diag``) of
    steps, and every float cost is computed from such a pair as ``a + b * sqrt(2)`` (the octile
    heuristic is a pair too: ``max - min`` straight and ``min`` diagonal steps). Since ``sqrt(2)``
    is irrational, two f values are bitwise equal exactly when they are equal, so the tie-break
    on g is real and does not depend on the order in which floats were summed.

    Returns ``(status, cells (n, 2) as (ix, iy), length, expanded)``.
    """
    h, w = occ.shape
    sqrt2 = math.sqrt(2.0)
    dxs = (1, -1, 0, 0, 1, 1, -1, -1)
    dys = (0, 0, 1, -1, 1, -1, 1, -1)

    start = sy * w + sx
    goal = gy * w + gx
    stamp[start] = gen
    g_cost[start] = 0.0
    n_straight[start] = 0
    n_diag[start] = 0
    parent[start] = start
    ddx = abs(sx - gx)
    ddy = abs(sy - gy)
    hn[0] = start
    hf[0] = (max(ddx, ddy) - min(ddx, ddy)) + min(ddx, ddy) * sqrt2
    hg[0] = 0.0
    pos[start] = 0
    size = 1
    expanded = 0
    found = False

    while size > 0:
        cur = hn[0]
        size -= 1
        pos[cur] = -2  # closed
        if size > 0:
            hn[0] = hn[size]
            hf[0] = hf[size]
            hg[0] = hg[size]
            pos[hn[0]] = 0
            _sift_down(hn, hf, hg, pos, size, 0)
        expanded += 1
        if cur == goal:
            found = True
            break
        cy = cur // w
        cx = cur - cy * w
        cs = n_straight[cur]
        cd = n_diag[cur]
        for k in range(8):
            nx = cx + dxs[k]
            ny = cy + dys[k]
            if nx < 0 or nx >= w or ny < 0 or ny >= h or occ[ny, nx]:
                continue
            if k >= 4:
                # diagonal: both orthogonal neighbours must be free (no corner cutting)
                if occ[cy, nx] or occ[ny, cx]:
                    continue
                ns = cs
                nd = cd + 1
            else:
                ns = cs + 1
                nd = cd
            nb = ny * w + nx
            if stamp[nb] != gen:
                stamp[nb] = gen
                g_cost[nb] = np.inf
                pos[nb] = -1
            p = pos[nb]
            if p == -2:
                continue
            ng = ns + nd * sqrt2
            if ng < g_cost[nb]:
                g_cost[nb] = ng
                n_straight[nb] = ns
                n_diag[nb] = nd
                parent[nb] = cur
                ex = abs(nx - gx)
                ey = abs(ny - gy)
                hmin = min(ex, ey)
                nf = (ns + max(ex, ey) - hmin) + (nd + hmin) * sqrt2
                if p == -1:
                    p = size
                    size += 1
                hn[p] = nb
                hf[p] = nf
                hg[p] = ng
                _sift_up(hn, hf, hg, pos, p)

    if not found:
        return _K_NO_PATH, np.empty((0, 2), dtype=np.int64), np.inf, expanded

    count = 1
    node = goal
    while node != start:
        node = parent[node]
        count += 1
    cells = np.empty((count, 2), dtype=np.int64)
    node = goal
    for i in range(count - 1, -1, -1):
        cy = node // w
        cells[i, 0] = node - cy * w
        cells[i, 1] = cy
        node = parent[node]
    return _K_FOUND, cells, g_cost[goal], expanded


class _Workspace:
    """Reusable work arrays for one grid size (about 48 bytes per cell)."""

    def __init__(self, n: int) -> None:
        self.g_cost = np.empty(n, dtype=np.float64)
        self.n_straight = np.empty(n, dtype=np.int32)
        self.n_diag = np.empty(n, dtype=np.int32)
        self.parent = np.empty(n, dtype=np.int32)
        self.pos = np.empty(n, dtype=np.int32)
        self.stamp = np.zeros(n, dtype=np.int32)
        self.gen = 0
        self.hn = np.empty(n, dtype=np.int32)
        self.hf = np.empty(n, dtype=np.float64)
        self.hg = np.empty(n, dtype=np.float64)
        self.lock = threading.Lock()

    def next_gen(self) -> int:
        """A fresh search generation (stamps are cleared on the rare wrap-around)."""
        self.gen += 1
        if self.gen >= np.iinfo(np.int32).max:
            self.stamp[:] = 0
            self.gen = 1
        return self.gen


# One workspace per grid size, so repeated queries on a map do not allocate and clear O(H * W)
# arrays each time (that dominated short queries on 512 x 512 maps). Bounded; a workspace in use
# by another thread is never shared (a private one is made instead).
_WORKSPACES: OrderedDict[int, _Workspace] = OrderedDict()
_WORKSPACES_LOCK = threading.Lock()
_MAX_WORKSPACES = 4


def _workspace(n: int) -> _Workspace:
    with _WORKSPACES_LOCK:
        ws = _WORKSPACES.get(n)
        if ws is None:
            ws = _Workspace(n)
            _WORKSPACES[n] = ws
            while len(_WORKSPACES) > _MAX_WORKSPACES:
                _WORKSPACES.popitem(last=False)
        else:
            _WORKSPACES.move_to_end(n)
        return ws


# ---------------------------------------------------------------------------------------------
# Python API
# ---------------------------------------------------------------------------------------------

def _as_cell(ixy: tuple[int, int] | NDArray[np.integer], name: str) -> tuple[int, int]:
    arr = np.asarray(ixy)
    if arr.shape != (2,):
        raise ValueError(f"{name} must be a pair (ix, iy), got shape {arr.shape}")
    if not np.issubdtype(arr.dtype, np.integer):
        if not np.all(np.isfinite(arr)) or not np.all(arr == np.round(arr)):
            raise ValueError(f"{name} must be integer cell indices, got {ixy!r}")
    return int(arr[0]), int(arr[1])


def astar_cells(occupied: NDArray[np.bool_], start_ixy: tuple[int, int] | NDArray[np.integer],
                goal_ixy: tuple[int, int] | NDArray[np.integer]) -> GridPath:
    """Optimal 8-connected path between two cells, without corner cutting.

    Args:
        occupied: ``(H, W)`` array, True (nonzero) where blocked; indexed ``[iy, ix]``.
        start_ixy: start cell ``(ix, iy)``.
        goal_ixy: goal cell ``(ix, iy)``.

    Returns:
        A :class:`GridPath`. Failures are reported through its status (``OUT_OF_BOUNDS`` is
        checked first, then ``START_BLOCKED``, then ``GOAL_BLOCKED``, then the search may give
        ``NO_PATH``), never as a short or empty path with status ``FOUND``. ``start == goal`` on a
        free cell gives a one-cell path of length 0.

    Thread-safe: calls on grids of the same size share locked work arrays, and a call that finds
    them busy uses private ones.

    Raises:
        ValueError: if ``occupied`` is not 2-D (or has 2**31 cells or more) or a cell is not a
            pair of integers.
    """
    occ = np.ascontiguousarray(occupied, dtype=np.bool_)
    if occ.ndim != 2:
        raise ValueError(f"occupied must be a 2-D array, got shape {occ.shape}")
    if occ.flags.writeable:
        # One compiled signature: numba specialises on read-only arrays (OccupancyGrid's are).
        occ = occ.view()
        occ.setflags(write=False)
    sx, sy = _as_cell(start_ixy, "start_ixy")
    gx, gy = _as_cell(goal_ixy, "goal_ixy")
    h, w = occ.shape
    if h * w >= 2**31 - 1:
        raise ValueError(f"grid too large for int32 cell indices: {h} x {w}")
    if not (0 <= sx < w and 0 <= sy < h and 0 <= gx < w and 0 <= gy < h):
        return GridPath.failure(PathStatus.OUT_OF_BOUNDS)
    if occ[sy, sx]:
        return GridPath.failure(PathStatus.START_BLOCKED)
    if occ[gy, gx]:
        return GridPath.failure(PathStatus.GOAL_BLOCKED)
    ws = _workspace(h * w)
    if ws.lock.acquire(blocking=False):
        try:
            code, cells, length, expanded = _run_kernel(occ, sx, sy, gx, gy, ws)
        finally:
            ws.lock.release()
    else:  # another thread is searching a grid of this size: use private arrays
        code, cells, length, expanded = _run_kernel(occ, sx, sy, gx, gy, _Workspace(h * w))
    if code != _K_FOUND:
        return GridPath.failure(PathStatus.NO_PATH, int(expanded))
    cells.setflags(write=False)
    return GridPath(PathStatus.FOUND, cells, float(length), int(expanded))


def _run_kernel(occ: NDArray[np.bool_], sx: int, sy: int, gx: int, gy: int,
                ws: _Workspace) -> tuple[int, IntArray, float, int]:
    gen = ws.next_gen()
    return _astar_kernel(occ, sx, sy, gx, gy, ws.g_cost, ws.n_straight, ws.n_diag, ws.parent,
                         ws.pos, ws.stamp, gen, ws.hn, ws.hf, ws.hg)


def path_length_cells(cells: NDArray[np.integer]) -> float:
    """Length of a cell path in cell units (sum of 1 / ``sqrt(2)`` steps)."""
    c = np.asarray(cells, dtype=np.int64)
    if len(c) < 2:
        return 0.0
    d = np.abs(np.diff(c, axis=0))
    return float(np.sum(np.where((d[:, 0] > 0) & (d[:, 1] > 0), _SQRT2, 1.0)))


@dataclass(frozen=True, eq=False)
class WorldPath:
    """A planned path in world coordinates (metres).

    Attributes:
        status: outcome; only :attr:`PathStatus.FOUND` carries points.
        points: ``(n, 2)`` float world points: the exact start, the centres of the intermediate
            cells, the exact goal. Always ``n >= 2`` when found (``[start, goal]`` when both lie
            in the same cell); ``(0, 2)`` on failure.
        length_m: Euclidean length of the ``points`` polyline; ``math.inf`` on failure.
        cells: ``(n, 2)`` int64 cells ``(ix, iy)`` the A* path visits (one per point, except the
            single-cell case where both points share the one cell); ``(0, 2)`` on failure.
        expanded: cells expanded by A*.
    """

    status: PathStatus
    points: FloatArray
    length_m: float
    cells: IntArray
    expanded: int = 0

    @property
    def found(self) -> bool:
        """True when a path was found."""
        return self.status is PathStatus.FOUND


def plan_path(grid: OccupancyGrid, start_xy: tuple[float, float] | FloatArray,
              goal_xy: tuple[float, float] | FloatArray, *, inflate_m: float = 0.0) -> WorldPath:
    """Plan a collision-free path between two world points with A*.

    The grid is first inflated by ``inflate_m`` (the robot's footprint radius, see
    :meth:`OccupancyGrid.inflated`), then A* runs on the cells containing the two points.

    A start or goal cell that is free in the raw grid but blocked after inflation (the robot
    stands closer than ``inflate_m`` to a wall) is reported as ``START_BLOCKED`` /
    ``GOAL_BLOCKED``: the planner does not try to escape from the inflated zone, the caller decides
    (e.g. plan with a smaller radius). Non-finite coordinates count as ``OUT_OF_BOUNDS``.

    Consecutive points of a found path are joined by segments that stay inside free cells of the
    inflated grid: straight steps stay in one row/column, and diagonal steps only cross the free
    2 x 2 block that the no-corner-cutting rule guarantees.

    Args:
        grid: the occupancy grid.
        start_xy: start position in metres.
        goal_xy: goal position in metres.
        inflate_m: obstacle inflation radius in metres (>= 0).

    Returns:
        A :class:`WorldPath`.

    Raises:
        ValueError: if ``inflate_m`` is negative or not finite.
    """
    if not math.isfinite(inflate_m) or inflate_m < 0:
        raise ValueError(f"inflate_m must be a finite number >= 0, got {inflate_m}")
    start = np.asarray(start_xy, dtype=np.float64).reshape(2)
    goal = np.asarray(goal_xy, dtype=np.float64).reshape(2)
    empty_pts = np.empty((0, 2), dtype=np.float64)
    empty_pts.setflags(write=False)
    if not (np.all(np.isfinite(start)) and np.all(np.isfinite(goal))):
        return WorldPath(PathStatus.OUT_OF_BOUNDS, empty_pts, math.inf, _empty_cells())
    cgrid = grid.inflated(inflate_m) if inflate_m > 0 else grid
    s_cell = cgrid.world_to_cell(start)
    g_cell = cgrid.world_to_cell(goal)
    res = astar_cells(cgrid.occupied, s_cell, g_cell)
    if not res.found:
        return WorldPath(res.status, empty_pts, math.inf, _empty_cells(), res.expanded)
    pts = cgrid.cell_to_world(res.cells)
    if len(pts) == 1:
        pts = np.stack([start, goal])
    else:
        pts[0] = start
        pts[-1] = goal
    length = float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))
    pts.setflags(write=False)
    return WorldPath(PathStatus.FOUND, pts, length, res.cells, res.expanded)
