"""The results database: one SQLite row per finished run, committed as it arrives.

Schema (``PRAGMA user_version = 1``)::

    campaigns(name TEXT PRIMARY KEY, spec_json TEXT, spec_hash TEXT, file TEXT,
              package_version TEXT, created_at TEXT, updated_at TEXT)
    runs(id INTEGER PRIMARY KEY,
         campaign, source, source_kind, source_hash, world, planner, planner_name,
         params_json, param_hash, seed,                      -- what ran (the run's key)
         status ('ok' | 'error'), outcome, error, traceback,
         success, reached_goal, collisions, time_s, path_length_m, min_clearance_m,
         heading_change_rad, v_variation, w_variation, cycles, no_admissible_cycles,
         compute_ms_per_cycle_mean,                          -- the episode metrics
         time_limit_s, barn_score, barn_t_opt_s, metrics_json,
         wall_s, worker, package_version, finished_at,
         UNIQUE(campaign, source, source_hash, world, planner, param_hash, seed))

``planner`` is the campaign's label for a planner variant (``planner_name`` the registered
name); ``source`` the source's label. Metric columns of a run that raised are NULL. Every metric
the simulator reports, including any it gains later, is also kept in ``metrics_json``.

Durability: WAL journal, ``synchronous=NORMAL`` (a committed run survives a crash or a kill of
the process; only a power loss can lose the last commits), and a commit after every row. Only
the process that runs the campaign writes; workers return results to it. A row is a
:class:`~fuzzydwa.study.records.RunRecord` (:meth:`ResultsDB.insert`, :meth:`ResultsDB.records`).
"""

from __future__ import annotations

import json
import math
import sqlite3
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from fuzzydwa.bench.spec import CampaignError
from fuzzydwa.study.records import RunRecord

__all__ = ["ResultsDB", "RUN_KEY", "METRIC_COLUMNS", "SCHEMA_VERSION"]

SCHEMA_VERSION = 1

RUN_KEY = ("campaign", "source", "source_hash", "world", "planner", "param_hash", "seed")
"""Columns that identify a run: ``--resume`` skips every key already in the database."""

METRIC_COLUMNS: tuple[tuple[str, str], ...] = (
    ("success", "INTEGER"),
    ("reached_goal", "INTEGER"),
    ("collisions", "INTEGER"),
    ("time_s", "REAL"),
    ("path_length_m", "REAL"),
    ("min_clearance_m", "REAL"),
    ("heading_change_rad", "REAL"),
    ("v_variation", "REAL"),
    ("w_variation", "REAL"),
    ("cycles", "INTEGER"),
    ("no_admissible_cycles", "INTEGER"),
    ("compute_ms_per_cycle_mean", "REAL"),
)
"""Episode metrics with a column of their own (see ``fuzzydwa.sim.episode.METRIC_KEYS``)."""

_EXTRA_COLUMNS: tuple[tuple[str, str], ...] = (
    ("time_limit_s", "REAL"),
    ("barn_score", "REAL"),
    ("barn_t_opt_s", "REAL"),
)

_SCHEMA = f"""
CREATE TABLE IF NOT EXISTS campaigns (
    name TEXT PRIMARY KEY,
    spec_json TEXT NOT NULL,
    spec_hash TEXT NOT NULL,
    file TEXT,
    package_version TEXT NOT NULL,
    created_at TEXT NOT NULL,
    updated_at TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS runs (
    id INTEGER PRIMARY KEY,
    campaign TEXT NOT NULL,
    source TEXT NOT NULL,
    source_kind TEXT NOT NULL,
    source_hash TEXT NOT NULL,
    world TEXT NOT NULL,
    planner TEXT NOT NULL,
    planner_name TEXT NOT NULL,
    params_json TEXT NOT NULL,
    param_hash TEXT NOT NULL,
    seed INTEGER NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('ok', 'error')),
    outcome TEXT,
    error TEXT,
    traceback TEXT,
    {", ".join(f"{name} {kind}" for name, kind in METRIC_COLUMNS + _EXTRA_COLUMNS)},
    metrics_json TEXT,
    wall_s REAL NOT NULL,
    worker TEXT,
    package_version TEXT NOT NULL,
    finished_at TEXT NOT NULL,
    UNIQUE ({", ".join(RUN_KEY)})
);
CREATE INDEX IF NOT EXISTS runs_by_group ON runs (campaign, source, planner);
"""

