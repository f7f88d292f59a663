"""Benchmark one MPPI cycle (Nav2's settings: 2000 samples x 56 steps, eight critics).

Usage::

    .venv/bin/python benchmarks/bench_mppi.py [--cycles 200] [--batch 2000] [--steps 56]

One core: BLAS and numba are held to one thread before numpy is imported. World: a 20 m x
20 m map at 0.05 m (400 x 400 cells) with 30 random boxes, a straight route through it and
the robot on it at 0.3 m/s; the local costmap is built once (as the planner does every
cycle, timed separately). For each motion model (``diff_drive``, ``omni`` with
nav2_bringup's ``vy_max`` 0.5 and ``ay_max`` 3.0, ``ackermann`` with a 0.5 m turning radius),
on the robot model that uses it, it prints, as one JSON object: the median, 10th and 90th
percentile of one full :meth:`Optimizer.eval_control` (ms) over ``--cycles`` cycles after a
warm-up that compiles the kernels, and the median of each phase (``noise``: drawing
``N(0, std)`` and adding the sequence; ``rollout``: the motion model's prediction and the
integration; ``critics``: the eight critics, and each one in ``critic_ms``; ``update``: control
effort, softmax, Savitzky-Golay, constraints, of which ``softmax`` is the weights and the
weighted mean of vx, ``smoothing`` the Savitzky-Golay filter); the rest of a cycle (``other``:
the state, the validator, the shift; the median of each cycle's rest). A cycle the scheduler
preempts on a shared machine (a slice of another process, about 4 ms here) shows in the
total's median and not in the phases': read the 10th percentile there. The optimiser's own
timings give the four phases; the critics, the softmax and the filter are timed by wrapping
them here (a few microseconds a cycle), so any source tree of the optimiser can be measured
(``benchmarks/interleave.py``).
Also one full ``mppi`` planner cycle (the above plus the rolling costmap and the path handler)
with the diff-drive and the omni robot.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import functools  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402

import fuzzydwa.planning.mppi.optimizer as optimizer_module  # noqa: E402
from fuzzydwa.config import RobotConfig, WindowConfig  # noqa: E402
from fuzzydwa.planning.core.base import Observation, Problem  # noqa: E402
from fuzzydwa.planning.core.parts import CRITICS  # noqa: E402
from fuzzydwa.planning.mppi import utils as mppi_utils  # noqa: E402
from fuzzydwa.planning.mppi.critics import motion_model_for, robot_constraints  # noqa: E402
from fuzzydwa.planning.mppi.models import MOTION_MODELS  # noqa: E402
from fuzzydwa.planning.mppi.optimizer import PHASES, MppiSettings, Optimizer  # noqa: E402
from fuzzydwa.planning.mppi.planner import (  # noqa: E402
    NAV2_CRITICS,
    local_costmap,
    resample_path,
)
from fuzzydwa.planning.mppi.utils import path_yaws  # noqa: E402
from fuzzydwa.planning.presets.factory import make_planner  # noqa: E402
from fuzzydwa.planning.presets.local import build_part  # noqa: E402
from fuzzydwa.world.grid import OccupancyGrid  # noqa: E402
from fuzzydwa.world.world import ObstacleState  # noqa: E402

ROBOT = RobotConfig(v_min_mps=-0.35, v_max_mps=0.5, w_max_radps=1.9, a_v_mps2=3.0,
                    a_w_radps2=3.5, radius_m=0.22, safety_margin_m=0.0)
"""nav2_bringup's limits (vx -0.35..0.5, wz 1.9, ax 3.0, az 3.5) and robot_radius 0.22."""

ROBOTS = {
    "diff_drive": ROBOT,
    # nav2_bringup's vy_max 0.5 and ay_max 3.0 (its Omni settings)
    "omni": dataclasses.replace(ROBOT, model="omni", vy_max_mps=0.5, a_vy_mps2=3.0),
    "ackermann": dataclasses.replace(ROBOT, model="ackermann", min_turning_radius_m=0.5),
}
"""The robot of each motion model (its robot model's ``mppi_motion_model``)."""


def world(seed: int) -> OccupancyGrid:
    rng = np.random.default_rng(seed)
    occ = np.zeros((400, 400), dtype=bool)
    occ[[0, -1], :] = True
    occ[:, [0, -1]] = True
    for _ in range(30):
        x, y = rng.integers(20, 380, 2)
        if abs(y - 200) < 12:  # keep the route clear
            continue
        w, h = rng.integers(4, 30, 2)
        occ[y:y + h, x:x + w] = True
    return OccupancyGrid(occ, 0.05, (0.0, 0.0))


TIMES: dict[str, float] = {}
"""The wrapped calls' times in the last cycle (s), by name."""


