import dataclasses
import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

optuna = pytest.importorskip("optuna")

from optuna.trial import TrialState  # noqa: E402
from tune_testkit import in_process, tiny_tune_campaign, write_yaml  # noqa: E402

from fuzzydwa.bench.db import ResultsDB  # noqa: E402
from fuzzydwa.bench.runner import plan_runs, run_chunk  # noqa: E402
from fuzzydwa.bench.spec import CampaignError, load_campaign_file  # noqa: E402
from fuzzydwa.fuzzy import FuzzyWeightController  # noqa: E402
from fuzzydwa.planning.presets.fuzzy_dwa import load_controller  # noqa: E402
from fuzzydwa.tune.evaluate import Evaluator, Objective, with_params  # noqa: E402
from fuzzydwa.tune.runner import TuneOptions, prepare, tune  # noqa: E402
from fuzzydwa.tune.space import PARAMETERS  # noqa: E402

optuna.logging.set_verbosity(optuna.logging.WARNING)


def run_tune(campaign, tmp_path, **kw):
    options = TuneOptions(**{"trials": 3, "study": tmp_path / "tune.db",
                             "out_dir": tmp_path / "out", **kw})
    with in_process() as pair:
        return tune(campaign, options, executor=pair)


def load(tmp_path):
    return optuna.load_study(study_name="tiny-tune", storage=f"sqlite:///{tmp_path / 'tune.db'}")


def objective_of(tasks, params, objective="score"):
    """The objective of ``params`` on ``tasks``, computed without the tuner's evaluator."""
    with in_process() as (ex, slots):
        ev = Evaluator(ex, slots, Objective(objective))
        return ev.run(with_params(tasks, "check", "fuzzy-dwa", params))


@pytest.fixture
def campaign(tmp_path):
    return write_yaml(tmp_path / "tiny.yaml", tiny_tune_campaign())


def test_resume_continues_the_same_study(campaign, tmp_path):
    first = run_tune(campaign, tmp_path, trials=2)
    assert first.session.trials == 2
    before = {t.number: (t.value, t.datetime_start) for t in load(tmp_path).trials}
    with pytest.raises(CampaignError, match="--resume"):
        run_tune(campaign, tmp_path, trials=3)
    again = run_tune(campaign, tmp_path, trials=3, resume=True)
    assert again.session.trials == 1
    trials = load(tmp_path).trials
    assert [t.number for t in trials] == [0, 1, 2]
    assert all(t.state == TrialState.COMPLETE for t in trials)
    for n, (value, start) in before.items():  # kept, not run again
        assert (trials[n].value, trials[n].datetime_start) == (value, start)
    params = [json.dumps(t.params, sort_keys=True) for t in trials]
    assert len(set(params)) == 3
    assert trials[0].user_attrs["paper"] is True
    # Resuming a finished study runs nothing and rewrites the outputs.
    assert run_tune(campaign, tmp_path, trials=3, resume=True).session.trials == 0


def test_a_study_of_other_settings_is_refused(campaign, tmp_path):
    run_tune(campaign, tmp_path, trials=1)
    with pytest.raises(CampaignError, match="different objective"):
        run_tune(campaign, tmp_path, trials=2, resume=True, objective="success")
    other = write_yaml(tmp_path / "other.yaml", tiny_tune_campaign(worlds=[0, 1, 2]))
    with pytest.raises(CampaignError, match="different set of training runs"):
        run_tune(other, tmp_path, trials=2, resume=True)
    renamed = write_yaml(tmp_path / "renamed.yaml", tiny_tune_campaign(name="renamed"))
    with pytest.raises(CampaignError, match="study of another campaign"):
        run_tune(renamed, tmp_path, trials=2, resume=True)
    bench_db = tmp_path / "results.sqlite"
    with ResultsDB(bench_db):
        pass
    with pytest.raises(CampaignError, match="not an Optuna study file"):
        run_tune(campaign, tmp_path, trials=1, study=bench_db)


def test_best_yaml_reproduces_the_best_trial(campaign, tmp_path):
    result = run_tune(campaign, tmp_path, trials=3, sampler="random", seed=2, seeds=1)
    study = load(tmp_path)
    assert result.best_trial == study.best_trial.number != 0, "pick a seed where tuning helps"
    best_yaml = tmp_path / "out" / "best.yaml"
    ctrl, settings = load_controller(best_yaml)
    assert FuzzyWeightController.from_yaml(best_yaml) == ctrl
    assert settings["max_gamma"] == pytest.approx(study.best_params["max_gamma"])
    assert settings["terms"]["sectors"] == study.best_params["terms.sectors"]
    tasks = prepare(campaign, TuneOptions(trials=1, seeds=1)).train
    again = objective_of(tasks, {"controller": str(best_yaml)})
    assert again.objective == study.best_value
    paper = objective_of(tasks, {})  # the planner's defaults: trial 0 was the paper's planner
    assert paper.objective == study.trials[0].value < study.best_value
    # A campaign naming the file (relative to itself) runs the same controller.
    data = tiny_tune_campaign()
    data["planners"] = [{"name": "fuzzy-dwa", "params": {"controller": "out/best.yaml"}}]
    c = load_campaign_file(write_yaml(tmp_path / "with-best.yaml", data))
    recs = run_chunk(plan_runs(c))
    ev = Objective("score")
    with in_process() as (ex, slots):
        e = Evaluator(ex, slots, ev)
        values = [ev.value(r, lambda t=t: e.reference_time(t)) for r, t in zip(recs, tasks,
                                                                              strict=True)]
    assert sum(values) / len(values) == pytest.approx(study.best_value, abs=1e-12)
    report = (tmp_path / "out" / "report.md").read_text()
    assert f"best collision-free: trial #{result.best_trial}" in report and "history.png" in report
    for png in ("history.png", "importance.png", "membership.png"):
        assert (tmp_path / "out" / png).stat().st_size > 1000


