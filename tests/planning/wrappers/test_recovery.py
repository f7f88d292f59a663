"""The recovery layer: configuration, stuck detection, each behaviour, and a DWA local minimum."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzydwa.config import RobotConfig, SensorConfig, WindowConfig
from fuzzydwa.errors import PlannerError
from fuzzydwa.planning.core.base import Decision, Observation, PlanStatus, Problem
from fuzzydwa.planning.presets.astar_dwa import astar_dwa_planner
from fuzzydwa.planning.presets.factory import make_planner
from fuzzydwa.planning.presets.local import SampledLocalPlanner
from fuzzydwa.planning.wrappers.recovery import (
    MODE_CODES,
    RecoveringPlanner,
    RecoveryConfig,
    recovery_config,
    with_recovery,
)
from fuzzydwa.sim import SimSetup, Simulator
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.world import ObstacleState, World

RES = 0.05
EMPTY = ObstacleState.empty()
ROBOT, WINDOW = RobotConfig(), WindowConfig()


def _room(w_m: float = 6.0, h_m: float = 6.0) -> OccupancyGrid:
    occ = np.zeros((round(h_m / RES), round(w_m / RES)), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    return OccupancyGrid(occ, RES)


class Fixed:
    """An inner planner that always returns the same command and status."""

    name = "fixed"
    global_path = None
    subgoals = None

    def __init__(self, command=(0.0, 0.0), status=PlanStatus.OK, target=None) -> None:
        self.command, self.status, self.target = command, status, target
        self.calls = 0

    def reset(self, problem: Problem) -> None:
        self.calls = 0

    def plan(self, obs: Observation) -> Decision:
        self.calls += 1
        return Decision(tuple(self.command), self.status, self.target or obs.goal_xy,
                        (0.8, 0.1, 0.1))


def _layer(inner, grid, start, goal, **cfg) -> RecoveringPlanner:
    layer = RecoveringPlanner(inner, RecoveryConfig(**cfg))
    layer.reset(Problem(start, goal, grid, ROBOT, WINDOW))
    return layer


def _obs(t, pose, grid, goal, vel=(0.0, 0.0)) -> Observation:
    return Observation(t, pose, vel, grid, 0, EMPTY, goal)


def _step(pose, vel, command, reverse, dt=WINDOW.dt_s, robot=ROBOT):
    """The simulator's clamp (floor -reverse_mps) and Euler update."""
    v_min = min(robot.v_min_mps, -reverse)
    v = min(max(command[0], vel[0] - robot.a_v_mps2 * dt, v_min), vel[0] + robot.a_v_mps2 * dt,
            robot.v_max_mps)
    w = min(max(command[1], vel[1] - robot.a_w_radps2 * dt, -robot.w_max_radps),
            vel[1] + robot.a_w_radps2 * dt, robot.w_max_radps)
    x, y, th = pose
    return (x + v * math.cos(th) * dt, y + v * math.sin(th) * dt, th + w * dt), (v, w)


# -- configuration --------------------------------------------------------------------------

@pytest.mark.parametrize("value, words", [
    ({"stuck_tme_s": 3.0}, ["unknown key 'stuck_tme_s'", "stuck_time_s"]),
    ({"behaviours": ["rotate", "dance"]}, ["unknown behaviour 'dance'", "backup"]),
    ({"behaviours": []}, ["at least one"]),
    ({"backup_speed_mps": -0.1}, ["backup_speed_mps"]),
    ({"stuck_time_s": -1.0}, ["stuck_time_s"]),
    ({"replan_inflations_m": [0.1, -0.2]}, ["replan_inflations_m", "-0.2"]),
    ("fast", ["mapping"]),
])
def test_bad_recovery_settings_are_refused_clearly(value, words):
    with pytest.raises(PlannerError) as err:
        recovery_config(value)
    for w in words:
        assert w in str(err.value)


def test_recovery_config_forms():
    assert recovery_config(False).enabled is False
    assert recovery_config(None) == RecoveryConfig()
    assert recovery_config(True).enabled
    c = recovery_config({"behaviours": ["wait", "rotate"], "wait_time_s": 1.5})
    assert c.behaviours == ("wait", "rotate") and c.wait_time_s == 1.5
    inner = Fixed()
    assert with_recovery(inner, recovery_config(False)) is inner
    assert isinstance(with_recovery(inner, c), RecoveringPlanner)


