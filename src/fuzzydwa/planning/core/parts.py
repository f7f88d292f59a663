"""The parts a sampled local planner is assembled from, and their registries.

One planning cycle (:class:`fuzzydwa.planning.presets.local.SampledLocalPlanner`) is:

1. the **window**: sample commands, roll them out, check clearance and the braking/evasive
   admissibility (:func:`fuzzydwa.planning.core.window.evaluate_window`);
2. the **target policy** says where to aim (the goal, or a point of a global route);
3. the **weight policy** gives one weight per critic, by critic name (fixed, or fuzzy);
4. every **critic** prepares what it needs once for the cycle, then scores all samples
   (``(B,)``, larger is better) and may reject some (counted per critic);
5. :func:`fuzzydwa.planning.core.scoring.score` normalises and weighs the scores and picks the best
   admissible sample.

This module holds only the contracts (protocols, the per-cycle :class:`Cycle`) and the
registries. The registries know the modules of the built-in parts by name and import them on
first use, so nothing here imports an implementation.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.errors import PlannerError
from fuzzydwa.planning.core.base import Observation, Problem
from fuzzydwa.planning.core.window import RolloutBatch
from fuzzydwa.registry import Registry

__all__ = ["Cycle", "Critic", "FusedTerm", "WeightPolicy", "TargetPolicy", "CRITICS",
           "WEIGHTINGS", "TARGETS", "PLANNERS"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass
class Cycle:
    """What every part sees in one planning cycle.

    Attributes:
        obs: the observation.
        batch: the rolled-out, clearance-checked samples of the window.
        target: where the target policy aims.
        robot, window: the planner's configs.
        shared: values computed once per cycle and shared between critics (a critic's
            ``prepare`` may put e.g. the passable sectors here).
    """

    obs: Observation
    batch: RolloutBatch
    target: tuple[float, float]
    robot: RobotConfig
    window: WindowConfig
    shared: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class FusedTerm:
    """A critic's compiled term, for the fused cycle (:mod:`fuzzydwa.planning.fused.cycle`).

    A critic may offer one with a method ``fused_term() -> FusedTerm | None``: the term its
    ``score`` computes, as one of the term kernels the fused cycle knows (the built-in
    critics' kernels in :mod:`fuzzydwa.planning.parts.critics`), and no rejection. A planner whose
    critics all offer one runs its cycles fused; any other critic (a user's, without a
    kernel) runs every cycle of its planner through the named parts as before.

    Attributes:
        kind: which term kernel (``KIND_*`` of :mod:`fuzzydwa.planning.parts.critics`).
        params: the term's constants, in the order its kernel reads them (what its
            ``prepare`` computes from the observation, e.g. the passable heading's sectors, the
            fused cycle computes in the same compiled call).
    """

    kind: int
    params: tuple[float, ...] = ()


@runtime_checkable
class Critic(Protocol):
    """One evaluation term.

    ``name`` is the term's name in weights, records and reports. ``prepare`` runs once per
    cycle before any critic scores; ``score`` returns raw ``(B,)`` finite values, larger is
    better, that depend only on the cycle (the weights and the normalisation are
    :func:`~fuzzydwa.planning.core.scoring.score`'s); ``reject`` returns a ``(B,)`` mask of samples
    this critic forbids, or None. A critic may also offer a compiled term
    (:class:`FusedTerm`, optional, not part of the protocol).
    """

    name: str

    def prepare(self, cycle: Cycle) -> None:
        """Compute what this cycle's scores need."""

    def score(self, cycle: Cycle) -> FloatArray:
        """Raw ``(B,)`` scores."""

    def reject(self, cycle: Cycle) -> BoolArray | None:
        """``(B,)`` samples this critic forbids, or None."""


@runtime_checkable
class WeightPolicy(Protocol):
    """Sets the critics' weights every cycle."""

    def reset(self, problem: Problem) -> None:
        """Start an episode."""

    def weights(self, obs: Observation, target: tuple[float, float],
                critics: tuple[str, ...]) -> tuple[dict[str, float], Mapping[str, float]]:
        """``({critic name: weight}, inputs to record)`` for this cycle."""


@runtime_checkable
class TargetPolicy(Protocol):
    """Says where the local planner aims."""

    def reset(self, problem: Problem) -> None:
        """Start an episode (plan a route, if any)."""

    def target(self, obs: Observation) -> tuple[float, float]:
        """The point to aim at this cycle."""

    @property
    def global_path(self) -> FloatArray | None:
        """The route in use ``(n, 2)``, if any."""

    @property
    def subgoals(self) -> FloatArray | None:
        """Its key sub-goals ``(m, 2)``, if any."""


_FIXED = ("robot", "window")

CRITICS: Registry[Any] = Registry("critic", error=PlannerError, fixed=_FIXED,
                                  builtin=("fuzzydwa.planning.parts.critics",
                                           "fuzzydwa.planning.mppi.critics"))
"""Critic factories ``(robot=, window=, **params) -> Critic``."""

WEIGHTINGS: Registry[Any] = Registry("weight policy", error=PlannerError, fixed=_FIXED,
                                     builtin=("fuzzydwa.planning.parts.weighting",))
"""Weight policy factories ``(robot=, window=, **params) -> WeightPolicy``."""

TARGETS: Registry[Any] = Registry("target policy", error=PlannerError, fixed=_FIXED,
                                  builtin=("fuzzydwa.planning.parts.targeting",))
"""Target policy factories ``(robot=, window=, **params) -> TargetPolicy``."""

PLANNERS: Registry[Any] = Registry(
    "planner", error=PlannerError, fixed=_FIXED,
    builtin=("fuzzydwa.planning.presets.local", "fuzzydwa.planning.presets.dwa",
             "fuzzydwa.planning.presets.astar_dwa", "fuzzydwa.planning.presets.fuzzy_dwa",
             "fuzzydwa.planning.mppi.planner", "fuzzydwa.planning.presets.orca"))
"""Planner factories ``(robot=, window=, **params) -> Planner``: the presets ``dwa``,
``astar-dwa``, ``fuzzy-dwa``, the generic ``sampled`` planner assembled from parts, ``mppi``
(Nav2's MPPI controller, :mod:`fuzzydwa.planning.mppi`) and the robot ``orca`` policy
(:mod:`fuzzydwa.planning.presets.orca`)."""
