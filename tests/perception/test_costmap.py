"""The lidar costmap: marking, ray-traced clearing, persistence, the known map, inflation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzydwa.errors import ConfigError
from fuzzydwa.perception.costmap import CostmapConfig, LocalCostmap, ScanView, field_with_changes
from fuzzydwa.world.grid import DistanceField, OccupancyGrid

E = 3.0  # exact_within_m of the costmaps below


def cast(sensor, angles, segments=(), circles=(), max_range=8.0):
    """Analytic 2-D lidar: ``(hits (M, 2), free endpoints (F, 2))`` of beams at ``angles``."""
    s = np.asarray(sensor, dtype=float)
    u = np.stack([np.cos(angles), np.sin(angles)], axis=1)
    r = np.full(len(u), np.inf)
    for a, b in segments:
        a = np.asarray(a, dtype=float)
        e = np.asarray(b, dtype=float) - a
        d = a - s
        det = e[0] * u[:, 1] - u[:, 0] * e[1]
        with np.errstate(divide="ignore", invalid="ignore"):
            rr = (e[0] * d[1] - d[0] * e[1]) / det
            qq = (u[:, 0] * d[1] - u[:, 1] * d[0]) / det
        ok = (np.abs(det) > 1e-12) & (rr > 0) & (qq >= 0) & (qq <= 1)
        r = np.where(ok, np.minimum(r, rr), r)
    for c, rad in circles:
        d = s - np.asarray(c, dtype=float)
        b = u @ d
        disc = b * b - (d @ d - rad * rad)
        with np.errstate(invalid="ignore"):
            rr = -b - np.sqrt(disc)
        ok = (disc >= 0) & (rr > 0)
        r = np.where(ok, np.minimum(r, rr), r)
    hit = r <= max_range
    return s + r[hit, None] * u[hit], s + max_range * u[~hit]


def scan_angles(n=720, fov_deg=270.0, heading=0.0):
    half = math.radians(fov_deg) / 2
    return heading + np.linspace(-half, half, n)


def free_map(w=100, h=60, res=0.1):
    return OccupancyGrid(np.zeros((h, w), dtype=bool), res)


def cells_of(grid, points):
    return {tuple(c) for c in grid.world_to_cell(points).tolist()}


def marked(cm):
    return {tuple(c) for c in cm.marked_cells.tolist()}


def assert_field_exact(grid):
    """The grid's (incrementally kept) field equals the full transform below ``E``."""
    full = DistanceField.from_grid(OccupancyGrid(grid.occupied.copy(), grid.resolution_m,
                                                 grid.origin_xy_m)).values
    got = grid.distance.values
    near = np.abs(full) < E
    free = ~grid.occupied
    np.testing.assert_array_equal(got[near & free], full[near & free])
    np.testing.assert_array_equal(np.minimum(got[free], E), np.minimum(full[free], E))


WALL = (((1.0, 4.05), (9.0, 4.05)),)  # inside row 40 ([4.0, 4.1)) of a 0.1 m grid


def test_a_wall_seen_is_marked_and_the_field_is_the_distance_to_it() -> None:
    cm = LocalCostmap(free_map(), CostmapConfig(obstacle_max_m=8.0, raytrace_max_m=8.0),
                      exact_within_m=E)
    hits, free = cast((5.0, 1.0), scan_angles(heading=math.pi / 2), WALL)
    assert len(hits) > 250
    assert cm.update(0.0, (5.0, 1.0), hits, free)
    assert marked(cm) == cells_of(cm.grid, hits)
    assert {iy for _, iy in marked(cm)} == {40}
    assert {ix for ix, _ in marked(cm)} >= set(range(10, 90))  # every cell of the wall
    grid = cm.grid
    want = np.zeros(grid.shape, dtype=bool)
    cells = cm.marked_cells
    want[cells[:, 1], cells[:, 0]] = True
    np.testing.assert_array_equal(grid.occupied, want)
    assert_field_exact(grid)
    # below the wall's middle the clearance is the distance to its lower face
    assert grid.distance.at(5.05, 2.05) == pytest.approx(4.0 - 2.05)
    assert grid.distance.at(5.05, 3.55) == pytest.approx(4.0 - 3.55)
    assert cm.version == 1