def test_make_planner_wraps_only_when_asked_and_delegates():
    bare = make_planner("dwa", RobotConfig(), WindowConfig(), {"recovery": {"enabled": False}})
    assert type(bare) is SampledLocalPlanner and bare.name == "dwa"
    wrapped = make_planner("dwa", RobotConfig(), WindowConfig(), {"recovery": {}})
    assert isinstance(wrapped, RecoveringPlanner) and type(wrapped.inner) is SampledLocalPlanner
    assert wrapped.name == "dwa"
    a = make_planner("astar-dwa", RobotConfig(), WindowConfig(),
                     {"recovery": {"stuck_time_s": 2.0}})
    assert a.inner.name == "astar-dwa"
    assert a.can_replan and a.global_path is a.inner.global_path  # the planner contract
    assert a.config.stuck_time_s == 2.0
    with pytest.raises(AttributeError):  # the inner planner's own parts stay inner's
        _ = a.targeting
    with pytest.raises(PlannerError, match="unknown key"):
        make_planner("dwa", RobotConfig(), WindowConfig(), {"recovery": {"bogus": 1}})


# -- detection ------------------------------------------------------------------------------

GOAL = (5.0, 3.0)


def _drive(layer, poses, grid, w_cmds=None, dt=0.1):
    modes = []
    for i, pose in enumerate(poses):
        if w_cmds is not None:
            layer.inner.command = (0.0, w_cmds[i])
        modes.append(layer.plan(_obs(i * dt, pose, grid, GOAL)).mode)
    return modes


def test_no_progress_for_stuck_time_triggers_the_first_behaviour():
    grid = _room()
    layer = _layer(Fixed(), grid, (1.0, 3.0, 0.0), GOAL, stuck_time_s=1.0,
                   behaviours=("wait", "rotate"), wait_time_s=100.0)
    modes = _drive(layer, [(1.0, 3.0, 0.0)] * 20, grid)
    first = modes.index("wait")
    assert all(m == "nominal" for m in modes[:first])
    assert first == pytest.approx(10, abs=1)  # after stuck_time_s of no progress
    assert all(m == "wait" for m in modes[first:])
    assert layer.recoveries == 1


def test_a_streak_of_no_admissible_triggers():
    grid = _room()
    layer = _layer(Fixed(status=PlanStatus.NO_ADMISSIBLE), grid, (1.0, 3.0, 0.0), GOAL,
                   stuck_time_s=100.0, no_admissible_cycles=5, behaviours=("wait",),
                   wait_time_s=100.0)
    # The robot advances toward the goal: only the NO_ADMISSIBLE streak can trigger.
    modes = _drive(layer, [(1.0 + 0.05 * i, 3.0, 0.0) for i in range(8)], grid)
    assert modes[:4] == ["nominal"] * 4
    assert modes[4:] == ["wait"] * 4


def test_the_streak_must_be_unbroken():
    grid = _room()
    inner = Fixed()
    layer = _layer(inner, grid, (1.0, 3.0, 0.0), GOAL, stuck_time_s=100.0,
                   no_admissible_cycles=5, behaviours=("wait",))
    for i in range(20):
        inner.status = PlanStatus.OK if i % 4 == 3 else PlanStatus.NO_ADMISSIBLE
        d = layer.plan(_obs(0.1 * i, (1.0 + 0.05 * i, 3.0, 0.0), grid, GOAL))
        assert d.mode == "nominal"


def _near(pose, gap_m, vel=(0.0, -0.5)) -> ObstacleState:
    """One moving disc of 0.2 m with its surface ``gap_m`` beyond the footprint, north."""
    return ObstacleState(np.array([[pose[0], pose[1] + ROBOT.radius_m + gap_m + 0.2]]),
                         np.array([vel]), np.array([0.2]), np.array([False]), np.arange(1))


@pytest.mark.parametrize("gap, triggers", [(1.0, False), (3.0, True)])
def test_a_near_moving_obstacle_suspends_the_no_admissible_trigger(gap, triggers):
    # Among moving obstacles "nothing admissible" means that every motion meets one; a turn in
    # place would only stop the robot in its way. Beyond yield_range_m the streak counts.
    grid = _room(8.0, 8.0)
    layer = _layer(Fixed(status=PlanStatus.NO_ADMISSIBLE), grid, (1.0, 3.0, 0.0), GOAL,
                   stuck_time_s=100.0, no_admissible_cycles=5, behaviours=("wait",),
                   wait_time_s=100.0, yield_range_m=2.0)
    modes = []
    for i in range(8):
        pose = (1.0 + 0.05 * i, 3.0, 0.0)
        obs = Observation(0.1 * i, pose, (0.5, 0.0), grid, 0, _near(pose, gap), GOAL)
        modes.append(layer.plan(obs).mode)
    assert (modes[4:] == ["wait"] * 4) if triggers else (modes == ["nominal"] * 8)


