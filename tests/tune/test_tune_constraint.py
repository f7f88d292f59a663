"""Collisions as a constraint of ``fuzzydwa tune``, seeds per world, resume settings.

The studies here run the tuner's real code (Optuna study, sampler, constraint, best trial,
holdout, reports, CLI) on scripted runs (``tune_testkit.ScriptedRuns``): a test decides which
configuration scores what and collides where, so the assertions are about the tuner's choices.
"""

import json
from pathlib import Path

import pytest

optuna = pytest.importorskip("optuna")

from click.testing import CliRunner  # noqa: E402
from optuna.trial import TrialState  # noqa: E402
from tune_testkit import (  # noqa: E402
    ScriptedRuns,
    scripted,
    scripted_metrics,
    tiny_tune_campaign,
    write_yaml,
)

from fuzzydwa.bench.spec import CampaignError  # noqa: E402
from fuzzydwa.cli import cli  # noqa: E402
from fuzzydwa.planning.presets.fuzzy_dwa import load_controller  # noqa: E402
from fuzzydwa.tune.evaluate import Constraint  # noqa: E402
from fuzzydwa.tune.runner import (  # noqa: E402
    TuneOptions,
    _constraints_of,
    best_feasible,
    prepare,
    tune,
)

optuna.logging.set_verbosity(optuna.logging.WARNING)

PAPER_GAMMA = 0.3


def gamma_rule(collide_on=("random-001", 0), above=0.6):
    """Score max_gamma / 2 on every run; a controller with max_gamma > ``above`` collides on
    the run ``collide_on`` (world, seed), which then scores 0."""
    def rule(task):
        g = float(task.params["max_gamma"])
        if g > above and (task.world, task.seed) == collide_on:
            return scripted_metrics(0.0, collisions=1)
        return scripted_metrics(g / 2)
    return rule


@pytest.fixture
def files(tmp_path):
    space = tmp_path / "space.yaml"
    space.write_text("search: [gamma]\n")
    train = write_yaml(tmp_path / "train.yaml", tiny_tune_campaign(worlds=[0, 1]))
    hold = write_yaml(tmp_path / "hold.yaml", tiny_tune_campaign("held", worlds=[2, 3]))
    return {"space": space, "train": train, "hold": hold, "study": tmp_path / "t.db",
            "out": tmp_path / "out"}


def options(files, **kw):
    base = {"trials": 1, "study": files["study"], "out_dir": files["out"],
            "space": files["space"], "pruner": "none"}
    return TuneOptions(**{**base, **kw})


def enqueue(files, *gammas):
    study = optuna.load_study(study_name="tiny-tune", storage=f"sqlite:///{files['study']}")
    for g in gammas:
        study.enqueue_trial({"max_gamma": g})
    return study


def test_a_trial_with_one_collision_loses_to_a_collision_free_one_of_lower_score(files):
    rule = gamma_rule()
    with scripted(rule) as ex:
        tune(files["train"], options(files), executor=ex)  # trial 0: the paper's
    enqueue(files, 0.9, 0.5)
    with scripted(rule) as ex:
        result = tune(files["train"], options(files, trials=3, resume=True), executor=ex)
    study = result.study
    t0, t1, t2 = study.trials
    # Trial 1 scores more than trial 2 (0.45 on 3 of its 4 runs, 0 on the collided one)...
    assert t1.value == pytest.approx((3 * 0.45 + 0) / 4) and t2.value == pytest.approx(0.25)
    assert t1.value > t2.value > t0.value
    # ...but it collided, so it is infeasible for the tuner and for Optuna alike.
    assert t1.user_attrs["constraint"] == [1.0] and t2.user_attrs["constraint"] == [0.0]
    assert t1.constraints == {"violating_runs": 1.0}
    assert _constraints_of(t1) == [1.0] and _constraints_of(t2) == [0.0]  # Optuna 4's way
    assert result.best_trial == 2 == best_feasible(study).number == study.best_trial.number
    _, settings = load_controller(files["out"] / "best.yaml")
    assert settings["max_gamma"] == pytest.approx(0.5)
    report = (files["out"] / "report.md").read_text()
    infeasible = report.index("## Infeasible trials")
    assert infeasible < report.index("![history]") < report.index("## Rules")
    assert "**1 of 3 finished trials were infeasible**" in report
    assert "| 1 | complete | 0.3375 | 1 | random-001 (seed 0): 1 collision |" in report
    summary = json.loads((files["out"] / "study.json").read_text())
    assert [t["trial"] for t in summary["infeasible"]] == [1]
    assert summary["best"]["trial"] == 2