def test_a_moving_obstacles_old_cells_are_cleared_by_rays_through_them() -> None:
    wall = (((6.03, 0.5), (6.03, 5.5)),)
    disc = (((3.0, 3.0), 0.4),)
    cm = LocalCostmap(free_map(), CostmapConfig(obstacle_max_m=8.0, raytrace_max_m=8.0),
                      exact_within_m=E)
    sensor = (1.0, 3.0)
    hits1, free1 = cast(sensor, scan_angles(), wall, disc)
    cm.update(0.0, sensor, hits1, free1)
    _ = cm.grid.distance  # the field in use, so the clearing updates it
    disc_cells = {c for c in marked(cm) if c[0] < 40}
    assert len(disc_cells) > 5
    hits2, free2 = cast(sensor, scan_angles(), wall)  # the disc has gone
    assert cm.update(0.1, sensor, hits2, free2)
    assert not disc_cells & marked(cm)
    assert all(ix == 60 for ix, _ in marked(cm))
    assert cells_of(cm.grid, hits2) <= marked(cm)  # the wall behind it is marked now
    assert cm.version == 2
    assert_field_exact(cm.grid)


def test_marks_expire_after_the_persistence_without_new_hits() -> None:
    cm = LocalCostmap(free_map(), CostmapConfig(persistence_s=1.0, obstacle_max_m=8.0,
                                                raytrace_max_m=8.0), exact_within_m=E)
    sensor = (5.0, 1.0)
    hits, free = cast(sensor, scan_angles(heading=math.pi / 2), WALL)
    cm.update(0.0, sensor, hits, free)
    _ = cm.grid.distance
    everything = marked(cm)
    assert not cm.update(0.5, sensor, np.zeros((0, 2)))
    left = hits[:, 0] < 5.0
    assert not cm.update(0.9, sensor, hits[left])  # hits again: no change, newer times
    assert not cm.update(1.0, sensor, np.zeros((0, 2)))  # exactly the persistence: kept
    assert cm.update(1.5, sensor, np.zeros((0, 2)))
    assert marked(cm) == cells_of(cm.grid, hits[left])
    assert marked(cm) < everything
    assert_field_exact(cm.grid)
    assert cm.update(2.0, sensor, np.zeros((0, 2)))
    assert not marked(cm)
    assert not cm.grid.occupied.any()
    assert cm.version == 3
    forever = LocalCostmap(free_map(), CostmapConfig(obstacle_max_m=8.0))
    forever.update(0.0, sensor, hits, free)
    assert not forever.update(1e6, sensor, np.zeros((0, 2)))
    assert marked(forever) == everything


def _view(sensor, heading, fov_deg, reach, n=360):
    """A view of ``n`` beams over ``fov_deg`` about ``heading``, each reaching ``reach`` m."""
    angles = scan_angles(n, fov_deg, heading)
    return ScanView(float(angles[0]), float(angles[1] - angles[0]), np.full(n, float(reach)))


def test_marks_the_scan_could_not_see_outlive_the_persistence() -> None:
    """Only a mark the scan would have hit is forgotten for not being hit: one outside the field
    of view, or behind a nearer return, is kept for the hidden persistence."""
    cfg = CostmapConfig(persistence_s=1.0, hidden_persistence_s=5.0, obstacle_max_m=8.0,
                        raytrace_max_m=8.0)
    cm = LocalCostmap(free_map(), cfg, exact_within_m=E)
    sensor = (5.0, 1.0)
    hits, free = cast(sensor, scan_angles(heading=math.pi / 2), WALL)
    cm.update(0.0, sensor, hits, free)
    everything = marked(cm)
    assert everything
    # now the robot looks the other way (a 90 degree view facing -y): the wall is out of view
    away = _view(sensor, -math.pi / 2, 90.0, 8.0)
    assert not cm.update(2.0, sensor, np.zeros((0, 2)), view=away)
    assert marked(cm) == everything
    # facing the wall again but every beam stopped 0.5 m out (something nearer): hidden
    blocked = _view(sensor, math.pi / 2, 270.0, 0.5)
    assert not cm.update(3.0, sensor, np.zeros((0, 2)), view=blocked)
    assert marked(cm) == everything
    # in full view and not hit: forgotten at once (older than the persistence)
    seen = _view(sensor, math.pi / 2, 270.0, 8.0)
    assert cm.update(3.5, sensor, np.zeros((0, 2)), view=seen)
    assert not marked(cm)
    # and out of view, the hidden persistence ends it too
    cm.update(10.0, sensor, hits, free)
    assert cm.update(15.5, sensor, np.zeros((0, 2)), view=away)
    assert not marked(cm)


