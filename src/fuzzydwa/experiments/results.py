"""The records of a comparison: one per run, per-planner summaries, the whole result.

Plain data shared by :mod:`.compare` (which fills them), :mod:`.report` and
:mod:`fuzzydwa.viz.plots` (which draw them); importing it imports neither.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from fuzzydwa.campaign.stats import Interval, distinct, replay_signature, wilson_interval
from fuzzydwa.experiments.verdict import CONFIDENCE, SUBJECT, Verdict
from fuzzydwa.scenario.build import ScenarioLike
from fuzzydwa.sim.episode import METRIC_KEYS, Episode

__all__ = ["RunRecord", "PlannerSummary", "CompareResult", "TABLE_COLUMNS", "RECORD_KEYS",
           "RUN_COLUMNS", "OUTCOME_KEYS", "METRIC_LABELS", "summarise", "clean_value",
           "outcome_label", "metric_label"]


RECORD_KEYS: tuple[str, ...] = ("planner", "seed", "scenario", "outcome", "status", "error",
                                *METRIC_KEYS)
"""Columns of ``metrics.csv`` (and keys of each ``metrics.json`` record), in order."""

OUTCOME_KEYS: tuple[str, ...] = ("success", "reached_goal", "collisions", "collisions_static",
                                  "collisions_moving", "collisions_while_stopped")
"""Metrics averaged over every finished run (how runs end); every other metric is averaged over
the successful runs only, so a timed-out run never makes a planner look faster or shorter."""

METRIC_LABELS: Mapping[str, str] = MappingProxyType({
    "success_rate": "success rate",
    "success": "success",
    "reached_goal": "reached the goal",
    "collisions": "collisions per run",
    "collisions_static": "collisions with static obstacles",
    "collisions_moving": "collisions with moving obstacles",
    "collisions_while_stopped": "collisions while stopped",
    "time_s": "time (s)",
    "path_length_m": "path length (m)",
    "min_clearance_m": "min clearance (m)",
    "heading_change_rad": "heading change Σ|Δθ| (rad)",
    "v_variation": "Σ|Δv| (m/s)",
    "w_variation": "Σ|Δω| (rad/s)",
    "cycles": "cycles",
    "no_admissible_cycles": "cycles without an admissible command",
    "recoveries": "recoveries",
    "stuck_time_s": "time in recovery (s)",
    "compute_ms_per_cycle_mean": "compute (ms/cycle)",
})
"""Human headers of the metric keys."""

TABLE_COLUMNS: tuple[tuple[str, str], ...] = (
    ("success_rate", "success rate [95% Wilson]"),
    ("collisions", "collisions per run"),
    ("time_s", "time (s)"),
    ("path_length_m", "path length (m)"),
    ("min_clearance_m", "min clearance (m)"),
    ("heading_change_rad", "heading change Σ|Δθ| (rad)"),
    ("v_variation", "Σ|Δv| (m/s)"),
    ("w_variation", "Σ|Δω| (rad/s)"),
    ("compute_ms_per_cycle_mean", "compute (ms/cycle)"),
)
"""Summary keys the tables show, with their headers: the success rate with its Wilson
interval, collisions per finished run, the rest mean ± std over successful runs."""

RUN_COLUMNS: tuple[tuple[str, str], ...] = (
    ("time_s", "time (s)"),
    ("path_length_m", "length (m)"),
    ("min_clearance_m", "min clearance (m)"),
    ("heading_change_rad", "Σ|Δθ| (rad)"),
    ("v_variation", "Σ|Δv| (m/s)"),
    ("w_variation", "Σ|Δω| (rad/s)"),
    ("recoveries", "recoveries"),
    ("compute_ms_per_cycle_mean", "compute (ms/cycle)"),
)
"""Per-run columns of the report's Runs table (after planner, seed and outcome)."""


def metric_label(key: str) -> str:
    """The human header of a metric key (the key itself when unknown)."""
    return METRIC_LABELS.get(key, key.replace("_", " "))


def outcome_label(outcome: str | None, collisions: Any = 0) -> str:
    """An outcome in words, with its collisions: ``"timeout, 1 collision"``, ``"reached"``.

    ``reached_with_collision`` with 2 collisions reads ``"reached, 2 collisions"``; an error
    reads ``"error"``.
    """
    text = str(outcome or "").replace("_with_collision", "").replace("_", " ") or "unknown"
    try:
        n = int(collisions or 0)
    except (TypeError, ValueError):
        n = 0
    if n > 0 and text != "error":
        text += f", {n} collision{'s' if n != 1 else ''}"
    return text


