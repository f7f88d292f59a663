"""Scenario files: bundled scenarios build; every bad input names the file and the line."""

from __future__ import annotations

import math
import textwrap
from pathlib import Path

import numpy as np
import pytest

from fuzzydwa.config import ROBOT_PRESETS, RobotConfig
from fuzzydwa.errors import ConfigError, PlannerError, ScenarioError
from fuzzydwa.planning.core.base import innermost
from fuzzydwa.planning.presets.local import SampledLocalPlanner
from fuzzydwa.planning.wrappers.compensation import CompensatingPlanner
from fuzzydwa.planning.wrappers.recovery import RecoveringPlanner
from fuzzydwa.scenario import (
    bundled_scenarios,
    load_scenario,
    load_scenario_file,
    parse_scenario,
)
from fuzzydwa.sim import SimSetup

GOOD = """\
name: tiny
description: a small room
map: {size_m: [10, 8], resolution_m: 0.1, border: true}
robot:
  radius_m: 0.25
  v_max_mps: 0.8
window: {horizon_s: 2.0}
start: {x: 1, y: 1, theta_deg: 90}
goal: {x: 8, y: 6}
obstacles:
  static:
    - rect: [4, 0, 5, 5]
  new:
    - disc: [7, 3, 0.4]
  dynamic:
    - shape: disc
      size_m: 0.3
      motion: {type: back_and_forth, a: [6, 1], b: [6, 7], speed_mps: 0.5}
time_limit_s: 30
"""


