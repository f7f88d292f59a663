"""``fuzzydwa new world``: a commented scenario file with every section, which ``run`` accepts."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from fuzzydwa.cli import cli
from fuzzydwa.scenario.build import load_scenario
from fuzzydwa.scenario.schema import ScenarioSpec

SHARED = Path(__file__).resolve().parents[2].parent / "shared" / "data"
DEPOT = SHARED / "ros_maps" / "nav2_depot" / "depot.yaml"


def _new(*args: str):
    return CliRunner().invoke(cli, ["new", "world", *args])


def _run_json(path: Path, tmp_path: Path) -> dict:
    out = tmp_path / "run"
    res = CliRunner().invoke(cli, ["run", str(path), "--out", str(out)])
    assert res.exit_code == 0, res.output
    return json.loads((out / "run.json").read_text())


def test_the_template_has_every_section_and_runs(tmp_path):
    path = tmp_path / "my_world.yaml"
    res = _new(str(path))
    assert res.exit_code == 0, res.output
    assert f"wrote {path}" in res.stdout
    text = path.read_text()
    data = yaml.safe_load(text)
    # every top-level key a user can fill is there, with a comment above it
    assert list(data) == list(ScenarioSpec.model_fields)
    lines = text.splitlines()
    for key in ScenarioSpec.model_fields:
        i = next(i for i, ln in enumerate(lines) if ln.startswith(f"{key}:"))
        assert lines[i - 1].startswith("#"), key
    # the settings sections list their other keys, commented out with defaults and units
    assert "  # v_max_mps: 1" in text and "(m/s)" in text
    assert "  # horizon_s: 3" in text and "  # range_m: 5" in text
    assert "  # stuck_time_s: 6" in text
    assert data["name"] == "my_world"
    assert {len(data["obstacles"][k]) for k in ("static", "new", "dynamic")} >= {1}
    run = _run_json(path, tmp_path)
    assert run["outcome"] == "reached"


def test_uncommenting_a_key_is_all_it_takes(tmp_path):
    path = tmp_path / "w.yaml"
    assert _new(str(path)).exit_code == 0
    text = path.read_text().replace("  # horizon_s: 3 ", "  horizon_s: 2.5 ")
    path.write_text(text)
    assert load_scenario(path).window.horizon_s == 2.5


def test_from_a_bundled_scenario_keeps_its_world(tmp_path):
    path = tmp_path / "trap.yaml"
    res = _new(str(path), "--from", "trap-c")
    assert res.exit_code == 0, res.output
    mine, bundled = load_scenario(path), load_scenario("trap-c")
    # the same world; robot and realism written out as what they were by default
    assert mine.robot == bundled.robot and mine.spec.realism == "ideal"
    same = {"name": "trap-c", "robot": {}, "realism": None}
    assert mine.spec.model_copy(update=same) == bundled.spec
    assert "written by `fuzzydwa new world` from trap-c" in path.read_text()
    # the same episode as the bundled scenario
    a = _run_json(path, tmp_path / "a")
    b = CliRunner().invoke(cli, ["run", "trap-c", "--out", str(tmp_path / "b")])
    assert b.exit_code == 0
    other = json.loads((tmp_path / "b" / "run.json").read_text())
    assert a["time_s"] == other["time_s"] and a["path_length_m"] == other["path_length_m"]
    assert a["outcome"] == other["outcome"]


def test_from_a_reference_to_a_scenario_file_takes_that_file(tmp_path):
    # a reference with options is a view of the file's scenario: its declared spec is the file's
    path = tmp_path / "trap.yaml"
    res = _new(str(path), "--from", "scenario:trap-c?seeds=0-2&time_limit_s=5")
    assert res.exit_code == 0, res.output
    same = {"name": "trap-c", "robot": {}, "realism": None}
    assert load_scenario(path).spec.model_copy(update=same) == load_scenario("trap-c").spec


@pytest.mark.skipif(not DEPOT.is_file(), reason=f"shared ROS maps not found at {DEPOT}")
def test_on_a_map_start_and_goal_are_free_and_the_map_path_is_relative(tmp_path):
    path = tmp_path / "sub" / "depot.yaml"
    res = _new(str(path), "--map", str(DEPOT))
    assert res.exit_code == 0, res.output
    data = yaml.safe_load(path.read_text())
    assert not Path(data["map"]["file"]).is_absolute()
    assert (path.parent / data["map"]["file"]).resolve() == DEPOT.resolve()
    setup = load_scenario(path).setup()  # raises when start or goal is blocked
    sx, sy, _ = setup.start_pose
    assert ((sx - setup.goal_xy[0]) ** 2 + (sy - setup.goal_xy[1]) ** 2) ** 0.5 >= 5.0


@pytest.mark.parametrize(("args", "needle"), [
    (["EXISTING"], "exists already (pass --force to overwrite it)"),
    (["w.txt"], "a scenario file must end with .yaml or .yml"),
    (["w.yaml", "--from", "trap-d"], "did you mean 'trap-c'?"),
    (["w.yaml", "--from", "random:0?size_m=8,8&seeds=0-1"],
     "--from takes a bundled scenario or a scenario file"),
    (["w.yaml", "--map", "missing.yaml"], "missing.yaml: map file not found"),
])
def test_bad_input_is_one_line(tmp_path, args, needle):
    existing = tmp_path / "existing.yaml"
    existing.write_text("keep me\n")
    argv = [str(existing) if a == "EXISTING" else
            str(tmp_path / a) if a in ("w.yaml", "w.txt") else a
            for a in args]
    res = _new(*argv)
    assert res.exit_code == 2, res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], res.stderr
    assert existing.read_text() == "keep me\n"
