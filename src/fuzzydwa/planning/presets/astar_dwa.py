"""A* fusion DWA (Pang et al.), the paper's second baseline.

Classic DWA with fixed weights that aims at the key sub-goals of an A* path instead of the goal
itself. No fuzzy weights, no improved terms, no position adjustment. A preset of
:class:`~fuzzydwa.planning.presets.local.SampledLocalPlanner`.
"""

from __future__ import annotations

from collections.abc import Sequence

from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.planning.core.parts import PLANNERS
from fuzzydwa.planning.parts.targeting import RouteTarget
from fuzzydwa.planning.parts.weighting import FixedWeights
from fuzzydwa.planning.presets.dwa import classic_critics, validate_weights
from fuzzydwa.planning.presets.local import SampledLocalPlanner

__all__ = ["astar_dwa_planner"]


@PLANNERS.register("astar-dwa")
def astar_dwa_planner(*, robot: RobotConfig, window: WindowConfig,
                      weights: Sequence[float] = (0.8, 0.1, 0.1),
                      predict_obstacles: bool = False, replan: bool = True,
                      inflation_margin_m: float = 0.15) -> SampledLocalPlanner:
    """DWA following the key sub-goals of an A* global path.

    Args:
        robot: robot limits and footprint.
        window: sampling settings; ``window.subgoal_radius_m`` is R2.
        weights: fixed ``(alpha, beta, gamma)``.
        predict_obstacles: advance moving obstacles along rollouts (off, as in the baseline).
        replan: replan A* when newly seen static obstacles block the path ahead.
        inflation_margin_m: A* keeps this far beyond the footprint from known obstacles.
    """
    w = validate_weights(weights, "astar-dwa")
    return SampledLocalPlanner(
        name="astar-dwa", robot=robot, window=window, critics=classic_critics(robot, window),
        weighting=FixedWeights(robot=robot, window=window, weights=w),
        targeting=RouteTarget(robot=robot, window=window, inflation_margin_m=inflation_margin_m,
                              replan=replan),
        predict_obstacles=predict_obstacles)
