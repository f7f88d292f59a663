"""Weight policies: how the critics' weights are set each cycle.

* ``fixed``: constant weights, by critic name or in critic order (classic DWA, A*-fusion DWA);
* ``fuzzy``: the paper's Mamdani controller (:class:`fuzzydwa.fuzzy.FuzzyWeightController`)
  from the distance to the target and to the nearest obstacle, its three outputs
  (alpha, beta, gamma) given to three named critics, gamma capped; the first cycle of an
  episode uses the initial weights (the paper's Table 2).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.errors import PlannerError
from fuzzydwa.fuzzy import INPUT_NAMES, OUTPUT_NAMES, FuzzyWeightController
from fuzzydwa.planning.core.base import Observation, Problem
from fuzzydwa.planning.core.parts import WEIGHTINGS, WeightPolicyBase
from fuzzydwa.planning.core.window import current_clearance
from fuzzydwa.world.footprint import footprint_of

__all__ = ["FixedWeights", "FuzzyWeights", "check_weights"]


def check_weights(values: Sequence[float], names: Sequence[str], where: str
                  ) -> tuple[float, ...]:
    """One finite, non-negative weight per name, not all zero."""
    try:
        w = tuple(float(x) for x in values)
    except (TypeError, ValueError) as exc:
        raise PlannerError(f"weights must be numbers, got {values!r}", where) from exc
    if len(w) != len(names):
        raise PlannerError(f"weights must be {len(names)} numbers ({', '.join(names)}), got "
                           f"{len(w)}", where)
    if not all(math.isfinite(x) and x >= 0 for x in w) or sum(w) == 0:
        raise PlannerError(f"weights must be finite, >= 0 and not all zero, got {w}", where)
    return w


@WEIGHTINGS.register("fixed")
class FixedWeights(WeightPolicyBase):
    """Constant weights.

    Args:
        robot, window: the planner's configs (unused).
        weights: ``{critic name: weight}``, or one weight per critic in the planner's order.
    """

    def __init__(self, *, robot: RobotConfig, window: WindowConfig,
                 weights: Mapping[str, float] | Sequence[float]) -> None:
        self._given = weights
        self.by_name: dict[str, float] = {}

    def bind(self, critics: tuple[str, ...]) -> None:
        """Check the weights against the planner's critics (once, when it is assembled)."""
        given = self._given
        if isinstance(given, Mapping):
            missing = [c for c in critics if c not in given]
            extra = [k for k in given if k not in critics]
            if missing or extra:
                raise PlannerError(f"weights must name exactly the critics {list(critics)}; "
                                   f"missing {missing}, unknown {extra}", "weights")
            values: Sequence[float] = [given[c] for c in critics]
        else:
            values = given
        self.by_name = dict(zip(critics, check_weights(values, critics, "weights"),
                                strict=True))

    @property
    def values(self) -> tuple[float, ...]:
        """The weights in critic order."""
        return tuple(self.by_name.values())

    def weights(self, obs: Observation, target: tuple[float, float],
                critics: tuple[str, ...]) -> tuple[dict[str, float], Mapping[str, float]]:
        """The fixed weights; nothing to record."""
        return self.by_name, {}


@WEIGHTINGS.register("fuzzy")
class FuzzyWeights(WeightPolicyBase):
    """The paper's fuzzy weights (section 3.1).

    Inputs each cycle: the distance from the robot to the target, and the footprint clearance
    to the nearest obstacle (known map or sensed moving obstacle, 0 when touching); both are
    recorded (``dist_goal``, ``dist_obstacle``, the controller's input names).

    Args:
        robot, window: the planner's configs.
        controller: a :class:`FuzzyWeightController`, a path to its YAML, or None for the
            paper's (Table 1).
        initial: weights of the first cycle, in ``outputs`` order (Table 2: 0.08, 0.2, 0.1).
        max_gamma: cap on the third output (Table 2: 0.3).
        outputs: the critics that get alpha, beta and gamma (default: the planner's first
            three critics, in order).
        others: fixed weights of any further critics, by name.
    """

    def __init__(self, *, robot: RobotConfig, window: WindowConfig,
                 controller: FuzzyWeightController | str | Path | None = None,
                 initial: Sequence[float] = (0.08, 0.2, 0.1), max_gamma: float = 0.3,
                 outputs: Sequence[str] | None = None,
                 others: Mapping[str, float] | None = None) -> None:
        self.robot = robot
        if controller is None:
            self.controller = FuzzyWeightController.paper()
        elif isinstance(controller, FuzzyWeightController):
            self.controller = controller
        else:
            self.controller = FuzzyWeightController.from_yaml(controller)
        if not isinstance(max_gamma, int | float) or not math.isfinite(max_gamma) \
                or max_gamma <= 0:
            raise PlannerError(f"max_gamma must be > 0, got {max_gamma}", "fuzzy weights")
        self.max_gamma = float(max_gamma)
        self.initial = check_weights(initial, OUTPUT_NAMES, "initial weights")
        self._outputs = tuple(outputs) if outputs is not None else None
        self._others = dict(others or {})
        self.outputs: tuple[str, ...] = ()
        self._first = True

    def bind(self, critics: tuple[str, ...]) -> None:
        """Give the three outputs to critics; every other critic needs a fixed weight."""
        outs = self._outputs if self._outputs is not None else critics[:len(OUTPUT_NAMES)]
        if len(outs) != len(OUTPUT_NAMES) or len(set(outs)) != len(outs):
            raise PlannerError(f"the fuzzy outputs {list(OUTPUT_NAMES)} need three distinct "
                               f"critics, got {list(outs)}", "fuzzy weights")
        unknown = [c for c in (*outs, *self._others) if c not in critics]
        rest = [c for c in critics if c not in outs and c not in self._others]
        if unknown or rest:
            raise PlannerError(f"critics {list(critics)}: unknown {unknown}, without a weight "
                               f"{rest} (give them in 'others')", "fuzzy weights")
        check_weights(list(self._others.values()) + [1.0], [*self._others, "_"], "others")
        self.outputs = tuple(outs)

    def reset(self, problem: Problem) -> None:
        """The next cycle uses the initial weights."""
        self._first = True

    def inputs(self, obs: Observation, target: tuple[float, float]) -> tuple[float, float]:
        """``(distance to target, clearance to the nearest obstacle)`` (m)."""
        dg = math.hypot(target[0] - obs.pose[0], target[1] - obs.pose[1])
        c_static, c_moving = current_clearance(obs.pose, obs.known_grid.distance,
                                               obs.obstacles, self.robot.radius_m,
                                               footprint=footprint_of(self.robot))
        return dg, max(min(c_static, c_moving), 0.0)

    def weights(self, obs: Observation, target: tuple[float, float],
                critics: tuple[str, ...]) -> tuple[dict[str, float], Mapping[str, float]]:
        """The controller's weights (the initial ones on an episode's first cycle)."""
        dg, do = self.inputs(obs, target)
        info: dict[str, Any] = dict(zip(INPUT_NAMES, (dg, do), strict=True))
        if self._first:
            self._first = False
            w: tuple[float, ...] = self.initial
        else:
            a, b, g = self.controller.evaluate(dg, do)
            w = (a, b, float(min(g, self.max_gamma)))
        if critics == self.outputs:  # the three outputs are the critics, in order
            return dict(zip(critics, w, strict=True)), info
        by_output = dict(zip(self.outputs, w, strict=True))
        return {c: by_output[c] if c in by_output else float(self._others[c])
                for c in critics}, info