@pytest.mark.parametrize("keep_known", [True, False])
def test_the_known_maps_cells_are_never_cleared_unless_asked(keep_known: bool) -> None:
    occ = np.zeros((60, 100), dtype=bool)
    occ[25:35, 30:33] = True  # a box in the known map that the scans see through
    occ[:, 99] = True  # the right-hand wall, seen by the scans
    known = OccupancyGrid(occ, 0.1)
    cm = LocalCostmap(known, CostmapConfig(keep_known=keep_known, obstacle_max_m=8.0,
                                           raytrace_max_m=8.0), exact_within_m=E)
    sensor = (1.0, 3.0)
    hits, free = cast(sensor, scan_angles(), (((9.95, 0.0), (9.95, 6.0)),))
    for t in (0.0, 0.1):
        cm.update(t, sensor, hits, free)
        _ = cm.grid.distance
    assert cm.grid.occupied[:, 99].all()  # hit, not marked again: still the known wall's
    assert not marked(cm)  # every return falls on a known cell
    if keep_known:
        assert cm.grid is known and cm.version == 0
    else:
        assert not cm.grid.occupied[25:35, 30:33].any()
        assert cm.version == 1
        assert_field_exact(cm.grid)
    cm.reset()
    assert cm.grid is known


def test_a_grazing_beam_does_not_erase_the_wall_it_hits() -> None:
    wall = (((0.5, 2.05), (9.5, 2.05)),)  # inside row 20 ([2.0, 2.1))
    cm = LocalCostmap(free_map(), CostmapConfig(obstacle_max_m=8.0, raytrace_max_m=8.0),
                      exact_within_m=E)
    hits, free = cast((5.0, 0.5), scan_angles(heading=math.pi / 2), wall)
    cm.update(0.0, (5.0, 0.5), hits, free)
    before = marked(cm)
    assert {(ix, 20) for ix in range(10, 90)} <= before
    # one beam from just below the wall meeting it 7.5 m on, at under 1 degree
    sensor = np.array([0.5, 1.9])
    end = np.array([[8.0, 2.05]])
    along = sensor + np.linspace(0.0, 1.0, 20001)[:, None] * (end[0] - sensor)
    crossed = cells_of(cm.grid, along) - cells_of(cm.grid, end)
    grazed = crossed & before
    assert len(grazed) >= 10  # wall cells the beam runs through before its endpoint
    version = cm.version
    assert not cm.update(0.1, sensor, end)
    assert marked(cm) == before and cm.version == version
    # wall cells are cleared by a beam that crosses them and goes on through free space (the
    # rule protects the surface a beam ends on, not every marked cell near its end)
    assert cm.update(0.2, sensor, np.array([[9.5, 1.9 + 0.15 / 6.5 * 9.0]]))
    assert (marked(cm) & grazed) < grazed


def test_a_grazing_beam_keeps_a_sparsely_marked_face() -> None:
    # a wall seen side-on is marked cells apart: every third cell of row 20 here
    cm = LocalCostmap(free_map(), CostmapConfig(obstacle_max_m=8.0, raytrace_max_m=8.0))
    xs = np.arange(10, 90, 3) * 0.1 + 0.05
    cm.update(0.0, (5.0, 0.5), np.stack([xs, np.full_like(xs, 2.05)], axis=1))
    before = marked(cm)
    cm.update(0.1, (0.5, 1.9), [[8.0, 2.05]])  # through 67, 70, ... 79 to (80, 20)
    assert marked(cm) == before | {(80, 20)}
    # a ghost three cells or more in front of the surface a beam ends on is cleared
    cm.update(0.2, (5.0, 0.5), [[5.05, 1.65]])  # cell (50, 16)
    assert (50, 16) in marked(cm)
    assert cm.update(0.3, (5.05, 0.55), [[5.05, 2.05]])  # cells 17 to 19 free, then (50, 20)
    assert (50, 16) not in marked(cm)