@dataclass
class RunRecord:
    """One run of one planner on one seed.

    Attributes:
        planner: planner name.
        seed: seed.
        status: ``"ok"``, or ``"error"`` when the run raised.
        record: the row written to ``metrics.csv`` / ``metrics.json`` (:data:`RECORD_KEYS`).
        episode: the episode (None for an error), kept for figures.
        error: the error message, or None.
        wall_s: wall-clock seconds the run took.
    """

    planner: str
    seed: int
    status: str
    record: dict[str, Any]
    episode: Episode | None = None
    error: str | None = None
    wall_s: float = 0.0


@dataclass(frozen=True)
class PlannerSummary:
    """Mean and spread of every metric of one planner over its runs.

    Attributes:
        planner: planner name.
        runs: runs (errors included).
        errors: runs that raised.
        successes: runs that succeeded.
        mean: mean of each metric: of :data:`OUTCOME_KEYS` over the runs that finished, of
            every other metric over the successful runs (None when there are none).
        std: sample standard deviation over the same runs (None with fewer than two).
        n: how many runs each mean is over.
        distinct: distinct runs (identical replays of a deterministic run once; each error
            counts); the success interval is over these.
        distinct_successes: distinct successful runs.
    """

    planner: str
    runs: int
    errors: int
    successes: int
    mean: dict[str, float | None]
    std: dict[str, float | None]
    n: dict[str, int] = field(default_factory=dict)
    distinct: int = 0
    distinct_successes: int = 0

    @property
    def success_ci(self) -> Interval:
        """The success share with its 95% Wilson interval (over the distinct runs)."""
        return wilson_interval(self.distinct_successes, self.distinct, CONFIDENCE)

    @property
    def success_rate(self) -> float:
        """Share of all runs that succeeded (errors count as failures); NaN without runs."""
        return self.successes / self.runs if self.runs else math.nan

    def value(self, key: str) -> float | None:
        """Mean of ``key``, or the success rate for ``"success_rate"``."""
        if key == "success_rate":
            return None if not self.runs else self.success_rate
        return self.mean.get(key)

    def spread(self, key: str) -> float | None:
        """Std of ``key`` (None for ``"success_rate"``, which is a share, not a mean)."""
        return None if key == "success_rate" else self.std.get(key)


