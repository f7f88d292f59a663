"""Benchmark a dwa / fuzzy-dwa control cycle on the omnidirectional robot model, fused and by parts.

Usage::

    .venv/bin/python benchmarks/bench_omni.py [--seed 0] [--states 40] [--repeats 3]

World and states: ``bench_dwa.py``'s (a 30 m x 30 m map at 0.1 m, 40 random boxes and discs,
5 moving obstacles within 5 m of the robot), the robot's velocity ``(v, w, vy)`` drawn within
its limits. Robots:

* ``omni``: the paper's robot and window on the ``omni`` model with ``vy_max_mps`` and
  ``a_vy_mps2`` 0.5 (a 5 x 11 x 11 = 605-sample window, disc footprint);
* ``diff-drive``: the paper's robot and window as they are (5 x 11 = 55 samples), for scale;
* ``ridgeback``: the preset (polygon footprint) with its preset window (11 x 11 x 7 = 847).

For each robot and planner (dwa with predicted obstacles, fuzzy-dwa) it times ``plan`` on every
state (the second cycle after a reset, at the command the first chose), fused (the ``"omni"``
fused cycle) and by the named parts (``planner.fuse = False``, the path every omni cycle took
before the fused cycle had an omni motion), checks that both decide the same command on every
state, and prints one JSON object: the median ms per cycle of each (the best of ``--repeats``
passes) and their ratio.

``room``: the setting of docs/performance.md's omni figures (the 8 m x 5 m room with a box of
``tests/planning/mppi/test_mppi_planner.py``, no moving obstacles): ``--room-cycles`` cycles
driven closed loop from (1, 2.5) towards (6.5, 2.5) by the fused planner, every cycle timed
fused and by parts on the same observation (the same command asserted); the diff drive's fused
cycle on its own closed loop beside them (``diff-drive``).
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import time

import numpy as np

from bench_dwa import make_world
from fuzzydwa.config import PRESET_WINDOWS, ROBOT_PRESETS, RobotConfig, WindowConfig
from fuzzydwa.errors import ScenarioError
from fuzzydwa.planning.core.base import Observation, Problem
from fuzzydwa.planning.presets.factory import make_planner
from fuzzydwa.planning.presets.local import SampledLocalPlanner
from fuzzydwa.robot import robot_model
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.world import ObstacleState

ROBOTS = {
    "diff-drive": (RobotConfig(), WindowConfig()),  # the paper's robot, for scale
    "omni": (RobotConfig(model="omni", vy_max_mps=0.5, a_vy_mps2=0.5), WindowConfig()),
    "ridgeback": (ROBOT_PRESETS["ridgeback"],
                  WindowConfig(**dict(PRESET_WINDOWS["ridgeback"]))),
}
PLANNERS = {"dwa": {"predict_obstacles": True}, "fuzzy-dwa": {}}


def make_states(rng: np.random.Generator, grid, robot: RobotConfig, n: int):
    """``n`` random ``(pose, velocity, obstacles, goal)`` clear of the map (``(v, w, vy)``
    for the omni model)."""
    states = []
    while len(states) < n:
        x, y = rng.uniform(1.0, 29.0, 2)
        if float(grid.distance.lookup(np.array([x, y]))) < robot.radius_m + 0.1:
            continue
        th = float(rng.uniform(-math.pi, math.pi))
        vel: tuple[float, ...] = (float(rng.uniform(0.0, robot.v_max_mps)),
                                  float(rng.uniform(-robot.w_max_radps, robot.w_max_radps)))
        if robot.model == "omni":
            vel += (float(rng.uniform(-robot.vy_max_mps, robot.vy_max_mps)),)
        ang = rng.uniform(-math.pi, math.pi, 5)
        dist = rng.uniform(1.0, 5.0, 5)
        obstacles = ObstacleState(
            position=np.column_stack([x + dist * np.cos(ang), y + dist * np.sin(ang)]),
            velocity=rng.uniform(-1.0, 1.0, (5, 2)), size=rng.uniform(0.2, 0.4, 5),
            is_square=np.array([True, False, True, False, False]), index=np.arange(5))
        goal = (float(rng.uniform(1, 29)), float(rng.uniform(1, 29)))
        states.append(((float(x), float(y), th), vel, obstacles, goal))
    return states


def _reachable(state, grid, robot: RobotConfig, window: WindowConfig) -> bool:
    """Whether the global planner finds a route from the state's pose to its goal."""
    pose, _, _, goal = state
    try:
        make_planner("fuzzy-dwa", robot, window).reset(Problem(pose, goal, grid, robot, window))
    except ScenarioError:
        return False
    return True