@pytest.mark.parametrize("x", [3.0, 2.0, 0.7])
def test_a_return_on_a_cell_edge_marks_the_cell_behind_the_face(x: float) -> None:
    for sensor, behind in (((x - 2.0, 3.05), round(x * 10)), ((x + 2.0, 3.05), round(x * 10) - 1)):
        cm = LocalCostmap(free_map())
        cm.update(0.0, sensor, [[x, 3.05]])
        assert marked(cm) == {(behind, 30)}


def test_beams_from_outside_the_grid_or_leaving_it_clear_the_cells_inside() -> None:
    known = OccupancyGrid(np.zeros((60, 100), dtype=bool), 0.1, (-3.0, 2.0))
    cm = LocalCostmap(known, CostmapConfig(obstacle_max_m=20.0, raytrace_max_m=20.0))
    cm.update(0.0, (0.0, 5.05), [[2.05, 5.05], [4.05, 4.05]])
    assert marked(cm) == {(50, 30), (70, 20)}
    # a beam from left of the grid to a return right of it: clears (50, 30), marks nothing
    assert cm.update(0.1, (-5.0, 5.05), [[9.0, 5.05]])
    assert marked(cm) == {(70, 20)}
    # a beam without a return from inside, leaving the grid through the ghost at (70, 20)
    assert cm.update(0.2, (0.05, 2.05), np.zeros((0, 2)), [[10.05, 7.05]])
    assert not marked(cm)
    assert not cm.update(0.3, (-9.0, -9.0), [[-8.0, -8.0]], [[-9.0, 9.0]])  # all outside


def test_the_version_increases_only_when_the_grid_changes() -> None:
    cm = LocalCostmap(free_map(), CostmapConfig(obstacle_max_m=8.0, raytrace_max_m=8.0))
    sensor = (5.0, 1.0)
    hits, free = cast(sensor, scan_angles(heading=math.pi / 2), WALL)
    hits.flags.writeable = False  # read-only input is fine
    assert cm.version == 0
    assert cm.update(0.0, sensor, hits, free)
    grid = cm.grid
    assert cm.version == 1
    assert not cm.update(0.1, sensor, hits, free)
    assert cm.grid is grid and cm.version == 1
    _, away = cast(sensor, scan_angles(fov_deg=90.0, heading=-math.pi / 2), WALL)
    assert not cm.update(0.2, sensor, np.zeros((0, 2)), away)  # beams away from the wall
    assert cm.version == 1
    assert cm.update(0.3, sensor, [[5.05, 5.05]])  # one more cell
    assert cm.version == 2 and cm.grid is not grid
    assert cm.grid.occupied[50, 50] and not grid.occupied[50, 50]


def test_beams_without_a_return_clear_up_to_the_raytrace_range() -> None:
    cm = LocalCostmap(free_map(), CostmapConfig(raytrace_max_m=4.0, obstacle_max_m=9.5))
    sensor = (0.5, 3.05)
    xs = np.arange(10, 95) * 0.1 + 0.05  # one return in every cell along the beam's row
    cm.update(0.0, sensor, np.stack([xs, np.full_like(xs, 3.05)], axis=1))
    assert {ix for ix, _ in marked(cm)} == set(range(10, 95))  # later returns kept earlier
    assert cm.update(0.1, sensor, np.zeros((0, 2)), [[9.8, 3.05]])
    left = {ix for ix, _ in marked(cm)}
    centres = np.arange(100) * 0.1 + 0.05
    assert not left & {ix for ix in range(100) if centres[ix] - 0.5 < 3.95}
    assert {ix for ix in range(10, 95) if centres[ix] - 0.5 > 4.05} <= left


