"""Key sub-goals, exact segment collision checks and path tracking."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fuzzydwa.planning.route.astar import plan_path
from fuzzydwa.planning.route.subgoals import PathTracker, key_subgoals, segments_collision_free
from fuzzydwa.world.grid import OccupancyGrid, from_array, load_movingai, load_movingai_scen

REPO = Path(__file__).resolve().parents[3]
MOVINGAI = REPO.parent / "shared" / "data" / "movingai"


def _need(path: Path) -> Path:
    if not path.exists():
        pytest.skip(f"external data not found: {path} (expected ../shared/data beside the "
                    f"checkout, see shared/data/README.md)")
    return path


def _chain(start: np.ndarray, keys: np.ndarray) -> np.ndarray:
    return np.vstack([np.asarray(start)[None], keys])


def _all_free(grid: OccupancyGrid, pts: np.ndarray) -> bool:
    return bool(segments_collision_free(grid, pts[:-1], pts[1:]).all())


def _dense_free(grid: OccupancyGrid, a: np.ndarray, b: np.ndarray, n: int = 4000) -> bool:
    t = np.linspace(0.0, 1.0, n)[:, None]
    return not grid.is_occupied_at(a + t * (b - a)).any()


# -- segments_collision_free ------------------------------------------------------------------

def test_segment_checks_basic_cases() -> None:
    occ = np.zeros((4, 4), dtype=bool)
    occ[2, 2] = True  # cell spanning x 2..3, y 2..3
    g = from_array(occ, 1.0)
    starts = np.array([[0.5, 0.5], [0.5, 0.5], [0.5, 2.5], [0.5, 3.0], [1.0, 0.5], [0.5, 0.5]])
    ends = np.array([[3.5, 0.5], [3.5, 3.5], [3.5, 2.5], [3.5, 3.0], [1.0, 3.5], [4.5, 0.5]])
    free = segments_collision_free(g, starts, ends)
    # along the bottom; through the blocked cell; through it horizontally; along its top edge
    # (touching counts as blocked); along a free vertical grid line; leaving the grid
    assert free.tolist() == [True, False, False, False, True, False]
    assert segments_collision_free(g, np.array([0.5, 0.5]), np.array([1.5, 1.5])).shape == ()


def test_segment_through_corner_point_is_blocked() -> None:
    occ = np.array([[False, True], [True, False]])  # diagonal blocks touching at (1, 1)
    g = from_array(occ, 1.0)
    assert not bool(segments_collision_free(g, np.array([0.5, 0.5]), np.array([1.5, 1.5])))
    assert bool(segments_collision_free(g, np.array([0.2, 0.5]), np.array([0.8, 0.5])))


def test_segment_check_never_misses_what_dense_sampling_finds() -> None:
    rng = np.random.default_rng(7)
    occ = rng.random((30, 30)) < 0.08
    g = from_array(occ, 0.2, (-1.0, 0.5))
    a = rng.uniform([-1.0, 0.5], [5.0, 6.5], size=(300, 2))
    b = rng.uniform([-1.0, 0.5], [5.0, 6.5], size=(300, 2))
    exact = segments_collision_free(g, a, b)
    dense = np.array([_dense_free(g, a[i], b[i]) for i in range(len(a))])
    assert not np.any(exact & ~dense), "exact says free where a sample hits an obstacle"
    assert exact.sum() > 10 and (~exact).sum() > 10


# -- key_subgoals -----------------------------------------------------------------------------

def _l_corridor() -> OccupancyGrid:
    occ = np.ones((21, 21), dtype=bool)
    occ[0:3, :] = False  # bottom corridor, rows y 0..3
    occ[:, 18:21] = False  # right corridor, x 18..21
    return from_array(occ, 1.0)


def test_l_shaped_path_keeps_the_corner() -> None:
    grid = _l_corridor()
    start, goal = np.array([1.5, 1.5]), np.array([19.5, 19.5])
    path = plan_path(grid, start, goal)
    assert path.found
    keys = key_subgoals(path.points, grid, max_spacing_m=100.0)
    assert np.array_equal(keys[-1], goal)
    assert len(keys) <= 3
    # the inner corner of the L is at (18, 3): the path must turn there
    d_corner = np.hypot(*(keys[:-1] - [18.0, 3.0]).T)
    assert d_corner.min() < 1.6
    assert _all_free(grid, _chain(start, keys))


def test_staircase_is_simplified_in_open_space() -> None:
    grid = from_array(np.zeros((20, 20), dtype=bool), 0.5)
    path = plan_path(grid, (0.3, 0.3), (9.7, 4.1))
    assert len(path.points) > 10
    keys = key_subgoals(path.points, grid, max_spacing_m=100.0)
    assert keys.tolist() == [[9.7, 4.1]], "open space: straight to the goal"


def test_long_straight_corridor_gets_intermediate_points() -> None:
    occ = np.ones((5, 64), dtype=bool)
    occ[1:4, 1:63] = False  # corridor 3 cells wide, 62 long, at 0.25 m: 15.5 m
    grid = from_array(occ, 0.25)
    start, goal = np.array([0.375, 0.625]), np.array([15.625, 0.625])
    path = plan_path(grid, start, goal)
    keys = key_subgoals(path.points, grid, max_spacing_m=4.0)
    chain = _chain(start, keys)
    gaps = np.hypot(*np.diff(chain, axis=0).T)
    assert len(keys) >= 4  # at least ceil(15.25 / 4) - 1 = 3 intermediate points + goal
    assert gaps.max() <= 4.0 + 1e-9
    assert gaps.min() > 1.0
    assert np.array_equal(keys[-1], goal)
    assert _all_free(grid, chain)


def test_intermediate_points_prefer_clearance() -> None:
    # A straight run along y = 5.5 with pillars just below the path every 4 m: the inserted key
    # points should sit between the pillars, not next to them.
    occ = np.zeros((11, 60), dtype=bool)
    occ[4, 2:60:4] = True
    grid = from_array(occ, 1.0)
    start, goal = np.array([0.5, 5.5]), np.array([59.5, 5.5])
    path = plan_path(grid, start, goal)
    keys = key_subgoals(path.points, grid, max_spacing_m=4.0)
    inner = keys[:-1]
    assert len(inner) >= 14
    clear = grid.distance.lookup(inner)
    # every inserted point sits where the path is farthest from the pillars ...
    assert clear.min() == pytest.approx(grid.distance.lookup(path.points).max())
    # ... unlike evenly spaced points
    frac = np.arange(1, len(inner) + 1)[:, None] / (len(inner) + 1)
    even = grid.distance.lookup(start + frac * (goal - start))
    assert clear.mean() > even.mean() + 0.1
    assert _all_free(grid, _chain(start, keys))
    assert np.hypot(*np.diff(_chain(start, keys), axis=0).T).max() <= 4.0 + 1e-9


def test_inflate_argument_uses_inflated_grid() -> None:
    occ = np.zeros((40, 40), dtype=bool)
    occ[10:30, 18:22] = True
    grid = from_array(occ, 0.1)
    start, goal = (0.5, 2.0), (3.5, 2.0)
    path = plan_path(grid, start, goal, inflate_m=0.3)
    keys = key_subgoals(path.points, grid, inflate_m=0.3)
    assert _all_free(grid.inflated(0.3), _chain(np.asarray(start), keys))


def test_degenerate_inputs() -> None:
    grid = from_array(np.zeros((4, 4), dtype=bool), 1.0)
    assert key_subgoals(np.array([[1.0, 1.0]]), grid).tolist() == [[1.0, 1.0]]
    assert key_subgoals(np.array([[1.0, 1.0], [1.0, 1.0]]), grid).tolist() == [[1.0, 1.0]]
    with pytest.raises(ValueError):
        key_subgoals(np.zeros((0, 2)), grid)
    with pytest.raises(ValueError):
        key_subgoals(np.zeros((3, 3)), grid)
    with pytest.raises(ValueError):
        key_subgoals(np.array([[0.5, 0.5], [2.5, 2.5]]), grid, max_spacing_m=0.0)


@pytest.mark.parametrize("name", ["arena", "den312d"])
def test_movingai_key_points_are_collision_free(name: str) -> None:
    grid = load_movingai(_need(MOVINGAI / "maps" / f"{name}.map"))
    rows = load_movingai_scen(_need(MOVINGAI / "scen" / f"{name}.map.scen"))
    h = grid.shape[0]
    for q in rows[::25]:
        s = np.array([q.start[0] + 0.5, h - 0.5 - q.start[1]])
        g = np.array([q.goal[0] + 0.5, h - 0.5 - q.goal[1]])
        path = plan_path(grid, s, g)
        assert path.found
        keys = key_subgoals(path.points, grid, max_spacing_m=6.0)
        chain = _chain(s, keys)
        assert np.array_equal(keys[-1], g)
        assert _all_free(grid, chain)
        assert np.hypot(*np.diff(chain, axis=0).T).max() <= 6.0 + 1e-9
        assert len(keys) <= len(path.points)


# -- PathTracker ------------------------------------------------------------------------------

L_PATH = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 3.0]])


def test_projection_on_l_path() -> None:
    tr = PathTracker(L_PATH)
    assert tr.length_m == 7.0
    s, d, c = tr.project((2.0, 0.5))
    assert (s, d) == pytest.approx((2.0, 0.5)) and c == pytest.approx([2.0, 0.0])
    s, d, c = tr.project((5.0, 2.0))
    assert (s, d) == pytest.approx((6.0, 1.0)) and c == pytest.approx([4.0, 2.0])
    s, d, c = tr.project((-1.0, -1.0))
    assert s == 0.0 and d == pytest.approx(math.sqrt(2)) and c == pytest.approx([0.0, 0.0])
    assert tr.point_at(5.0) == pytest.approx([4.0, 1.0])
    assert tr.point_at(np.array([-1.0, 3.0, 99.0])) == pytest.approx(
        np.array([[0.0, 0.0], [3.0, 0.0], [4.0, 3.0]]))


def test_distance_to_path_batch_matches_single() -> None:
    rng = np.random.default_rng(1)
    tr = PathTracker(L_PATH)
    pts = rng.uniform(-2, 6, size=(257, 2))
    d = tr.distance_to_path(pts)
    assert d.shape == (257,)
    single = np.array([tr.project(p).lateral_m for p in pts])
    assert np.allclose(d, single)
    # brute force on a dense resampling of the polyline
    dense = tr.point_at(np.linspace(0, tr.length_m, 70001))
    brute = np.min(np.hypot(pts[:, None, 0] - dense[None, :, 0],
                            pts[:, None, 1] - dense[None, :, 1]), axis=1)
    assert np.allclose(d, brute, atol=1e-3)
    s, lat, c = tr.project_many(pts)
    assert np.allclose(lat, d) and np.allclose(np.hypot(*(pts - c).T), d)
    assert tr.distance_to_path(pts.reshape(257, 1, 2)).shape == (257, 1)


def test_lookahead_is_monotone() -> None:
    tr = PathTracker(L_PATH)
    p1 = tr.lookahead_point((1.0, 0.2), 1.0)
    assert p1 == pytest.approx([2.0, 0.0])
    assert tr.progress_s == pytest.approx(1.0)
    # robot drifts backwards: the look-ahead point does not move back
    p2 = tr.lookahead_point((0.2, -0.1), 1.0)
    assert p2 == pytest.approx([2.0, 0.0])
    # further along, onto the second leg, then the end
    p3 = tr.lookahead_point((4.2, 1.0), 1.0)
    assert p3 == pytest.approx([4.0, 2.0])
    p4 = tr.lookahead_point((4.0, 2.9), 1.0)
    assert p4 == pytest.approx([4.0, 3.0])
    tr.reset()
    assert tr.progress_s == 0.0
    rng = np.random.default_rng(0)
    last = -1.0
    for x in rng.uniform(-1, 5, size=200):
        tr.lookahead_point((x, 0.3), 0.5)
        assert tr.progress_s >= last
        last = tr.progress_s
    with pytest.raises(ValueError):
        tr.lookahead_point((0.0, 0.0), -1.0)


def test_lookahead_window_on_u_turn() -> None:
    # a U: out along y = 0, back along y = 0.4; near the start the return leg is closer
    u = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 0.4], [0.0, 0.4]])
    free_search = PathTracker(u)
    windowed = PathTracker(u, search_window_m=2.0)
    q = (1.0, 0.35)
    free_search.lookahead_point(q, 0.5)
    windowed.lookahead_point(q, 0.5)
    assert free_search.progress_s > 15.0  # jumped to the return leg
    assert windowed.progress_s == pytest.approx(1.0)
    with pytest.raises(ValueError):
        PathTracker(u, search_window_m=0.0)


def test_tracker_degenerate_paths() -> None:
    one = PathTracker(np.array([[1.0, 2.0]]))
    assert one.length_m == 0.0
    assert one.project((4.0, 6.0)).lateral_m == pytest.approx(5.0)
    assert one.lookahead_point((0.0, 0.0), 3.0) == pytest.approx([1.0, 2.0])
    assert one.distance_to_path(np.array([[1.0, 2.0], [1.0, 3.0]])) == pytest.approx([0.0, 1.0])
    dup = PathTracker(np.array([[0.0, 0.0], [0.0, 0.0], [2.0, 0.0]]))
    assert dup.project((1.0, 1.0)).s_m == pytest.approx(1.0)
    assert dup.point_at(0.0) == pytest.approx([0.0, 0.0])
    with pytest.raises(ValueError):
        PathTracker(np.zeros((0, 2)))


def _segment_free_reference(occ: np.ndarray, ax: float, ay: float, bx: float, by: float
                            ) -> bool:
    """The rule of subgoals._segment_free, spelled out.

    Every grid-line crossing sorted, the ends, and the midpoint of each two consecutive
    parameters.
    """
    h, w = occ.shape
    dx, dy = bx - ax, by - ay
    ts = [0.0]
    for lo_a, hi_a, a, d in ((min(ax, bx), max(ax, bx), ax, dx), (min(ay, by), max(ay, by), ay,
                                                                    dy)):
        lo = math.floor(lo_a)
        for j in range(1, int(math.floor(hi_a) - lo) + 1):
            ts.append(min(max(((lo + j) - a) / d, 0.0), 1.0))
    ts = sorted(ts) + [1.0]

    def blocked(px: float, py: float) -> bool:
        xs = range(math.floor(px - 1e-9), math.floor(px + 1e-9) + 1)
        ys = range(math.floor(py - 1e-9), math.floor(py + 1e-9) + 1)
        return any(not (0 <= x < w and 0 <= y < h) or occ[y, x] for x in xs for y in ys)

    prev = 0.0
    for k, t in enumerate(ts):
        pts = [t] if k == 0 else [0.5 * (t + prev), t]
        if any(blocked(ax + u * dx, ay + u * dy) for u in pts):
            return False
        prev = t
    return True


def test_segment_kernel_follows_its_rule() -> None:
    """The compiled supercover test (crossings merged, each worked out once) against the rule."""
    from fuzzydwa.planning.route.subgoals import _segments_free_kernel

    rng = np.random.default_rng(5)
    for _ in range(40):
        h, w = (int(v) for v in rng.integers(4, 30, 2))
        occ = rng.random((h, w)) < float(rng.choice([0.0, 0.03, 0.15]))
        a = rng.uniform(-1.0, max(h, w) + 1.0, (200, 2))
        b = rng.uniform(-1.0, max(h, w) + 1.0, (200, 2))
        a[:50] = np.round(a[:50])  # on grid lines and corners
        b[:25] = np.round(b[:25])
        b[100:130, 0] = a[100:130, 0]  # vertical and horizontal
        b[130:160, 1] = a[130:160, 1]
        got = np.empty(len(a), dtype=bool)
        _segments_free_kernel(occ, np.ascontiguousarray(a), np.ascontiguousarray(b), got)
        want = [_segment_free_reference(occ, *a[i], *b[i]) for i in range(len(a))]
        assert got.tolist() == want


def _fill_reference(a, b, originals, grid, clearance, max_spacing_m, clearance_tol_m):
    """The intermediate key points of a long run, as NumPy computed them before the kernel."""
    out = []
    prev = a
    step = 0.5 * grid.resolution_m
    slack = 1e-12 * max_spacing_m
    max_steps = math.ceil(float(math.hypot(*(b - a))) / max_spacing_m) + 1
    for _ in range(max_steps):
        rem = float(math.hypot(*(b - prev)))
        if rem <= max_spacing_m:
            break
        pieces = math.ceil(rem / max_spacing_m - 1e-9)
        ideal = rem / pieces
        t = np.linspace(0.0, max_spacing_m, max(2, math.ceil(max_spacing_m / step) + 1))
        t = np.unique(np.concatenate([t, [ideal]]))
        t = t[(t > 0) & (t < rem)]
        cand_seg = prev + t[:, None] * ((b - prev) / rem)
        cand = np.concatenate([cand_seg, originals], axis=0)
        d_prev = np.hypot(*(cand - prev).T)
        d_goal = np.hypot(*(b - cand).T)
        ok = ((d_prev <= max_spacing_m + slack) & (d_prev >= 0.5 * ideal - slack)
              & (d_goal <= (pieces - 1) * max_spacing_m + slack))
        n_seg = len(cand_seg)
        off = np.flatnonzero(ok[n_seg:]) + n_seg
        if len(off):
            vis = (segments_collision_free(grid, np.repeat(prev[None], len(off), axis=0),
                                           cand[off])
                   & segments_collision_free(grid, cand[off],
                                             np.repeat(b[None], len(off), axis=0)))
            ok[off[~vis]] = False
        if not ok.any():
            ok[np.argmin(np.abs(d_prev[:n_seg] - ideal))] = True
        idx = np.flatnonzero(ok)
        c = clearance.lookup(cand[idx])
        near_best = idx[c >= c.max() - clearance_tol_m]
        best = near_best[np.argmin(np.abs(d_prev[near_best] - ideal))]
        prev = cand[best].copy()
        out.append(prev)
    return out


def test_long_runs_are_filled_as_numpy_filled_them() -> None:
    """The compiled candidate search of a long run gives the NumPy version's points, bit for bit."""
    from fuzzydwa.planning.route.subgoals import _fill_long_segment

    rng = np.random.default_rng(9)
    checked = 0
    for _ in range(60):
        h, w = (int(v) for v in rng.integers(30, 90, 2))
        res = float(rng.choice([0.05, 0.1, 0.2]))
        occ = rng.random((h, w)) < float(rng.choice([0.0, 0.02, 0.08]))
        grid = OccupancyGrid(occ, res, (float(rng.normal()), float(rng.normal())))
        free = np.argwhere(~occ)
        i, j = rng.choice(len(free), 2, replace=False)
        start = tuple(np.asarray(grid.origin_xy_m) + (free[i][::-1] + 0.5) * res)
        goal = tuple(np.asarray(grid.origin_xy_m) + (free[j][::-1] + 0.5) * res)
        route = plan_path(grid, start, goal, inflate_m=0.0)
        if not route.found or len(route.points) < 3:
            continue
        pts = np.asarray(route.points, dtype=float)
        for spacing in (0.5, 1.0, 4.0):
            k1 = len(pts) - 1
            args = (pts[0], pts[k1], pts[1:k1], grid, grid.distance, spacing, 0.05 * res)
            got, want = _fill_long_segment(*args), _fill_reference(*args)
            assert len(got) == len(want)
            for p, q in zip(got, want, strict=True):
                np.testing.assert_array_equal(p.view(np.int64), q.view(np.int64))
            checked += len(want)
    assert checked > 50
