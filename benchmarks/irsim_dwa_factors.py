"""Where IR-SIM and our simulator disagree on the same layout: one factor at a time.

docs/performance.md, "ROS 2 and IR-SIM". In both simulators dwa drives at the 1.2 m box on the
straight line to the goal and stalls at its west face; the recovery layer then turns the robot
in place (rotate), backs it up (backup), waits, and turns again. Whether the robot can reverse
decides the outcome: IR-SIM's robot has ``vel_min: [0, -1]`` and IR-SIM clips the back-up's
reverse command to 0, so the robot stands still and every turn starts further along the face
until it clears the corner; ours reverses 0.3 m each time and comes back to the same stall.

Usage::

    .venv/bin/python benchmarks/irsim_dwa_factors.py [--rows A,B,C,D,E,F,G,H,I,J] [--seeds 20]

Rows A-F (dwa, ``examples/irsim/static.yaml``, IR-SIM's outcome rule, 1000 steps of 0.1 s):

* ``A`` IR-SIM, the back-up kept (commanded at 0.15 m/s; IR-SIM holds it at 0 for its 4 s);
* ``B`` IR-SIM with ``vel_min: [-0.15, -1]``: the base reverses as the back-up asks;
* ``C`` ours, the back-up reversing at 0.15 m/s (0.3 m at most) as our base allows;
* ``D`` ours, the back-up at 0.001 m/s for its 4 s: a stand-still, as IR-SIM's clip;
* ``E`` ours, the back-up left out (``fuzzydwa.irsim.reverse_limited``, the default);
* ``F`` IR-SIM, the back-up left out (the default).

Rows G-J (``examples/irsim/rvo.yaml``): people who stop. IR-SIM's obstacles wander (a new goal
on arrival); an ORCA person of ours stands at its goal, and while a sensed moving obstacle is
within the recovery's ``yield_range_m`` (2 m) the planner keeps control:

* ``G``, ``H`` IR-SIM with ``wander: false``: dwa, astar_dwa;
* ``I``, ``J`` ours with ``yield_range_m: 0``: dwa, astar_dwa.

Ours is :func:`fuzzydwa.irsim.world_scenario` of the same world and seed (lidar perception,
rplidar-a2). Printed: one line per seed, then a JSON summary per row.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import yaml

import fuzzydwa.irsim as fi

WORLD = Path(__file__).resolve().parents[1] / "examples" / "irsim" / "static.yaml"
RVO = WORLD.with_name("rvo.yaml")
ROWS = {
    "A": "IR-SIM, back-up kept (IR-SIM clips it to 0)",
    "B": "IR-SIM, vel_min v -0.15 (base reverses)",
    "C": "ours, back-up reversing 0.15 m/s",
    "D": "ours, back-up 0.001 m/s (stand-still)",
    "E": "ours, back-up left out (default)",
    "F": "IR-SIM, back-up left out (default)",
    "G": "IR-SIM rvo, wander false: dwa",
    "H": "IR-SIM rvo, wander false: astar_dwa",
    "I": "ours rvo, yield_range_m 0: dwa",
    "J": "ours rvo, yield_range_m 0: astar_dwa",
}


def _irsim(world: str, seed: int, steps: int, keep_backup: bool, behaviour: str = "dwa"
           ) -> tuple[str, int]:
    if not keep_backup:
        return fi.run_world(world, behaviour, seed, steps)
    saved = fi.reverse_limited
    fi.reverse_limited = lambda recovery, v_min: dict(recovery)  # the back-up as configured
    try:
        return fi.run_world(world, behaviour, seed, steps)
    finally:
        fi.reverse_limited = saved


def _ours(seed: int, steps: int, recovery: dict | None, world: Path = WORLD,
          planner: str = "dwa") -> tuple[str, int]:
    layout = fi.world_scenario(str(world), seed, steps)
    if recovery is not None:
        layout["recovery"] = recovery
    return fi.run_layout(layout, planner, seed, str(world))


def _edited(tmp: Path, src: Path, name: str, edit: Callable[[dict], None]) -> str:
    world = tmp / name
    if not world.exists():
        data = yaml.safe_load(src.read_text())
        edit(data)
        world.write_text(yaml.safe_dump(data))
    return str(world)


def _reverse(data: dict) -> None:
    data["robot"][0]["vel_min"] = [-0.15, -1.0]


def _no_wander(data: dict) -> None:
    for o in data["obstacle"]:
        if "behavior" in o:
            o["behavior"]["wander"] = False


def run_row(row: str, seed: int, steps: int, tmp: Path) -> tuple[str, int]:
    if row == "A":
        return _irsim(str(WORLD), seed, steps, keep_backup=True)
    if row == "B":
        return _irsim(_edited(tmp, WORLD, "static-reverse.yaml", _reverse), seed, steps,
                      keep_backup=False)
    if row == "C":
        return _ours(seed, steps, {})
    if row == "D":
        return _ours(seed, steps, {"backup_speed_mps": 0.001})
    if row == "E":
        return _ours(seed, steps, None)
    if row == "F":
        return _irsim(str(WORLD), seed, steps, keep_backup=False)
    if row in ("G", "H"):
        return _irsim(_edited(tmp, RVO, "rvo-nowander.yaml", _no_wander), seed, steps,
                      keep_backup=False, behaviour="dwa" if row == "G" else "astar_dwa")
    if row in ("I", "J"):
        recovery = {**fi.world_scenario(str(RVO), seed, steps)["recovery"],
                    "yield_range_m": 0.0}
        return _ours(seed, steps, recovery, RVO, "dwa" if row == "I" else "astar-dwa")
    raise SystemExit(f"unknown row {row!r} (rows: {', '.join(ROWS)})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rows", default="A,B,C,D,E,F,G,H,I,J")
    ap.add_argument("--seeds", type=int, default=20)
    ap.add_argument("--max-steps", type=int, default=1000)
    a = ap.parse_args()
    os.environ.setdefault("MPLBACKEND", "Agg")
    with tempfile.TemporaryDirectory() as d:
        for row in [r.strip() for r in a.rows.split(",") if r.strip()]:
            counts = {"arrived": 0, "collision": 0, "timeout": 0}
            steps = []
            t0 = time.perf_counter()
            for seed in range(a.seeds):
                outcome, n = run_row(row, seed, a.max_steps, Path(d))
                counts[outcome] += 1
                if outcome == "arrived":
                    steps.append(n)
                print(row, seed, outcome, n, flush=True)
            print(json.dumps({"row": row, "what": ROWS[row], **counts,
                              "mean_steps_arrived": round(sum(steps) / len(steps), 1)
                              if steps else None,
                              "wall_s": round(time.perf_counter() - t0, 1)}), flush=True)


if __name__ == "__main__":
    main()
