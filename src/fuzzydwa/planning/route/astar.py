"""Global path planning: A* on an 8-connected occupancy grid without corner cutting.

Move model (the one the Moving AI benchmarks assume, Sturtevant 2012): from a free cell the robot
may step to any of its 8 neighbours; a straight step costs 1 cell, a diagonal step ``sqrt(2)``
cells, and a diagonal step is allowed only when *both* orthogonal neighbours it passes between are
free (no corner cutting). The heuristic is the octile distance, which is consistent for this move
model, so A* with a closed set returns optimal paths.

Why a hand-written numba kernel: a pure-Python ``heapq`` A* over the 262,144 cells of a 512 x 512
map is far too slow (seconds for the longest ``maze512-32-0`` query, which expands ~240,000
cells, against under 20 ms for this kernel on the same machine), and no well-kept library offers
this exact move model: :class:`skimage.graph.MCP` (Dijkstra on cost arrays) takes diagonal
offsets without checking the orthogonal neighbours, so it cuts corners,
:func:`scipy.sparse.csgraph.dijkstra` needs the whole graph built as a sparse matrix per map and
has no goal-directed search, and ``pyastar2d`` (C++) charges a diagonal step the entered cell's
weight and cuts corners (benchmarks/bench_astar.py ``--vs pyastar2d`` compares with it). The
kernel keeps its binary heap (with decrease-key) in preallocated arrays and is compiled once
with ``@njit(cache=True)``. The work arrays are kept per grid size and reused (a generation
stamp marks which entries belong to the current search), so a short query on a large map costs
microseconds instead of clearing O(H * W) arrays.

Ties are broken deterministically: among open cells with equal ``f = g + h`` the one with the
larger ``g`` (closer to the goal) is expanded first, then the one with the smaller linear index.
"""

from __future__ import annotations

import enum
import functools
import math
import threading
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
    "SearchWorkspace",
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

_U = np.uint64
_STAMP_MAX_GEN = 2**30 - 2  # stamps hold 2 * gen (open) and 2 * gen + 1 (closed) in int32


def _tie_scale(h: int, w: int) -> int:
    """Fixed-point scale ``S`` of the packed tie-break key (see :func:`_astar_kernel`)."""
    return 3 * (min(h, w) - 1) + 3


@functools.lru_cache(maxsize=64)
def _key_bits(h: int, w: int) -> tuple[int, int]:
    """(bits of the largest tie value, bits of the largest cell index) for an ``h x w`` grid."""
    s = _tie_scale(h, w)
    big, small = max(h, w) - 1, min(h, w) - 1
    tie_max = big * s + int(small * (_SQRT2 * s)) + 1
    return tie_max.bit_length(), max(1, (h * w - 1).bit_length())


