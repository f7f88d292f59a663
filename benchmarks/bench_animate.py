"""Time the GIF rendering of one long episode (target: a 60 s episode in under 20 s).

    .venv/bin/python benchmarks/bench_animate.py            # corridor-crossing, dwa 0.05,0.2,0.1
    .venv/bin/python benchmarks/bench_animate.py --scenario open-field --seed 1

Runs seeds from ``--seed`` on until an episode lasts at least ``--min-episode-s`` simulated
seconds (at most 10 tries; else the longest), renders its GIF the way ``fuzzydwa compare
--animate`` does, and prints one JSON line: render seconds, frames, episode length, GIF size.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from pathlib import Path

from fuzzydwa.scenario.build import load_scenario
from fuzzydwa.study.run import run_episode
from fuzzydwa.viz.animate import animate_episode


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="corridor-crossing")
    ap.add_argument("--planner", default="dwa")
    ap.add_argument("--weights", default="0.05,0.2,0.1",
                    help="fixed weights for dwa/astar-dwa; 'none' for the planner's own")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--min-episode-s", type=float, default=60.0)
    ap.add_argument("--out", type=Path, default=None, help="GIF path (default: a temp file)")
    args = ap.parse_args()

    sc = load_scenario(args.scenario)
    weights = None if args.weights == "none" else tuple(float(x) for x in
                                                        args.weights.split(","))
    best = None
    for seed in range(args.seed, args.seed + 10):
        ep = run_episode(sc, args.planner, seed, weights=weights)  # type: ignore[arg-type]
        if best is None or ep.metrics["time_s"] > best.metrics["time_s"]:
            best = ep
        if ep.metrics["time_s"] >= args.min_episode_s:
            break
    assert best is not None
    with tempfile.TemporaryDirectory() as tmp:
        path = args.out or Path(tmp) / "bench.gif"
        t0 = time.perf_counter()
        info = animate_episode(best, sc.world(best.seed), (sc.spec.goal.x, sc.spec.goal.y),
                               path, robot_radius_m=sc.robot.radius_m)
        seconds = time.perf_counter() - t0
        size = path.stat().st_size
    print(json.dumps({
        "benchmark": "gif_render", "scenario": sc.name, "planner": best.planner,
        "seed": best.seed, "outcome": best.outcome,
        "episode_s": round(float(best.metrics["time_s"]), 2),
        "instants": int(len(best.series["t"])), "frames": info.frames,
        "sim_s_per_frame": round(info.sim_s_per_frame, 3), "seconds": round(seconds, 3),
        "gif_bytes": size, "target_s": 20.0, "ok": seconds < 20.0,
        "cpus": os.cpu_count(), "python": platform.python_version(),
    }))


if __name__ == "__main__":
    main()
