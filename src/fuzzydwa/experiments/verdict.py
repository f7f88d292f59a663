"""The paper's claims as cited data, and the rule that checks them against measured runs.

Sun et al. (2023), section 4.2 (one-way motion) and section 4.3 (round-trip motion), state that
the fuzzy DWA cuts the average planning time and path length against DWA and "A* fusion DWA".
:data:`PAPER_CLAIMS` holds each statement with the averages the paper reports beside it.

The verdict rule (:func:`judge`), written once here and quoted in the report:

* Time and length are compared **over the seeds on which both planners of a pair succeeded**
  (reached the goal within the time limit without a collision), so a run that timed out or
  crashed never makes a planner look faster or shorter. The reduction is the paper's measure,
  computed from means: ``(baseline_mean - subject_mean) / baseline_mean * 100``.
* The claim **holds** when that reduction is positive (the subject is strictly faster or
  shorter on average over the paired seeds) and **does not hold** when it is zero or negative.
  The magnitude is reported beside the paper's figure but does not decide the verdict: our
  scenarios are a reconstruction, so orderings and ratios are what can be compared.
* When the subject never succeeds while the baseline does, the claim **does not hold**. When
  neither succeeds, when the baseline never succeeds, when the two never succeed on the same
  seed, or when a planner was not run, the claim **cannot be checked**. Every verdict states
  both success rates and the paired means.

Algorithms here are pure: records in, verdict records out; nothing prints or plots.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Literal

__all__ = [
    "ScenarioKind",
    "PaperClaim",
    "PAPER_CLAIMS",
    "PAPER_ORDER",
    "SUBJECT",
    "PAPER_BASELINES",
    "CLAIM_METRICS",
    "VerdictStatus",
    "PairStats",
    "ClaimVerdict",
    "OrderingCheck",
    "Verdict",
    "scenario_kind",
    "claims_for",
    "paired_stats",
    "judge",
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

_TIE_PCT = 1e-6
"""Reductions smaller than this (%) are ties: float noise in the means, not a difference."""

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
    """The three possible verdicts on a claim."""

    HOLDS = "holds"
    DOES_NOT_HOLD = "does not hold"
    CANNOT_BE_CHECKED = "cannot be checked"


@dataclass(frozen=True)
class PairStats:
    """One metric of a subject planner against one baseline, paired by seed.

    Attributes:
        subject, baseline: planner names.
        metric: the metric compared.
        subject_runs, baseline_runs: runs of each planner (errors included).
        subject_successes, baseline_successes: successful runs of each.
        seeds: seeds on which both succeeded (the pairs), sorted.
        subject_mean, baseline_mean: means of ``metric`` over the pairs (NaN without pairs).
        wins: pairs in which the subject's value is strictly lower.
    """

    subject: str
    baseline: str
    metric: str
    subject_runs: int
    baseline_runs: int
    subject_successes: int
    baseline_successes: int
    seeds: tuple[int, ...] = ()
    subject_mean: float = math.nan
    baseline_mean: float = math.nan
    wins: int = 0

    @property
    def n_pairs(self) -> int:
        """Number of seeds on which both succeeded."""
        return len(self.seeds)

    @property
    def subject_success_rate(self) -> float:
        """Share of the subject's runs that succeeded (NaN when it was not run)."""
        return self.subject_successes / self.subject_runs if self.subject_runs else math.nan

    @property
    def baseline_success_rate(self) -> float:
        """Share of the baseline's runs that succeeded (NaN when it was not run)."""
        return self.baseline_successes / self.baseline_runs if self.baseline_runs else math.nan

    @property
    def reduction_pct(self) -> float:
        """``(baseline_mean - subject_mean) / baseline_mean * 100`` over the pairs (NaN if none)."""
        if not self.n_pairs or not self.baseline_mean:
            return math.nan
        return (self.baseline_mean - self.subject_mean) / self.baseline_mean * 100.0


