"""Line of sight and the range sensor on hand-made grids."""

from __future__ import annotations

import numpy as np
import pytest

from fuzzydwa.config import SensorConfig
from fuzzydwa.world.grid import from_array
from fuzzydwa.world.obstacles import ConstantVelocity, DynamicObstacle
from fuzzydwa.world.sensor import RangeSensor, line_of_sight
from fuzzydwa.world.world import World


def _grid(h: int, w: int, blocked: list[tuple[int, int]], res: float = 1.0):
    """Grid of ``h x w`` cells with ``blocked`` given as (ix, iy)."""
    occ = np.zeros((h, w), dtype=bool)
    for ix, iy in blocked:
        occ[iy, ix] = True
    return from_array(occ, res)


def test_wall_between_blocks_the_view():
    wall = [(5, iy) for iy in range(10)]
    grid = _grid(10, 10, wall)
    origin = np.array([1.5, 5.5])
    targets = np.array([[8.5, 5.5], [8.5, 0.5], [3.5, 9.5], [4.5, 2.5], [1.5, 0.5]])
    vis = line_of_sight(grid, origin, targets)
    assert list(vis) == [False, False, True, True, True]


def test_face_of_obstacle_visible_cell_behind_not():
    grid = _grid(10, 10, [(5, 5), (6, 5)])
    origin = np.array([1.5, 5.5])
    vis = line_of_sight(grid, origin, np.array([[5.5, 5.5], [6.5, 5.5], [7.5, 5.5],
                                                [6.5, 7.5]]))
    # The near face is seen; the cell behind it and the free cell beyond are hidden; a cell
    # off to the side is in plain view.
    assert list(vis) == [True, False, False, True]


def test_line_of_sight_on_fine_grid_and_outside_grid():
    # 0.1 m cells: a thin wall at x in [2.0, 2.1] between y = 1 and 3.
    occ = np.zeros((40, 40), dtype=bool)
    occ[10:30, 20] = True
    grid = from_array(occ, 0.1)
    o = np.array([0.5, 2.0])
    vis = line_of_sight(grid, o, np.array([[3.5, 2.0], [2.5, 3.9], [2.05, 2.0], [5.0, 2.0],
                                           [1.9, 2.9]]))
    # Behind the wall, over its top end, the wall face itself, outside the grid, in front.
    assert list(vis) == [False, True, True, False, True]


def test_diagonal_wall_blocks_the_view():
    # A diagonal wall drawn as an 8-connected line of cells (k, k): every segment from one side
    # to the other passes through one of its cells (or exactly through a shared corner, which
    # random targets never hit), so nothing on the far side is visible.
    occ = np.eye(20, dtype=bool)
    grid = from_array(occ, 1.0)
    rng = np.random.default_rng(0)
    pts = rng.uniform(0.0, 20.0, size=(3000, 2))
    behind = pts[np.floor(pts[:, 1]) - np.floor(pts[:, 0]) >= 2]
    assert len(behind) > 500
    # The same side of the wall is in view.
    front = pts[np.floor(pts[:, 0]) - np.floor(pts[:, 1]) >= 2]
    assert line_of_sight(grid, np.array([15.3, 4.6]), front).all()
    vis = line_of_sight(grid, np.array([15.3, 4.6]), behind)
    assert not vis.any(), f"{int(vis.sum())} of {len(behind)} targets seen through the wall, " \
        f"e.g. {behind[vis][:3].tolist()}"


def _sensor_world():
    # Known: a wall at ix = 4, iy in 0..3. New (unknown) cells A, B, C, and a pair D1 D2 in a row.
    known = _grid(12, 12, [(4, iy) for iy in range(4)])
    new = {"A": (3, 3), "B": (5, 1), "C": (1, 9), "D1": (8, 8), "D2": (9, 8)}
    true_occ = known.occupied.copy()
    for ix, iy in new.values():
        true_occ[iy, ix] = True
    true = known.with_occupied(true_occ)
    return World(known, true), new


def _as_set(cells: np.ndarray) -> set[tuple[int, int]]:
    return {(int(a), int(b)) for a, b in cells}


def test_range_sensor_learns_new_cells_in_range_and_sight_once():
    world, new = _sensor_world()
    sensor = RangeSensor(world, SensorConfig(range_m=4.0))
    assert sensor.n_new_cells == 5
    here = np.array([1.5, 1.5])
    # A is 2.8 m away in plain view; B is 4.0 m away behind the known wall; C is 8 m away.
    assert _as_set(sensor.sense_static(here)) == {new["A"]}
    # Only once.
    assert len(sensor.sense_static(here)) == 0
    # From further up, C is 3 m away and in view; B is now out of range.
    assert _as_set(sensor.sense_static(np.array([1.5, 6.5]))) == {new["C"]}
    # From the other side of the wall, B is in view.
    assert _as_set(sensor.sense_static(np.array([6.5, 3.5]))) == {new["B"]}
    # D1 and D2 lie in a row along x: from the left only the face D1 is seen ...
    assert _as_set(sensor.sense_static(np.array([6.5, 8.5]))) == {new["D1"]}
    # ... and D2 once the robot is past them.
    assert _as_set(sensor.sense_static(np.array([11.5, 8.5]))) == {new["D2"]}
    assert len(sensor.sense_static(np.array([1.5, 1.5]))) == 0
    sensor.reset()
    assert _as_set(sensor.sense_static(here)) == {new["A"]}


