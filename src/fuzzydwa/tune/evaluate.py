"""Evaluating a planner configuration on a campaign's runs, through the campaign executor.

The runs go to the same executor as ``fuzzydwa bench`` (:func:`fuzzydwa.bench.runner.
open_executor`: local worker processes or a Dask cluster) in chunks of consecutive runs, run by
:func:`fuzzydwa.bench.runner.run_chunk`. Unlike ``bench`` nothing is stored per run: a trial
needs only its objective, and it may stop early (pruning).

Objectives (per run, then averaged over the runs):

``score`` (the default)
    The BARN score, ``success * t_ref / clip(t, 2 t_ref, 8 t_ref)`` in [0, 0.5]. On BARN worlds
    it is the source's ``barn_score`` (``t_ref`` from the reference path at 2 m/s); on other
    worlds ``t_ref`` is the straight start-goal distance at the robot's top speed (so a perfect
    run also scores 0.5).
``success``
    ``success - penalty * collided``, with ``collided`` 1 when the run had any collision
    (``penalty`` 1 by default): a collision counts worse than a timeout.

A run that raised counts as 0 (and is counted in :attr:`Summary.errors`).

Collisions are no part of ``score``: they are a constraint (:class:`Constraint`). A run
*violates* it when it had a collision, or (with a margin) came closer to an obstacle than
``min_clearance_m``; a configuration with any violating run is infeasible, whatever it scores
(:mod:`fuzzydwa.tune.runner` hands the count to Optuna as a constraint and never picks such a
trial as the best). The constraint reads only the run records, so it is the same for every
planner.

Early stopping: the runs are grouped by world (a world's seeds together, in campaign order). As
each world's runs are all back (worlds complete in order), ``on_step(k, value)`` is called with
the number ``k`` of worlds done and the mean objective over their runs; when it returns True the
evaluation stops: chunks not started are cancelled and the summary, marked incomplete, holds
the worlds done.
"""

from __future__ import annotations

import concurrent.futures as cf
import dataclasses
import math
from collections import deque
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fuzzydwa.bench.runner import RunTask, run_chunk
from fuzzydwa.bench.spec import CampaignError
from fuzzydwa.scenario.barn import barn_score
from fuzzydwa.scenario.build import with_realism
from fuzzydwa.scenario.sources import Source, source_from_data
from fuzzydwa.study.records import RunRecord, stable_hash

__all__ = [
    "OBJECTIVES",
    "Objective",
    "Constraint",
    "Summary",
    "Evaluator",
    "with_params",
    "with_seeds",
    "seed_changes_run",
    "world_key",
    "run_label",
    "DEFAULT_RANDOM_SEEDS",
]

DEFAULT_RANDOM_SEEDS = 2
"""Seeds per world, at least, where the seed changes the run and ``--seeds`` is not given."""

OBJECTIVES: tuple[str, ...] = ("score", "success")
"""Names of the objectives (see the module docstring)."""

StepHook = Callable[[int, float], bool]


@dataclass(frozen=True)
class Objective:
    """What a trial maximises.

    Attributes:
        name: ``score`` or ``success``.
        collision_penalty: what a collided run costs under ``success``.
    """

    name: str = "score"
    collision_penalty: float = 1.0

    def __post_init__(self) -> None:
        if self.name not in OBJECTIVES:
            raise CampaignError(f"unknown objective '{self.name}' (one of: "
                                f"{', '.join(OBJECTIVES)})", "--objective")
        if not math.isfinite(self.collision_penalty) or self.collision_penalty < 0:
            raise CampaignError(f"the collision penalty must be >= 0, got "
                                f"{self.collision_penalty}", "--collision-penalty")

    def value(self, rec: RunRecord, t_ref_s: Callable[[], float]) -> float:
        """One run's value; ``t_ref_s`` gives the reference time when the run has no BARN score."""
        if rec.status != "ok":
            return 0.0
        m = rec.metrics
        if self.name == "success":
            return float(bool(m.get("success"))) - self.collision_penalty * float(
                int(m.get("collisions") or 0) > 0)
        score = m.get("barn_score")
        if score is not None and math.isfinite(float(score)):
            return float(score)
        return barn_score(bool(m.get("success")), float(m.get("time_s", math.nan)), t_ref_s())


