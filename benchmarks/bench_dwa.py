"""Benchmark one classic-DWA control cycle (``dwa_planner(...).plan``) on a realistic world.

Usage::

    .venv/bin/python benchmarks/bench_dwa.py [--seed 0] [--cycles 300] [--ref-cycles 5]
    .venv/bin/python benchmarks/bench_dwa.py --pythonrobotics-config [--repeats 5]

World: a 30 m x 30 m map at 0.1 m (300 x 300 cells) with a wall border, 40 random boxes and
discs, and 5 moving obstacles within sensing range of the robot. Two windows:

* ``default``: the paper's robot and window (about 5 x 11 samples x 30 steps);
* ``wide``: a robot with large accelerations (2 m/s^2, 150 deg/s^2), so the window holds
  41 x 31 = 1,271 samples x 30 steps.

For each window it prints, as one JSON object: the median time per control cycle of
``dwa_planner(...).plan`` over ``--cycles`` random states (after a warm-up that compiles the numba
kernels), nanoseconds per sample-step, the same for a plain per-sample Python reference of the same
algorithm (the oracle of tests/planning/presets/test_dwa.py, run on ``--ref-cycles`` states) and the
ratio; and a plain-numpy clearance that broadcasts ``(B, T, K)`` against the numba kernel
(``clearance_along``), in nanoseconds per sample-step. The planner and the reference are checked to
choose the same command, and the two clearances to agree, on every state measured.
``--pythonrobotics-config`` instead times our classic DWA (``make_planner("dwa", ...)``) in the
setting of PythonRobotics' ``PathPlanning/DynamicWindowApproach/dynamic_window_approach.py``:
its ``Config`` (speeds -0.5 to 1.0 m/s, 40 deg/s, 0.2 m/s^2, 40 deg/s^2, resolutions 0.01 m/s
and 0.1 deg/s, dt 0.1 s, 3.0 s prediction, robot radius 1.0 m), its 15 point obstacles, start
(0, 0, pi/8, 0, 0) and goal (10, 10). Our window has both edges of each axis, so it samples
5 x 81 = 405 trajectories where PythonRobotics samples 4 x 80 to 5 x 81 (324 to 405). The robot
is driven closed loop with our own commands (unicycle, explicit Euler) until it is within the
robot radius of the goal (weights: its cost gains, see ``PR_WEIGHTS``), and every cycle's
``plan`` call is timed, ``--repeats`` runs; it prints the median ms per cycle and the trajectory
counts, for the obstacles rasterised on a 0.05 m grid and for the obstacles as discs of radius 0
(point obstacles, held still, over an empty grid). PythonRobotics is no package: its time must
be measured with its own script on the same machine; the ratio printed is against the figure of
issue 10 (22.9 ms per cycle here).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import platform
import time

import numba
import numpy as np

from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.planning.core.base import Observation, Problem
from fuzzydwa.planning.core.window import clearance_along, rollout, sample_window
from fuzzydwa.planning.presets.dwa import dwa_planner
from fuzzydwa.planning.presets.factory import make_planner
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.obstacles import Disc, Rect, rasterise, shape_distance
from fuzzydwa.world.world import ObstacleState

WEIGHTS = (0.8, 0.1, 0.1)


# ---------------------------------------------------------------------------------------------
# World and states
# ---------------------------------------------------------------------------------------------

def make_world(rng: np.random.Generator) -> OccupancyGrid:
    res, n = 0.1, 300
    occ = np.zeros((n, n), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    base = OccupancyGrid(occ, res)
    shapes: list[Rect | Disc] = []
    for _ in range(20):
        x, y = rng.uniform(2, 28, 2)
        w, h = rng.uniform(0.3, 2.5, 2)
        shapes.append(Rect(x, y, x + w, y + h))
    for _ in range(20):
        x, y = rng.uniform(2, 28, 2)
        shapes.append(Disc(x, y, rng.uniform(0.2, 0.8)))
    return base.with_occupied(occ | rasterise(base, shapes), source="bench-30m")


def make_states(rng: np.random.Generator, grid: OccupancyGrid, robot: RobotConfig, n: int):
    states = []
    while len(states) < n:
        x, y = rng.uniform(1.0, 29.0, 2)
        if float(grid.distance.lookup(np.array([x, y]))) < robot.radius_m + 0.1:
            continue
        th = float(rng.uniform(-math.pi, math.pi))
        vel = (float(rng.uniform(0.0, robot.v_max_mps)),
               float(rng.uniform(-robot.w_max_radps, robot.w_max_radps)))
        ang = rng.uniform(-math.pi, math.pi, 5)
        dist = rng.uniform(1.0, 5.0, 5)
        obstacles = ObstacleState(
            position=np.column_stack([x + dist * np.cos(ang), y + dist * np.sin(ang)]),
            velocity=rng.uniform(-1.0, 1.0, (5, 2)),
            size=rng.uniform(0.2, 0.4, 5),
            is_square=np.array([True, False, True, False, False]),
            index=np.arange(5),
        )
        goal = (float(rng.uniform(1, 29)), float(rng.uniform(1, 29)))
        states.append(((float(x), float(y), th), vel, obstacles, goal))
    return states


# ---------------------------------------------------------------------------------------------
# Plain per-sample reference (the same algorithm as the tests' oracle)
# ---------------------------------------------------------------------------------------------

def _static_clearance(values, grid: OccupancyGrid, x: float, y: float) -> float:
    h, w = grid.shape
    res = grid.resolution_m
    gx = (x - grid.origin_xy_m[0]) / res - 0.5
    gy = (y - grid.origin_xy_m[1]) / res - 0.5
    if gx < -0.5 or gy < -0.5 or gx > w - 0.5 or gy > h - 0.5:
        return -res
    gx = min(max(gx, 0.0), w - 1.0)
    gy = min(max(gy, 0.0), h - 1.0)
    i0 = min(int(math.floor(gx)), w - 2)
    j0 = min(int(math.floor(gy)), h - 2)
    fx = gx - i0
    fy = gy - j0
    bottom = values[j0][i0] * (1 - fx) + values[j0][i0 + 1] * fx
    top = values[j0 + 1][i0] * (1 - fx) + values[j0 + 1][i0 + 1] * fx
    return bottom * (1 - fy) + top * fy


def _obstacle_distance(x, y, cx, cy, size, square):
    if not square:
        return math.hypot(x - cx, y - cy) - size
    qx = abs(x - cx) - size
    qy = abs(y - cy) - size
    if qx <= 0 and qy <= 0:
        return max(qx, qy)
    return math.hypot(max(qx, 0.0), max(qy, 0.0))


def reference_plan(pose, velocity, grid, values, obstacles, robot, window, weights, goal,
                   commands):
    """Classic DWA, one sample and one step at a time; returns (best_index, n_admissible)."""
    dt = window.dt_s
    steps = window.steps
    r = robot.radius_m
    pos = obstacles.position.tolist()
    sizes = obstacles.size.tolist()
    squares = obstacles.is_square.tolist()
    raw, admissible = [], []
    for v, w in commands.tolist():
        x, y, th = pose
        min_clear = math.inf
        for _k in range(steps):
            x += v * math.cos(th) * dt
            y += v * math.sin(th) * dt
            th += w * dt
            c = _static_clearance(values, grid, x, y) - r
            for q in range(len(pos)):
                c = min(c, _obstacle_distance(x, y, pos[q][0], pos[q][1], sizes[q],
                                              squares[q]) - r)
            min_clear = min(min_clear, c)
        bearing = math.atan2(goal[1] - y, goal[0] - x)
        diff = math.atan2(math.sin(bearing - th), math.cos(bearing - th))
        raw.append((180.0 - math.degrees(abs(diff)),
                    min(max(min_clear, 0.0), window.clearance_cap_m), v))
    # Braking admissibility along the continuation (one step, then both speeds scaled down
    # together, then standing), obstacles held (classic DWA), as in fuzzydwa.planning.core.window.
    cmds = commands.tolist()
    v_c, w_c = velocity
    t_b = max(abs(v_c) / robot.a_v_mps2, abs(w_c) / robot.a_w_radps2)
    t_max = max([t_b] + [max(abs(v) / robot.a_v_mps2, abs(w) / robot.a_w_radps2)
                         for v, w in cmds])
    n = max(steps, int(math.ceil(t_max / dt - 1e-9)) + 1)

    def clear_at(x, y):
        c = _static_clearance(values, grid, x, y) - r
        d = math.inf
        for q in range(len(pos)):
            d = min(d, _obstacle_distance(x, y, pos[q][0], pos[q][1], sizes[q], squares[q]) - r)
        return c, d

    now = clear_at(pose[0], pose[1])
    conts = []
    for v0, w0 in cmds:
        t_stop = max(abs(v0) / robot.a_v_mps2, abs(w0) / robot.a_w_radps2)
        x, y, th = pose
        ms = md = math.inf
        for j in range(n):
            s = 1.0 if j == 0 else (max(0.0, 1.0 - j * dt / t_stop) if t_stop > 0 else 0.0)
            x += v0 * s * math.cos(th) * dt
            y += v0 * s * math.sin(th) * dt
            th += w0 * s * dt
            c, d = clear_at(x, y)
            ms, md = min(ms, c), min(md, d)
        conts.append((ms, md))

    def keeps(c, m):
        return c[0] >= min(m, now[0] - 1e-6) and c[1] >= min(m, now[1] - 1e-6)

    margin, cap = robot.safety_margin_m, robot.margin_speed_mps
    contact = [keeps(c, 0.0) for c in conts]
    admissible = [ok and ((c[0] >= margin and c[1] >= margin) or abs(v) <= cap + 1e-12)
                  for ok, c, (v, _) in zip(contact, conts, cmds, strict=True)]
    if not any(admissible) and any(contact):
        slowest = min(abs(v) for ok, (v, _) in zip(contact, cmds, strict=True) if ok)
        admissible = [ok and abs(v) <= slowest + 1e-12
                      for ok, (v, _) in zip(contact, cmds, strict=True)]
    factor = [min(max(min(c) / margin, 0.05), 1.0) if margin > 0 else 1.0 for c in conts]
    sums = [sum(raw[i][j] for i in range(len(raw)) if admissible[i]) for j in range(3)]
    best, best_g = -1, -math.inf
    for i in range(len(raw)):
        if admissible[i]:
            g = factor[i] * sum(weights[j] * (raw[i][j] / sums[j] if sums[j] > 0 else 0.0)
                                 for j in range(3))
            if g > best_g:
                best, best_g = i, g
    return best, sum(admissible)


# ---------------------------------------------------------------------------------------------
# Plain-numpy clearance: broadcast (B, T, K), no numba
# ---------------------------------------------------------------------------------------------

def numpy_bilinear(field, x, y):
    """Bilinear lookup of the distance field in plain numpy; outside the grid is -res."""
    values, res = field.values, field.resolution_m
    h, w = values.shape
    gx = (x - field.origin_xy_m[0]) / res - 0.5
    gy = (y - field.origin_xy_m[1]) / res - 0.5
    outside = (gx < -0.5) | (gy < -0.5) | (gx > w - 0.5) | (gy > h - 0.5)
    gx = np.clip(gx, 0.0, w - 1.0)
    gy = np.clip(gy, 0.0, h - 1.0)
    x0 = np.minimum(gx.astype(np.int64), w - 2)
    y0 = np.minimum(gy.astype(np.int64), h - 2)
    fx = gx - x0
    fy = gy - y0
    v = ((values[y0, x0] * (1 - fx) + values[y0, x0 + 1] * fx) * (1 - fy)
         + (values[y0 + 1, x0] * (1 - fx) + values[y0 + 1, x0 + 1] * fx) * fy)
    return np.where(outside, -res, v)


def numpy_clearance(rolls, field, obstacles, radius):
    xy = rolls[..., :2]
    static = numpy_bilinear(field, xy[..., 0], xy[..., 1]) - radius      # (B, T)
    p = obstacles.position                                               # (K, 2), held still
    d = shape_distance(xy[..., 0, None], xy[..., 1, None], p[:, 0], p[:, 1], obstacles.size,
                       obstacles.is_square) - radius                     # (B, T, K)
    dyn = d.min(axis=2)
    both = np.minimum(static, dyn)
    hit = both < 0
    first = np.where(hit.any(axis=1), hit.argmax(axis=1), rolls.shape[1])
    return static.min(axis=1), dyn.min(axis=1), first


# ---------------------------------------------------------------------------------------------

def _median_s(fn, items) -> float:
    times = np.empty(len(items))
    for i, item in enumerate(items):
        t0 = time.perf_counter()
        fn(item)
        times[i] = time.perf_counter() - t0
    return float(np.median(times))


def bench_window(label, grid, robot, window, states, ref_cycles):
    planner = dwa_planner(robot=robot, window=window, weights=WEIGHTS)
    field = grid.distance
    values = field.values.tolist()
    pose0 = states[0][0]
    planner.reset(Problem(pose0, states[0][3], grid, robot, window))
    obs = [Observation(0.0, p, v, grid, 0, o, g) for p, v, o, g in states]
    for o in obs[:3]:  # warm-up: numba kernels compile or load from cache
        planner.plan(o)
    sizes = [len(sample_window(o.velocity, robot, window)) for o in obs]
    b = int(np.median(sizes))
    t_steps = window.steps
    plan_s = _median_s(planner.plan, obs)

    # Reference on the first ref_cycles states, checked against the planner.
    ref_times = []
    for o in obs[:ref_cycles]:
        cmds = sample_window(o.velocity, robot, window)
        t0 = time.perf_counter()
        best, n_adm = reference_plan(o.pose, o.velocity, grid, values, o.obstacles, robot,
                                     window, WEIGHTS, o.goal_xy, cmds)
        ref_times.append((time.perf_counter() - t0) / (len(cmds) * t_steps))
        d = planner.plan(o)
        if d.n_admissible != n_adm or (n_adm and d.best_index != best):
            raise SystemExit(f"{label}: planner and reference disagree on {o.pose}")
    ref_ns = float(np.median(ref_times)) * 1e9

    # Clearance only: numba kernel vs plain numpy broadcast.
    batches = []
    for o in obs[:50]:
        cmds = sample_window(o.velocity, robot, window)
        batches.append((rollout(o.pose, cmds, window.dt_s, t_steps), o.obstacles))
    times = window.dt_s * np.arange(1, t_steps + 1)
    for rolls, ob in batches[:5]:
        a = clearance_along(rolls, field, ob, times, robot.radius_m, predict=False)
        n = numpy_clearance(rolls, field, ob, robot.radius_m)
        for x, y in zip(a, n, strict=True):
            if not np.allclose(x, y, atol=1e-9):
                raise SystemExit(f"{label}: numpy and numba clearances disagree")
    numba_s = _median_s(lambda it: clearance_along(it[0], field, it[1], times, robot.radius_m,
                                                   predict=False), batches)
    numpy_s = _median_s(lambda it: numpy_clearance(it[0], field, it[1], robot.radius_m),
                        batches)
    per = b * t_steps
    plan_ns = plan_s / per * 1e9
    return {
        "samples": b,
        "steps": t_steps,
        "moving_obstacles": 5,
        "plan_ms_per_cycle_median": round(plan_s * 1e3, 4),
        "plan_ns_per_sample_step": round(plan_ns, 2),
        "reference_ns_per_sample_step": round(ref_ns, 1),
        "reference_ms_per_cycle_est": round(ref_ns * per * 1e-6, 2),
        "reference_over_plan": round(ref_ns / plan_ns, 1),
        "clearance_numba_ns_per_sample_step": round(numba_s / per * 1e9, 2),
        "clearance_numpy_ns_per_sample_step": round(numpy_s / per * 1e9, 2),
        "numpy_over_numba": round(numpy_s / numba_s, 2),
        "cycles_timed": len(obs),
        "reference_cycles": ref_cycles,
    }


# ---------------------------------------------------------------------------------------------
# PythonRobotics' dynamic_window_approach.py setting
# ---------------------------------------------------------------------------------------------

# The numbers of its Config and main(), written out (no code of it is used).
PR_OBSTACLES = ((-1, -1), (0, 2), (4, 2), (5, 4), (5, 5), (5, 6), (5, 9), (8, 9), (7, 9), (8, 10),
                (9, 11), (12, 13), (12, 12), (15, 15), (13, 13))
PR_START = (0.0, 0.0, math.pi / 8.0)   # x, y, yaw; v = w = 0
PR_GOAL = (10.0, 10.0)
PR_REFERENCE_MS = 22.9  # its dwa_control per cycle on this machine, issue 10
# Its cost gains (to_goal 0.15, obstacle 1.0, speed 1.0) as our (heading, clearance, velocity)
# weights; with the default (0.8, 0.1, 0.1) the robot stops in front of (4, 2) and (5, 4).
PR_WEIGHTS = (0.15, 1.0, 1.0)
PR_GRID_RES_M = 0.05


def _threaded(window: WindowConfig, threads: int) -> WindowConfig:
    """``window`` with ``threads``; unchanged at 1, so that benchmarks/interleave.py can run
    this script against trees from before ``WindowConfig.threads`` existed."""
    return window if threads == 1 else dataclasses.replace(window, threads=threads)


def pythonrobotics_setting() -> tuple[RobotConfig, WindowConfig]:
    robot = RobotConfig(v_min_mps=-0.5, v_max_mps=1.0, w_max_radps=math.radians(40.0),
                        a_v_mps2=0.2, a_w_radps2=math.radians(40.0), radius_m=1.0,
                        safety_margin_m=0.0)
    window = WindowConfig(dt_s=0.1, horizon_s=3.0, v_resolution_mps=0.01,
                          w_resolution_radps=math.radians(0.1))
    return robot, window


def pythonrobotics_worlds() -> dict[str, tuple[OccupancyGrid, ObstacleState]]:
    """The obstacles on a 0.05 m grid, and as point discs over an empty grid (same extent)."""
    lo, hi = -5.0, 20.0  # every rollout of the run stays inside; outside the grid is blocked
    n = int(round((hi - lo) / PR_GRID_RES_M))
    empty = OccupancyGrid(np.zeros((n, n), dtype=bool), PR_GRID_RES_M, (lo, lo))
    shapes = [Disc(float(x), float(y), 1e-3) for x, y in PR_OBSTACLES]  # marks the cell it is in
    grid = empty.with_occupied(rasterise(empty, shapes), source="pythonrobotics-grid")
    k = len(PR_OBSTACLES)
    discs = ObstacleState(position=np.array(PR_OBSTACLES, dtype=np.float64),
                          velocity=np.zeros((k, 2)), size=np.zeros(k),
                          is_square=np.zeros(k, dtype=bool), index=np.arange(k))
    return {"grid_0.05m": (grid, ObstacleState.empty()), "discs": (empty, discs)}


def pythonrobotics_count(v: float, w: float, robot: RobotConfig, window: WindowConfig) -> int:
    """Trajectories PythonRobotics samples at ``(v, w)``: its window, both axes half-open."""
    dt = window.dt_s
    v_lo, v_hi = max(robot.v_min_mps, v - robot.a_v_mps2 * dt), min(robot.v_max_mps,
                                                                      v + robot.a_v_mps2 * dt)
    w_lo = max(-robot.w_max_radps, w - robot.a_w_radps2 * dt)
    w_hi = min(robot.w_max_radps, w + robot.a_w_radps2 * dt)
    return (len(np.arange(v_lo, v_hi, window.v_resolution_mps))
            * len(np.arange(w_lo, w_hi, window.w_resolution_radps)))


def run_pythonrobotics(grid: OccupancyGrid, obstacles: ObstacleState, robot: RobotConfig,
                       window: WindowConfig, max_cycles: int = 2000):
    """One closed-loop run to the goal: per-cycle plan() seconds, our trajectory counts and
    PythonRobotics' count for the same state."""
    planner = make_planner("dwa", robot, window, {"weights": PR_WEIGHTS})
    planner.reset(Problem(PR_START, PR_GOAL, grid, robot, window))
    x, y, th = PR_START
    v, w = 0.0, 0.0
    dt = window.dt_s
    times, counts, theirs = [], [], []
    reached = False
    for cycle in range(max_cycles):
        obs = Observation(cycle * dt, (x, y, th), (v, w), grid, 0, obstacles, PR_GOAL)
        theirs.append(pythonrobotics_count(v, w, robot, window))
        t0 = time.perf_counter()
        d = planner.plan(obs)
        times.append(time.perf_counter() - t0)
        counts.append(d.n_samples)
        v, w = d.command
        x += v * math.cos(th) * dt
        y += v * math.sin(th) * dt
        th += w * dt
        if math.hypot(x - PR_GOAL[0], y - PR_GOAL[1]) <= robot.radius_m:
            reached = True
            break
    return np.array(times), np.array(counts), np.array(theirs), reached, (x, y)


