"""Helpers shared by the campaign tests (tiny worlds, short time limits, data lookup)."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import pytest
import yaml

REPO = Path(__file__).resolve().parents[2]
SHARED_DATA = REPO.parent / "shared" / "data"
BARN_DIR = SHARED_DATA / "barn"
MOVINGAI_DIR = SHARED_DATA / "movingai" / "maps"
ROS_DIR = SHARED_DATA / "ros_maps"
BIN = Path(sys.executable).parent

PAPER_PLANNERS = ("fuzzy-dwa", "astar-dwa", "dwa")

COMPARED = ("status", "outcome", "error", "success", "reached_goal", "collisions", "time_s",
            "path_length_m", "min_clearance_m", "heading_change_rad", "v_variation",
            "w_variation", "cycles", "no_admissible_cycles", "barn_score", "time_limit_s")
"""Columns that must not depend on where a run ran (not wall-clock ones)."""


def planner_entries() -> list[Any]:
    """The three paper planners, as campaign entries."""
    return list(PAPER_PLANNERS)


def tiny_campaign(name: str = "tiny", *, seeds: Any = (0, 1), worlds: int = 2,
                  time_limit_s: float = 6.0, bad_source: bool = True,
                  chunk_target_s: float = 1.0) -> dict[str, Any]:
    """A campaign of tiny random worlds and one bundled scenario, a few seconds of work."""
    sources: list[dict[str, Any]] = [
        {"type": "random", "worlds": worlds, "size_m": [6, 6], "resolution_m": 0.2,
         "density": 0.05, "obstacle_size_m": [0.4, 0.8], "min_separation_m": 2.5,
         "max_separation_m": 4.0, "dynamic": 1, "dynamic_speed_mps": [0.3, 0.6]},
        {"type": "scenario", "refs": ["open-field"], "time_limit_s": 3.0},
    ]
    if bad_source:
        # No start-goal pair can be 50 m apart on a 4 m map: every run of it raises.
        sources.append({"type": "random", "name": "impossible", "worlds": 1,
                        "size_m": [4, 4], "resolution_m": 0.2, "min_separation_m": 50})
    return {"name": name, "seeds": list(seeds), "time_limit_s": time_limit_s,
            "chunk_target_s": chunk_target_s, "planners": planner_entries(),
            "sources": sources}


def write_campaign(path: Path, data: dict[str, Any]) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


def need(path: Path) -> Path:
    """Skip the test when shared data is absent."""
    if not path.exists():
        pytest.skip(f"shared test data not found at {path}")
    return path


def keyed(rows: list[dict[str, Any]]) -> dict[tuple[Any, ...], dict[str, Any]]:
    from fuzzydwa.bench.db import RUN_KEY

    return {tuple(r[k] for k in RUN_KEY): r for r in rows}
