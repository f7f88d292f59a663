"""The episode loop: determinism, goal reaching, collisions, limits, clamping and records."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from fuzzydwa.config import RobotConfig, SensorConfig, WindowConfig
from fuzzydwa.errors import ScenarioError
from fuzzydwa.planning.core.base import Decision, Observation, PlanStatus, Problem
from fuzzydwa.planning.presets.dwa import dwa_planner
from fuzzydwa.scenario import load_scenario
from fuzzydwa.sim import METRIC_KEYS, SimSetup, Simulator
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.obstacles import BackAndForth, ConstantVelocity, DynamicObstacle
from fuzzydwa.world.world import World


class FixedCommand:
    """Asks for the same command every cycle and records what it was shown."""

    name = "fixed"
    global_path = None
    subgoals = None

    def __init__(self, command: tuple[float, float]) -> None:
        self.command = command
        self.seen: list[Observation] = []
        self.problem: Problem | None = None

    def reset(self, problem: Problem) -> None:
        self.problem = problem
        self.seen.clear()

    def plan(self, obs: Observation) -> Decision:
        self.seen.append(obs)
        return Decision(self.command, PlanStatus.OK, obs.goal_xy, (0.0, 0.0, 0.0))


def _room(width_m: float, height_m: float, res: float = 0.1) -> OccupancyGrid:
    w, h = int(round(width_m / res)), int(round(height_m / res))
    occ = np.zeros((h, w), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    return OccupancyGrid(occ, res)


def _setup(world, start, goal, time_limit_s, robot=None, window=None):
    return SimSetup(world, robot or RobotConfig(), window or WindowConfig(), SensorConfig(),
                    start, goal, time_limit_s)


def test_same_seed_same_episode():
    sc = load_scenario("corridor-crossing")
    setup = dataclasses.replace(sc.setup(seed=3), time_limit_s=6.0)
    runs = [Simulator(setup).run(dwa_planner(robot=setup.robot, window=setup.window))
            for _ in range(2)]
    a, b = runs
    assert a.series.keys() == b.series.keys()
    for k in a.series:
        if k != "compute_ms":
            np.testing.assert_array_equal(a.series[k], b.series[k], err_msg=k)
    for k in METRIC_KEYS:
        if k != "compute_ms_per_cycle_mean":
            assert a.metrics[k] == b.metrics[k], k
    np.testing.assert_array_equal(a.obstacle_positions, b.obstacle_positions)
    assert a.outcome == b.outcome
    # The run really moved the robot among moving obstacles (not a trivial equality).
    assert a.metrics["path_length_m"] > 1.0
    assert a.obstacle_positions.shape == (len(a.series["t"]), 2, 2)
    # Another seed starts elsewhere.
    other = Simulator(dataclasses.replace(sc.setup(seed=4), time_limit_s=1.0)).run(
        dwa_planner(robot=setup.robot, window=setup.window))
    assert (other.series["x"][0], other.series["y"][0]) != (a.series["x"][0], a.series["y"][0])


def test_compute_time_comes_from_the_clock():
    ticks = iter(np.arange(0.0, 100.0, 0.002))
    setup = _setup(World.static(_room(6, 4)), (1.0, 2.0, 0.0), (5.0, 2.0), 1.0)
    ep = Simulator(setup, clock=lambda: float(next(ticks))).run(FixedCommand((0.0, 0.0)))
    np.testing.assert_allclose(ep.series["compute_ms"], 2.0)
    assert ep.metrics["compute_ms_per_cycle_mean"] == pytest.approx(2.0)


def test_dwa_drives_a_straight_empty_corridor_to_the_goal():
    grid = _room(12.0, 3.0)
    start, goal = (1.0, 1.5, 0.0), (11.0, 1.5)
    setup = _setup(World.static(grid), start, goal, 30.0)
    ep = Simulator(setup).run(dwa_planner(robot=setup.robot, window=setup.window))
    m = ep.metrics
    assert ep.outcome == "reached"
    assert m["success"] and m["reached_goal"]
    assert m["collisions"] == 0 and m["no_admissible_cycles"] == 0
    assert m["min_clearance_m"] > 0.5  # the walls are 1.4 m from the centre line
    end = np.array([ep.series["x"][-1], ep.series["y"][-1]])
    assert np.hypot(*(end - goal)) <= setup.window.goal_tolerance_m
    straight = float(np.hypot(*(end - start[:2])))
    assert straight >= 10.0 - setup.window.goal_tolerance_m
    assert straight <= m["path_length_m"] <= 1.005 * straight
    assert np.max(np.abs(ep.series["y"] - 1.5)) < 0.05
    # Never faster than the limit; about 2.5 m of ramp at 0.2 m/s^2, then near 1 m/s.
    assert np.all(ep.series["v"] <= 1.0 + 1e-9)
    assert 10.0 <= m["time_s"] <= 16.0
    assert m["cycles"] == len(ep.series["t"]) - 1 == round(m["time_s"] / 0.1)


def test_moving_obstacle_through_stationary_robot_counts_one_collision():
    grid = _room(10.0, 10.0)
    crossing = DynamicObstacle("disc", 0.3, ConstantVelocity((1.0, 5.0), (1.0, 0.0)))
    setup = _setup(World.static(grid, (crossing,)), (5.0, 5.0, 0.0), (8.0, 8.0), 10.0)
    ep = Simulator(setup).run(FixedCommand((0.0, 0.0)))
    assert ep.metrics["collisions"] == 1
    assert ep.metrics["min_clearance_m"] == pytest.approx(-0.6, abs=0.05)
    assert ep.metrics["path_length_m"] == 0.0
    assert not ep.metrics["success"] and ep.outcome == "timeout"
    # The contact lasts while the centres are within 0.6 m: t in (3.4, 4.6) s.
    t = ep.series["t"]
    overlap = ep.series["clearance"] < 0
    assert overlap.any()
    assert t[overlap].min() == pytest.approx(3.5, abs=0.11)
    assert t[overlap].max() == pytest.approx(4.5, abs=0.11)


def test_each_separate_contact_is_one_event():
    grid = _room(10.0, 10.0)
    # Shuttles through the robot: x from 2 to 8 and back, 12 s per lap, two passes in 12 s.
    shuttle = DynamicObstacle("square", 0.25, BackAndForth((2.0, 5.0), (8.0, 5.0), 1.0))
    setup = _setup(World.static(grid, (shuttle,)), (5.0, 5.0, 0.0), (1.0, 1.0), 12.0)
    ep = Simulator(setup).run(FixedCommand((0.0, 0.0)))
    assert ep.metrics["collisions"] == 2
    assert ep.metrics["cycles"] == 120


def test_starting_in_contact_is_not_a_new_event():
    grid = _room(10.0, 10.0)
    parked = DynamicObstacle("disc", 0.3, ConstantVelocity((5.3, 5.0), (0.0, 0.0)))
    setup = _setup(World.static(grid, (parked,)), (5.0, 5.0, 0.0), (8.0, 8.0), 1.0)
    ep = Simulator(setup).run(FixedCommand((0.0, 0.0)))
    assert ep.series["clearance"].max() < 0
    assert ep.metrics["collisions"] == 0


@pytest.mark.parametrize(("limit", "cycles"), [(2.0, 20), (0.5, 5), (2.05, 21)])
def test_time_limit_stops_the_run(limit, cycles):
    setup = _setup(World.static(_room(6, 4)), (1.0, 2.0, 0.0), (5.0, 2.0), limit)
    ep = Simulator(setup).run(FixedCommand((0.0, 0.0)))
    assert ep.metrics["cycles"] == cycles
    assert ep.metrics["time_s"] == pytest.approx(cycles * 0.1)
    assert not ep.metrics["reached_goal"] and ep.outcome == "timeout"


def test_metric_keys_and_series_shapes():
    setup = _setup(World.static(_room(6, 4)), (1.0, 2.0, 0.0), (5.0, 2.0), 3.0)
    ep = Simulator(setup).run(dwa_planner(robot=setup.robot, window=setup.window))
    assert tuple(ep.metrics) == METRIC_KEYS
    lengths = {k: len(v) for k, v in ep.series.items()}
    assert len(set(lengths.values())) == 1, lengths
    assert lengths["t"] == ep.metrics["cycles"] + 1
    assert {"term_heading", "term_clearance", "term_velocity"} <= set(ep.series)
    assert ep.term_names == ("heading", "clearance", "velocity")
    d = ep.to_dict()
    text = json.dumps(d, allow_nan=False)
    back = json.loads(text)
    assert set(METRIC_KEYS) <= set(back)
    assert len({len(v) for v in back["series"].values()}) == 1


def test_already_at_goal_runs_no_cycle():
    setup = _setup(World.static(_room(6, 4)), (4.8, 2.0, 0.0), (5.0, 2.0), 3.0)
    ep = Simulator(setup).run(FixedCommand((1.0, 0.0)))
    assert ep.metrics["cycles"] == 0 and ep.metrics["success"]
    assert {len(v) for v in ep.series.values()} == {1}


def test_commands_are_clamped_to_one_step_of_acceleration():
    robot = RobotConfig()
    setup = _setup(World.static(_room(40, 40)), (2.0, 20.0, 0.0), (38.0, 20.0), 8.0,
                   robot=robot)
    ep = Simulator(setup).run(FixedCommand((10.0, 10.0)))
    v, w = ep.series["v"], ep.series["w"]
    dv, dw = robot.a_v_mps2 * 0.1, robot.a_w_radps2 * 0.1
    assert np.all(np.abs(np.diff(v)) <= dv + 1e-12)
    assert np.all(np.abs(np.diff(w)) <= dw + 1e-12)
    np.testing.assert_allclose(v[:6], dv * np.arange(6))
    np.testing.assert_allclose(w[:4], np.minimum(dw * np.arange(4), robot.w_max_radps))
    assert v.max() == pytest.approx(robot.v_max_mps)
    assert w.max() == pytest.approx(robot.w_max_radps)
    # The pose follows the same Euler update as the planner's rollouts.
    x, y, th = ep.series["x"], ep.series["y"], ep.series["theta"]
    np.testing.assert_allclose(x[1:], x[:-1] + v[1:] * np.cos(th[:-1]) * 0.1, atol=1e-12)
    np.testing.assert_allclose(y[1:], y[:-1] + v[1:] * np.sin(th[:-1]) * 0.1, atol=1e-12)
    np.testing.assert_allclose(th[1:], th[:-1] + w[1:] * 0.1, atol=1e-12)


@pytest.mark.parametrize("command", [(-5.0, -5.0), (float("nan"), 0.3)])
def test_commands_outside_limits_or_nan(command):
    setup = _setup(World.static(_room(6, 6)), (3.0, 3.0, 0.0), (5.5, 5.5), 1.0)
    ep = Simulator(setup).run(FixedCommand(command))
    assert np.all(ep.series["v"] == 0.0)  # v_min is 0 and NaN means stop
    if math.isnan(command[0]):
        assert np.all(ep.series["w"] == 0.0)
    else:
        np.testing.assert_allclose(ep.series["w"][-1], -math.radians(20.0))


def test_new_obstacles_are_sensed_and_shown_to_the_planner():
    known = _room(10.0, 6.0)
    true_occ = known.occupied.copy()
    true_occ[25:35, 40:43] = True  # x in [4.0, 4.3], y in [2.5, 3.5]: 3 m ahead
    world = World(known, known.with_occupied(true_occ))
    setup = _setup(world, (1.0, 3.0, 0.0), (9.0, 3.0), 0.5)
    planner = FixedCommand((0.0, 0.0))
    ep = Simulator(setup).run(planner)
    first = planner.seen[0]
    assert first.map_version == 1
    assert first.known_grid.occupied[25:35, 40].all()  # the face column is seen at once
    assert not first.known_grid.occupied[25:35, 42].any()  # the far column is hidden
    assert len(ep.seen_cells_xy) == 10
    np.testing.assert_allclose(ep.seen_cells_xy[:, 0], 4.05)
    assert all(o.map_version == 1 for o in planner.seen[1:])
    assert not world.known.occupied[25:35, 40].any()  # the world's own map is not mutated


@pytest.mark.parametrize(("start", "goal"), [((3.0, 3.0, 0.0), (8.0, 8.0)),
                                             ((1.0, 1.0, 0.0), (3.0, 3.0)),
                                             ((0.1, 5.0, 0.0), (8.0, 8.0))])
def test_start_or_goal_inside_an_obstacle_is_a_scenario_error(start, goal):
    occ = _room(10.0, 10.0).occupied.copy()
    occ[25:35, 25:35] = True  # a box around (3, 3)
    world = World.static(OccupancyGrid(occ, 0.1))
    with pytest.raises(ScenarioError, match="inside an obstacle"):
        _setup(world, start, goal, 10.0)


@pytest.mark.parametrize("limit", [0.0, -1.0, float("nan"), float("inf")])
def test_bad_time_limit_is_a_scenario_error(limit):
    with pytest.raises(ScenarioError):
        _setup(World.static(_room(6, 4)), (1.0, 2.0, 0.0), (5.0, 2.0), limit)


def test_footprint_overlap_near_the_start_is_an_error():
    # The centre is free, but the 0.3 m footprint overlaps the wall 0.2 m away.
    world = World.static(_room(6.0, 4.0))
    with pytest.raises(ScenarioError):
        _setup(world, (0.3, 2.0, 0.0), (5.0, 2.0), 5.0)
    _setup(world, (0.45, 2.0, 0.0), (5.0, 2.0), 5.0)  # 0.35 m from the wall surface: fine


class ChangingNames(FixedCommand):
    """Weights and inputs under names that change from cycle to cycle."""

    def plan(self, obs: Observation) -> Decision:
        k = len(self.seen)
        self.seen.append(obs)
        if k % 3 == 0:
            return Decision(self.command, PlanStatus.OK, obs.goal_xy, (0.1 * k, 2.0),
                            weight_names=("a", "b"), info={"x": float(k)})
        if k % 3 == 1:
            return Decision(self.command, PlanStatus.OK, obs.goal_xy, (np.float32(0.5),),
                            info={"y": k, "x": -1.0})
        return Decision(self.command, PlanStatus.OK, obs.goal_xy, ())


def test_weight_and_input_series_follow_their_names_across_cycles():
    """Each name has its value where a cycle gave it, NaN elsewhere; state 0 the first cycle's."""
    world = World.static(_room(6.0, 4.0))
    ep = Simulator(_setup(world, (1.0, 2.0, 0.0), (5.0, 2.0), 1.0)).run(
        ChangingNames((0.0, 0.0)))
    n = len(ep.series["t"]) - 1
    want: dict[str, list[float]] = {}
    for k in range(n):  # what a dict per cycle recorded
        row = ({"weight_a": 0.1 * k, "weight_b": 2.0, "input_x": float(k)} if k % 3 == 0 else
               {"weight_w0": 0.5, "input_y": float(k), "input_x": -1.0} if k % 3 == 1 else {})
        for name in row:
            want.setdefault(name, [math.nan] * n)
        for name, value in row.items():
            want[name][k] = value
    got = {k: v for k, v in ep.series.items() if k.startswith(("weight_", "input_"))}
    assert list(got) == list(want)
    for name, vals in want.items():
        np.testing.assert_array_equal(got[name], [vals[0], *vals])
    assert ep.weight_names == ("a", "b", "w0") and ep.input_names == ("x", "y")


