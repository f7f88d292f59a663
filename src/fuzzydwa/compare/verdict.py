"""The paper's claims as cited data, and the rule that checks them against measured runs.

Sun et al. (2023), section 4.2 (one-way motion) and section 4.3 (round-trip motion), state that
the fuzzy DWA cuts the average planning time and path length against DWA and "A* fusion DWA".
:data:`PAPER_CLAIMS` holds each statement with the averages the paper reports beside it.

The verdict rule (:func:`judge`), written once here and quoted in the report:

* Time and length are compared **over the seeds on which both planners of a pair succeeded**
  (reached the goal within the time limit without a collision), paired by seed, so a run that
  timed out or crashed never makes a planner look faster or shorter. Identical replays (two
  seeds on which both planners drove exactly the same runs, :func:`~fuzzydwa.study.stats.
  replay_signature`) count once.
* Sign convention, everywhere: the **change** is ``(subject - baseline) / baseline * 100`` of
  the paired means and the **difference** ``subject - baseline`` per pair; negative means the
  subject is faster / shorter, which is the paper's direction (the paper's "reduces time by
  25.6%" is a change of -25.6%).
* The mean paired difference gets a seeded 95% percentile bootstrap interval
  (:func:`~fuzzydwa.study.stats.bootstrap_paired_difference`, 10 000 resamples, seed 0), the
  change its interval from the same resamples, and the pairs an exact two-sided sign test
  (``scipy.stats.binomtest``), reported beside it.
* With at least :data:`MIN_PAIRS` distinct pairs, a claim **holds** when the interval of the
  difference lies below zero (the paper's direction), **does not hold** when it lies above zero,
  and is **inconclusive** when it contains zero. With fewer pairs it is **inconclusive** whatever
  the numbers: a percentile bootstrap of 5 values of one sign always excludes zero, and an exact
  sign test cannot reach 5% below 6 pairs.
* When a planner never succeeds, when the two never succeed on the same seed, or when a planner
  was not run, there is nothing paired to compare: the claim **cannot be checked** (the reason
  says which planner failed and how: timeouts, collisions, errors). Every verdict states both
  success rates with their 95% Wilson intervals.

Algorithms here are pure: records in, verdict records out; nothing prints or plots.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

from fuzzydwa.study.stats import (
    Interval,
    SignTest,
    bootstrap_paired_difference,
    bootstrap_relative_change,
    distinct,
    replay_signature,
    sign_test,
    wilson_interval,
)

__all__ = [
    "ScenarioKind",
    "PaperClaim",
    "PAPER_CLAIMS",
    "PAPER_ORDER",
    "SUBJECT",
    "PAPER_BASELINES",
    "CLAIM_METRICS",
    "VerdictStatus",
    "MIN_PAIRS",
    "CONFIDENCE",
    "N_BOOT",
    "SIGN_CONVENTION",
    "OutcomeCounts",
    "outcome_counts",
    "PairStats",
    "ClaimVerdict",
    "OrderingCheck",
    "Verdict",
    "scenario_kind",
    "claims_for",
    "pair_values",
    "paired_stats",
    "judge",
    "status_label",
    "ordering_check",
    "compute_verdict",
    "change_sentence",
]

ScenarioKind = Literal["one-way", "round-trip"]

SUBJECT = "fuzzy-dwa"
"""The planner the paper proposes (the subject of every claim)."""

PAPER_BASELINES: tuple[str, ...] = ("dwa", "astar-dwa")
"""The paper's baselines: classic DWA and A* fusion DWA (Pang et al.)."""

PAPER_ORDER: tuple[str, ...] = (SUBJECT, "astar-dwa", "dwa")
"""The paper's ordering by both time and length, best first (sections 4.2 and 4.3)."""

CLAIM_METRICS: tuple[str, ...] = ("time_s", "path_length_m")
"""Metrics the claims are about: planning time (simulated s) and path length (m)."""

MIN_PAIRS = 6
"""Distinct pairs a claim needs before its interval may decide it (see the module docstring)."""

CONFIDENCE = 0.95
"""Coverage of every interval."""

N_BOOT = 10_000
"""Bootstrap resamples (seeded: the same records give the same verdict)."""

SIGN_CONVENTION = ("change = (subject - baseline) / baseline * 100 of the paired means, "
                   "difference = subject - baseline per pair; negative: the subject is "
                   "faster / shorter (the paper's direction)")
"""The sign convention of every change and difference (verdict JSON, report, console)."""

_METRIC_WORDS = {"time_s": ("planning time", "s", "faster", "slower"),
                 "path_length_m": ("path length", "m", "shorter", "longer")}


