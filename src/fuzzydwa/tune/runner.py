"""``fuzzydwa tune``: an Optuna study over the search space, trials run on the campaign executor.

One process drives the study (the sampler, the pruner, the study file); the runs of each trial go
to local worker processes or a Dask cluster, exactly as ``fuzzydwa bench`` sends them
(:mod:`fuzzydwa.tune.evaluate`). The choices:

* **Storage**: Optuna's RDB storage in a SQLite file (``--study tune.db``), one study per file,
  named after the training campaign. Every trial state and intermediate value is committed as
  it happens, so a killed study loses at most the trial it was running. The study records what
  it was trained on (campaign name, the hash of its runs, planner, base parameters, objective,
  search space, constraint); ``--resume`` with anything else is refused, and a file that holds a
  study is never reused without ``--resume``. It also records the settings it was made with
  (output folder, holdout or split, seed, seeds, realism, margin), which ``--resume`` uses for
  whatever is not given again (:func:`resolve_options`): a resumed study writes where it first
  wrote and reruns its holdout comparison. Without ``--out`` a new study writes to
  ``out/STUDY``, the study file's name without its suffix.
* **Resume**: a trial left ``RUNNING`` by a killed process is marked ``FAIL`` and its
  parameters are queued again, so it is run once more from scratch; complete and pruned trials
  are kept as they are. ``--trials N`` is the number of finished (complete or pruned) trials
  the study should hold: resuming a study of 60 with ``--trials 100`` runs 40 more. Only one
  process may drive a study at a time.
* **Sampler**: TPE (``--sampler tpe``, the default) or random, seeded with ``--seed`` plus the
  number of trials already in the study, so a resumed study does not replay the proposals of
  its first session.
* **Trial 0** is the paper's planner (the space's paper values, queued when the study is
  created): the baseline every tuned trial is compared with, on the same runs.
* **Collisions are a constraint** (:class:`~fuzzydwa.tune.evaluate.Constraint`): a trial with
  a collision on any training run (or, with ``--min-clearance``, a pass closer than the margin)
  is infeasible. The count is stored on the trial (user attribute ``constraint``; with Optuna
  5 also ``Trial.set_constraint``, Optuna 4 gets TPE's ``constraints_func``), so TPE learns
  the boundary, and :func:`best_feasible` never picks such a trial, whatever it scores.
* **Seeds**: where the seed changes a world's run (moving obstacles, realism other than ideal,
  seeded starts) the world runs at least two seeds unless ``--seeds`` says how many
  (:func:`fuzzydwa.tune.evaluate.with_seeds`); the objective averages over them and a
  collision on any one makes the trial infeasible.
* **Pruning**: each trial reports, after every world (its seeds together, worlds in campaign
  order), the mean objective over the worlds done so far; Optuna's median pruner stops a trial
  whose running mean is below the median of earlier trials at the same point (after 5 finished
  trials, and never before a quarter of the worlds are in). ``--pruner none`` turns it off.
* **Discipline**: ``--holdout CAMPAIGN.yaml`` (worlds disjoint from the training ones, checked)
  or ``--split F`` (a seeded share ``F`` of the campaign's worlds held out of training). After
  the study the paper's and the best controller run on the held-out worlds, and the report
  gives both side by side with paired-bootstrap 95 % intervals on the difference
  (:func:`fuzzydwa.study.stats.bootstrap_paired_difference`), collisions first. A tuned
  controller that collides on a held-out run where the paper's does not is reported as NOT
  better (``best.yaml`` is written all the same, with a warning in its header); when the best
  trial is the paper's own the holdout runs once and the report says nothing better was found.

Outputs (``--out DIR``): ``best.yaml`` (the best feasible trial's controller with its ``planner:``
section, loadable by ``fuzzy-dwa``), ``report.md`` with ``history.png``, ``importance.png``
and ``membership.png``, ``study.json``, and with a holdout ``holdout.md``, ``holdout.json`` and
``holdout.sqlite`` (a results database for ``fuzzydwa report``).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import json
import logging
import math
import os
import sqlite3
import time
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import optuna
import yaml
from optuna.trial import TrialState

import fuzzydwa
from fuzzydwa.bench.db import ResultsDB
from fuzzydwa.bench.runner import RunTask, open_executor, plan_runs
from fuzzydwa.bench.spec import (
    Campaign,
    CampaignError,
    PlannerEntry,
    load_campaign_file,
)
from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.errors import ConfigError, PlannerError
from fuzzydwa.names import stable_hash
from fuzzydwa.planning.presets.factory import make_planner
from fuzzydwa.study.records import RunRecord
from fuzzydwa.study.stats import bootstrap_mean, bootstrap_paired_difference
from fuzzydwa.tune.evaluate import (
    Constraint,
    Evaluator,
    Objective,
    Summary,
    run_label,
    with_params,
    with_seeds,
    world_key,
)
from fuzzydwa.tune.session import (
    HoldoutReport,
    HoldoutRow,
    Session,
    TuneOptions,
    TunePlan,
    TuneResult,
)
from fuzzydwa.tune.space import TUNABLES, SearchSpace, Value, paper_values
from fuzzydwa.tune.trials import (
    best_feasible,
    finished_trials,
    infeasible_trials,
    is_infeasible,
    violation,
)

__all__ = [
    "TUNABLE_PLANNERS",
    "TuneOptions",
    "TunePlan",
    "HoldoutRow",
    "HoldoutReport",
    "TuneResult",
    "prepare",
    "open_study",
    "resolve_options",
    "tune",
    "paper_values",
    "violation",
    "best_feasible",
    "infeasible_trials",
    "finished_trials",
]

log = logging.getLogger(__name__)

TUNABLE_PLANNERS: tuple[str, ...] = tuple(TUNABLES)
"""Planners with a search space (:data:`fuzzydwa.tune.space.TUNABLES`)."""

Echo = Callable[[str], None]


def _single_planner(campaign: Campaign, planner: str, params: dict[str, Any]) -> Campaign:
    spec = campaign.spec.model_copy(update={"planners": [PlannerEntry(name=planner,
                                                                       params=params)]})
    return dataclasses.replace(campaign, spec=spec)


def _base_params(campaign: Campaign, planner: str) -> dict[str, Any]:
    spec = campaign.spec
    for v in spec.variants():
        if v.name == planner:
            params = dict(v.params)
            break
    else:
        params = {"recovery": dict(spec.recovery)} if spec.recovery else {}
    keys = TUNABLES[planner].keys
    dropped = sorted(k for k in params if k in keys)
    if dropped:
        log.warning("the campaign's %s parameters %s are replaced by each trial's", planner,
                    ", ".join(dropped))
    return {k: v for k, v in params.items() if k not in keys}


def _split(tasks: list[RunTask], fraction: float, seed: int
           ) -> tuple[list[RunTask], list[RunTask]]:
    worlds = list(dict.fromkeys((t.source_hash, t.world) for t in tasks))
    if len(worlds) < 2:
        raise CampaignError(f"--split needs a campaign of at least two worlds, it has "
                            f"{len(worlds)}", "--split")
    n_hold = min(len(worlds) - 1, max(1, round(fraction * len(worlds))))
    order = np.random.default_rng(seed).permutation(len(worlds))
    held = {worlds[i] for i in order[:n_hold]}
    train = [t for t in tasks if (t.source_hash, t.world) not in held]
    hold = [t for t in tasks if (t.source_hash, t.world) in held]
    return train, hold


def prepare(campaign_file: Path, options: TuneOptions) -> TunePlan:
    """Validate the inputs and list the training and holdout runs.

    Raises:
        ConfigError: bad numbers (``--trials``, ``--split``), a bad space file.
        CampaignError: a missing or invalid campaign file, overlapping holdout worlds.
        PlannerError: an unknown planner, or one without a search space.
    """
    if options.trials < 1:
        raise ConfigError(f"must be >= 1, got {options.trials}", "--trials")
    if options.split is not None and options.holdout is not None:
        raise ConfigError("give --holdout or --split, not both", "--split")
    if options.split is not None and not 0 < options.split < 1:
        raise ConfigError(f"must be a fraction in (0, 1), got {options.split}", "--split")
    if options.sampler not in ("tpe", "random"):
        raise ConfigError(f"must be tpe or random, got '{options.sampler}'", "--sampler")
    if options.pruner not in ("median", "none"):
        raise ConfigError(f"must be median or none, got '{options.pruner}'", "--pruner")
    objective = Objective(options.objective, options.collision_penalty)
    constraint = Constraint(options.min_clearance or 0.0)
    if options.seeds is not None and options.seeds < 1:
        raise ConfigError(f"must be >= 1, got {options.seeds}", "--seeds")
    seed = _seed(options)
    try:
        make_planner(options.planner, RobotConfig(), WindowConfig())  # unknown: a suggestion
    except PlannerError as exc:
        raise PlannerError(exc.message, "--planner") from None
    if options.planner not in TUNABLE_PLANNERS:
        raise PlannerError(f"no search space for '{options.planner}' (tunable: "
                           f"{', '.join(TUNABLE_PLANNERS)})", "--planner")
    space = (SearchSpace.from_file(options.space, options.planner) if options.space
             else SearchSpace.default(options.planner))
    campaign = load_campaign_file(campaign_file).with_realism(options.realism)
    base = _base_params(campaign, options.planner)
    tasks = with_seeds(plan_runs(_single_planner(campaign, options.planner, base)),
                       options.seeds)
    tasks = with_params(tasks, "base", options.planner, base)
    holdout: list[RunTask] = []
    h_campaign: Campaign | None = None
    label = ""
    if options.split is not None:
        tasks, holdout = _split(tasks, options.split, seed)
        h_campaign = campaign
        label = (f"{len({(t.source_hash, t.world) for t in holdout})} worlds of {campaign.name} "
                 f"held out (--split {options.split:g}, seed {seed})")
    elif options.holdout is not None:
        h_campaign = load_campaign_file(options.holdout).with_realism(options.realism)
        holdout = with_params(
            with_seeds(plan_runs(_single_planner(h_campaign, options.planner, base)),
                       options.seeds), "base", options.planner, base)
        train_worlds = {world_key(t) for t in tasks}
        shared = [t.world for t in holdout if world_key(t) in train_worlds]
        if shared:
            n = len(set(shared))
            raise CampaignError(f"{n} of its worlds are training worlds too (e.g. {shared[0]}); "
                                f"a holdout must not share worlds with {campaign.source}",
                                str(options.holdout))
        label = f"campaign {h_campaign.name} ({options.holdout})"
    identity = {
        "campaign": campaign.name,
        "runs": stable_hash(sorted([t.source_hash, t.world, t.seed] for t in tasks)),
        "planner": options.planner,
        "base_params": stable_hash(base),
        "objective": objective.name,
        "collision_penalty": objective.collision_penalty,
        "space": space.key,
        "constraint": constraint.key,
    }
    return TunePlan(campaign, options.planner, base, tasks, holdout, h_campaign, label, space,
                    objective, identity, constraint)


def _seed(options: TuneOptions) -> int:
    return 0 if options.seed is None else options.seed


# ------------------------------------------------------------------------------------------
# The study file
# ------------------------------------------------------------------------------------------
_IDENTITY_WORDS = {
    "campaign": "campaign", "runs": "set of training runs (worlds, seeds, settings)",
    "planner": "planner", "base_params": "set of planner parameters", "objective": "objective",
    "collision_penalty": "collision penalty", "space": "search space",
    "constraint": "constraint",
}
_IDENTITY_DEFAULTS = {"constraint": Constraint().key}
"""What a study made before a key existed had: a study without ``constraint`` is checked against
collisions only, which its trials' ``collided_runs`` attribute records (:func:`violation`)."""


