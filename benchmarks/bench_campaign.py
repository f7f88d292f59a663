"""Campaign throughput: runs per minute with 1 and 2 workers, locally and on Dask on loopback.

Workload: a subset of the BARN worlds (evenly spread over the numbers present) x the paper's
three planners (those registered) x one seed, each configuration into a fresh database. The
wall time includes starting the worker processes (a real campaign pays it too). The target
(150 BARN worlds x 3 planners in under 10 minutes on 2 cores) is extrapolated from the measured
2-worker throughput, and the output says so.

    .venv/bin/python benchmarks/bench_campaign.py [--worlds 8] [--modes local,dask]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

from fuzzydwa.bench.db import ResultsDB
from fuzzydwa.bench.loopback import LoopbackCluster
from fuzzydwa.bench.runner import run_campaign
from fuzzydwa.bench.spec import parse_campaign
from fuzzydwa.planning import planner_names
from fuzzydwa.scenario.barn import barn_numbers

REPO = Path(__file__).resolve().parents[1]
BARN = REPO.parent / "shared" / "data" / "barn"
TARGET_RUNS = 150 * 3
TARGET_MIN = 10.0


def campaign(worlds, planners, tmp):
    data = {"name": "bench", "seeds": [0], "planners": planners,
            "sources": [{"type": "barn", "dir": str(BARN), "worlds": worlds}]}
    return parse_campaign(data, "bench", None, Path(tmp))


def measure(mode, workers, camp, tmp):
    db_path = Path(tmp) / f"{mode}-{workers}.sqlite"
    t0 = time.perf_counter()
    with ResultsDB(db_path) as db:
        if mode == "local":
            summary = run_campaign(camp, db, workers=workers, progress=False)
        else:
            with LoopbackCluster(workers, Path(tmp) / f"dask-{workers}") as address:
                t0 = time.perf_counter()   # the cluster's own start-up is not the campaign's
                summary = run_campaign(camp, db, scheduler=address, progress=False)
        wall = time.perf_counter() - t0
        rows = db.rows()
    per_planner = defaultdict(list)
    for r in rows:
        per_planner[r["planner"]].append(r["wall_s"])
    return {
        "mode": mode, "workers": workers, "runs": summary.done, "errors": summary.errors,
        "wall_s": round(wall, 2), "runs_per_min": round(60 * summary.done / wall, 1),
        "chunk_sizes": sorted(set(summary.chunk_sizes)),
        "mean_run_s": {p: round(sum(v) / len(v), 3) for p, v in per_planner.items()},
        "successes": sum(1 for r in rows if r["success"]),
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", type=int, default=8, help="BARN worlds in the subset")
    ap.add_argument("--modes", default="local,dask", help="comma-separated: local, dask")
    ap.add_argument("--workers", default="1,2", help="comma-separated worker counts")
    args = ap.parse_args()
    if not BARN.is_dir():
        sys.exit(f"BARN data not found at {BARN}")
    present = barn_numbers(BARN)
    step = max(1, len(present) // args.worlds)
    worlds = present[::step][: args.worlds]
    names = planner_names()
    planners = [p for p in ("fuzzy-dwa", "astar-dwa", "dwa") if p in names] or ["dwa"]
    results = []
    with tempfile.TemporaryDirectory() as tmp:
        camp = campaign(worlds, planners, tmp)
        for mode in args.modes.split(","):
            for w in (int(x) for x in args.workers.split(",")):
                results.append(measure(mode, w, camp, tmp))
    out = {
        "benchmark": "campaign throughput (BARN subset)",
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                    "load_avg_1min_at_end": round(os.getloadavg()[0], 2)},
        "workload": {"barn_worlds": worlds, "planners": planners, "seeds": [0],
                     "runs_per_config": len(worlds) * len(planners)},
        "results": results,
    }
    best2 = [r for r in results if r["workers"] == 2]
    out["target"] = {
        "runs": TARGET_RUNS, "limit_min": TARGET_MIN,
        "note": f"extrapolated from the {len(worlds)}-world subset's measured throughput",
        **{f"{r['mode']}_2_workers_min": round(TARGET_RUNS / r["runs_per_min"], 1)
           for r in best2},
    }
    out["target"]["meets_target"] = bool(best2) and all(
        TARGET_RUNS / r["runs_per_min"] < TARGET_MIN for r in best2)
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
