"""Local and global planners, their shared window machinery and scoring terms."""

from fuzzydwa.planning.core.base import (
    Decision,
    Observation,
    Planner,
    PlanStatus,
    Problem,
    TermScore,
)
from fuzzydwa.planning.core.parts import PLANNERS
from fuzzydwa.planning.presets.factory import make_planner, planner_names

__all__ = [
    "Decision",
    "Observation",
    "PlanStatus",
    "Planner",
    "Problem",
    "TermScore",
    "make_planner",
    "planner_names",
    "PLANNERS",
]