def _check_file(path: Path) -> None:
    if not path.exists() or path.stat().st_size == 0:
        return
    try:
        con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
        try:
            tables = {r[0] for r in con.execute(
                "SELECT name FROM sqlite_master WHERE type = 'table'")}
        finally:
            con.close()
    except sqlite3.DatabaseError as exc:
        raise CampaignError(f"not a study file (SQLite: {exc})", str(path)) from None
    if tables and "studies" not in tables:
        raise CampaignError(f"not an Optuna study file (it holds the tables "
                            f"{', '.join(sorted(tables))}); use another --study", str(path))


def _storage(path: Path) -> optuna.storages.RDBStorage:
    _check_file(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    try:
        return optuna.storages.RDBStorage(f"sqlite:///{path.resolve()}")
    except Exception as exc:  # sqlalchemy/alembic: a damaged or foreign file
        raise CampaignError(f"cannot open the study file: {type(exc).__name__}: {exc}",
                            str(path)) from None


def _relative(path: Path, study: Path) -> str:
    """``path`` as stored with a study: relative to the study file's folder."""
    return os.path.relpath(path.resolve(), study.resolve().parent)


def _from_study(stored: str, study: Path) -> Path:
    return Path(os.path.normpath(study.parent / stored))


def resolve_options(options: TuneOptions) -> TuneOptions:
    """``options`` with what was not given filled in.

    On ``--resume`` from the settings the study's first run stored (``settings`` user
    attribute): its output folder, holdout or split, sampler and split seed, seeds per world,
    realism and clearance margin; the holdout only when neither ``--holdout`` nor ``--split``
    is given. Otherwise (and for a study stored before these settings were) the defaults:
    ``out/STUDY`` (the study file's name without its suffix: ``--study tune-barn.db`` writes to
    ``out/tune-barn``), seed 0, no margin.

    Raises:
        CampaignError: the study file is no study file.
    """
    stored: dict[str, Any] = {}
    if options.resume and options.study.exists() and options.study.stat().st_size:
        storage = _storage(options.study)
        names = optuna.get_all_study_names(storage)
        if names:
            study = optuna.load_study(study_name=names[0], storage=storage)
            stored = dict(study.user_attrs.get("settings") or {})
    changes: dict[str, Any] = {}
    if options.out_dir is None:
        changes["out_dir"] = (_from_study(stored["out"], options.study) if "out" in stored
                              else Path("out") / options.study.stem)
    if options.holdout is None and options.split is None:
        if stored.get("holdout") is not None:
            changes["holdout"] = _from_study(stored["holdout"], options.study)
        elif stored.get("split") is not None:
            changes["split"] = float(stored["split"])
    for key, default in (("seed", 0), ("seeds", None), ("realism", None),
                         ("min_clearance", 0.0)):
        if getattr(options, key) is None:
            changes[key] = stored[key] if stored.get(key) is not None else default
    return dataclasses.replace(options, **changes)


def _settings(options: TuneOptions) -> dict[str, Any]:
    """What :func:`resolve_options` gives a resumed study back (JSON-ready)."""
    assert options.out_dir is not None
    return {"out": _relative(options.out_dir, options.study),
            "holdout": (_relative(options.holdout, options.study)
                        if options.holdout is not None else None),
            "split": options.split, "seed": _seed(options), "seeds": options.seeds,
            "realism": options.realism, "min_clearance": options.min_clearance or 0.0}


def open_study(plan: TunePlan, options: TuneOptions) -> tuple[optuna.Study, bool]:
    """Create the study, or load it for ``--resume``; True when it was created.

    Raises:
        CampaignError: the file holds a study and ``--resume`` is not given, or it holds a study
            of another campaign (or objective, planner, search space...), or is no study file.
    """
    path = options.study
    storage = _storage(path)
    names = optuna.get_all_study_names(storage)
    name = plan.campaign.name
    if names and not options.resume:
        n = len(optuna.load_study(study_name=names[0], storage=storage).trials)
        raise CampaignError(f"already holds study '{names[0]}' ({n} trials): pass --resume to "
                            f"continue it, or use another --study", str(path))
    if names:
        if name not in names:
            raise CampaignError(f"holds a study of another campaign ('{names[0]}', not "
                                f"'{name}'); use another --study", str(path))
        study = optuna.load_study(study_name=name, storage=storage)
        stored = study.user_attrs.get("fuzzydwa", {})
        for key, value in plan.identity.items():
            if stored.get(key, _IDENTITY_DEFAULTS.get(key)) != value:
                what = _IDENTITY_WORDS.get(key, key)
                shown = "" if key in ("runs", "base_params", "space") else \
                    f" ({stored.get(key)!r}; now {value!r})"
                raise CampaignError(f"its study '{name}' was run with a different {what}{shown}; "
                                    f"resume with the same settings, or use another --study",
                                    str(path))
        _requeue_stale(study, storage)
        created = False
    else:
        study = optuna.create_study(storage=storage, study_name=name, direction="maximize")
        study.set_user_attr("fuzzydwa", plan.identity)
        study.set_user_attr("space", plan.space.describe())
        study.set_user_attr("package_version", fuzzydwa.__version__)
        paper = _paper_trial_params(plan.space)
        study.enqueue_trial(paper, user_attrs={"paper": True})
        created = True
    if options.out_dir is not None and "settings" not in study.user_attrs:
        # What the study was made with; a resume that gives another --out or --holdout uses
        # it once (a second check, such as another holdout) and leaves these as they are.
        study.set_user_attr("settings", _settings(options))
    offset = len(study.trials)
    seed = _seed(options) + offset
    if options.sampler == "tpe":
        # Optuna 5 reads the constraint the objective sets (Trial.set_constraint) and
        # deprecates constraints_func; Optuna 4 needs constraints_func.
        study.sampler = optuna.samplers.TPESampler(
            seed=seed, constraints_func=None if _SET_CONSTRAINT else _constraints_of)
    else:
        study.sampler = optuna.samplers.RandomSampler(seed=seed)
    if options.pruner == "median":
        study.pruner = optuna.pruners.MedianPruner(
            n_startup_trials=5, n_warmup_steps=max(1, math.ceil(plan.n_worlds / 4)))
    else:
        study.pruner = optuna.pruners.NopPruner()
    return study, created


def _paper_trial_params(space: SearchSpace) -> dict[str, Value]:
    """The searched parameters at the paper's values (those a narrowed range still holds)."""
    out: dict[str, Value] = {}
    for p in space.searched:
        if p.kind == "categorical" or p.low <= float(p.paper) <= p.high:
            out[p.name] = p.paper
    return out


def _requeue_stale(study: optuna.Study, storage: optuna.storages.BaseStorage) -> None:
    """Fail the trials a killed process left running and queue their parameters again."""
    for t in study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)):
        # FrozenTrial keeps the storage id privately; the storage API takes that id.
        storage.set_trial_state_values(t._trial_id, TrialState.FAIL)
        attrs: dict[str, Any] = {"retry_of": t.number}
        if t.user_attrs.get("paper"):
            attrs["paper"] = True
        study.enqueue_trial(dict(t.params), user_attrs=attrs)
        log.warning("trial %d was left running by a killed process; it runs again", t.number)


