"""Safety regressions reproduced from real BARN worlds, and the safety margin.

* Straight braking: on the old main (96729c9) fuzzy-dwa on BARN world_030 (and world_290) had
  no admissible sample for several cycles, braked straight ahead (w = 0) and ran into the wall
  (collisions = 1). The continuation-checked admissibility keeps such runs out of contact.
* Frozen in contact: on the old main world_120 touched a wall by less than 0.1 mm and then only
  (0, 0) was admissible, until the time limit. Motions that do not come closer stay admissible.
* The safety margin: kept where there is room, never closing a passage the footprint fits.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
from campaign_testkit import BARN_DIR, need  # noqa: E402

from fuzzydwa.config import RobotConfig, SensorConfig, WindowConfig  # noqa: E402
from fuzzydwa.planning.core.base import Decision, Observation, PlanStatus, Problem  # noqa: E402
from fuzzydwa.planning.core.window import continuation_check, evaluate_window  # noqa: E402
from fuzzydwa.planning.presets.dwa import dwa_planner  # noqa: E402
from fuzzydwa.planning.presets.fuzzy_dwa import fuzzy_dwa_planner  # noqa: E402
from fuzzydwa.scenario import load_scenario  # noqa: E402
from fuzzydwa.sim import SimSetup, Simulator  # noqa: E402
from fuzzydwa.study.run import run_episode  # noqa: E402
from fuzzydwa.world.grid import OccupancyGrid  # noqa: E402
from fuzzydwa.world.world import ObstacleState, World  # noqa: E402

NO_RECOVERY = {"recovery": {"enabled": False}}
EMPTY = ObstacleState.empty()


def _barn(n: int) -> str:
    return f"barn:{need(BARN_DIR / f'world_{n:03d}.npy')}"


def _step(pose, vel, command, robot, dt):
    """The simulator's clamp and Euler update (v floor at v_min_mps)."""
    v = min(max(command[0], vel[0] - robot.a_v_mps2 * dt, robot.v_min_mps),
            vel[0] + robot.a_v_mps2 * dt, robot.v_max_mps)
    w = min(max(command[1], vel[1] - robot.a_w_radps2 * dt, -robot.w_max_radps),
            vel[1] + robot.a_w_radps2 * dt, robot.w_max_radps)
    x, y, th = pose
    return (x + v * math.cos(th) * dt, y + v * math.sin(th) * dt, th + w * dt), (v, w)


def _clearance(grid: OccupancyGrid, xy, radius: float) -> float:
    return float(grid.distance.lookup(np.array([xy], dtype=float))[0]) - radius


# -- straight braking into the wall ---------------------------------------------------------

@pytest.mark.parametrize("world", [30, 290])
def test_barn_world_that_braked_straight_into_a_wall_stays_out_of_contact(world):
    # Old main: world_030 collided at t = 10.2 s after 13 NO_ADMISSIBLE cycles, the last 8 in a
    # row braking straight (w = 0); world_290 at t = 8.6 s after 10 in a row.
    ep = run_episode(_barn(world), "fuzzy-dwa", params=NO_RECOVERY)
    assert ep.metrics["collisions"] == 0
    assert ep.metrics["min_clearance_m"] >= 0.0
    assert float(np.min(ep.series["clearance"])) >= 0.0
    assert ep.metrics["recoveries"] == 0  # the bare planner: no recovery layer helped
    assert ep.metrics["path_length_m"] > 3.0  # it really drove into the place it used to hit


# World_030 on the old main (PYTHONPATH=<96729c9>/src, run_episode(barn world_030, fuzzy-dwa)),
# state 88 of its series (t = 8.8 s): the last state before the NO_ADMISSIBLE streak; from the
# decision taken there the old planner braked straight ahead and touched the wall at state 102
# (t = 10.2 s, clearance -0.94 mm). (x, y, theta) and (v, w) as recorded:
OLD_030_POSE = (-1.797458034652377, 7.31716630072931, 0.9224828475100995)
OLD_030_VEL = (0.3599999999999992, -0.052359877559830154)


@pytest.mark.parametrize("planner_cls", [dwa_planner, fuzzy_dwa_planner])
def test_decisions_from_the_old_pre_contact_state_keep_out_of_contact(planner_cls):
    setup = load_scenario(_barn(30)).setup(None)
    robot, window, grid = setup.robot, setup.window, setup.world.known
    assert _clearance(grid, OLD_030_POSE[:2], robot.radius_m) == pytest.approx(0.2426, abs=1e-3)
    planner = planner_cls(robot=robot, window=window)
    planner.reset(Problem(OLD_030_POSE, setup.goal_xy, grid, robot, window))
    pose, vel = OLD_030_POSE, OLD_030_VEL
    statuses = []
    for i in range(40):
        obs = Observation(0.1 * i, pose, vel, grid, 0, EMPTY, setup.goal_xy)
        d = planner.plan(obs)
        statuses.append(d.status)
        check = continuation_check(pose, np.asarray([d.command], dtype=float), grid.distance,
                                   EMPTY, robot, window, predict=False)
        assert check.min_static[0] >= 0.0, (i, d.command, check.min_static[0])
        assert bool(check.clear(0.0)[0])
        pose, vel = _step(pose, vel, d.command, robot, window.dt_s)
        c_true = _clearance(setup.world.true, pose[:2], robot.radius_m)
        assert c_true >= 0.0, (i, pose, c_true)
    # Where the old planner found nothing admissible, the new one does.
    assert statuses[0] is PlanStatus.OK


