"""Route following shared by astar-dwa and fuzzy-dwa: sub-goal switching and replanning."""

import numpy as np
import pytest

from fuzzydwa.errors import ScenarioError
from fuzzydwa.planning.following import FollowerConfig, RouteFollower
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