# ------------------------------------------------------------------------------------------
# Running trials
# ------------------------------------------------------------------------------------------
def _objective(plan: TunePlan, study: optuna.Study, evaluator: Evaluator
               ) -> Callable[[optuna.Trial], float]:
    prune = not isinstance(study.pruner, optuna.pruners.NopPruner)

    def objective(trial: optuna.Trial) -> float:
        values = plan.space.suggest(trial)
        params = {**plan.base_params, **plan.space.planner_params(values)}
        tasks = with_params(plan.train, f"trial-{trial.number}", plan.planner, params)
        reached = [0]

        def step(k: int, value: float) -> bool:
            reached[0] = k
            trial.report(value, k)
            return prune and trial.should_prune()

        try:
            summary = evaluator.run(tasks, step)
        except BaseException:
            # Not this trial's fault (a lost chunk, Ctrl-C): queue its parameters again.
            attrs: dict[str, Any] = {"retry_of": trial.number}
            if trial.user_attrs.get("paper"):
                attrs["paper"] = True
            study.enqueue_trial(dict(trial.params), user_attrs=attrs)
            raise
        for k, v in summary.attrs().items():
            trial.set_user_attr(k, v)
        _set_constraint(trial, summary, plan.constraint)
        if not summary.complete:
            trial.set_user_attr("pruned_after_worlds", reached[0])
            raise optuna.TrialPruned()
        return summary.objective

    return objective


