"""Running: one episode from a scenario, and one run as a record (shared by every command).

:func:`run_episode` is the library's one episode (``fuzzydwa run``, benchmarks, tests): it
raises on bad input. :func:`run_record` runs one planner on one seed of a study and always
returns a :class:`~fuzzydwa.study.records.RunRecord`: a run that raises is recorded (status
``error``, its message and traceback) and the study goes on. ``compare`` calls it for every run
in this process; ``bench`` workers call it through :func:`fuzzydwa.bench.runner.run_task`.
Both go through :func:`simulate`.
"""

from __future__ import annotations

import os
import socket
import time
import traceback
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import fuzzydwa
from fuzzydwa.config import RobotConfig
from fuzzydwa.scenario.build import ScenarioLike, load_scenario, scenario_hooks, with_robot
from fuzzydwa.sim.episode import Episode
from fuzzydwa.sim.simulator import SimSetup, Simulator
from fuzzydwa.study.records import RunRecord, error_text, stable_hash

__all__ = ["run_episode", "run_record", "simulate", "worker_id"]


def simulate(scenario: ScenarioLike, planner: str | None, seed: int | None,
             params: Mapping[str, Any] | None = None, *, record_obstacles: bool = True,
             setup: SimSetup | None = None) -> tuple[Episode, SimSetup]:
    """One episode of ``planner`` on ``seed`` of ``scenario``, with its source's extra metrics.

    Args:
        scenario: anything with ``setup`` and ``planner`` (:class:`ScenarioLike`).
        planner: planner name (the scenario's when None).
        seed: episode seed (the scenario's when None).
        params: planner parameters over the scenario's.
        record_obstacles: keep moving-obstacle positions per cycle (for figures).
        setup: the setup of ``seed``, when the caller has built it already.

    Returns:
        The episode and the setup it ran.
    """
    setup = scenario.setup(seed) if setup is None else setup
    plan = scenario.planner(planner, dict(params or {}))
    episode = Simulator(setup, record_obstacles=record_obstacles).run(plan)
    # source-specific metrics, e.g. the BARN score
    episode.metrics.update(scenario_hooks(scenario).extra_metrics(episode.metrics))
    return episode, setup


def run_episode(scenario: str | Path | ScenarioLike, planner: str | None = None,
                seed: int | None = None, *, weights: tuple[float, float, float] | None = None,
                params: dict[str, Any] | None = None, robot: RobotConfig | None = None,
                record_obstacles: bool = True) -> Episode:
    """Simulate one episode.

    Args:
        scenario: a bundled name, a YAML path, a source reference (``barn:...``), or a
            loaded scenario (:class:`~fuzzydwa.scenario.build.ScenarioLike`).
        planner: planner name (the scenario's when None).
        seed: episode seed (the scenario's when None).
        weights: fixed ``(alpha, beta, gamma)`` override (for planners with fixed weights).
        params: other planner parameters, overriding the scenario's (``{"recovery":
            {"enabled": False}}`` runs the bare planner, without the recovery layer).
        robot: replaces the scenario's whole robot (setup and planner; e.g. a preset of
            :data:`fuzzydwa.config.ROBOT_PRESETS`).
        record_obstacles: keep moving-obstacle positions per cycle (for plots and animations).
    """
    sc: ScenarioLike = load_scenario(scenario) if isinstance(scenario, str | Path) else scenario
    sc = with_robot(sc, robot)
    overrides = dict(params or {})
    if weights is not None:
        overrides["weights"] = weights
    return simulate(sc, planner, seed, overrides, record_obstacles=record_obstacles)[0]


def worker_id() -> str:
    """``host:pid`` of this process."""
    return f"{socket.gethostname()}:{os.getpid()}"


def run_record(scenario: Callable[[], ScenarioLike], planner_name: str, seed: int,
               params: Mapping[str, Any] | None = None, *, campaign: str, source: str,
               source_kind: str, source_hash: str, world: str, planner: str | None = None,
               param_hash: str | None = None, keep_episode: bool = False,
               record_obstacles: bool = False) -> RunRecord:
    """Run ``planner_name`` on ``seed`` and describe it; an exception becomes an error record.

    Args:
        scenario: builds (or returns) the scenario; what it raises is recorded too.
        planner_name: the registered planner name.
        seed: the episode seed.
        params: planner parameters.
        campaign: the study's name.
        source: the source's label.
        source_kind: the source's kind.
        source_hash: the source's settings hash.
        world: the world within the source.
        planner: the planner's label (``planner_name`` when None).
        param_hash: hash of name and parameters (computed when None).
        keep_episode: keep the episode on the record (for figures; it is never stored).
        record_obstacles: keep moving-obstacle positions per cycle.
    """
    params = dict(params or {})
    t0 = time.perf_counter()
    episode: Episode | None = None
    setup: SimSetup | None = None
    error: str | None = None
    tb: str | None = None
    try:
        sc = scenario()
        setup = sc.setup(seed)
        episode, _ = simulate(sc, planner_name, seed, params, record_obstacles=record_obstacles,
                              setup=setup)
    except Exception as exc:  # a run that raises is recorded, the study goes on
        error = error_text(exc)
        tb = traceback.format_exc()
    return RunRecord(
        campaign, source, source_kind, source_hash, world, planner or planner_name,
        planner_name, params,
        param_hash or stable_hash({"name": planner_name, "params": params}), int(seed),
        "ok" if episode is not None else "error",
        episode.outcome if episode is not None else None,
        dict(episode.metrics) if episode is not None else {}, error, tb,
        time.perf_counter() - t0, worker_id(), fuzzydwa.__version__,
        setup.time_limit_s if setup is not None else None,
        episode.scenario if episode is not None else "",
        episode if keep_episode else None)