# ------------------------------------------------------------------ the routes a planner held

def _corridor_fuzzy(limit_s: float = 16.0):
    """corridor-crossing's fuzzy-dwa: it replans when it sees the new box."""
    sc = load_scenario("corridor-crossing")
    return dataclasses.replace(sc.setup(seed=0), time_limit_s=limit_s), sc.planner("fuzzy-dwa")


def test_every_route_the_planner_held_is_recorded_once_from_its_cycle():
    setup, planner = _corridor_fuzzy()
    sim = Simulator(setup).start()
    planner.reset(sim.problem)
    held: list[tuple[np.ndarray, np.ndarray, int]] = []  # what the planner held, per cycle
    while not sim.done:
        decision = planner.plan(sim.observe())
        held.append((np.array(planner.global_path), np.array(planner.subgoals),
                     planner.subgoal_index))
        sim.hold(planner)
        sim.advance(decision)
    ep = sim.episode(planner.name, planner.global_path, planner.subgoals)
    log = ep.routes
    assert log is not None and len(log) >= 3  # the first route and at least two replans
    assert log.cycles[0] == 0 and np.all(np.diff(log.cycles) > 0)
    np.testing.assert_allclose(log.times, log.cycles * setup.window.dt_s)
    assert len(log.current) == len(held) == len(ep.series["t"]) - 1
    for c, (path, sub, index) in enumerate(held):
        r = log.at_cycle(c)
        np.testing.assert_array_equal(log.path(r), path, err_msg=f"cycle {c}")
        np.testing.assert_array_equal(log.subgoals(r), sub, err_msg=f"cycle {c}")
        assert log.current[c] == index
        assert log.current_subgoal(c) == tuple(sub[index])
    # stored only when it changed: each route differs from the one before
    for r in range(1, len(log)):
        assert not np.array_equal(log.path(r), log.path(r - 1))
    # the last one is the episode's global path; an instant's route is its cycle's
    np.testing.assert_array_equal(log.path(len(log) - 1), ep.global_path)
    i = int(log.cycles[1])
    np.testing.assert_array_equal(ep.route_at(i)[0], log.path(1))
    np.testing.assert_array_equal(ep.route_at(i - 1)[0], log.path(0))
    np.testing.assert_array_equal(ep.route_at(len(ep.series["t"]) - 1)[0], ep.global_path)


