"""A tuned controller file as fuzzy-dwa reads it: the ``planner:`` section, paths, campaigns."""

import pytest
from tune_testkit import tiny_tune_campaign, write_yaml

from fuzzydwa.bench.runner import plan_runs
from fuzzydwa.bench.spec import CampaignError, load_campaign_file
from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.errors import ConfigError, FuzzyDWAError
from fuzzydwa.fuzzy import FuzzyWeightController
from fuzzydwa.planning.core.base import innermost
from fuzzydwa.planning.presets.factory import make_planner
from fuzzydwa.planning.presets.fuzzy_dwa import ImprovedTerms, improved_terms, load_controller
from fuzzydwa.planning.presets.local import SampledLocalPlanner
from fuzzydwa.scenario.build import load_scenario


def tuned_doc(max_gamma=0.6, a=2.5):
    doc = FuzzyWeightController.paper().to_dict()
    doc["rules"][0]["alpha"] = "PS"
    doc["planner"] = {"max_gamma": max_gamma, "terms": {"a": a, "sectors": 24}}
    return doc


def bare(planner):
    inner = innermost(planner)  # inside the recovery and compensation layers
    assert isinstance(inner, SampledLocalPlanner)
    return inner


def test_the_files_planner_section_applies_unless_parameters_say_otherwise(tmp_path):
    path = write_yaml(tmp_path / "best.yaml", tuned_doc())
    r, w = RobotConfig(), WindowConfig()
    p = bare(make_planner("fuzzy-dwa", r, w, {"controller": str(path)}))
    assert p.weighting.max_gamma == 0.6
    assert improved_terms(p) == ImprovedTerms(a=2.5, sectors=24)
    assert p.weighting.controller.rules[0].consequent[0] == "PS"
    explicit = bare(make_planner("fuzzy-dwa", r, w, {"controller": str(path), "max_gamma": 0.2,
                                                     "terms": {"b": 3.0}}))
    assert explicit.weighting.max_gamma == 0.2
    assert improved_terms(explicit) == ImprovedTerms(b=3.0)
    # The same document as a mapping (how tune passes trials to workers).
    as_data = bare(make_planner("fuzzy-dwa", r, w, {"controller": tuned_doc()}))
    assert as_data.weighting.controller == p.weighting.controller
    assert as_data.weighting.max_gamma == 0.6
    # Without a controller the paper's Table 2 cap holds.
    assert bare(make_planner("fuzzy-dwa", r, w, {})).weighting.max_gamma == 0.3
    # The controller class itself ignores the section.
    assert FuzzyWeightController.from_yaml(path) == p.weighting.controller


@pytest.mark.parametrize(("edit", "needle"), [
    (lambda d: d["planner"].update(max_gama=0.5), "unknown key 'max_gama' (allowed: max_gamma, "
                                                  "terms); did you mean 'max_gamma'?"),
    (lambda d: d.update(planner=[1, 2]), "must be a mapping"),
    (lambda d: d["planner"].update(max_gamma=-1.0), "max_gamma must be > 0"),
    (lambda d: d["planner"]["terms"].update(q=1), "terms"),
    (lambda d: d.pop("rules"), "missing key 'rules'"),
])
def test_a_bad_controller_file_is_one_error(tmp_path, edit, needle):
    doc = tuned_doc()
    edit(doc)
    path = write_yaml(tmp_path / "bad.yaml", doc)
    with pytest.raises(FuzzyDWAError) as info:
        make_planner("fuzzy-dwa", RobotConfig(), WindowConfig(), {"controller": str(path)})
    assert needle in str(info.value)


def test_load_controller_reports_missing_files_and_bad_yaml(tmp_path):
    with pytest.raises(ConfigError, match="cannot read file"):
        load_controller(tmp_path / "nope.yaml")
    (tmp_path / "x.yaml").write_text("inputs: [\n")
    with pytest.raises(ConfigError, match="invalid YAML"):
        load_controller(tmp_path / "x.yaml")


def test_a_scenario_file_names_its_controller_relative_to_itself(tmp_path, monkeypatch,
                                                                tiny_room):
    sub = tmp_path / "scenarios"
    sub.mkdir()
    write_yaml(sub / "best.yaml", tuned_doc(max_gamma=0.7))
    text = tiny_room("ctrl").read_text().replace(
        "planner_params: {dwa: {weights: [0.05, 0.2, 0.1]}}",
        "planner_params: {fuzzy-dwa: {controller: best.yaml}}")
    (sub / "room.yaml").write_text(text)
    monkeypatch.chdir(tmp_path)  # not the scenario's folder
    sc = load_scenario(sub / "room.yaml")
    assert bare(sc.planner("fuzzy-dwa")).weighting.max_gamma == 0.7


def test_a_campaign_inlines_its_controller_file(tmp_path):
    write_yaml(tmp_path / "best.yaml", tuned_doc(max_gamma=0.5))
    data = tiny_tune_campaign(worlds=1)
    data["planners"] = [{"name": "fuzzy-dwa", "label": "tuned",
                         "params": {"controller": "best.yaml"}}, "fuzzy-dwa"]
    path = write_yaml(tmp_path / "c.yaml", data)
    tasks = plan_runs(load_campaign_file(path))
    tuned = next(t for t in tasks if t.planner == "tuned")
    assert tuned.params["controller"]["planner"]["max_gamma"] == 0.5
    assert tuned.params["controller"]["rules"][0]["alpha"] == "PS"
    # The content is the parameter: editing the file gives other runs.
    write_yaml(tmp_path / "best.yaml", tuned_doc(max_gamma=0.4))
    again = next(t for t in plan_runs(load_campaign_file(path)) if t.planner == "tuned")
    assert again.param_hash != tuned.param_hash
    data["planners"][0]["params"]["controller"] = "missing.yaml"
    with pytest.raises(CampaignError) as info:
        load_campaign_file(write_yaml(tmp_path / "c2.yaml", data))
    assert "planners.0.params.controller" in str(info.value) and "c2.yaml:" in str(info.value)
    assert "cannot read file" in str(info.value)
