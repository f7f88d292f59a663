"""Footprints: the polygon clearance kernels against independent references, validation, and a
rectangle robot where a disc of the same reach cannot go."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzydwa.config import JACKAL_FOOTPRINT, ROBOT_PRESETS, RobotConfig, SensorConfig, WindowConfig
from fuzzydwa.errors import ConfigError, ScenarioError
from fuzzydwa.planning.core.window import current_clearance, evaluate_window
from fuzzydwa.sim import SimSetup
from fuzzydwa.world.footprint import (
    INTERIOR_GROUP,
    OUTLINE_GROUP,
    footprint_of,
    lookup_certificate,
    moving_clearance,
    polygon_footprint,
    rectangle_footprint,
    static_clearance,
)
from fuzzydwa.world.grid import OccupancyGrid, bilinear_at
from fuzzydwa.world.obstacles import Rect, rasterise
from fuzzydwa.world.world import ObstacleState, World

RECT = rectangle_footprint(0.6, 0.3)


def _dense_outline(pose, length=0.6, width=0.3, n=4000):
    """Points every ~0.5 mm along the rectangle's outline at ``pose`` (reference sampling)."""
    x, y, th = pose
    hl, hw = length / 2, width / 2
    t = np.linspace(0, 1, n // 4, endpoint=False)
    corners = np.array([(-hl, -hw), (hl, -hw), (hl, hw), (-hl, hw)])
    pts = np.vstack([corners[i] + t[:, None] * (corners[(i + 1) % 4] - corners[i])
                     for i in range(4)])
    c, s = math.cos(th), math.sin(th)
    return np.stack([x + c * pts[:, 0] - s * pts[:, 1], y + s * pts[:, 0] + c * pts[:, 1]], 1)


def _inside_rect(p, pose, length=0.6, width=0.3):
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)
    dx, dy = p[..., 0] - x, p[..., 1] - y
    u, v = c * dx + s * dy, -s * dx + c * dy
    return (np.abs(u) <= length / 2) & (np.abs(v) <= width / 2)


def test_rectangle_geometry():
    assert RECT.radius_m == pytest.approx(math.hypot(0.3, 0.15))
    assert RECT.inradius_m == pytest.approx(0.15)
    assert len(RECT.vertices) == 4 and len(RECT.outline) >= 2 * (0.6 + 0.3) / 0.02
    assert (np.abs(RECT.interior) <= [0.3, 0.15]).all()


@pytest.mark.parametrize("seed", range(6))
def test_moving_disc_clearance_is_the_exact_point_rectangle_distance(seed):
    rng = np.random.default_rng(seed)
    for _ in range(200):
        pose = (rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-math.pi, math.pi))
        cx, cy, r = rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(0.05, 0.4)
        got = moving_clearance(*pose, cx, cy, r, False, 1, RECT.radius_m, RECT.vertices)
        # reference: distance in the rectangle's own frame, clamped (negative inside)
        c, s = math.cos(pose[2]), math.sin(pose[2])
        u = c * (cx - pose[0]) + s * (cy - pose[1])
        v = -s * (cx - pose[0]) + c * (cy - pose[1])
        qx, qy = abs(u) - 0.3, abs(v) - 0.15
        ref = math.hypot(max(qx, 0), max(qy, 0)) + min(max(qx, qy), 0) - r
        assert got == pytest.approx(ref, abs=1e-9)


@pytest.mark.parametrize("seed", range(4))
def test_moving_square_clearance_against_dense_sampling(seed):
    rng = np.random.default_rng(100 + seed)
    for _ in range(60):
        pose = (0.0, 0.0, rng.uniform(-math.pi, math.pi))
        cx, cy, a = rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(0.05, 0.3)
        got = moving_clearance(*pose, cx, cy, a, True, 1, RECT.radius_m, RECT.vertices)
        outline = _dense_outline(pose)
        d = np.abs(outline - [cx, cy])
        q = d - a
        to_square = np.hypot(np.maximum(q[:, 0], 0), np.maximum(q[:, 1], 0)) + \
            np.minimum(np.maximum(q[:, 0], q[:, 1]), 0)
        g = np.linspace(-a, a, 200)
        sq = np.vstack([np.stack([g, np.full_like(g, s * a)], 1) for s in (-1, 1)]
                       + [np.stack([np.full_like(g, s * a), g], 1) for s in (-1, 1)]) + [cx, cy]
        overlap = bool(_inside_rect(sq, pose).any()) or bool((to_square < 0).any())
        if overlap:
            assert got < 0
        else:
            ref = min(float(to_square.min()),
                      float(np.hypot(*(sq[:, None, :] - outline[None, ::8, :]).T).min()))
            assert got == pytest.approx(ref, abs=2e-3)


def _block_world(cells):
    occ = np.zeros((60, 60), dtype=bool)
    for ix, iy in cells:
        occ[iy, ix] = True
    return OccupancyGrid(occ, 0.05)


def _static(grid, pose, fp=RECT):
    f = grid.distance
    return static_clearance(f.values, f.origin_xy_m[0], f.origin_xy_m[1], f.resolution_m,
                            *pose, fp.kind, fp.radius_m, fp.inradius_m, fp.outline_groups,
                            fp.interior_groups, *lookup_certificate(f, fp))


