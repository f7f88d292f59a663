import json
import sys

import pytest
from click.testing import CliRunner
from tune_testkit import tiny_tune_campaign, write_yaml

from fuzzydwa.cli import cli


def one_line_error(result):
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:"), result.stderr
    assert "Traceback" not in result.output
    return lines[0]


def test_without_optuna_tune_names_the_extra(tmp_path, monkeypatch):
    campaign = write_yaml(tmp_path / "c.yaml", tiny_tune_campaign())
    monkeypatch.setitem(sys.modules, "optuna", None)  # `import optuna` raises ImportError
    line = one_line_error(CliRunner().invoke(cli, ["tune", str(campaign), "--trials", "2"]))
    assert line == "error: fuzzydwa tune needs Optuna: pip install 'fuzzydwa[tune]'"
    assert not (tmp_path / "tune.db").exists()


@pytest.fixture
def campaign(tmp_path):
    return write_yaml(tmp_path / "c.yaml", tiny_tune_campaign())


@pytest.mark.parametrize(("args", "needle"), [
    (["MISSING", "--trials", "2"], "campaign file not found"),
    (["CAMPAIGN", "--planner", "fuzzy-dwb"], "--planner: unknown planner 'fuzzy-dwb'"),
    (["CAMPAIGN", "--planner", "sampled"], "--planner: no search space for 'sampled'"),
    (["CAMPAIGN", "--trials", "0"], "--trials: must be >= 1, got 0"),
    (["CAMPAIGN", "--trials", "-3"], "--trials: must be >= 1, got -3"),
    (["CAMPAIGN", "--split", "1.5"], "--split: must be a fraction in (0, 1)"),
    (["CAMPAIGN", "--split", "0.5", "--holdout", "CAMPAIGN"], "not both"),
    (["CAMPAIGN", "--space", "SPACE"], "unknown parameter 'terms.aa'; did you mean 'terms.a'?"),
    (["CAMPAIGN", "--holdout", "CAMPAIGN"], "are training worlds too"),
    (["CAMPAIGN", "--seeds", "0"], "--seeds: must be >= 1, got 0"),
    (["CAMPAIGN", "--min-clearance", "-0.1"], "--min-clearance: must be a distance >= 0 (m)"),
])
def test_bad_input_is_a_one_line_error(tmp_path, campaign, args, needle):
    pytest.importorskip("optuna")
    space = tmp_path / "space.yaml"
    space.write_text("fixed: {terms.aa: 1.0}\n")
    subst = {"MISSING": str(tmp_path / "missing.yaml"), "CAMPAIGN": str(campaign),
             "SPACE": str(space)}
    argv = ["tune", *[subst.get(a, a) for a in args], "--study", str(tmp_path / "t.db"),
            "--out", str(tmp_path / "out")]
    assert needle in one_line_error(CliRunner().invoke(cli, argv))
    assert not (tmp_path / "out").exists()


def test_tune_cli_refuses_an_existing_study_and_reports_rates(tmp_path, campaign):
    pytest.importorskip("optuna")
    argv = ["tune", str(campaign), "--trials", "1", "--study", str(tmp_path / "t.db"),
            "--workers", "1", "--out", str(tmp_path / "out"), "--no-progress"]
    runner = CliRunner()
    first = runner.invoke(cli, argv)
    assert first.exit_code == 0, first.output
    assert "trials/min" in first.output and "best collision-free: trial #0" in first.output
    assert "already holds study 'tiny-tune' (1 trials): pass --resume" in \
        one_line_error(runner.invoke(cli, argv))
    other = write_yaml(tmp_path / "o.yaml", tiny_tune_campaign(name="other"))
    assert "holds a study of another campaign ('tiny-tune', not 'other')" in one_line_error(
        runner.invoke(cli, ["tune", str(other), "--resume", *argv[2:]]))


def test_run_and_compare_take_a_controller_file(tmp_path, monkeypatch):
    from fuzzydwa.fuzzy import FuzzyWeightController

    ctrl = FuzzyWeightController.paper().to_dict()
    ctrl["planner"] = {"max_gamma": 0.9, "terms": {"a": 3.0}}
    path = write_yaml(tmp_path / "best.yaml", ctrl)
    runner = CliRunner()
    ok = runner.invoke(cli, ["run", "open-field", "--planner", "fuzzy-dwa", "--controller",
                             str(path), "--out", str(tmp_path / "r")], env={"COLUMNS": "200"})
    assert ok.exit_code == 0, ok.output
    series = json.loads((tmp_path / "r" / "run.json").read_text())["series"]
    gammas = [g for g in series.get("weight_velocity", series.get("gamma")) if g is not None]
    assert max(gammas) > 0.3  # the file's planner section lifted the paper's cap of 0.3
    bad = write_yaml(tmp_path / "bad.yaml", {"inputs": {}, "outputs": {}, "rule": []})
    line = one_line_error(runner.invoke(cli, ["run", "open-field", "--controller", str(bad)]))
    assert str(bad) in line and "did you mean 'rules'" in line
    seen = {}

    def fake_compare(scenario, planners, seeds, **kw):
        seen.update(kw)
        raise SystemExit(0)

    monkeypatch.setattr("fuzzydwa.compare.runner.compare", fake_compare)
    runner.invoke(cli, ["compare", "open-field", "--controller", str(path), "--weights",
                        "dwa=0.05,0.2,0.1"])
    assert seen["planner_params"] == {"fuzzy-dwa": {"controller": str(path)},
                                      "dwa": {"weights": (0.05, 0.2, 0.1)}}
    res = runner.invoke(cli, ["compare", "open-field", "--planners", "dwa", "--controller",
                              str(path)])
    assert res.exit_code == 2 and "--controller is for fuzzy-dwa" in res.output


