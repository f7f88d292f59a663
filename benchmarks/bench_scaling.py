"""Cycle time of every planner against the number of window samples, and episode speed.

Usage::

    .venv/bin/python benchmarks/bench_scaling.py [--plot FILE] [--cycles 60] [--seeds 3]

Prints one JSON object:

* ``scaling``: per planner, for windows of about 55 to 5,000 samples x 30 steps, the median
  milliseconds per ``plan`` call and nanoseconds per sample-step, on the ``paper-one-way`` world
  (known map, 3 moving obstacles in view) at a fixed mid-route state. The window is widened by
  giving the robot large accelerations and choosing the resolutions that give the grid size.
* ``fit``: per planner, the least-squares line through the scaling rows, milliseconds per
  cycle = ``fixed_ms`` + ``per_sample_us`` / 1000 x samples: what a cycle costs whatever its
  window, and what each sample (of 30 steps) adds.
* ``episode``: per planner, the real-time factor of whole ``paper-one-way`` episodes (simulated
  seconds per wall-clock second, planner and simulator together, one core), the mean over
  ``--seeds`` seeds after one warm-up episode; ``real_time_factor_cpu`` the same per second of
  the process's CPU time (on a shared machine, what other jobs' share of the cores does not
  change).

``--episode-scenarios A,B`` times episodes of other scenarios (the episode part is then keyed by
scenario), ``--planners`` restricts the planners, ``--episodes-only`` skips the scaling part,
``--realism typical`` times the episodes with realism (lidar, costmap, tracker, localisation,
actuation at 0.01 s; docs/design.md, Realism).
With ``--plot FILE`` it also draws the scaling curves (log-log) to FILE.
"""

from __future__ import annotations

import argparse
import json
import math
import time

import numpy as np

from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.planning import make_planner, planner_names
from fuzzydwa.planning.core.base import Observation, Problem
from fuzzydwa.scenario import load_scenario
from fuzzydwa.study.run import run_episode

GRIDS = [(5, 11), (11, 11), (11, 21), (21, 21), (31, 41), (51, 51), (71, 71)]


def scaling(cycles: int) -> dict[str, list[dict[str, float]]]:
    sc = load_scenario("paper-one-way")
    setup = sc.setup(0)
    grid = setup.world.known
    pose = (9.0, 11.0, math.radians(45.0))
    obstacles = setup.world.obstacles_at(10.0)
    out: dict[str, list[dict[str, float]]] = {}
    for name in planner_names():
        rows = []
        for nv, nw in GRIDS:
            if (nv, nw) == (5, 11):
                robot, window = RobotConfig(), WindowConfig()
            else:
                robot = RobotConfig(a_v_mps2=2.0, a_w_radps2=math.radians(150.0),
                                    w_max_radps=math.radians(60.0))
                window = WindowConfig(v_resolution_mps=0.4 / (nv - 1),
                                      w_resolution_radps=math.radians(30.0) / (nw - 1),
                                      max_samples_v=nv, max_samples_w=nw)
            planner = make_planner(name, robot, window)
            planner.reset(Problem(setup.start_pose, setup.goal_xy, grid, robot, window))
            obs = Observation(10.0, pose, (0.5, 0.0), grid, 0, obstacles, setup.goal_xy)
            d = planner.plan(obs)  # warm-up (compiles kernels, first-cycle weights)
            times = []
            for _ in range(cycles):
                t0 = time.perf_counter()
                d = planner.plan(obs)
                times.append(time.perf_counter() - t0)
            med = float(np.median(times))
            rows.append({"samples": d.n_samples, "steps": window.steps,
                         "ms_per_cycle": round(med * 1e3, 4),
                         "ns_per_sample_step": round(med * 1e9 / (d.n_samples * window.steps),
                                                     2)})
        out[name] = rows
    return out


def episodes(seeds: int, scenario: str = "paper-one-way",
             planners: list[str] | None = None, realism: str | None = None
             ) -> dict[str, dict[str, float]]:
    out = {}
    if realism is not None:
        from fuzzydwa.scenario.build import with_realism

        scenario = with_realism(load_scenario(scenario), realism)  # type: ignore[assignment]
    for name in planners or planner_names():
        run_episode(scenario, name, 0, record_obstacles=False)  # warm-up
        sim_s, wall_s, cpu_s = 0.0, 0.0, 0.0
        for seed in range(seeds):
            t0, c0 = time.perf_counter(), time.process_time()
            ep = run_episode(scenario, name, seed, record_obstacles=False)
            wall_s += time.perf_counter() - t0
            cpu_s += time.process_time() - c0
            sim_s += ep.metrics["time_s"]
        out[name] = {"sim_s": round(sim_s, 2), "wall_s": round(wall_s, 3),
                     "real_time_factor": round(sim_s / wall_s, 1),
                     "cpu_s": round(cpu_s, 3),
                     "real_time_factor_cpu": round(sim_s / cpu_s, 1)}
    return out


def fit(data: dict[str, list[dict[str, float]]]) -> dict[str, dict[str, float]]:
    """Per planner: fixed cost (ms) and cost per sample (us) of a cycle, least squares."""
    out = {}
    for name, rows in data.items():
        n = np.array([r["samples"] for r in rows], dtype=float)
        ms = np.array([r["ms_per_cycle"] for r in rows], dtype=float)
        slope, intercept = np.polyfit(n, ms, 1)
        out[name] = {"fixed_ms": round(float(intercept), 4),
                     "per_sample_us": round(float(slope) * 1e3, 4)}
    return out


def plot(data: dict[str, list[dict[str, float]]], path: str) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 4.5), layout="constrained")
    ax = fig.add_subplot()
    for name, rows in data.items():
        ax.loglog([r["samples"] for r in rows], [r["ms_per_cycle"] for r in rows], "o-",
                  label=name)
    ax.axhline(100.0, color="grey", ls="--", lw=1, label="control period (100 ms)")
    ax.set_xlabel("samples per cycle (x 30 rollout steps)")
    ax.set_ylabel("planner time per cycle (ms)")
    ax.set_title("Cycle time versus window size (paper-one-way world)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.savefig(path, dpi=120)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--plot", default=None)
    ap.add_argument("--cycles", type=int, default=60)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--episode-scenarios", default="paper-one-way",
                    help="comma-separated scenarios of the episode part")
    ap.add_argument("--planners", default=None, help="comma-separated planners (default: all)")
    ap.add_argument("--episodes-only", action="store_true", help="skip the scaling part")
    ap.add_argument("--realism", default=None, help="realism of the episodes (a preset)")
    args = ap.parse_args()
    planners = args.planners.split(",") if args.planners else None
    data = {} if args.episodes_only else scaling(args.cycles)
    result: dict[str, object] = {"scaling": data, "fit": fit(data) if data else {}, "episode": {
        sc: episodes(args.seeds, sc, planners, args.realism)
        for sc in args.episode_scenarios.split(",")}}
    if args.plot and data:
        plot(data, args.plot)
        result["plot"] = args.plot
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
