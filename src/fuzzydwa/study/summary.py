"""The one aggregation of a study's runs: per source and planner, and pooled over sources.

The rules, for ``compare`` and the campaign report alike (``docs/design.md``, "Statistics"):

* **Identical replays are one observation.** Runs of one planner on one world that agree on
  every deterministic metric (:func:`~fuzzydwa.study.stats.replay_signature`: a seed that
  changes nothing) count once in every rate, mean and interval; ``runs`` still counts them all
  and ``distinct`` the observations. A run that raised is an observation of its own.
* **Success** is over every distinct run: a run that raised counts as a failure. Its 95% Wilson
  interval (Wilson 1927) gives the rate.
* **Collision and timeout** rates are over the distinct runs that finished (how they ended).
* **Means**: the outcome keys (:data:`~fuzzydwa.study.records.OUTCOME_KEYS`: success, reached,
  collisions) over the distinct finished runs; scores (:data:`~fuzzydwa.study.records.
  SCORE_KEYS`: the BARN score, 0 for a failure) over every distinct run, a run that raised
  scoring 0; every other metric (time, length, clearance, compute, ...) over the distinct
  successful runs only, so a run that timed out never makes a planner look faster or shorter.
  Time and length also get seeded percentile-bootstrap intervals.
* **Paired differences** of time and length against a baseline planner: runs paired by
  (source, world, seed) where both succeeded, a pair of replays once; planner minus baseline
  (negative: faster / shorter), with a seeded percentile-bootstrap interval.
* **Pooled rows** (source :data:`ALL`) when there are several sources; pairs still match within
  a source.
"""

from __future__ import annotations

import math
from collections import defaultdict
from collections.abc import Hashable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from fuzzydwa.errors import ConfigError
from fuzzydwa.registry import suggest
from fuzzydwa.sim.episode import METRIC_KEYS
from fuzzydwa.study.records import OUTCOME_KEYS, SCORE_KEYS, RunRecord, clean_value
from fuzzydwa.study.stats import (
    Interval,
    bootstrap_mean,
    bootstrap_paired_difference,
    distinct,
    replay_signature,
    wilson_interval,
)

__all__ = ["ALL", "GroupSummary", "WorldCell", "Summary", "summarise", "planner_means_json",
           "planner_spreads_json"]

ALL = "ALL"
"""Source name of the pooled rows."""


@dataclass(frozen=True)
class GroupSummary:
    """How one planner did on one source (or on all: ``source == ALL``).

    Attributes:
        source, planner: the group.
        runs: runs (errors included).
        errors: runs that raised.
        successes: successful runs.
        distinct: distinct runs (identical replays once, each error one).
        distinct_successes: distinct successful runs.
        success: the success rate over the distinct runs (errors fail), Wilson interval.
        collision, timeout: rates over the distinct finished runs, Wilson intervals.
        time_s, length_m: means over the distinct successful runs, bootstrap intervals.
        d_time_s, d_length_m: paired differences against the baseline (None for the baseline).
        barn_score: mean BARN score over the distinct runs (failures and errors 0), bootstrap
            interval; None where no run has one.
        mean: every metric's mean (see the module docstring for the runs each is over; None
            without any).
        std: the sample standard deviation over the same runs (None with fewer than two).
        n: how many runs each mean is over.
    """

    source: str
    planner: str
    runs: int
    errors: int
    successes: int
    distinct: int
    distinct_successes: int
    success: Interval
    collision: Interval
    timeout: Interval
    time_s: Interval
    length_m: Interval
    d_time_s: Interval | None
    d_length_m: Interval | None
    barn_score: Interval | None
    mean: dict[str, float | None] = field(default_factory=dict)
    std: dict[str, float | None] = field(default_factory=dict)
    n: dict[str, int] = field(default_factory=dict)

    @property
    def finished(self) -> int:
        """Runs that did not raise."""
        return self.runs - self.errors

    @property
    def success_rate(self) -> float:
        """The success rate (the estimate of :attr:`success`); NaN without runs."""
        return self.success.estimate

    def value(self, key: str) -> float | None:
        """Mean of ``key``, or the success rate for ``"success_rate"`` (None without runs)."""
        if key == "success_rate":
            return self.success.estimate if self.success.defined else None
        return self.mean.get(key)

    def spread(self, key: str) -> float | None:
        """Std of ``key`` (None for ``"success_rate"``, a share with an interval instead)."""
        return None if key == "success_rate" else self.std.get(key)


