"""Fuzzy DWA: the paper's method (Sun et al. 2023, sections 3.2 and 3.3).

* Weights ``(alpha, beta, gamma)`` come every cycle from the Mamdani controller of
  :mod:`fuzzydwa.fuzzy` (inputs: distance to the current target, distance to the nearest sensed
  obstacle); the initial weights (0.08, 0.2, 0.1) apply before the first fuzzy evaluation and
  gamma is capped at 0.3 (Table 2).
* Improved terms: heading restricted to the passable area, ``Dist = a Dist_obstacle + b
  Dist_goal`` and ``NewVelocity = m Velocity + n ΔVelocity``
  (:mod:`fuzzydwa.planning.critics`).
* Moving obstacles predicted along each rollout at their sensed velocity.
* Key sub-goals from A*, replanning, and position adjustment back onto the global path.

Each part of ``Dist`` and ``NewVelocity`` is first scaled to [0, 1] by its known range (the
clearance cap, the longest possible progress, the largest closing speed), so ``a, b, m, n`` mix
comparable quantities; the sum is then normalised over samples like every other term.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import RobotConfig, WindowConfig, validate_finite
from fuzzydwa.errors import PlannerError
from fuzzydwa.fuzzy import FuzzyWeightController
from fuzzydwa.planning import critics
from fuzzydwa.planning.astar_dwa import AStarDWAPlanner
from fuzzydwa.planning.base import Observation, Problem, register_planner
from fuzzydwa.planning.window import RolloutBatch, current_clearance

__all__ = ["FuzzyDWAPlanner", "ImprovedTerms"]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class ImprovedTerms:
    """Constants of the improved evaluation terms (the paper leaves them open).

    Attributes:
        a, b: weights of obstacle clearance and sub-goal progress inside ``Dist``.
        m, n: weights of speed and ΔVelocity inside ``NewVelocity``.
        sectors: sectors of the passable-area histogram.
        passable_range_m: how far each sector is probed for obstacles (m).
        blocked_floor: heading factor left to a fully blocked sector.
        dynamic_range_m: a moving obstacle closer than this engages ΔVelocity (m).
        velocity_step: rollout step whose heading gives the robot's velocity direction.
    """

    a: float = 1.0
    b: float = 1.0
    m: float = 1.0
    n: float = 1.0
    sectors: int = 36
    passable_range_m: float = 2.0
    blocked_floor: float = 0.2
    dynamic_range_m: float = 3.0
    velocity_step: int = 10

    def __post_init__(self) -> None:
        validate_finite(self, "fuzzy-dwa terms", positive=("sectors", "passable_range_m",
                                                           "dynamic_range_m"),
                        non_negative=("a", "b", "m", "n", "blocked_floor", "velocity_step"))
        if self.blocked_floor > 1:
            raise PlannerError(f"blocked_floor must be in [0, 1], got {self.blocked_floor}",
                               "fuzzy-dwa")


@register_planner("fuzzy-dwa")
class FuzzyDWAPlanner(AStarDWAPlanner):
    """The paper's fuzzy dynamic window planner.

    Args:
        robot, window: configs.
        controller: a :class:`FuzzyWeightController`, a path to its YAML, or None for the
            paper's (Table 1, default membership functions).
        initial_weights: weights before the first fuzzy evaluation (Table 2: 0.08, 0.2, 0.1).
        max_gamma: cap on the velocity weight (Table 2: 0.3).
        terms: constants of the improved terms, as :class:`ImprovedTerms` or a mapping.
        predict_obstacles: advance moving obstacles along rollouts (on).
        rejoin: position adjustment back onto the global path (on).
        rejoin_threshold_m, lookahead_m: position adjustment settings (see
            :class:`~fuzzydwa.planning.following.FollowerConfig`).
        replan, inflation_margin_m: as for ``astar-dwa``.
    """

    name = "fuzzy-dwa"
    term_names = ("heading", "dist", "velocity")

    def __init__(self, *, robot: RobotConfig, window: WindowConfig,
                 controller: FuzzyWeightController | str | Path | None = None,
                 initial_weights: Sequence[float] = (0.08, 0.2, 0.1), max_gamma: float = 0.3,
                 terms: ImprovedTerms | Mapping[str, Any] | None = None,
                 predict_obstacles: bool = True, rejoin: bool = True,
                 rejoin_threshold_m: float = 0.3, lookahead_m: float = 2.0,
                 replan: bool = True, inflation_margin_m: float = 0.15) -> None:
        super().__init__(robot=robot, window=window, weights=initial_weights,
                         predict_obstacles=predict_obstacles, replan=replan,
                         inflation_margin_m=inflation_margin_m)
        if controller is None:
            self.controller = FuzzyWeightController.paper()
        elif isinstance(controller, FuzzyWeightController):
            self.controller = controller
        else:
            self.controller = FuzzyWeightController.from_yaml(controller)
        if not math.isfinite(max_gamma) or max_gamma <= 0:
            raise PlannerError(f"max_gamma must be > 0, got {max_gamma}", self.name)
        self.max_gamma = float(max_gamma)
        if terms is None:
            self.improved = ImprovedTerms()
        elif isinstance(terms, ImprovedTerms):
            self.improved = terms
        else:
            try:
                self.improved = ImprovedTerms(**dict(terms))
            except TypeError as exc:
                raise PlannerError(f"terms: {exc}", self.name) from None
        self.follower.config = dataclasses.replace(
            self.follower.config, rejoin=bool(rejoin),
            rejoin_threshold_m=float(rejoin_threshold_m), lookahead_m=float(lookahead_m))
        # R1, the conflict radius: a rollout whose footprint comes within R1 - r of a moving
        # obstacle's predicted surface is in conflict with it (treated as contact).
        self.dynamic_margin_m = max(window.conflict_radius_m - robot.radius_m, 0.0)
        self._first = True

    def reset(self, problem: Problem) -> None:
        """Plan the route; the next cycle uses the initial weights."""
        super().reset(problem)
        self._first = True

    def _nearest_obstacle(self, obs: Observation) -> float:
        c_static, c_moving = current_clearance(obs.pose, obs.known_grid.distance, obs.obstacles,
                                               self.robot.radius_m)
        return max(min(c_static, c_moving), 0.0)

    def weights_for(self, obs: Observation, target: tuple[float, float]
                    ) -> tuple[tuple[float, float, float], Mapping[str, float]]:
        """Fuzzy weights from (distance to target, distance to nearest obstacle)."""
        dg = math.hypot(target[0] - obs.pose[0], target[1] - obs.pose[1])
        do = self._nearest_obstacle(obs)
        info = {"dist_goal_in": dg, "dist_obstacle_in": do}
        if self._first:
            self._first = False
            return self.fixed_weights, info
        w = self.controller(np.array([dg]), np.array([do]))[0]
        return (float(w[0]), float(w[1]), float(min(w[2], self.max_gamma))), info

    def terms(self, obs: Observation, batch: RolloutBatch, target: tuple[float, float]
              ) -> dict[str, FloatArray]:
        """Passable-area heading, Dist = a obstacle + b goal, NewVelocity = m v + n ΔV."""
        t = self.improved
        r = self.robot
        field = obs.known_grid.distance
        sectors = critics.passable_sectors(obs.pose, field, obs.obstacles, n_sectors=t.sectors,
                                           range_m=t.passable_range_m, radius_m=r.radius_m,
                                           step_m=max(field.resolution_m, 0.05))
        heading = critics.passable_heading(batch.rollouts, target, obs.pose, sectors,
                                           range_m=t.passable_range_m, floor=t.blocked_floor)
        cap = self.window.clearance_cap_m
        travel = r.v_max_mps * self.window.horizon_s
        dist = (t.a * critics.clearance(batch.min_clearance, cap) / cap
                + t.b * critics.goal_progress(batch.rollouts, target, obs.pose)
                / (2 * travel))
        dv = critics.relative_velocity(batch.rollouts, batch.commands, obs.pose, obs.obstacles,
                                       range_m=t.dynamic_range_m, step=t.velocity_step)
        s_max = r.v_max_mps + (float(np.hypot(*obs.obstacles.velocity.T).max())
                               if len(obs.obstacles) else 0.0)
        vel = t.m * critics.velocity(batch.commands) / r.v_max_mps + t.n * dv / (2 * s_max)
        return {"heading": heading, "dist": dist, "velocity": vel}