def test_a_rotation_hands_back_when_a_moving_obstacle_comes_near():
    grid = _room()
    pose = (3.0, 3.0, 0.0)
    layer = _layer(Fixed(status=PlanStatus.NO_ADMISSIBLE, target=(3.0, 5.0)), grid, pose,
                   (3.0, 5.0), no_admissible_cycles=1, behaviours=("rotate",),
                   yield_range_m=1.0)
    assert layer.plan(_obs(0.0, pose, grid, (3.0, 5.0))).mode == "rotate"
    obs = Observation(0.1, pose, (0.0, 0.0), grid, 0, _near(pose, 0.5), (3.0, 5.0))
    d = layer.plan(obs)
    assert d.mode == "nominal" and layer._active is None
    assert d.command == layer.inner.command  # the planner's own command


def test_oscillating_turns_trigger_and_steady_turns_do_not():
    grid = _room()
    w = 0.5 * ROBOT.w_max_radps
    cfg = dict(stuck_time_s=100.0, oscillation_time_s=1.0, oscillation_flips=6,
               behaviours=("wait",), wait_time_s=100.0)
    poses = [(1.0, 3.0, 0.0)] * 20
    osc = _drive(_layer(Fixed(), grid, poses[0], GOAL, **cfg), poses, grid,
                 [w if i % 2 else -w for i in range(20)])
    assert "wait" in osc and osc.index("wait") <= 11
    steady = _drive(_layer(Fixed(), grid, poses[0], GOAL, **cfg), poses, grid, [w] * 20)
    assert steady == ["nominal"] * 20
    # Tiny turns (below a tenth of w_max) do not count as flips.
    tiny = 0.05 * ROBOT.w_max_radps
    small = _drive(_layer(Fixed(), grid, poses[0], GOAL, **cfg), poses, grid,
                   [tiny if i % 2 else -tiny for i in range(20)])
    assert small == ["nominal"] * 20


def test_steady_progress_never_triggers():
    grid = _room(12.0, 6.0)
    goal = (11.0, 3.0)
    layer = _layer(Fixed(), grid, (1.0, 3.0, 0.0), goal, stuck_time_s=1.0,
                   no_admissible_cycles=3)
    for i in range(150):  # 15 s at 0.06 m per cycle
        d = layer.plan(_obs(0.1 * i, (1.0 + 0.06 * i, 3.0, 0.0), grid, goal))
        assert d.mode == "nominal"
    assert layer.recoveries == 0


# -- behaviours -----------------------------------------------------------------------------

def _free_ray(grid, xy, heading, length=1.0, radius=ROBOT.radius_m):
    for s in np.arange(0.05, length + 1e-9, 0.05):
        p = np.array([[xy[0] + s * math.cos(heading), xy[1] + s * math.sin(heading)]])
        if float(grid.distance.lookup(p)[0]) < radius:
            return False
    return True


@pytest.mark.parametrize("side", ["west", "east"])
def test_rotate_turns_in_place_toward_the_open_side(side):
    # Facing the north wall 0.9 m ahead with a wall close on one side; the target is north,
    # beyond the wall. The open direction nearest it is on the side without the wall.
    grid = _room()
    x = 0.8 if side == "west" else 6.0 - 0.8
    pose, vel = (x, 5.0, math.pi / 2), (0.0, 0.0)
    target = (x, 8.0)
    layer = _layer(Fixed(status=PlanStatus.NO_ADMISSIBLE, target=target), grid, pose, target,
                   no_admissible_cycles=1, behaviours=("rotate",))
    ws, heading = [], None
    for i in range(200):
        d = layer.plan(_obs(0.1 * i, pose, grid, target, vel))
        if d.mode != "rotate":
            break
        heading = layer._active.heading
        assert d.command[0] == 0.0 and d.reverse_mps == 0.0
        pose, vel = _step(pose, vel, d.command, d.reverse_mps)
        ws.append(vel[1])  # the turn rate the robot really had
    else:
        pytest.fail("rotate never ended")
    assert ws and heading is not None
    turning = [w for w in ws if abs(w) > 1e-12]
    # Away from the side wall: clockwise (toward east) when the wall is west, and vice versa
    # (the last commands may ask the other way to stop on the heading; the robot never turns
    # back).
    assert turning
    assert all(w < 0 for w in turning) if side == "west" else all(w > 0 for w in turning)
    assert (pose[0], pose[1]) == (x, 5.0)  # in place
    err = abs((pose[2] - heading + math.pi) % (2 * math.pi) - math.pi)
    assert err <= math.radians(layer.config.rotate_tolerance_deg) + 1e-9
    assert _free_ray(grid, pose[:2], pose[2])  # and it faces open space
    assert not _free_ray(grid, pose[:2], math.pi / 2)