def _every_lookup(f, pose, fp):
    """The polygon's clearance with every outline and interior point looked up, in the order
    of ``fp.outline`` and ``fp.interior``: the definition the grouped lookups must equal."""
    x, y, th = pose
    c, s = math.cos(th), math.sin(th)

    def at(b):
        return bilinear_at(f.values, f.origin_xy_m[0], f.origin_xy_m[1], f.resolution_m,
                           x + c * b[0] - s * b[1], y + s * b[0] + c * b[1])

    m = min(at(b) for b in fp.outline)
    if m < fp.inradius_m:
        for b in fp.interior:
            d = at(b)
            if d < 0.0 and d < m:
                m = d
    return m


@pytest.mark.parametrize("fp", [RECT, rectangle_footprint(0.508, 0.430),
                                polygon_footprint([(0.3, 0.0), (-0.2, 0.25), (-0.2, -0.25)])],
                         ids=["rect", "jackal", "triangle"])
def test_grouped_lookups_give_the_same_float_as_every_lookup(fp):
    # Random clutter, poses from deep inside an obstacle to far from any, some off the map:
    # skipping a group by the field's certificate must never change the value, to the bit.
    rng = np.random.default_rng(7)
    grid = _block_world([(int(a), int(b)) for a, b in rng.integers(0, 60, (40, 2))])
    f = grid.distance
    lip, clamp = lookup_certificate(f, fp)
    assert math.isfinite(lip) and lip > 0
    for _ in range(600):
        pose = (rng.uniform(-0.3, 3.3), rng.uniform(-0.3, 3.3), rng.uniform(-math.pi, math.pi))
        got = static_clearance(f.values, f.origin_xy_m[0], f.origin_xy_m[1], f.resolution_m,
                               *pose, fp.kind, fp.radius_m, fp.inradius_m, fp.outline_groups,
                               fp.interior_groups, lip, clamp)
        assert got == _every_lookup(f, pose, fp)
        plain = static_clearance(f.values, f.origin_xy_m[0], f.origin_xy_m[1], f.resolution_m,
                                 *pose, fp.kind, fp.radius_m, fp.inradius_m,
                                 fp.outline_groups, fp.interior_groups, math.inf, math.inf)
        assert plain == got


def test_groups_hold_every_point_once_with_their_reach():
    for fp in (RECT, rectangle_footprint(0.508, 0.430)):
        for points, rows, size in ((fp.outline, fp.outline_groups, OUTLINE_GROUP),
                                   (fp.interior, fp.interior_groups, INTERIOR_GROUP)):
            assert len(rows) % size == 0
            assert {tuple(p) for p in rows[:, :2]} == {tuple(p) for p in points}
            for r in range(0, len(rows), size):
                group = rows[r:r + size, :2]
                away = np.hypot(*(group - group[0]).T)
                assert rows[r, 2] == pytest.approx(away.max())
                # the members: their distance from the representative, farthest first
                np.testing.assert_allclose(rows[r + 1:r + size, 2], away[1:])
                assert (np.diff(rows[r + 1:r + size, 2]) <= 0).all()
            # each group is small: its reach is what lets a lookup stand for the others
            assert rows[::size, 2].max() <= (size / 2 + 1) * fp.spacing_m * 1.5


@pytest.mark.parametrize("seed", range(4))
def test_static_clearance_is_the_outline_distance_to_the_map(seed):
    rng = np.random.default_rng(200 + seed)
    grid = _block_world([(int(rng.integers(20, 40)), int(rng.integers(20, 40)))])
    f = grid.distance
    for _ in range(40):
        pose = (rng.uniform(0.6, 2.4), rng.uniform(0.6, 2.4), rng.uniform(-math.pi, math.pi))
        got = _static(grid, pose)
        outline = _dense_outline(pose)
        ref = float(f.lookup(outline).min())
        inside_block = _inside_rect(grid.cell_to_world(np.argwhere(grid.occupied)[:, ::-1]),
                                    pose).any()
        if ref > 0 and not inside_block:
            # exact up to the outline's sample spacing (and the reference's own, 0.5 mm)
            assert ref - 1e-5 <= got <= ref + RECT.spacing_m / 2 + 1e-9


def test_an_obstacle_inside_the_polygon_is_contact():
    # A single cell at the rectangle's centre: the outline keeps 0.1 m from it, the polygon
    # overlaps it. Boundary sampling alone would call this clear.
    grid = _block_world([(30, 30)])
    centre = tuple(grid.cell_to_world(np.array([[30, 30]]))[0])
    pose = (centre[0], centre[1], 0.3)
    assert float(grid.distance.lookup(_dense_outline(pose)).min()) > 0.1
    assert _static(grid, pose) < 0


