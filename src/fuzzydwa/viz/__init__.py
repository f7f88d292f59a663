"""Figures and animations of episode records (headless, Agg canvas; no pyplot)."""

from fuzzydwa.viz.animate import AnimationInfo, animate_episode, frame_indices
from fuzzydwa.viz.plots import (
    planner_color,
    plot_attitude,
    plot_snapshots,
    plot_trajectories,
    plot_velocities,
    plot_weights,
    save_png,
)

__all__ = [
    "AnimationInfo",
    "animate_episode",
    "frame_indices",
    "planner_color",
    "plot_attitude",
    "plot_snapshots",
    "plot_trajectories",
    "plot_velocities",
    "plot_weights",
    "save_png",
]
