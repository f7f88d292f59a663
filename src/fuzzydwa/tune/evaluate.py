"""Evaluating a planner configuration on a campaign's runs, through the campaign executor.

The runs go to the same executor as ``fuzzydwa bench`` (:func:`fuzzydwa.campaign.runner.
open_executor`: local worker processes or a Dask cluster) in chunks of consecutive runs, run by
:func:`fuzzydwa.campaign.runner.run_chunk`. Unlike ``bench`` nothing is stored per run: a trial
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

Early stopping: the runs are grouped by world (a world's seeds together, in campaign order). As
each world's runs are all back (worlds complete in order), ``on_step(k, value)`` is called with
the number ``k`` of worlds done and the mean objective over their runs; when it returns True the
evaluation stops: chunks not started are cancelled and the result is None.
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

from fuzzydwa.campaign.barn import barn_score
from fuzzydwa.campaign.runner import RunTask, run_chunk
from fuzzydwa.campaign.sources import Source, source_from_data
from fuzzydwa.campaign.spec import CampaignError
from fuzzydwa.study.records import RunRecord, stable_hash

__all__ = [
    "OBJECTIVES",
    "Objective",
    "Summary",
    "Evaluator",
    "with_params",
    "world_key",
]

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
    """

    objective: float
    values: tuple[float, ...]
    records: tuple[RunRecord, ...]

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

    def attrs(self) -> dict[str, float | int]:
        """Plain numbers for an Optuna trial's user attributes."""
        return {"runs": self.runs, "success_rate": self.success_rate,
                "collisions": self.collisions, "collided_runs": self.collided_runs,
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

    def run(self, tasks: Sequence[RunTask], on_step: StepHook | None = None
            ) -> Summary | None:
        """Run ``tasks`` (in order) and score them; None when ``on_step`` stopped it.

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
                            return None
        finally:
            for fut in in_flight:
                fut.cancel()
        order = range(len(tasks))
        vals = tuple(values[i] for i in order)
        return Summary(sum(vals) / len(vals) if vals else math.nan, vals,
                       tuple(records[i] for i in order))
