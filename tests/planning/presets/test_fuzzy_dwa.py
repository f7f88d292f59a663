"""fuzzy-dwa specifics: weights per cycle, gamma cap, initial weights, prediction, rejoining."""

import numpy as np
import pytest

from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.fuzzy import FuzzyWeightController
from fuzzydwa.planning import make_planner
from fuzzydwa.planning.core.base import Observation, Problem
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.obstacles import Rect, rasterise
from fuzzydwa.world.world import ObstacleState


def _open(w: int = 150, h: int = 80) -> OccupancyGrid:
    occ = np.zeros((h, w), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    return OccupancyGrid(occ, 0.1)


def _obs(grid, pose, vel=(0.5, 0.0), obstacles=None, t=0.0, goal=(13.0, 4.0)):
    return Observation(t, pose, vel, grid, 0, obstacles or ObstacleState.empty(), goal)


def test_initial_weights_first_then_fuzzy_with_gamma_cap() -> None:
    grid = _open()
    p = make_planner("fuzzy-dwa", RobotConfig(), WindowConfig())
    p.reset(Problem((4.0, 4.0, 0.0), (13.0, 4.0), grid, RobotConfig(), WindowConfig()))
    first = p.plan(_obs(grid, (4.0, 4.0, 0.0)))
    assert first.weights == pytest.approx((0.08, 0.2, 0.1))
    second = p.plan(_obs(grid, (4.05, 4.0, 0.0)))
    ctrl = FuzzyWeightController.paper()
    dg, do = second.info["dist_goal"], second.info["dist_obstacle"]
    expect = ctrl(np.array([dg]), np.array([do]))[0]
    assert second.weights[:2] == pytest.approx(tuple(expect[:2]))
    assert second.weights[2] == pytest.approx(min(expect[2], 0.3))
    # far from everything the rule base asks for a large gamma: the cap must bite
    assert expect[2] > 0.3 and second.weights[2] == pytest.approx(0.3)


def test_weights_follow_the_situation() -> None:
    """Near an obstacle beta rises (rules PM/PB x PS give beta PB)."""
    grid = _open()
    occ = grid.occupied | rasterise(grid, [Rect(3.0, 4.5, 3.5, 5.0)])
    near = grid.with_occupied(occ)
    p = make_planner("fuzzy-dwa", RobotConfig(), WindowConfig())
    for g, key in ((grid, "open"), (near, "near")):
        p.reset(Problem((2.8, 4.0, 0.0), (13.0, 4.0), g, RobotConfig(), WindowConfig()))
        p.plan(_obs(g, (2.8, 4.0, 0.0)))
        d = p.plan(_obs(g, (2.8, 4.0, 0.0)))
        if key == "open":
            beta_open = d.weights[1]
        else:
            assert d.weights[1] > beta_open
            assert d.info["dist_obstacle"] < 0.5


def test_predicts_moving_obstacles_along_rollouts() -> None:
    """An obstacle on a collision course is avoided only when its motion is predicted."""
    grid = _open()
    # obstacle 2 m ahead-left, moving right across the robot's course at 1 m/s
    obs = ObstacleState(np.array([[4.0, 5.5]]), np.array([[0.0, -1.0]]), np.array([0.3]),
                        np.array([False]), np.array([0]))
    pose = (2.5, 4.0, 0.0)
    batches = {}
    for predict in (True, False):
        p = make_planner("fuzzy-dwa", RobotConfig(), WindowConfig(),
                         {"predict_obstacles": predict})
        p.reset(Problem(pose, (13.0, 4.0), grid, RobotConfig(), WindowConfig()))
        batches[predict] = p.plan(_obs(grid, pose, (0.8, 0.0), obs)).n_admissible
    assert batches[True] < batches[False]


def test_off_the_path_it_aims_back_onto_the_path() -> None:
    """Position adjustment: 1 m off the global path, the target lies on the path 2 m ahead."""
    from fuzzydwa.planning.route.following import FollowerConfig, RouteFollower
    from fuzzydwa.planning.route.subgoals import PathTracker

    grid = _open(200, 100)
    on = RouteFollower(FollowerConfig(rejoin=True, lookahead_m=2.0), 0.3)
    off = RouteFollower(FollowerConfig(rejoin=False), 0.3)
    for f in (on, off):
        f.start(grid, (1.0, 5.0), (18.0, 5.0))
    robot = (5.2, 6.0)  # the straight route runs along y = 5
    sub = off.target(robot)
    tgt = on.target(robot)
    path = PathTracker(on.path)
    assert path.distance_to_path(np.array([tgt]))[0] < 1e-6      # on the path
    assert tgt[0] == pytest.approx(7.2, abs=0.05)                 # 2 m past the projection
    assert path.distance_to_path(np.array([sub]))[0] <= 0.05 + 1e-9  # key points: half a cell
    assert sub[0] > tgt[0] + 0.5                                  # without: the sub-goal ahead
    # close to the path (within the 0.3 m threshold) both aim at the sub-goal
    assert on.target((5.3, 5.2)) == off.target((5.3, 5.2))


def test_controller_from_yaml_path(tmp_path) -> None:
    from fuzzydwa.fuzzy import paper_yaml_path

    p = make_planner("fuzzy-dwa", RobotConfig(), WindowConfig(),
                     {"controller": str(paper_yaml_path())})
    assert isinstance(p.weighting.controller, FuzzyWeightController)


def test_bad_improved_terms_are_rejected() -> None:
    from fuzzydwa.errors import FuzzyDWAError

    with pytest.raises(FuzzyDWAError):
        make_planner("fuzzy-dwa", RobotConfig(), WindowConfig(), {"terms": {"a": -1.0}})
    with pytest.raises(FuzzyDWAError):
        make_planner("fuzzy-dwa", RobotConfig(), WindowConfig(), {"terms": {"nope": 1.0}})


def test_fuzzy_dwa_checks_its_stops_for_a_rest_horizon_and_refuses_a_negative_one() -> None:
    from fuzzydwa.errors import FuzzyDWAError
    from fuzzydwa.planning.presets.fuzzy_dwa import REST_HORIZON_S

    robot, window = RobotConfig(), WindowConfig()
    planner = make_planner("fuzzy-dwa", robot, window, {"recovery": False})
    assert planner.rest_horizon_s == REST_HORIZON_S > 0
    bare = make_planner("fuzzy-dwa", robot, window, {"rest_horizon_s": 0, "recovery": False})
    assert bare.rest_horizon_s == 0.0
    with pytest.raises(FuzzyDWAError, match="rest_horizon_s"):
        make_planner("fuzzy-dwa", robot, window, {"rest_horizon_s": -1.0})
