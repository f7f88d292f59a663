"""Moving obstacles drawn by the generator keep their whole path in free space."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

from fuzzydwa.scenario.generator import crossing_obstacles, path_blocked_share
from fuzzydwa.scenario.sources import load_reference
from fuzzydwa.world.grid import from_array
from fuzzydwa.world.obstacles import BackAndForth, ConstantVelocity, WaypointLoop


def _walled(res: float = 0.1):
    """A 10 m x 10 m map with a wall x in [4.5, 5.5), y in [0, 6)."""
    occ = np.zeros((100, 100), dtype=bool)
    occ[0:60, 45:55] = True
    return from_array(occ, res)


def test_blocked_share_measures_the_part_of_a_path_inside_obstacles() -> None:
    grid = _walled()
    # Shuttle from x = 2 to x = 8 at y = 3: the wall takes 1 m of the 6 m path, plus the
    # obstacle's size on either side.
    share = path_blocked_share(BackAndForth((2.0, 3.0), (8.0, 3.0), 0.5), grid, 0.25)
    assert share == pytest.approx((1.0 + 2 * 0.25) / 6.0, abs=0.03)
    # The same shuttle above the wall never touches it.
    assert path_blocked_share(BackAndForth((2.0, 8.0), (8.0, 8.0), 0.5), grid, 0.25) == 0.0
    # A loop round the wall's top end clears it by 0.5 m.
    loop = WaypointLoop([(4.0, 7.0), (6.0, 7.0), (6.0, 6.5), (4.0, 6.5)], 0.4)
    assert path_blocked_share(loop, grid, 0.25) == 0.0
    assert path_blocked_share(loop, grid, 0.6) > 0.0
    # A constant-velocity pass: only the part inside the map counts (1.5 m of the 10 m; the
    # map's outermost half cells read as its edge), or only the part near a point.
    cv = ConstantVelocity((-20.0, 3.0), (1.0, 0.0))
    assert 0.15 <= path_blocked_share(cv, grid, 0.25) <= 0.19
    assert path_blocked_share(cv, grid, 0.25, near=((2.0, 3.0), 1.5)) == 0.0
    assert path_blocked_share(cv, grid, 0.25, near=((5.0, 3.0), 0.7)) == 1.0


def test_crossing_obstacles_keep_out_of_the_walls_they_would_cross() -> None:
    grid = _walled()
    start, goal = (2.0, 3.0), (8.0, 3.0)

    def shares(**kwargs: Any) -> list[float]:
        out = []
        for seed in range(6):
            drawn = crossing_obstacles(np.random.default_rng(seed), start, goal, 3,
                                       speed_mps=(0.3, 0.6), size_m=0.25, shape="disc",
                                       half_span_m=(1.0, 2.5), **kwargs)
            assert len(drawn) == 3
            out += [path_blocked_share(d.motion, grid, 0.25) for d in drawn]
        return out

    assert shares(grid=grid) == [0.0] * 18
    # Without the map the same draws cross the wall.
    assert max(shares()) > 0.0


def test_random_source_worlds_have_moving_obstacles_in_free_space() -> None:
    # Shuttles and patrols of random worlds: drawn again until their path is free, so only a
    # map without room for one keeps a path through obstacles (the least blocked draw).
    free = periodic = 0
    for world in range(6):
        sc = load_reference(f"random:{world}?size_m=15,15&density=0.06&dynamic=4"
                            "&min_separation_m=9&dynamic_speed_mps=0.2,0.8")
        for seed in range(3):
            setup = sc.setup(seed)
            assert len(setup.world.dynamic) == 4
            for d in setup.world.dynamic:
                if isinstance(d.motion, ConstantVelocity):
                    continue  # a one-way pass enters and leaves through the border
                periodic += 1
                clearance = d.size_m * (math.sqrt(2) if d.is_square else 1.0)
                free += path_blocked_share(d.motion, setup.world.true, clearance) == 0.0
    assert periodic >= 24
    assert free >= 0.9 * periodic


@pytest.mark.parametrize("kind", ["orca", "sfm"])
def test_crossing_people_are_discs_whose_way_across_keeps_out_of_the_walls(kind: str) -> None:
    pytest.importorskip("pyrvo")
    from fuzzydwa.world.crowd import ReactiveMotion

    grid = _walled()
    start, goal = (2.0, 3.0), (8.0, 3.0)
    for seed in range(4):
        drawn = crossing_obstacles(np.random.default_rng(seed), start, goal, 3,
                                   speed_mps=(0.5, 1.0), shape="square", motions=(kind,),
                                   half_span_m=(1.0, 2.5), grid=grid)
        for d in drawn:
            m = d.motion
            assert isinstance(m, ReactiveMotion) and m.policy == kind
            assert not d.is_square  # a person is a disc, whatever the shape asked
            assert 0.5 <= m.v_pref_mps <= 1.0
            # start and goal on either side of the robot's line y = 3, the way clear of the wall
            assert (m.start[1] - 3.0) * (m.goal[1] - 3.0) < 0
            assert path_blocked_share(m, grid, d.size_m) == 0.0


def test_random_source_people_walk_among_the_walls_without_entering_them() -> None:
    pytest.importorskip("pyrvo")
    from fuzzydwa.sim.simulator import Simulator
    from fuzzydwa.world.crowd import OrcaMotion

    sc = load_reference("random:2?size_m=10,10&density=0.08&dynamic=3&dynamic_motions=orca"
                        "&dynamic_size_m=0.3")
    setup = sc.setup(0)
    assert setup.world.crowd is not None
    assert all(isinstance(d.motion, OrcaMotion) for d in setup.world.dynamic)
    episode = Simulator(setup, record_obstacles=True).run(sc.planner("fuzzy-dwa", {}))
    walked = 0.0
    for d in setup.world.dynamic:
        track = d.motion.path(episode.metrics["time_s"])
        walked += float(np.hypot(*(track[-1] - track[0])))
        # the body never enters a wall (ORCA's obstacles are the map's cells, merged)
        assert setup.world.true.distance.lookup(track).min() > d.size_m - 0.05
    assert walked > 1.0  # they did walk