def _backup_run(start, grid, **cfg):
    goal = (5.5, start[1])
    inner = Fixed(status=PlanStatus.NO_ADMISSIBLE)
    layer = RecoveringPlanner(inner, RecoveryConfig(no_admissible_cycles=2, **cfg))
    setup = SimSetup(World.static(grid), ROBOT, WINDOW, SensorConfig(), start, goal, 8.0)
    return layer, Simulator(setup).run(layer)


def test_backup_reverses_slowly_for_a_bounded_distance():
    grid = _room()
    start = (3.0, 3.0, 0.0)
    layer, ep = _backup_run(start, grid, behaviours=("backup", "wait"), wait_time_s=100.0,
                            backup_speed_mps=0.1, backup_distance_m=0.25)
    s = ep.series
    mode, v = s["mode"], s["v"]
    assert np.any(mode == MODE_CODES["backup"])
    assert v.min() < -0.05  # it really reversed although v_min_mps is 0
    assert v.min() >= -0.1 - 1e-9
    assert np.all(v[mode != MODE_CODES["backup"]] >= 0)
    gone = start[0] - s["x"]
    assert gone.max() <= 0.25 + 0.02
    assert gone.max() >= 0.2
    assert np.all(np.diff(s["y"]) == 0) and np.all(s["theta"] == 0)  # straight back
    # Then it stopped (the next behaviour, wait, stands still).
    after = np.flatnonzero(mode == MODE_CODES["wait"])
    assert len(after) and np.all(v[after[-10:]] == 0)
    assert ep.metrics["recoveries"] == 2 and ep.metrics["collisions"] == 0


def test_backup_reverses_through_the_decision():
    grid = _room()
    start = (3.0, 3.0, 0.0)
    layer = _layer(Fixed(status=PlanStatus.NO_ADMISSIBLE), grid, start, GOAL,
                   no_admissible_cycles=1, behaviours=("backup",), backup_speed_mps=0.12)
    d = layer.plan(_obs(0.0, start, grid, GOAL))
    assert d.mode == "backup" and d.command[0] < 0 and d.command[1] == 0
    assert -d.command[0] <= 0.12 + 1e-12
    assert d.reverse_mps == pytest.approx(0.12)


def test_backup_is_refused_with_a_wall_behind():
    grid = _room()
    # Footprint 2 cm from the west wall, facing east (away from it).
    x = None
    for cand in np.arange(0.3, 1.0, 0.0005):
        if float(grid.distance.lookup(np.array([[cand, 3.0]]))[0]) - ROBOT.radius_m >= 0.02:
            x = float(cand)
            break
    assert x is not None
    layer, ep = _backup_run((x, 3.0, 0.0), grid, behaviours=("backup",))
    assert layer.recoveries >= 1  # it was tried ...
    assert not np.any(ep.series["mode"] == MODE_CODES["backup"])  # ... and ended at once
    assert ep.series["v"].min() >= 0.0
    assert ep.metrics["min_clearance_m"] >= 0.0 and ep.metrics["collisions"] == 0


def test_replan_asks_the_planner_for_a_wider_route():
    grid = _room(8.0, 6.0)
    start, goal = (1.0, 3.0, 0.0), (7.0, 3.0)
    inner = astar_dwa_planner(robot=ROBOT, window=WINDOW)
    layer = _layer(inner, grid, start, goal, stuck_time_s=1.0, behaviours=("replan", "wait"),
                   replan_inflations_m=(0.3, 0.05), wait_time_s=100.0)
    replans0 = inner.targeting.follower.replans
    modes = []
    for i in range(20):
        d = layer.plan(_obs(0.1 * i, start, grid, goal))
        modes.append(d.mode)
    assert "replan" in modes
    assert inner.targeting.follower.replans == replans0 + 1
    assert inner.targeting.follower.inflation_m == pytest.approx(ROBOT.radius_m + 0.3)
    assert layer.global_path is inner.global_path  # the new route, through the layer