def test_recording_the_routes_changes_nothing_in_the_run():
    setup, planner = _corridor_fuzzy(8.0)
    recorded = Simulator(setup).run(planner)
    sim = Simulator(setup).start()  # the same run without hold()
    planner.reset(sim.problem)
    while not sim.done:
        sim.advance(planner.plan(sim.observe()))
    plain = sim.episode(planner.name)
    assert plain.routes is None and recorded.routes is not None
    assert sorted(plain.series) == sorted(recorded.series)
    for k in plain.series:
        if k != "compute_ms":
            np.testing.assert_array_equal(plain.series[k], recorded.series[k], err_msg=k)


def test_routes_and_critic_terms_in_the_records():
    setup, planner = _corridor_fuzzy(8.0)
    ep = Simulator(setup).run(planner)
    d = json.loads(json.dumps(ep.to_dict(), allow_nan=False))
    routes = d["routes"]
    assert len(routes["paths"]) == len(routes["t"]) == len(ep.routes)
    assert routes["cycle"][0] == 0 and len(routes["current_subgoal"]) == ep.metrics["cycles"]
    np.testing.assert_allclose(routes["paths"][-1], ep.global_path, atol=1e-6)
    # fuzzy-dwa's critics and dwa's fill the same three terms under their own names
    assert d["critic_terms"] == {"heading": "heading", "dist": "dist", "velocity": "velocity"}
    dwa = Simulator(setup).run(dwa_planner(robot=setup.robot, window=setup.window))
    assert dwa.routes is None  # aims at the goal: no route
    assert dwa.critic_terms == {"heading": "heading", "clearance": "dist",
                                "velocity": "velocity"}