def test_tune_mppi_writes_parameters_mppi_accepts(tmp_path, caplog):
    pytest.importorskip("optuna")
    import yaml

    from fuzzydwa.config import RobotConfig, WindowConfig
    from fuzzydwa.planning.mppi.planner import NAV2_CRITICS
    from fuzzydwa.planning.presets.factory import make_planner

    spec = tiny_tune_campaign(worlds=1)
    # a fifth of Nav2's batch (kept: not a searched parameter) and critics (replaced by each
    # trial's), to see which of the campaign's parameters a trial keeps
    spec["planners"] = [{"name": "mppi", "params": {"batch_size": 400, "critics": ["mppi-goal"]}}]
    campaign = write_yaml(tmp_path / "c.yaml", spec)
    out = tmp_path / "out"
    res = CliRunner().invoke(cli, ["tune", str(campaign), "--planner", "mppi", "--trials", "2",
                                   "--study", str(tmp_path / "t.db"), "--workers", "1",
                                   "--out", str(out), "--no-progress"])
    assert res.exit_code == 0, res.output
    assert "best collision-free: trial #" in res.output
    doc = yaml.safe_load((out / "best.yaml").read_text())
    assert set(doc) == {"critics", "temperature"}
    assert [c["type"] for c in doc["critics"]] == [c["type"] for c in NAV2_CRITICS]
    planner = make_planner("mppi", RobotConfig(), WindowConfig(), doc)
    study = json.loads((out / "study.json").read_text())
    assert study["planner"] == "mppi" and study["trials"]["complete"] == 2
    best = study["best"]["params"]
    assert planner.weights == tuple(best[f"critics.{c['type']}.cost_weight"]
                                    for c in NAV2_CRITICS)
    assert planner.settings.temperature == best["temperature"]
    report = (out / "report.md").read_text()
    assert "nav2_bringup's MPPI (trial 0)" in report and "| temperature | 0.3 |" in report
    assert not (out / "membership.png").exists()
    # the trials ran with the campaign's batch and their own eight critics
    import optuna

    from fuzzydwa.study.records import stable_hash
    assert "mppi parameters critics are replaced by each trial's" in caplog.text
    stored = optuna.load_study(study_name=study["study"],
                               storage=f"sqlite:///{tmp_path / 't.db'}")
    assert stored.user_attrs["fuzzydwa"]["base_params"] == stable_hash({"batch_size": 400})
    trials = stored.trials
    assert trials[0].user_attrs.get("paper") and trials[0].params == {
        f"critics.{c['type']}.cost_weight": c["cost_weight"] for c in NAV2_CRITICS} | {
        "temperature": 0.3}


@pytest.mark.parametrize("planner", ["dwa", "astar-dwa"])
def test_tune_fixed_weight_planners_search_their_weights(tmp_path, planner):
    pytest.importorskip("optuna")
    import yaml

    from fuzzydwa.config import RobotConfig, WindowConfig
    from fuzzydwa.planning.presets.factory import make_planner

    spec = tiny_tune_campaign(worlds=1)
    spec["planners"] = [planner]
    campaign = write_yaml(tmp_path / "c.yaml", spec)
    out = tmp_path / "out"
    res = CliRunner().invoke(cli, ["tune", str(campaign), "--planner", planner, "--trials", "2",
                                   "--study", str(tmp_path / "t.db"), "--workers", "1",
                                   "--out", str(out), "--no-progress"])
    assert res.exit_code == 0, res.output
    doc = yaml.safe_load((out / "best.yaml").read_text())
    assert set(doc) == {"weights"} and len(doc["weights"]) == 3
    study = json.loads((out / "study.json").read_text())
    assert study["planner"] == planner and study["trials"]["complete"] == 2
    best = study["best"]["params"]
    assert doc["weights"] == [best[f"weights.{n}"] for n in ("heading", "clearance", "velocity")]
    planner_obj = make_planner(planner, RobotConfig(), WindowConfig(), doc)
    assert planner_obj.name == planner
    report = (out / "report.md").read_text()
    assert f"{planner}'s default weights (trial 0)" in report