@dataclass(frozen=True)
class ClaimVerdict:
    """The verdict on one claim: "``subject`` has a lower ``metric`` than ``baseline``".

    Attributes:
        stats: the paired numbers the verdict rests on.
        status: holds, does not hold, or cannot be checked.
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

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict (NaN as None)."""
        s = self.stats
        return {
            "subject": s.subject, "baseline": s.baseline, "metric": s.metric,
            "claim": self.claim, "status": self.status.value, "reason": self.reason,
            "paper_reduction_pct": self.paper.reduction_pct if self.paper else None,
            "paper_derived_pct": _num(self.paper.derived_pct) if self.paper else None,
            "paper_baseline_mean": self.paper.paper_baseline_mean if self.paper else None,
            "paper_subject_mean": self.paper.paper_subject_mean if self.paper else None,
            "measured_reduction_pct": _num(s.reduction_pct),
            "subject_mean": _num(s.subject_mean), "baseline_mean": _num(s.baseline_mean),
            "n_pairs": s.n_pairs, "paired_seeds": list(s.seeds), "wins": s.wins,
            "subject_runs": s.subject_runs, "baseline_runs": s.baseline_runs,
            "subject_successes": s.subject_successes,
            "baseline_successes": s.baseline_successes,
        }


@dataclass(frozen=True)
class OrderingCheck:
    """The paper's ordering (fuzzy-dwa < astar-dwa < dwa) of one metric, checked on our runs.

    Attributes:
        metric: the metric ordered.
        paper_order: the paper's order, best first.
        seeds: seeds on which every planner of the order succeeded.
        means: mean of ``metric`` per planner over those seeds.
        status: holds when our order by those means equals the paper's.
        reason: one sentence with the numbers.
    """

    metric: str
    paper_order: tuple[str, ...]
    seeds: tuple[int, ...]
    means: Mapping[str, float]
    status: VerdictStatus
    reason: str

    @property
    def measured_order(self) -> tuple[str, ...]:
        """Planners by mean over the common seeds, best first (empty without common seeds)."""
        if not self.seeds:
            return ()
        return tuple(sorted(self.paper_order, key=lambda p: self.means[p]))

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return {"metric": self.metric, "paper_order": list(self.paper_order),
                "measured_order": list(self.measured_order), "seeds": list(self.seeds),
                "means": {k: _num(v) for k, v in self.means.items()},
                "status": self.status.value, "reason": self.reason}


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

    def sentences(self) -> list[str]:
        """Paper-style sentences, one per baseline ("reduces time by X% and length by Y%")."""
        out = []
        for b in self.baselines():
            t, length = self.find(b, "time_s"), self.find(b, "path_length_m")
            out.append(change_sentence(self.subject, b, t.stats if t else None,
                                       length.stats if length else None))
        return out

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict."""
        return {"scenario": self.scenario, "kind": self.kind, "subject": self.subject,
                "claims": [c.to_dict() for c in self.claims],
                "orderings": [o.to_dict() for o in self.orderings],
                "sentences": self.sentences(), "notes": list(self.notes)}


def _num(v: float) -> float | None:
    return None if v is None or not math.isfinite(v) else float(v)


def _ok(rec: Mapping[str, Any]) -> bool:
    return rec.get("status", "ok") == "ok"


def _succeeded(rec: Mapping[str, Any]) -> bool:
    return _ok(rec) and bool(rec.get("success"))


def paired_stats(records: Iterable[Mapping[str, Any]], subject: str, baseline: str,
                 metric: str) -> PairStats:
    """Paired numbers of ``subject`` against ``baseline`` on ``metric``.

    Args:
        records: one mapping per run with ``planner``, ``seed``, ``status`` (``"ok"`` or
            ``"error"``; missing means ok), ``success`` and the metric.
        subject: the planner the claim is about.
        baseline: the planner it is compared with.
        metric: a metric key (lower is better).
    """
    recs = list(records)
    sub = [r for r in recs if r["planner"] == subject]
    base = [r for r in recs if r["planner"] == baseline]
    sub_ok = {int(r["seed"]): float(r[metric]) for r in sub if _succeeded(r)
              and r.get(metric) is not None and math.isfinite(float(r[metric]))}
    base_ok = {int(r["seed"]): float(r[metric]) for r in base if _succeeded(r)
               and r.get(metric) is not None and math.isfinite(float(r[metric]))}
    seeds = tuple(sorted(set(sub_ok) & set(base_ok)))
    stats = PairStats(subject, baseline, metric, len(sub), len(base),
                      sum(_succeeded(r) for r in sub), sum(_succeeded(r) for r in base), seeds)
    if not seeds:
        return stats
    s_mean = sum(sub_ok[s] for s in seeds) / len(seeds)
    b_mean = sum(base_ok[s] for s in seeds) / len(seeds)
    wins = sum(sub_ok[s] < base_ok[s] for s in seeds)
    return PairStats(subject, baseline, metric, stats.subject_runs, stats.baseline_runs,
                     stats.subject_successes, stats.baseline_successes, seeds, s_mean, b_mean,
                     wins)


def _rate(k: int, n: int) -> str:
    return f"{k}/{n}" if n else "not run"


def judge(stats: PairStats, paper: PaperClaim | None = None) -> ClaimVerdict:
    """Apply the verdict rule (see the module docstring) to one pair of planners.

    Args:
        stats: paired numbers from :func:`paired_stats`.
        paper: the paper's statement, when the scenario reconstructs a paper experiment.
    """
    s = stats
    word, unit, better, worse = _METRIC_WORDS.get(s.metric, (s.metric, "", "lower", "higher"))
    rates = (f"success {s.subject} {_rate(s.subject_successes, s.subject_runs)}, "
             f"{s.baseline} {_rate(s.baseline_successes, s.baseline_runs)}")
    paper_txt = ""
    if paper is not None:
        paper_txt = (f"; paper: {paper.reduction_pct:.1f}% {better}, "
                     f"{paper.paper_baseline_mean:.2f} -> {paper.paper_subject_mean:.2f} {unit}")
    unchecked = VerdictStatus.CANNOT_BE_CHECKED
    if not s.subject_runs or not s.baseline_runs:
        missing = s.subject if not s.subject_runs else s.baseline
        return ClaimVerdict(s, unchecked, f"{missing} was not run ({rates}).", paper)
    if not s.subject_successes and not s.baseline_successes:
        return ClaimVerdict(s, unchecked, f"neither planner ever reached the goal without a "
                            f"collision, so there is no {word} to compare ({rates}).", paper)
    if not s.subject_successes:
        return ClaimVerdict(s, VerdictStatus.DOES_NOT_HOLD,
                            f"{s.subject} never reached the goal without a collision while "
                            f"{s.baseline} did ({rates}).", paper)
    if not s.baseline_successes:
        return ClaimVerdict(s, unchecked, f"{s.baseline} never reached the goal without a "
                            f"collision, so there is no paired {word} to compare; {s.subject} "
                            f"did ({rates}).", paper)
    if not s.n_pairs:
        return ClaimVerdict(s, unchecked, f"the two planners never succeeded on the same seed "
                            f"({rates}).", paper)
    red = s.reduction_pct
    if abs(red) < _TIE_PCT:  # equal up to float rounding of the means
        red = 0.0
    holds = red > 0
    change = f"{abs(red):.1f}% {better if holds else worse}" if red != 0 else "equal"
    reason = (f"over {s.n_pairs} seed{'s' if s.n_pairs != 1 else ''} where both succeeded, "
              f"{s.subject} {s.subject_mean:.2f} {unit} vs {s.baseline} {s.baseline_mean:.2f} "
              f"{unit} ({change}; {s.subject} {better} on {s.wins}/{s.n_pairs} seeds{paper_txt}); "
              f"{rates}.")
    if holds and s.subject_success_rate < s.baseline_success_rate:
        reason = reason[:-1] + f"; note that {s.subject} succeeded less often."
    return ClaimVerdict(s, VerdictStatus.HOLDS if holds else VerdictStatus.DOES_NOT_HOLD,
                        reason, paper)


def ordering_check(records: Iterable[Mapping[str, Any]], metric: str,
                   order: Sequence[str] = PAPER_ORDER) -> OrderingCheck:
    """Whether the mean of ``metric`` over the seeds every planner solved follows ``order``."""
    recs = list(records)
    per: dict[str, dict[int, float]] = {}
    for p in order:
        per[p] = {int(r["seed"]): float(r[metric]) for r in recs
                  if r["planner"] == p and _succeeded(r) and r.get(metric) is not None}
    common = set.intersection(*(set(v) for v in per.values())) if per else set()
    seeds = tuple(sorted(common))
    word, unit, _, _ = _METRIC_WORDS.get(metric, (metric, "", "", ""))
    paper_txt = " < ".join(order)
    if not seeds:
        return OrderingCheck(metric, tuple(order), (), {}, VerdictStatus.CANNOT_BE_CHECKED,
                             f"no seed on which all of {', '.join(order)} succeeded.")
    means = {p: sum(per[p][s] for s in seeds) / len(seeds) for p in order}
    measured = sorted(order, key=lambda p: means[p])
    nums = ", ".join(f"{p} {means[p]:.2f} {unit}" for p in order)
    strict = all((means[b] - means[a]) / max(abs(means[b]), 1e-12) * 100.0 >= _TIE_PCT
                 for a, b in zip(order, order[1:], strict=False))
    holds = list(measured) == list(order) and strict
    status = VerdictStatus.HOLDS if holds else VerdictStatus.DOES_NOT_HOLD
    return OrderingCheck(metric, tuple(order), seeds, means, status,
                         f"{word} over {len(seeds)} common seeds: {nums}; measured order "
                         f"{' < '.join(measured)} (paper: {paper_txt}).")


def compute_verdict(scenario: str, records: Iterable[Mapping[str, Any]],
                    planners: Sequence[str], *, subject: str = SUBJECT) -> Verdict:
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
    """
    recs = list(records)
    kind = scenario_kind(scenario)
    notes: list[str] = []
    verdicts: list[ClaimVerdict] = []
    if kind is not None:
        for claim in claims_for(kind):
            verdicts.append(judge(paired_stats(recs, subject, claim.baseline, claim.metric),
                                  claim))
        orderings: tuple[OrderingCheck, ...] = ()
        if all(p in planners for p in PAPER_ORDER):
            orderings = tuple(ordering_check(recs, m) for m in CLAIM_METRICS)
        else:
            notes.append("the paper's ordering needs all of " + ", ".join(PAPER_ORDER) + ".")
        return Verdict(scenario, kind, subject, tuple(verdicts), orderings, tuple(notes))
    if subject not in planners:
        notes.append(f"{subject} was not run, so there is nothing to compare it with.")
        return Verdict(scenario, None, subject, (), (), tuple(notes))
    for b in planners:
        if b == subject:
            continue
        for m in CLAIM_METRICS:
            verdicts.append(judge(paired_stats(recs, subject, b, m)))
    if not verdicts:
        notes.append(f"only {subject} was run: no baseline to compare with.")
    return Verdict(scenario, None, subject, tuple(verdicts), (), tuple(notes))