@njit(cache=True)
def _astar_kernel(occ: NDArray[np.bool_], sx: int, sy: int, gx: int, gy: int,
                  stamp: NDArray[np.int32], pos: NDArray[np.uint32], g_cost: FloatArray,
                  steps: IntArray, parent: NDArray[np.uint32], gen: int, heap_f: FloatArray,
                  heap_k: NDArray[np.uint64], scale: int, node_bits: int
                  ) -> tuple[int, IntArray, float, int]:
    """A* from (sx, sy) to (gx, gy) on ``occ[iy, ix]``; both cells are in bounds and free.

    Work arrays (length ``H * W``, indexed by the linear cell ``iy * W + ix``) are reused between
    searches without clearing: ``stamp`` is ``2 * gen`` for a cell seen (open) in this search and
    ``2 * gen + 1`` for a closed one; anything else means unseen, so the other entries of that cell
    are stale. ``pos`` is an open cell's heap slot, ``g_cost`` its best cost, ``steps`` the same
    cost as the exact pair ``(n_straight << 32) | n_diag``, ``parent`` its predecessor.

    Costs are kept exact: every float cost is computed from an integer pair as ``a + b * sqrt(2)``
    (the octile heuristic is a pair too: ``max - min`` straight and ``min`` diagonal steps). Since
    ``sqrt(2)`` is irrational, two f values are bitwise equal exactly when they are equal, so the
    tie-break is real and does not depend on the order in which floats were summed.

    Heap order: smaller f, then larger g, then smaller cell index. The heap is a binary min-heap
    with decrease-key on two parallel arrays: ``heap_f`` (f) and ``heap_k``, one unsigned key
    ``(tie << node_bits) | cell`` that holds the rest of the order. Among entries of equal f, a
    larger g is a smaller h, and h is the pair ``(hs, hd)`` of the cell's offset to the goal; ``tie
    = hs * scale + floor(hd * sqrt(2) * scale)`` orders distinct pairs exactly because
    ``|p + q sqrt(2)| > 1 / (2 sqrt(2) |q| + 1)`` for integers with ``|q| <= min(H, W) - 1`` and
    ``scale = 3 (min(H, W) - 1) + 3`` keeps that gap above the two floors' rounding. So one float
    and one integer comparison give the same total order as the three-way (f, g, cell) one, and
    the expansion order, the paths and the expansion counts are those of any A* with that order.

    Why it is written this way (measured on maze512-32-0, where a long query expands ~237,000
    cells): all of it is one function, because numba passes arrays to helper functions with
    reference counting that it fails to remove in this loop (helpers made it 3 to 6 times
    slower); indices are unsigned (``np.uint64``), because numba wraps negative signed indices on
    every array access (that code was about a quarter of the time); removing the root walks the
    hole down to a leaf along the smaller child (a choice LLVM compiles to conditional moves),
    then sifts the last entry up from there (bottom-up heapsort's trick: one comparison per level
    and no data-dependent branch, against two comparisons and a mispredicted branch per level).
    Neighbour moves are cell-index offsets, and the bounds are checked once per expansion (only
    cells on the grid's border take the checked branch). Together 2 to 3 times faster than the
    previous kernel (three-way comparisons, helper-function sifts, per-neighbour bounds checks),
    with the same expansions.

    Returns ``(status, cells (n, 2) as (ix, iy), length, expanded)``.
    """
    h, w = occ.shape
    occf = occ.reshape(h * w)
    one = _U(1)
    zero = _U(0)
    wu = _U(w)
    hu = _U(h)
    # neighbour k: E, W, N, S (straight), then NE, SE, NW, SW (diagonal); unsigned offsets wrap
    offs = (one, zero - one, wu, zero - wu, wu + one, one - wu, wu - one, zero - wu - one)
    dxs = (1, -1, 0, 0, 1, 1, -1, -1)
    dys = (0, 0, 1, -1, 1, -1, 1, -1)
    straight = np.int64(1) << 32
    sqrt2 = math.sqrt(2.0)
    tie_scale = _U(scale)
    tie_diag = sqrt2 * scale
    nbits = _U(node_bits)
    nmask = (one << nbits) - one
    open_tag = 2 * gen
    closed_tag = 2 * gen + 1

    start = _U(sy * w + sx)
    goal = _U(gy * w + gx)
    stamp[start] = open_tag
    g_cost[start] = 0.0
    steps[start] = 0
    parent[start] = start
    ddx = abs(sx - gx)
    ddy = abs(sy - gy)
    hmin0 = min(ddx, ddy)
    hs0 = max(ddx, ddy) - hmin0
    heap_f[0] = hs0 + hmin0 * sqrt2
    heap_k[0] = ((_U(hs0) * tie_scale + _U(hmin0 * tie_diag)) << nbits) | start
    pos[start] = 0
    size = one
    expanded = 0
    found = False

    while size > zero:
        cur = heap_k[0] & nmask
        size -= one
        stamp[cur] = closed_tag
        if size > zero:
            # Remove the root: move the hole down to a leaf along the smaller child ...
            i = zero
            c = one
            while c < size:
                r = c + one
                if r < size:
                    fr = heap_f[r]
                    fc = heap_f[c]
                    if (fr < fc) | ((fr == fc) & (heap_k[r] < heap_k[c])):
                        c = r
                heap_f[i] = heap_f[c]
                kc = heap_k[c]
                heap_k[i] = kc
                pos[kc & nmask] = i
                i = c
                c = i + i + one
            # ... and sift the last entry up from there.
            lf = heap_f[size]
            lk = heap_k[size]
            while i > zero:
                par = (i - one) >> one
                pf = heap_f[par]
                pk = heap_k[par]
                if lf < pf or (lf == pf and lk < pk):
                    heap_f[i] = pf
                    heap_k[i] = pk
                    pos[pk & nmask] = i
                    i = par
                else:
                    break
            heap_f[i] = lf
            heap_k[i] = lk
            pos[lk & nmask] = i
        expanded += 1
        if cur == goal:
            found = True
            break
        cyu = cur // wu
        cxu = cur - cyu * wu
        cx = np.int64(cxu)
        cy = np.int64(cyu)
        cur_steps = steps[cur]
        # Which of the 8 moves are legal: free target, and for a diagonal both orthogonal
        # neighbours free (no corner cutting). Bounds only matter on the border.
        if cxu > zero and cxu < wu - one and cyu > zero and cyu < hu - one:
            fe = not occf[cur + one]
            fw = not occf[cur - one]
            fn = not occf[cur + wu]
            fs = not occf[cur - wu]
        else:
            fe = cxu + one < wu and not occf[cur + one]
            fw = cxu > zero and not occf[cur - one]
            fn = cyu + one < hu and not occf[cur + wu]
            fs = cyu > zero and not occf[cur - wu]
        moves = 0
        if fe:
            moves |= 1
            if fn and not occf[cur + wu + one]:
                moves |= 16
            if fs and not occf[cur - wu + one]:
                moves |= 32
        if fw:
            moves |= 2
            if fn and not occf[cur + wu - one]:
                moves |= 64
            if fs and not occf[cur - wu - one]:
                moves |= 128
        if fn:
            moves |= 4
        if fs:
            moves |= 8
        for k in range(8):
            if not (moves >> k) & 1:
                continue
            nb = cur + offs[k]
            t = stamp[nb]
            if t == closed_tag:
                continue
            nsd = cur_steps + 1 if k >= 4 else cur_steps + straight
            ns = nsd >> 32
            nd = nsd & 0xFFFFFFFF
            ng = ns + nd * sqrt2
            if t != open_tag:  # unseen: a new heap entry at the end
                stamp[nb] = open_tag
                i = size
                size += one
            elif ng < g_cost[nb]:  # a shorter way to an open cell: decrease its key
                i = _U(pos[nb])
            else:
                continue
            g_cost[nb] = ng
            steps[nb] = nsd
            parent[nb] = cur
            ex = abs(cx + dxs[k] - gx)
            ey = abs(cy + dys[k] - gy)
            hmin = min(ex, ey)
            hs = max(ex, ey) - hmin
            nf = (ns + hs) + (nd + hmin) * sqrt2
            nk = ((_U(hs) * tie_scale + _U(hmin * tie_diag)) << nbits) | nb
            while i > zero:
                par = (i - one) >> one
                pf = heap_f[par]
                pk = heap_k[par]
                if nf < pf or (nf == pf and nk < pk):
                    heap_f[i] = pf
                    heap_k[i] = pk
                    pos[pk & nmask] = i
                    i = par
                else:
                    break
            heap_f[i] = nf
            heap_k[i] = nk
            pos[nb] = i

    if not found:
        return _K_NO_PATH, np.empty((0, 2), dtype=np.int64), np.inf, expanded

    count = 1
    node = goal
    while node != start:
        node = _U(parent[node])
        count += 1
    cells = np.empty((count, 2), dtype=np.int64)
    node = goal
    for j in range(count - 1, -1, -1):
        row = node // wu
        cells[j, 0] = node - row * wu
        cells[j, 1] = row
        node = _U(parent[node])
    return _K_FOUND, cells, g_cost[goal], expanded


