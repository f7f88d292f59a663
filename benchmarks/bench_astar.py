"""A* against the Moving AI benchmarks: correctness over all rows and query rate.

Usage::

    python benchmarks/bench_astar.py [--maps arena,den312d,...] [--data DIR]
    python benchmarks/bench_astar.py --vs pyastar2d [--queries 50] [--repeats 7]

Prints one JSON object: per map the number of queries, failures, the largest |found - optimal|
over ALL rows, total queries per second (A* calls only; the numba kernel is compiled and the
per-size work arrays allocated before timing), and for maze512-32-0 and Berlin_0_256 the median
milliseconds per query over the rows of their longest bucket.

``--vs pyastar2d`` compares side by side with the C++ grid A* of ``pyastar2d`` (a benchmark-only
dependency: ``pip install 'fuzzydwa[bench]'``) on the ``--queries`` longest rows of
maze512-32-0 and Berlin_0_256 (by default; ``--maps`` to choose). Both planners run in the same
process on the same queries, interleaved (each repeat alternates which one goes first), through
their public calls (``astar_cells`` on the boolean grid; ``pyastar2d.astar_path`` on float32
weights, 1 free and inf blocked, ``allow_diagonal=True``). Per query the median over
``--repeats`` runs is taken, then the median over queries; the ratio is ours / pyastar2d.

pyastar2d solves an easier problem: a diagonal step costs the weight of the entered cell (1, the
same as a straight step) and may cut corners. Its paths are measured here with the Moving AI
cost model (octile length: 1 straight, sqrt(2) diagonal) and compared with the stored optimum;
corner cuts are counted.
"""

from __future__ import annotations

import argparse
import importlib
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path
from types import ModuleType

import numpy as np

from fuzzydwa.planning.route.astar import SearchWorkspace, astar_cells, path_length_cells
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
    ws = SearchWorkspace()  # the work arrays every query of the map reuses
    astar_cells(occ, *cells[0], workspace=ws)  # warm-up: kernel compiled/loaded, work arrays
    times = np.empty(len(rows))
    errors = np.full(len(rows), np.inf)
    expanded = 0
    for i, (q, (s, g)) in enumerate(zip(rows, cells, strict=True)):
        t0 = time.perf_counter()
        res = astar_cells(occ, s, g, workspace=ws)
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


def _corner_cuts(occ: np.ndarray, cells: np.ndarray) -> int:
    """Diagonal steps of a ``(n, 2)`` ``(ix, iy)`` path that pass a blocked orthogonal cell."""
    d = np.diff(cells, axis=0)
    diag = (d[:, 0] != 0) & (d[:, 1] != 0)
    a, dd = cells[:-1][diag], d[diag]
    return int(np.sum(occ[a[:, 1], a[:, 0] + dd[:, 0]] | occ[a[:, 1] + dd[:, 1], a[:, 0]]))


def _load_peer(name: str) -> ModuleType | None:
    try:
        return importlib.import_module(name)
    except ImportError:
        return None