def test_a_clearance_margin_makes_a_close_pass_infeasible(files):
    def rule(task):  # nothing collides; max_gamma above 0.6 passes 5 cm from an obstacle
        g = float(task.params["max_gamma"])
        close = g > 0.6 and task.world == "random-000"
        return scripted_metrics(g / 2, clearance_m=0.05 if close else 0.3)

    with scripted(rule) as ex:
        tune(files["train"], options(files, min_clearance=0.1), executor=ex)
    enqueue(files, 0.9)
    with scripted(rule) as ex:
        result = tune(files["train"], options(files, trials=2, resume=True), executor=ex)
    assert result.plan.constraint == Constraint(0.1)  # the study's margin, not given again
    assert result.study.trials[1].user_attrs["violations"] == [
        "random-000 (seed 0): clearance 0.050 m", "random-000 (seed 1): clearance 0.050 m"]
    assert result.best_trial == 0
    with pytest.raises(CampaignError, match="different constraint"):
        with scripted(rule) as ex:
            tune(files["train"], options(files, trials=3, resume=True, min_clearance=0.0),
                 executor=ex)


def test_holdout_collisions_come_first_and_a_colliding_tuned_controller_is_not_better(
        files, monkeypatch):
    # max_gamma 0.9 is collision-free on the training worlds and best there, but collides on
    # held-out world random-003 (seed 1), where the paper's controller does not.
    rule = gamma_rule(collide_on=("random-003", 1))
    runs = ScriptedRuns(rule)

    class Pool:
        def __init__(self, *a, **k):
            pass

        def __enter__(self):
            return runs, 1

        def __exit__(self, *exc):
            return False

    monkeypatch.setattr("fuzzydwa.tune.runner.open_executor", Pool)
    argv = ["tune", str(files["train"]), "--study", str(files["study"]), "--space",
            str(files["space"]), "--no-progress"]
    first = CliRunner().invoke(cli, [*argv, "--trials", "1", "--holdout", str(files["hold"]),
                                     "--out", str(files["out"])])
    assert first.exit_code == 0, first.output
    enqueue(files, 0.9)
    # Resumed without --holdout and --out: the study's holdout reruns, into the study's folder.
    runs.submitted.clear()
    res = CliRunner().invoke(cli, [*argv, "--trials", "2", "--resume"])
    assert res.exit_code == 0, res.output
    assert {t.planner for t in runs.submitted} == {"trial-1", "paper", "tuned"}
    assert "best collision-free: trial #1" in res.output
    lines = res.output.splitlines()
    verdict = next(i for i, line in enumerate(lines) if line.startswith("holdout:"))
    assert "NOT better than the paper's controller" in lines[verdict]
    assert "random-003 (seed 1)" in lines[verdict]
    assert "best.yaml is written all the same" in lines[verdict + 1]
    assert lines[verdict + 2].startswith("holdout collided runs: paper 0.0000, tuned 0.2500")
    md = (files["out"] / "holdout.md").read_text()
    assert md.index("NOT better than the paper's controller") < md.index("| metric |")
    table = [line for line in md.splitlines() if line.startswith("| ")]
    assert table[1].startswith("| collided runs | 0.0% | 25.0% |")
    assert table[2].startswith("| collisions per run |")
    assert "paper 0 of 4 (none), tuned 1 of 4 (random-003 (seed 1))" in md
    report = (files["out"] / "report.md").read_text()
    assert report.index("NOT better") < report.index("## Rules")
    best = (files["out"] / "best.yaml").read_text()  # written all the same, and marked
    assert best.startswith("# WARNING: on the holdout")
    assert "random-003 (seed 1)" in best.split("\n# fuzzydwa tune")[0]
    assert load_controller(files["out"] / "best.yaml")[1]["max_gamma"] == pytest.approx(0.9)
    h = json.loads((files["out"] / "holdout.json").read_text())
    assert h["not_better"] and h["new_violations"] == ["random-003 (seed 1)"]


def test_when_the_paper_is_best_the_holdout_says_nothing_better_was_found(files):
    def rule(task):  # every controller but the paper's collides on a training run
        g = float(task.params["max_gamma"])
        if g != PAPER_GAMMA and task.world == "random-000" and task.seed == 0:
            return scripted_metrics(0.0, collisions=2)
        return scripted_metrics(0.4 if g != PAPER_GAMMA else 0.1)

    with scripted(rule) as (ex, slots):
        result = tune(files["train"], options(files, trials=4, sampler="random",
                                              holdout=files["hold"]), executor=(ex, slots))
        held = [t for t in ex.submitted if t.planner in ("paper", "tuned")]
    assert result.best_trial == 0
    assert all(t.value > result.study.trials[0].value for t in result.study.trials[1:])
    assert [t.planner for t in held] == ["paper"] * 4  # the same controller runs once
    h = result.holdout
    assert h.same_controller and not h.not_better
    md = (files["out"] / "holdout.md").read_text()
    assert "the search found nothing better than the paper's controller" in \
        md.splitlines()[2].lower()
    assert (files["out"] / "best.yaml").read_text().startswith("# NOTE: on the holdout")
    report = (files["out"] / "report.md").read_text()
    assert "**3 of 4 finished trials were infeasible**" in report
    assert "random-000 (seed 0): 2 collisions" in report