@dataclass(frozen=True)
class WorldCell:
    """How one planner did on one world, over its seeds (the outcome heat map).

    Attributes:
        source, world, planner: the cell.
        runs: runs (errors included).
        successes: successful runs.
        collided: finished runs with a collision.
        errors: runs that raised.
    """

    source: str
    world: str
    planner: str
    runs: int
    successes: int
    collided: int
    errors: int


@dataclass(frozen=True)
class Summary:
    """A study summarised.

    Attributes:
        name: the study's name.
        baseline: the planner paired against.
        planners, sources: in display order (sources without :data:`ALL`).
        groups: one per (source, planner) present, then the pooled ones.
        confidence: interval coverage.
        n_boot, seed: bootstrap settings.
        total_runs: runs summarised.
        cells: one per (source, world, planner) present, for the heat map.
        replays: finished runs that were identical replays of another (counted once).
        worlds: distinct (source, world) pairs.
    """

    name: str
    baseline: str
    planners: list[str]
    sources: list[str]
    groups: list[GroupSummary]
    confidence: float
    n_boot: int
    seed: int
    total_runs: int
    cells: list[WorldCell] = field(default_factory=list)
    replays: int = 0
    worlds: int = 0

    def group(self, source: str, planner: str) -> GroupSummary | None:
        """The group of ``planner`` on ``source`` (None when it has no runs)."""
        return next((g for g in self.groups if g.source == source and g.planner == planner),
                    None)

    def by_planner(self, source: str | None = None) -> dict[str, GroupSummary]:
        """``{planner: group}`` of one source (the only one, or the pooled rows, by default)."""
        if source is None:
            source = self.sources[0] if len(self.sources) == 1 else ALL
        return {g.planner: g for g in self.groups if g.source == source}

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (``summary.json``): non-finite numbers become None."""
        def clean(v: Any) -> Any:
            if isinstance(v, dict):
                return {k: clean(x) for k, x in v.items()}
            if isinstance(v, list | tuple):
                return [clean(x) for x in v]
            return clean_value(v)

        out: dict[str, Any] = clean(asdict(self))
        return out


def _display_names(records: Sequence[RunRecord], name: str, hash_: str
                   ) -> dict[tuple[str, str], str]:
    """A label per (name, hash): the name, or ``name#hash`` when one name has several."""
    hashes: dict[str, list[str]] = defaultdict(list)
    for r in records:
        n, h = getattr(r, name), getattr(r, hash_)
        if h not in hashes[n]:
            hashes[n].append(h)
    return {(n, h): n if len(hs) == 1 else f"{n}#{h[:6]}" for n, hs in hashes.items()
            for h in hs}


def _order(present: Sequence[str], preferred: Sequence[str]) -> list[str]:
    seen = [p for p in dict.fromkeys(preferred) if p in present]
    return seen + sorted(p for p in present if p not in seen)


@dataclass(frozen=True)
class _Run:
    """A record with its display labels."""

    source: str
    planner: str
    rec: RunRecord

    def observation(self) -> tuple[Hashable, ...]:
        """Equal for identical replays on one world; every error is its own."""
        r = self.rec
        if not r.ok:
            return ("error", self.source, r.world, r.seed)
        return ("ok", self.source, r.world, *replay_signature(r.metrics))

    def metric(self, key: str) -> float | None:
        v = self.rec.metrics.get(key)
        if isinstance(v, bool | int | float | np.number) and math.isfinite(float(v)):
            return float(v)
        return None