def test_holdout_report_compares_both_controllers_with_intervals(tmp_path):
    campaign = write_yaml(tmp_path / "tiny.yaml", tiny_tune_campaign(worlds=3, seeds=[0, 1]))
    result = run_tune(campaign, tmp_path, trials=3, split=0.34, sampler="random", seed=2)
    plan = result.plan
    assert len(plan.train) == 4 and len(plan.holdout) == 2
    assert not {(t.world, t.seed) for t in plan.train} & {(t.world, t.seed) for t in plan.holdout}
    h = json.loads((tmp_path / "out" / "holdout.json").read_text())
    assert h["runs"] == 2 and h["worlds"] == 1
    obj = next(r for r in h["rows"] if r["metric"] == "objective (score)")
    for side in ("paper", "tuned", "diff"):
        iv = obj[side]
        assert iv["low"] <= iv["estimate"] <= iv["high"] and iv["n"] == 2
    # The "paper" column is the planner's defaults on the held-out runs, measured apart.
    paper = objective_of(plan.holdout, {})
    tuned = objective_of(plan.holdout, {"controller": str(tmp_path / "out" / "best.yaml")})
    assert obj["paper"]["estimate"] == pytest.approx(paper.objective, abs=1e-12)
    assert obj["diff"]["estimate"] == pytest.approx(tuned.objective - paper.objective, abs=1e-12)
    md = (tmp_path / "out" / "holdout.md").read_text()
    assert "| metric | paper | tuned | tuned − paper [95 % CI] | verdict |" in md
    assert "| objective (score) |" in md and "| success |" in md
    with ResultsDB(tmp_path / "out" / "holdout.sqlite") as db:
        rows = db.rows()
    assert sorted({r["planner"] for r in rows}) == ["paper", "tuned"] and len(rows) == 4


def test_a_holdout_campaign_must_not_share_worlds(tmp_path):
    train = write_yaml(tmp_path / "train.yaml", tiny_tune_campaign(worlds=[0, 1]))
    overlap = write_yaml(tmp_path / "bad.yaml", tiny_tune_campaign("held", worlds=[1, 2]))
    with pytest.raises(CampaignError, match="1 of its worlds are training worlds too"):
        prepare(train, TuneOptions(trials=1, holdout=overlap))
    ok = write_yaml(tmp_path / "ok.yaml", tiny_tune_campaign("held", worlds=[2, 3]))
    plan = prepare(train, TuneOptions(trials=1, holdout=ok))
    # A random world's seed moves its start and goal: two seeds each by default.
    assert [(t.world, t.seed) for t in plan.holdout] == [
        ("random-002", 0), ("random-002", 1), ("random-003", 0), ("random-003", 1)]


def test_the_shipped_barn_campaigns_are_disjoint(tmp_path):
    repo = Path(__file__).resolve().parents[2]
    barn = repo.parent / "shared" / "data" / "barn"
    if not barn.is_dir():
        pytest.skip(f"shared BARN worlds not found at {barn}")
    train = repo / "examples" / "campaigns" / "tune-barn.yaml"
    plan = prepare(train, TuneOptions(trials=1, holdout=train.with_name("tune-barn-holdout.yaml")))
    assert len(plan.train) == len(plan.holdout) == 75
    # The same BARN world named from another folder, by an absolute path, is still caught.
    other = {"name": "other", "planners": ["fuzzy-dwa"],
             "sources": [{"type": "barn", "dir": str(barn), "worlds": [8, 10]}]}
    with pytest.raises(CampaignError, match="1 of its worlds are training worlds too"):
        prepare(train, TuneOptions(trials=1, holdout=write_yaml(tmp_path / "o.yaml", other)))


