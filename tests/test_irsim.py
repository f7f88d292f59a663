"""fuzzydwa's planners as IR-SIM behaviours drive a robot in IR-SIM's own worlds."""

from __future__ import annotations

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
