"""Golden hashes of the full per-cycle series of every bundled scenario x planner x seed.

The architecture refactoring (issue "one composable local planner") must leave every episode
bit-identical. This script hashes each episode's recorded series (every key but the wall-clock
``compute_ms``), its term names, global path and sub-goals, and compares them with
``tests/golden/series.json``:

    python benchmarks/golden_series.py --check     # exit 1 and list what differs
    python benchmarks/golden_series.py --write     # (re)record, after a deliberate change
    python benchmarks/golden_series.py --check --bare   # the planners without compensation

Two tables: ``series.json``, the planners as a user runs them (with the compensation layer,
:mod:`fuzzydwa.planning.wrappers.compensation`), and ``series-bare.json``, the same episodes with
``compensation: false``: the table recorded before the realism work, kept bit for bit, so the
ideal world with the compensations off replays exactly as it did.

``tests/test_golden.py`` runs the same check in the test suite.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

import numpy as np

GOLDEN = Path(__file__).resolve().parents[1] / "tests" / "golden" / "series.json"
GOLDEN_BARE = GOLDEN.with_name("series-bare.json")
BARE = {"compensation": False}
"""The parameters of the bare table's episodes."""
PLANNERS = ("dwa", "astar-dwa", "fuzzy-dwa")
SEEDS = (0, 1)
SKIP = ("compute_ms",)  # wall-clock time: never reproducible


def _digest(arrays: list[np.ndarray], text: str) -> str:
    h = hashlib.sha256(text.encode())
    for a in arrays:
        a = np.ascontiguousarray(np.asarray(a, dtype=np.float64))
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()[:32]


def episode_hash(scenario: str, planner: str, seed: int, params: dict | None = None
                 ) -> dict[str, str]:
    """Hashes of one episode: ``series`` (all recorded keys), ``route`` (path, sub-goals)."""
    from fuzzydwa.study.run import run_episode

    ep = run_episode(scenario, planner, seed, params=params, record_obstacles=False)
    keys = sorted(k for k in ep.series if k not in SKIP)
    series = _digest([ep.series[k] for k in keys], ",".join(keys) + "|"
                     + ",".join(ep.term_names))
    route = _digest([np.zeros((0, 2)) if p is None else p
                     for p in (ep.global_path, ep.subgoals)], "")
    return {"series": series, "route": route, "cycles": str(len(ep.series["t"]) - 1)}


def table(cases: list[tuple[str, str, int]] | None = None, params: dict | None = None
          ) -> dict[str, dict[str, str]]:
    """``{"scenario/planner/seed": hashes}`` for ``cases`` (default: all)."""
    return {f"{sc}/{pl}/{sd}": episode_hash(sc, pl, sd, params)
            for sc, pl, sd in (cases or all_cases())}


def all_cases() -> list[tuple[str, str, int]]:
    from fuzzydwa.scenario.build import bundled_scenarios

    return [(name, pl, sd) for name, _ in bundled_scenarios() for pl in PLANNERS for sd in SEEDS]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--write", action="store_true", help="record the table")
    mode.add_argument("--check", action="store_true", help="compare with the table")
    ap.add_argument("--bare", action="store_true",
                    help="the table of the planners without the compensation layer")
    args = ap.parse_args(argv)
    path = GOLDEN_BARE if args.bare else GOLDEN
    now = table(params=dict(BARE) if args.bare else None)
    if args.write:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(now, indent=1, sort_keys=True) + "\n")
        print(f"wrote {len(now)} episodes to {path}")
        return 0
    want = json.loads(path.read_text())
    bad = sorted(k for k in set(want) | set(now) if want.get(k) != now.get(k))
    for k in bad:
        print(f"differs: {k}: golden {want.get(k)} now {now.get(k)}")
    print(f"{len(now) - len(bad)} of {len(now)} episodes bit-identical")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