@dataclass(frozen=True)
class Constraint:
    """What makes a configuration infeasible: a run with a collision, or too close a pass.

    Attributes:
        min_clearance_m: a run whose smallest footprint clearance to a true obstacle
            (``min_clearance_m`` of the episode metrics) is below this violates the constraint
            too (m; 0: only collisions count).
    """

    min_clearance_m: float = 0.0

    def __post_init__(self) -> None:
        if not math.isfinite(self.min_clearance_m) or self.min_clearance_m < 0:
            raise CampaignError(f"must be a distance >= 0 (m), got {self.min_clearance_m}",
                                "--min-clearance")

    @property
    def key(self) -> str:
        """What the constraint is, in words (stored with a study, compared on resume)."""
        if self.min_clearance_m == 0:
            return "collisions"
        return f"collisions or clearance < {self.min_clearance_m:g} m"

    def violates(self, rec: RunRecord) -> bool:
        """Whether one run breaks the constraint (a run that raised does not: it has no data)."""
        if rec.status != "ok":
            return False
        m = rec.metrics
        if int(m.get("collisions") or 0) > 0:
            return True
        clearance = m.get("min_clearance_m")
        return (self.min_clearance_m > 0 and clearance is not None
                and float(clearance) < self.min_clearance_m)


def run_label(rec: RunRecord | RunTask) -> str:
    """``world (seed s)``: how reports name one run."""
    return f"{rec.world} (seed {rec.seed})"


@dataclass(frozen=True)
class Summary:
    """A finished evaluation.

    Attributes:
        objective: mean run value.
        values: each run's value, in task order.
        records: each run's record, in task order.
        runs: number of runs.
        success_rate: share of successful runs.
        collisions: collision events over all runs.
        collided_runs: runs with at least one collision.
        errors: runs that raised.
        wall_s: worker seconds spent.
        complete: False when the evaluation was stopped early (``on_step``): then
            ``values`` and ``records`` are those of the worlds done before the stop.
    """

    objective: float
    values: tuple[float, ...]
    records: tuple[RunRecord, ...]
    complete: bool = True

    @property
    def runs(self) -> int:
        """Number of runs."""
        return len(self.records)

    @property
    def success_rate(self) -> float:
        """Share of successful runs."""
        return sum(bool(r.metrics.get("success")) for r in self.records) / max(self.runs, 1)

    @property
    def collisions(self) -> int:
        """Collision events over all runs."""
        return sum(int(r.metrics.get("collisions") or 0) for r in self.records)

    @property
    def collided_runs(self) -> int:
        """Runs with at least one collision."""
        return sum(int(r.metrics.get("collisions") or 0) > 0 for r in self.records)

    @property
    def errors(self) -> int:
        """Runs that raised."""
        return sum(r.status != "ok" for r in self.records)

    @property
    def wall_s(self) -> float:
        """Worker seconds spent on the runs."""
        return float(sum(r.wall_s for r in self.records))

    @property
    def min_clearance_m(self) -> float | None:
        """Smallest footprint clearance over the runs (m; None without a finished run)."""
        values = [float(r.metrics["min_clearance_m"]) for r in self.records
                  if r.status == "ok" and r.metrics.get("min_clearance_m") is not None]
        return min(values) if values else None

    def violations(self, constraint: Constraint) -> list[RunRecord]:
        """The runs that break ``constraint``, in task order."""
        return [r for r in self.records if constraint.violates(r)]

    def attrs(self) -> dict[str, float | int | None]:
        """Plain numbers for an Optuna trial's user attributes."""
        low = self.min_clearance_m
        return {"runs": self.runs, "success_rate": self.success_rate,
                "collisions": self.collisions, "collided_runs": self.collided_runs,
                "min_clearance_m": round(low, 4) if low is not None else None,
                "errors": self.errors, "worker_s": round(self.wall_s, 3)}


