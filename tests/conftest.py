"""Fixtures shared across test folders."""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml

TINY_ROOM = """\
name: {name}
description: "10 m x 6 m test room: one unseen box and two shuttling obstacles"
map: {{size_m: [10, 6], resolution_m: 0.1, border: true}}
planner: dwa
planner_params: {{dwa: {{weights: [0.05, 0.2, 0.1]}}}}
start: {{x: 1.0, y: 1.5, theta_deg: 20}}
goal: {{x: 8.5, y: 4.0}}
obstacles:
  static:
    - rect: [3.0, 4.0, 3.5, 6.0]
  new:
    - rect: [4.6, 1.0, 5.0, 1.6]
  dynamic:
    - {{shape: square, size_m: 0.2,
       motion: {{type: back_and_forth, a: [6.5, 0.6], b: [6.5, 2.4], speed_mps: 0.4}}}}
    - {{shape: disc, size_m: 0.2,
       motion: {{type: back_and_forth, a: [8.0, 0.6], b: [9.0, 0.6], speed_mps: 0.3}}}}
randomize: {{start_jitter_m: 0.1, heading_jitter_deg: 5, phase_jitter_s: 3.0}}
time_limit_s: 20
seed: 0
"""
"""A small, fast scenario with every kind of obstacle (goal at (8.5, 4.0))."""


@pytest.fixture(scope="session")
def tiny_room(tmp_path_factory: pytest.TempPathFactory) -> Callable[..., Path]:
    """Write the tiny test room under ``name`` and return its path."""
    base = tmp_path_factory.mktemp("tiny-room")

    def write(name: str = "tiny") -> Path:
        p = base / f"{name}.yaml"
        p.write_text(TINY_ROOM.format(name=name))
        return p

    return write


MOVING_CAMPAIGN = {
    "name": "moving", "seeds": [0, 1],
    "planners": ["dwa", {"name": "fuzzy-dwa", "label": "fuzzy-cv",
                         "params": {"prediction": "constant-velocity"}}],
    "sources": [{"type": "random", "worlds": 4, "size_m": [8, 8], "resolution_m": 0.1,
                 "density": 0.03, "dynamic": 3, "dynamic_speed_mps": [0.4, 0.8],
                 "min_separation_m": 5, "time_limit_s": 30}],
}
"""Small random worlds with fast moving obstacles: classic DWA (obstacles held) and fuzzy-dwa
with the paper's constant-velocity prediction both touch some of them."""


@pytest.fixture(scope="session")
def moving_campaign(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """:data:`MOVING_CAMPAIGN` written and benched once: ``(campaign file, results database)``."""
    base = tmp_path_factory.mktemp("moving")
    camp = base / "moving.yaml"
    camp.write_text(yaml.safe_dump(MOVING_CAMPAIGN, sort_keys=False))
    db = base / "moving.sqlite"
    subprocess.run([str(Path(sys.executable).parent / "fuzzydwa"), "bench", str(camp), "--db",
                    str(db), "--workers", "1", "--no-progress"], check=True,
                   capture_output=True, timeout=300)
    return camp, db