@dataclass(frozen=True)
class PaperClaim:
    """One reduction the paper states, with the averages it reports beside it.

    Attributes:
        kind: the experiment, ``"one-way"`` (section 4.2) or ``"round-trip"`` (section 4.3).
        baseline: planner name of the baseline (``"dwa"`` or ``"astar-dwa"``).
        metric: ``"time_s"`` (the paper's "planning time") or ``"path_length_m"``.
        reduction_pct: the reduction the paper states in its text (%).
        paper_baseline_mean: the paper's average for the baseline (s or m).
        paper_subject_mean: the paper's average for the fuzzy DWA (s or m).
        source: where the numbers are stated.
    """

    kind: ScenarioKind
    baseline: str
    metric: str
    reduction_pct: float
    paper_baseline_mean: float
    paper_subject_mean: float
    source: str

    @property
    def derived_pct(self) -> float:
        """The reduction recomputed from the paper's own averages (%).

        It differs from :attr:`reduction_pct` for three of the eight claims (e.g. one-way time
        against DWA: 25.6% stated, 24.4% from 64.58 s and 48.84 s); the report shows both.
        """
        return (self.paper_baseline_mean - self.paper_subject_mean) / \
            self.paper_baseline_mean * 100.0

    @property
    def change_pct(self) -> float:
        """The stated reduction as a change (:data:`SIGN_CONVENTION`): -25.6 for "25.6% less"."""
        return -self.reduction_pct

    def describe(self) -> str:
        """``"cuts planning time against dwa by 25.6% (paper: 64.58 s -> 48.84 s)"``."""
        word, unit, _, _ = _METRIC_WORDS[self.metric]
        return (f"cuts {word} against {self.baseline} by {self.reduction_pct:.1f}% "
                f"(paper: {self.paper_baseline_mean:.2f} {unit} -> "
                f"{self.paper_subject_mean:.2f} {unit})")


_S42 = "Sun et al. 2023, section 4.2 (one-way motion)"
_S43 = "Sun et al. 2023, section 4.3 (round-trip motion)"

PAPER_CLAIMS: tuple[PaperClaim, ...] = (
    PaperClaim("one-way", "dwa", "time_s", 25.6, 64.58, 48.84, _S42),
    PaperClaim("one-way", "astar-dwa", "time_s", 13.8, 56.70, 48.84, _S42),
    PaperClaim("one-way", "dwa", "path_length_m", 10.2, 34.57, 31.02, _S42),
    PaperClaim("one-way", "astar-dwa", "path_length_m", 3.7, 32.22, 31.02, _S42),
    PaperClaim("round-trip", "dwa", "time_s", 22.6, 66.23, 49.57, _S43),
    PaperClaim("round-trip", "astar-dwa", "time_s", 4.5, 51.88, 49.57, _S43),
    PaperClaim("round-trip", "dwa", "path_length_m", 3.3, 38.73, 36.63, _S43),
    PaperClaim("round-trip", "astar-dwa", "path_length_m", 2.2, 37.45, 36.63, _S43),
)
"""Every time/length reduction the paper states for the fuzzy DWA (eight claims)."""


def scenario_kind(name: str) -> ScenarioKind | None:
    """The paper experiment a scenario reconstructs, from its name.

    Names starting with ``paper-one-way`` are the one-way experiment, names starting with
    ``paper-round-trip`` the round-trip one; any other scenario has no paper numbers.
    """
    if name.startswith("paper-one-way"):
        return "one-way"
    if name.startswith("paper-round-trip"):
        return "round-trip"
    return None


def claims_for(kind: ScenarioKind | None) -> tuple[PaperClaim, ...]:
    """The paper's claims for a scenario kind (none for other scenarios)."""
    return tuple(c for c in PAPER_CLAIMS if c.kind == kind) if kind is not None else ()


class VerdictStatus(enum.Enum):
    """The possible verdicts on a claim."""

    HOLDS = "holds"
    DOES_NOT_HOLD = "does not hold"
    INCONCLUSIVE = "inconclusive"
    CANNOT_BE_CHECKED = "cannot be checked"


@dataclass(frozen=True)
class OutcomeCounts:
    """How one planner's runs ended.

    Attributes:
        runs: runs (errors included).
        errors: runs that raised.
        successes: runs that reached the goal without a collision.
        collided: finished runs with at least one collision.
        timeouts: finished runs that did not reach the goal.
        timeouts_collided: of the timeouts, those with a collision.
        distinct: distinct runs (identical replays once; each error counts).
        distinct_successes: distinct successful runs.
    """

    runs: int = 0
    errors: int = 0
    successes: int = 0
    collided: int = 0
    timeouts: int = 0
    timeouts_collided: int = 0
    distinct: int = 0
    distinct_successes: int = 0

    @property
    def success_ci(self) -> Interval:
        """Success share of the distinct runs with its 95% Wilson interval."""
        return wilson_interval(self.distinct_successes, self.distinct, CONFIDENCE)

    def rate_text(self) -> str:
        """``"17/20 [0.64, 0.95]"`` (distinct runs when replays were merged), or "not run"."""
        if not self.runs:
            return "not run"
        ci = self.success_ci
        text = f"{self.successes}/{self.runs} [{ci.low:.2f}, {ci.high:.2f}]"
        if self.distinct != self.runs:
            text += f" ({self.distinct_successes}/{self.distinct} distinct)"
        return text

    def failure_text(self) -> str:
        """How the failed runs ended: ``"3 timeouts, 1 of them with a collision; 1 error"``."""
        parts: list[str] = []
        if self.timeouts:
            t = f"{self.timeouts} timeout{'s' if self.timeouts != 1 else ''}"
            if self.timeouts_collided:
                t += (f", {self.timeouts_collided} of them with a collision"
                      if self.timeouts != 1 else " with a collision")
            parts.append(t)
        reached_collided = self.collided - self.timeouts_collided
        if reached_collided:
            parts.append(f"{reached_collided} reached the goal after a collision")
        if self.errors:
            parts.append(f"{self.errors} error{'s' if self.errors != 1 else ''}")
        return "; ".join(parts) or "no failures"


