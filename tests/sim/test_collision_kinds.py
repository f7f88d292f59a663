"""Collision kinds, recovery metrics, and the reverse allowance of a Decision."""

from __future__ import annotations

import json

import numpy as np
import pytest

from fuzzydwa.config import RobotConfig, SensorConfig, WindowConfig
from fuzzydwa.planning.core.base import Decision, Observation, PlanStatus, Problem
from fuzzydwa.sim import METRIC_KEYS, SimSetup, Simulator
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.obstacles import ConstantVelocity, DynamicObstacle
from fuzzydwa.world.world import World

NEW_KEYS = ("collisions_static", "collisions_moving", "collisions_while_stopped", "recoveries",
            "stuck_time_s")


class Blind:
    """Sends the same command every cycle, whatever is in the way."""

    name = "blind"
    global_path = None
    subgoals = None

    def __init__(self, command, reverse_mps: float = 0.0) -> None:
        self.command, self.reverse_mps = command, reverse_mps

    def reset(self, problem: Problem) -> None:
        pass

    def plan(self, obs: Observation) -> Decision:
        return Decision(self.command, PlanStatus.OK, obs.goal_xy, (0.0, 0.0, 0.0),
                        reverse_mps=self.reverse_mps)


def _room(w_m: float = 6.0, h_m: float = 4.0, res: float = 0.1) -> OccupancyGrid:
    occ = np.zeros((round(h_m / res), round(w_m / res)), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    return OccupancyGrid(occ, res)


def _run(world, planner, start, goal, time_limit_s, robot=None):
    setup = SimSetup(world, robot or RobotConfig(), WindowConfig(), SensorConfig(), start, goal,
                     time_limit_s)
    return Simulator(setup).run(planner)


def test_driving_into_a_wall_is_one_static_collision():
    # Facing the east wall 1.5 m ahead, the goal behind the robot: it drives on into the wall.
    ep = _run(World.static(_room()), Blind((0.5, 0.0)), (4.0, 2.0, 0.0), (1.0, 2.0), 8.0)
    m = ep.metrics
    assert float(np.min(ep.series["clearance"])) < 0
    assert m["collisions"] == 1
    assert m["collisions_static"] == 1
    assert m["collisions_moving"] == 0
    assert m["collisions_while_stopped"] == 0
    assert m["recoveries"] == 0 and m["stuck_time_s"] == 0.0


def test_a_standing_robot_hit_by_a_moving_disc():
    disc = DynamicObstacle("disc", 0.3, ConstantVelocity((5.0, 2.0), (-0.5, 0.0)), "ram")
    ep = _run(World.static(_room(), (disc,)), Blind((0.0, 0.0)), (2.0, 2.0, 0.0), (1.0, 3.0),
              8.0)
    m = ep.metrics
    assert np.all(ep.series["v"] == 0) and np.all(ep.series["x"] == 2.0)
    assert m["collisions"] == 1
    assert m["collisions_moving"] == 1
    assert m["collisions_static"] == 0
    assert m["collisions_while_stopped"] == 1


def test_driving_into_a_moving_disc_is_not_while_stopped():
    # The same disc standing still; this time the robot drives into it.
    disc = DynamicObstacle("disc", 0.3, ConstantVelocity((4.0, 2.0), (0.0, 0.0)), "post")
    ep = _run(World.static(_room(), (disc,)), Blind((0.5, 0.0)), (1.5, 2.0, 0.0), (1.0, 3.0),
              6.0)
    m = ep.metrics
    assert m["collisions_moving"] == 1 and m["collisions_static"] == 0
    assert m["collisions_while_stopped"] == 0


def test_new_metrics_are_listed_and_serialised():
    for k in NEW_KEYS:
        assert k in METRIC_KEYS
    assert METRIC_KEYS.index("collisions") < METRIC_KEYS.index("collisions_static")
    ep = _run(World.static(_room()), Blind((0.5, 0.0)), (4.0, 2.0, 0.0), (1.0, 2.0), 8.0)
    d = ep.to_dict()
    back = json.loads(json.dumps(d))  # JSON-able; metrics at the top level
    for k in NEW_KEYS:
        assert back[k] == ep.metrics[k], k
    assert back["collisions_static"] == 1
    assert "mode" in back["series"]
    assert "mode" in ep.series and np.all(ep.series["mode"] == 0)


def test_reverse_allowance_lets_the_simulator_reverse():
    robot = RobotConfig()
    assert robot.v_min_mps == 0.0
    world = World.static(_room())
    back = _run(world, Blind((-0.1, 0.0), reverse_mps=0.1), (3.0, 2.0, 0.0), (5.0, 2.0), 2.0)
    v, x = back.series["v"], back.series["x"]
    assert v.min() == pytest.approx(-0.1)
    assert x[-1] < 3.0 - 0.1
    # Without it the same command is clamped at v_min_mps = 0: the robot stays.
    stay = _run(world, Blind((-0.1, 0.0)), (3.0, 2.0, 0.0), (5.0, 2.0), 2.0)
    assert stay.series["v"].min() == 0.0 and np.all(stay.series["x"] == 3.0)
    # The allowance bounds the reverse speed too.
    slow = _run(world, Blind((-0.3, 0.0), reverse_mps=0.05), (3.0, 2.0, 0.0), (5.0, 2.0), 2.0)
    assert slow.series["v"].min() == pytest.approx(-0.05)
