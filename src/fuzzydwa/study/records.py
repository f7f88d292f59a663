"""The one run record of every study, and how its numbers are named and written.

A :class:`RunRecord` says what ran (study, source, world, planner and its parameters, seed) and
how it ended (status, outcome, metrics, error). ``compare`` keeps the episode on it for its
figures; ``bench`` stores it in SQLite (:mod:`fuzzydwa.bench.db`) and ``report`` reads it
back. :meth:`RunRecord.row` is its flat row, as ``metrics.csv`` / ``metrics.json`` hold it.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from fuzzydwa.names import stable_hash
from fuzzydwa.sim.episode import METRIC_KEYS, Episode, outcome_label

__all__ = ["RunRecord", "RECORD_KEYS", "OUTCOME_KEYS", "SCORE_KEYS", "METRIC_LABELS",
           "metric_label", "outcome_label", "clean_value", "stable_hash", "error_text",
           "write_runs", "write_json"]

RECORD_KEYS: tuple[str, ...] = ("planner", "seed", "scenario", "outcome", "status", "error",
                                *METRIC_KEYS)
"""Columns of ``metrics.csv`` (and keys of each ``metrics.json`` record), in order; metrics a
source adds (``barn_score``) follow."""

OUTCOME_KEYS: tuple[str, ...] = ("success", "reached_goal", "collisions", "collisions_static",
                                  "collisions_moving", "collisions_while_stopped")
"""Metrics averaged over every finished run (how runs end); every other metric is averaged over
the successful runs only, so a timed-out run never makes a planner look faster or shorter."""

SCORE_KEYS: tuple[str, ...] = ("barn_score",)
"""Scores every run has, 0 for a failure: averaged over every run, a run that raised scoring 0."""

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
    "barn_score": "BARN score",
})
"""Human headers of the metric keys."""


def metric_label(key: str) -> str:
    """The human header of a metric key (the key itself, in words, when unknown)."""
    return METRIC_LABELS.get(key, key.replace("_", " "))


def clean_value(v: Any) -> Any:
    """A JSON-ready value: non-finite floats become None, numpy scalars Python ones."""
    if isinstance(v, float | np.floating) and not math.isfinite(float(v)):
        return None
    if isinstance(v, np.generic):
        return v.item()
    return v


def error_text(exc: BaseException) -> str:
    """``Type: message`` of an exception, on one line."""
    text = f"{type(exc).__name__}: {exc}"
    return text.splitlines()[0] if text.strip() else type(exc).__name__


@dataclass(frozen=True)
class RunRecord:
    """One run of one planner on one world and seed: the record of every study.

    Attributes:
        campaign: the study's name (a campaign's, or the scenario's for ``compare``).
        source: label of the source the world comes from.
        source_kind: the source's kind (``scenario``, ``random``, ``barn``, ...).
        source_hash: :func:`stable_hash` of the source's settings.
        world: the world within the source.
        planner: the planner's label (a campaign's variant label, or its name).
        planner_name: the registered planner name.
        params: its parameters.
        param_hash: :func:`stable_hash` of name and parameters.
        seed: the episode seed.
        status: ``"ok"``, or ``"error"`` (the run raised).
        outcome: the episode's outcome (``reached``, ``timeout``, ...); None on error.
        metrics: episode metrics plus source-specific ones (``barn_score``); empty on error.
        error: ``Type: message`` of the exception; None when ok.
        traceback: the formatted traceback; None when ok.
        wall_s: wall-clock seconds of the run (building the world included).
        worker: ``host:pid`` of the process that ran it.
        package_version: ``fuzzydwa.__version__`` of that process.
        time_limit_s: the run's simulated time limit.
        scenario: the name the episode gives its scenario (the world when empty).
        episode: the episode, when the study keeps it (``compare``, for figures); never stored.
    """

    campaign: str
    source: str
    source_kind: str
    source_hash: str
    world: str
    planner: str
    planner_name: str
    params: Mapping[str, Any]
    param_hash: str
    seed: int
    status: str
    outcome: str | None
    metrics: Mapping[str, Any]
    error: str | None
    traceback: str | None
    wall_s: float
    worker: str
    package_version: str
    time_limit_s: float | None = None
    scenario: str = ""
    episode: Episode | None = field(default=None, compare=False, repr=False)

    @property
    def key(self) -> tuple[str, str, str, str, str, str, int]:
        """The run's identity (:data:`fuzzydwa.bench.db.RUN_KEY`)."""
        return (self.campaign, self.source, self.source_hash, self.world, self.planner,
                self.param_hash, self.seed)

    @property
    def ok(self) -> bool:
        """Whether the run finished (did not raise)."""
        return self.status == "ok"

    @property
    def succeeded(self) -> bool:
        """Whether it finished and succeeded (goal reached in time, no collision)."""
        return self.ok and bool(self.metrics.get("success"))

    def row(self) -> dict[str, Any]:
        """The flat row of ``metrics.csv`` / ``metrics.json`` (:data:`RECORD_KEYS` first).

        A run that raised has outcome ``"error"``, its message and no metric values.
        """
        row: dict[str, Any] = {"planner": self.planner, "seed": self.seed,
                               "scenario": self.scenario or self.world,
                               "outcome": self.outcome if self.ok else "error",
                               "status": self.status, "error": self.error or ""}
        row.update({k: None for k in METRIC_KEYS})
        row.update({k: clean_value(v) for k, v in self.metrics.items()})
        return row


def write_json(path: Path, data: Any) -> Path:
    """Write ``data`` as JSON (non-finite numbers refused), atomically; return the path."""
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=1, allow_nan=False))
    tmp.replace(path)
    return path


def write_runs(out_dir: Path, records: Sequence[RunRecord]) -> tuple[Path, Path]:
    """``metrics.csv`` and ``metrics.json``: one row per run (:meth:`RunRecord.row`).

    Written atomically, so they can be rewritten after every run and an interrupted study
    keeps what finished.
    """
    rows = [r.row() for r in records]
    keys = list(RECORD_KEYS)
    for row in rows:
        keys.extend(k for k in row if k not in keys)
    csv_path = out_dir / "metrics.csv"
    tmp = out_dir / "metrics.csv.tmp"
    with tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=keys)
        w.writeheader()
        for row in rows:
            w.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in keys})
    tmp.replace(csv_path)
    json_path = write_json(out_dir / "metrics.json",
                           [{k: clean_value(row.get(k)) for k in keys} for row in rows])
    return csv_path, json_path