_MAX_LISTED = 20
"""Violating runs a trial lists by name (the count is always kept)."""
_SET_CONSTRAINT = hasattr(optuna.trial.Trial, "set_constraint")
_CONSTRAINT_NAME = "violating_runs"
"""The constraint's name in Optuna 5 (``FrozenTrial.constraints``)."""


def _set_constraint(trial: optuna.Trial, summary: Summary, constraint: Constraint) -> None:
    """Record the trial's constraint value: its runs that break ``constraint`` (> 0: infeasible).

    Stored as the user attribute ``constraint`` (a one-value list, the form ``constraints_func``
    returns; :func:`violation` reads it) and, with Optuna 5, as the trial's constraint
    (``set_constraint``), which TPE and ``Study.best_trial`` read. A pruned trial gets it too,
    for the runs it did: TPE then ranks it with the infeasible ones.
    """
    bad = summary.violations(constraint)
    trial.set_user_attr("constraint", [float(len(bad))])
    trial.set_user_attr("violations", [_violation_label(r) for r in bad[:_MAX_LISTED]])
    if _SET_CONSTRAINT:
        trial.set_constraint(_CONSTRAINT_NAME, float(len(bad)))


def _violation_label(rec: RunRecord) -> str:
    """``world (seed s): 2 collisions``, or the clearance of a run that only came too close."""
    n = int(rec.metrics.get("collisions") or 0)
    if n:
        return f"{run_label(rec)}: {n} collision{'s' if n != 1 else ''}"
    return f"{run_label(rec)}: clearance {float(rec.metrics['min_clearance_m']):.3f} m"


