"""What a comparison produced: its runs, their summary and the verdict, and the files written.

Plain data filled by :mod:`.runner` and read by :mod:`.sections` and :mod:`.figures`;
the runs are the study layer's :class:`~fuzzydwa.study.records.RunRecord` and the numbers its
:class:`~fuzzydwa.study.summary.Summary`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fuzzydwa.compare.verdict import SUBJECT, Verdict
from fuzzydwa.scenario.build import ScenarioLike
from fuzzydwa.sim.episode import Episode
from fuzzydwa.study.records import RunRecord
from fuzzydwa.study.summary import GroupSummary, Summary

__all__ = ["CompareResult", "Showcase", "median_run"]


@dataclass(frozen=True)
class Showcase:
    """The seed the showcase figures show, and why.

    Attributes:
        seed: the seed.
        planner: the planner whose runs were ranked (the subject when it ran).
        n: how many of its runs were ranked (the seeds on which every planner finished, or
            every seed with a run of it when there is none such).
        time_s: its time on that seed (s).
    """

    seed: int
    planner: str
    n: int
    time_s: float

    def sentence(self) -> str:
        """``"seed 11, the median of 20 fuzzy-dwa runs by time (57.0 s)"``."""
        if self.n == 1:
            return f"seed {self.seed}, the only {self.planner} run ({self.time_s:.1f} s)"
        return (f"seed {self.seed}, the median of {self.n} {self.planner} runs by time "
                f"({self.time_s:.1f} s)")


def median_run(times: Mapping[int, float]) -> int:
    """The seed of the median run by time.

    ``{seed: time}`` sorted by time, then seed; of an even number of runs the lower middle
    one (a run that took the whole time limit sorts last).
    """
    if not times:
        raise ValueError("no runs to choose from")
    order = sorted(times, key=lambda s: (times[s], s))
    return order[(len(order) - 1) // 2]


@dataclass
class CompareResult:
    """Everything a comparison produced.

    Attributes:
        scenario: the scenario.
        planners: planners, in run order.
        seeds: seeds, in run order.
        runs: one record per (seed, planner), in run order (with its episode).
        study: the summary of the runs (one source: the scenario).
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
    study: Summary
    verdict: Verdict
    subject: str = SUBJECT
    planner_params: dict[str, dict[str, Any]] = field(default_factory=dict)
    files: dict[str, Path] = field(default_factory=dict)
    figure_errors: dict[str, str] = field(default_factory=dict)
    wall_s: float = 0.0
    weights: dict[str, str] = field(default_factory=dict)
    figure_seeds: tuple[int, ...] = ()
    warmup_s: float = 0.0

    @property
    def summary(self) -> dict[str, GroupSummary]:
        """Per planner, in run order, its summary on the scenario."""
        groups = self.study.by_planner()
        return {p: groups[p] for p in self.planners if p in groups}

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
        return tuple(s for s in self.seeds
                     if any(r.seed == s and not r.succeeded for r in self.runs))

    def records(self) -> list[dict[str, Any]]:
        """The per-run rows (as in ``metrics.json``)."""
        return [r.row() for r in self.runs]

    def episode(self, planner: str, seed: int) -> Episode | None:
        """The episode of ``planner`` on ``seed`` (None if it raised or was not run)."""
        for r in self.runs:
            if r.planner == planner and r.seed == seed:
                return r.episode
        return None

    def errors(self) -> list[RunRecord]:
        """Runs that raised."""
        return [r for r in self.runs if not r.ok]

    def showcase(self) -> Showcase | None:
        """The seed the showcase figures show: a typical run, not the first seed.

        The median run by time (:func:`median_run`) of the subject (else the first planner
        with runs) over the seeds on which every planner finished (else over every seed with
        a run of it); None when nothing finished.
        """
        every = [s for s in self.seeds
                 if all(self.episode(p, s) is not None for p in self.planners)]
        ranked = [self.subject, *self.planners] if self.subject in self.planners \
            else list(self.planners)
        for planner in ranked:
            for seeds in (every, self.seeds):
                eps = {s: self.episode(planner, s) for s in seeds}
                times = {s: float(e.metrics["time_s"]) for s, e in eps.items() if e is not None}
                if times:
                    seed = median_run(times)
                    return Showcase(seed, planner, len(times), times[seed])
        return None

    def showcase_seed(self) -> int | None:
        """The seed of :meth:`showcase` (None when nothing finished)."""
        show = self.showcase()
        return None if show is None else show.seed