def _ok(rec: Mapping[str, Any]) -> bool:
    return rec.get("status", "ok") == "ok"


def _succeeded(rec: Mapping[str, Any]) -> bool:
    return _ok(rec) and bool(rec.get("success"))


def _run_key(rec: Mapping[str, Any]) -> tuple[Any, ...]:
    """Identical replays share a key; every error is its own run."""
    if not _ok(rec):
        return ("error", rec.get("seed"))
    return ("ok", *replay_signature(rec))


def outcome_counts(records: Iterable[Mapping[str, Any]]) -> OutcomeCounts:
    """:class:`OutcomeCounts` of one planner's run records."""
    recs = list(records)
    ok = [r for r in recs if _ok(r)]
    collided = [r for r in ok if (r.get("collisions") or 0) > 0]
    timeouts = [r for r in ok if not r.get("reached_goal", r.get("success"))]
    uniq = distinct(recs, _run_key)
    return OutcomeCounts(len(recs), len(recs) - len(ok), sum(_succeeded(r) for r in ok),
                         len(collided), len(timeouts),
                         sum((r.get("collisions") or 0) > 0 for r in timeouts), len(uniq),
                         sum(_succeeded(r) for r in uniq))


_NO_INTERVAL = Interval(math.nan, math.nan, math.nan, 0)
_NO_SIGN = SignTest(0, 0, 0, math.nan)


@dataclass(frozen=True)
class PairStats:
    """One metric of a subject planner against one baseline, paired by seed.

    Attributes:
        subject, baseline: planner names.
        metric: the metric compared.
        subject_counts, baseline_counts: how each planner's runs ended.
        seeds: seeds on which both succeeded, sorted.
        distinct_seeds: of those, one per group of identical replays (the observations).
        subject_values, baseline_values: ``metric`` on ``distinct_seeds``.
        difference: mean of ``subject - baseline`` over the distinct pairs, 95% bootstrap.
        change: ``(subject mean - baseline mean) / baseline mean * 100``, 95% bootstrap.
        sign: the sign test of the distinct pairs (``below``: the subject was lower).
    """

    subject: str
    baseline: str
    metric: str
    subject_counts: OutcomeCounts = field(default_factory=OutcomeCounts)
    baseline_counts: OutcomeCounts = field(default_factory=OutcomeCounts)
    seeds: tuple[int, ...] = ()
    distinct_seeds: tuple[int, ...] = ()
    subject_values: tuple[float, ...] = ()
    baseline_values: tuple[float, ...] = ()
    difference: Interval = _NO_INTERVAL
    change: Interval = _NO_INTERVAL
    sign: SignTest = _NO_SIGN

    @property
    def n_pairs(self) -> int:
        """Seeds on which both succeeded."""
        return len(self.seeds)

    @property
    def n(self) -> int:
        """Distinct pairs: the observations the interval rests on."""
        return len(self.distinct_seeds)

    @property
    def subject_runs(self) -> int:
        """Runs of the subject (errors included)."""
        return self.subject_counts.runs

    @property
    def baseline_runs(self) -> int:
        """Runs of the baseline (errors included)."""
        return self.baseline_counts.runs

    @property
    def subject_successes(self) -> int:
        """Successful runs of the subject."""
        return self.subject_counts.successes

    @property
    def baseline_successes(self) -> int:
        """Successful runs of the baseline."""
        return self.baseline_counts.successes

    @property
    def subject_mean(self) -> float:
        """Mean of the subject's values over the distinct pairs (NaN without pairs)."""
        return float(sum(self.subject_values) / self.n) if self.n else math.nan

    @property
    def baseline_mean(self) -> float:
        """Mean of the baseline's values over the distinct pairs (NaN without pairs)."""
        return float(sum(self.baseline_values) / self.n) if self.n else math.nan

    @property
    def wins(self) -> int:
        """Distinct pairs in which the subject's value is strictly lower."""
        return self.sign.below

    @property
    def subject_success_rate(self) -> float:
        """Share of the subject's runs that succeeded (NaN when it was not run)."""
        return self.subject_successes / self.subject_runs if self.subject_runs else math.nan

    @property
    def baseline_success_rate(self) -> float:
        """Share of the baseline's runs that succeeded (NaN when it was not run)."""
        return self.baseline_successes / self.baseline_runs if self.baseline_runs else math.nan

    @property
    def change_pct(self) -> float:
        """The change of the paired means (%; negative: the subject is lower; NaN if none)."""
        return self.change.estimate if self.n else math.nan

    @property
    def reduction_pct(self) -> float:
        """The paper's measure, ``-change_pct`` (positive: the subject is lower)."""
        return -self.change_pct


