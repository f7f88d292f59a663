"""Local and global planners, their shared window machinery and scoring terms."""

from fuzzydwa.planning.base import (
    Decision,
    Observation,
    Planner,
    PlanStatus,
    Problem,
    TermScore,
    make_planner,
    planner_names,
    register_planner,
)

__all__ = [
    "Decision",
    "Observation",
    "PlanStatus",
    "Planner",
    "Problem",
    "TermScore",
    "make_planner",
    "planner_names",
    "register_planner",
]
