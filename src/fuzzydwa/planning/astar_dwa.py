"""A* fusion DWA (Pang et al.), the paper's second baseline.

Classic DWA with fixed weights that aims at the key sub-goals of an A* path instead of the goal
itself. No fuzzy weights, no improved terms, no position adjustment.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.planning.base import Observation, Problem, register_planner
from fuzzydwa.planning.dwa import DWAPlanner
from fuzzydwa.planning.following import FollowerConfig, RouteFollower

__all__ = ["AStarDWAPlanner"]

FloatArray = NDArray[np.float64]


@register_planner("astar-dwa")
class AStarDWAPlanner(DWAPlanner):
    """DWA following the key sub-goals of an A* global path.

    Args:
        robot, window: configs; ``window.subgoal_radius_m`` is R2.
        weights: fixed ``(alpha, beta, gamma)``.
        predict_obstacles: advance moving obstacles along rollouts (off, as in the baseline).
        replan: replan A* when newly seen static obstacles block the path ahead.
        inflation_margin_m: A* keeps this far beyond the footprint from known obstacles.
    """

    name = "astar-dwa"

    def __init__(self, *, robot: RobotConfig, window: WindowConfig,
                 weights: Sequence[float] = (0.8, 0.1, 0.1), predict_obstacles: bool = False,
                 replan: bool = True, inflation_margin_m: float = 0.15) -> None:
        super().__init__(robot=robot, window=window, weights=weights,
                         predict_obstacles=predict_obstacles)
        self.follower = RouteFollower(self._follower_config(replan, inflation_margin_m),
                                      robot.radius_m, robot.safety_margin_m)

    def _follower_config(self, replan: bool, margin: float) -> FollowerConfig:
        return FollowerConfig(subgoal_radius_m=self.window.subgoal_radius_m,
                              inflation_margin_m=float(margin), rejoin=False,
                              replan=bool(replan))

    def reset(self, problem: Problem) -> None:
        """Plan the global path and its key sub-goals."""
        super().reset(problem)
        self.follower.start(problem.known_grid, problem.start_pose[:2], problem.goal_xy)

    @property
    def global_path(self) -> FloatArray | None:
        """The A* path in use."""
        return self.follower.path

    @property
    def subgoals(self) -> FloatArray | None:
        """The key sub-goals in use."""
        return self.follower.subgoals

    def replan_route(self, obs: Observation, margin_m: float) -> bool:
        """Replan the global path from the robot with A* inflated by radius + ``margin_m``.

        The recovery layer's ``replan`` behaviour; True when a route was found.
        """
        return self.follower.replan(obs.known_grid, (obs.pose[0], obs.pose[1]), margin_m)

    def target(self, obs: Observation) -> tuple[float, float]:
        """The current key sub-goal (after replanning if new obstacles block the path)."""
        xy = (obs.pose[0], obs.pose[1])
        self.follower.update(obs.known_grid, obs.map_version, xy)
        return self.follower.target(xy)
