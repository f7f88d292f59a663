"""Target policies: where the local planner aims each cycle.

* ``goal``: the goal itself (classic DWA);
* ``route``: a point of an A* global route: its key sub-goals in turn, with optional position
  adjustment back onto the route after an avoidance and replanning when new obstacles block it
  (:class:`fuzzydwa.planning.route.following.RouteFollower`; A*-fusion DWA, fuzzy DWA).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import RobotConfig, WindowConfig, validate_values
from fuzzydwa.planning.core.base import Observation, PlannerBase, Problem
from fuzzydwa.planning.core.parts import TARGETS, LaneCells, TargetPolicy, TargetPolicyBase
from fuzzydwa.planning.route.following import FollowerConfig, RouteFollower

__all__ = ["TargetingRoute", "GoalTarget", "RouteTarget"]

FloatArray = NDArray[np.float64]


class TargetingRoute(PlannerBase):
    """What a planner that aims by a target policy (its ``targeting``) says of its route.

    Shared by :class:`~fuzzydwa.planning.presets.local.SampledLocalPlanner` and the MPPI planner:
    the route, its key sub-goals and the one aimed at come from the target policy, and so does the
    recovery layer's ``replan`` (a policy without a route has none).
    """

    targeting: TargetPolicy

    @property
    def global_path(self) -> NDArray[np.float64] | None:
        """The target policy's route, if any."""
        return self.targeting.global_path

    @property
    def subgoals(self) -> NDArray[np.float64] | None:
        """The target policy's sub-goals, if any."""
        return self.targeting.subgoals

    @property
    def subgoal_index(self) -> int | None:
        """The index of the sub-goal the target policy heads for, if it says."""
        return self.targeting.subgoal_index

    @property
    def can_replan(self) -> bool:
        """Whether the target policy has a route to replan."""
        return self.targeting.can_replan

    def replan_route(self, obs: Observation, margin_m: float) -> bool:
        """Replan the route with A* inflated by radius + ``margin_m`` (False: no route)."""
        return self.targeting.can_replan and bool(self.targeting.replan(obs, margin_m))


@TARGETS.register("goal")
class GoalTarget(TargetPolicyBase):
    """Aim straight at the goal; no global path (the route members are the defaults)."""

    def __init__(self, *, robot: RobotConfig, window: WindowConfig) -> None:
        pass

    def reset(self, problem: Problem) -> None:
        """Nothing to plan."""

    def target(self, obs: Observation) -> tuple[float, float]:
        """The goal."""
        return obs.goal_xy


@TARGETS.register("route")
class RouteTarget(TargetPolicyBase):
    """Follow the key sub-goals of an A* route (see :class:`FollowerConfig` for the settings).

    Args:
        robot, window: configs; ``window.subgoal_radius_m`` is R2.
        inflation_margin_m: A* keeps this far beyond the footprint from known obstacles.
        rejoin: position adjustment back onto the route after an avoidance.
        rejoin_threshold_m, lookahead_m: position adjustment settings.
        replan: replan when newly seen static obstacles block the route ahead.
        line_of_sight: aim only at points the footprint reaches in a straight line.
    """

    def __init__(self, *, robot: RobotConfig, window: WindowConfig,
                 inflation_margin_m: float = 0.15, rejoin: bool = False,
                 rejoin_threshold_m: float = 0.3, lookahead_m: float = 2.0,
                 replan: bool = True, line_of_sight: bool = True) -> None:
        validate_values({"inflation_margin_m": inflation_margin_m,
                         "rejoin_threshold_m": rejoin_threshold_m, "lookahead_m": lookahead_m},
                        "route", positive=("lookahead_m",),
                        non_negative=("inflation_margin_m", "rejoin_threshold_m"))
        config = FollowerConfig(subgoal_radius_m=window.subgoal_radius_m,
                                inflation_margin_m=float(inflation_margin_m),
                                rejoin=bool(rejoin),
                                rejoin_threshold_m=float(rejoin_threshold_m),
                                lookahead_m=float(lookahead_m), replan=bool(replan),
                                line_of_sight=bool(line_of_sight))
        self.follower = RouteFollower(config, robot.radius_m, robot.safety_margin_m)

    def reset(self, problem: Problem) -> None:
        """Plan the route and its key sub-goals.

        Raises:
            ScenarioError: the goal is unreachable on the known map.
        """
        self.follower.start(problem.known_grid, problem.start_pose[:2], problem.goal_xy)

    def target(self, obs: Observation) -> tuple[float, float]:
        """The current key sub-goal (after replanning if new obstacles block the route)."""
        xy = (obs.pose[0], obs.pose[1])
        self.follower.update(obs.known_grid, obs.map_version, xy)
        return self.follower.target(xy)

    @property
    def can_replan(self) -> bool:
        """A route to replan."""
        return True

    def replan(self, obs: Observation, margin_m: float) -> bool:
        """Plan the route again from the robot with A* inflated by radius + ``margin_m``."""
        return self.follower.replan(obs.known_grid, (obs.pose[0], obs.pose[1]), margin_m)

    def detour(self, obs: Observation, lanes: LaneCells, max_ratio: float,
               ahead_s: float = 0.0) -> bool:
        """A route round the places moving obstacles use, if the route ahead crosses one.

        The robot's centre keeps out of the cells where its footprint would come within the
        lanes' gap of a remembered obstacle surface or of a sensed obstacle's straight way
        ahead for ``ahead_s`` (:meth:`LaneMemory.blocked_cells`), except within the gap of
        the robot and of the goal (a route must be able to leave and reach them). See
        :meth:`RouteFollower.detour` for when the route is taken.
        """
        f = self.follower
        gap = lanes.gap_m
        gx, gy = f.goal_xy
        blocked = lanes.blocked_cells(obs.known_grid, f.radius_m + gap,
                                      ((obs.pose[0], obs.pose[1], gap), (gx, gy, gap)),
                                      obs.obstacles, ahead_s)
        return f.detour(obs.known_grid, (obs.pose[0], obs.pose[1]), blocked, max_ratio)

    @property
    def global_path(self) -> FloatArray | None:
        """The A* path in use."""
        return self.follower.path

    @property
    def subgoals(self) -> FloatArray | None:
        """The key sub-goals in use."""
        return self.follower.subgoals

    @property
    def subgoal_index(self) -> int | None:
        """The index of the key sub-goal the robot heads for (in :attr:`subgoals`)."""
        return self.follower.index if self.follower.subgoals is not None else None