def timed(name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
    """``fn``, its time added to ``TIMES[name]`` on every call."""
    @functools.wraps(fn)
    def run(*args: Any, **kwargs: Any) -> Any:
        t0 = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            TIMES[name] = TIMES.get(name, 0.0) + time.perf_counter() - t0
    return run


# the optimiser looks both up by name at each call
optimizer_module.softmax_update = timed("softmax", optimizer_module.softmax_update)
mppi_utils.savitzky_golay_filter = timed("smoothing", mppi_utils.savitzky_golay_filter)


def bench_model(kind: str, cycles: int, settings: MppiSettings, grid: OccupancyGrid,
                path_left_m: float = 2.0) -> dict[str, object]:
    robot = ROBOTS[kind]
    constraints = robot_constraints(robot)
    model = motion_model_for(robot, constraints, settings.model_dt)
    assert type(model) is MOTION_MODELS.get(kind)
    window = WindowConfig()
    critics = [build_part(CRITICS, dict(c), "critics", robot=robot, window=window)
               for c in NAV2_CRITICS]
    for critic in critics:
        critic.add_costs = timed(f"critic:{critic.name}", critic.add_costs)  # type: ignore
    opt = Optimizer(settings, constraints, model, critics, 0.1)
    pose = (2.0, 10.0, 0.0)
    costmap = local_costmap(grid, pose[:2], 3.0, None, robot, 0.7, 3.0)
    path = resample_path(np.array([[2.0, 10.0], [18.0, 10.0]]), 0.05)
    local = path[:int(round(path_left_m / 0.05)) + 1]
    yaws = path_yaws(local)
    length = float(np.hypot(*np.diff(local, axis=0).T).sum())
    speed = (0.3, 0.0, 0.0)
    for _ in range(5):
        opt.eval_control(pose, speed, local, yaws, length, costmap)
    totals: list[float] = []
    others: list[float] = []
    phases: dict[str, list[float]] = {p: [] for p in PHASES}
    wrapped: dict[str, list[float]] = {}
    for _ in range(cycles):
        TIMES.clear()
        t0 = time.perf_counter()
        opt.eval_control(pose, speed, local, yaws, length, costmap)
        totals.append(time.perf_counter() - t0)
        for p in PHASES:
            phases[p].append(opt.timings[p])
        others.append(totals[-1] - sum(opt.timings[p] for p in PHASES))
        for name, v in TIMES.items():
            wrapped.setdefault(name, []).append(v)
    med = {p: float(np.median(v)) * 1e3 for p, v in phases.items()}
    sub = {k: round(float(np.median(v)) * 1e3, 3) for k, v in wrapped.items()}
    total = float(np.median(totals)) * 1e3
    return {"model": kind, "ms_median": round(total, 3),
            "ms_p10": round(float(np.percentile(totals, 10)) * 1e3, 3),
            "ms_p90": round(float(np.percentile(totals, 90)) * 1e3, 3),
            **{f"ms_{p}": round(v, 3) for p, v in med.items()},
            "ms_other": round(float(np.median(others)) * 1e3, 3),
            "critic_ms": {k.split(":", 1)[1]: v for k, v in sub.items() if ":" in k},
            "ms_softmax": sub.get("softmax", 0.0), "ms_smoothing": sub.get("smoothing", 0.0)}


def bench_planner(cycles: int, grid: OccupancyGrid, kind: str = "diff_drive"
                  ) -> dict[str, object]:
    window = WindowConfig()
    robot = ROBOTS[kind]
    planner = make_planner("mppi", robot, window, {"target": {"type": "route",
                                                              "line_of_sight": False}})
    pose = (2.0, 10.0, 0.0)
    problem = Problem(pose, (18.0, 10.0), grid, robot, window)
    planner.reset(problem)
    empty = ObstacleState.empty()
    velocity = (0.3, 0.0, 0.0) if kind == "omni" else (0.3, 0.0)
    obs = Observation(0.0, pose, velocity, grid, 0, empty, (18.0, 10.0))
    for _ in range(5):
        planner.plan(obs)
    times = []
    for _ in range(cycles):
        t0 = time.perf_counter()
        planner.plan(obs)
        times.append(time.perf_counter() - t0)
    return {"planner": "mppi", "model": kind,
            "ms_median": round(float(np.median(times)) * 1e3, 3),
            "ms_p10": round(float(np.percentile(times, 10)) * 1e3, 3),
            "local_costmap_cells": int(planner.costmap.costs.size)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=200)
    ap.add_argument("--batch", type=int, default=2000)
    ap.add_argument("--steps", type=int, default=56)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--path-left", type=float, default=2.0,
                    help="length of the local path (m); Nav2's thresholds choose which "
                         "critics score: at 2 GoalCritic (<= 1.4) and GoalAngleCritic "
                         "(<= 0.5) do not, at 0.5 PathFollowCritic (>= 1.4) does not")
    args = ap.parse_args()
    settings = MppiSettings(batch_size=args.batch, time_steps=args.steps)
    grid = world(args.seed)
    out = {"machine": platform.processor() or platform.machine(),
           "load_1min": round(os.getloadavg()[0], 2), "batch": args.batch,
           "steps": args.steps, "critics": len(NAV2_CRITICS), "path_left_m": args.path_left,
           "models": [bench_model(k, args.cycles, settings, grid, args.path_left)
                      for k in ("diff_drive", "omni", "ackermann")],
           "planner_cycle": [bench_planner(max(20, args.cycles // 4), grid, k)
                             for k in ("diff_drive", "omni")]}
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
