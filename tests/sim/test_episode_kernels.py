"""The compiled pieces of an episode give what their plain NumPy formulations give, bit for bit.

Route following (projection on the path, path points by arc length, line of sight), the
supercover segment test of the key sub-goals, the range sensor's static cells, moving
obstacles read from a table, one-point clearances; and the Lipschitz certificate of a distance
field that lets the planner's kernels skip lookups. The references below are the NumPy code
these kernels replaced.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzydwa.planning.route.astar import plan_path
from fuzzydwa.planning.route.following import FollowerConfig, RouteFollower
from fuzzydwa.planning.route.subgoals import PathTracker, segments_collision_free
from fuzzydwa.scenario import load_scenario
from fuzzydwa.world.grid import OccupancyGrid, bilinear
from fuzzydwa.world.obstacles import (
    BackAndForth,
    ConstantVelocity,
    Disc,
    DynamicObstacle,
    Rect,
    WaypointLoop,
    rasterise,
    shape_distance,
)
from fuzzydwa.world.sensor import RangeSensor, line_of_sight
from fuzzydwa.world.world import ObstacleState, World

_EDGE = 1e-9


def _grid(seed: int, n: int = 90) -> OccupancyGrid:
    rng = np.random.default_rng(seed)
    occ = np.zeros((n, n), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    base = OccupancyGrid(occ, 0.1)
    shapes: list[Rect | Disc] = []
    for _ in range(10):
        x, y = rng.uniform(1, n * 0.1 - 1, 2)
        w, h = rng.uniform(0.2, 1.5, 2)
        shapes.append(Rect(x, y, x + w, y + h))
    for _ in range(5):
        x, y = rng.uniform(1, n * 0.1 - 1, 2)
        shapes.append(Disc(x, y, rng.uniform(0.1, 0.5)))
    return base.with_occupied(occ | rasterise(base, shapes))


# -- references (the NumPy code the kernels replaced) ---------------------------------------

def _segments_free_ref(occ, ua, ub):
    h, w = occ.shape
    d = ub - ua
    lo = np.floor(np.minimum(ua, ub))
    n_lines = (np.floor(np.maximum(ua, ub)) - lo).astype(np.int64)
    m = max(int(n_lines.max(initial=0)), 0)
    ts = [np.zeros((len(ua), 1)), np.ones((len(ua), 1))]
    if m > 0:
        j = np.arange(1, m + 1, dtype=np.float64)
        for axis in (0, 1):
            lines = lo[:, axis:axis + 1] + j
            with np.errstate(divide="ignore", invalid="ignore"):
                t = (lines - ua[:, axis:axis + 1]) / d[:, axis:axis + 1]
            valid = j[None, :] <= n_lines[:, axis:axis + 1]
            ts.append(np.where(valid, np.clip(t, 0.0, 1.0), 1.0))
    t_all = np.sort(np.concatenate(ts, axis=1), axis=1)
    t_mid = 0.5 * (t_all[:, 1:] + t_all[:, :-1])
    t_pts = np.concatenate([t_all, t_mid], axis=1)
    p = ua[:, None, :] + t_pts[..., None] * d[:, None, :]
    blocked = np.zeros(len(ua), dtype=bool)
    for ex in (-_EDGE, _EDGE):
        cx = np.floor(p[..., 0] + ex).astype(np.int64)
        for ey in (-_EDGE, _EDGE):
            cy = np.floor(p[..., 1] + ey).astype(np.int64)
            inside = (cx >= 0) & (cx < w) & (cy >= 0) & (cy < h)
            hit = ~inside
            hit[inside] = occ[cy[inside], cx[inside]]
            blocked |= hit.any(axis=1)
    return ~blocked


def _project_ref(tr: PathTracker, q, s_lo, s_hi):
    s_at, pts = tr.arc_lengths, tr.points
    seg = np.diff(pts, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    mask = (s_at[1:] >= s_lo) & (s_at[:-1] <= s_hi)
    if not mask.any():
        mask[-1] = True
    k = np.flatnonzero(mask)
    p0, v, ln, s0 = pts[k], seg[k], seg_len[k], s_at[k]
    safe = np.where(ln > 0, ln, 1.0)
    t_lo = np.where(ln > 0, np.clip((s_lo - s0) / safe, 0.0, 1.0), 0.0)
    t_hi = np.where(ln > 0, np.clip((s_hi - s0) / safe, 0.0, 1.0), 0.0)
    ln2 = np.where(ln > 0, ln * ln, 1.0)
    rel = q[None, :] - p0
    t = np.clip((rel[:, 0] * v[:, 0] + rel[:, 1] * v[:, 1]) / ln2, t_lo, t_hi)
    cx = p0[:, 0] + t * v[:, 0]
    cy = p0[:, 1] + t * v[:, 1]
    d2 = (q[0] - cx) ** 2 + (q[1] - cy) ** 2
    i = int(np.argmin(d2))
    return s0[i] + t[i] * ln[i], float(np.sqrt(d2[i])), np.array([cx[i], cy[i]])


def _point_at_ref(tr: PathTracker, s_m):
    s_at, pts = tr.arc_lengths, tr.points
    seg = np.diff(pts, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    s = np.clip(np.asarray(s_m, dtype=np.float64), 0.0, tr.length_m)
    i = np.clip(np.searchsorted(s_at, s, side="right") - 1, 0, len(seg_len) - 1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(seg_len[i] > 0, (s - s_at[i]) / seg_len[i], 0.0)
    return pts[i] + np.clip(t, 0.0, 1.0)[..., None] * seg[i]


def _visible_ref(grid, radius, p, targets):
    field = grid.distance
    lengths = np.hypot(*(targets - p).T)
    n = max(int(math.ceil(float(lengths.max(initial=0.0)) / (0.5 * field.resolution_m))), 1) + 1
    t = np.linspace(0.0, 1.0, n)
    seg = p[None, None, :] + t[None, :, None] * (targets - p)[:, None, :]
    d = field.lookup(seg)
    need = np.minimum(np.minimum(d[:, 0], d[:, -1]), radius) - 1e-6
    return (d >= need[:, None]).all(axis=1)


# -- tests ---------------------------------------------------------------------------------

@pytest.mark.parametrize("seed", [0, 1])
def test_route_geometry_kernels_equal_their_numpy_formulation(seed) -> None:
    grid = _grid(seed)
    rng = np.random.default_rng(seed)
    side = grid.width_m
    a = rng.uniform(-1, side + 1, (800, 2))
    b = a + rng.normal(0, 2.5, (800, 2))
    b[::5] = np.round(b[::5] * 10) / 10  # ends on cell lines
    a[::7] = np.round(a[::7] * 10) / 10
    b[::9, 0] = a[::9, 0]  # axis-parallel
    o = np.asarray(grid.origin_xy_m)
    want = _segments_free_ref(grid.occupied, (a - o) / grid.resolution_m,
                              (b - o) / grid.resolution_m)
    assert np.array_equal(segments_collision_free(grid, a, b), want)
    assert want.any() and not want.all()
    route = plan_path(grid, (1.0, 1.0), (side - 1.0, side - 1.0), inflate_m=0.2)
    assert route.found
    tracker = PathTracker(np.asarray(route.points))
    for _ in range(200):
        q = rng.uniform(0, side, 2)
        lo = float(rng.uniform(-3, tracker.length_m))
        hi = lo + float(rng.uniform(0, 6))
        got = tracker.project_between(q, lo, hi)
        s, d, c = _project_ref(tracker, q, lo, hi)
        assert (got.s_m, got.lateral_m) == (s, d) and np.array_equal(got.point, c)
        got = tracker.project(q)
        s, d, c = _project_ref(tracker, q, 0.0, math.inf)
        assert (got.s_m, got.lateral_m) == (s, d) and np.array_equal(got.point, c)
    ss = rng.uniform(-1, tracker.length_m + 1, 60)
    assert np.array_equal(tracker.point_at(ss), _point_at_ref(tracker, ss))
    assert np.array_equal(tracker.point_at(2.5), _point_at_ref(tracker, 2.5))
    follower = RouteFollower(FollowerConfig(), 0.3)
    follower._grid = grid
    for _ in range(100):
        p = rng.uniform(0, side, 2)
        targets = p + rng.normal(0, 2.5, (int(rng.integers(1, 12)), 2))
        assert np.array_equal(follower._visible(p, targets), _visible_ref(grid, 0.3, p, targets))


def test_range_sensor_sees_what_its_numpy_formulation_sees() -> None:
    known = _grid(3)
    rng = np.random.default_rng(3)
    extra = [Rect(x, y, x + 0.6, y + 0.4) for x, y in rng.uniform(1, 7, (6, 2))]
    true = known.with_occupied(known.occupied | rasterise(known, extra))
    world = World(known, true)
    sensor = RangeSensor(world, load_scenario("open-field").sensor)
    ref_seen = np.zeros(sensor.n_new_cells, dtype=bool)
    for _ in range(60):
        xy = rng.uniform(0.5, known.width_m - 0.5, 2)
        # the reference: the unseen cells in range whose face toward the robot is in sight
        cand = np.flatnonzero(~ref_seen)
        d = sensor._new_xy[cand] - xy
        near = cand[np.hypot(d[:, 0], d[:, 1]) <= sensor.config.range_m]
        if len(near):
            half = 0.5 * true.resolution_m * (1.0 - 1e-3)
            c = sensor._new_xy[near]
            side = np.sign(xy - c)
            fx = c + np.stack([side[:, 0] * half, np.zeros(len(c))], axis=1)
            fy = c + np.stack([np.zeros(len(c)), side[:, 1] * half], axis=1)
            vis = near[line_of_sight(true, xy, fx) | line_of_sight(true, xy, fy)]
            ref_seen[vis] = True
        else:
            vis = near
        assert np.array_equal(sensor.sense_static(xy), sensor._new_cells[vis])
    assert ref_seen.any()


def test_tabulated_obstacles_equal_one_call_per_instant() -> None:
    grid = _grid(4)
    dyn = (DynamicObstacle("disc", 0.3, ConstantVelocity((1.0, 2.0), (0.7, -0.2))),
           DynamicObstacle("square", 0.25, BackAndForth((1.0, 1.0), (6.0, 4.0), 0.9, 1.7)),
           DynamicObstacle("disc", 0.2, WaypointLoop([(2, 2), (6, 2), (5, 6)], 1.1, 0.4)))
    plain = World(grid, grid, dyn)
    table = World(grid, grid, dyn)
    dt = 0.1
    times = [k * dt for k in range(400)]
    table.tabulate(times)
    for t in times[::3] + [0.05, 7.3333]:
        a, b = plain.obstacles_at(t), table.obstacles_at(t)
        assert np.array_equal(a.position, b.position) and np.array_equal(a.velocity, b.velocity)
        assert np.array_equal(a.size, b.size) and np.array_equal(a.is_square, b.is_square)
        xy = np.array([[3.1, 2.7]])
        want = shape_distance(xy[:, 0, None], xy[:, 1, None], a.position[None, :, 0],
                              a.position[None, :, 1], a.size[None, :], a.is_square[None, :])
        assert b.clearance(xy)[0] == want.min() == b.clearance_at(3.1, 2.7)


def test_one_point_lookup_is_the_batched_one() -> None:
    field = _grid(5).distance
    pts = np.random.default_rng(5).uniform(-1, 10, (300, 2))
    want = bilinear(field.values, field.origin_xy_m, field.resolution_m, pts[:, 0], pts[:, 1])
    assert [field.at(x, y) for x, y in pts] == list(want)
    assert ObstacleState.empty().clearance_at(1.0, 2.0) == math.inf


def test_lipschitz_certificate_of_a_field_holds_and_carries_over_updates() -> None:
    grid = _grid(6)
    field = grid.distance
    res = field.resolution_m
    for cap in (0.5, 1.4, 2.8, math.inf):
        c = np.minimum(field.values, cap)
        want = max(np.abs(np.diff(c, axis=0)).max(), np.abs(np.diff(c, axis=1)).max())
        assert field.clamped_step(cap) == want
        assert field.certificate(cap)[1] == np.abs(field.values).max()
        assert want <= res * (1 + 1e-12)  # an exact transform changes a cell per cell
    # locally updated fields keep a certificate no smaller than the truth
    rng = np.random.default_rng(6)
    g = grid
    g.distance.clamped_step(1.4)
    for _ in range(4):
        free = np.argwhere(~g.occupied)
        cells = free[rng.choice(len(free), 6, replace=False)][:, ::-1]
        g = g.with_cells_occupied(cells, exact_within_m=3.3)
        f = g.distance
        c = np.minimum(f.values, 1.4)
        truth = max(np.abs(np.diff(c, axis=0)).max(), np.abs(np.diff(c, axis=1)).max())
        assert f.clamped_step(1.4) >= truth
        assert f.clamped_step(1.4) <= res * (1 + 1e-9)  # below the exact range: no jumps
    # what the kernels rely on: the field never falls faster than the certificate says
    f = g.distance
    lip = math.sqrt(2) * f.clamped_step(1.4) / res
    p = rng.uniform(0.05, g.width_m - 0.05, (2000, 2))
    q = p + rng.normal(0, 0.3, (2000, 2))
    inside = ((q > 0) & (q < g.width_m)).all(axis=1)
    p, q = p[inside], q[inside]
    clamped = bilinear(np.minimum(f.values, 1.4), f.origin_xy_m, res, p[:, 0], p[:, 1])
    at_q = f.lookup(q)
    assert np.all(at_q >= clamped - lip * np.hypot(*(q - p).T) - 1e-12)


def test_passable_sectors_skip_no_probe_that_matters() -> None:
    from fuzzydwa.planning.parts.critics import passable_sectors

    rng = np.random.default_rng(8)
    for seed in range(3):
        grid = _grid(10 + seed)
        field = grid.distance
        for _ in range(30):
            x, y = rng.uniform(0.3, grid.width_m - 0.3, 2)
            k = int(rng.integers(0, 4))
            obstacles = ObstacleState(rng.uniform(0, grid.width_m, (k, 2)), np.zeros((k, 2)),
                                      rng.uniform(0.1, 0.5, k), rng.random(k) < 0.5,
                                      np.arange(k))
            got = passable_sectors((x, y, 0.0), field, obstacles, n_sectors=36, range_m=2.0,
                                   radius_m=0.3, step_m=0.1)
            # every probe of every ray, in plain Python
            want = []
            for s in range(36):
                ang = -math.pi + (s + 0.5) * (2.0 * math.pi / 36)
                c, sn = math.cos(ang), math.sin(ang)
                free = 2.0
                for j in range(1, 21):
                    r = j * 0.1
                    px, py = x + c * r, y + sn * r
                    d = float(bilinear(field.values, field.origin_xy_m, field.resolution_m,
                                       np.array([px]), np.array([py]))[0])
                    if k:
                        d = min(d, float(shape_distance(
                            px, py, obstacles.position[:, 0], obstacles.position[:, 1],
                            obstacles.size, obstacles.is_square).min()))
                    if d < 0.3:
                        free = min(max(r - 0.1, 0.0), 2.0)
                        break
                want.append(free)
            assert list(got) == want