@dataclass(frozen=True)
class ClaimVerdict:
    """The verdict on one claim: "``subject`` has a lower ``metric`` than ``baseline``".

    Attributes:
        stats: the paired numbers the verdict rests on.
        status: holds, does not hold, inconclusive, or cannot be checked.
        reason: one sentence with the numbers.
        paper: the paper's statement, for paper scenarios.
    """

    stats: PairStats
    status: VerdictStatus
    reason: str
    paper: PaperClaim | None = None

    @property
    def claim(self) -> str:
        """The claim in words."""
        s = self.stats
        word, _, better, _ = _METRIC_WORDS.get(s.metric, (s.metric, "", "lower", "higher"))
        if self.paper is not None:
            return f"{s.subject} {self.paper.describe()}"
        return f"{s.subject} is {better} ({word}) than {s.baseline}"

    @property
    def label(self) -> str:
        """The status as shown: ``"inconclusive (n = 3, fewer than 6 pairs)"`` says why."""
        return status_label(self.status, self.stats.n)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (NaN as None); changes and differences per :data:`SIGN_CONVENTION`."""
        s = self.stats
        p = self.paper
        return {
            "subject": s.subject, "baseline": s.baseline, "metric": s.metric,
            "claim": self.claim, "status": self.status.value, "label": self.label,
            "reason": self.reason,
            "n": s.n, "n_pairs": s.n_pairs, "paired_seeds": list(s.seeds),
            "distinct_seeds": list(s.distinct_seeds),
            "subject_mean": _num(s.subject_mean), "baseline_mean": _num(s.baseline_mean),
            "difference": _iv(s.difference if s.n else None),
            "change_pct": _iv(s.change if s.n else None),
            "confidence": CONFIDENCE, "n_boot": N_BOOT,
            "sign_test": {"p_value": _num(s.sign.p_value), "subject_lower": s.sign.below,
                          "subject_higher": s.sign.above, "ties": s.sign.ties},
            "p_value": _num(s.sign.p_value),
            "paper_reduction_pct": p.reduction_pct if p else None,
            "paper_change_pct": p.change_pct if p else None,
            "paper_derived_change_pct": _num(-p.derived_pct) if p else None,
            "paper_baseline_mean": p.paper_baseline_mean if p else None,
            "paper_subject_mean": p.paper_subject_mean if p else None,
            "subject_runs": s.subject_runs, "baseline_runs": s.baseline_runs,
            "subject_successes": s.subject_successes,
            "baseline_successes": s.baseline_successes,
            "subject_success_ci": _iv(s.subject_counts.success_ci
                                      if s.subject_counts.distinct else None),
            "baseline_success_ci": _iv(s.baseline_counts.success_ci
                                       if s.baseline_counts.distinct else None),
        }


@dataclass(frozen=True)
class OrderingCheck:
    """The paper's ordering (fuzzy-dwa < astar-dwa < dwa) of one metric, checked on our runs.

    Attributes:
        metric: the metric ordered.
        paper_order: the paper's order, best first.
        seeds: seeds on which every planner of the order succeeded.
        means: mean of ``metric`` per planner over the distinct ones of those seeds.
        status: holds when every neighbour in the order is shown lower than the next (paired
            interval below zero), does not hold when one is shown higher, else inconclusive.
        reason: one sentence with the numbers.
        steps: ``(better, worse, difference)`` per neighbouring pair of the paper's order.
        n: distinct seeds (identical replays once).
    """

    metric: str
    paper_order: tuple[str, ...]
    seeds: tuple[int, ...]
    means: Mapping[str, float]
    status: VerdictStatus
    reason: str
    steps: tuple[tuple[str, str, Interval], ...] = ()
    n: int = 0

    @property
    def measured_order(self) -> tuple[str, ...]:
        """Planners by mean over the common seeds, best first (empty without common seeds)."""
        if not self.seeds:
            return ()
        return tuple(sorted(self.paper_order, key=lambda p: self.means[p]))

    @property
    def label(self) -> str:
        """The status as shown (``"inconclusive (n = 3, fewer than 6 pairs)"``)."""
        return status_label(self.status, self.n)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return {"metric": self.metric, "paper_order": list(self.paper_order),
                "measured_order": list(self.measured_order), "seeds": list(self.seeds),
                "n": self.n, "means": {k: _num(v) for k, v in self.means.items()},
                "steps": [{"better": a, "worse": b, "difference": _iv(iv)}
                          for a, b, iv in self.steps],
                "status": self.status.value, "label": self.label, "reason": self.reason}


@dataclass(frozen=True)
class Verdict:
    """Every claim checked on one scenario.

    Attributes:
        scenario: scenario name.
        kind: the paper experiment it reconstructs, or None.
        subject: the planner the claims are about.
        claims: one verdict per (baseline, metric).
        orderings: the paper's ordering per metric (paper scenarios with all three planners).
        notes: why some claims could not be set up (e.g. the subject was not run).
    """

    scenario: str
    kind: ScenarioKind | None
    subject: str
    claims: tuple[ClaimVerdict, ...]
    orderings: tuple[OrderingCheck, ...] = ()
    notes: tuple[str, ...] = field(default_factory=tuple)

    def baselines(self) -> list[str]:
        """Baselines in the order the claims name them."""
        out: list[str] = []
        for c in self.claims:
            if c.stats.baseline not in out:
                out.append(c.stats.baseline)
        return out

    def find(self, baseline: str, metric: str) -> ClaimVerdict | None:
        """The verdict for one baseline and metric, if checked."""
        for c in self.claims:
            if c.stats.baseline == baseline and c.stats.metric == metric:
                return c
        return None

    def counts(self) -> dict[VerdictStatus, int]:
        """Claims per status."""
        return {st: sum(c.status is st for c in self.claims) for st in VerdictStatus}

    def sentences(self) -> list[str]:
        """Paper-style sentences, one per baseline ("reduces time by X% (95% CI ...)")."""
        out = []
        for b in self.baselines():
            t, length = self.find(b, "time_s"), self.find(b, "path_length_m")
            out.append(change_sentence(self.subject, b, t.stats if t else None,
                                       length.stats if length else None))
        return out

    def table(self, compact: bool = False) -> tuple[tuple[str, ...], list[tuple[str, ...]]]:
        """The claims as a table: ``(columns, rows)`` of text, one row per claim.

        What a reader wants first: each claim's paper number (on the paper's scenarios), our
        change and difference with their 95% intervals, the pairs, the sign test and the
        success rates, and the verdict; :meth:`notes_after_table` says what the table cannot.
        ``compact`` (a terminal) leaves out the difference and the success intervals.
        """
        paper = self.kind is not None
        columns = ("claim", *(("paper",) if paper else ()), "change [95% CI]",
                   *(() if compact else ("difference [95% CI]",)), "n", "sign test p",
                   f"success {self.subject} / baseline", "verdict")
        rows = []
        for c in self.claims:
            s = c.stats
            word, unit, _, _ = _METRIC_WORDS.get(s.metric, (s.metric, "", "", ""))
            cells = [f"{word.split()[-1]} vs {s.baseline}"]
            if paper:
                p = c.paper
                cells.append(f"{p.change_pct:+.1f}% ({p.paper_baseline_mean:.2f} -> "
                             f"{p.paper_subject_mean:.2f} {unit})" if p is not None else "n/a")
            ch, d = s.change, s.difference
            cells.append(f"{ch.estimate:+.1f}% [{ch.low:+.1f}, {ch.high:+.1f}]" if s.n
                         else "n/a")
            if not compact:
                cells.append(f"{d.estimate:+.2f} {unit} [{d.low:+.2f}, {d.high:+.2f}]" if s.n
                             else "n/a")
            sc, bc = s.subject_counts, s.baseline_counts
            rates = (f"{sc.successes}/{sc.runs} / {bc.successes}/{bc.runs}" if compact
                     else f"{sc.rate_text()} / {bc.rate_text()}")
            cells += [str(s.n), _p_phrase(s.sign.p_value).removeprefix("p ").removeprefix("= "),
                      rates, c.label]
            rows.append(tuple(cells))
        return columns, rows

    def notes_after_table(self) -> list[str]:
        """The few lines a reader needs after :meth:`table`, in the paper's words.

        One sentence per baseline (:meth:`sentences`), the paper's ordering per metric, why a
        claim cannot be checked, a claim that holds for a planner that succeeded less often,
        and the notes. Each claim's full reason is in :meth:`to_dict` (``verdict.json``).
        """
        out = self.sentences()
        for o in self.orderings:
            word = _METRIC_WORDS.get(o.metric, (o.metric,))[0]
            measured = " < ".join(o.measured_order) or "n/a"
            out.append(f"The paper's order of {word}, {' < '.join(o.paper_order)}: "
                       f"{o.label}; measured {measured} over {o.n} common seeds.")
        for c in self.claims:
            word = _METRIC_WORDS.get(c.stats.metric, (c.stats.metric,))[0]
            if c.status is VerdictStatus.CANNOT_BE_CHECKED:
                out.append(f"{word.capitalize()} vs {c.stats.baseline} cannot be checked: "
                           f"{c.reason}")
            elif c.status is VerdictStatus.HOLDS and \
                    c.stats.subject_success_rate < c.stats.baseline_success_rate:
                out.append(f"{word.capitalize()} vs {c.stats.baseline} holds, but "
                           f"{c.stats.subject} succeeded less often.")
        out += [f"Note: {n}" for n in self.notes]
        return out

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return {"scenario": self.scenario, "kind": self.kind, "subject": self.subject,
                "sign_convention": SIGN_CONVENTION, "confidence": CONFIDENCE,
                "n_boot": N_BOOT, "min_pairs": MIN_PAIRS,
                "claims": [c.to_dict() for c in self.claims],
                "orderings": [o.to_dict() for o in self.orderings],
                "sentences": self.sentences(), "notes": list(self.notes)}


def _num(v: float | None) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


def _iv(iv: Interval | None) -> dict[str, Any] | None:
    if iv is None or not iv.defined:
        return None
    return {"estimate": _num(iv.estimate), "low": _num(iv.low), "high": _num(iv.high),
            "n": iv.n}


def _value(rec: Mapping[str, Any], metric: str) -> float | None:
    v = rec.get(metric)
    if v is None:
        return None
    f = float(v)
    return f if math.isfinite(f) else None


def pair_values(subject: str, baseline: str, metric: str, seeds: Sequence[int],
                subject_values: Sequence[float], baseline_values: Sequence[float], *,
                subject_counts: OutcomeCounts | None = None,
                baseline_counts: OutcomeCounts | None = None,
                distinct_seeds: Sequence[int] | None = None, n_boot: int = N_BOOT,
                seed: int = 0) -> PairStats:
    """:class:`PairStats` from paired values (one per distinct seed, in the same order).

    Args:
        subject: the planner the claim is about.
        baseline: the planner it is compared with.
        metric: the metric compared.
        seeds: every seed on which both succeeded.
        subject_values: the subject's values on ``distinct_seeds``.
        baseline_values: the baseline's values on ``distinct_seeds``.
        subject_counts: how the subject's runs ended (default: all ``seeds`` successful).
        baseline_counts: how the baseline's runs ended (same default).
        distinct_seeds: the seeds the values belong to (default: ``seeds``).
        n_boot: bootstrap resamples.
        seed: bootstrap seed.
    """
    d_seeds = tuple(int(s) for s in (seeds if distinct_seeds is None else distinct_seeds))
    sv = tuple(float(v) for v in subject_values)
    bv = tuple(float(v) for v in baseline_values)
    if not (len(sv) == len(bv) == len(d_seeds)):
        raise ValueError(f"paired values differ in length: {len(sv)}, {len(bv)}, "
                         f"{len(d_seeds)} seeds")
    n_all = len(seeds)
    default = OutcomeCounts(n_all, 0, n_all, 0, 0, 0, len(d_seeds), len(d_seeds))
    diff = bootstrap_paired_difference(sv, bv, n_boot=n_boot, confidence=CONFIDENCE,
                                       seed=seed) if sv else _NO_INTERVAL
    change = bootstrap_relative_change(sv, bv, n_boot=n_boot, confidence=CONFIDENCE,
                                       seed=seed) if sv else _NO_INTERVAL
    return PairStats(subject, baseline, metric, subject_counts or default,
                     baseline_counts or default, tuple(int(s) for s in seeds), d_seeds, sv, bv,
                     diff, change, sign_test(sv, bv) if sv else _NO_SIGN)


def paired_stats(records: Iterable[Mapping[str, Any]], subject: str, baseline: str,
                 metric: str, *, n_boot: int = N_BOOT, seed: int = 0) -> PairStats:
    """Paired numbers of ``subject`` against ``baseline`` on ``metric``.

    Args:
        records: one mapping per run with ``planner``, ``seed``, ``status`` (``"ok"`` or
            ``"error"``; missing means ok), ``success`` and the metric (and, for the failure
            texts and replay detection, ``reached_goal``, ``collisions`` and the other
            deterministic metrics of :data:`~fuzzydwa.study.stats.REPLAY_KEYS`).
        subject: the planner the claim is about.
        baseline: the planner it is compared with.
        metric: a metric key (lower is better).
        n_boot: bootstrap resamples.
        seed: bootstrap seed.
    """
    recs = list(records)
    sub = [r for r in recs if r["planner"] == subject]
    base = [r for r in recs if r["planner"] == baseline]
    sub_ok = {int(r["seed"]): r for r in sub if _succeeded(r) and _value(r, metric) is not None}
    base_ok = {int(r["seed"]): r for r in base if _succeeded(r)
               and _value(r, metric) is not None}
    seeds = tuple(sorted(set(sub_ok) & set(base_ok)))
    d_seeds = distinct(seeds, lambda s: (replay_signature(sub_ok[s]),
                                         replay_signature(base_ok[s])))
    return pair_values(subject, baseline, metric, seeds,
                       [_value(sub_ok[s], metric) or 0.0 for s in d_seeds],
                       [_value(base_ok[s], metric) or 0.0 for s in d_seeds],
                       subject_counts=outcome_counts(sub), baseline_counts=outcome_counts(base),
                       distinct_seeds=d_seeds, n_boot=n_boot, seed=seed)


def status_label(status: VerdictStatus, n: int) -> str:
    """A status as a reader sees it; an inconclusive one says why, with its number of pairs.

    ``"inconclusive (n = 5, fewer than 6 pairs)"``, ``"inconclusive (n = 18, interval
    includes 0)"``; any other status is its value.
    """
    if status is not VerdictStatus.INCONCLUSIVE:
        return status.value
    why = f"fewer than {MIN_PAIRS} pairs" if n < MIN_PAIRS else "interval includes 0"
    return f"inconclusive (n = {n}, {why})"


def _decide(diff: Interval, n: int) -> VerdictStatus:
    """The interval rule: below zero holds, above zero does not hold, else inconclusive."""
    if n < MIN_PAIRS or not diff.defined:
        return VerdictStatus.INCONCLUSIVE
    if diff.high < 0:
        return VerdictStatus.HOLDS
    if diff.low > 0:
        return VerdictStatus.DOES_NOT_HOLD
    return VerdictStatus.INCONCLUSIVE


def _p_phrase(p: float) -> str:
    """``"p = 0.041"``, ``"p < 0.0001"``, ``"p n/a"``."""
    if not math.isfinite(p):
        return "p n/a"
    return "p < 0.0001" if p < 1e-4 else f"p = {p:.4f}" if p < 0.01 else f"p = {p:.3f}"


def judge(stats: PairStats, paper: PaperClaim | None = None) -> ClaimVerdict:
    """Apply the verdict rule (see the module docstring) to one pair of planners.

    Args:
        stats: paired numbers from :func:`paired_stats`.
        paper: the paper's statement, when the scenario reconstructs a paper experiment.
    """
    s = stats
    word, unit, better, worse = _METRIC_WORDS.get(s.metric, (s.metric, "", "lower", "higher"))
    sc, bc = s.subject_counts, s.baseline_counts
    rates = f"success {s.subject} {sc.rate_text()}, {s.baseline} {bc.rate_text()}"
    unchecked = VerdictStatus.CANNOT_BE_CHECKED
    if not sc.runs or not bc.runs:
        missing = s.subject if not sc.runs else s.baseline
        return ClaimVerdict(s, unchecked, f"{missing} was not run ({rates}).", paper)
    if not sc.successes and not bc.successes:
        return ClaimVerdict(s, unchecked, f"neither planner ever succeeded ({s.subject}: "
                            f"{sc.failure_text()}; {s.baseline}: {bc.failure_text()}), so there "
                            f"is no {word} to compare ({rates}).", paper)
    if not sc.successes or not bc.successes:
        never, other = (s.subject, s.baseline) if not sc.successes else (s.baseline, s.subject)
        how = (sc if not sc.successes else bc).failure_text()
        return ClaimVerdict(s, unchecked, f"{never} never succeeded ({how}) while {other} "
                            f"did, so there is no paired {word} to compare ({rates}).", paper)
    if not s.n_pairs:
        return ClaimVerdict(s, unchecked, f"the two planners never succeeded on the same seed "
                            f"({rates}).", paper)
    d, ch = s.difference, s.change
    replays = s.n_pairs - s.n
    over = (f"over {s.n} seed{'s' if s.n != 1 else ''} where both succeeded"
            + (f" ({replays} identical replay{'s' if replays != 1 else ''} counted once)"
               if replays else ""))
    nums = (f"{s.subject} {s.subject_mean:.2f} {unit} vs {s.baseline} {s.baseline_mean:.2f} "
            f"{unit}, change {ch.estimate:+.1f}% [{ch.low:+.1f}, {ch.high:+.1f}], difference "
            f"{d.estimate:+.2f} {unit} [{d.low:+.2f}, {d.high:+.2f}] (95% bootstrap); "
            f"{s.subject} {better} on {s.sign.below}/{s.n}"
            + (f" ({s.sign.ties} tied)" if s.sign.ties else "")
            + f", sign test {_p_phrase(s.sign.p_value)}")
    if paper is not None:
        nums += (f"; paper: {paper.change_pct:+.1f}% ({paper.paper_baseline_mean:.2f} -> "
                 f"{paper.paper_subject_mean:.2f} {unit})")
    status = _decide(d, s.n)
    if s.n < MIN_PAIRS:
        why = f"fewer than {MIN_PAIRS} distinct pairs, too few to tell"
    elif status is VerdictStatus.HOLDS:
        why = f"the interval lies below zero: {s.subject} is {better}"
    elif status is VerdictStatus.DOES_NOT_HOLD:
        why = f"the interval lies above zero: {s.subject} is {worse}"
    else:
        why = "the interval contains zero: no difference shown"
    reason = f"{why}; {over}: {nums}; {rates}."
    if status is VerdictStatus.HOLDS and s.subject_success_rate < s.baseline_success_rate:
        reason = reason[:-1] + f"; note that {s.subject} succeeded less often."
    return ClaimVerdict(s, status, reason, paper)


def ordering_check(records: Iterable[Mapping[str, Any]], metric: str,
                   order: Sequence[str] = PAPER_ORDER, *, n_boot: int = N_BOOT,
                   seed: int = 0) -> OrderingCheck:
    """Whether ``metric`` over the seeds every planner solved follows ``order`` (best first).

    Each neighbouring pair of ``order`` is compared like a claim (paired bootstrap interval of
    the difference over the common seeds, identical replays once, at least :data:`MIN_PAIRS`).
    """
    recs = list(records)
    per: dict[str, dict[int, Mapping[str, Any]]] = {}
    for p in order:
        per[p] = {int(r["seed"]): r for r in recs if r["planner"] == p and _succeeded(r)
                  and _value(r, metric) is not None}
    common = set.intersection(*(set(v) for v in per.values())) if per else set()
    seeds = tuple(sorted(common))
    word, unit, _, _ = _METRIC_WORDS.get(metric, (metric, "", "", ""))
    paper_txt = " < ".join(order)
    if not seeds:
        return OrderingCheck(metric, tuple(order), (), {}, VerdictStatus.CANNOT_BE_CHECKED,
                             f"no seed on which all of {', '.join(order)} succeeded.")
    d_seeds = distinct(seeds, lambda s: tuple(replay_signature(per[p][s]) for p in order))
    vals = {p: [_value(per[p][s], metric) or 0.0 for s in d_seeds] for p in order}
    means = {p: sum(v) / len(v) for p, v in vals.items()}
    steps: list[tuple[str, str, Interval]] = []
    statuses = []
    for a, b in zip(order, order[1:], strict=False):
        iv = bootstrap_paired_difference(vals[a], vals[b], n_boot=n_boot,
                                         confidence=CONFIDENCE, seed=seed)
        steps.append((a, b, iv))
        statuses.append(_decide(iv, len(d_seeds)))
    if all(st is VerdictStatus.HOLDS for st in statuses):
        status = VerdictStatus.HOLDS
    elif any(st is VerdictStatus.DOES_NOT_HOLD for st in statuses):
        status = VerdictStatus.DOES_NOT_HOLD
    else:
        status = VerdictStatus.INCONCLUSIVE
    measured = sorted(order, key=lambda p: means[p])
    nums = ", ".join(f"{p} {means[p]:.2f} {unit}" for p in order)
    diffs = "; ".join(f"{a} - {b} {iv.estimate:+.2f} {unit} [{iv.low:+.2f}, {iv.high:+.2f}]"
                      for a, b, iv in steps)
    few = f" (fewer than {MIN_PAIRS}: too few to tell)" if len(d_seeds) < MIN_PAIRS else ""
    return OrderingCheck(metric, tuple(order), seeds, means, status,
                         f"{word} over {len(d_seeds)} common seeds{few}: {nums}; paired "
                         f"differences {diffs}; measured order {' < '.join(measured)} (paper: "
                         f"{paper_txt}).", tuple(steps), len(d_seeds))


def compute_verdict(scenario: str, records: Iterable[Mapping[str, Any]],
                    planners: Sequence[str], *, subject: str = SUBJECT, n_boot: int = N_BOOT,
                    seed: int = 0) -> Verdict:
    """Check every claim that applies to ``scenario`` on the given run records.

    Paper scenarios (see :func:`scenario_kind`) get the paper's claims for their kind, one per
    baseline and metric, even for a planner that was not run (it "cannot be checked"), plus
    the ordering check when all three paper planners ran. Other scenarios get "``subject`` is
    faster / shorter than each other planner" without paper numbers.

    Args:
        scenario: scenario name.
        records: run records (see :func:`paired_stats`).
        planners: planners that were run.
        subject: the planner the claims are about.
        n_boot: bootstrap resamples.
        seed: bootstrap seed.
    """
    recs = list(records)
    kind = scenario_kind(scenario)
    notes: list[str] = []
    verdicts: list[ClaimVerdict] = []

    def stats(b: str, m: str) -> PairStats:
        return paired_stats(recs, subject, b, m, n_boot=n_boot, seed=seed)

    if kind is not None:
        for claim in claims_for(kind):
            verdicts.append(judge(stats(claim.baseline, claim.metric), claim))
        orderings: tuple[OrderingCheck, ...] = ()
        order = (subject, *PAPER_ORDER[1:])  # the subject stands for the paper's fuzzy DWA
        if all(p in planners for p in order):
            orderings = tuple(ordering_check(recs, m, order, n_boot=n_boot, seed=seed)
                              for m in CLAIM_METRICS)
        else:
            notes.append("the paper's ordering needs all of " + ", ".join(order) + ".")
        return Verdict(scenario, kind, subject, tuple(verdicts), orderings, tuple(notes))
    if subject not in planners:
        notes.append(f"{subject} was not run, so there is nothing to compare it with.")
        return Verdict(scenario, None, subject, (), (), tuple(notes))
    for b in planners:
        if b == subject:
            continue
        for m in CLAIM_METRICS:
            verdicts.append(judge(stats(b, m)))
    if not verdicts:
        notes.append(f"only {subject} was run: no baseline to compare with.")
    return Verdict(scenario, None, subject, tuple(verdicts), (), tuple(notes))


def change_sentence(subject: str, baseline: str, time: PairStats | None,
                    length: PairStats | None) -> str:
    """The paper's phrasing with intervals: "Against dwa, fuzzy-dwa reduces time by X% (...)".

    The verb follows the interval (:data:`MIN_PAIRS` pairs or more): "reduces" when it lies
    below zero, "increases" when above, "does not measurably change" when it contains zero;
    with fewer pairs the change is given as "too few pairs to tell". A metric without paired
    runs is named as one that cannot be compared.
    """
    said, unsaid = [], []
    n = 0
    for label, st in (("time", time), ("length", length)):
        if st is None or not st.n or not math.isfinite(st.change_pct):
            unsaid.append(label)
            continue
        n = max(n, st.n)
        ch = st.change
        status = _decide(st.difference, st.n)
        if st.n < MIN_PAIRS:
            said.append(f"changes {label} by {ch.estimate:+.1f}% (too few pairs to tell)")
        elif status is VerdictStatus.HOLDS:
            said.append(f"reduces {label} by {-ch.estimate:.1f}% (95% CI {-ch.high:.1f} to "
                        f"{-ch.low:.1f}%)")
        elif status is VerdictStatus.DOES_NOT_HOLD:
            said.append(f"increases {label} by {ch.estimate:.1f}% (95% CI {ch.low:.1f} to "
                        f"{ch.high:.1f}%)")
        else:
            said.append(f"does not measurably change {label} ({ch.estimate:+.1f}%, 95% CI "
                        f"{ch.low:+.1f} to {ch.high:+.1f}%)")
    if not said:
        return (f"Against {baseline}, {subject}'s {' and '.join(unsaid)} cannot be compared "
                f"(no seed on which both succeeded).")
    text = f"Against {baseline}, {subject} {' and '.join(said)} (over {n} " \
           f"seed{'s' if n != 1 else ''} where both succeeded)"
    if unsaid:
        text += f"; its {' and '.join(unsaid)} cannot be compared"
    return text + "."