_INSERT_COLUMNS: tuple[str, ...] = (
    "campaign", "source", "source_kind", "source_hash", "world", "planner", "planner_name",
    "params_json", "param_hash", "seed", "status", "outcome", "error", "traceback",
    *(name for name, _ in METRIC_COLUMNS + _EXTRA_COLUMNS),
    "metrics_json", "wall_s", "worker", "package_version", "finished_at",
)
_INSERT_SQL = (f"INSERT OR IGNORE INTO runs ({', '.join(_INSERT_COLUMNS)}) "
               f"VALUES ({', '.join('?' for _ in _INSERT_COLUMNS)})")


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


def _sql_value(v: Any) -> Any:
    if v is None:
        return None
    if isinstance(v, bool):
        return int(v)
    if hasattr(v, "item"):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def _json(v: Any) -> str:
    def clean(x: Any) -> Any:
        x = _sql_value(x) if not isinstance(x, dict | list | tuple) else x
        if isinstance(x, dict):
            return {str(k): clean(y) for k, y in x.items()}
        if isinstance(x, list | tuple):
            return [clean(y) for y in x]
        return x

    return json.dumps(clean(v), sort_keys=True, allow_nan=False)


class ResultsDB:
    """A results database (created when missing).

    Args:
        path: the SQLite file.
        create: create the file when it does not exist (False: it must exist).

    Raises:
        CampaignError: the file is missing (with ``create=False``), not a SQLite database, or
            has a schema of another version.
    """

    def __init__(self, path: str | Path, *, create: bool = True) -> None:
        self.path = Path(path)
        if not create and not self.path.is_file():
            raise CampaignError("results database not found", str(self.path))
        if create and self.path.parent and not self.path.parent.exists():
            raise CampaignError("the database's folder does not exist", str(self.path))
        try:
            self._con = sqlite3.connect(str(self.path), timeout=30.0)
            self._con.row_factory = sqlite3.Row
            version = self._con.execute("PRAGMA user_version").fetchone()[0]
            if version not in (0, SCHEMA_VERSION):
                raise CampaignError(f"database schema version {version} is not "
                                    f"{SCHEMA_VERSION}", str(self.path))
            if create:
                self._con.execute("PRAGMA journal_mode=WAL")
                self._con.execute("PRAGMA synchronous=NORMAL")
                self._con.executescript(_SCHEMA)
                self._con.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
                self._con.commit()
            elif version == 0:
                raise CampaignError("not a fuzzydwa results database", str(self.path))
        except sqlite3.DatabaseError as exc:
            raise CampaignError(f"cannot open the database: {exc}", str(self.path)) from None

    # -- lifecycle --------------------------------------------------------------------------
    def close(self) -> None:
        """Close the connection."""
        self._con.close()

    def __enter__(self) -> ResultsDB:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- campaigns --------------------------------------------------------------------------
    def register_campaign(self, name: str, spec_json: str, spec_hash: str, file: str,
                          version: str) -> str | None:
        """Record a campaign (or update it); returns the spec hash stored before, if any."""
        row = self._con.execute("SELECT spec_hash FROM campaigns WHERE name = ?",
                                (name,)).fetchone()
        now = _now()
        if row is None:
            self._con.execute(
                "INSERT INTO campaigns (name, spec_json, spec_hash, file, package_version, "
                "created_at, updated_at) VALUES (?, ?, ?, ?, ?, ?, ?)",
                (name, spec_json, spec_hash, file, version, now, now))
        else:
            self._con.execute(
                "UPDATE campaigns SET spec_json = ?, spec_hash = ?, file = ?, "
                "package_version = ?, updated_at = ? WHERE name = ?",
                (spec_json, spec_hash, file, version, now, name))
        self._con.commit()
        return None if row is None else str(row["spec_hash"])

    def campaigns(self) -> list[str]:
        """Names of the campaigns with a record or a run, sorted."""
        rows = self._con.execute(
            "SELECT name FROM campaigns UNION SELECT DISTINCT campaign FROM runs ORDER BY 1")
        return [str(r[0]) for r in rows]

    def campaign_spec(self, name: str) -> dict[str, Any] | None:
        """The stored campaign spec (parsed JSON), if any."""
        row = self._con.execute("SELECT spec_json FROM campaigns WHERE name = ?",
                                (name,)).fetchone()
        return None if row is None else dict(json.loads(row["spec_json"]))

    # -- runs -------------------------------------------------------------------------------
    def done_keys(self, campaign: str) -> set[tuple[Any, ...]]:
        """Keys (:data:`RUN_KEY`) of every stored run of ``campaign``, errors included."""
        rows = self._con.execute(f"SELECT {', '.join(RUN_KEY)} FROM runs WHERE campaign = ?",
                                 (campaign,))
        return {tuple(r) for r in rows}

    def count(self, campaign: str | None = None) -> int:
        """Runs stored (of ``campaign``, or in all)."""
        if campaign is None:
            return int(self._con.execute("SELECT COUNT(*) FROM runs").fetchone()[0])
        return int(self._con.execute("SELECT COUNT(*) FROM runs WHERE campaign = ?",
                                     (campaign,)).fetchone()[0])

    def insert(self, rec: RunRecord) -> bool:
        """Store one run and commit; False when a run with that key was already there."""
        m = rec.metrics
        values: list[Any] = [
            rec.campaign, rec.source, rec.source_kind, rec.source_hash, rec.world, rec.planner,
            rec.planner_name, _json(dict(rec.params)), rec.param_hash, int(rec.seed),
            rec.status, rec.outcome, rec.error, rec.traceback,
        ]
        values += [_sql_value(m.get(name)) for name, _ in METRIC_COLUMNS]
        values += [_sql_value(rec.time_limit_s), _sql_value(m.get("barn_score")),
                   _sql_value(m.get("barn_t_opt_s"))]
        values += [_json(dict(m)) if m else None, float(rec.wall_s), rec.worker,
                   rec.package_version, _now()]
        cur = self._con.execute(_INSERT_SQL, values)
        self._con.commit()
        return cur.rowcount == 1

    def records(self, campaign: str | None = None) -> list[RunRecord]:
        """Every stored run (of ``campaign``) as a run record, in insertion order.

        The metrics are the run's own (``metrics_json``: every metric it reported).
        """
        return [RunRecord(
            r["campaign"], r["source"], r["source_kind"], r["source_hash"], r["world"],
            r["planner"], r["planner_name"], json.loads(r["params_json"]), r["param_hash"],
            int(r["seed"]), r["status"], r["outcome"],
            json.loads(r["metrics_json"]) if r["metrics_json"] else {}, r["error"],
            r["traceback"], float(r["wall_s"]), r["worker"] or "", r["package_version"],
            r["time_limit_s"]) for r in self.rows(campaign)]

    def rows(self, campaign: str | None = None) -> list[dict[str, Any]]:
        """Every stored run (of ``campaign``) as a dict of columns, in insertion order."""
        if campaign is None:
            cur = self._con.execute("SELECT * FROM runs ORDER BY id")
        else:
            cur = self._con.execute("SELECT * FROM runs WHERE campaign = ? ORDER BY id",
                                    (campaign,))
        return [dict(r) for r in cur]
