"""Route following shared by astar-dwa and fuzzy-dwa: sub-goal switching and replanning."""

import numpy as np
import pytest

from fuzzydwa.errors import ScenarioError
from fuzzydwa.planning.route.following import FollowerConfig, RouteFollower
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.obstacles import Rect, rasterise


def _grid() -> OccupancyGrid:
    occ = np.zeros((100, 200), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    g = OccupancyGrid(occ, 0.1)
    return g.with_occupied(occ | rasterise(g, [Rect(9.0, 0.0, 10.0, 7.0)]))


def test_subgoals_switch_within_r2_and_end_at_goal() -> None:
    f = RouteFollower(FollowerConfig(subgoal_radius_m=1.5), 0.3)
    f.start(_grid(), (1.0, 2.0), (18.0, 2.0))
    assert f.subgoals is not None and len(f.subgoals) >= 2
    np.testing.assert_allclose(f.subgoals[-1], (18.0, 2.0))
    first = f.target((1.0, 2.0))
    assert np.hypot(first[0] - 1.0, first[1] - 2.0) > 1.5
    # standing within R2 of the first key point moves the target on
    near = (first[0] - 1.0, first[1])
    assert f.target(near) != first
    assert f.target((17.9, 2.0)) == pytest.approx((18.0, 2.0))


def test_replans_when_a_new_obstacle_blocks_the_path() -> None:
    g = _grid()  # wall x 9-10 from y 0 to 7: the route passes through the gap above it
    f = RouteFollower(FollowerConfig(), 0.3)
    f.start(g, (1.0, 2.0), (18.0, 2.0))
    old = f.path.copy()
    # a new block in the lower part of the gap: the old route runs through it
    partial = g.with_occupied(g.occupied | rasterise(g, [Rect(9.0, 7.0, 10.0, 8.3)]))
    assert float(partial.distance.lookup(old).min()) < 0.3
    assert not f.update(partial, 0, (1.0, 2.0))  # same map version: nothing to do
    assert f.update(partial, 1, (1.0, 2.0))
    assert float(partial.distance.lookup(f.path).min()) >= 0.3
    assert f.replans == 1
    # the gap closed completely: no route any more, the current one is kept
    closed = g.with_occupied(g.occupied | rasterise(g, [Rect(9.0, 7.0, 10.0, 10.0)]))
    kept = f.path.copy()
    assert not f.update(closed, 2, (1.0, 2.0))
    np.testing.assert_array_equal(f.path, kept)


def test_unreachable_goal_is_an_input_error() -> None:
    g = _grid()
    walled = g.with_occupied(g.occupied | rasterise(g, [Rect(9.0, 0.0, 10.0, 10.0)]))
    with pytest.raises(ScenarioError, match="unreachable"):
        RouteFollower(FollowerConfig(), 0.3).start(walled, (1.0, 2.0), (18.0, 2.0))


def _segment_clearance(g: OccupancyGrid, a: tuple[float, float], b: tuple[float, float]
                       ) -> float:
    t = np.linspace(0.0, 1.0, 400)[:, None]
    pts = np.asarray(a) + t * (np.asarray(b) - np.asarray(a))
    return float(g.distance.lookup(pts).min())


def test_a_subgoal_behind_a_corner_is_replaced_by_the_farthest_visible_path_point() -> None:
    # Sub-goals switch within R2; just before the gap the next one (past the wall's top
    # corner) is within R2 but the straight segment to it passes the corner closer than the
    # footprint. The robot then aims at a path point it can reach straight.
    g = _grid()
    robot = (8.0, 6.8)
    blind = RouteFollower(FollowerConfig(line_of_sight=False), 0.3)
    blind.start(g, (1.0, 2.0), (18.0, 2.0))
    for xy in [(1.0, 2.0), (5.0, 5.0)]:
        blind.target(xy)
    behind = blind.target(robot)
    assert _segment_clearance(g, robot, behind) < 0.3  # the corner is in the way

    f = RouteFollower(FollowerConfig(), 0.3)
    f.start(g, (1.0, 2.0), (18.0, 2.0))
    for xy in [(1.0, 2.0), (5.0, 5.0)]:
        f.target(xy)
    seen = f.target(robot)
    assert seen != pytest.approx(behind)
    assert _segment_clearance(g, robot, seen) >= 0.3 - 1e-6
    assert f._tracker is not None
    s_seen, lateral, _ = f._tracker.project(np.asarray(seen))
    s_robot = f._tracker.project(np.asarray(robot))[0]
    s_behind = f._tracker.project(np.asarray(behind))[0]
    assert lateral < 1e-6  # on the path
    assert s_robot < s_seen < s_behind  # ahead of the robot, before the hidden sub-goal
    # the farthest such point: one step further along the path is no longer visible
    further = f._tracker.point_at(s_seen + f.config.sight_step_m)
    assert _segment_clearance(g, robot, (float(further[0]), float(further[1]))) < 0.3


def test_a_visible_subgoal_is_kept_as_it_is() -> None:
    f = RouteFollower(FollowerConfig(), 0.3)
    f.start(_grid(), (1.0, 2.0), (18.0, 2.0))
    assert f.subgoals is not None
    assert f.target((1.0, 2.0)) == pytest.approx(tuple(f.subgoals[0]))


def _open(w: int = 200, h: int = 100) -> OccupancyGrid:
    occ = np.zeros((h, w), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    return OccupancyGrid(occ, 0.1)


def test_a_detour_goes_round_the_blocked_cells_when_the_route_ahead_crosses_them() -> None:
    g = _open()  # 20 m x 10 m
    f = RouteFollower(FollowerConfig(), 0.3)
    f.start(g, (1.0, 5.0), (19.0, 5.0))
    straight = f.path.copy()
    # a band across the way, x 5-6 m, from y 2.5 to 7.5 m: open above and below it
    blocked = np.zeros(g.shape, dtype=bool)
    blocked[25:75, 50:60] = True
    assert not f.detour(g, (1.0, 5.0), blocked, max_ratio=1.0)  # round it is longer than 1x+1m
    assert f.path.shape == straight.shape and np.array_equal(f.path, straight)
    assert f.detour(g, (1.0, 5.0), blocked, max_ratio=2.0)
    cells = g.world_to_cell(f.path)
    assert not blocked[cells[:, 1], cells[:, 0]].any()  # the new route keeps out of the band
    # and so do the shortcuts between its key sub-goals, sampled every 5 cm
    sub = f.subgoals
    seg = np.concatenate([np.linspace(a, b, 200) for a, b in zip(sub[:-1], sub[1:], strict=True)])
    c = g.world_to_cell(seg)
    assert not blocked[c[:, 1], c[:, 0]].any()
    assert f.replans == 1


def test_no_detour_when_the_route_ahead_keeps_out_or_there_is_no_way_round() -> None:
    g = _open()
    f = RouteFollower(FollowerConfig(), 0.3)
    f.start(g, (1.0, 5.0), (19.0, 5.0))
    behind = np.zeros(g.shape, dtype=bool)
    behind[40:60, 2:5] = True  # behind the robot: nothing ahead to go round
    assert not f.detour(g, (1.0, 5.0), behind, max_ratio=5.0)
    far = np.zeros(g.shape, dtype=bool)
    far[40:60, 150:160] = True  # 14 m ahead, beyond DETOUR_AHEAD_M
    assert not f.detour(g, (1.0, 5.0), far, max_ratio=5.0)
    wall = np.zeros(g.shape, dtype=bool)
    wall[:, 50:60] = True  # across the whole world
    assert not f.detour(g, (1.0, 5.0), wall, max_ratio=5.0)
    assert f.replans == 0
