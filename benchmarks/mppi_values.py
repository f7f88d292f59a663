"""Dump what MPPI cycles produce, to compare two source trees value for value.

Usage::

    PYTHONPATH=../base/src .venv/bin/python benchmarks/mppi_values.py --out base.npz
    PYTHONPATH=src .venv/bin/python benchmarks/mppi_values.py --out new.npz
    .venv/bin/python benchmarks/mppi_values.py --compare base.npz new.npz

For each motion model (``bench_mppi.py``'s robots) and two start headings (0.4 rad, facing
along the route, and 2.6 rad, facing away from it, so PathAngleCritic scores), 80 closed-loop
cycles of :meth:`Optimizer.eval_control` at Nav2's settings (seed 3) on ``bench_mppi.py``'s
world with one more box beside a 2.6 m route (so CostCritic scores), the robot moved by each
command for one period, until it nears the route's end (GoalCritic, GoalAngleCritic score):
every critic scores in some cycles. GoalAngleCritic is symmetric for ``omni``,
PathAlignCritic uses the path's orientations for ``omni`` and ``ackermann``, PathAngleCritic
runs mode 0, 1 and 2 on the three models. Saved per cycle: the command, the sequence, the
softmax weights, each critic's costs, the samples' velocities, controls and trajectories.

``--compare`` prints, as one JSON object, how many arrays differ in a byte and the largest
absolute difference by name.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from bench_mppi import ROBOTS, world
from fuzzydwa.config import WindowConfig
from fuzzydwa.planning.core.parts import CRITICS
from fuzzydwa.planning.mppi.critics import motion_model_for, robot_constraints
from fuzzydwa.planning.mppi.optimizer import MppiSettings, Optimizer
from fuzzydwa.planning.mppi.planner import NAV2_CRITICS, local_costmap, resample_path
from fuzzydwa.planning.mppi.utils import path_yaws
from fuzzydwa.planning.presets.local import build_part
from fuzzydwa.world.grid import OccupancyGrid

CYCLES = 80


def run(kind: str, yaw0: float, grid: OccupancyGrid, out: dict[str, np.ndarray]) -> None:
    robot = ROBOTS[kind]
    settings = MppiSettings(seed=3)
    constraints = robot_constraints(robot)
    model = motion_model_for(robot, constraints, settings.model_dt)
    specs = [dict(c) for c in NAV2_CRITICS]
    specs[3]["symmetric_yaw_tolerance"] = kind == "omni"
    specs[4]["use_path_orientations"] = kind != "diff_drive"
    specs[6]["mode"] = {"diff_drive": 0, "omni": 1, "ackermann": 2}[kind]
    critics = [build_part(CRITICS, c, "critics", robot=robot, window=WindowConfig())
               for c in specs]
    opt = Optimizer(settings, constraints, model, critics, 0.1)
    path = resample_path(np.array([[2.0, 10.0], [3.6, 10.0], [4.2, 10.8]]), 0.05)
    yaws = path_yaws(path)
    pose = np.array([2.0, 10.3, yaw0])
    speed = np.zeros(3)
    key = f"{kind}/{yaw0}"
    for k in range(CYCLES):
        i0 = int(np.hypot(path[:, 0] - pose[0], path[:, 1] - pose[1]).argmin())
        local, local_yaws = path[i0:i0 + 60], yaws[i0:i0 + 60]
        length = float(np.hypot(*np.diff(local, axis=0).T).sum()) if len(local) > 1 else 0.0
        costmap = local_costmap(grid, (float(pose[0]), float(pose[1])), 3.0, None, robot,
                                0.7, 3.0)
        cmd = opt.eval_control((float(pose[0]), float(pose[1]), float(pose[2])),
                               (float(speed[0]), float(speed[1]), float(speed[2])), local,
                               local_yaws, length, costmap)
        command = np.zeros(3) if cmd is None else np.array(cmd)
        out[f"{key}/{k}/command"] = command
        out[f"{key}/{k}/sequence"] = opt.sequence.copy()
        out[f"{key}/{k}/weights"] = opt.softmax_weights.copy()
        for j, costs in enumerate(opt.critic_costs):
            out[f"{key}/{k}/critic{j}"] = costs.copy()
        data = opt.last_data
        assert data is not None
        for name in ("x", "y", "yaws", "vx", "wz", "costs"):
            out[f"{key}/{k}/{name}"] = np.array(getattr(data, name))
        out[f"{key}/{k}/cvx"] = opt.cvx.copy()
        speed = command
        c, s = np.cos(pose[2]), np.sin(pose[2])
        pose = pose + 0.1 * np.array([command[0] * c - command[1] * s,
                                      command[0] * s + command[1] * c, command[2]])
    out[f"{key}/final_pose"] = pose


def compare(a_file: str, b_file: str) -> dict[str, object]:
    a, b = np.load(a_file), np.load(b_file)
    if set(a.files) != set(b.files):
        raise SystemExit(f"{a_file} and {b_file} hold different arrays")
    worst: dict[str, float] = {}
    differ = 0
    for k in sorted(a.files):
        x, y = a[k], b[k]
        if x.shape != y.shape or x.tobytes() != y.tobytes():
            differ += 1
            name = k.rsplit("/", 1)[-1]
            gap = float(np.max(np.abs(x - y))) if x.size else 0.0
            worst[name] = max(worst.get(name, 0.0), gap)
    return {"arrays": len(a.files), "differ": differ,
            "max_abs_difference": dict(sorted(worst.items()))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="write the cycles' arrays to this .npz")
    ap.add_argument("--compare", nargs=2, metavar=("A", "B"), help="compare two dumps")
    args = ap.parse_args()
    if args.compare:
        print(json.dumps(compare(*args.compare), indent=1))
        return
    if not args.out:
        ap.error("give --out FILE or --compare A B")
    occ = np.array(world(0).occupied, dtype=bool)
    occ[206:212, 56:64] = True  # a box beside the route (x 2.8-3.2 m, y 10.3-10.6 m)
    grid = OccupancyGrid(occ, 0.05, (0.0, 0.0))
    out: dict[str, np.ndarray] = {}
    for kind in ("diff_drive", "omni", "ackermann"):
        for yaw0 in (0.4, 2.6):
            run(kind, yaw0, grid, out)
    np.savez(args.out, **out)
    print(json.dumps({"arrays": len(out), "out": args.out}))


if __name__ == "__main__":
    main()
