"""fuzzy-dwa's settings table and the paper's algorithm as one preset."""

from __future__ import annotations

import inspect
import re
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from fuzzydwa.cli import cli
from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.errors import PlannerError
from fuzzydwa.planning import make_planner
from fuzzydwa.planning.core.base import PlannerLayer
from fuzzydwa.planning.presets.factory import planner_rows
from fuzzydwa.planning.presets.fuzzy_dwa import ImprovedTerms, fuzzy_dwa_planner
from fuzzydwa.planning.presets.settings import (
    FUZZY_DWA_SETTINGS,
    PRESETS,
    Preset,
    Setting,
    markdown_table,
    paper_params,
    rows,
)
from fuzzydwa.scenario import load_scenario
from fuzzydwa.scenario.sources import load_reference
from fuzzydwa.sim.simulator import Simulator

REPO = Path(__file__).resolve().parents[3]
DESIGN = REPO / "docs" / "design.md"
CROWD = {"anticipation_s": 8.0, "anticipation_penalty": 0.9, "anticipation_growth_mps": 0.2,
         "lane_penalty": 0.0, "lane_detour_ratio": 0.0}
"""The crowd setting as docs/performance.md (Issue 26) chose it on CrowdNav's validation
cases, written out here: the preset must hold these values."""


def test_every_key_of_fuzzy_dwa_has_one_entry_with_its_default_from_the_code() -> None:
    table = rows(fuzzy_dwa_planner, terms=ImprovedTerms)
    keys = [r["key"] for r in table]
    assert len(keys) == len(set(keys))
    params = [k for k in inspect.signature(fuzzy_dwa_planner).parameters
              if k not in ("robot", "window", "terms")]
    fields = [f"terms.{k}" for k in ImprovedTerms.__dataclass_fields__]
    assert set(keys) == set(params) | set(fields) | {"recovery", "compensation"}
    by_key = {r["key"]: r for r in table}
    assert by_key["rest_horizon_s"]["default"] == "6" and by_key["rest_horizon_s"]["unit"] == "s"
    assert by_key["max_gamma"]["provenance"] == "paper"
    assert by_key["lane_penalty"]["paper"] == "0"


def test_a_key_without_an_entry_or_an_entry_without_a_key_is_refused() -> None:
    def planner(*, robot, window, new_key: float = 1.0):  # noqa: ANN001, ANN202
        return None

    with pytest.raises(ValueError, match="new_key"):
        rows(planner, [], terms=None, layers=False)
    with pytest.raises(ValueError, match="gone"):
        rows(planner, [Setting("new_key", "-", "any", "reading", "x"),
                       Setting("gone", "-", "any", "reading", "x")], layers=False)
    with pytest.raises(ValueError, match="only an addition"):
        Setting("k", "-", "any", "paper", "x", paper=0.0)


def test_the_design_docs_hold_the_current_table() -> None:
    text = DESIGN.read_text(encoding="utf-8")
    got = re.search(r"<!-- settings-table:[^\n]*-->\n(.*?)<!-- /settings-table -->", text,
                    re.S)
    assert got is not None
    assert got.group(1) == markdown_table(fuzzy_dwa_planner, terms=ImprovedTerms)


def test_the_paper_preset_is_fuzzy_dwa_without_the_additions_and_without_layers() -> None:
    sc = load_scenario("corridor-crossing")
    robot, window = sc.robot, sc.window
    preset = make_planner("fuzzy-dwa-paper", robot, window,
                          {"recovery": {}, "compensation": {}})
    assert not isinstance(preset, PlannerLayer)  # neither layer wraps the paper's algorithm
    additions_off = make_planner("fuzzy-dwa", robot, window, paper_params())
    a = Simulator(sc.setup(0)).run(preset)
    b = Simulator(sc.setup(0)).run(additions_off)
    for key in ("x", "y", "theta", "v", "w"):
        assert np.array_equal(a.series[key], b.series[key]), key
    default = Simulator(sc.setup(0)).run(sc.planner("fuzzy-dwa"))
    assert not np.array_equal(a.series["x"], default.series["x"][:len(a.series["x"])]) \
        or len(a.series["x"]) != len(default.series["x"])
    assert a.planner == "fuzzy-dwa-paper"


def test_the_paper_preset_refuses_an_addition() -> None:
    with pytest.raises(Exception, match="lane_penalty"):
        make_planner("fuzzy-dwa-paper", RobotConfig(), WindowConfig(), {"lane_penalty": 0.5})


def test_every_addition_has_a_source_and_the_paper_values_name_real_keys() -> None:
    keys = set(inspect.signature(fuzzy_dwa_planner).parameters)
    for s in FUZZY_DWA_SETTINGS:
        assert s.source
    assert set(paper_params()) <= keys


def test_planners_params_prints_every_key_and_refuses_an_unknown_planner() -> None:
    runner = CliRunner()
    out = runner.invoke(cli, ["planners", "--params", "fuzzy-dwa"], terminal_width=200)
    assert out.exit_code == 0, out.output
    for r in planner_rows("fuzzy-dwa"):
        assert r["key"] in out.output
    paper = runner.invoke(cli, ["planners", "--params", "fuzzy-dwa-paper"], terminal_width=200)
    assert paper.exit_code == 0 and "lane_penalty" not in paper.output
    bad = runner.invoke(cli, ["planners", "--params", "fuzy-dwa"])
    assert bad.exit_code == 2
    assert "did you mean 'fuzzy-dwa'" in bad.output and len(bad.output.strip().splitlines()) == 1


