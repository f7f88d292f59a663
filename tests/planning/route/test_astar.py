"""A* on cells and in world coordinates, against hand-made cases, an independent Dijkstra oracle
and the optimal lengths of the Moving AI benchmarks."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

from fuzzydwa.planning.route.astar import (
    GridPath,
    PathStatus,
    SearchWorkspace,
    astar_cells,
    path_length_cells,
    plan_path,
)
from fuzzydwa.world.grid import from_array, load_movingai, load_movingai_scen

REPO = Path(__file__).resolve().parents[3]
MOVINGAI = REPO.parent / "shared" / "data" / "movingai"
SQRT2 = math.sqrt(2.0)


def _need(path: Path) -> Path:
    if not path.exists():
        pytest.skip(f"external data not found: {path} (expected ../shared/data beside the "
                    f"checkout, see shared/data/README.md)")
    return path


def assert_valid_path(occ: np.ndarray, res: GridPath, start: tuple[int, int],
                      goal: tuple[int, int]) -> None:
    """The path is a legal 8-connected, no-corner-cutting walk from start to goal."""
    assert res.found
    c = res.cells
    assert c.dtype == np.int64 and c.ndim == 2 and c.shape[1] == 2
    assert tuple(c[0]) == start and tuple(c[-1]) == goal
    assert not occ[c[:, 1], c[:, 0]].any()
    d = np.diff(c, axis=0)
    assert np.all(np.abs(d).max(axis=1) == 1), "every step moves to an 8-neighbour"
    diag = (d[:, 0] != 0) & (d[:, 1] != 0)
    a = c[:-1][diag]
    dd = d[diag]
    assert not occ[a[:, 1], a[:, 0] + dd[:, 0]].any(), "corner cut (x neighbour blocked)"
    assert not occ[a[:, 1] + dd[:, 1], a[:, 0]].any(), "corner cut (y neighbour blocked)"
    assert res.length_cells == pytest.approx(path_length_cells(c), abs=1e-9)


# -- hand-made grids -------------------------------------------------------------------------

def test_straight_corridor() -> None:
    occ = np.zeros((1, 6), dtype=bool)
    res = astar_cells(occ, (0, 0), (5, 0))
    assert_valid_path(occ, res, (0, 0), (5, 0))
    assert res.length_cells == 5.0
    assert len(res.cells) == 6


def test_diagonal_open_grid() -> None:
    occ = np.zeros((5, 5), dtype=bool)
    res = astar_cells(occ, (0, 0), (4, 4))
    assert_valid_path(occ, res, (0, 0), (4, 4))
    assert res.length_cells == pytest.approx(4 * SQRT2, abs=1e-12)
    assert res.cells.tolist() == [[i, i] for i in range(5)]


def test_octile_mixed_move() -> None:
    occ = np.zeros((4, 8), dtype=bool)
    res = astar_cells(occ, (0, 0), (7, 3))
    assert_valid_path(occ, res, (0, 0), (7, 3))
    assert res.length_cells == pytest.approx(4 + 3 * SQRT2, abs=1e-12)


def test_corner_cutting_forbidden_with_one_orthogonal_blocked() -> None:
    occ = np.zeros((2, 2), dtype=bool)
    occ[0, 1] = True  # cell (ix=1, iy=0): one of the two cells the diagonal squeezes past
    res = astar_cells(occ, (0, 0), (1, 1))
    assert_valid_path(occ, res, (0, 0), (1, 1))
    assert res.length_cells == 2.0, "must go round via (0, 1), not cut the corner"
    assert res.cells.tolist() == [[0, 0], [0, 1], [1, 1]]
    occ2 = np.zeros((2, 2), dtype=bool)
    occ2[1, 0] = True  # the other orthogonal neighbour
    res2 = astar_cells(occ2, (0, 0), (1, 1))
    assert res2.cells.tolist() == [[0, 0], [1, 0], [1, 1]]


def test_diagonal_squeeze_between_two_blocks_is_no_path() -> None:
    occ = np.array([[False, True], [True, False]])
    res = astar_cells(occ, (0, 0), (1, 1))
    assert res.status is PathStatus.NO_PATH
    assert not res.found
    assert res.cells.shape == (0, 2)
    assert math.isinf(res.length_cells)
    assert res.expanded == 1


def test_no_path_across_wall() -> None:
    occ = np.zeros((5, 7), dtype=bool)
    occ[:, 3] = True
    res = astar_cells(occ, (0, 2), (6, 2))
    assert res.status is PathStatus.NO_PATH
    assert res.expanded == 15  # the whole left side was searched


def test_blocked_start_goal_and_bounds() -> None:
    occ = np.zeros((3, 3), dtype=bool)
    occ[1, 1] = True
    assert astar_cells(occ, (1, 1), (0, 0)).status is PathStatus.START_BLOCKED
    assert astar_cells(occ, (0, 0), (1, 1)).status is PathStatus.GOAL_BLOCKED
    for s, g in [((-1, 0), (0, 0)), ((0, 0), (3, 0)), ((0, 3), (0, 0)), ((0, 0), (0, -1))]:
        r = astar_cells(occ, s, g)
        assert r.status is PathStatus.OUT_OF_BOUNDS
        assert r.cells.shape == (0, 2) and math.isinf(r.length_cells) and r.expanded == 0


def test_start_equals_goal() -> None:
    occ = np.zeros((3, 3), dtype=bool)
    res = astar_cells(occ, (2, 1), (2, 1))
    assert res.status is PathStatus.FOUND and res.found
    assert res.cells.tolist() == [[2, 1]]
    assert res.length_cells == 0.0


def test_bad_arguments() -> None:
    with pytest.raises(ValueError):
        astar_cells(np.zeros(4, dtype=bool), (0, 0), (1, 0))
    with pytest.raises(ValueError):
        astar_cells(np.zeros((2, 2), dtype=bool), (0.5, 0), (1, 0))  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        astar_cells(np.zeros((2, 2), dtype=bool), (0, 0, 0), (1, 0))  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        GridPath.failure(PathStatus.FOUND)


def test_deterministic_and_read_only() -> None:
    rng = np.random.default_rng(3)
    occ = rng.random((40, 40)) < 0.2
    occ[0, 0] = occ[39, 39] = False
    a = astar_cells(occ, (0, 0), (39, 39))
    b = astar_cells(occ.copy(), (0, 0), (39, 39))
    assert a.status == b.status
    assert np.array_equal(a.cells, b.cells) and a.expanded == b.expanded
    if a.found:
        with pytest.raises(ValueError):
            a.cells[0, 0] = 5


# -- independent oracle ------------------------------------------------------------------------

def _dijkstra_oracle(occ: np.ndarray, start: tuple[int, int]) -> np.ndarray:
    """Distances from ``start`` to every cell via scipy's Dijkstra on the explicit graph."""
    h, w = occ.shape
    free = ~occ
    rows: list[np.ndarray] = []
    cols: list[np.ndarray] = []
    wts: list[np.ndarray] = []
    iy, ix = np.mgrid[0:h, 0:w]
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            if dx == 0 and dy == 0:
                continue
            nx, ny = ix + dx, iy + dy
            ok = (nx >= 0) & (nx < w) & (ny >= 0) & (ny < h)
            ok &= free
            ok[ok] &= free[ny[ok], nx[ok]]
            if dx != 0 and dy != 0:
                ok[ok] &= free[iy[ok], nx[ok]] & free[ny[ok], ix[ok]]
            rows.append((iy * w + ix)[ok])
            cols.append((ny * w + nx)[ok])
            wts.append(np.full(int(ok.sum()), SQRT2 if dx and dy else 1.0))
    n = h * w
    graph = coo_matrix((np.concatenate(wts), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(n, n)).tocsr()
    dist = dijkstra(graph, indices=start[1] * w + start[0])
    return np.asarray(dist).reshape(h, w)


@pytest.mark.parametrize("seed", range(8))
def test_agrees_with_dijkstra_on_random_grids(seed: int) -> None:
    rng = np.random.default_rng(seed)
    h, w = int(rng.integers(5, 30)), int(rng.integers(5, 30))
    occ = rng.random((h, w)) < rng.uniform(0.1, 0.4)
    free = np.argwhere(~occ)  # (iy, ix)
    for _ in range(3):
        sy, sx = free[rng.integers(len(free))]
        dist = _dijkstra_oracle(occ, (int(sx), int(sy)))
        for gy, gx in free[rng.choice(len(free), size=min(15, len(free)), replace=False)]:
            res = astar_cells(occ, (int(sx), int(sy)), (int(gx), int(gy)))
            if math.isinf(dist[gy, gx]):
                assert res.status is PathStatus.NO_PATH
            else:
                assert_valid_path(occ, res, (int(sx), int(sy)), (int(gx), int(gy)))
                assert res.length_cells == pytest.approx(dist[gy, gx], abs=1e-9)


# -- Moving AI benchmarks ----------------------------------------------------------------------

@pytest.mark.parametrize("name", ["arena", "den312d", "Berlin_0_256", "maze512-32-0"])
def test_movingai_optimal_lengths(name: str) -> None:
    grid = load_movingai(_need(MOVINGAI / "maps" / f"{name}.map"))
    rows = load_movingai_scen(_need(MOVINGAI / "scen" / f"{name}.map.scen"))
    longest = max(r.bucket for r in rows)
    # every 50th row (fewer on the 6,170-row maze, to keep the suite fast; the benchmark script
    # checks all rows), plus all rows of the longest bucket
    stride = max(50, len(rows) // 40)
    sample = sorted(set(range(0, len(rows), stride))
                    | {i for i, r in enumerate(rows) if r.bucket == longest})
    h = grid.shape[0]
    occ = grid.occupied
    for i in sample:
        q = rows[i]
        s = (q.start[0], h - 1 - q.start[1])
        g = (q.goal[0], h - 1 - q.goal[1])
        res = astar_cells(occ, s, g)
        assert res.found, f"row {i}: {res.status}"
        assert abs(res.length_cells - q.optimal_length) < 1e-3, f"row {i}"
        assert_valid_path(occ, res, s, g)


# -- world coordinates -------------------------------------------------------------------------

def test_plan_path_world_coordinates() -> None:
    occ = np.zeros((10, 12), dtype=bool)
    occ[2:10, 5] = True  # wall with a gap at the bottom (iy 0..1)
    grid = from_array(occ, 0.5, (-1.0, 2.0))
    start, goal = (-0.7, 6.6), (4.8, 6.9)
    p = plan_path(grid, start, goal)
    assert p.found and p.status is PathStatus.FOUND
    assert p.points.dtype == np.float64 and p.points.shape[1] == 2
    assert p.points[0].tolist() == list(start) and p.points[-1].tolist() == list(goal)
    assert len(p.points) == len(p.cells)
    inner = grid.cell_to_world(p.cells[1:-1])
    assert np.allclose(p.points[1:-1], inner)
    assert np.array_equal(grid.world_to_cell(p.points), p.cells)
    assert p.length_m == pytest.approx(np.hypot(*np.diff(p.points, axis=0).T).sum())
    assert p.cells[:, 1].min() <= 1, "goes through the gap"
    assert not p.points.flags.writeable


def test_plan_path_same_cell_and_failures() -> None:
    grid = from_array(np.zeros((4, 4), dtype=bool), 1.0)
    p = plan_path(grid, (1.2, 1.3), (1.8, 1.9))
    assert p.found and p.points.shape == (2, 2) and len(p.cells) == 1
    assert p.length_m == pytest.approx(math.hypot(0.6, 0.6))
    assert plan_path(grid, (-0.5, 1.0), (2.0, 2.0)).status is PathStatus.OUT_OF_BOUNDS
    assert plan_path(grid, (1.0, 1.0), (2.0, 4.5)).status is PathStatus.OUT_OF_BOUNDS
    nan = plan_path(grid, (math.nan, 1.0), (2.0, 2.0))
    assert nan.status is PathStatus.OUT_OF_BOUNDS and nan.points.shape == (0, 2)
    assert math.isinf(nan.length_m)
    with pytest.raises(ValueError):
        plan_path(grid, (1.0, 1.0), (2.0, 2.0), inflate_m=-1.0)


def test_plan_path_inflation_blocks_start_near_wall() -> None:
    occ = np.zeros((10, 10), dtype=bool)
    occ[:, 0] = True
    grid = from_array(occ, 1.0)
    start, goal = (1.5, 5.5), (8.5, 5.5)  # start cell is free but 0.5 m from the wall
    assert plan_path(grid, start, goal).found
    r = plan_path(grid, start, goal, inflate_m=1.0)
    assert r.status is PathStatus.START_BLOCKED and not r.found
    r2 = plan_path(grid, goal, start, inflate_m=1.0)
    assert r2.status is PathStatus.GOAL_BLOCKED


def test_plan_path_inflation_keeps_clearance() -> None:
    occ = np.zeros((30, 30), dtype=bool)
    occ[10:20, 10:20] = True
    grid = from_array(occ, 0.1)
    p = plan_path(grid, (0.55, 1.55), (2.95, 1.45), inflate_m=0.3)
    assert p.found
    clearance = grid.distance.lookup(p.points)
    assert clearance.min() >= 0.3 - 1e-9
    plain = plan_path(grid, (0.55, 1.55), (2.95, 1.45))
    assert plain.length_m < p.length_m


def test_concurrent_calls_share_workspace_safely() -> None:
    from concurrent.futures import ThreadPoolExecutor

    rng = np.random.default_rng(11)
    occ = rng.random((60, 60)) < 0.25
    free = np.argwhere(~occ)
    pairs = [(tuple(int(v) for v in free[i][::-1]), tuple(int(v) for v in free[j][::-1]))
             for i, j in rng.integers(len(free), size=(80, 2))]
    expected = [astar_cells(occ, s, g) for s, g in pairs]
    shared = SearchWorkspace()  # one workspace for every thread: a busy one is not shared
    with ThreadPoolExecutor(max_workers=4) as pool:
        got = list(pool.map(lambda sg: astar_cells(occ, *sg, workspace=shared), pairs))
    for e, r in zip(expected, got, strict=True):
        assert e.status == r.status and np.array_equal(e.cells, r.cells)


# -- the kernel's order, exactness of its packed key, reuse of the search context --------------

def _reference_astar(occ: np.ndarray, start: tuple[int, int],
                     goal: tuple[int, int]) -> tuple[list[tuple[int, int]] | None, int]:
    """Plain heapq A* with the documented order (smaller f, larger g, smaller cell index).

    Costs are computed from integer step counts the same way as the kernel documents
    (``a + b * sqrt(2)``), stale heap entries are skipped. Returns (cells or None, expanded).
    """
    import heapq

    h, w = occ.shape
    (sx, sy), (gx, gy) = start, goal

    def h_pair(x: int, y: int) -> tuple[int, int]:
        ex, ey = abs(x - gx), abs(y - gy)
        return max(ex, ey) - min(ex, ey), min(ex, ey)

    s_idx, g_idx = sy * w + sx, gy * w + gx
    steps = {s_idx: (0, 0)}
    parent = {s_idx: s_idx}
    closed: set[int] = set()
    hs, hd = h_pair(sx, sy)
    heap = [(hs + hd * SQRT2, -0.0, s_idx)]
    expanded = 0
    while heap:
        _, _, cur = heapq.heappop(heap)
        if cur in closed:
            continue
        closed.add(cur)
        expanded += 1
        if cur == g_idx:
            path = [cur]
            while path[-1] != s_idx:
                path.append(parent[path[-1]])
            return [(i % w, i // w) for i in reversed(path)], expanded
        cy, cx = divmod(cur, w)
        cs, cd = steps[cur]
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                nx, ny = cx + dx, cy + dy
                if (dx == dy == 0) or not (0 <= nx < w and 0 <= ny < h) or occ[ny, nx]:
                    continue
                diag = dx != 0 and dy != 0
                if diag and (occ[cy, nx] or occ[ny, cx]):
                    continue
                nb = ny * w + nx
                if nb in closed:
                    continue
                ns, nd = (cs, cd + 1) if diag else (cs + 1, cd)
                ng = ns + nd * SQRT2
                if nb in steps and not ng < steps[nb][0] + steps[nb][1] * SQRT2:
                    continue
                steps[nb] = (ns, nd)
                parent[nb] = cur
                hs, hd = h_pair(nx, ny)
                heapq.heappush(heap, ((ns + hs) + (nd + hd) * SQRT2, -ng, nb))
    return None, expanded


@pytest.mark.parametrize("seed", range(6))
def test_same_expansion_order_as_plain_heapq_reference(seed: int) -> None:
    """Same cells and same expansion counts as the plain reference: the tie-break is the
    documented one (so paths do not depend on the heap's layout)."""
    rng = np.random.default_rng(100 + seed)
    h, w = int(rng.integers(1, 45)), int(rng.integers(1, 45))
    occ = rng.random((h, w)) < rng.uniform(0.0, 0.35)
    free = np.argwhere(~occ)
    if len(free) == 0:
        pytest.skip("no free cell")
    for _ in range(12):
        a, b = free[rng.integers(len(free))], free[rng.integers(len(free))]
        s, g = (int(a[1]), int(a[0])), (int(b[1]), int(b[0]))
        cells, expanded = _reference_astar(occ, s, g)
        res = astar_cells(occ, s, g)
        assert res.expanded == expanded
        if cells is None:
            assert res.status is PathStatus.NO_PATH
        else:
            assert res.cells.tolist() == [list(c) for c in cells]


def test_same_expansion_order_as_reference_on_open_ties() -> None:
    # An empty room has the most ties in f: the order among them decides the path.
    occ = np.zeros((25, 31), dtype=bool)
    occ[12, 5:26] = True
    for s, g in [((0, 0), (30, 24)), ((30, 0), (0, 24)), ((15, 0), (15, 24)), ((3, 20), (29, 2))]:
        cells, expanded = _reference_astar(occ, s, g)
        res = astar_cells(occ, s, g)
        assert cells is not None and res.cells.tolist() == [list(c) for c in cells]
        assert res.expanded == expanded


def test_same_expansion_order_as_reference_on_movingai_arena() -> None:
    grid = load_movingai(_need(MOVINGAI / "maps" / "arena.map"))
    rows = load_movingai_scen(_need(MOVINGAI / "scen" / "arena.map.scen"))
    h = grid.shape[0]
    occ = grid.occupied
    for q in rows[::16]:
        s, g = (q.start[0], h - 1 - q.start[1]), (q.goal[0], h - 1 - q.goal[1])
        cells, expanded = _reference_astar(occ, s, g)
        res = astar_cells(occ, s, g)
        assert cells is not None and res.cells.tolist() == [list(c) for c in cells]
        assert res.expanded == expanded


def _exact_less(a: tuple[int, int], b: tuple[int, int]) -> bool:
    """a[0] + a[1] sqrt(2) < b[0] + b[1] sqrt(2), in integer arithmetic."""
    p, q = a[0] - b[0], a[1] - b[1]  # sign of p + q sqrt(2)
    if p <= 0 and q <= 0:
        return p < 0 or q < 0
    if p >= 0 and q >= 0:
        return False
    return (p * p < 2 * q * q) if q < 0 else (p * p > 2 * q * q)


@pytest.mark.parametrize("shape", [(1, 300), (2, 7), (9, 9), (40, 64), (3, 1000)])
def test_packed_tie_key_orders_h_exactly(shape: tuple[int, int]) -> None:
    """The kernel's integer tie key orders every octile h pair of a grid as the reals do."""
    from fuzzydwa.planning.route.astar import _key_bits, _tie_scale

    h, w = shape
    s = _tie_scale(h, w)
    diag = SQRT2 * s
    pairs = [(hs, hd) for hd in range(min(h, w)) for hs in range(max(h, w))]
    keyed = sorted(pairs, key=lambda p: p[0] * s + int(p[1] * diag))
    for a, b in zip(keyed, keyed[1:], strict=False):
        assert _exact_less(a, b), (a, b)
    tie_bits, node_bits = _key_bits(h, w)
    assert max(p[0] * s + int(p[1] * diag) for p in pairs) < 2**tie_bits
    assert tie_bits + node_bits <= 64


def test_packed_key_limit() -> None:
    from fuzzydwa.planning.route.astar import _key_bits

    assert sum(_key_bits(512, 512)) <= 64
    assert sum(_key_bits(1, 2**31 - 2)) <= 64  # thin grids up to the int32 cell limit fit
    assert sum(_key_bits(32768, 32768)) <= 64
    assert sum(_key_bits(46340, 46340)) > 64  # astar_cells raises ValueError for these


def test_search_context_reuse_gives_identical_paths() -> None:
    """Interleaved queries on two maps of one size share the search context (stamps, never
    cleared); each result equals the one from a fresh context, failures included."""
    from fuzzydwa.planning.route import astar as mod

    rng = np.random.default_rng(5)
    maps = [rng.random((48, 52)) < 0.3 for _ in range(2)]
    maps[1][:, 26] = True  # a wall: many NO_PATH queries leave open cells behind
    queries = []
    for i in range(60):
        occ = maps[i % 2]
        free = np.argwhere(~occ)
        a, b = free[rng.integers(len(free))], free[rng.integers(len(free))]
        queries.append((occ, (int(a[1]), int(a[0])), (int(b[1]), int(b[0]))))
    workspace = mod.SearchWorkspace()
    shared = [astar_cells(occ, s, g, workspace=workspace) for occ, s, g in queries]
    assert any(r.status is PathStatus.NO_PATH for r in shared)
    assert sum(r.found for r in shared) > 20
    ws = workspace._arrays  # one set of arrays served all 60 searches
    assert ws is not None and len(ws.stamp) == 48 * 52 and ws.gen == len(queries)
    for (occ, s, g), r in zip(queries, shared, strict=True):
        view = occ.view()
        view.setflags(write=False)
        node_bits = mod._key_bits(48, 52)[1]
        fresh = mod._run_kernel(view, *s, *g, mod._Workspace(48 * 52), node_bits)
        assert (fresh[0] == 0) == r.found and fresh[3] == r.expanded
        assert np.array_equal(fresh[1], r.cells)
        if r.found:
            assert fresh[2] == r.length_cells
    # the generation counter wraps: stamps are cleared and results stay the same
    ws.gen = mod._STAMP_MAX_GEN - 2
    again = [astar_cells(occ, s, g, workspace=workspace) for occ, s, g in queries[:8]]
    assert ws.gen < 10
    for a, b in zip(again, shared[:8], strict=True):
        assert a.status == b.status and np.array_equal(a.cells, b.cells)
        assert a.expanded == b.expanded
    # a grid of another size gets arrays of its size
    astar_cells(np.zeros((5, 7), dtype=bool), (0, 0), (6, 4), workspace=workspace)
    assert workspace._arrays is not ws and len(workspace._arrays.stamp) == 35


def test_thin_and_border_grids_agree_with_dijkstra() -> None:
    # Cells on the border take the kernel's bounds-checked branch; thin grids are all border.
    rng = np.random.default_rng(8)
    for shape in [(1, 17), (17, 1), (2, 23), (23, 2), (3, 3)]:
        occ = rng.random(shape) < 0.15
        free = np.argwhere(~occ)
        sy, sx = free[0]
        dist = _dijkstra_oracle(occ, (int(sx), int(sy)))
        for gy, gx in free:
            res = astar_cells(occ, (int(sx), int(sy)), (int(gx), int(gy)))
            if math.isinf(dist[gy, gx]):
                assert res.status is PathStatus.NO_PATH
            else:
                assert_valid_path(occ, res, (int(sx), int(sy)), (int(gx), int(gy)))
                assert res.length_cells == pytest.approx(dist[gy, gx], abs=1e-9)


@pytest.mark.parametrize("name", ["Berlin_0_256", "maze512-32-0"])
def test_movingai_longest_rows_exact_without_corner_cuts(name: str) -> None:
    """The five longest rows of the issue's reference maps: the stored optimum within 1e-3,
    a legal walk with no corner cut."""
    grid = load_movingai(_need(MOVINGAI / "maps" / f"{name}.map"))
    rows = load_movingai_scen(_need(MOVINGAI / "scen" / f"{name}.map.scen"))
    h = grid.shape[0]
    occ = grid.occupied
    for q in sorted(rows, key=lambda r: -r.optimal_length)[:5]:
        s, g = (q.start[0], h - 1 - q.start[1]), (q.goal[0], h - 1 - q.goal[1])
        res = astar_cells(occ, s, g)
        assert_valid_path(occ, res, s, g)
        assert abs(res.length_cells - q.optimal_length) < 1e-3