def test_without_a_collision_free_trial_no_best_yaml_is_written(files):
    def rule(task):
        return scripted_metrics(0.0, collisions=1) if task.world == "random-001" else \
            scripted_metrics(0.3)

    with pytest.raises(CampaignError, match="no complete trial is free of collisions"):
        with scripted(rule) as ex:
            tune(files["train"], options(files, trials=2, sampler="random"), executor=ex)
    assert not (files["out"] / "best.yaml").exists()
    report = (files["out"] / "report.md").read_text()
    assert "- best: **none**" in report and "**2 of 2 finished trials were infeasible**" in report


def test_a_study_made_before_the_constraint_resumes_and_its_collided_trials_stay_out(files):
    rule = gamma_rule()
    with scripted(rule) as ex:
        tune(files["train"], options(files, trials=1), executor=ex)
    enqueue(files, 0.9)
    with scripted(rule) as ex:
        tune(files["train"], options(files, trials=2, resume=True), executor=ex)
    # Rewrite the study as the previous version stored it: no constraint anywhere.
    new = optuna.load_study(study_name="tiny-tune", storage=f"sqlite:///{files['study']}")
    old_file = files["study"].with_name("old.db")
    old = optuna.create_study(study_name="tiny-tune", storage=f"sqlite:///{old_file}",
                              direction="maximize")
    for key, value in new.user_attrs.items():
        if key == "fuzzydwa":
            value = {k: v for k, v in value.items() if k != "constraint"}
        if key != "settings":
            old.set_user_attr(key, value)
    for t in new.trials:
        attrs = {k: v for k, v in t.user_attrs.items() if k not in ("constraint", "violations")}
        old.add_trial(optuna.trial.create_trial(params=t.params, distributions=t.distributions,
                                                value=t.value, user_attrs=attrs))
    assert old.best_trial.number == 1  # what the previous version picked: the collided one
    old.enqueue_trial({"max_gamma": 0.5})
    with scripted(rule) as ex:
        result = tune(files["train"], options(files, trials=3, resume=True, study=old_file),
                      executor=ex)
    assert result.best_trial == 2  # trial 1's collided_runs attribute keeps it out
    report = (files["out"] / "report.md").read_text()
    assert "| 1 | complete | 0.3375 | 1 | not recorded" in report


def scenario_file(tmp_path, name, dynamic=False):
    data = {"name": name, "map": {"size_m": [6, 6], "resolution_m": 0.1, "border": True},
            "start": {"x": 1, "y": 1}, "goal": {"x": 5, "y": 5}, "time_limit_s": 10}
    if dynamic:
        data["obstacles"] = {"dynamic": [{"shape": "square", "size_m": 0.25, "motion": {
            "type": "back_and_forth", "a": [3, 1], "b": [3, 5], "speed_mps": 0.5}}]}
        data["randomize"] = {"phase_jitter_s": 2.0}
    return write_yaml(tmp_path / f"{name}.yaml", data)


def test_seeds_per_world_follow_the_randomness_of_each_world(tmp_path):
    static = scenario_file(tmp_path, "static")
    moving = scenario_file(tmp_path, "moving", dynamic=True)
    campaign = write_yaml(tmp_path / "c.yaml", {
        "name": "mixed", "seeds": [4], "planners": ["fuzzy-dwa"],
        "sources": [{"type": "scenario", "refs": [static.name, moving.name]}]})

    def seeds(**kw):
        plan = prepare(campaign, TuneOptions(trials=1, **kw))
        out = {}
        for t in plan.train:
            out.setdefault(Path(t.world).stem, []).append(t.seed)
        return out

    # The static world in the ideal world is one run whatever the seed: it keeps its one
    # seed; the moving obstacles' phases follow the seed: two seeds.
    assert seeds() == {"static": [4], "moving": [4, 5]}
    assert seeds(realism="typical") == {"static": [4, 5], "moving": [4, 5]}
    assert seeds(seeds=3) == {"static": [4, 5, 6], "moving": [4, 5, 6]}
    with pytest.raises(Exception, match="--seeds: must be >= 1"):
        seeds(seeds=0)


def test_the_study_remembers_where_it_wrote_and_defaults_to_the_study_name(files, tmp_path,
                                                                         monkeypatch):
    monkeypatch.chdir(tmp_path)
    rule = gamma_rule()
    with scripted(rule) as ex:
        first = tune(files["train"], options(files, out_dir=None, study=Path("tune-x.db")),
                     executor=ex)
    assert first.out_dir == Path("out/tune-x") and (tmp_path / "out/tune-x/best.yaml").exists()
    with scripted(rule) as ex:
        tune(files["train"], options(files, out_dir=Path("elsewhere"), study=Path("s.db"),
                                     seed=3, split=0.5), executor=ex)
    with scripted(rule) as ex:
        again = tune(files["train"], options(files, out_dir=None, study=Path("s.db"), trials=2,
                                             resume=True), executor=ex)
    assert again.out_dir == Path("elsewhere")
    assert again.plan.holdout_label.endswith("(--split 0.5, seed 3)")
    assert (tmp_path / "elsewhere" / "holdout.md").exists()
    assert again.study.trials[0].state == TrialState.COMPLETE
