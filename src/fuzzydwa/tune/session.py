"""What ``fuzzydwa tune`` is given, plans and produces: plain records, no logic of the study.

:mod:`fuzzydwa.tune.runner` fills them, :mod:`fuzzydwa.tune.writer` writes them out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import optuna

from fuzzydwa.bench.runner import RunTask
from fuzzydwa.bench.spec import Campaign
from fuzzydwa.study.stats import Interval
from fuzzydwa.tune.evaluate import Constraint, Objective
from fuzzydwa.tune.space import SearchSpace, Value

__all__ = ["TuneOptions", "TunePlan", "Session", "HoldoutRow", "HoldoutReport", "TuneResult"]


@dataclass(frozen=True)
class TuneOptions:
    """Settings of one ``fuzzydwa tune`` invocation (the CLI options).

    Attributes:
        trials: finished trials the study should hold (>= 1).
        study: the SQLite study file.
        planner: the planner to tune.
        workers, scheduler: the executor (as for ``bench``).
        resume: continue the study the file holds.
        holdout: a holdout campaign file.
        split: share of the campaign's worlds held out instead (0 < split < 1).
        objective: ``score`` or ``success``.
        collision_penalty: cost of a collided run under ``success``.
        seed: sampler seed (and the split's); None: the study's on ``--resume``, else 0.
        sampler: ``tpe`` or ``random``.
        pruner: ``median`` or ``none``.
        space: a space file narrowing the search space.
        out_dir: where outputs go; None: where the study's first run wrote on ``--resume``,
            else ``out/STUDY`` (the study file's name without its suffix).
        realism: realism of every source (``--realism``); None: the study's on ``--resume``,
            else the campaign's.
        seeds: seeds per world (:func:`fuzzydwa.tune.evaluate.with_seeds`); None: the
            study's on ``--resume``, else the campaign's and at least two where the seed
            changes the run.
        min_clearance: the constraint's clearance margin (m, :class:`Constraint`); None:
            the study's on ``--resume``, else 0 (collisions only).
        n_boot: bootstrap resamples of the holdout intervals.

    On ``--resume`` the holdout (or split) of the study's first run is used again when
    neither ``holdout`` nor ``split`` is given.
    """

    trials: int
    study: Path = Path("tune.db")
    planner: str = "fuzzy-dwa"
    workers: int | None = None
    scheduler: str | None = None
    resume: bool = False
    holdout: Path | None = None
    split: float | None = None
    objective: str = "score"
    collision_penalty: float = 1.0
    seed: int | None = None
    sampler: str = "tpe"
    pruner: str = "median"
    space: Path | None = None
    out_dir: Path | None = None
    realism: Any = None
    seeds: int | None = None
    min_clearance: float | None = None
    n_boot: int = 2000


@dataclass
class TunePlan:
    """What a study trains on and tests on, validated.

    Attributes:
        campaign: the training campaign.
        planner: the planner tuned.
        base_params: its parameters that are not searched (the campaign entry's, recovery).
        train: the training runs (planner label ``base``).
        holdout: the held-out runs (empty without ``--holdout`` / ``--split``).
        holdout_campaign: the campaign the holdout runs belong to.
        holdout_label: how the holdout was chosen, for reports.
        space: the search space.
        objective: the objective.
        identity: what a resumed study must match.
        constraint: what makes a trial infeasible.
    """

    campaign: Campaign
    planner: str
    base_params: dict[str, Any]
    train: list[RunTask]
    holdout: list[RunTask]
    holdout_campaign: Campaign | None
    holdout_label: str
    space: SearchSpace
    objective: Objective
    identity: dict[str, Any] = field(default_factory=dict)
    constraint: Constraint = field(default_factory=Constraint)

    @property
    def n_worlds(self) -> int:
        """Training worlds."""
        return len({(t.source_hash, t.world) for t in self.train})

    @property
    def seeds_per_world(self) -> tuple[int, int]:
        """Fewest and most seeds a training world runs."""
        counts: dict[tuple[str, str], int] = {}
        for t in self.train:
            counts[(t.source_hash, t.world)] = counts.get((t.source_hash, t.world), 0) + 1
        return (min(counts.values()), max(counts.values())) if counts else (0, 0)



@dataclass
class Session:
    """What this invocation ran.

    Attributes:
        trials: trials finished by this invocation.
        wall_s: seconds from the first trial to the last.
        slots: executor worker slots.
    """

    trials: int = 0
    wall_s: float = 0.0
    slots: int = 0

    @property
    def trials_per_min(self) -> float:
        """Throughput of this invocation."""
        return 60.0 * self.trials / self.wall_s if self.wall_s > 0 else math.nan



@dataclass(frozen=True)
class HoldoutRow:
    """One metric on the holdout runs.

    Attributes:
        metric: its name.
        higher_is_better: its direction.
        paper, tuned: means with bootstrap intervals.
        diff: tuned minus paper over paired runs, with a paired-bootstrap interval.
    """

    metric: str
    higher_is_better: bool
    paper: Interval
    tuned: Interval
    diff: Interval

    @property
    def verdict(self) -> str:
        """``better``, ``worse`` or ``no clear difference`` (the interval holds zero)."""
        if not self.diff.defined or self.diff.low <= 0 <= self.diff.high:
            return "no clear difference"
        up = self.diff.low > 0
        return "better" if up == self.higher_is_better else "worse"


@dataclass(frozen=True)
class HoldoutReport:
    """The paper's and the tuned controller on the held-out runs.

    Attributes:
        label: how the holdout was chosen.
        worlds: held-out worlds.
        runs: runs per controller.
        objective: the study's objective name.
        rows: one per metric (collisions first, then the objective).
        confidence: interval coverage.
        constraint: the constraint, in words (:attr:`Constraint.key`).
        paper_violations, tuned_violations: the runs (``world (seed s)``) where each
            controller breaks the constraint.
        same_controller: the best trial is the paper's controller (nothing better was found).
    """

    label: str
    worlds: int
    runs: int
    objective: str
    rows: tuple[HoldoutRow, ...]
    confidence: float = 0.95
    constraint: str = "collisions"
    paper_violations: tuple[str, ...] = ()
    tuned_violations: tuple[str, ...] = ()
    same_controller: bool = False

    def row(self, metric: str) -> HoldoutRow:
        """The row of ``metric``."""
        return next(r for r in self.rows if r.metric == metric)

    @property
    def new_violations(self) -> tuple[str, ...]:
        """Runs where the tuned controller breaks the constraint and the paper's does not."""
        paper = set(self.paper_violations)
        return tuple(r for r in self.tuned_violations if r not in paper)

    @property
    def not_better(self) -> bool:
        """The tuned controller collides (or passes too close) where the paper's does not."""
        return bool(self.new_violations)

    def verdict_line(self) -> str:
        """The comparison in one plain sentence (the CLI prints it, the reports open with it)."""
        if self.same_controller:
            return ("the search found nothing better than the paper's controller: the best "
                    "collision-free trial on the training worlds is the paper's own, so both "
                    "columns are the same controller and every difference is 0")
        what = "collides" if self.constraint == "collisions" else \
            f"breaks the constraint ({self.constraint})"
        if self.not_better:
            runs = self.new_violations
            shown = ", ".join(runs[:10]) + (f" and {len(runs) - 10} more" if len(runs) > 10
                                             else "")
            return (f"NOT better than the paper's controller: the tuned one {what} on "
                    f"{len(runs)} held-out run{'s' if len(runs) != 1 else ''} where the "
                    f"paper's does not: {shown}")
        obj = next(r for r in self.rows if r.metric.startswith("objective"))
        return (f"no held-out run where the tuned controller {what} and the paper's does not; "
                f"{obj.metric}: {obj.verdict}")

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        def iv(i: Interval) -> dict[str, Any]:
            return {"estimate": _num(i.estimate), "low": _num(i.low), "high": _num(i.high),
                    "n": i.n}

        return {"label": self.label, "worlds": self.worlds, "runs": self.runs,
                "objective": self.objective, "confidence": self.confidence,
                "constraint": self.constraint, "same_controller": self.same_controller,
                "not_better": self.not_better, "verdict": self.verdict_line(),
                "paper_violations": list(self.paper_violations),
                "tuned_violations": list(self.tuned_violations),
                "new_violations": list(self.new_violations),
                "rows": [{"metric": r.metric, "higher_is_better": r.higher_is_better,
                          "paper": iv(r.paper), "tuned": iv(r.tuned), "diff": iv(r.diff),
                          "verdict": r.verdict} for r in self.rows]}


def _num(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None



@dataclass
class TuneResult:
    """What ``tune`` did and wrote.

    Attributes:
        study: the Optuna study.
        plan: what it trained and tested on.
        session: this invocation's trials and time.
        best_values: the best feasible trial's complete parameter values (empty without one).
        best_trial: its number (None: no trial is feasible).
        paper_value: trial 0's objective (the paper's planner on the training runs), if known.
        holdout: the holdout comparison, when there is a holdout.
        files: files written.
        out_dir: where they went.
        best_value: the best feasible trial's objective.
    """

    study: optuna.Study
    plan: TunePlan
    session: Session
    best_values: dict[str, Value]
    best_trial: int | None
    paper_value: float | None
    holdout: HoldoutReport | None = None
    files: list[Path] = field(default_factory=list)
    out_dir: Path = Path("out/tune")
    best_value: float | None = None
