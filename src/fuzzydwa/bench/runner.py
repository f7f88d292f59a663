"""Running a campaign: expand it into runs, send them to workers in chunks, store each result.

One code path serves local worker processes (:class:`concurrent.futures.ProcessPoolExecutor`,
``spawn`` start method) and a Dask cluster (``distributed.Client(...).get_executor()``, the same
``concurrent.futures`` interface). The process that runs the campaign is the only one that writes
the database: workers return :class:`~fuzzydwa.study.records.RunRecord` lists and every record is
committed as soon as its chunk comes back.

Chunks: a task sent to a worker is a list of runs of consecutive worlds (a world is built once
per chunk). The chunk size adapts to the measured cost of a run, aiming at ``chunk_target_s``
seconds of work per task (at most ``max_chunk`` runs, and never so large that a worker would sit
idle at the end): tasks of a few milliseconds would cost more in scheduling than they save, and
tasks of minutes would hold back results that a kill would lose. The first tasks hold one run
each, until a cost has been measured. At most two tasks per worker slot are in flight.

A run that raises is recorded with ``status = 'error'`` and its exception; the campaign goes
on. A chunk lost to the infrastructure (a worker process killed, a broken pool) is not recorded:
``--resume`` runs it again.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import logging
import math
import multiprocessing
import os
import time
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import fuzzydwa
from fuzzydwa.bench.db import ResultsDB
from fuzzydwa.bench.spec import Campaign, CampaignError
from fuzzydwa.scenario.build import with_realism
from fuzzydwa.scenario.sources import ScenarioLike, Source, build_source, source_from_data
from fuzzydwa.study.progress import Progress
from fuzzydwa.study.records import RunRecord, error_text, stable_hash
from fuzzydwa.study.run import run_record

__all__ = [
    "RunTask",
    "CampaignSummary",
    "plan_runs",
    "run_task",
    "run_chunk",
    "open_executor",
    "run_campaign",
    "default_workers",
]

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class RunTask:
    """One run to do: plain, picklable data (workers rebuild the source from it).

    Attributes:
        campaign: campaign name.
        source: source label.
        source_kind: source ``type``.
        source_spec: the source entry as JSON-ready data (time limit resolved).
        source_hash: :func:`~fuzzydwa.bench.spec.stable_hash` of ``source_spec`` (less its
            ``name``).
        base_dir: directory relative paths are resolved against.
        world: world id within the source.
        seed: episode seed.
        planner: planner variant label.
        planner_name: registered planner name.
        params: planner parameters.
        param_hash: hash of name and parameters.
    """

    campaign: str
    source: str
    source_kind: str
    source_spec: dict[str, Any]
    source_hash: str
    base_dir: str
    world: str
    seed: int
    planner: str
    planner_name: str
    params: dict[str, Any]
    param_hash: str

    @property
    def key(self) -> tuple[str, str, str, str, str, str, int]:
        """The run's identity (same order as :data:`fuzzydwa.bench.db.RUN_KEY`)."""
        return (self.campaign, self.source, self.source_hash, self.world, self.planner,
                self.param_hash, self.seed)


