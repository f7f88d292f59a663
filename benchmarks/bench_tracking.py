"""Benchmark one moving-obstacle tracking cycle (``Tracker.update``) on synthetic lidar scans.

Usage::

    .venv/bin/python benchmarks/bench_tracking.py [--seed 0] [--obstacles 20] [--cycles 2000]
        [--manoeuvre-accel 4.0]

``--manoeuvre-accel`` above 0 makes every track an IMM of two models, as the lidar pipeline
runs it (:class:`~fuzzydwa.perception.tracking.TrackerConfig`, ``manoeuvre_accel_std_mps2``;
its cruising model keeps ``accel_std_mps2``); 0, the default, is one model.

Scene: a 360 deg scan of 720 beams (0.5 deg) from a sensor at the origin, 1 cm range noise,
``--obstacles`` discs of radius 0.2 m on a ring about 4.5 m away (about 10 points each),
each weaving in range and bearing at its own phase (0.1 to 0.5 m/s), never touching another.
Two cases:

* ``clusters``: the scan holds only the discs' hits (about 200 points), no map;
* ``room``: every beam returns: the discs' hits and those on the walls of a 14 m x 14 m room
  that the known map (0.1 m cells) holds, so every update also drops about 520 wall points
  through the map's distance field.

For each case it prints, as one JSON object: the median and 90th percentile microseconds per
``Tracker.update`` over ``--cycles`` scans after ``--warmup`` cycles that confirm every track
(the numba kernel is compiled or loaded from its cache before), the share spent in
``detect_clusters`` (timed alone on the same scans), the confirmed track count at the end, and
the tracks' centre and velocity RMSE against the truth (:func:`match_tracks`). Scans are made
before the timing.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import time

import numba
import numpy as np
import scipy

from fuzzydwa.perception.tracking import Tracker, TrackerConfig, detect_clusters, match_tracks
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.world import ObstacleState

N_BEAMS = 720
INC = 2 * math.pi / N_BEAMS
ANGLES = np.arange(N_BEAMS) * INC - math.pi
DIRS = np.stack([np.cos(ANGLES), np.sin(ANGLES)], axis=1)
RADIUS = 0.2
ROOM_HALF_M = 7.0
RES = 0.1


def _truth(k: int, t: np.ndarray | float, phase: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Centres and velocities of the ``k`` discs at time ``t``."""
    i = np.arange(k)
    w = 0.6 + 0.2 * np.sin(phase)
    bearing = i * 2 * math.pi / k + 0.1 + 0.04 * np.sin(w * t + phase)
    rng = 4.5 + 0.4 * np.sin(0.8 * w * t + 2 * phase)
    dbear = 0.04 * w * np.cos(w * t + phase)
    drng = 0.4 * 0.8 * w * np.cos(0.8 * w * t + 2 * phase)
    u = np.stack([np.cos(bearing), np.sin(bearing)], axis=1)
    n = np.stack([-np.sin(bearing), np.cos(bearing)], axis=1)
    pos = rng[:, None] * u
    vel = drng[:, None] * u + (rng * dbear)[:, None] * n
    return pos, vel


def _scan(centres: np.ndarray, rng: np.random.Generator, room: bool
          ) -> tuple[np.ndarray, np.ndarray]:
    """Hit points and beam indices of a scan from the origin."""
    oc = -centres  # sensor - centre, (K, 2)
    b = DIRS @ oc.T  # (N, K)
    disc = b * b - (oc * oc).sum(axis=1)[None, :] + RADIUS * RADIUS
    t = np.where(disc > 0, -b - np.sqrt(np.maximum(disc, 0.0)), np.inf)
    t = np.where(t > 0, t, np.inf).min(axis=1)
    if room:  # the inside of the square room [-h, h]^2
        with np.errstate(divide="ignore"):
            wall = np.minimum(ROOM_HALF_M / np.abs(DIRS[:, 0]), ROOM_HALF_M / np.abs(DIRS[:, 1]))
        t = np.minimum(t, wall)
    idx = np.flatnonzero(np.isfinite(t))
    r = t[idx] + rng.normal(0.0, 0.01, len(idx))
    return DIRS[idx] * r[:, None], idx


