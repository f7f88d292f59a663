"""Fixtures shared across test folders."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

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
