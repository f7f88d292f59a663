"""fuzzydwa's planners as IR-SIM behaviours drive a robot in IR-SIM's own worlds."""

from __future__ import annotations

import math
import os
from pathlib import Path

import numpy as np
import pytest

from fuzzydwa.errors import FuzzyDWAError

os.environ.setdefault("MPLBACKEND", "Agg")
import irsim  # noqa: E402  (the [irsim] extra; dev installs it)

WORLDS = Path(__file__).resolve().parents[1] / "examples" / "irsim"


def test_fuzzy_dwa_behaviour_from_the_world_file_reaches_the_goal() -> None:
    # the world names behavior: fuzzy_dwa; load_behavior brings the registration in
    env = irsim.make(str(WORLDS / "static.yaml"), display=False, headless=True, seed=0,
                     log_level="ERROR")
    env.load_behavior("fuzzydwa.irsim")
    robot = env.robot
    assert robot.obj_behavior.behavior_dict["name"] == "fuzzy_dwa"
    for _ in range(600):
        env.step()
        if robot.arrive or robot.collision:
            break
    assert robot.arrive and not robot.collision
    env.end(0)


@pytest.mark.parametrize("behaviour", ["fuzzy_dwa", "dwa"])
def test_planners_reach_the_goal_among_rvo_obstacles(behaviour: str) -> None:
    from fuzzydwa.irsim import run_world

    outcome, steps = run_world(str(WORLDS / "rvo.yaml"), behaviour, 1, 600)
    assert outcome == "arrived", (outcome, steps)


def test_dash_collides_in_the_static_world() -> None:
    # IR-SIM's straight-to-goal behaviour hits the wall: the world is not trivially open
    from fuzzydwa.irsim import run_world

    assert run_world(str(WORLDS / "static.yaml"), "dash", 0, 600)[0] == "collision"


def test_unknown_behaviour_is_one_line() -> None:
    from fuzzydwa.irsim import run_world

    with pytest.raises(FuzzyDWAError, match="unknown behaviour 'fuzzy-dwa'; did you mean "
                                            "'fuzzy_dwa'"):
        run_world(str(WORLDS / "static.yaml"), "fuzzy-dwa", 0, 10)


@pytest.mark.parametrize(("v_min", "expected"), [
    (0.0, {"behaviours": ["rotate", "replan", "wait"]}),  # cannot reverse: no back-up
    (0.2, {"behaviours": ["rotate", "replan", "wait"]}),
    (-0.1, {"backup_speed_mps": 0.1}),  # no faster than the base reverses
    (-1.0, {"backup_speed_mps": 0.15}),  # the layer's own limit
])
def test_back_up_within_irsims_reverse_limit(v_min: float, expected: dict) -> None:
    from fuzzydwa.irsim import reverse_limited

    assert reverse_limited({}, v_min) == expected


def test_back_up_kept_out_of_a_users_own_behaviours() -> None:
    from fuzzydwa.irsim import reverse_limited

    got = reverse_limited({"behaviours": ["backup", "wait"], "wait_time_s": 3.0}, 0.0)
    assert got == {"behaviours": ["wait"], "wait_time_s": 3.0}


def test_the_behaviour_plans_without_a_back_up_on_irsims_robot() -> None:
    # examples' robot: vel_min [0, -1]; IR-SIM would hold a reverse command at 0
    env = irsim.make(str(WORLDS / "static.yaml"), display=False, headless=True, seed=0,
                     log_level="ERROR")
    env.load_behavior("fuzzydwa.irsim")
    env.step()
    beh = env.robot.obj_behavior._invoke_func  # the PlannerBehaviour IR-SIM built
    env.end(0)
    from fuzzydwa.planning.wrappers.recovery import RecoveringPlanner

    layer = beh.core.planner
    while not isinstance(layer, RecoveringPlanner):
        layer = layer.inner
    assert layer.config.behaviours == ("rotate", "replan", "wait")