def test_a_hit_threshold_of_two_ignores_a_single_return() -> None:
    cm = LocalCostmap(free_map(), CostmapConfig(hit_threshold=2))
    sensor = (1.0, 3.05)
    point = [[4.05, 3.05]]
    assert not cm.update(0.0, sensor, point)
    assert cm.update(0.1, sensor, point)
    assert marked(cm) == {(40, 30)}
    beyond = [[6.05, 3.05]]  # a return whose beam crosses the cell
    assert cm.update(0.2, sensor, beyond)  # one hit off: below the threshold
    assert cm.update(0.3, sensor, point)  # one hit brings it back
    assert cm.update(0.4, sensor, beyond)
    assert not cm.update(0.5, sensor, beyond)  # no hit left
    assert not cm.update(0.6, sensor, point)
    assert cm.update(0.7, sensor, point)


def test_with_two_clear_scans_a_cell_seen_again_and_again_survives_one_crossing() -> None:
    cm = LocalCostmap(free_map(), CostmapConfig(clear_scans=2))
    a, b = (1.0, 3.05), (1.0, 2.05)  # two sensor positions, one row each
    cm.update(0.0, a, [[4.05, 3.05]])
    cm.update(0.05, b, [[4.05, 2.05]])
    cm.update(0.1, a, [[4.05, 3.05]])
    assert marked(cm) == {(40, 30), (40, 20)}
    assert cm.update(0.2, b, [[6.05, 2.05]])  # the cell hit once is cleared at once
    assert marked(cm) == {(40, 30)}
    assert not cm.update(0.3, a, [[6.05, 3.05]])  # hit twice: survives one crossing
    assert not cm.update(0.4, a, [[4.05, 3.05]])  # hit again: back to the cap
    assert not cm.update(0.5, a, [[6.05, 3.05]])
    assert cm.update(0.6, a, [[6.05, 3.05]])  # the second crossing in a row clears it
    assert not marked(cm)


def test_returns_of_tracked_moving_obstacles_clear_but_do_not_mark() -> None:
    points = np.array([[4.05, 3.05], [4.05, 2.05]])
    moving = np.array([True, False])
    cm = LocalCostmap(free_map())
    cm.update(0.0, (1.0, 3.05), points, exclude_mask=moving)
    assert marked(cm) == {(40, 20)}
    both = LocalCostmap(free_map(), CostmapConfig(mark_moving=True))
    both.update(0.0, (1.0, 3.05), points, exclude_mask=moving)
    assert marked(both) == {(40, 20), (40, 30)}
    with pytest.raises(ValueError, match="exclude_mask"):
        cm.update(0.1, (1.0, 3.05), points, exclude_mask=[True])


def test_inflated_cost_follows_the_ros_inflation_formula() -> None:
    occ = np.zeros((31, 31), dtype=bool)
    occ[15, 15] = True
    cm = LocalCostmap(OccupancyGrid(occ, 0.1))
    cost = cm.inflated_cost(0.2, 0.8, 3.0)
    assert cost.dtype == np.uint8 and cost.shape == occ.shape
    iy, ix = np.indices(occ.shape)
    d = np.hypot(ix - 15, iy - 15) * 0.1
    want = np.where(d <= 0.8 + 1e-9, (252 * np.exp(-3.0 * (d - 0.2))).astype(int), 0)
    want = np.where(d <= 0.2 + 1e-9, 253, want)
    want[15, 15] = 254
    np.testing.assert_array_equal(cost, want)
    assert cost[15, 16] == 253 and cost[15, 17] == 253  # 0.1 and 0.2 m: inscribed
    assert cost[15, 18] == int(252 * math.exp(-0.3))  # 0.3 m
    assert cost[15, 24] == 0  # 0.9 m: beyond the inflation radius
    assert cm.inflated_cost(0.2, 0.8, 3.0) is cost  # cached per grid
    with pytest.raises(ConfigError):
        cm.inflated_cost(-0.1, 0.8, 3.0)



