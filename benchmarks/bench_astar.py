"""A* against the Moving AI benchmarks: correctness over all rows and query rate.

Usage: python benchmarks/bench_astar.py [--maps arena,den312d,...] [--data DIR]

Prints one JSON object: per map the number of queries, failures, the largest |found - optimal|
over ALL rows, total queries per second (A* calls only; the numba kernel is compiled and the
per-size work arrays allocated before timing), and for maze512-32-0 and Berlin_0_256 the median
milliseconds per query over the rows of their longest bucket.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from fuzzydwa.planning.astar import astar_cells
from fuzzydwa.world.grid import load_movingai, load_movingai_scen

REPO = Path(__file__).resolve().parents[1]
DEFAULT_DATA = REPO.parent / "shared" / "data" / "movingai"
MAPS = ("arena", "den312d", "Berlin_0_256", "maze512-32-0")
LONGEST_BUCKET = ("maze512-32-0", "Berlin_0_256")


def bench_map(data: Path, name: str) -> dict[str, object]:
    grid = load_movingai(data / "maps" / f"{name}.map")
    rows = load_movingai_scen(data / "scen" / f"{name}.map.scen")
    h = grid.shape[0]
    occ = grid.occupied
    cells = [((q.start[0], h - 1 - q.start[1]), (q.goal[0], h - 1 - q.goal[1])) for q in rows]
    astar_cells(occ, *cells[0])  # warm-up: kernel compiled/loaded, work arrays for this size
    times = np.empty(len(rows))
    errors = np.full(len(rows), np.inf)
    expanded = 0
    for i, (q, (s, g)) in enumerate(zip(rows, cells, strict=True)):
        t0 = time.perf_counter()
        res = astar_cells(occ, s, g)
        times[i] = time.perf_counter() - t0
        expanded += res.expanded
        if res.found:
            errors[i] = abs(res.length_cells - q.optimal_length)
    out: dict[str, object] = {
        "queries": len(rows),
        "failed": int(np.isinf(errors).sum()),
        "max_abs_error": float(errors.max()),
        "total_s": float(times.sum()),
        "queries_per_s": float(len(rows) / times.sum()),
        "expanded_per_s": float(expanded / times.sum()),
    }
    if name in LONGEST_BUCKET:
        top = max(q.bucket for q in rows)
        sel = [i for i, q in enumerate(rows) if q.bucket == top]
        out["longest_bucket"] = {
            "bucket": top,
            "rows": len(sel),
            "mean_optimal_length": float(np.mean([rows[i].optimal_length for i in sel])),
            "median_ms_per_query": 1e3 * statistics.median(float(times[i]) for i in sel),
        }
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default=",".join(MAPS), help="comma-separated map names")
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA, help="movingai data folder")
    args = ap.parse_args()
    if not (args.data / "maps").is_dir():
        print(f"Moving AI data not found at {args.data}", file=sys.stderr)
        return 2
    result: dict[str, object] = {
        "benchmark": "astar_movingai",
        "python": platform.python_version(),
        "machine": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "maps": {name: bench_map(args.data, name) for name in args.maps.split(",") if name},
    }
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
