"""Helpers of the tuning tests: tiny campaigns and an in-process executor."""

from __future__ import annotations

import concurrent.futures as cf
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import yaml

from fuzzydwa.bench.runner import RunTask
from fuzzydwa.study.records import RunRecord

BIN = Path(sys.executable).parent


def tiny_tune_campaign(name: str = "tiny-tune", *, worlds: Any = 2, seeds: Any = (0,),
                       time_limit_s: float = 10.0, seed: int = 0) -> dict[str, Any]:
    """Small random worlds (6 m x 6 m, 0.2 m cells) with short time limits: ~0.05 s a run."""
    return {"name": name, "seeds": list(seeds), "time_limit_s": time_limit_s,
            "planners": ["fuzzy-dwa"],
            "sources": [{"type": "random", "worlds": worlds, "seed": seed, "size_m": [6, 6],
                         "resolution_m": 0.2, "density": 0.06, "obstacle_size_m": [0.4, 0.8],
                         "min_separation_m": 2.5, "max_separation_m": 4.5}]}


def write_yaml(path: Path, data: Any) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@contextmanager
def in_process() -> Iterator[tuple[cf.Executor, int]]:
    """One worker thread: the campaign code path without the cost of spawning processes."""
    with cf.ThreadPoolExecutor(max_workers=1) as ex:
        yield ex, 1


class ScriptedRuns(cf.Executor):
    """An executor that simulates nothing: each run's metrics are ``rule(task)``.

    The tuner's own code (study, sampler, constraint, best trial, holdout, reports) runs as it
    does on real runs; only the episodes are replaced, so a test decides which configuration
    collides on which world and what it scores. ``submitted`` lists every task sent.
    """

    def __init__(self, rule: Callable[[RunTask], dict[str, Any]]) -> None:
        self.rule = rule
        self.submitted: list[RunTask] = []

    def submit(self, fn: Any, /, *args: Any, **kwargs: Any) -> cf.Future[Any]:
        (chunk,) = args
        self.submitted += chunk
        fut: cf.Future[Any] = cf.Future()
        fut.set_result([scripted_record(t, self.rule(t)) for t in chunk])
        return fut


def scripted_metrics(score: float, collisions: int = 0, clearance_m: float = 0.3
                     ) -> dict[str, Any]:
    """The metrics of a run with BARN score ``score`` (0: a failure) and ``collisions``."""
    reached = score > 0 or collisions > 0
    return {"success": bool(score > 0 and collisions == 0), "reached_goal": reached,
            "collisions": collisions, "time_s": 10.0, "path_length_m": 5.0,
            "min_clearance_m": -0.05 if collisions else clearance_m,
            "barn_score": score if collisions == 0 else 0.0}


def scripted_record(task: RunTask, metrics: dict[str, Any]) -> RunRecord:
    """A finished run of ``task`` with ``metrics``."""
    outcome = "collision" if metrics.get("collisions") else (
        "reached" if metrics.get("success") else "timeout")
    return RunRecord(task.campaign, task.source, task.source_kind, task.source_hash, task.world,
                     task.planner, task.planner_name, task.params, task.param_hash, task.seed,
                     "ok", outcome, metrics, None, None, 0.01, "test:0", "test",
                     time_limit_s=10.0)


@contextmanager
def scripted(rule: Callable[[RunTask], dict[str, Any]]) -> Iterator[tuple[ScriptedRuns, int]]:
    """``(executor, slots)`` for ``tune(..., executor=...)`` with scripted runs."""
    yield ScriptedRuns(rule), 1
