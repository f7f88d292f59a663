"""A planner's results with noise and latency applied from outside it (the realism issue's check).

The planner is untouched; only what it reads and what its command does are perturbed, through
the Gymnasium environment (``fuzzydwa/Navigation-v0``), as a new user would try it:

* ``noise``: every cycle the planner's :class:`~fuzzydwa.planning.core.base.Observation` gets
  Gaussian noise on the pose (``--pose-sigma`` m on x and y, ``--heading-sigma`` rad) and on
  each sensed moving obstacle (``--obstacle-sigma`` m on its position, ``--obstacle-vsigma``
  m/s on its velocity);
* ``delay``: the command is applied ``--delay`` cycles late (the previous decision is stepped);
* ``both``.

Usage::

    W="random:100-119?size_m=15,15&density=0.06&dynamic=4&min_separation_m=9"
    W="$W&dynamic_speed_mps=0.2,0.8&time_limit_s=90"
    .venv/bin/python benchmarks/outside_check.py --worlds "$W" --seeds 0,1 \
        --conditions ideal,noise,delay,both --workers 2

``--worlds`` takes ``random:A-B?...`` (worlds A..B of the random source with those options),
or BARN files ``barn:DIR/world_NNN.npy`` with ``NNN`` a range ``A-B`` or list ``A,B,C``.
Prints one line per condition (runs with a collision, successes, mean BARN score where there is
one) and, with ``--json``, the per-run rows.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import re
import sys
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

CONDITIONS = ("ideal", "noise", "delay", "both")


def _expand(spec: str) -> list[str]:
    """World references from a spec with one ``A-B`` or ``A,B`` range."""
    m = re.match(r"^random:(\d+)-(\d+)(\?.*)?$", spec)
    if m:
        lo, hi, q = int(m.group(1)), int(m.group(2)), m.group(3) or ""
        return [f"random:{i}{q}" for i in range(lo, hi + 1)]
    m = re.match(r"^barn:(.*)world_([\d,\-]+)\.npy(\?.*)?$", spec)
    if m:
        base, nums, q = m.group(1), m.group(2), m.group(3) or ""
        idx: list[int] = []
        for part in nums.split(","):
            if "-" in part:
                a, b = part.split("-")
                idx.extend(range(int(a), int(b) + 1))
            else:
                idx.append(int(part))
        return [f"barn:{base}world_{i:03d}.npy{q}" for i in idx]
    return [spec]


def _seeds(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out.extend(range(int(a), int(b) + 1))
        else:
            out.append(int(part))
    return out


def run_one(job: dict[str, Any]) -> dict[str, Any]:
    """One episode of ``job`` (world, seed, condition, planner, sigmas, delay)."""
    import gymnasium

    import fuzzydwa.gym  # noqa: F401  (registers the environment)
    from fuzzydwa.world.world import ObstacleState

    cond = job["condition"]
    noisy = cond in ("noise", "both")
    delay = int(job["delay"]) if cond in ("delay", "both") else 0
    kwargs: dict[str, Any] = {"terminate_on_collision": False}
    if job.get("robot"):
        kwargs["robot"] = job["robot"]
    env = gymnasium.make("fuzzydwa/Navigation-v0", scenario=job["world"], **kwargs).unwrapped
    env.reset(seed=job["seed"])
    planner = env.scenario.planner(job["planner"], dict(job.get("params") or {}))
    planner.reset(env.problem)
    rng = np.random.default_rng([job["seed"], job["index"], 7919])
    queue: list[Any] = []
    info: dict[str, Any] = {}
    done = False
    while not done:
        obs = env.planner_observation
        if noisy:
            x, y, th = obs.pose
            pose = (x + rng.normal(0.0, job["pose_sigma"]), y + rng.normal(0.0, job["pose_sigma"]),
                    th + rng.normal(0.0, job["heading_sigma"]))
            o = obs.obstacles
            if len(o):
                o = ObstacleState(o.position + rng.normal(0.0, job["obstacle_sigma"],
                                                          o.position.shape),
                                  o.velocity + rng.normal(0.0, job["obstacle_vsigma"],
                                                          o.velocity.shape),
                                  o.size, o.is_square, o.index)
            obs = dataclasses.replace(obs, pose=pose, obstacles=o)
        decision = planner.plan(obs)
        queue.append(decision)
        applied = queue.pop(0) if len(queue) > delay else None
        if applied is None:  # nothing has arrived yet: the base holds its last command
            v, w = env.sim.velocity
            action = np.array([v, w], dtype=np.float32)
        else:
            env.propose(applied, 0.0, planner)
            action = np.asarray(applied.command, dtype=np.float32)
        _, _, terminated, truncated, info = env.step(action)
        done = terminated or truncated
    return {"world": job["world"], "seed": job["seed"], "condition": cond,
            "planner": job["planner"], "success": bool(info.get("is_success")),
            "collisions": int(info.get("collisions", 0)),
            "kinds": {k: int(info.get(f"collisions_{k}", 0))
                      for k in ("static", "moving", "while_stopped")},
            "barn_score": info.get("barn_score"), "time_s": float(info.get("time_s", 0.0))}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--worlds", action="append", required=True)
    ap.add_argument("--seeds", default="0,1")
    ap.add_argument("--planner", default="fuzzy-dwa")
    ap.add_argument("--robot", default=None)
    ap.add_argument("--params", default=None, help="planner parameters as JSON")
    ap.add_argument("--conditions", default=",".join(CONDITIONS))
    ap.add_argument("--pose-sigma", type=float, default=0.03)
    ap.add_argument("--heading-sigma", type=float, default=0.02)
    ap.add_argument("--obstacle-sigma", type=float, default=0.05)
    ap.add_argument("--obstacle-vsigma", type=float, default=0.1)
    ap.add_argument("--delay", type=int, default=1)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--json", default=None, help="write the per-run rows here")
    args = ap.parse_args(argv)
    worlds = [w for spec in args.worlds for w in _expand(spec)]
    conds = [c.strip() for c in args.conditions.split(",") if c.strip()]
    for c in conds:
        if c not in CONDITIONS:
            sys.exit(f"error: --conditions: unknown condition {c!r} (known: {CONDITIONS})")
    params = json.loads(args.params) if args.params else None
    jobs = [{"world": w, "seed": s, "index": i, "condition": c, "planner": args.planner,
             "robot": args.robot, "params": params, "pose_sigma": args.pose_sigma,
             "heading_sigma": args.heading_sigma, "obstacle_sigma": args.obstacle_sigma,
             "obstacle_vsigma": args.obstacle_vsigma, "delay": args.delay}
            for c in conds for i, w in enumerate(worlds) for s in _seeds(args.seeds)]
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        rows = list(pool.map(run_one, jobs, chunksize=2))
    for c in conds:
        rs = [r for r in rows if r["condition"] == c]
        n = len(rs)
        hit = sum(r["collisions"] > 0 for r in rs)
        ok = sum(r["success"] for r in rs)
        scores = [r["barn_score"] for r in rs if r["barn_score"] is not None]
        extra = f"  barn score {np.mean(scores):.3f}" if scores else ""
        print(f"{args.planner:10s} {c:6s} runs {n:4d}  with a collision {hit:3d} "
              f"({100.0 * hit / max(n, 1):5.1f} %)  success {ok / max(n, 1):.3f}{extra}")
        kinds = {k: sum(r["kinds"][k] for r in rs) for k in ("static", "moving", "while_stopped")}
        if hit:
            print("    contacts: " + ", ".join(f"{k} {v}" for k, v in kinds.items()))
        bad = [f"{r['world'].split('?')[0]} s{r['seed']}" for r in rs if r["collisions"]]
        if bad:
            print("    collided: " + ", ".join(bad))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(rows, fh, indent=1)


if __name__ == "__main__":
    main()
