import os
import signal
import sqlite3
import subprocess
import sys
import time

import pytest
from campaign_testkit import BIN, COMPARED, keyed, tiny_campaign, write_campaign

import fuzzydwa
from fuzzydwa.bench.db import RUN_KEY, ResultsDB
from fuzzydwa.bench.loopback import LoopbackCluster, free_port
from fuzzydwa.bench.runner import plan_runs, run_campaign, run_chunk
from fuzzydwa.bench.spec import CampaignError, load_campaign_file

REQUIRED_COLUMNS = {"campaign", "planner", "source", "world", "seed", "status", "success",
                    "collisions", "time_s", "path_length_m", "param_hash", "error", "wall_s",
                    "package_version", "barn_score"}


@pytest.fixture(scope="module")
def local_run(tmp_path_factory):
    d = tmp_path_factory.mktemp("local")
    campaign = load_campaign_file(write_campaign(d / "tiny.yaml", tiny_campaign()))
    # One run of each source and planner first, in this process: its compiled kernels are
    # then on disk (and in the workers this process forks), so the runner measures runs, not
    # numba compiling them on a fresh checkout, and sizes its chunks by that.
    first: dict[tuple[str, str], object] = {}
    for task in plan_runs(campaign):
        first.setdefault((task.source, task.planner), task)
    run_chunk(list(first.values()))  # type: ignore[arg-type]
    with ResultsDB(d / "local.sqlite") as db:
        summary = run_campaign(campaign, db, workers=2, progress=False)
        rows = db.rows()
    return campaign, summary, rows, d / "local.sqlite"


def test_local_campaign_stores_every_run_once(local_run):
    campaign, summary, rows, path = local_run
    plan = plan_runs(campaign)
    assert summary.total == len(plan) == len(rows) == summary.done
    assert {tuple(r[k] for k in RUN_KEY) for r in rows} == {t.key for t in plan}
    assert REQUIRED_COLUMNS <= set(rows[0])
    assert {r["package_version"] for r in rows} == {fuzzydwa.__version__}
    bad = [r for r in rows if r["source"] == "impossible"]
    good = [r for r in rows if r["source"] != "impossible"]
    # A run that raises is an error row with its exception, and the campaign goes on.
    assert bad and all(r["status"] == "error" and "no start-goal pair" in r["error"]
                       and r["success"] is None for r in bad)
    assert summary.errors == len(bad)
    assert good and all(r["status"] == "ok" and r["time_s"] > 0 for r in good)
    assert all(r["time_limit_s"] == (3.0 if r["source"] == "scenario" else 6.0) for r in good)
    assert max(summary.chunk_sizes) > 1   # short runs travel in chunks
    with sqlite3.connect(path) as con:
        assert con.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


def test_rerun_needs_resume_and_resume_does_nothing_when_complete(local_run):
    campaign, _, rows, path = local_run
    with ResultsDB(path) as db:
        with pytest.raises(CampaignError, match="--resume"):
            run_campaign(campaign, db, workers=1, progress=False)
        again = run_campaign(campaign, db, workers=1, progress=False, resume=True)
        assert again.skipped == again.total == len(rows) and again.done == 0
        assert db.count() == len(rows)


def test_runs_are_deterministic_in_process(local_run):
    campaign, _, rows, _ = local_run
    by_key = keyed(rows)
    tasks = [t for t in plan_runs(campaign) if t.source == "random"][:4]
    for rec in run_chunk(tasks):
        stored = by_key[rec.key]
        assert rec.status == stored["status"] == "ok"
        for k in ("time_s", "path_length_m", "collisions", "cycles"):
            assert rec.metrics[k] == pytest.approx(stored[k], abs=0), k


# -- Dask --------------------------------------------------------------------------------------

@pytest.fixture
def dask_cluster(tmp_path):
    # Dask is part of the development install: its absence is a failure, not a skip.
    assert (BIN / "dask").exists(), f"no dask executable next to the interpreter ({BIN})"
    with LoopbackCluster(2, tmp_path) as address:
        yield address


def test_dask_cluster_gives_the_same_results(local_run, dask_cluster, tmp_path):
    campaign, _, local_rows, _ = local_run
    with ResultsDB(tmp_path / "dask.sqlite") as db:
        summary = run_campaign(campaign, db, scheduler=dask_cluster, progress=False)
        rows = db.rows()
    assert summary.slots == 2 and summary.lost == 0
    assert len({r["worker"] for r in rows}) == 2   # both workers took part
    local, remote = keyed(local_rows), keyed(rows)
    assert set(local) == set(remote)
    for key, row in local.items():
        assert {c: row[c] for c in COMPARED} == {c: remote[key][c] for c in COMPARED}, key


def test_unreachable_scheduler_is_a_campaign_error(local_run, tmp_path):
    campaign, *_ = local_run
    with ResultsDB(tmp_path / "x.sqlite") as db, \
            pytest.raises(CampaignError, match="cannot connect"):
        run_campaign(campaign, db, scheduler=f"tcp://127.0.0.1:{free_port()}",
                     progress=False, connect_timeout_s=1.0)


# -- kill and resume ---------------------------------------------------------------------------

def _count(path):
    try:
        with sqlite3.connect(f"file:{path}?mode=ro", uri=True, timeout=5) as con:
            return con.execute("SELECT COUNT(*) FROM runs").fetchone()[0]
    except sqlite3.OperationalError:
        return 0


# The real CLI in a child process that hangs once its third row is committed (announcing it
# with a marker file), so the kill lands mid-campaign at a known point whatever the speed of
# the machine, instead of racing a fast campaign with polling.
_HANG_AFTER_THREE_ROWS = """
import sys, time
from pathlib import Path
from fuzzydwa.bench import db
marker = Path(sys.argv[1])
real_insert = db.ResultsDB.insert
inserted = [0]
def insert(self, rec):
    stored = real_insert(self, rec)
    inserted[0] += 1
    if inserted[0] == 3:
        marker.write_text("three rows")
        time.sleep(600)
    return stored
db.ResultsDB.insert = insert
from fuzzydwa.cli import main
main(sys.argv[2:])
"""


def test_killed_campaign_resumes_with_every_run_exactly_once(tmp_path):
    data = tiny_campaign("killme", seeds=[0, 1], worlds=3, bad_source=False,
                         chunk_target_s=0.05)
    path = write_campaign(tmp_path / "killme.yaml", data)
    campaign = load_campaign_file(path)
    total = len(plan_runs(campaign))
    db = tmp_path / "k.sqlite"
    marker = tmp_path / "three-rows"
    proc = subprocess.Popen([sys.executable, "-c", _HANG_AFTER_THREE_ROWS, str(marker),
                             "bench", str(path), "--db", str(db),
                             "--workers", "1", "--no-progress"], start_new_session=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 90
        while not marker.exists():
            assert proc.poll() is None, proc.stdout.read().decode()
            assert time.monotonic() < deadline, "no rows appeared"
            time.sleep(0.05)
        assert proc.poll() is None
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=10)
        proc.stdout.close()
    assert proc.returncode == -signal.SIGKILL
    kept = _count(db)
    assert kept == 3 < total
    with sqlite3.connect(db) as con:
        assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    with ResultsDB(db) as rdb:
        summary = run_campaign(campaign, rdb, workers=2, progress=False, resume=True)
        rows = rdb.rows()
    assert summary.skipped == kept and summary.done == total - kept
    keys = [tuple(r[k] for k in RUN_KEY) for r in rows]
    assert len(keys) == len(set(keys)) == total
    assert set(keys) == {t.key for t in plan_runs(campaign)}