def test_a_setup_searches_no_route_until_asked():
    # A wall closes the goal off: building the setup checks values only; the reachability
    # search (A*) is its own explicit step (a scenario file's setup takes it).
    occ = _room(10.0, 6.0).occupied.copy()
    occ[:, 45:55] = True
    world = World.static(OccupancyGrid(occ, 0.1))
    setup = _setup(world, (1.0, 3.0, 0.0), (9.0, 3.0), 10.0)
    with pytest.raises(ScenarioError, match="unreachable"):
        setup.check_reachable()
    _setup(World.static(_room(10.0, 6.0)), (1.0, 3.0, 0.0), (9.0, 3.0), 10.0).check_reachable()


def test_a_planner_with_only_the_required_members_is_simulated():
    planner = FixedCommand((0.2, 0.0))  # name, reset, plan, global_path, subgoals: no more
    setup = _setup(World.static(_room(6.0, 4.0)), (1.0, 2.0, 0.0), (5.0, 2.0), 2.0)
    ep = Simulator(setup).run(planner)
    assert ep.planner == "fixed" and ep.global_path is None and ep.term_names == ()
    assert len(planner.seen) == 20 and np.all(ep.series["mode"] == 0)


PEOPLE = """name: people-replay
map: {size_m: [12, 6], resolution_m: 0.1, border: true}
start: {x: 1.0, y: 3.0, theta_deg: 0}
goal: {x: 11.0, y: 3.0}
obstacles:
  dynamic:
    - {shape: disc, size_m: 0.3, motion: {type: orca, start: [10, 2.7], goal: [2, 2.7]}}
    - {shape: disc, size_m: 0.3, motion: {type: sfm, start: [10, 4.0], goal: [2, 4.0]}}
    - {shape: disc, size_m: 0.2,
       motion: {type: back_and_forth, a: [6, 1], b: [6, 5], speed_mps: 0.5}}
time_limit_s: 6
"""


def test_a_rebuilt_setup_replays_the_runs_people(tmp_path) -> None:
    # people who react walk where the robot went; a setup rebuilt from the seed (figures,
    # MCAP) has them at their starts until replay_crowd walks them again
    from fuzzydwa.scenario.build import load_scenario
    from fuzzydwa.sim.simulator import replay_crowd
    from fuzzydwa.study.run import simulate

    f = tmp_path / "people.yaml"
    f.write_text(PEOPLE)
    sc = load_scenario(f)
    ep, _ = simulate(sc, "fuzzy-dwa", 0)
    ts = ep.series["t"]
    rebuilt = sc.setup(0)
    before = np.array([rebuilt.world.obstacles_at(t).position for t in ts])
    assert np.abs(before[-1, :2] - ep.obstacle_positions[-1, :2]).max() > 1.0  # at the starts
    replay_crowd(rebuilt, ep)
    after = np.array([rebuilt.world.obstacles_at(t).position for t in ts])
    np.testing.assert_array_equal(after, ep.obstacle_positions)