def _write(tmp_path: Path, text: str, name: str = "scenario.yaml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


def _line_of(text: str, needle: str) -> int:
    """1-based number of the first line of ``text`` that contains ``needle``."""
    for i, line in enumerate(textwrap.dedent(text).splitlines(), start=1):
        if needle in line:
            return i
    raise AssertionError(f"{needle!r} not in the test's YAML")


def _error(path: Path, *, build: bool = True) -> ScenarioError:
    with pytest.raises(ScenarioError) as info:
        sc = load_scenario(path)
        if build:
            sc.setup()
            sc.planner("dwa")
    return info.value


# ---------------------------------------------------------------------------------------------
# Good scenarios
# ---------------------------------------------------------------------------------------------

def test_every_bundled_scenario_loads_and_builds():
    names = [n for n, _ in bundled_scenarios()]
    assert {"open-field", "corridor-crossing"} <= set(names)
    for name, desc in bundled_scenarios():
        assert desc, name
        sc = load_scenario(name)
        assert sc.name == name
        setup = sc.setup()
        assert isinstance(setup, SimSetup)
        assert setup.world.true.shape == setup.world.known.shape
        assert float(setup.world.true.distance.lookup(np.array(setup.start_pose[:2]))) >= \
            setup.robot.radius_m
        # Every planner runs inside the compensation and recovery layers unless the file says
        # otherwise.
        outer = sc.planner("dwa")
        assert isinstance(outer, CompensatingPlanner), name
        planner = outer.inner
        assert isinstance(planner, RecoveringPlanner), name
        assert isinstance(planner.inner, SampledLocalPlanner)
        # The scenario's own planner (and its planner_params) builds too.
        assert sc.planner().name == sc.spec.planner


def test_good_file_builds_what_it_says(tmp_path):
    p = _write(tmp_path, GOOD)
    sc = load_scenario(p)
    setup = sc.setup()
    assert setup.robot.radius_m == 0.25 and setup.robot.v_max_mps == 0.8
    assert setup.window.horizon_s == 2.0 and setup.window.steps == 20
    assert setup.start_pose == pytest.approx((1.0, 1.0, math.pi / 2))
    assert setup.goal_xy == (8.0, 6.0)
    assert setup.time_limit_s == 30
    w = setup.world
    assert w.known.shape == (80, 100)
    # The known box is in both maps; the new disc only in the true map.
    assert w.known.is_occupied_at((4.5, 2.5)) and w.true.is_occupied_at((4.5, 2.5))
    assert not w.known.is_occupied_at((7.0, 3.0)) and w.true.is_occupied_at((7.0, 3.0))
    assert len(w.dynamic) == 1 and w.dynamic[0].size_m == 0.3
    np.testing.assert_allclose(w.obstacles_at(0.0).position, [[6.0, 1.0]])
    dwa = innermost(sc.planner("dwa", {"weights": (0.1, 0.2, 0.7)}))  # inside its layers
    assert dwa.weighting.values == (0.1, 0.2, 0.7)


def test_seed_changes_start_jitter_and_obstacle_phase_deterministically():
    sc = load_scenario("corridor-crossing")
    nominal = np.array([sc.spec.start.x, sc.spec.start.y])
    jitter = sc.spec.randomize.start_jitter_m
    starts, phases = {}, {}
    for seed in (0, 1, 2, 3):
        a, b = sc.setup(seed), sc.setup(seed)
        assert a.start_pose == b.start_pose
        pa = a.world.obstacles_at(0.0).position
        np.testing.assert_array_equal(pa, b.world.obstacles_at(0.0).position)
        assert a.seed == seed
        assert np.hypot(*(np.array(a.start_pose[:2]) - nominal)) <= jitter + 1e-12
        assert abs(math.degrees(a.start_pose[2]) - sc.spec.start.theta_deg) <= \
            sc.spec.randomize.heading_jitter_deg + 1e-9
        for d in a.world.dynamic:
            assert 0.0 <= d.motion.phase_s <= sc.spec.randomize.phase_jitter_s
        starts[seed] = a.start_pose
        phases[seed] = tuple(d.motion.phase_s for d in a.world.dynamic)
    assert len(set(starts.values())) == 4
    assert len(set(phases.values())) == 4
    # With no seed the file's own seed is used.
    assert sc.setup().start_pose == starts[sc.spec.seed]


def test_without_randomize_every_seed_is_the_same(tmp_path):
    sc = load_scenario(_write(tmp_path, GOOD))
    a, b = sc.setup(1), sc.setup(2)
    assert a.start_pose == b.start_pose
    np.testing.assert_array_equal(a.world.obstacles_at(0.0).position,
                                  b.world.obstacles_at(0.0).position)


def test_map_from_file_is_relative_to_the_scenario(tmp_path):
    (tmp_path / "maps").mkdir()
    (tmp_path / "maps" / "room.map").write_text(
        "type octile\nheight 4\nwidth 6\nmap\n@@@@@@\n@....@\n@....@\n@@@@@@\n")
    p = _write(tmp_path, """\
        name: from-file
        map: {file: maps/room.map}
        robot: {radius_m: 0.3}
        start: {x: 1.5, y: 1.5}
        goal: {x: 4.5, y: 2.5}
        """)
    setup = load_scenario(p).setup()
    assert setup.world.true.shape == (4, 6)
    assert setup.world.true.resolution_m == 1.0


# ---------------------------------------------------------------------------------------------
# Bad inputs: each error names the file and the line of the offending key
# ---------------------------------------------------------------------------------------------

def _assert_names_file_and_line(err: Exception, path: Path, line: int) -> None:
    text = str(err)
    assert str(path) in text, text
    assert f"{path}:{line}" in text, f"expected '{path}:{line}' in: {text}"


def test_malformed_yaml(tmp_path):
    text = """\
        name: t
        map: {size_m: [10, 10]}
        start: {x: 1, y: 1}
          goal: {x: 8, y: 8}
        """
    p = _write(tmp_path, text)
    err = _error(p, build=False)
    _assert_names_file_and_line(err, p, 4)
    assert "YAML" in str(err)


def test_a_repeated_key_is_an_error_at_its_second_line(tmp_path):
    # PyYAML keeps the last of two equal keys without a word: the run would use a goal its
    # author did not read. The loader refuses the file and names the repeated key's line.
    text = """\
        name: t
        map: {size_m: [10, 10]}
        start: {x: 1, y: 1}
        goal: {x: 8, y: 8}
        robot:
          v_max_mps: 1.0
          v_max_mps: 2.0
        """
    p = _write(tmp_path, text)
    err = _error(p, build=False)
    _assert_names_file_and_line(err, p, 7)
    assert "duplicate key 'v_max_mps'" in str(err)
    # the same keys in different mappings are no repetition
    p.write_text(textwrap.dedent(text).replace("  v_max_mps: 2.0\n", "  v_min_mps: 0.0\n"))
    assert load_scenario(p).spec.robot == {"v_max_mps": 1.0, "v_min_mps": 0.0}


def test_unknown_top_level_key_suggests(tmp_path):
    text = """\
        name: t
        map: {size_m: [10, 10]}
        start: {x: 1, y: 1}
        goal: {x: 8, y: 8}
        obstacels:
          static: []
        """
    p = _write(tmp_path, text)
    err = _error(p, build=False)
    _assert_names_file_and_line(err, p, _line_of(text, "obstacels"))
    assert "obstacels" in str(err) and "did you mean 'obstacles'" in str(err)


def test_unknown_nested_key_suggests(tmp_path):
    text = """\
        name: t
        map: {size_m: [10, 10]}
        start: {x: 1, y: 1}
        goal: {x: 8, y: 8}
        obstacles:
          dynamic:
            - shape: disc
              motion:
                type: back_and_forth
                a: [5, 1]
                b: [5, 9]
                sped_mps: 1.0
        """
    p = _write(tmp_path, text)
    err = _error(p, build=False)
    assert "sped_mps" in str(err) and "speed_mps" in str(err)
    _assert_names_file_and_line(err, p, _line_of(text, "sped_mps"))


def test_unknown_robot_key_suggests(tmp_path):
    text = """\
        name: t
        map: {size_m: [10, 10]}
        robot:
          radus_m: 0.3
        start: {x: 1, y: 1}
        goal: {x: 8, y: 8}
        """
    p = _write(tmp_path, text)
    err = _error(p)
    assert "radus_m" in str(err) and "did you mean 'radius_m'" in str(err)
    _assert_names_file_and_line(err, p, _line_of(text, "radus_m"))


@pytest.mark.parametrize(("key_line", "needle"), [
    ("  v_max_mps: .nan", "v_max_mps"),
    ("  v_max_mps: -1", "v_max_mps"),
    ("  a_v_mps2: .inf", "a_v_mps2"),
])
def test_nan_or_negative_robot_limit(tmp_path, key_line, needle):
    text = f"""\
name: t
map: {{size_m: [10, 10]}}
robot:
{key_line}
start: {{x: 1, y: 1}}
goal: {{x: 8, y: 8}}
"""
    p = _write(tmp_path, text)
    err = _error(p)
    assert needle in str(err)
    _assert_names_file_and_line(err, p, 4)


def test_negative_time_limit(tmp_path):
    text = """\
        name: t
        map: {size_m: [10, 10]}
        start: {x: 1, y: 1}
        goal: {x: 8, y: 8}
        time_limit_s: -1
        """
    p = _write(tmp_path, text)
    err = _error(p, build=False)
    assert "time_limit_s" in str(err)
    _assert_names_file_and_line(err, p, 5)


def test_nan_window_value(tmp_path):
    text = """\
        name: t
        map: {size_m: [10, 10]}
        window:
          horizon_s: .nan
        start: {x: 1, y: 1}
        goal: {x: 8, y: 8}
        """
    p = _write(tmp_path, text)
    err = _error(p)
    assert "horizon_s" in str(err)
    _assert_names_file_and_line(err, p, 4)


def test_start_inside_an_obstacle(tmp_path):
    text = """\
        name: t
        map: {size_m: [10, 10]}
        start: {x: 5, y: 5}
        goal: {x: 8, y: 8}
        obstacles:
          static:
            - rect: [4, 4, 6, 6]
        """
    p = _write(tmp_path, text)
    err = _error(p)
    assert "start" in str(err) and "inside an obstacle" in str(err)
    _assert_names_file_and_line(err, p, _line_of(text, "start:"))


def test_goal_outside_the_map(tmp_path):
    text = """\
        name: t
        map: {size_m: [10, 10]}
        start: {x: 1, y: 1}
        goal: {x: 18, y: 8}
        """
    p = _write(tmp_path, text)
    err = _error(p)
    assert "goal" in str(err) and "outside the map" in str(err)
    _assert_names_file_and_line(err, p, _line_of(text, "goal:"))


def test_missing_map_file(tmp_path):
    text = """\
        name: t
        map:
          file: maps/nothere.yaml
        start: {x: 1, y: 1}
        goal: {x: 8, y: 8}
        """
    p = _write(tmp_path, text)
    err = _error(p)
    assert str(tmp_path / "maps" / "nothere.yaml") in str(err)
    _assert_names_file_and_line(err, p, _line_of(text, "file:"))


def test_missing_required_key(tmp_path):
    p = _write(tmp_path, "name: t\nmap: {size_m: [10, 10]}\nstart: {x: 1, y: 1}\n")
    err = _error(p, build=False)
    assert "goal" in str(err) and str(p) in str(err)


def test_map_needs_exactly_one_source(tmp_path):
    text = """\
        name: t
        map: {size_m: [10, 10], file: x.yaml}
        start: {x: 1, y: 1}
        goal: {x: 8, y: 8}
        """
    p = _write(tmp_path, text)
    err = _error(p, build=False)
    _assert_names_file_and_line(err, p, 2)


def test_unknown_planner_name(tmp_path):
    p = _write(tmp_path, GOOD.replace("time_limit_s: 30", "time_limit_s: 30\nplanner: dwaa"))
    sc = load_scenario(p)
    with pytest.raises(PlannerError) as info:
        sc.planner()
    assert "dwaa" in str(info.value) and "did you mean 'dwa'" in str(info.value)
    with pytest.raises(PlannerError):
        sc.planner("no-such-planner")


def test_missing_scenario_and_unknown_bundled_name(tmp_path):
    missing = tmp_path / "none.yaml"
    with pytest.raises(ScenarioError) as info:
        load_scenario_file(missing)
    assert str(missing) in str(info.value)
    with pytest.raises(ScenarioError, match="open-field"):
        load_scenario("open-feld")


def test_parse_scenario_rejects_non_mapping():
    with pytest.raises(ScenarioError):
        parse_scenario([1, 2, 3], "list.yaml")
    with pytest.raises(ScenarioError):
        parse_scenario(None, "empty.yaml")


def test_unreachable_goal_is_refused_for_every_planner(tmp_path) -> None:
    from fuzzydwa.errors import ScenarioError
    from fuzzydwa.scenario import load_scenario

    p = tmp_path / "walled.yaml"
    p.write_text(
        "name: walled\n"
        "map: {size_m: [10, 6], resolution_m: 0.1}\n"
        "start: {x: 1, y: 3}\n"
        "goal: {x: 9, y: 3}\n"
        "obstacles:\n"
        "  static: [{rect: [4.5, 0, 5.5, 6]}]\n")
    with pytest.raises(ScenarioError, match="unreachable") as info:
        load_scenario(p).setup(0)
    assert str(info.value).startswith(f"{p}:4:")  # the goal's line


# ---------------------------------------------------------------------------------------------
# Robot presets
# ---------------------------------------------------------------------------------------------

ROOM = """\
name: t
map: {size_m: [10, 10]}
start: {x: 1, y: 1}
goal: {x: 8, y: 8}
"""


def test_robot_preset_name(tmp_path):
    p = _write(tmp_path, ROOM + "robot: jackal\n")
    sc = load_scenario(p)
    assert sc.robot == ROBOT_PRESETS["jackal"]
    setup = sc.setup()
    assert setup.robot.v_max_mps == 2.0 and setup.robot.radius_m == 0.25
    # The planner gets the same robot as the simulator.
    planner = sc.planner("dwa")
    assert innermost(planner).robot == setup.robot


def test_robot_preset_with_overrides(tmp_path):
    p = _write(tmp_path, ROOM + "robot:\n  preset: jackal\n  safety_margin_m: 0.05\n"
                                "  v_max_mps: 1.5\n")
    robot = load_scenario(p).robot
    assert robot.safety_margin_m == 0.05 and robot.v_max_mps == 1.5
    assert robot.a_v_mps2 == 10.0 and robot.radius_m == 0.25   # the rest is the preset's
    # Without a preset the keys override RobotConfig's defaults, as before.
    p = _write(tmp_path, ROOM + "robot: {v_max_mps: 1.5}\n", "plain.yaml")
    assert load_scenario(p).robot == RobotConfig(v_max_mps=1.5)


@pytest.mark.parametrize(("robot", "needle", "key"), [
    ("robot: jackall", "did you mean 'jackal'", "robot:"),
    ("robot:\n  preset: jackall\n  v_max_mps: 1.0", "did you mean 'jackal'", "robot:"),
    ("robot: 3", "preset name", "robot:"),
    ("robot:\n  preset: jackal\n  v_max_mps: -1", "v_max_mps", "v_max_mps"),
    ("robot:\n  preset: jackal\n  radus_m: 0.3", "did you mean 'radius_m'", "radus_m"),
])
def test_bad_robot_preset_names_file_and_line(tmp_path, robot, needle, key):
    text = ROOM + robot + "\n"
    p = _write(tmp_path, text)
    err = _error(p)
    assert needle in str(err), str(err)
    _assert_names_file_and_line(err, p, _line_of(text, key))
    assert "\n" not in str(err)


def test_with_robot_replaces_the_whole_robot_section(tmp_path):
    p = _write(tmp_path, GOOD)
    sc = load_scenario(p).with_robot(ROBOT_PRESETS["jackal"])
    setup = sc.setup()
    assert setup.robot == ROBOT_PRESETS["jackal"]   # not the file's radius 0.25 / v_max 0.8 mix
    assert innermost(sc.planner("dwa")).robot == ROBOT_PRESETS["jackal"]


# ---------------------------------------------------------------------------------------------
# Recovery settings
# ---------------------------------------------------------------------------------------------

def test_recovery_key_reaches_the_planner(tmp_path):
    off = load_scenario(_write(tmp_path, ROOM + "recovery: {enabled: false}\n"))
    assert off.spec.recovery == {"enabled": False}
    assert isinstance(off.planner("dwa").inner, SampledLocalPlanner)
    tuned = load_scenario(_write(tmp_path, ROOM + "recovery:\n  stuck_time_s: 3.0\n"
                                              "  behaviours: [wait]\n", "tuned.yaml"))
    planner = tuned.planner("fuzzy-dwa").inner
    assert isinstance(planner, RecoveringPlanner)
    assert planner.config.stuck_time_s == 3.0 and planner.config.behaviours == ("wait",)
    # Explicit overrides win over the file, and a planner_params entry over the top-level key.
    assert isinstance(tuned.planner("dwa", {"recovery": {"enabled": False}}).inner,
                      SampledLocalPlanner)
    p = _write(tmp_path, ROOM + "recovery: {enabled: false}\n"
                                "planner_params: {dwa: {recovery: {}}}\n", "mixed.yaml")
    mixed = load_scenario(p)
    assert isinstance(mixed.planner("dwa").inner, RecoveringPlanner)
    assert not isinstance(mixed.planner("fuzzy-dwa").inner, RecoveringPlanner)


@pytest.mark.parametrize(("recovery", "needle", "key"), [
    ("recovery: {enabeld: false}", "did you mean 'enabled'", "recovery:"),
    ("recovery:\n  enabled: false\n  stuck_tim_s: 2", "did you mean 'stuck_time_s'",
     "stuck_tim_s"),
    ("recovery:\n  stuck_time_s: -1", "stuck_time_s", "recovery:"),
    ("recovery:\n  behaviours: [spin]", "spin", "recovery:"),
    ("recovery: false", "mapping", "recovery:"),
    ("recovery: {enabled: 'no'}", "true or false", "recovery:"),
])
def test_bad_recovery_key_names_file_and_line(tmp_path, recovery, needle, key):
    text = ROOM + recovery + "\n"
    p = _write(tmp_path, text)
    err = _error(p, build=False)
    assert needle in str(err), str(err)
    assert "recovery" in str(err)
    _assert_names_file_and_line(err, p, _line_of(text, key))


# ---------------------------------------------------------------------------------------------
# Map budget
# ---------------------------------------------------------------------------------------------

def test_huge_empty_map_is_refused_before_allocation(tmp_path):
    text = """\
        name: t
        map:
          size_m: [1000000, 1000000]
          resolution_m: 0.01
        start: {x: 1, y: 1}
        goal: {x: 8, y: 8}
        """
    p = _write(tmp_path, text)
    err = _error(p)
    assert "map budget" in str(err) and "FUZZYDWA_MAX_MAP_CELLS" in str(err)
    _assert_names_file_and_line(err, p, _line_of(text, "size_m"))


def test_map_budget_comes_from_the_environment(tmp_path, monkeypatch):
    p = _write(tmp_path, ROOM)   # 100 x 100 cells
    monkeypatch.setenv("FUZZYDWA_MAX_MAP_CELLS", "9999")
    err = _error(p)
    assert "10,000 cells exceed the map budget of 9,999" in str(err)
    monkeypatch.setenv("FUZZYDWA_MAX_MAP_CELLS", "10000")
    load_scenario(p).setup()
    monkeypatch.setenv("FUZZYDWA_MAX_MAP_CELLS", "lots")
    with pytest.raises(ConfigError, match="positive integer") as info:
        load_scenario(p).setup()
    assert info.value.where == "FUZZYDWA_MAX_MAP_CELLS"
