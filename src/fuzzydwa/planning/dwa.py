"""Classic Dynamic Window Approach (Fox et al. 1997), as the paper's baseline "DWA".

Heading, clearance and velocity terms with fixed weights (alpha 0.8, beta 0.1, gamma 0.1 by
default), each normalised by its sum over admissible samples; the admissible argmax wins.
Moving obstacles are treated as standing where they are sensed now. Subclasses change where the
robot aims (:meth:`DWAPlanner.target`), how the weights are set (:meth:`DWAPlanner.weights_for`)
and which terms are scored (:meth:`DWAPlanner.terms`); the cycle itself stays here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.errors import PlannerError
from fuzzydwa.planning import critics
from fuzzydwa.planning.base import Decision, Observation, PlanStatus, Problem, register_planner
from fuzzydwa.planning.scoring import score
from fuzzydwa.planning.window import RolloutBatch, evaluate_window, fallback_command

__all__ = ["DWAPlanner", "validate_weights"]

FloatArray = NDArray[np.float64]


def validate_weights(weights: Sequence[float], where: str) -> tuple[float, float, float]:
    """Three finite, non-negative weights, not all zero."""
    try:
        w = tuple(float(x) for x in weights)
    except (TypeError, ValueError) as exc:
        raise PlannerError(f"weights must be three numbers, got {weights!r}", where) from exc
    if len(w) != 3:
        raise PlannerError(f"weights must be three numbers (alpha, beta, gamma), got {len(w)}",
                           where)
    if not all(math.isfinite(x) and x >= 0 for x in w) or sum(w) == 0:
        raise PlannerError(f"weights must be finite, >= 0 and not all zero, got {w}", where)
    return (w[0], w[1], w[2])


@register_planner("dwa")
class DWAPlanner:
    """Classic DWA with fixed weights, aiming straight at the goal.

    Args:
        robot: robot limits and footprint.
        window: sampling and evaluation settings.
        weights: ``(alpha, beta, gamma)`` for heading, clearance, velocity.
        predict_obstacles: advance moving obstacles along each rollout at their sensed velocity
            (False in the classic method: obstacles are held where they are).
    """

    name = "dwa"
    term_names: tuple[str, ...] = ("heading", "clearance", "velocity")

    def __init__(self, *, robot: RobotConfig, window: WindowConfig,
                 weights: Sequence[float] = (0.8, 0.1, 0.1),
                 predict_obstacles: bool = False) -> None:
        if not isinstance(robot, RobotConfig) or not isinstance(window, WindowConfig):
            raise PlannerError("robot and window must be RobotConfig and WindowConfig", self.name)
        self.robot = robot
        self.window = window
        self.fixed_weights = validate_weights(weights, self.name)
        self.predict_obstacles = bool(predict_obstacles)
        self.dynamic_margin_m = 0.0
        self._problem: Problem | None = None

    # -- hooks ------------------------------------------------------------------------------
    def reset(self, problem: Problem) -> None:
        """Start an episode."""
        self._problem = problem

    @property
    def problem(self) -> Problem:
        """The current episode's problem (after :meth:`reset`)."""
        if self._problem is None:
            raise PlannerError("plan() called before reset()", self.name)
        return self._problem

    @property
    def global_path(self) -> FloatArray | None:
        """Classic DWA has no global path."""
        return None

    @property
    def subgoals(self) -> FloatArray | None:
        """Classic DWA has no sub-goals."""
        return None

    def target(self, obs: Observation) -> tuple[float, float]:
        """Where the local planner aims this cycle: the goal."""
        return obs.goal_xy

    def weights_for(self, obs: Observation, target: tuple[float, float]
                    ) -> tuple[tuple[float, float, float], Mapping[str, float]]:
        """Weights for this cycle and any scalars to record: the fixed weights."""
        return self.fixed_weights, {}

    def terms(self, obs: Observation, batch: RolloutBatch, target: tuple[float, float]
              ) -> dict[str, FloatArray]:
        """Raw ``(B,)`` terms, in weight order: heading, clearance, velocity."""
        return {
            "heading": critics.heading(batch.rollouts, target),
            "clearance": critics.clearance(batch.min_clearance, self.window.clearance_cap_m),
            "velocity": critics.velocity(batch.commands),
        }

    # -- the cycle ---------------------------------------------------------------------------
    def plan(self, obs: Observation) -> Decision:
        """Sample the window, score every admissible rollout, return the best command."""
        _ = self.problem
        batch = evaluate_window(obs.pose, obs.velocity, obs.known_grid.distance, obs.obstacles,
                                self.robot, self.window, predict=self.predict_obstacles,
                                dynamic_margin_m=self.dynamic_margin_m)
        target = self.target(obs)
        weights, info = self.weights_for(obs, target)
        terms = self.terms(obs, batch, target)
        best, _, breakdown = score(terms, weights, batch.admissible, batch.margin_factor)
        rejected = dict(batch.rejected)
        n_ok = int(batch.admissible.sum())
        if best < 0:
            return Decision(fallback_command(batch), PlanStatus.NO_ADMISSIBLE, target, weights,
                            (), len(batch), 0, rejected, -1, info)
        cmd = batch.commands[best]
        return Decision((float(cmd[0]), float(cmd[1])), PlanStatus.OK, target, weights,
                        breakdown, len(batch), n_ok, rejected, best, info)