def test_range_sensor_range_boundary():
    world, new = _sensor_world()
    # Just under 2.83 m: A (2 * sqrt 2 away) is out of range.
    short = RangeSensor(world, SensorConfig(range_m=2.8))
    assert len(short.sense_static(np.array([1.5, 1.5]))) == 0
    longer = RangeSensor(world, SensorConfig(range_m=2.9))
    assert _as_set(longer.sense_static(np.array([1.5, 1.5]))) == {new["A"]}


def test_range_sensor_without_new_obstacles():
    grid = _grid(5, 5, [(2, 2)])
    sensor = RangeSensor(World.static(grid), SensorConfig())
    assert sensor.n_new_cells == 0
    assert sensor.sense_static(np.array([0.5, 0.5])).shape == (0, 2)
    assert len(sensor.sense_dynamic(np.array([0.5, 0.5]), 0.0)) == 0


def test_sense_dynamic_filters_by_range_and_line_of_sight():
    grid = _grid(20, 20, [(5, iy) for iy in range(0, 8)])  # wall x in [5, 6], y in [0, 8]
    obstacles = (
        DynamicObstacle("disc", 0.3, ConstantVelocity((3.5, 3.0), (0.5, 0.0)), "near"),
        DynamicObstacle("square", 0.25, ConstantVelocity((7.0, 3.0), (0.0, 1.0)), "behind"),
        DynamicObstacle("disc", 0.3, ConstantVelocity((2.0, 15.0), (0.0, 0.0)), "far"),
        # Centre 5.2 m away, surface 4.7 m away: within a 5 m range.
        DynamicObstacle("disc", 0.5, ConstantVelocity((2.0, 8.2), (0.0, 0.0)), "edge"),
    )
    world = World.static(grid, obstacles)
    sensor = RangeSensor(world, SensorConfig(range_m=5.0))
    here = np.array([2.0, 3.0])
    seen = sensor.sense_dynamic(here, 0.0)
    names = [obstacles[i].name for i in seen.index]
    assert names == ["near", "edge"]
    np.testing.assert_allclose(seen.position, [[3.5, 3.0], [2.0, 8.2]])
    np.testing.assert_allclose(seen.velocity, [[0.5, 0.0], [0.0, 0.0]])
    np.testing.assert_allclose(seen.size, [0.3, 0.5])
    # "behind" (surface 4.75 m away) was in range but hidden by the wall. At t = 6 s it is at
    # (7, 9), 7.8 m away; "near" is at (6.5, 3), in range but now behind the wall.
    later = sensor.sense_dynamic(here, 6.0)
    assert [obstacles[i].name for i in later.index] == ["edge"]
    # From above the wall "behind" (1.4 m away) is in view; "near" is 6.7 m away.
    top = sensor.sense_dynamic(np.array([6.0, 10.0]), 6.0)
    assert [obstacles[i].name for i in top.index] == ["behind", "edge"]
    np.testing.assert_allclose(top.position[0], [7.0, 9.0])


@pytest.mark.parametrize("range_m", [0.0, -1.0, float("nan")])
def test_sensor_config_rejects_bad_range(range_m):
    from fuzzydwa.errors import ConfigError

    with pytest.raises(ConfigError):
        SensorConfig(range_m=range_m)


def test_face_of_a_new_obstacle_is_seen_at_a_grazing_angle() -> None:
    """A long wall seen almost edge-on: its near face cells are visible, not just the closest."""
    from fuzzydwa.config import SensorConfig
    from fuzzydwa.world.grid import OccupancyGrid
    from fuzzydwa.world.sensor import RangeSensor
    from fuzzydwa.world.world import World

    known = np.zeros((40, 80), dtype=bool)
    true = known.copy()
    true[20:25, 20:60] = True  # a 4 m x 0.5 m block, bottom face at y = 2.0
    grid = OccupancyGrid(known, 0.1)
    world = World(grid, grid.with_occupied(true))
    sensor = RangeSensor(world, SensorConfig(range_m=5.0))
    cells = sensor.sense_static(np.array([1.0, 1.5]))  # 0.5 m below the face, far to the left
    seen = {(int(ix), int(iy)) for ix, iy in cells}
    bottom_row = {(ix, 20) for ix in range(20, 60)
                  if np.hypot((ix + 0.5) * 0.1 - 1.0, 2.0 - 1.5) <= 5.0}
    assert len(bottom_row) > 30
    assert bottom_row <= seen  # every bottom-face cell in range is hit by a beam
    # only the bottom face and the left face (also turned toward the robot) are visible
    assert all(iy == 20 or ix == 20 for ix, iy in seen)


def test_obstacle_coming_round_a_corner_is_seen_by_its_edge() -> None:
    # Wall cells x in [5, 6), y in [0, 5): the robot at (2, 6) looks past the wall's top corner.
    grid = _grid(12, 12, [(5, iy) for iy in range(0, 5)])
    # A disc of 0.8 m centred at (6.5, 4.6): the segment to its centre crosses the wall, the
    # part of its outline above y = 5 is in plain view.
    obstacle = DynamicObstacle("disc", 0.8, ConstantVelocity((6.5, 4.6), (0.0, 0.0)), "corner")
    world = World.static(grid, (obstacle,))
    here = np.array([2.0, 6.0])
    assert not line_of_sight(grid, here, np.array([[6.5, 4.6]]))[0]
    seen = RangeSensor(world, SensorConfig(range_m=8.0)).sense_dynamic(here, 0.0)
    assert list(seen.index) == [0]
    # Lower down, the whole disc is behind the wall: not seen.
    hidden = DynamicObstacle("disc", 0.3, ConstantVelocity((7.0, 2.0), (0.0, 0.0)), "hidden")
    world = World.static(grid, (hidden,))
    assert len(RangeSensor(world, SensorConfig(range_m=8.0)).sense_dynamic(here, 0.0)) == 0
