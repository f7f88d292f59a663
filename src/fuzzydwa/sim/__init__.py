"""Simulation: the episode loop, its records and metrics."""

from fuzzydwa.sim.episode import METRIC_KEYS, Episode, compute_metrics
from fuzzydwa.sim.simulator import SimSetup, Simulator

__all__ = ["METRIC_KEYS", "Episode", "SimSetup", "Simulator", "compute_metrics"]