@dataclass
class CompareResult:
    """Everything a comparison produced.

    Attributes:
        scenario: the scenario.
        planners: planners, in run order.
        seeds: seeds, in run order.
        runs: one record per (seed, planner), in run order.
        summary: per planner.
        verdict: the verdict on the claims that apply to the scenario.
        subject: the planner the claims are about.
        planner_params: per-planner parameter overrides used.
        files: what was written, by name (``"metrics.csv"``, ``"trajectories.png"``, ...).
        figure_errors: figures (or GIFs) that failed to render, with the message.
        wall_s: wall-clock seconds for the runs.
        weights: per planner, its evaluation weights in words (``"α, β, γ = 0.08, 0.2, 0.1"``,
            ``"fuzzy"``).
        figure_seeds: the seeds the small multiples show.
        warmup_s: wall-clock seconds of the untimed warm-up cycles before the runs.
    """

    scenario: ScenarioLike
    planners: tuple[str, ...]
    seeds: tuple[int, ...]
    runs: list[RunRecord]
    summary: dict[str, PlannerSummary]
    verdict: Verdict
    subject: str = SUBJECT
    planner_params: dict[str, dict[str, Any]] = field(default_factory=dict)
    files: dict[str, Path] = field(default_factory=dict)
    figure_errors: dict[str, str] = field(default_factory=dict)
    wall_s: float = 0.0
    weights: dict[str, str] = field(default_factory=dict)
    figure_seeds: tuple[int, ...] = ()
    warmup_s: float = 0.0

    def weights_tag(self) -> str:
        """The weights for a title, planners with the same weights grouped.

        E.g. ``"dwa, astar-dwa: α, β, γ = 0.08, 0.2, 0.1; fuzzy-dwa: fuzzy"``.
        """
        groups: dict[str, list[str]] = {}
        for p in self.planners:
            w = self.weights.get(p)
            if w:
                groups.setdefault(w, []).append(p)
        return "; ".join(f"{', '.join(ps)}: {w}" for w, ps in groups.items())

    def failed_seeds(self) -> tuple[int, ...]:
        """Seeds on which some planner did not succeed (an error included)."""
        return tuple(s for s in self.seeds if any(
            r.seed == s and not (r.status == "ok" and r.record.get("success"))
            for r in self.runs))

    def records(self) -> list[dict[str, Any]]:
        """The per-run rows (as in ``metrics.json``)."""
        return [r.record for r in self.runs]

    def episode(self, planner: str, seed: int) -> Episode | None:
        """The episode of ``planner`` on ``seed`` (None if it raised or was not run)."""
        for r in self.runs:
            if r.planner == planner and r.seed == seed:
                return r.episode
        return None

    def errors(self) -> list[RunRecord]:
        """Runs that raised."""
        return [r for r in self.runs if r.status != "ok"]

    def showcase_seed(self) -> int | None:
        """The seed the figures show: the first on which every planner finished."""
        for s in self.seeds:
            if all(self.episode(p, s) is not None for p in self.planners):
                return s
        for s in self.seeds:
            if any(self.episode(p, s) is not None for p in self.planners):
                return s
        return None

    def summary_json(self) -> dict[str, dict[str, Any]]:
        """``summary.json``: per planner, the mean of every metric and the success rate.

        The success rate comes with its Wilson interval, ``success_rate_low`` /
        ``success_rate_high``.
        """
        out: dict[str, dict[str, Any]] = {}
        for p, s in self.summary.items():
            row: dict[str, Any] = {k: clean_value(v) for k, v in s.mean.items()}
            row["success_rate"] = clean_value(s.value("success_rate"))
            ci = s.success_ci
            row["success_rate_low"] = clean_value(ci.low)
            row["success_rate_high"] = clean_value(ci.high)
            out[p] = row
        return out

    def summary_std_json(self) -> dict[str, dict[str, Any]]:
        """``summary_std.json``: per planner, the std of every metric and run counts.

        ``n`` gives how many runs each mean is over.
        """
        out: dict[str, dict[str, Any]] = {}
        for p, s in self.summary.items():
            row: dict[str, Any] = {k: clean_value(v) for k, v in s.std.items()}
            row.update(runs=s.runs, errors=s.errors, successes=s.successes,
                       distinct_runs=s.distinct, distinct_successes=s.distinct_successes,
                       n=dict(s.n))
            out[p] = row
        return out


def clean_value(v: Any) -> Any:
    """A JSON-ready value: non-finite floats become None, numpy scalars Python ones."""
    if isinstance(v, float | np.floating) and not math.isfinite(float(v)):
        return None
    if isinstance(v, np.generic):
        return v.item()
    return v


def summarise(runs: Sequence[RunRecord], planners: Sequence[str]) -> dict[str, PlannerSummary]:
    """Per-planner mean and sample std of every numeric metric.

    :data:`OUTCOME_KEYS` (success, collisions, ...) are averaged over every run that finished;
    every other metric (time, length, clearance, compute, ...) over the successful runs only.
    Booleans average to shares. Non-finite values are skipped. The success interval counts
    identical replays once (:func:`fuzzydwa.campaign.stats.replay_signature`).
    """
    keys = list(METRIC_KEYS)
    for r in runs:
        for k, v in r.record.items():
            if k not in keys and k not in RECORD_KEYS and isinstance(v, int | float):
                keys.append(k)
    out: dict[str, PlannerSummary] = {}
    for p in planners:
        mine = [r for r in runs if r.planner == p]
        ok = [r for r in mine if r.status == "ok"]
        good = [r for r in ok if r.record.get("success")]
        mean: dict[str, float | None] = {}
        std: dict[str, float | None] = {}
        count: dict[str, int] = {}
        for k in keys:
            over = ok if k in OUTCOME_KEYS else good
            vals = np.array([float(r.record[k]) for r in over
                             if isinstance(r.record.get(k), int | float)], dtype=float)
            vals = vals[np.isfinite(vals)]
            mean[k] = float(vals.mean()) if len(vals) else None
            std[k] = float(vals.std(ddof=1)) if len(vals) > 1 else None
            count[k] = len(vals)
        uniq = distinct(mine, lambda r: ("error", r.seed) if r.status != "ok"
                        else ("ok", *replay_signature(r.record)))
        out[p] = PlannerSummary(p, len(mine), len(mine) - len(ok), len(good), mean, std, count,
                                len(uniq), sum(1 for r in uniq if r.status == "ok"
                                               and r.record.get("success")))
    return out