def world_key(task: RunTask) -> tuple[str, str, str]:
    """A world's identity across campaign files: source kind, world settings, world id.

    Two campaigns that select different worlds of one BARN folder (or one random family) give
    the same key to the same world, so train and holdout sets can be checked for overlap.
    """
    base = Path(task.base_dir)
    spec = {k: v for k, v in task.source_spec.items()
            if k not in ("name", "seeds", "worlds", "refs", "maps", "time_limit_s")}
    if isinstance(spec.get("dir"), str):
        spec["dir"] = str((base / spec["dir"]).resolve())
    world = task.world
    if task.source_kind in ("scenario", "ros", "movingai") and (base / world).is_file():
        world = str((base / world).resolve())  # a file, however the campaign spells it
    return (task.source_kind, stable_hash(spec), world)


def seed_changes_run(task: RunTask, sources: dict[str, Source] | None = None) -> bool:
    """Whether another seed gives ``task``'s world another run.

    True when its setups have moving obstacles, a realism other than ideal (noise drawn from
    the seed), or a start or goal that moves with the seed (random start-goal pairs, start
    jitter). A static world in the ideal world (a BARN world as shipped) is the same run for
    every seed.
    """
    sources = {} if sources is None else sources
    src = sources.get(task.source_hash)
    if src is None:
        src = sources[task.source_hash] = source_from_data(task.source_spec, Path(task.base_dir))
    scenario = with_realism(src.scenario(task.world), task.source_spec.get("realism"))
    a, b = scenario.setup(task.seed), scenario.setup(task.seed + 1)
    return (bool(a.world.dynamic) or not a.realism.is_ideal
            or tuple(a.start_pose) != tuple(b.start_pose) or tuple(a.goal_xy) != tuple(b.goal_xy))


def with_seeds(tasks: Sequence[RunTask], seeds: int | None) -> list[RunTask]:
    """``tasks`` with ``seeds`` seeds per world, in the same world order.

    ``seeds`` None: each world keeps its campaign seeds, and one where the seed changes the run
    (:func:`seed_changes_run`) gets at least :data:`DEFAULT_RANDOM_SEEDS`, so a configuration is
    judged on more than one draw. ``seeds`` N: every world runs N seeds. Either way a world's
    seeds are its campaign seeds first, then the next integers after the largest.
    """
    groups: dict[tuple[str, str], list[RunTask]] = {}
    for t in tasks:
        groups.setdefault((t.source_hash, t.world), []).append(t)
    sources: dict[str, Source] = {}
    out: list[RunTask] = []
    for runs in groups.values():
        by_seed = list(dict.fromkeys(t.seed for t in runs))
        want = seeds
        if want is None:
            want = len(by_seed)
            if want < DEFAULT_RANDOM_SEEDS and seed_changes_run(runs[0], sources):
                want = DEFAULT_RANDOM_SEEDS
        chosen = by_seed[:want]
        while len(chosen) < want:
            chosen.append(max(chosen) + 1)
        first = [t for t in runs if t.seed == by_seed[0]]
        for seed in chosen:
            if seed in by_seed:
                out += [t for t in runs if t.seed == seed]
            else:
                out += [dataclasses.replace(t, seed=seed) for t in first]
    return out


def with_params(tasks: Sequence[RunTask], label: str, name: str, params: dict[str, Any]
                ) -> list[RunTask]:
    """``tasks`` with another planner label and parameters (the hash follows)."""
    h = stable_hash({"name": name, "params": params})
    return [dataclasses.replace(t, planner=label, planner_name=name, params=dict(params),
                                param_hash=h) for t in tasks]


def _blocks(tasks: Sequence[RunTask]) -> list[list[int]]:
    out: list[list[int]] = []
    last: tuple[str, str] | None = None
    for i, t in enumerate(tasks):
        key = (t.source_hash, t.world)
        if key != last:
            out.append([])
            last = key
        out[-1].append(i)
    return out