def _room_grid() -> OccupancyGrid:
    n = int(round(2 * (ROOM_HALF_M + 0.5) / RES))
    occ = np.zeros((n, n), dtype=bool)
    wall = int(round(0.5 / RES))
    occ[:wall, :] = occ[-wall:, :] = occ[:, :wall] = occ[:, -wall:] = True
    grid = OccupancyGrid(occ, RES, (-ROOM_HALF_M - 0.5, -ROOM_HALF_M - 0.5))
    _ = grid.distance  # built once, as a map the robot holds
    return grid


def _case(args: argparse.Namespace, room: bool) -> dict[str, object]:
    rng = np.random.default_rng(args.seed)
    k = args.obstacles
    phase = rng.uniform(0, 2 * math.pi, k)
    dt = 0.1
    n = args.warmup + args.cycles
    grid = _room_grid() if room else None
    scans = [_scan(_truth(k, i * dt, phase)[0], rng, room) for i in range(n)]
    cfg = TrackerConfig(n_beams=N_BEAMS, full_turn=True, angle_increment_rad=INC,
                        manoeuvre_accel_std_mps2=args.manoeuvre_accel)
    tracker = Tracker(cfg, dt)
    sensor = np.zeros(2)
    for i in range(args.warmup):
        tracker.update(i * dt, scans[i][0], sensor, grid, scans[i][1])
    times = np.empty(args.cycles)
    err = []
    out = None
    for j in range(args.cycles):
        i = args.warmup + j
        pts, beams = scans[i]
        t0 = time.perf_counter()
        out = tracker.update(i * dt, pts, sensor, grid, beams)
        times[j] = time.perf_counter() - t0
        pos, vel = _truth(k, i * dt, phase)
        truth = ObstacleState(pos, vel, np.full(k, RADIUS), np.zeros(k, bool),
                              np.arange(k, dtype=np.int64))
        err.append(match_tracks(out.obstacles, truth, 0.5))
    det = np.empty(args.cycles)
    for j in range(args.cycles):
        pts, beams = scans[args.warmup + j]
        t0 = time.perf_counter()
        detect_clusters(pts, sensor, cfg, grid, beams)
        det[j] = time.perf_counter() - t0
    assert out is not None
    e = np.array([(m.pos_rmse, m.vel_rmse, m.missed, m.false) for m in err])
    return {
        "points_per_scan": round(float(np.mean([len(s[0]) for s in scans])), 1),
        "update_median_us": round(float(np.median(times)) * 1e6, 1),
        "update_p90_us": round(float(np.percentile(times, 90)) * 1e6, 1),
        "detect_median_us": round(float(np.median(det)) * 1e6, 1),
        "confirmed_tracks_end": len(out),
        "detections_end": len(out.detections),
        "pos_rmse_m": round(float(np.sqrt(np.nanmean(e[:, 0] ** 2))), 4),
        "vel_rmse_mps": round(float(np.sqrt(np.nanmean(e[:, 1] ** 2))), 4),
        "missed_per_cycle": round(float(e[:, 2].mean()), 3),
        "false_per_cycle": round(float(e[:, 3].mean()), 3),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--obstacles", type=int, default=20)
    parser.add_argument("--cycles", type=int, default=2000)
    parser.add_argument("--warmup", type=int, default=50)
    parser.add_argument("--manoeuvre-accel", type=float, default=0.0,
                        help="IMM manoeuvring model's accel std (m/s^2); 0: one model")
    args = parser.parse_args()

    t0 = time.perf_counter()
    detect_clusters(np.zeros((3, 2)), np.zeros(2), TrackerConfig())  # compile or load cache
    first_call_s = time.perf_counter() - t0
    result = {
        "obstacles": args.obstacles,
        "manoeuvre_accel_std_mps2": args.manoeuvre_accel,
        "cycles": args.cycles,
        "target_us": 100.0,
        "clusters": _case(args, room=False),
        "room": _case(args, room=True),
        "first_call_s": round(first_call_s, 3),
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                    "numpy": np.__version__, "scipy": scipy.__version__,
                    "numba": numba.__version__},
    }
    print(json.dumps(result, indent=2))


if __name__ == "__main__":
    main()