def _constraints_of(trial: optuna.trial.FrozenTrial) -> list[float]:
    """``constraints_func`` of Optuna 4's TPE (the value :func:`_set_constraint` stored)."""
    value = violation(trial)
    return [1.0 if value is None else value]


def _violation_text(trial: optuna.trial.FrozenTrial) -> str:
    n = violation(trial)
    if n is None:
        return "feasibility unknown"
    listed = [str(v) for v in trial.user_attrs.get("violations", [])]
    more = int(n) - len(listed)
    names = "; ".join(listed) + (f"; {more} more" if listed and more > 0 else "")
    return f"{int(n)} run{'s' if n != 1 else ''}" + (f": {names}" if names else "")


def _trial_line(trial: optuna.trial.FrozenTrial, study: optuna.Study, n_worlds: int,
                done: int, total: int) -> str:
    tag = " (paper)" if trial.user_attrs.get("paper") else ""
    if trial.state == TrialState.PRUNED:
        what = f"pruned after {trial.user_attrs.get('pruned_after_worlds', '?')}/{n_worlds} " \
               f"worlds"
    else:
        what = f"{trial.value:.4f}, success {trial.user_attrs.get('success_rate', math.nan):.0%}" \
               f", collisions {trial.user_attrs.get('collisions', 0)}"
    if is_infeasible(trial):
        what += f"; INFEASIBLE: {_violation_text(trial)}"
    best_t = best_feasible(study)
    best = (f"best {best_t.value:.4f} (#{best_t.number})" if best_t is not None
            else "no feasible complete trial yet")
    secs = (trial.duration.total_seconds() if trial.duration is not None else math.nan)
    return f"trial {trial.number}{tag} [{done}/{total}]: {what}; {best}; {secs:.1f} s"