def test_world_scenario_of_the_static_world_is_the_example_scenario() -> None:
    import yaml

    from fuzzydwa.irsim import world_scenario

    got = world_scenario(str(WORLDS / "static.yaml"), seed=0)
    want = yaml.safe_load((WORLDS / "static-fuzzydwa.yaml").read_text())

    def shapes(d: dict) -> list:
        return sorted(tuple(s.get("rect", s.get("disc"))) for s in d["obstacles"]["new"])

    assert shapes(got) == shapes(want)  # the rotated bar and the triangle as cells
    assert len(shapes(got)) == 47 and got["obstacles"]["dynamic"] == []
    for key in ("robot", "window", "goal", "time_limit_s", "realism", "sensor"):
        assert got[key] == want[key], key
    assert got["recovery"] == {"behaviours": list(want["recovery"]["behaviours"])}
    assert got["start"]["theta_deg"] == pytest.approx(want["start"]["theta_deg"], abs=0.01)


def test_world_scenario_places_orca_people_where_irsim_places_its_rvo_obstacles() -> None:
    from fuzzydwa.irsim import world_scenario

    layouts = {}
    for seed in (0, 1):
        env = irsim.make(str(WORLDS / "rvo.yaml"), display=False, headless=True, seed=seed,
                         log_level="ERROR")
        placed = [tuple(float(v) for v in o.state.reshape(-1)[:2]) for o in env.obstacle_list
                  if not o.static]
        env.end(0)
        got = world_scenario(str(WORLDS / "rvo.yaml"), seed=seed)
        people = got["obstacles"]["dynamic"]
        assert [p["motion"]["type"] for p in people] == ["orca"] * 6
        assert [tuple(p["motion"]["start"]) for p in people] == placed
        assert {(p["shape"], p["size_m"], p["motion"]["v_pref_mps"]) for p in people} == {
            ("disc", 0.3, 0.4)}
        assert got["obstacles"]["new"] == [{"rect": [2.5, 6.5, 3.5, 7.5]},
                                           {"rect": [7.5, 2.5, 8.5, 3.5]}]
        layouts[seed] = placed
    assert layouts[0] != layouts[1]  # the seed lays the world out, as in IR-SIM
    import yaml

    example = yaml.safe_load((WORLDS / "rvo-fuzzydwa.yaml").read_text())  # seed 0's, in mm
    starts = [p["motion"]["start"] for p in example["obstacles"]["dynamic"]]
    np.testing.assert_allclose(starts, layouts[0], atol=6e-4)


def test_run_ours_reaches_the_goal_among_orca_people() -> None:
    from fuzzydwa.irsim import run_ours

    outcome, steps = run_ours(str(WORLDS / "rvo.yaml"), "fuzzy_dwa", 1, 600)
    assert outcome == "arrived" and 100 < steps < 600, (outcome, steps)


def test_run_ours_refuses_irsims_own_behaviours() -> None:
    from fuzzydwa.irsim import run_ours

    with pytest.raises(FuzzyDWAError, match="behaviour 'rvo' is IR-SIM's own"):
        run_ours(str(WORLDS / "rvo.yaml"), "rvo", 0, 10)


# --- an omnidirectional robot: IR-SIM's omni_angular as fuzzydwa's omni ----------------------

OMNI_WORLD = """\
world: {height: 10, width: 10, step_time: 0.1, sample_time: 0.1, offset: [0, 0],
        collision_mode: 'stop', control_mode: 'auto'}
robot:
  - kinematics: {name: '%s'}
    shape: {name: 'circle', radius: 0.3}
    state: [5, 2, 0.6]
    goal: [3.2, 5.3, 0]
    vel_min: [0, -0.8, -1.0]
    vel_max: [0.8, 0.8, 1.0]
    acce: [1.0, 1.5, 2.0]
    goal_threshold: 0.3
    behavior: {name: 'fuzzy_dwa'}
    sensors:
      - {type: 'lidar2d', range_min: 0.05, range_max: 6, angle_range: 6.2832, number: 360}
"""
"""An open room, the robot heading 0.6 rad, its goal 3.8 m away, nearly straight to its left."""