def bench_pythonrobotics(repeats: int, threads: int = 1) -> dict[str, object]:
    robot, window = pythonrobotics_setting()
    window = _threaded(window, threads)
    out: dict[str, object] = {
        "setting": "PythonRobotics dynamic_window_approach.py Config, 15 point obstacles, "
                   "start (0, 0, pi/8, 0, 0), goal (10, 10)",
        "window": {"v_resolution_mps": window.v_resolution_mps,
                   "w_resolution_deg_s": round(math.degrees(window.w_resolution_radps), 6),
                   "dt_s": window.dt_s, "steps": window.steps, "threads": threads},
        "planner": "dwa",
        "weights_heading_clearance_velocity": list(PR_WEIGHTS),
        "pythonrobotics_trajectories_per_cycle": "324 to 405 (4-5 v x 80-81 w samples)",
    }
    for label, (grid, obstacles) in pythonrobotics_worlds().items():
        run_pythonrobotics(grid, obstacles, robot, window, max_cycles=5)  # warm-up: numba kernels
        per_cycle, full = [], []
        for _ in range(repeats):
            times, counts, theirs, reached, end = run_pythonrobotics(grid, obstacles, robot,
                                                                     window)
            per_cycle.append(times)
            full.append(times[theirs >= 324])  # cycles where PythonRobotics has 324 to 405
        med = float(np.median(np.concatenate(per_cycle))) * 1e3
        med_full = float(np.median(np.concatenate(full))) * 1e3
        out[label] = {
            "cycles_per_run": len(counts),
            "runs": repeats,
            "reached_goal": reached,
            "final_xy": [round(end[0], 3), round(end[1], 3)],
            "trajectories_per_cycle": {"min": int(counts.min()),
                                       "median": int(np.median(counts)),
                                       "max": int(counts.max())},
            "pythonrobotics_trajectories_same_states": {"min": int(theirs.min()),
                                                        "median": int(np.median(theirs)),
                                                        "max": int(theirs.max())},
            "cycles_ours_at_least_theirs": f"{int(np.sum(counts >= theirs))}/{len(counts)}",
            "steps_per_trajectory": window.steps,
            "ms_per_cycle_median": round(med, 4),
            "ms_per_cycle_median_where_pythonrobotics_has_324_to_405": round(med_full, 4),
            "pythonrobotics_reference_ms_per_cycle": PR_REFERENCE_MS,
            "reference_over_ours": round(PR_REFERENCE_MS / med, 1),
            "reference_over_ours_where_324_to_405": round(PR_REFERENCE_MS / med_full, 1),
        }
    out["reference_note"] = (
        "PythonRobotics is not a package: measure its dwa_control time per cycle with its own "
        "dynamic_window_approach.py (show_animation = False) on the same machine; the ratio here "
        f"uses issue 10's figure, {PR_REFERENCE_MS} ms per cycle on this machine.")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--cycles", type=int, default=300)
    ap.add_argument("--ref-cycles", type=int, default=5)
    ap.add_argument("--pythonrobotics-config", action="store_true",
                    help="time our DWA in PythonRobotics' dynamic_window_approach.py setting")
    ap.add_argument("--repeats", type=int, default=5,
                    help="with --pythonrobotics-config: closed-loop runs timed")
    ap.add_argument("--threads", type=int, default=1,
                    help="window.threads: CPU threads of the fused cycle (default 1, serial)")
    args = ap.parse_args()
    if args.pythonrobotics_config:
        machine = {"cpus": os.cpu_count(), "python": platform.python_version(),
                   "numpy": np.__version__, "numba": numba.__version__,
                   "processor": platform.processor() or platform.machine()}
        print(json.dumps({"machine": machine, "pythonrobotics_config":
                          bench_pythonrobotics(args.repeats, args.threads)}, indent=2))
        return
    rng = np.random.default_rng(args.seed)
    grid = make_world(rng)
    default_robot = RobotConfig()
    wide_robot = RobotConfig(w_max_radps=math.radians(60.0), a_v_mps2=2.0,
                             a_w_radps2=math.radians(150.0))
    window = _threaded(WindowConfig(), args.threads)
    # Wide-window states keep v and w inside the limits so the window is not cut by them.
    wide_states = make_states(rng, grid, wide_robot, args.cycles)
    wide_states = [(p, (min(max(v, 0.2), 0.8), max(min(w, 0.7), -0.7)), o, g)
                   for p, (v, w), o, g in wide_states]
    out = {
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                    "numpy": np.__version__, "numba": numba.__version__,
                    "processor": platform.processor() or platform.machine()},
        "world": {"size_m": [30, 30], "resolution_m": 0.1, "cells": list(grid.shape),
                  "occupied_fraction": round(float(grid.occupied.mean()), 3)},
        "default": bench_window("default", grid, default_robot, window,
                                make_states(rng, grid, default_robot, args.cycles),
                                args.ref_cycles),
        "wide": bench_window("wide", grid, wide_robot, window, wide_states,
                             max(2, args.ref_cycles // 2)),
    }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