def test_polygon_validation_is_one_clear_error():
    with pytest.raises(ConfigError, match="convex"):
        polygon_footprint([(0.3, 0.0), (0.0, 0.05), (-0.3, 0.3), (-0.3, -0.3), (0.0, -0.05)])
    with pytest.raises(ConfigError, match="turning centre"):
        polygon_footprint([(0.1, 0.1), (0.5, 0.1), (0.5, 0.4), (0.1, 0.4)])
    with pytest.raises(ConfigError, match="at least 3"):
        RobotConfig(footprint=((0.1, 0.1), (0.2, 0.2)))
    with pytest.raises(ConfigError, match="finite"):
        RobotConfig(footprint=((0.1, 0.1), (0.2, float("nan")), (0.0, 0.3)))


def test_jackal_rect_preset_is_the_datasheet_rectangle():
    r = ROBOT_PRESETS["jackal-rect"]
    fp = footprint_of(r)
    assert r.footprint == JACKAL_FOOTPRINT and not fp.is_disc
    np.testing.assert_allclose(np.ptp(fp.vertices, axis=0), (0.508, 0.430))
    assert r.radius_m == pytest.approx(math.hypot(0.254, 0.215))  # circumradius for A*


def _corridor(width_m: float) -> OccupancyGrid:
    occ = np.zeros((60, 120), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    g = OccupancyGrid(occ, 0.05)
    lo, hi = 1.5 - width_m / 2, 1.5 + width_m / 2
    return g.with_occupied(g.occupied | rasterise(g, [Rect(0.0, 0.0, 6.0, lo),
                                                      Rect(0.0, hi, 6.0, 3.0)]))


def test_a_rectangle_fits_a_corridor_its_circumscribed_disc_does_not():
    grid = _corridor(0.45)  # 0.3 m wide robot, 0.67 m circumscribed disc
    rect = RobotConfig(footprint=((-0.3, -0.15), (0.3, -0.15), (0.3, 0.15), (-0.3, 0.15)),
                       safety_margin_m=0.0)
    disc = RobotConfig(radius_m=rect.radius_m, safety_margin_m=0.0)
    pose = (2.0, 1.5, 0.0)
    cs, _ = current_clearance(pose, grid.distance, ObstacleState.empty(), rect.radius_m,
                              footprint=footprint_of(rect))
    assert 0.05 < cs < 0.1  # 7.5 cm each side, less the grid's half cell
    batch = evaluate_window(pose, (0.2, 0.0), grid.distance, ObstacleState.empty(), rect,
                            WindowConfig(), predict=False)
    straight = batch.admissible & (np.abs(batch.commands[:, 1]) < 1e-9)
    assert straight.any() and batch.min_static[straight].min() > 0
    # turned sideways, the corners are in the walls (a disc would not care)
    turned, _ = current_clearance((2.0, 1.5, math.pi / 4), grid.distance, ObstacleState.empty(),
                                  rect.radius_m, footprint=footprint_of(rect))
    assert turned < 0
    world = World.static(grid)
    SimSetup(world, rect, WindowConfig(), SensorConfig(), pose, (5.0, 1.5), 20.0)
    with pytest.raises(ScenarioError, match="inside an obstacle"):
        SimSetup(world, disc, WindowConfig(), SensorConfig(), pose, (5.0, 1.5), 20.0)
    # across the corridor the rectangle itself does not fit
    with pytest.raises(ScenarioError, match="footprint polygon"):
        SimSetup(world, rect, WindowConfig(), SensorConfig(), (2.0, 1.5, math.pi / 2),
                 (5.0, 1.5), 20.0)


class _Spin:
    """Turns in place at full rate."""

    name = "spin"
    global_path = None
    subgoals = None

    def reset(self, problem):
        pass

    def plan(self, obs):
        from fuzzydwa.planning.core.base import Decision, PlanStatus

        return Decision((0.0, 0.35), PlanStatus.OK, obs.goal_xy, ())


def test_the_simulator_judges_contact_with_the_polygon():
    from fuzzydwa.planning import make_planner
    from fuzzydwa.sim import Simulator

    grid = _corridor(0.45)
    rect = RobotConfig(footprint=((-0.3, -0.15), (0.3, -0.15), (0.3, 0.15), (-0.3, 0.15)),
                       safety_margin_m=0.0)
    setup = SimSetup(World.static(grid), rect, WindowConfig(), SensorConfig(), (1.0, 1.5, 0.0),
                     (5.0, 1.5), 30.0)
    ep = Simulator(setup).run(make_planner("dwa", rect, WindowConfig()))
    assert ep.metrics["success"] and ep.metrics["collisions"] == 0
    assert 0 < ep.metrics["min_clearance_m"] < 0.1
    # Turning in place: harmless for a disc, the rectangle's corners hit the corridor walls.
    spun = Simulator(SimSetup(World.static(grid), rect, WindowConfig(), SensorConfig(),
                              (2.0, 1.5, 0.0), (5.0, 1.5), 3.0)).run(_Spin())
    assert spun.metrics["collisions_static"] >= 1
    disc = RobotConfig(radius_m=0.2, safety_margin_m=0.0)
    spun_disc = Simulator(SimSetup(World.static(grid), disc, WindowConfig(), SensorConfig(),
                                   (2.0, 1.5, 0.0), (5.0, 1.5), 3.0)).run(_Spin())
    assert spun_disc.metrics["collisions"] == 0