@pytest.mark.parametrize("beyond", [0.0, 0.03])
def test_returns_short_of_a_face_mark_the_wall_cell_with_mark_beyond(beyond: float) -> None:
    # A wall whose lower face lies on a cell edge (y = 4.0 on the 0.1 m grid), seen with every
    # return placed 2 cm short of it, as a pose that drifted since would place them: taken
    # 3 cm beyond along the beam, each lands in the wall's row (40); taken where it falls, in
    # the free row in front of it (39), and the gap before the wall is a cell narrower.
    face = (((1.0, 4.0), (9.0, 4.0)),)
    sensor = (5.0, 1.0)
    hits, free = cast(sensor, scan_angles(heading=math.pi / 2), face)
    u = (hits - np.asarray(sensor)) / np.linalg.norm(hits - np.asarray(sensor), axis=1)[:, None]
    short = hits - 0.02 * u
    cm = LocalCostmap(free_map(), CostmapConfig(obstacle_max_m=8.0, raytrace_max_m=8.0,
                                                mark_beyond_m=beyond), exact_within_m=E)
    assert cm.update(0.0, sensor, short, free)
    rows = {iy for _, iy in marked(cm)}
    assert rows == ({40} if beyond else {39})
    assert_field_exact(cm.grid)
    # at most half a cell is used: a wall one cell thick is still marked in its own cell
    assert CostmapConfig(mark_beyond_m=1.0).mark_beyond_m == 1.0
    far = LocalCostmap(free_map(), CostmapConfig(obstacle_max_m=8.0, raytrace_max_m=8.0,
                                                 mark_beyond_m=1.0), exact_within_m=E)
    far.update(0.0, sensor, hits + 0.001 * u, free)  # 1 mm into row 40: half a cell stays in it
    assert {iy for _, iy in marked(far)} == {40}

@pytest.mark.parametrize(("field", "value"), [
    ("hit_threshold", 0), ("hit_threshold", 1.5), ("hit_threshold", True), ("clear_scans", 0),
    ("persistence_s", -1.0), ("persistence_s", math.nan), ("persistence_s", "long"),
    ("hidden_persistence_s", -0.5), ("hidden_persistence_s", "soon"),
    ("raytrace_max_m", 0.0), ("raytrace_max_m", math.inf), ("obstacle_max_m", -2.0),
    ("obstacle_max_m", None), ("clearing", "yes"), ("keep_known", 1), ("mark_moving", None),
    ("mark_beyond_m", -0.01), ("mark_beyond_m", math.nan), ("mark_beyond_m", "far"),
])
def test_bad_config_values_give_a_one_line_config_error(field: str, value: object) -> None:
    with pytest.raises(ConfigError) as err:
        CostmapConfig(**{field: value})
    assert err.value.field == field
    assert "\n" not in str(err.value) and str(err.value).startswith("costmap: ")


def test_good_config_values_are_normalised() -> None:
    cfg = CostmapConfig(hit_threshold=np.int64(2), persistence_s=0, raytrace_max_m=3)
    assert cfg.hit_threshold == 2 and type(cfg.hit_threshold) is int
    assert cfg.persistence_s == 0.0 and cfg.raytrace_max_m == 3.0
    with pytest.raises(ConfigError):
        LocalCostmap(free_map(), exact_within_m=0.0)


@pytest.mark.parametrize("seed", range(4))
def test_the_windowed_field_update_is_the_full_transform_below_its_range(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(25):
        h, w = (int(v) for v in rng.integers(4, 70, size=2))
        res = float(rng.choice([0.05, 0.1, 0.137]))
        occ = rng.random((h, w)) < float(rng.choice([0.0, 0.02, 0.2, 0.95]))
        field = OccupancyGrid(occ, res).distance
        field.certificate(1.0)
        n = int(rng.integers(1, 25))
        cells = np.stack([rng.integers(0, w, n), rng.integers(0, h, n)], axis=1)
        new = occ.copy()
        new[cells[:, 1], cells[:, 0]] = rng.random(n) < 0.5
        exact = float(rng.choice([0.3, 1.0, 3.0]))
        got = field_with_changes(field, new, cells, exact)
        full = DistanceField.from_grid(OccupancyGrid(new, res))
        near = np.abs(full.values) < exact
        np.testing.assert_array_equal(got.values[near], full.values[near])  # bit for bit
        np.testing.assert_array_equal(np.clip(got.values, -exact, exact),
                                      np.clip(full.values, -exact, exact))
        step, mag = got.certificate(1.0)  # carried over: an upper bound
        assert step >= full.certificate(1.0)[0] and mag >= full.certificate(1.0)[1]