def run_trials(plan: TunePlan, study: optuna.Study, evaluator: Evaluator, trials: int,
               echo: Echo | None = None) -> Session:
    """Run trials until the study holds ``trials`` finished (complete or pruned) ones."""
    session = Session(slots=evaluator.slots)
    remaining = trials - len(finished_trials(study))
    if remaining <= 0:
        return session
    t0 = time.perf_counter()

    def callback(st: optuna.Study, trial: optuna.trial.FrozenTrial) -> None:
        session.trials += 1
        session.wall_s = time.perf_counter() - t0
        if echo is not None:
            echo(_trial_line(trial, st, plan.n_worlds, len(finished_trials(st)), trials))

    study.optimize(_objective(plan, study, evaluator), n_trials=remaining, callbacks=[callback],
                   gc_after_trial=False, show_progress_bar=False)
    session.wall_s = time.perf_counter() - t0
    return session


# ------------------------------------------------------------------------------------------
# Holdout
# ------------------------------------------------------------------------------------------
def evaluate_holdout(plan: TunePlan, evaluator: Evaluator, best: dict[str, Value], *,
                     n_boot: int = 2000, seed: int = 0
                     ) -> tuple[HoldoutReport, Summary, Summary]:
    """Run the paper's and the ``best`` controller on the holdout runs and compare them.

    When ``best`` is the paper's controller it runs once (the simulator is deterministic:
    the second column would be the same runs) and the report says nothing better was found.
    """
    paper_p = {**plan.base_params, **plan.space.planner_params(plan.space.default_values())}
    best_p = {**plan.base_params, **plan.space.planner_params(best)}
    same = stable_hash(paper_p) == stable_hash(best_p)
    a = with_params(plan.holdout, "paper", plan.planner, paper_p)
    b = with_params(plan.holdout, "tuned", plan.planner, best_p)
    both = evaluator.run(a if same else a + b)
    n = len(a)
    paper = Summary(math.fsum(both.values[:n]) / n, both.values[:n], both.records[:n])
    if same:
        tuned = Summary(paper.objective, paper.values,
                        tuple(dataclasses.replace(r, planner="tuned") for r in paper.records))
    else:
        tuned = Summary(math.fsum(both.values[n:]) / n, both.values[n:], both.records[n:])
    score = Objective("score")
    constraint = plan.constraint

    def col(s: Summary, what: str) -> np.ndarray:
        out = []
        for task, rec, value in zip(plan.holdout, s.records, s.values, strict=True):
            m = rec.metrics if rec.status == "ok" else {}
            if what == "objective":
                out.append(value)
            elif what == "score":
                out.append(score.value(rec, functools.partial(evaluator.reference_time, task)))
            elif what == "success":
                out.append(float(bool(m.get("success"))))
            elif what == "collided":
                out.append(float(int(m.get("collisions") or 0) > 0))
            elif what == "violating":
                out.append(float(constraint.violates(rec)))
            elif what == "collisions":
                out.append(float(m.get("collisions") or 0))
            elif what == "clearance":
                c = m.get("min_clearance_m")
                out.append(float(c) if c is not None else math.nan)
            else:
                out.append(float(m["time_s"]) if m.get("success") else math.nan)
        return np.asarray(out, dtype=float)

    # Collisions first: a tuned controller is no better for a score bought with one.
    metrics: list[tuple[str, str, bool]] = [("collided runs", "collided", False),
                                            ("collisions per run", "collisions", False)]
    if constraint.min_clearance_m > 0:
        metrics.append((f"runs closer than {constraint.min_clearance_m:g} m or collided",
                        "violating", False))
    metrics += [("min clearance (m)", "clearance", True),
                (f"objective ({plan.objective.name})", "objective", True)]
    if plan.objective.name != "score":
        metrics.append(("BARN-style score", "score", True))
    metrics += [("success", "success", True), ("time_s (both succeeded)", "time", False)]
    rows = []
    for k, (label, what, up) in enumerate(metrics):
        pa, tu = col(paper, what), col(tuned, what)
        if what == "time":
            both_ok = np.isfinite(pa) & np.isfinite(tu)
            pa, tu = np.where(both_ok, pa, np.nan), np.where(both_ok, tu, np.nan)
        rows.append(HoldoutRow(
            label, up, bootstrap_mean(pa, n_boot=n_boot, seed=seed + k),
            bootstrap_mean(tu, n_boot=n_boot, seed=seed + k),
            bootstrap_paired_difference(tu, pa, n_boot=n_boot, seed=seed + k)))
    worlds = len({(t.source_hash, t.world) for t in plan.holdout})
    report = HoldoutReport(
        plan.holdout_label, worlds, n, plan.objective.name, tuple(rows),
        constraint=constraint.key,
        paper_violations=tuple(run_label(r) for r in paper.violations(constraint)),
        tuned_violations=tuple(run_label(r) for r in tuned.violations(constraint)),
        same_controller=same)
    return report, paper, tuned