def default_workers() -> int:
    """CPU cores this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def _resolved_spec(spec: Any, default_time_limit_s: float | None,
                   default_realism: Any = None) -> dict[str, Any]:
    data: dict[str, Any] = spec.model_dump(mode="json")
    if data.get("time_limit_s") is None and default_time_limit_s is not None:
        data["time_limit_s"] = default_time_limit_s
    if data.get("realism") is None:
        data["realism"] = default_realism
    if data["realism"] is None:
        # the ideal world, as before the key existed: the same source hash, so databases
        # written before it resume and compare
        del data["realism"]
    return data


def plan_runs(campaign: Campaign) -> list[RunTask]:
    """Every run of a campaign: sources x worlds x seeds x planner variants, in that order.

    Raises:
        FuzzyDWAError: a missing world or map file (each source lists and checks its worlds).
    """
    spec = campaign.spec
    seeds = spec.seed_list()
    variants = spec.variants()
    out: list[RunTask] = []
    for src_spec in spec.sources:
        data = _resolved_spec(src_spec, spec.time_limit_s, spec.realism)
        label = src_spec.name or src_spec.type
        # The seeds are stored per run; they are no part of what a source's worlds are.
        shash = stable_hash({k: v for k, v in data.items() if k not in ("name", "seeds")})
        source = build_source(src_spec, campaign.base_dir, spec.time_limit_s)
        for world in source.worlds():
            for seed in src_spec.seed_list(seeds):
                for v in variants:
                    out.append(RunTask(spec.name, label, src_spec.type, data, shash,
                                       str(campaign.base_dir), world, seed, v.label, v.name,
                                       dict(v.params), v.param_hash))
    return out


def run_task(task: RunTask, sources: dict[str, Source] | None = None,
             scenarios: dict[tuple[str, str], ScenarioLike] | None = None) -> RunRecord:
    """Run one episode and describe it (:func:`fuzzydwa.study.run.run_record`).

    An exception (building the source or the world included) becomes an ``error`` record.

    Args:
        task: what to run.
        sources: cache of built sources, shared by the runs of one chunk.
        scenarios: cache of built scenarios, shared by the runs of one chunk.
    """
    sources = {} if sources is None else sources
    scenarios = {} if scenarios is None else scenarios

    def scenario() -> ScenarioLike:
        src = sources.get(task.source_hash)
        if src is None:
            src = sources[task.source_hash] = source_from_data(task.source_spec,
                                                               Path(task.base_dir))
        sc = scenarios.get((task.source_hash, task.world))
        if sc is None:
            sc = scenarios[(task.source_hash, task.world)] = with_realism(
                src.scenario(task.world), task.source_spec.get("realism"))
        return sc

    return run_record(scenario, task.planner_name, task.seed, task.params,
                      campaign=task.campaign, source=task.source, source_kind=task.source_kind,
                      source_hash=task.source_hash, world=task.world, planner=task.planner,
                      param_hash=task.param_hash)


def run_chunk(tasks: Sequence[RunTask]) -> list[RunRecord]:
    """Run a chunk of tasks in order (the function workers execute)."""
    sources: dict[str, Source] = {}
    scenarios: dict[tuple[str, str], ScenarioLike] = {}
    return [run_task(t, sources, scenarios) for t in tasks]


@contextlib.contextmanager
def open_executor(workers: int | None = None, scheduler: str | None = None,
                  *, connect_timeout_s: float = 10.0) -> Iterator[tuple[cf.Executor, int]]:
    """An executor and its number of worker slots.

    Args:
        workers: local worker processes (default: the usable CPU cores).
        scheduler: a Dask scheduler address (``tcp://HOST:PORT``); overrides ``workers``.
        connect_timeout_s: how long to wait for the scheduler and its first worker.

    Raises:
        CampaignError: Dask is not installed, or the scheduler cannot be reached or has no
            workers.
    """
    if scheduler is None:
        n = workers or default_workers()
        if n < 1:
            raise CampaignError(f"--workers must be >= 1, got {n}", "--workers")
        ex = cf.ProcessPoolExecutor(max_workers=n, mp_context=multiprocessing.get_context("spawn"))
        try:
            yield ex, n
        finally:
            ex.shutdown(wait=True, cancel_futures=True)
        return
    try:
        from distributed import Client
    except ImportError:
        raise CampaignError("--scheduler needs Dask: pip install 'fuzzydwa[cluster]'",
                            "--scheduler") from None
    try:
        client = Client(scheduler, timeout=connect_timeout_s, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise CampaignError(f"cannot connect to the Dask scheduler: {error_text(exc)}",
                            scheduler) from None
    try:
        try:
            client.wait_for_workers(1, timeout=connect_timeout_s)
        except (TimeoutError, OSError):
            raise CampaignError(f"the Dask scheduler has no workers after "
                                f"{connect_timeout_s:g} s", scheduler) from None
        slots = max(1, sum(client.nthreads().values()))
        ex = client.get_executor(pure=False)
        try:
            yield ex, slots
        finally:
            ex.shutdown(wait=False)
    finally:
        client.close()


@dataclass
class CampaignSummary:
    """What a campaign run did.

    Attributes:
        campaign: its name.
        total: runs in the campaign.
        skipped: runs already in the database (``--resume``).
        ok: runs finished and stored with status ``ok``.
        errors: runs stored with status ``error``.
        lost: runs not done because the infrastructure failed (rerun with ``--resume``).
        wall_s: seconds spent running.
        slots: worker slots used.
        lost_reason: the first infrastructure error, if any.
    """

    campaign: str
    total: int
    skipped: int = 0
    ok: int = 0
    errors: int = 0
    lost: int = 0
    wall_s: float = 0.0
    slots: int = 0
    lost_reason: str | None = None
    chunk_sizes: list[int] = field(default_factory=list)

    @property
    def done(self) -> int:
        """Runs stored by this invocation."""
        return self.ok + self.errors

    @property
    def runs_per_min(self) -> float:
        """Throughput of this invocation."""
        return 60.0 * self.done / self.wall_s if self.wall_s > 0 else math.nan


ProgressHook = Callable[[RunRecord, CampaignSummary], None]


def _chunk_size(mean_s: float | None, target_s: float, max_chunk: int, remaining: int,
                slots: int) -> int:
    if mean_s is None:
        return 1
    n = int(target_s / max(mean_s, 1e-4))
    n = min(n, max_chunk, math.ceil(remaining / max(slots, 1)))
    return max(1, n)


def run_campaign(campaign: Campaign, db: ResultsDB, *, workers: int | None = None,
                 scheduler: str | None = None, resume: bool = False, progress: bool = True,
                 on_result: ProgressHook | None = None,
                 connect_timeout_s: float = 10.0) -> CampaignSummary:
    """Run a campaign's missing runs and store each result as it arrives.

    Args:
        campaign: the validated campaign.
        db: where results go.
        workers: local worker processes (default: the usable cores).
        scheduler: a Dask scheduler address instead of local processes.
        resume: run only what the database lacks. Without it a database that already holds
            runs of this campaign is refused.
        progress: show a progress bar (counts and ETA) on stderr.
        on_result: called after each stored run.
        connect_timeout_s: how long to wait for a Dask scheduler and its first worker (s).

    Raises:
        CampaignError: runs of this campaign exist and ``resume`` is False, or the executor
            cannot start.
    """
    name = campaign.name
    existing = db.count(name)
    if existing and not resume:
        raise CampaignError(f"the database already holds {existing} runs of campaign "
                            f"'{name}': pass --resume to run only the missing ones, or use "
                            f"another --db", str(db.path))
    tasks = plan_runs(campaign)
    previous = db.register_campaign(name, campaign.spec_json, stable_hash(campaign.spec_json),
                                    campaign.source, fuzzydwa.__version__)
    if previous is not None and previous != stable_hash(campaign.spec_json):
        log.warning("campaign '%s' changed since its runs were stored; runs whose key changed "
                    "are run again", name)
    done = db.done_keys(name) if resume else set()
    todo = deque(t for t in tasks if t.key not in done)
    summary = CampaignSummary(name, len(tasks), skipped=len(tasks) - len(todo))
    if not todo:
        return summary
    spec = campaign.spec
    t0 = time.perf_counter()
    with open_executor(workers, scheduler, connect_timeout_s=connect_timeout_s) as (ex, slots), \
            Progress(progress, name, len(tasks), done=summary.skipped) as bar:
        summary.slots = slots
        in_flight: dict[cf.Future[list[RunRecord]], list[RunTask]] = {}
        cost_sum, cost_n = 0.0, 0
        broken = False
        try:
            while todo or in_flight:
                while todo and not broken and len(in_flight) < 2 * slots:
                    mean = cost_sum / cost_n if cost_n else None
                    n = _chunk_size(mean, spec.chunk_target_s, spec.max_chunk, len(todo), slots)
                    chunk = [todo.popleft() for _ in range(min(n, len(todo)))]
                    summary.chunk_sizes.append(len(chunk))
                    try:
                        in_flight[ex.submit(run_chunk, chunk)] = chunk
                    except (cf.BrokenExecutor, RuntimeError) as exc:
                        todo.extendleft(reversed(chunk))
                        broken = True
                        summary.lost_reason = summary.lost_reason or error_text(exc)
                if not in_flight:
                    break
                finished, _ = cf.wait(in_flight, return_when=cf.FIRST_COMPLETED)
                for fut in finished:
                    chunk = in_flight.pop(fut)
                    try:
                        records = fut.result()
                    except Exception as exc:  # the infrastructure failed, not the runs
                        summary.lost += len(chunk)
                        summary.lost_reason = summary.lost_reason or error_text(exc)
                        broken = broken or isinstance(exc, cf.BrokenExecutor)
                        log.warning("a chunk of %d runs was lost: %s", len(chunk),
                                    error_text(exc))
                        continue
                    for rec in records:
                        if not db.insert(rec):
                            log.warning("run %s was already stored; kept the first", rec.key)
                        elif rec.status == "ok":
                            summary.ok += 1
                        else:
                            summary.errors += 1
                        cost_sum += rec.wall_s
                        cost_n += 1
                        bar.finished(rec)
                        if on_result is not None:
                            on_result(rec, summary)
        except BaseException:
            for fut in in_flight:
                fut.cancel()
            raise
        finally:
            summary.lost += len(todo)
            summary.wall_s = time.perf_counter() - t0
    return summary