def test_intermediate_values_are_running_means_over_worlds_and_stop_early(campaign):
    tasks = prepare(write_yaml(campaign.parent / "four.yaml", tiny_tune_campaign(worlds=4)),
                    TuneOptions(trials=1, seeds=1)).train
    full = objective_of(tasks, {})
    steps = []
    submitted = []
    with in_process() as (ex, slots):
        ev = Evaluator(ex, slots, Objective("score"))
        real_submit = ex.submit

        def counting_submit(fn, chunk):
            submitted.extend(chunk)
            return real_submit(fn, chunk)

        ex.submit = counting_submit  # type: ignore[method-assign]
        ev.run(with_params(tasks, "x", "fuzzy-dwa", {}),
               lambda k, v: steps.append((k, v)) or False)
        assert [k for k, _ in steps] == [1, 2, 3, 4]
        for k, v in steps:
            assert v == pytest.approx(sum(full.values[:k]) / k)
        submitted.clear()
        ev.max_chunk = 1  # one run per chunk, two chunks in flight
        stopped = ev.run(with_params(tasks, "y", "fuzzy-dwa", {}), lambda k, v: True)
    assert not stopped.complete and stopped.runs <= 1
    assert len(submitted) <= 3 < len(tasks)  # the rest was never sent


def test_the_success_objective_charges_collisions():
    rec = dataclasses.make_dataclass("R", ["status", "metrics"])
    ob = Objective("success", collision_penalty=0.5)
    assert ob.value(rec("ok", {"success": True, "collisions": 0}), lambda: 1.0) == 1.0
    assert ob.value(rec("ok", {"success": False, "collisions": 2}), lambda: 1.0) == -0.5
    assert ob.value(rec("ok", {"success": False, "collisions": 0}), lambda: 1.0) == 0.0
    assert ob.value(rec("error", {}), lambda: 1.0) == 0.0
    score = Objective("score")
    # Without a BARN score: t_ref / clip(t, 2 t_ref, 8 t_ref) with the straight-line t_ref.
    assert score.value(rec("ok", {"success": True, "time_s": 5.0}), lambda: 2.0) == 0.4
    assert score.value(rec("ok", {"success": True, "time_s": 1.0}), lambda: 2.0) == 0.5
    assert score.value(rec("ok", {"success": True, "time_s": 30.0}), lambda: 2.0) == 0.125
    assert score.value(rec("ok", {"success": False, "time_s": 5.0}), lambda: 2.0) == 0.0
    assert score.value(rec("ok", {"success": True, "barn_score": 0.3}), lambda: math.nan) == 0.3


# Runs the real CLI in a child process whose second trial evaluation announces itself (a
# marker file) and then hangs, so the test kills it mid-trial at a known point instead of
# racing a fast study with polling.
_HANG_IN_SECOND_TRIAL = """
import sys, time
from pathlib import Path
from fuzzydwa.tune import evaluate
marker = Path(sys.argv[1])
real_run = evaluate.Evaluator.run
calls = [0]
def run(self, tasks, on_step=None):
    calls[0] += 1
    if calls[0] == 2:
        marker.write_text("evaluating")
        time.sleep(600)
    return real_run(self, tasks, on_step)
evaluate.Evaluator.run = run
from fuzzydwa.cli import main
main(sys.argv[2:])
"""


def test_a_killed_study_resumes_without_losing_or_repeating_a_trial(tmp_path):
    campaign = write_yaml(tmp_path / "tiny.yaml",
                          tiny_tune_campaign(worlds=3, seeds=[0, 1]))
    db = tmp_path / "tune.db"
    marker = tmp_path / "second-trial-started"
    args = [sys.executable, "-c", _HANG_IN_SECOND_TRIAL, str(marker),
            "tune", str(campaign), "--trials", "3", "--study", str(db),
            "--workers", "1", "--out", str(tmp_path / "out"), "--no-progress"]
    proc = subprocess.Popen(args, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    killed_running = None
    try:
        deadline = time.time() + 120
        while time.time() < deadline and proc.poll() is None and not marker.exists():
            time.sleep(0.05)
        if marker.exists():
            running = [t for t in load(tmp_path).get_trials(deepcopy=False)
                       if t.state == TrialState.RUNNING]
            assert len(running) == 1 and len(running[0].params) == len(PARAMETERS)
            killed_running = running[0]
            os.killpg(proc.pid, signal.SIGKILL)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert killed_running is not None, "the second trial never started"
    done_before = {t.number: t.value for t in load(tmp_path).trials
                   if t.state == TrialState.COMPLETE}
    assert list(done_before) == [0]  # the first trial finished before the kill
    assert run_tune(campaign, tmp_path, trials=3, resume=True).session.trials >= 1
    trials = load(tmp_path).trials
    finished = [t for t in trials if t.state in (TrialState.COMPLETE, TrialState.PRUNED)]
    assert len(finished) == 3
    for n, value in done_before.items():
        assert trials[n].value == value and trials[n].state == TrialState.COMPLETE
    params = [json.dumps(t.params, sort_keys=True) for t in finished]
    assert len(set(params)) == 3  # nothing ran twice
    killed = trials[killed_running.number]
    assert killed.state == TrialState.FAIL
    retries = [t for t in finished if t.user_attrs.get("retry_of") == killed.number]
    assert len(retries) == 1 and retries[0].params == killed.params