def _store_holdout(path: Path, plan: TunePlan, paper: Summary, tuned: Summary) -> None:
    """Write the holdout runs as a results database (``fuzzydwa report`` reads it)."""
    assert plan.holdout_campaign is not None
    for suffix in ("", "-wal", "-shm"):
        Path(f"{path}{suffix}").unlink(missing_ok=True)
    c = plan.holdout_campaign
    name = plan.holdout[0].campaign
    with ResultsDB(path) as db:
        db.register_campaign(name, c.spec_json, stable_hash(c.spec_json), c.source,
                             fuzzydwa.__version__)
        for rec in (*paper.records, *tuned.records):
            db.insert(rec)


# ------------------------------------------------------------------------------------------
# The whole command
# ------------------------------------------------------------------------------------------
def paper_trial_value(study: optuna.Study) -> float | None:
    """Objective of the complete trial at the paper's values (trial 0 or its retry)."""
    for t in study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
        if t.user_attrs.get("paper"):
            return float(t.value) if t.value is not None else None
    return None


def write_best(path: Path, plan: TunePlan, study: optuna.Study,
               trial: optuna.trial.FrozenTrial, values: dict[str, Value],
               holdout: HoldoutReport | None = None) -> None:
    """Write ``best.yaml``: fuzzy-dwa's controller YAML (and ``planner:``) or mppi's parameters.

    Its header says what the holdout found when it is not better than the paper's controller
    (a collision where the paper's has none) or is the paper's controller itself.
    """
    doc = plan.space.controller_document(values)
    head = ""
    if holdout is not None and (holdout.not_better or holdout.same_controller):
        word = "WARNING" if holdout.not_better else "NOTE"
        head = f"# {word}: on the holdout ({holdout.label}):\n# {holdout.verdict_line()}.\n"
    head += (f"# fuzzydwa tune: best collision-free trial #{trial.number} of study "
             f"'{study.study_name}' (campaign {plan.campaign.name}, {plan.n_worlds} training "
             f"worlds, {len(plan.train)} runs)\n"
             f"# objective ({plan.objective.name}): {trial.value:.6f}; constraint: no run with "
             f"{plan.constraint.key}\n"
             f"# Use: {plan.space.tunable.use.format(name=path.name)}\n")
    path.write_text(head + yaml.safe_dump(doc, sort_keys=False), encoding="utf-8")


