"""benchmarks/crowdnav_table.py pairs two planners' outcomes case by case (``--pair``)."""

from __future__ import annotations

import importlib.util
import json
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("crowdnav_table",
                                               ROOT / "benchmarks" / "crowdnav_table.py")
assert _spec is not None and _spec.loader is not None
table = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(table)


def _metrics(success: bool, collision: bool, compute_ms: float) -> dict[str, float]:
    return {"success": int(success), "crowd_collision": int(collision),
            "crowd_timeout": int(not success and not collision), "crowd_time_s": 10.0,
            "crowd_steps": 100, "discomfort_steps": 0, "discomfort_distance_sum_m": 0.0,
            "min_separation_m": 0.2, "crowdnav_reward": 0.1,
            "compute_ms_per_cycle_mean": compute_ms}


@pytest.fixture
def db(tmp_path: Path) -> Path:
    """Two planners on 10 cases of one source: A solves 0-7 (8, 9 collide), B 0-3 and 8
    (4-7 collide, 9 times out); a third planner ran only on another source."""
    path = tmp_path / "runs.sqlite"
    rows = []
    for seed in range(10):
        rows.append(("crowd", "a", seed, _metrics(seed < 8, seed >= 8, 1.0)))
        compile_ms = 900.0 if seed == 0 else 3.0  # a first run that compiled: the median is 3
        rows.append(("crowd", "b", seed, _metrics(seed < 4 or seed == 8, 4 <= seed < 8,
                                                  compile_ms)))
    rows.append(("other", "c", 0, _metrics(True, False, 2.0)))
    with sqlite3.connect(path) as con:
        con.execute("create table runs (campaign text, source text, planner text, seed int, "
                    "status text, outcome text, metrics_json text, wall_s real)")
        con.executemany("insert into runs values ('t', ?, ?, ?, 'ok', 'x', ?, 1.0)",
                        [(s, p, k, json.dumps(m)) for s, p, k, m in rows])
    return path


def test_pair_differences_are_case_by_case_with_an_interval(db: Path):
    out = table.paired(str(db), "a", "b")
    assert set(out) == {"crowd"}  # the other source has neither a nor b
    d = out["crowd"]
    assert d["n"] == 10
    assert d["only_subject"] == 4 and d["only_baseline"] == 1  # 4-7 for a, 8 for b
    assert d["success"].estimate == pytest.approx(0.8 - 0.5)
    assert d["collision"].estimate == pytest.approx(0.2 - 0.4)
    assert d["success"].low < 0.3 < d["success"].high
    assert d["success"].high <= 0.8  # 0.8: a resample of 10 with 8 net wins
    reverse = table.paired(str(db), "b", "a")["crowd"]
    assert reverse["success"].estimate == pytest.approx(-0.3)


def test_the_command_prints_compute_and_the_pair_line(db: Path):
    done = subprocess.run([sys.executable, "benchmarks/crowdnav_table.py", str(db),
                           "--pair", "a,b"], cwd=ROOT, capture_output=True, text=True,
                          check=True, env={"PYTHONPATH": str(ROOT / "src"), "PATH": ""})
    lines = done.stdout.splitlines()
    assert lines[0].endswith("| compute (ms/cycle) |")
    assert any(x.startswith("| crowd | b | 10 |") and x.endswith("| 3.0 |") for x in lines)
    assert lines[-1] == ("crowd: a - b over 10 cases: success +0.300 "
                         f"[{out_iv(db, 'success')}], collision -0.200 "
                         f"[{out_iv(db, 'collision')}]; solved by a only 4, by b only 1")


def out_iv(db: Path, key: str) -> str:
    v = table.paired(str(db), "a", "b")["crowd"][key]
    return f"{v.low:+.2f}, {v.high:+.2f}"


def test_a_malformed_pair_is_one_line_and_exit_2(db: Path):
    done = subprocess.run([sys.executable, "benchmarks/crowdnav_table.py", str(db),
                           "--pair", "a"], cwd=ROOT, capture_output=True, text=True,
                          env={"PYTHONPATH": str(ROOT / "src"), "PATH": ""})
    assert done.returncode == 2
    assert "--pair takes two planner labels" in done.stderr
    assert "Traceback" not in done.stderr