class Evaluator:
    """Runs task lists on an open executor and scores them.

    Args:
        executor: a ``concurrent.futures`` executor (from ``open_executor``).
        slots: its worker slots (at most two chunks per slot are in flight).
        objective: what to compute.
        chunk_target_s: seconds of work per chunk (the campaign's ``chunk_target_s``).
        max_chunk: most runs per chunk.
    """

    def __init__(self, executor: cf.Executor, slots: int, objective: Objective, *,
                 chunk_target_s: float = 1.0, max_chunk: int = 64) -> None:
        self.executor = executor
        self.slots = max(1, int(slots))
        self.objective = objective
        self.chunk_target_s = float(chunk_target_s)
        self.max_chunk = int(max_chunk)
        self._cost_sum = 0.0
        self._cost_n = 0
        self._sources: dict[str, Source] = {}
        self._t_ref: dict[tuple[str, str, int], float] = {}

    def _chunk_size(self, remaining: int) -> int:
        if not self._cost_n:
            return 1
        mean = self._cost_sum / self._cost_n
        n = int(self.chunk_target_s / max(mean, 1e-4))
        n = min(n, self.max_chunk, math.ceil(remaining / self.slots))
        return max(1, n)

    def reference_time(self, task: RunTask) -> float:
        """Straight start-goal distance over the robot's top speed (s), cached per run key."""
        key = (task.source_hash, task.world, task.seed)
        if key not in self._t_ref:
            src = self._sources.get(task.source_hash)
            if src is None:
                src = source_from_data(task.source_spec, Path(task.base_dir))
                self._sources[task.source_hash] = src
            setup = src.scenario(task.world).setup(task.seed)
            dist = math.hypot(setup.goal_xy[0] - setup.start_pose[0],
                              setup.goal_xy[1] - setup.start_pose[1])
            self._t_ref[key] = dist / setup.robot.v_max_mps
        return self._t_ref[key]

    def _value(self, task: RunTask, rec: RunRecord) -> float:
        return self.objective.value(rec, lambda: self.reference_time(task))

    def run(self, tasks: Sequence[RunTask], on_step: StepHook | None = None) -> Summary:
        """Run ``tasks`` (in order) and score them.

        When ``on_step`` stops it, the summary has ``complete=False`` and holds the worlds
        done before the stop (their mean is the last value ``on_step`` was given).

        Raises:
            CampaignError: a chunk was lost to the infrastructure (a worker died, the pool
                broke): the evaluation is incomplete.
        """
        tasks = list(tasks)
        blocks = _blocks(tasks)
        todo = deque(range(len(tasks)))
        records: dict[int, RunRecord] = {}
        values: dict[int, float] = {}
        in_flight: dict[cf.Future[list[RunRecord]], list[int]] = {}
        done_blocks = 0
        try:
            while todo or in_flight:
                while todo and len(in_flight) < 2 * self.slots:
                    n = min(self._chunk_size(len(todo)), len(todo))
                    chunk = [todo.popleft() for _ in range(n)]
                    try:
                        fut = self.executor.submit(run_chunk, [tasks[i] for i in chunk])
                    except (cf.BrokenExecutor, RuntimeError) as exc:
                        raise CampaignError(f"the executor cannot take work: {exc}",
                                            "tune") from None
                    in_flight[fut] = chunk
                finished, _ = cf.wait(in_flight, return_when=cf.FIRST_COMPLETED)
                for fut in finished:
                    chunk = in_flight.pop(fut)
                    try:
                        recs = fut.result()
                    except Exception as exc:  # the infrastructure failed, not the runs
                        raise CampaignError(f"a chunk of {len(chunk)} runs was lost: "
                                            f"{type(exc).__name__}: {exc}", "tune") from None
                    for i, rec in zip(chunk, recs, strict=True):
                        records[i] = rec
                        values[i] = self._value(tasks[i], rec)
                        self._cost_sum += rec.wall_s
                        self._cost_n += 1
                while done_blocks < len(blocks) and all(i in records
                                                        for i in blocks[done_blocks]):
                    done_blocks += 1
                    if on_step is not None:
                        upto = blocks[done_blocks - 1][-1] + 1
                        mean = sum(values[i] for i in range(upto)) / upto
                        if on_step(done_blocks, mean):
                            vals = tuple(values[i] for i in range(upto))
                            return Summary(mean, vals, tuple(records[i] for i in range(upto)),
                                           complete=False)
        finally:
            for fut in in_flight:
                fut.cancel()
        order = range(len(tasks))
        vals = tuple(values[i] for i in order)
        return Summary(sum(vals) / len(vals) if vals else math.nan, vals,
                       tuple(records[i] for i in order))