def time_planner(planner: SampledLocalPlanner, grid, robot: RobotConfig, window: WindowConfig,
                 states, repeats: int) -> tuple[float, list[tuple[float, ...]]]:
    """The median seconds of a second ``plan`` after a reset (best of ``repeats``), the commands
    (each with its cycle's sample count last)."""
    best = math.inf
    commands: list[tuple[float, ...]] = []
    for _ in range(repeats):
        times, commands = [], []
        for pose, vel, obstacles, goal in states:
            planner.reset(Problem(pose, goal, grid, robot, window))
            # the first cycle after a reset (untimed), then one at the command it chose
            d = planner.plan(Observation(0.0, pose, vel, grid, 0, obstacles, goal))
            obs = Observation(0.1, pose, d.command, grid, 1, obstacles, goal)
            t0 = time.perf_counter()
            d = planner.plan(obs)
            times.append(time.perf_counter() - t0)
            commands.append((*d.command, d.n_samples))
        best = min(best, float(np.median(times)))
    return best, commands


def room_grid() -> OccupancyGrid:
    occ = np.zeros((50, 80), dtype=bool)
    occ[[0, -1], :] = True
    occ[:, [0, -1]] = True
    occ[19:31, 35:41] = True
    return OccupancyGrid(occ, 0.1, (0.0, 0.0))


def room_loop(pname: str, robot: RobotConfig, window: WindowConfig, cycles: int,
              parts: bool) -> dict[str, float]:
    """Median ms per cycle on the room's closed loop, fused (and by parts on the same cycles)."""
    grid = room_grid()
    start, goal = (1.0, 2.5, 0.0), (6.5, 2.5)
    model = robot_model(robot)
    planners = []
    for fuse in (True, False) if parts else (True,):
        pl = make_planner(pname, robot, window, {"recovery": {"enabled": False}})
        assert isinstance(pl, SampledLocalPlanner)
        pl.fuse = fuse
        pl.reset(Problem(start, goal, grid, robot, window))
        planners.append(pl)
    pose, vel = start, tuple(0.0 for _ in model.command_axes)
    times: list[list[float]] = [[] for _ in planners]
    samples = []
    for c in range(cycles):
        obs = Observation(0.1 * c, pose, vel, grid, c, ObstacleState.empty(), goal)
        commands = []
        for pl, ts in zip(planners, times, strict=True):
            t0 = time.perf_counter()
            d = pl.plan(obs)
            ts.append(time.perf_counter() - t0)
            commands.append(d.command)
        samples.append(d.n_samples)
        assert all(cmd == commands[0] for cmd in commands), (pname, c)
        vel = model.clamp(commands[0], vel, window.dt_s)
        pose = model.step(pose, vel, window.dt_s)
    out = {"fused_ms": round(1e3 * float(np.median(times[0][2:])), 3),
           "samples_median": float(np.median(samples[2:]))}
    out["fused_us_per_sample"] = round(1e3 * out["fused_ms"] / out["samples_median"], 3)
    if parts:
        out["parts_ms"] = round(1e3 * float(np.median(times[1][2:])), 3)
        out["speedup"] = round(out["parts_ms"] / out["fused_ms"], 2)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--states", type=int, default=40)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--room-cycles", type=int, default=60)
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    grid = make_world(rng)
    result: dict[str, object] = {"machine": platform.processor() or platform.machine(),
                                 "states": args.states}
    for rname, (robot, window) in ROBOTS.items():
        states = [s for s in make_states(rng, grid, robot, 2 * args.states)
                  if _reachable(s, grid, robot, window)][:args.states]
        for pname, params in PLANNERS.items():
            row: dict[str, object] = {}
            picked = {}
            for fuse in (True, False):
                planner = make_planner(pname, robot, window,
                                       dict(params, recovery={"enabled": False}))
                assert isinstance(planner, SampledLocalPlanner)
                planner.fuse = fuse
                time_planner(planner, grid, robot, window, states[:2], 1)  # compile, warm up
                s, picked[fuse] = time_planner(planner, grid, robot, window, states,
                                               args.repeats)
                row["fused_ms" if fuse else "parts_ms"] = round(1e3 * s, 3)
            assert picked[True] == picked[False], (rname, pname)
            row["speedup"] = round(float(row["parts_ms"]) / float(row["fused_ms"]), 2)
            row["samples_max"] = max(int(c[-1]) for c in picked[True])
            result[f"{rname}/{pname}"] = row
    omni_robot, omni_window = ROBOTS["omni"]
    for pname in PLANNERS:
        result[f"room/omni/{pname}"] = room_loop(pname, omni_robot, omni_window,
                                                 args.room_cycles, parts=True)
        result[f"room/diff-drive/{pname}"] = room_loop(pname, RobotConfig(), WindowConfig(),
                                                       args.room_cycles, parts=False)
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