def test_replan_is_skipped_for_a_planner_without_a_route():
    grid = _room()
    layer = _layer(Fixed(), grid, (1.0, 3.0, 0.0), GOAL, stuck_time_s=1.0,
                   behaviours=("replan",))
    modes = _drive(layer, [(1.0, 3.0, 0.0)] * 15, grid)
    assert "replan" not in modes and layer.recoveries >= 1


def test_wait_brakes_and_stands_still_for_wait_time():
    grid = _room(12.0, 6.0)
    inner = Fixed(command=(0.5, 0.0), status=PlanStatus.NO_ADMISSIBLE)
    layer = RecoveringPlanner(inner, RecoveryConfig(no_admissible_cycles=5, behaviours=("wait",),
                                                    wait_time_s=1.5))
    setup = SimSetup(World.static(grid), ROBOT, WINDOW, SensorConfig(), (1.0, 3.0, 0.0),
                     (11.0, 3.0), 6.0)
    ep = Simulator(setup).run(layer)
    mode, v, t = ep.series["mode"], ep.series["v"], ep.series["t"]
    w_idx = np.flatnonzero(mode == MODE_CODES["wait"])
    first = w_idx[0]
    run = w_idx[: np.argmax(np.diff(np.r_[w_idx, -5]) != 1) + 1]  # the first wait, unbroken
    assert v[first - 1] > 0.05  # it was moving when the wait began
    assert np.all(np.diff(v[first - 1:run[-1] + 1]) <= 1e-12)  # braking, never speeding up
    assert np.all(v[run[-5:]] == 0)
    assert t[run[-1]] - t[first - 1] >= 1.5 - 1e-9
    assert np.all(v[mode != MODE_CODES["wait"]] >= 0)


# -- integration: a DWA local minimum -------------------------------------------------------