def summarise(records: Sequence[RunRecord], *, baseline: str | None = None, name: str = "",
              planners: Sequence[str] = (), sources: Sequence[str] = (),
              confidence: float = 0.95, n_boot: int = 2000, seed: int = 0) -> Summary:
    """The statistics of a study's runs (see the module docstring for the rules).

    Args:
        records: the runs.
        baseline: planner label to pair against (default: ``dwa`` if present, else the first
            planner in display order).
        name: the study's name, for titles.
        planners: planner display order (labels not listed follow, sorted).
        sources: source display order (likewise).
        confidence: interval coverage.
        n_boot: bootstrap resamples.
        seed: bootstrap seed (the same runs and seed give the same summary).

    Raises:
        ConfigError: no runs, or an unknown baseline (with a suggestion).
    """
    if not records:
        raise ConfigError("there are no runs to summarise", name or "summary")
    pname = _display_names(records, "planner", "param_hash")
    sname = _display_names(records, "source", "source_hash")
    runs = [_Run(sname[(r.source, r.source_hash)], pname[(r.planner, r.param_hash)], r)
            for r in records]
    planner_list = _order(sorted({r.planner for r in runs}), planners)
    source_list = _order(sorted({r.source for r in runs}), sources)
    if baseline is None:
        baseline = "dwa" if "dwa" in planner_list else planner_list[0]
    elif baseline not in planner_list:
        hint = suggest(baseline, planner_list, f" (planners: {', '.join(planner_list)})")
        raise ConfigError(f"unknown baseline planner '{baseline}'{hint}", "--baseline")
    pooled = [ALL] if len(source_list) > 1 else []
    by_group: dict[tuple[str, str], list[_Run]] = defaultdict(list)
    for r in runs:
        by_group[(r.source, r.planner)].append(r)
        if pooled:
            by_group[(ALL, r.planner)].append(r)
    keys = _metric_keys(records)

    def successes(group: list[_Run]) -> dict[tuple[str, str, int], _Run]:
        return {(r.source, r.rec.world, r.rec.seed): r for r in group if r.rec.succeeded}

    def paired(mine: dict[tuple[str, str, int], _Run], base: dict[tuple[str, str, int], _Run],
               key: str) -> Interval:
        pairs = distinct(sorted(set(mine) & set(base)), lambda k: (
            k[0], k[1], mine[k].observation(), base[k].observation()))
        return bootstrap_paired_difference(
            [_nan(mine[k].metric(key)) for k in pairs], [_nan(base[k].metric(key)) for k in pairs],
            n_boot=n_boot, confidence=confidence, seed=seed)

    groups: list[GroupSummary] = []
    for src in [*source_list, *pooled]:
        base_ok = successes(by_group.get((src, baseline), []))
        for p in planner_list:
            group = by_group.get((src, p))
            if not group:
                continue
            uniq = distinct(group, _Run.observation)
            fin = [r for r in uniq if r.rec.ok]
            good = [r for r in fin if r.rec.succeeded]
            d_time = d_len = None
            if p != baseline:
                mine = successes(group)
                d_time = paired(mine, base_ok, "time_s")
                d_len = paired(mine, base_ok, "path_length_m")
            has_barn = any(r.rec.source_kind == "barn" or "barn_score" in r.rec.metrics
                           for r in group)
            mean, std, count = _means(uniq, fin, good, keys)

            def boot(values: list[float | None]) -> Interval:
                return bootstrap_mean([_nan(v) for v in values], n_boot=n_boot,
                                      confidence=confidence, seed=seed)

            groups.append(GroupSummary(
                src, p, len(group), sum(1 for r in group if not r.rec.ok),
                sum(1 for r in group if r.rec.succeeded), len(uniq), len(good),
                wilson_interval(len(good), len(uniq), confidence),
                wilson_interval(sum(1 for r in fin if (r.metric("collisions") or 0) > 0),
                                len(fin), confidence),
                wilson_interval(sum(1 for r in fin if not r.rec.metrics.get("reached_goal")),
                                len(fin), confidence),
                boot([r.metric("time_s") for r in good]),
                boot([r.metric("path_length_m") for r in good]),
                d_time, d_len,
                boot([r.metric("barn_score") or 0.0 for r in uniq]) if has_barn else None,
                mean, std, count))
    finished = [r for r in runs if r.rec.ok]
    replays = len(finished) - len(distinct(finished, lambda r: (r.planner, r.observation())))
    return Summary(name, baseline, planner_list, source_list, groups, confidence, n_boot, seed,
                   len(records), _world_cells(runs, planner_list, source_list), replays,
                   len({(r.source, r.rec.world) for r in runs}))