def test_an_omni_robot_in_irsim_moves_as_fuzzydwas_simulator_for_the_same_commands(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import fuzzydwa.irsim as fi
    from fuzzydwa.planning.core.base import Decision, PlanStatus
    from fuzzydwa.scenario.build import Scenario
    from fuzzydwa.scenario.schema import parse_scenario
    from fuzzydwa.sim.simulator import Simulator

    world = tmp_path / "omni.yaml"
    world.write_text(OMNI_WORLD % "omni_angular")
    commands: list[tuple[float, ...]] = []
    action = fi.irsim_action

    def recorded(kinematics: str | None, command: tuple[float, ...]) -> np.ndarray:
        commands.append(tuple(command))
        return action(kinematics, command)

    monkeypatch.setattr(fi, "irsim_action", recorded)
    env = irsim.make(str(world), display=False, headless=True, seed=0, log_level="ERROR")
    env.load_behavior("fuzzydwa.irsim")
    states = []
    for _ in range(25):
        env.step()
        states.append(env.robot.state.reshape(-1)[:3].astype(float).copy())
    assert not env.robot.collision and not env.robot.arrive
    env.end(0)
    assert len(commands) == 25 and all(len(c) == 3 for c in commands)  # (v, w, vy)
    # the same world in fuzzydwa's simulator, driven by the commands the planner gave IR-SIM
    spec = fi.world_scenario(str(world), seed=0)
    assert spec["robot"]["model"] == "omni" and spec["robot"]["vy_max_mps"] == 0.8
    sc = Scenario(parse_scenario(spec, str(world)), str(world))
    run = Simulator(sc.setup(0)).start()
    ours = []
    for c in commands:
        run.advance(Decision(c, PlanStatus.OK, (3.2, 5.3), ()))
        ours.append(run.pose)
    # both take the explicit Euler step with the heading before it (IR-SIM's
    # omni_angular_kinematics, fuzzydwa's omni_step), from the same start and commands within
    # both sets of limits: only rounding differs (and IR-SIM wraps theta to [-pi, pi], which
    # it never reaches here). A world-frame action, or vy and w swapped, is off by about
    # |v| dt = 8 cm from the first steps on.
    np.testing.assert_allclose(np.asarray(states), np.asarray(ours), rtol=0, atol=1e-9)
    # sideways: the robot's own lateral speed, and the path's share off its heading
    vy = np.asarray([c[2] for c in commands])
    assert vy.max() > 0.3
    start = np.array([5.0, 2.0])
    left = np.array([-math.sin(0.6), math.cos(0.6)])  # the start's body y, to the left
    ahead = np.array([math.cos(0.6), math.sin(0.6)])
    # the goal is 84 degrees to the start's left (3.7 m left, 0.4 m ahead): in its first
    # second the robot moves more to its left than ahead (a diff-drive robot moves ahead
    # only), at up to 0.8 m/s sideways
    moved = states[9][:2] - start
    assert moved @ left > 0.3 and moved @ left > moved @ ahead


def test_irsims_plain_omni_is_refused_in_one_line(tmp_path: Path) -> None:
    from fuzzydwa.irsim import run_world, world_scenario

    world = tmp_path / "omni.yaml"
    world.write_text(OMNI_WORLD % "omni")
    text = ("fuzzydwa's planners drive IR-SIM kinematics diff, omni_angular, not 'omni' "
            "(IR-SIM's 'omni' has no yaw rate; an omnidirectional robot is kinematics: "
            "{name: omni_angular})")
    for call in (lambda: run_world(str(world), "fuzzy_dwa", 0, 5),
                 lambda: world_scenario(str(world), 0)):
        with pytest.raises(FuzzyDWAError) as err:
            call()
        assert str(err.value).endswith(text) and "\n" not in str(err.value)
