"""Run one benchmark script under two source trees, alternately, and compare the medians.

Usage::

    git worktree add /tmp/perf-base 4764cc8          # the tree to compare with
    .venv/bin/python benchmarks/interleave.py --base /tmp/perf-base/src --new src \\
        --rounds 5 -- benchmarks/bench_dwa.py --cycles 300 --ref-cycles 2

Each round runs the script once per tree (the order alternates from round to round), with
``PYTHONPATH`` set to that tree, in a fresh process; the script must print one JSON object (every
script under ``benchmarks/`` does). On a shared machine the two trees then see the same load,
so their ratio is the number to read. Prints one JSON object: for every numeric value of the
script's output (nested keys joined by ``/``), the median over the rounds for each tree and the
ratio ``base / new``, plus the per-round values.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from typing import Any


def flatten(value: Any, prefix: str = "") -> dict[str, float]:
    """Numeric leaves of a JSON value, keyed by their path."""
    out: dict[str, float] = {}
    if isinstance(value, bool):
        return out
    if isinstance(value, int | float):
        out[prefix] = float(value)
    elif isinstance(value, dict):
        for k, v in value.items():
            out.update(flatten(v, f"{prefix}/{k}" if prefix else str(k)))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            out.update(flatten(v, f"{prefix}/{i}" if prefix else str(i)))
    return out


def run_once(tree: str, script: list[str]) -> tuple[dict[str, float], float]:
    env = dict(os.environ, PYTHONPATH=os.path.abspath(tree))
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, *script], env=env, capture_output=True, text=True,
                          check=False)
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f"{tree}: {' '.join(script)} failed:\n{done.stderr[-2000:]}")
    return flatten(json.loads(done.stdout)), wall


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--base", required=True, help="source tree of the reference (its src/)")
    ap.add_argument("--new", required=True, help="source tree measured against it")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("script", nargs=argparse.REMAINDER,
                    help="-- then the benchmark script and its arguments")
    args = ap.parse_args()
    script = args.script[1:] if args.script[:1] == ["--"] else args.script
    if not script:
        ap.error("give the benchmark script after --")
    trees = {"base": args.base, "new": args.new}
    rounds: dict[str, list[dict[str, float]]] = {"base": [], "new": []}
    walls: dict[str, list[float]] = {"base": [], "new": []}
    for r in range(args.rounds):
        for name in (("base", "new") if r % 2 == 0 else ("new", "base")):
            values, wall = run_once(trees[name], script)
            rounds[name].append(values)
            walls[name].append(round(wall, 2))
    keys = [k for k in rounds["new"][0] if all(k in v for v in rounds["base"] + rounds["new"])]
    table = {}
    for k in keys:
        b = statistics.median(v[k] for v in rounds["base"])
        n = statistics.median(v[k] for v in rounds["new"])
        table[k] = {"base": round(b, 6), "new": round(n, 6),
                    "base_over_new": round(b / n, 3) if n else None,
                    "rounds_base": [v[k] for v in rounds["base"]],
                    "rounds_new": [v[k] for v in rounds["new"]]}
    print(json.dumps({"script": script, "trees": trees, "rounds": args.rounds,
                      "process_wall_s": walls, "median": table}, indent=1))


if __name__ == "__main__":
    main()