def vs_pyastar2d(data: Path, name: str, peer: ModuleType, n_queries: int,
                 repeats: int) -> dict[str, object]:
    """Our A* and pyastar2d on the ``n_queries`` longest rows of one map, interleaved."""
    grid = load_movingai(data / "maps" / f"{name}.map")
    rows = load_movingai_scen(data / "scen" / f"{name}.map.scen")
    h = grid.shape[0]
    occ = grid.occupied
    weights = np.where(occ, np.inf, 1.0).astype(np.float32)
    order = sorted(range(len(rows)), key=lambda i: -rows[i].optimal_length)[:n_queries]
    queries = [rows[i] for i in order]
    ours_q = [((q.start[0], h - 1 - q.start[1]), (q.goal[0], h - 1 - q.goal[1]))
              for q in queries]
    peer_q = [((s[1], s[0]), (g[1], g[0])) for s, g in ours_q]  # pyastar2d takes (row, col)

    ws = SearchWorkspace()

    def run_ours(i: int) -> float:
        t0 = time.perf_counter()
        astar_cells(occ, *ours_q[i], workspace=ws)
        return time.perf_counter() - t0

    def run_peer(i: int) -> float:
        t0 = time.perf_counter()
        peer.astar_path(weights, *peer_q[i], allow_diagonal=True)
        return time.perf_counter() - t0

    # Untimed: warm-up of both, and the paths (lengths, corner cuts, our expansions).
    ours_len, ours_exp, peer_len, peer_cuts, ours_cuts = [], [], [], [], []
    for i in range(len(queries)):
        res = astar_cells(occ, *ours_q[i], workspace=ws)
        if not res.found:
            raise SystemExit(f"{name}: our A* found no path for a benchmark row")
        ours_len.append(res.length_cells)
        ours_exp.append(res.expanded)
        ours_cuts.append(_corner_cuts(occ, res.cells))
        path = peer.astar_path(weights, *peer_q[i], allow_diagonal=True)
        if path is None:
            raise SystemExit(f"{name}: pyastar2d found no path for a benchmark row")
        cells = np.asarray(path, dtype=np.int64)[:, ::-1]  # (row, col) -> (ix, iy)
        peer_len.append(path_length_cells(cells))
        peer_cuts.append(_corner_cuts(occ, cells))
    opt = np.array([q.optimal_length for q in queries])

    t_ours = np.empty((repeats, len(queries)))
    t_peer = np.empty((repeats, len(queries)))
    for r in range(repeats):
        for i in range(len(queries)):
            if (r + i) % 2 == 0:
                t_ours[r, i] = run_ours(i)
                t_peer[r, i] = run_peer(i)
            else:
                t_peer[r, i] = run_peer(i)
                t_ours[r, i] = run_ours(i)
    ours_med = np.median(t_ours, axis=0)
    peer_med = np.median(t_peer, axis=0)
    ours_ms = 1e3 * float(np.median(ours_med))
    peer_ms = 1e3 * float(np.median(peer_med))
    peer_excess = (np.array(peer_len) - opt) / opt
    return {
        "queries": len(queries),
        "repeats": repeats,
        "mean_optimal_length": round(float(opt.mean()), 1),
        "ours_ms_per_query": round(ours_ms, 3),
        "pyastar2d_ms_per_query": round(peer_ms, 3),
        "time_ratio_ours_over_pyastar2d": round(ours_ms / peer_ms, 3),
        "ratio_of_total_times": round(float(ours_med.sum() / peer_med.sum()), 3),
        "ours_max_abs_error_vs_optimal": float(np.max(np.abs(np.array(ours_len) - opt))),
        "ours_corner_cuts": int(sum(ours_cuts)),
        "ours_mean_expanded": round(float(np.mean(ours_exp))),
        "pyastar2d_octile_excess_over_optimal_pct": {
            "min": round(100 * float(peer_excess.min()), 2),
            "median": round(100 * float(np.median(peer_excess)), 2),
            "max": round(100 * float(peer_excess.max()), 2),
        },
        "pyastar2d_paths_with_corner_cuts": int(sum(c > 0 for c in peer_cuts)),
        "pyastar2d_corner_cuts": int(sum(peer_cuts)),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--maps", default=None,
                    help="comma-separated map names (default: all four; with --vs, "
                         + ",".join(LONGEST_BUCKET) + ")")
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA, help="movingai data folder")
    ap.add_argument("--vs", choices=["pyastar2d"], default=None,
                    help="compare side by side with a peer A* (benchmark-only dependency)")
    ap.add_argument("--queries", type=int, default=50, help="with --vs: longest rows per map")
    ap.add_argument("--repeats", type=int, default=7, help="with --vs: timed runs per query")
    args = ap.parse_args()
    if not (args.data / "maps").is_dir():
        print(f"Moving AI data not found at {args.data}", file=sys.stderr)
        return 2
    result: dict[str, object] = {
        "benchmark": "astar_movingai" if args.vs is None else f"astar_vs_{args.vs}",
        "python": platform.python_version(),
        "machine": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
    }
    if args.vs is not None:
        peer = _load_peer(args.vs)
        if peer is None:
            print(f"{args.vs} is not installed: pip install 'fuzzydwa[bench]'", file=sys.stderr)
            return 3
        names = (args.maps or ",".join(LONGEST_BUCKET)).split(",")
        result["pyastar2d"] = getattr(peer, "__version__", None) or _dist_version(args.vs)
        result["maps"] = {name: vs_pyastar2d(args.data, name, peer, args.queries, args.repeats)
                          for name in names if name}
    else:
        names = (args.maps or ",".join(MAPS)).split(",")
        result["maps"] = {name: bench_map(args.data, name) for name in names if name}
    print(json.dumps(result, indent=2))
    return 0


def _dist_version(dist: str) -> str | None:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(dist)
    except PackageNotFoundError:
        return None


if __name__ == "__main__":
    raise SystemExit(main())