def _crowd_run(planner: str, params: dict) -> object:
    pytest.importorskip("pyrvo")
    sc = load_reference("crowd:circle_crossing?human_num=5&time_limit_s=6")
    return Simulator(sc.setup(3)).run(make_planner(planner, sc.robot, sc.window, params))


def test_the_crowd_preset_is_fuzzy_dwa_with_the_crowd_setting_and_its_layers() -> None:
    assert dict(PRESETS["fuzzy-dwa-crowd"].values) == CROWD
    layers = {"recovery": {}, "compensation": {}}
    preset = _crowd_run("fuzzy-dwa-crowd", layers)
    entry = _crowd_run("fuzzy-dwa", {**CROWD, **layers})  # the campaign entry it replaced
    plain = _crowd_run("fuzzy-dwa", layers)
    for key in ("x", "y", "theta", "v", "w", "mode", "n_admissible"):
        assert np.array_equal(preset.series[key], entry.series[key]), key
    assert preset.outcome == entry.outcome and preset.planner == "fuzzy-dwa-crowd"
    n = min(len(plain.series["x"]), len(preset.series["x"]))  # the setting changes the run
    assert not np.array_equal(plain.series["x"][:n], preset.series["x"][:n])
    sc = load_scenario("corridor-crossing")
    assert isinstance(make_planner("fuzzy-dwa-crowd", sc.robot, sc.window, layers), PlannerLayer)


def test_the_crowd_preset_takes_every_key_of_fuzzy_dwa_and_refuses_bad_ones_in_one_line() -> None:
    sc = load_scenario("corridor-crossing")
    a = Simulator(sc.setup(0)).run(make_planner("fuzzy-dwa-crowd", sc.robot, sc.window,
                                                {"anticipation_s": 0.0, "lane_penalty": 0.5,
                                                 "lane_detour_ratio": 1.5}))
    b = Simulator(sc.setup(0)).run(make_planner("fuzzy-dwa", sc.robot, sc.window, {
        "anticipation_penalty": 0.9, "anticipation_growth_mps": 0.2}))
    assert np.array_equal(a.series["x"], b.series["x"])  # a key given wins over the preset's
    for params, needle in (({"anticipation_s": -1.0}, "anticipation: horizon_s must be >= 0"),
                           ({"lane_penalti": 0.1}, "did you mean 'lane_penalty'"),
                           ({"anticipation_penalty": "high"}, "anticipation_penalty")):
        with pytest.raises(PlannerError) as info:
            make_planner("fuzzy-dwa-crowd", sc.robot, sc.window, params)
        text = str(info.value)
        assert needle in text and "fuzzy-dwa-crowd" in text and "\n" not in text


def test_a_preset_of_a_key_fuzzy_dwa_does_not_have_is_refused() -> None:
    with pytest.raises(ValueError, match="lane_penalti"):
        Preset("x", {"lane_penalti": 0.0}, "nowhere")
    with pytest.raises(ValueError, match="recovery"):
        Preset("x", {"recovery": False}, "nowhere")  # a layer is no key of the planner


def test_planners_lists_the_crowd_preset_with_its_defaults_and_their_source() -> None:
    runner = CliRunner()
    listed = runner.invoke(cli, ["planners"])
    assert listed.exit_code == 0 and "fuzzy-dwa-crowd" in listed.output.split()
    by_key = {r["key"]: r for r in planner_rows("fuzzy-dwa-crowd")}
    assert [r["key"] for r in planner_rows("fuzzy-dwa-crowd")] == \
        [r["key"] for r in planner_rows("fuzzy-dwa")]
    assert by_key["anticipation_s"]["default"] == "8"
    assert by_key["lane_penalty"]["default"] == "0"
    assert by_key["rest_horizon_s"]["default"] == "6"  # fuzzy-dwa's, kept
    assert by_key["anticipation_penalty"]["paper"] == "1"  # the paper preset's, not the crowd's
    assert "fuzzy-dwa: 0.5" in by_key["lane_penalty"]["source"]
    out = runner.invoke(cli, ["planners", "--params", "fuzzy-dwa-crowd"], terminal_width=200)
    assert out.exit_code == 0, out.output
    assert "validation cases 0-99" in out.output and "Issue 26" in out.output


def test_the_crowd_campaigns_name_the_preset() -> None:
    from fuzzydwa.bench.spec import load_campaign_file

    for name in ("crowdnav", "crowdnav-dense", "crowdnav-typical", "crowdnav-speed"):
        camp = load_campaign_file(REPO / "examples" / "campaigns" / f"{name}.yaml")
        variants = {v.label: v for v in camp.spec.variants()}
        crowd = variants["fuzzy-dwa-crowd"]
        assert (crowd.name, crowd.params) == ("fuzzy-dwa-crowd", {}), name


def test_run_and_compare_take_the_crowd_preset_by_name(tmp_path) -> None:
    pytest.importorskip("pyrvo")
    ref = "crowd:circle_crossing?human_num=2&time_limit_s=2"
    runner = CliRunner()
    out = runner.invoke(cli, ["run", ref, "--planner", "fuzzy-dwa-crowd", "--seed", "0"],
                        terminal_width=200)
    assert out.exit_code == 0, out.output
    assert "crowd_steps" in out.output
    cmp = runner.invoke(cli, ["compare", ref, "--planners", "fuzzy-dwa-crowd,dwa", "--seeds",
                              "0-1", "--no-figures", "--no-progress", "--subject",
                              "fuzzy-dwa-crowd", "--out", str(tmp_path)], terminal_width=200)
    assert cmp.exit_code == 0, cmp.output
    assert "fuzzy-dwa-crowd" in cmp.output