# -- frozen in contact ----------------------------------------------------------------------

RES = 0.05


def _room(w_m: float = 6.0, h_m: float = 4.0) -> OccupancyGrid:
    occ = np.zeros((round(h_m / RES), round(w_m / RES)), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    return OccupancyGrid(occ, RES)


def _x_at_clearance(grid: OccupancyGrid, y: float, radius: float, target: float) -> float:
    """x near the right wall where the footprint clearance is ``target`` (bisection)."""
    lo, hi = grid.shape[1] * RES * 0.5, grid.shape[1] * RES - RES
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        if _clearance(grid, (mid, y), radius) > target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def test_touching_a_wall_rotate_and_move_away_are_admissible_moving_in_is_not():
    robot, window = RobotConfig(), WindowConfig()
    grid = _room()
    y = 2.0
    x = _x_at_clearance(grid, y, robot.radius_m, -1e-4)
    assert _clearance(grid, (x, y), robot.radius_m) == pytest.approx(-1e-4, abs=2e-6)
    facing_wall = (x, y, 0.0)
    commands = np.array([[0.0, 0.0], [0.0, 0.1], [0.0, -0.1],  # stand, rotate in place
                         [0.0, robot.w_max_radps],
                         [0.02, 0.0], [0.05, 0.1]],  # further into the wall
                        dtype=float)
    b = evaluate_window(facing_wall, (0.0, 0.0), grid.distance, EMPTY, robot, window,
                        predict=False, commands=commands)
    assert b.admissible.tolist() == [True, True, True, True, False, False]
    # Facing away from the wall, driving off is admissible.
    facing_away = (x, y, math.pi)
    away = np.array([[0.02, 0.0], [0.02, 0.05]], dtype=float)
    b = evaluate_window(facing_away, (0.0, 0.0), grid.distance, EMPTY, robot, window,
                        predict=False, commands=away)
    assert b.admissible.all()


class _NudgeThen:
    """Creeps forward (blindly) until the footprint touches, then hands over to ``inner``."""

    name = "nudge-then"
    global_path = None
    subgoals = None

    def __init__(self, inner, grid: OccupancyGrid, radius: float) -> None:
        self.inner, self.grid, self.radius = inner, grid, radius
        self.touched = False

    def reset(self, problem: Problem) -> None:
        self.inner.reset(problem)
        self.touched = False

    def plan(self, obs: Observation) -> Decision:
        if not self.touched and _clearance(self.grid, obs.pose[:2], self.radius) >= 0:
            return Decision((0.002, 0.0), PlanStatus.OK, obs.goal_xy, (0.0, 0.0, 0.0))
        self.touched = True
        return self.inner.plan(obs)


@pytest.mark.parametrize("planner_cls", [dwa_planner, fuzzy_dwa_planner])
def test_a_robot_touching_a_wall_gets_out_of_contact(planner_cls):
    robot, window = RobotConfig(), WindowConfig()
    grid = _room()
    y = 2.0
    x = _x_at_clearance(grid, y, robot.radius_m, 1e-4)  # just outside, facing the wall
    setup = SimSetup(World.static(grid), robot, window, SensorConfig(), (x, y, 0.0),
                     (1.0, 2.0), 20.0)
    nudge = _NudgeThen(planner_cls(robot=robot, window=window), grid, robot.radius_m)
    ep = Simulator(setup).run(nudge)
    c = ep.series["clearance"]
    touching = np.flatnonzero(c < 0)
    assert len(touching) and c[touching[0]] > -5e-4  # the nudge made a 0.1 mm contact
    assert ep.metrics["collisions"] == 1
    # The planner does not freeze there: it leaves contact and stays out of it.
    assert np.all(c[touching[-1] + 1:] > 0)
    # Turning around in place keeps the disc's clearance (-0.1 mm): contact may last as long
    # as a half turn at w_max (plus speeding up and slowing down), not until the time limit.
    half_turn_cycles = math.pi / robot.w_max_radps / window.dt_s
    assert touching[-1] - touching[0] < 1.5 * half_turn_cycles
    assert ep.metrics["reached_goal"]


# -- the safety margin ----------------------------------------------------------------------

def _corridor(length_m: float, width_m: float, wall_m: float = 0.5) -> OccupancyGrid:
    """A straight corridor along x, walls ``wall_m`` thick above and below, open ends closed."""
    nx = round(length_m / RES)
    nw = round(width_m / RES)
    nwall = round(wall_m / RES)
    occ = np.zeros((2 * nwall + nw, nx), dtype=bool)
    occ[:nwall, :] = occ[nwall + nw:, :] = True
    occ[:, 0] = occ[:, -1] = True
    return OccupancyGrid(occ, RES)


def test_open_corridor_braking_continuations_keep_the_margin():
    robot, window = RobotConfig(), WindowConfig()
    wall = 0.5
    grid = _corridor(10.0, 2.0, wall)
    # The goal hugs the lower wall (footprint clearance 0.03 m at the goal), so a heading-driven
    # DWA wants to come closer than the margin on the way.
    start, goal = (1.0, wall + 1.0, 0.0), (9.0, wall + robot.radius_m + 0.03)
    planner = dwa_planner(robot=robot, window=window)
    planner.reset(Problem(start, goal, grid, robot, window))
    pose, vel = start, (0.0, 0.0)
    closest = math.inf
    kept = 0
    for i in range(200):
        obs = Observation(0.1 * i, pose, vel, grid, 0, EMPTY, goal)
        batch = evaluate_window(pose, vel, grid.distance, EMPTY, robot, window, predict=False)
        d = planner.plan(obs)
        check = continuation_check(pose, np.asarray([d.command], dtype=float), grid.distance,
                                   EMPTY, robot, window, predict=False)
        if batch.tier == "clear":  # there is room to keep the margin: the choice keeps it
            assert check.min_static[0] >= robot.safety_margin_m - 1e-9, (i, d.command)
            kept += 1
        closest = min(closest, float(check.min_static[0]))
        pose, vel = _step(pose, vel, d.command, robot, window.dt_s)
        if math.hypot(goal[0] - pose[0], goal[1] - pose[1]) <= window.goal_tolerance_m:
            break
    else:
        pytest.fail("did not reach the goal")
    # The margin was binding (the robot came near it), not trivially far away, and the
    # check above ran.
    assert closest < robot.safety_margin_m + 0.05
    assert kept > 10


def _passage_setup(robot: RobotConfig, width_m: float) -> SimSetup:
    """An open room, a wall across it with one straight passage ``width_m`` wide, 2 m long."""
    w_m, h_m = 10.0, 6.0
    occ = np.zeros((round(h_m / RES), round(w_m / RES)), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    x0, x1 = round(4.0 / RES), round(6.0 / RES)
    yc = round(3.0 / RES)
    half = round(width_m / RES / 2)
    occ[:yc - half, x0:x1] = True
    occ[yc + half:, x0:x1] = True
    grid = OccupancyGrid(occ, RES)
    return SimSetup(World.static(grid), robot, WindowConfig(), SensorConfig(),
                    (1.5, 3.0, 0.0), (8.5, 3.0), 60.0)


PASSAGE_M = 0.7  # footprint 0.6 m < 0.7 m < footprint + 2 * margin = 0.8 m


def _passage_run(name: str, robot: RobotConfig):
    from fuzzydwa.planning.presets.factory import make_planner

    setup = _passage_setup(robot, PASSAGE_M)
    return Simulator(setup).run(make_planner(name, robot, setup.window, dict(NO_RECOVERY)))


@pytest.mark.parametrize("name", ["dwa", "fuzzy-dwa"])
def test_passage_narrower_than_the_margin_is_passed_slowly(name):
    # RobotConfig / docs/design.md: "passages narrower than footprint + 2 x margin stay open,
    # taken slowly" (at no more than margin_speed_mps).
    robot = RobotConfig()
    assert 2 * robot.radius_m < PASSAGE_M < 2 * (robot.radius_m + robot.safety_margin_m)
    ep = _passage_run(name, robot)
    assert ep.outcome == "reached"
    assert ep.metrics["collisions"] == 0
    x, v, c = ep.series["x"], ep.series["v"], ep.series["clearance"]
    inside = (x > 4.0 + robot.radius_m) & (x < 6.0 - robot.radius_m)
    assert inside.sum() > 5
    assert float(np.max(c[inside])) < robot.safety_margin_m  # really inside the margin there
    assert float(np.max(np.abs(v[inside]))) <= robot.margin_speed_mps + 1e-9


@pytest.mark.parametrize("name", ["dwa", "fuzzy-dwa"])
def test_the_margin_keeps_at_least_the_clearance_of_a_run_without_it(name):
    with_margin = _passage_run(name, RobotConfig())
    without = _passage_run(name, RobotConfig(safety_margin_m=0.0))
    for ep in (with_margin, without):
        assert ep.metrics["reached_goal"] and ep.metrics["collisions"] == 0
    assert with_margin.metrics["min_clearance_m"] >= without.metrics["min_clearance_m"] - 1e-9