@contextlib.contextmanager
def _executor(options: TuneOptions, given: tuple[Any, int] | None) -> Iterator[tuple[Any, int]]:
    if given is not None:
        yield given
        return
    with open_executor(options.workers, options.scheduler) as pair:
        yield pair


def tune(campaign_file: Path, options: TuneOptions, *, executor: tuple[Any, int] | None = None,
         echo: Echo | None = None) -> TuneResult:
    """Run (or resume) a study, write the best collision-free controller and the reports.

    Args:
        campaign_file: the training campaign.
        options: the settings (what is not given: :func:`resolve_options`).
        executor: an open ``(executor, slots)`` pair to use instead of opening one from
            ``options.workers`` / ``options.scheduler`` (tests pass a thread pool).
        echo: where progress lines go (None: nowhere).

    Raises:
        FuzzyDWAError: bad input (see :func:`prepare` and :func:`open_study`), a lost chunk, a
            study without a complete trial that broke no constraint (the report is written
            first, listing the infeasible trials).
    """
    from fuzzydwa.tune.writer import write_report

    options = resolve_options(options)
    out = options.out_dir
    assert out is not None
    plan = prepare(campaign_file, options)
    study, created = open_study(plan, options)
    if echo is not None:
        before = len(finished_trials(study))
        lo, hi = plan.seeds_per_world
        seeds = f"{lo}" if lo == hi else f"{lo}-{hi}"
        echo(f"study '{study.study_name}' in {options.study}: "
             f"{'new' if created else f'{before} trials finished'}; training on "
             f"{plan.n_worlds} worlds x {seeds} seed{'s' if hi > 1 else ''} "
             f"({len(plan.train)} runs per trial); constraint: no run with "
             f"{plan.constraint.key}"
             + (f"; holdout {plan.holdout_label}" if plan.holdout else "")
             + f"; output in {out}")
    spec = plan.campaign.spec
    with _executor(options, executor) as (ex, slots):
        evaluator = Evaluator(ex, slots, plan.objective, chunk_target_s=spec.chunk_target_s,
                              max_chunk=spec.max_chunk)
        session = run_trials(plan, study, evaluator, options.trials, echo)
        if not study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)):
            raise CampaignError("the study has no complete trial", str(options.study))
        best = best_feasible(study)
        out.mkdir(parents=True, exist_ok=True)
        values = plan.space.complete(best.params) if best is not None else {}
        result = TuneResult(study, plan, session, values,
                            best.number if best is not None else None,
                            paper_trial_value(study), out_dir=out,
                            best_value=best.value if best is not None else None)
        if best is not None and plan.holdout:
            if echo is not None:
                echo(f"holdout: the paper's and trial #{best.number}'s controller on "
                     f"{len(plan.holdout)} runs")
            report, paper, tuned = evaluate_holdout(plan, evaluator, values,
                                                    n_boot=options.n_boot, seed=_seed(options))
            result.holdout = report
            db_path = out / "holdout.sqlite"
            _store_holdout(db_path, plan, paper, tuned)
            hj = out / "holdout.json"
            hj.write_text(json.dumps(report.to_dict(), indent=2, allow_nan=False))
            result.files += [db_path, hj]
        if best is not None:
            best_path = out / "best.yaml"
            write_best(best_path, plan, study, best, values, result.holdout)
            result.files.insert(0, best_path)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result.files += write_report(out, result, options)
    if best is None:
        n = len(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))
        raise CampaignError(f"no complete trial is free of {plan.constraint.key} ({n} complete, "
                            f"all infeasible; see {out / 'report.md'}); no best.yaml written: "
                            f"run more trials with --resume, or a smaller --min-clearance",
                            str(options.study))
    return result