def _nan(v: float | None) -> float:
    return math.nan if v is None else v


def _metric_keys(records: Sequence[RunRecord]) -> list[str]:
    keys = list(METRIC_KEYS)
    for r in records:
        keys.extend(k for k, v in r.metrics.items() if k not in keys
                    and isinstance(v, bool | int | float | np.number))
    return keys


def _means(uniq: list[_Run], fin: list[_Run], good: list[_Run], keys: Sequence[str]
           ) -> tuple[dict[str, float | None], dict[str, float | None], dict[str, int]]:
    mean: dict[str, float | None] = {}
    std: dict[str, float | None] = {}
    count: dict[str, int] = {}
    for k in keys:
        if k in SCORE_KEYS:
            if not any(k in r.rec.metrics for r in uniq):
                continue
            raw: list[float | None] = [(r.metric(k) or 0.0) if r.rec.ok else 0.0 for r in uniq]
        else:
            raw = [r.metric(k) for r in (fin if k in OUTCOME_KEYS else good)]
        vals = np.array([v for v in raw if v is not None], dtype=float)
        mean[k] = float(vals.mean()) if len(vals) else None
        std[k] = float(vals.std(ddof=1)) if len(vals) > 1 else None
        count[k] = len(vals)
    return mean, std, count


def _world_cells(runs: list[_Run], planners: Sequence[str], sources: Sequence[str]
                 ) -> list[WorldCell]:
    per: dict[tuple[str, str, str], list[_Run]] = defaultdict(list)
    worlds: dict[str, list[str]] = defaultdict(list)
    for r in runs:
        per[(r.source, str(r.rec.world), r.planner)].append(r)
        if str(r.rec.world) not in worlds[r.source]:
            worlds[r.source].append(str(r.rec.world))
    out = []
    for src in sources:
        for w in worlds.get(src, []):
            for p in planners:
                rs = per.get((src, w, p))
                if not rs:
                    continue
                fin = [r for r in rs if r.rec.ok]
                out.append(WorldCell(src, w, p, len(rs), sum(1 for r in fin if r.rec.succeeded),
                                     sum(1 for r in fin if (r.metric("collisions") or 0) > 0),
                                     len(rs) - len(fin)))
    return out


def planner_means_json(groups: Mapping[str, GroupSummary]) -> dict[str, dict[str, Any]]:
    """Per planner, the mean of every metric and the success rate with its Wilson interval.

    ``compare``'s ``summary.json``: ``{planner: {metric: mean, ..., "success_rate",
    "success_rate_low", "success_rate_high"}}``.
    """
    out: dict[str, dict[str, Any]] = {}
    for p, g in groups.items():
        row: dict[str, Any] = {k: clean_value(v) for k, v in g.mean.items()}
        row["success_rate"] = clean_value(g.value("success_rate"))
        row["success_rate_low"] = clean_value(g.success.low)
        row["success_rate_high"] = clean_value(g.success.high)
        out[p] = row
    return out


def planner_spreads_json(groups: Mapping[str, GroupSummary]) -> dict[str, dict[str, Any]]:
    """Per planner, the std of every metric and the run counts (``n``: runs per mean).

    ``compare``'s ``summary_std.json``.
    """
    out: dict[str, dict[str, Any]] = {}
    for p, g in groups.items():
        row: dict[str, Any] = {k: clean_value(v) for k, v in g.std.items()}
        row.update(runs=g.runs, errors=g.errors, successes=g.successes,
                   distinct_runs=g.distinct, distinct_successes=g.distinct_successes,
                   n=dict(g.n))
        out[p] = row
    return out