class _Workspace:
    """The work arrays of searches on one grid size (44 bytes per cell).

    Nothing is cleared between searches (a generation stamp marks which entries are current), so
    replanning on a large map costs what the search touches, not ``O(H * W)``.
    """

    def __init__(self, n: int) -> None:
        self.stamp = np.zeros(n, dtype=np.int32)
        self.pos = np.empty(n, dtype=np.uint32)
        self.g_cost = np.empty(n, dtype=np.float64)
        self.steps = np.empty(n, dtype=np.int64)
        self.parent = np.empty(n, dtype=np.uint32)
        self.heap_f = np.empty(n, dtype=np.float64)
        self.heap_k = np.empty(n, dtype=np.uint64)
        self.gen = 0

    def next_gen(self) -> int:
        """A fresh search generation (stamps are cleared on the rare wrap-around)."""
        self.gen += 1
        if self.gen > _STAMP_MAX_GEN:
            self.stamp[:] = 0
            self.gen = 1
        return self.gen


class SearchWorkspace:
    """Work arrays that the A* searches of one owner reuse, one search after another.

    A search needs 44 bytes a cell. Given a workspace (``astar_cells(..., workspace=ws)``,
    ``plan_path(..., workspace=ws)``), consecutive searches on grids of one size reuse its
    arrays without clearing them (short queries on a 512 x 512 map then cost what they touch;
    allocating afresh adds about half), and the arrays follow the size last searched. Without
    one, a search allocates its own. Its owner holds it (a route follower, a batch of queries);
    nothing is shared between owners. A search that finds the workspace busy in another thread
    uses arrays of its own.
    """

    def __init__(self) -> None:
        self._arrays: _Workspace | None = None
        self._lock = threading.Lock()

    def _take(self, n: int) -> _Workspace | None:
        """The arrays for ``n`` cells, locked; None when another thread holds them."""
        if not self._lock.acquire(blocking=False):
            return None
        if self._arrays is None or len(self._arrays.stamp) != n:
            self._arrays = _Workspace(n)
        return self._arrays

    def _give_back(self) -> None:
        self._lock.release()