def change_sentence(subject: str, baseline: str, time: PairStats | None,
                    length: PairStats | None) -> str:
    """The paper's phrasing: "Against dwa, fuzzy-dwa reduces time by X% and length by Y%".

    A negative reduction reads "increases"; a metric without paired runs is named as one that
    cannot be compared.
    """
    said, unsaid = [], []
    n = 0
    for label, st in (("time", time), ("length", length)):
        if st is None or not st.n_pairs or not math.isfinite(st.reduction_pct):
            unsaid.append(label)
            continue
        n = max(n, st.n_pairs)
        r = st.reduction_pct if abs(st.reduction_pct) >= _TIE_PCT else 0.0
        verb = "reduces" if r > 0 else ("increases" if r < 0 else "does not change")
        said.append(f"{verb} {label}" + (f" by {abs(r):.1f}%" if r != 0 else ""))
    if not said:
        return (f"Against {baseline}, {subject}'s {' and '.join(unsaid)} cannot be compared "
                f"(no seed on which both succeeded).")
    text = f"Against {baseline}, {subject} {' and '.join(said)} (over {n} " \
           f"seed{'s' if n != 1 else ''} where both succeeded)"
    if unsaid:
        text += f"; its {' and '.join(unsaid)} cannot be compared"
    return text + "."