def _wall_between() -> SimSetup:
    occ = np.zeros((160, 200), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ[round(2.5 / RES):round(5.5 / RES), round(4.0 / RES):round(4.2 / RES)] = True
    grid = OccupancyGrid(occ, RES)
    return SimSetup(World.static(grid), ROBOT, WINDOW, SensorConfig(), (1.5, 4.0, 0.0),
                    (8.0, 4.0), 40.0)


def test_dwa_local_minimum_stops_for_good_without_recovery_and_recovers_with_it():
    setup = _wall_between()
    params = {"weights": (0.8, 0.1, 0.1)}
    bare = Simulator(setup).run(make_planner("dwa", ROBOT, WINDOW,
                                             {**params, "recovery": {"enabled": False}}))
    s = bare.series
    assert not bare.metrics["reached_goal"] and bare.metrics["collisions"] == 0
    last = slice(len(s["x"]) - 100, None)  # the last 10 s: standing in front of the wall
    assert np.all(s["v"][last] == 0) and float(np.ptp(s["x"][last])) == 0.0
    assert s["x"][-1] < 4.0 - ROBOT.radius_m
    assert bare.metrics["recoveries"] == 0 and bare.metrics["stuck_time_s"] == 0
    assert np.all(s["mode"] == 0)

    rec = Simulator(setup).run(make_planner("dwa", ROBOT, WINDOW, {**params, "recovery": {}}))
    m = rec.metrics
    assert m["recoveries"] >= 1 and m["stuck_time_s"] > 0
    codes = set(np.unique(rec.series["mode"][1:]).astype(int))
    assert codes - {0} and codes <= set(MODE_CODES.values())
    assert m["stuck_time_s"] == pytest.approx(0.1 * np.count_nonzero(rec.series["mode"][1:]))
    assert m["collisions"] == 0
    assert m["path_length_m"] > bare.metrics["path_length_m"]
    # (It does not reach the goal within 40 s either: classic DWA goes back to the same
    # minimum after each recovery; nothing is asserted about that.)


def test_the_in_order_detector_is_the_general_one() -> None:
    """Histories in time order take a faster path to the same verdicts, cycle by cycle."""
    rng = np.random.default_rng(11)
    robot, window = RobotConfig(), WindowConfig()
    verdicts: set[str | None] = set()
    for _trial in range(30):
        cfg = RecoveryConfig(stuck_time_s=float(rng.choice([2.0, 4.0, 6.0])),
                             oscillation_time_s=float(rng.choice([1.5, 4.0, 7.0])),
                             oscillation_flips=int(rng.integers(2, 7)),
                             progress_m=float(rng.choice([0.05, 0.3])))
        layer = RecoveringPlanner(make_planner("dwa", robot, window,
                                               {"recovery": {"enabled": False}}), cfg)
        layer._problem = Problem((0.0, 0.0, 0.0), (5.0, 5.0), OccupancyGrid(
            np.zeros((5, 5), dtype=bool), 1.0), robot, window)
        x = y = 0.0
        for k in range(150):
            t = 0.1 * k
            if rng.random() < 0.5:  # dither in place, turning back and forth
                x += rng.normal(0, 0.01)
                y += rng.normal(0, 0.01)
            else:
                x += rng.normal(0.05, 0.03)
                y += rng.normal(0.04, 0.03)
            w = float(rng.choice([-1, 1]) * rng.uniform(0, 0.4))
            obs = Observation(t, (x, y, 0.0), (0.0, 0.0), layer._problem.known_grid, 0,
                              ObstacleState.empty(), (5.0, 5.0))
            dec = Decision((0.1, w), PlanStatus.OK if rng.random() < 0.9 else
                           PlanStatus.NO_ADMISSIBLE, (5.0, 5.0), (1.0,))
            layer._record(obs, dec, math.hypot(5.0 - x, 5.0 - y))
            assert layer._monotone
            fast = layer._stuck(obs)
            layer._monotone = False
            assert layer._stuck(obs) == fast
            verdicts.add(fast)
            layer._monotone = True
            if fast and rng.random() < 0.5:
                layer._clear_history()
    assert verdicts == {None, "no progress", "oscillation"}


# -- the layer's contract: explicit members, no attribute forwarding -----------------------

def test_the_layer_offers_the_planner_contract_without_forwarding_attributes():
    assert all("__getattr__" not in vars(k) for k in type.mro(RecoveringPlanner))
    grid = _room()
    start, goal = (1.0, 1.0, 0.0), (5.0, 5.0)
    inner = astar_dwa_planner(robot=ROBOT, window=WINDOW)
    layer = _layer(inner, grid, start, goal)
    assert layer.name == inner.name
    assert layer.global_path is inner.global_path and layer.subgoals is inner.subgoals
    assert layer.subgoal_index == inner.subgoal_index == 0
    assert layer.can_replan and layer.critics == inner.critics
    assert layer.term_names == inner.term_names == ("heading", "clearance", "velocity")
    obs = _obs(0.0, start, grid, goal)
    assert layer.keeps_out_of_contact(obs, (0.0, 0.0)) is True
    with pytest.raises(AttributeError):
        _ = layer.targeting  # the inner planner's own parts are inner's
    assert layer.inner.targeting is inner.targeting


def test_a_planner_with_only_the_required_members_runs_inside_the_layer():
    # Fixed has name, reset, plan, global_path and subgoals: the optional members are
    # PlannerBase's defaults through the layer, and the behaviours that need them do without.
    grid = _room()
    start, goal = (1.0, 1.0, 0.0), (5.0, 5.0)
    layer = _layer(Fixed(), grid, start, goal)
    assert layer.subgoal_index is None and not layer.can_replan
    assert layer.critics == () and layer.term_names == ()
    obs = _obs(0.0, start, grid, goal)
    assert layer.keeps_out_of_contact(obs, (0.0, 0.0)) is None  # no judgement of its own
    assert layer.safe(obs, (0.0, 0.0))  # the layer's own check, obstacles held
    assert not layer.replan_route(obs, 0.1)
    setup = SimSetup(World.static(grid), ROBOT, WINDOW, SensorConfig(), start, goal, 20.0)
    ep = Simulator(setup).run(with_recovery(Fixed(), RecoveryConfig()))
    assert ep.metrics["recoveries"] >= 1  # stuck at the start: the behaviours ran
    modes = set(np.unique(ep.series["mode"]).astype(int))
    assert modes <= set(MODE_CODES.values()) and MODE_CODES["replan"] not in modes