# ---------------------------------------------------------------------------------------------
# Python API
# ---------------------------------------------------------------------------------------------

def _as_cell(ixy: tuple[int, int] | NDArray[np.integer], name: str) -> tuple[int, int]:
    if type(ixy) is tuple and len(ixy) == 2 and type(ixy[0]) is int and type(ixy[1]) is int:
        return ixy[0], ixy[1]  # the common case, without numpy's conversions (a few us a call)
    arr = np.asarray(ixy)
    if arr.shape != (2,):
        raise ValueError(f"{name} must be a pair (ix, iy), got shape {arr.shape}")
    if not np.issubdtype(arr.dtype, np.integer):
        if not np.all(np.isfinite(arr)) or not np.all(arr == np.round(arr)):
            raise ValueError(f"{name} must be integer cell indices, got {ixy!r}")
    return int(arr[0]), int(arr[1])


def astar_cells(occupied: NDArray[np.bool_], start_ixy: tuple[int, int] | NDArray[np.integer],
                goal_ixy: tuple[int, int] | NDArray[np.integer], *,
                workspace: SearchWorkspace | None = None) -> GridPath:
    """Optimal 8-connected path between two cells, without corner cutting.

    Args:
        occupied: ``(H, W)`` array, True (nonzero) where blocked; indexed ``[iy, ix]``.
        start_ixy: start cell ``(ix, iy)``.
        goal_ixy: goal cell ``(ix, iy)``.
        workspace: work arrays to reuse (:class:`SearchWorkspace`); fresh ones when None.

    Returns:
        A :class:`GridPath`. Failures are reported through its status (``OUT_OF_BOUNDS`` is
        checked first, then ``START_BLOCKED``, then ``GOAL_BLOCKED``, then the search may give
        ``NO_PATH``), never as a short or empty path with status ``FOUND``. ``start == goal`` on a
        free cell gives a one-cell path of length 0.

    Thread-safe: a call that finds ``workspace`` busy in another thread uses arrays of its own.

    Raises:
        ValueError: if ``occupied`` is not 2-D, or has 2**31 cells or more, or is so large and
            square that the kernel's packed heap key does not fit in 64 bits (above about 2**30
            cells), or a cell is not a pair of integers.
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
    tie_bits, node_bits = _key_bits(h, w)
    if tie_bits + node_bits > 64:
        raise ValueError(f"grid too large for the 64-bit A* heap key: {h} x {w}")
    if not (0 <= sx < w and 0 <= sy < h and 0 <= gx < w and 0 <= gy < h):
        return GridPath.failure(PathStatus.OUT_OF_BOUNDS)
    if occ[sy, sx]:
        return GridPath.failure(PathStatus.START_BLOCKED)
    if occ[gy, gx]:
        return GridPath.failure(PathStatus.GOAL_BLOCKED)
    arrays = workspace._take(h * w) if workspace is not None else None
    try:
        code, cells, length, expanded = _run_kernel(occ, sx, sy, gx, gy,
                                                    arrays or _Workspace(h * w), node_bits)
    finally:
        if workspace is not None and arrays is not None:
            workspace._give_back()
    if code != _K_FOUND:
        return GridPath.failure(PathStatus.NO_PATH, int(expanded))
    cells.setflags(write=False)
    return GridPath(PathStatus.FOUND, cells, float(length), int(expanded))


def _run_kernel(occ: NDArray[np.bool_], sx: int, sy: int, gx: int, gy: int, ws: _Workspace,
                node_bits: int) -> tuple[int, IntArray, float, int]:
    gen = ws.next_gen()
    h, w = occ.shape
    return _astar_kernel(occ, sx, sy, gx, gy, ws.stamp, ws.pos, ws.g_cost, ws.steps, ws.parent,
                         gen, ws.heap_f, ws.heap_k, _tie_scale(h, w), node_bits)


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
              goal_xy: tuple[float, float] | FloatArray, *, inflate_m: float = 0.0,
              workspace: SearchWorkspace | None = None) -> WorldPath:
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
        workspace: A* work arrays to reuse (see :func:`astar_cells`).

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
    res = astar_cells(cgrid.occupied, s_cell, g_cell, workspace=workspace)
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
