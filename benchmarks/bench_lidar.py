"""Lidar scan time: one 720-beam scan (``jackal-270``) of a BARN world with 4 moving obstacles.

Usage::

    .venv/bin/python benchmarks/bench_lidar.py [--data DIR] [--worlds 0,50,100,150,200,250]
                                               [--repeats 2000]

``--data`` defaults to ``$FUZZYDWA_BARN_DATA`` when set, else ``../shared/data/barn`` beside the
checkout. For each world, the robot stands on its reference path (the cell a third of the way
along, heading for the next cells) with four moving obstacles on the path ahead of and behind
it (two discs of radius 0.2 m, two squares of half side 0.2 m; moved off the path's centre
line by 0.15 m so that beams meet them off-centre too). The kernel is compiled (or loaded
from numba's cache) and run before timing. Printed (one JSON object):

* ``scan_us``: median microseconds of one :meth:`Lidar.scan` call, the whole public call
  (mount offset, noise-free ranges, the :class:`Scan` record); ``scan_noisy_us`` the same with
  the preset's Gaussian noise drawn from a generator;
* ``kernel_us``: median of :meth:`Lidar.exact_ranges` into a preallocated array (the ray casting
  and the call into it);
* ``many_us_per_scan``: :meth:`Lidar.scan_many` of 1000 poses along the path, per pose;
* per world the median of each, and the returns (beams with a finite range) of one scan.

Each median is over ``--repeats`` timed calls, the calls of the two single-scan forms
interleaved. The target is 20 us per scan.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from fuzzydwa.scenario.barn import BARN_CELL_M, BARN_FIELD_ORIGIN_XY, barn_numbers, load_barn_world
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.lidar import Lidar, lidar_preset
from fuzzydwa.world.world import ObstacleState

REPO = Path(__file__).resolve().parents[1]
DATA_ENV = "FUZZYDWA_BARN_DATA"
DEFAULT_DATA = Path(os.environ[DATA_ENV]) if os.environ.get(DATA_ENV) else (
    REPO.parent / "shared" / "data" / "barn")
TARGET_US = 20.0


def path_xy(cells: np.ndarray) -> np.ndarray:
    """World centres ``(n, 2)`` of BARN ``(row, col)`` path cells."""
    ox, oy = BARN_FIELD_ORIGIN_XY
    c = np.asarray(cells, dtype=float)
    return np.stack([ox + (c[:, 0] + 0.5) * BARN_CELL_M, oy + (c[:, 1] + 0.5) * BARN_CELL_M],
                    axis=1)


def setup(data: Path, number: int) -> tuple[OccupancyGrid, np.ndarray, ObstacleState,
                                            np.ndarray]:
    """Grid, robot pose, 4 moving obstacles and 1000 poses along the path of one world."""
    world = load_barn_world(data, number)
    grid = world.grid()
    xy = path_xy(world.path_cells)
    k = len(xy) // 3
    ahead = xy[min(k + 3, len(xy) - 1)]
    yaw = float(np.arctan2(ahead[1] - xy[k, 1], ahead[0] - xy[k, 0]))
    pose = np.array([xy[k, 0], xy[k, 1], yaw])
    picks = [min(k + 8, len(xy) - 1), min(k + 14, len(xy) - 1), max(k - 6, 0),
             min(k + 20, len(xy) - 1)]
    centres = xy[picks] + np.array([[0.15, 0.0], [-0.15, 0.0], [0.0, 0.15], [0.0, -0.15]])
    obstacles = ObstacleState(np.ascontiguousarray(centres), np.zeros((4, 2)),
                              np.full(4, 0.2), np.array([False, True, False, True]),
                              np.arange(4, dtype=np.int64))
    t = np.linspace(0, len(xy) - 1, 1000)
    along = np.stack([np.interp(t, np.arange(len(xy)), xy[:, 0]),
                      np.interp(t, np.arange(len(xy)), xy[:, 1])], axis=1)
    heading = np.gradient(along, axis=0)
    poses = np.column_stack([along, np.arctan2(heading[:, 1], heading[:, 0])])
    return grid, pose, obstacles, poses


def bench_world(lidar: Lidar, data: Path, number: int, repeats: int) -> dict[str, float]:
    grid, pose, obstacles, poses = setup(data, number)
    sensor = lidar.sensor_pose(pose)
    out = np.empty(lidar.n_beams)
    rng = np.random.default_rng(0)
    scan = lidar.scan(grid, pose, obstacles)  # warm-up (compiled or loaded from the cache)
    lidar.scan(grid, pose, obstacles, rng)
    lidar.exact_ranges(grid, sensor, obstacles, out)
    lidar.scan_many(grid, poses[:4], obstacles)
    t_scan = np.empty(repeats)
    t_noisy = np.empty(repeats)
    t_kernel = np.empty(repeats)
    clock = time.perf_counter_ns
    for r in range(repeats):
        a = clock()
        lidar.scan(grid, pose, obstacles)
        b = clock()
        lidar.exact_ranges(grid, sensor, obstacles, out)
        c = clock()
        lidar.scan(grid, pose, obstacles, rng)
        d = clock()
        t_scan[r] = b - a
        t_kernel[r] = c - b
        t_noisy[r] = d - c
    many = []
    buf = np.empty((len(poses), lidar.n_beams))
    for _ in range(max(3, repeats // 200)):
        a = clock()
        lidar.scan_many(grid, poses, obstacles, out=buf)
        many.append((clock() - a) / len(poses))
    return {
        "returns": int(scan.points_mask.sum()),
        "scan_us": round(float(np.median(t_scan)) / 1e3, 2),
        "scan_noisy_us": round(float(np.median(t_noisy)) / 1e3, 2),
        "kernel_us": round(float(np.median(t_kernel)) / 1e3, 2),
        "many_us_per_scan": round(statistics.median(many) / 1e3, 2),
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA,
                    help=f"BARN folder (default: ${DATA_ENV} or ../shared/data/barn)")
    ap.add_argument("--worlds", default="0,50,100,150,200,250",
                    help="comma-separated world numbers (those present are used)")
    ap.add_argument("--repeats", type=int, default=2000, help="timed calls per world")
    args = ap.parse_args()
    if not args.data.is_dir():
        print(f"BARN data not found at {args.data}", file=sys.stderr)
        return 2
    present = set(barn_numbers(args.data))
    numbers = [int(w) for w in args.worlds.split(",") if w and int(w) in present]
    if not numbers:
        print(f"none of the worlds {args.worlds} is in {args.data}", file=sys.stderr)
        return 2
    lidar = Lidar(lidar_preset("jackal-270"))
    worlds = {str(n): bench_world(lidar, args.data, n, args.repeats) for n in numbers}
    med = {key: round(statistics.median(float(w[key]) for w in worlds.values()), 2)
           for key in ("scan_us", "scan_noisy_us", "kernel_us", "many_us_per_scan")}
    result: dict[str, object] = {
        "benchmark": "lidar_scan",
        "python": platform.python_version(),
        "machine": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "preset": "jackal-270",
        "beams": lidar.n_beams,
        "moving_obstacles": 4,
        "repeats": args.repeats,
        **med,
        "target_us": TARGET_US,
        "meets_target": med["scan_us"] <= TARGET_US,
        "worlds": worlds,
    }
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
