"""Classic Dynamic Window Approach (Fox et al. 1997), as the paper's baseline "DWA".

Heading, clearance and velocity critics with fixed weights (alpha 0.8, beta 0.1, gamma 0.1 by
default), each normalised by its sum over admissible samples; the admissible argmax wins.
Moving obstacles are treated as standing where they are sensed now. A preset of
:class:`~fuzzydwa.planning.presets.local.SampledLocalPlanner`.
"""

from __future__ import annotations

from collections.abc import Sequence

from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.errors import PlannerError
from fuzzydwa.planning.core.parts import PLANNERS
from fuzzydwa.planning.parts.critics import ClearanceCritic, HeadingCritic, VelocityCritic
from fuzzydwa.planning.parts.targeting import GoalTarget
from fuzzydwa.planning.parts.weighting import FixedWeights, check_weights
from fuzzydwa.planning.presets.local import SampledLocalPlanner

__all__ = ["dwa_planner", "validate_weights", "classic_critics"]


def validate_weights(weights: Sequence[float], where: str) -> tuple[float, float, float]:
    """Three finite, non-negative weights (alpha, beta, gamma), not all zero."""
    try:
        n = len(weights)
    except TypeError:
        raise PlannerError(f"weights must be three numbers, got {weights!r}", where) from None
    if n != 3:
        raise PlannerError(f"weights must be three numbers (alpha, beta, gamma), got {n}",
                           where)
    w = check_weights(weights, ("alpha", "beta", "gamma"), where)
    return (w[0], w[1], w[2])


def classic_critics(robot: RobotConfig, window: WindowConfig
                    ) -> tuple[HeadingCritic, ClearanceCritic, VelocityCritic]:
    """Fox et al.'s three critics: heading, clearance, velocity."""
    return (HeadingCritic(robot=robot, window=window),
            ClearanceCritic(robot=robot, window=window),
            VelocityCritic(robot=robot, window=window))


@PLANNERS.register("dwa")
def dwa_planner(*, robot: RobotConfig, window: WindowConfig,
                weights: Sequence[float] = (0.8, 0.1, 0.1),
                predict_obstacles: bool = False) -> SampledLocalPlanner:
    """Classic DWA with fixed weights, aiming straight at the goal.

    Args:
        robot: robot limits and footprint.
        window: sampling and evaluation settings.
        weights: ``(alpha, beta, gamma)`` for heading, clearance, velocity.
        predict_obstacles: advance moving obstacles along each rollout at their sensed velocity
            (False in the classic method: obstacles are held where they are).
    """
    w = validate_weights(weights, "dwa")
    return SampledLocalPlanner(
        name="dwa", robot=robot, window=window, critics=classic_critics(robot, window),
        weighting=FixedWeights(robot=robot, window=window, weights=w),
        targeting=GoalTarget(robot=robot, window=window), predict_obstacles=predict_obstacles)
