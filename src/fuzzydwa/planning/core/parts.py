"""The parts a sampled local planner is assembled from, and their registries.

One planning cycle (:class:`fuzzydwa.planning.presets.local.SampledLocalPlanner`) is:

1. the **window**: sample commands, roll them out, check clearance and the braking/evasive
   admissibility (:func:`fuzzydwa.planning.core.window.evaluate_window`);
2. the **target policy** says where to aim (the goal, or a point of a global route);
3. the **weight policy** gives one weight per critic, by critic name (fixed, or fuzzy);
4. every **critic** prepares what it needs once for the cycle, then scores all samples
   (``(B,)``, larger is better) and may reject some (counted per critic);
5. every **sample scale** (the window's own safety-margin factor first, then e.g. the lane
   memory, :mod:`fuzzydwa.planning.parts.lanes`) gives each sample a factor on its total;
6. :func:`fuzzydwa.planning.core.scoring.score` normalises and weighs the scores and picks the best
   admissible sample; every critic is then debriefed with the decision.

Each contract's optional members are declared on its protocol, and a base class holds their
defaults (:class:`CriticHooks`, :class:`WeightPolicyBase`, :class:`TargetPolicyBase`); the
planner calls them directly. This module holds only the contracts (protocols, the per-cycle
:class:`Cycle`) and the registries. The registries know the modules of the built-in parts
by name and import them on first use, so nothing here imports an implementation.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.errors import PlannerError
from fuzzydwa.planning.core.base import Decision, Observation, Problem
from fuzzydwa.planning.core.window import RolloutBatch
from fuzzydwa.registry import Registry
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.world import ObstacleState

__all__ = ["Cycle", "Critic", "CriticHooks", "FusedTerm", "WeightPolicy", "WeightPolicyBase",
           "TargetPolicy", "TargetPolicyBase", "SampleScale", "missing_members", "CRITICS",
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

    A critic offers one with its ``fused_term() -> FusedTerm | None`` (:class:`Critic`; None,
    :class:`CriticHooks`' default, when it has none): the term its ``score`` computes, as one
    of the term kernels the fused cycle knows (the built-in critics' kernels in
    :mod:`fuzzydwa.planning.parts.critics`), and no rejection. A planner whose critics all offer
    one runs its cycles fused; any other critic (a user's, without a kernel) runs every
    cycle of its planner through the named parts as before (the planner warns once that it
    does).

    Attributes:
        kind: which term kernel (``KIND_*`` of :mod:`fuzzydwa.planning.parts.critics`).
        params: the term's constants, in the order its kernel reads them (what its
            ``prepare`` computes from the observation, e.g. the passable heading's sectors, the
            fused cycle computes in the same compiled call).
    """

    kind: int
    params: tuple[float, ...] = ()


class LaneCells(Protocol):
    """What a detour reads of a lane memory: the lanes' cells on a grid.

    :class:`~fuzzydwa.planning.parts.lanes.LaneMemory` is one. A contract of its own here, so
    that the contracts do not import the parts that fulfil them.
    """

    gap_m: float

    def blocked_cells(self, grid: OccupancyGrid, clearance_m: float,
                      free: tuple[tuple[float, float, float], ...] = (),
                      sensed: ObstacleState | None = None, ahead_s: float = 0.0
                      ) -> NDArray[np.bool_]:
        """The cells of ``grid`` within ``clearance_m`` of a lane (see ``LaneMemory``)."""


@runtime_checkable
class Critic(Protocol):
    """One evaluation term (after Nav2 DWB's ``TrajectoryCritic``).

    ``name`` is the term's name in weights, records and reports. ``reset`` runs at the start
    of every episode; ``prepare`` runs once per cycle before any critic scores; ``score``
    returns raw ``(B,)`` finite values, larger is better, that depend only on the cycle (the
    weights and the normalisation are :func:`~fuzzydwa.planning.core.scoring.score`'s);
    ``reject`` returns a ``(B,)`` mask of samples this critic forbids, or None; ``debrief``
    runs after the cycle's command is chosen, with the decision; ``fused_term`` gives the
    critic's compiled term (:class:`FusedTerm`), or None. :class:`CriticHooks` holds the
    defaults of ``reset``, ``prepare``, ``reject``, ``debrief`` and ``fused_term`` (nothing,
    nothing, none, nothing, none).
    """

    name: str

    def reset(self, problem: Problem) -> None:
        """Start an episode (forget what earlier episodes left)."""

    def prepare(self, cycle: Cycle) -> None:
        """Compute what this cycle's scores need."""

    def score(self, cycle: Cycle) -> FloatArray:
        """Raw ``(B,)`` scores."""

    def reject(self, cycle: Cycle) -> BoolArray | None:
        """``(B,)`` samples this critic forbids, or None."""

    def debrief(self, decision: Decision) -> None:
        """Learn the cycle's decision (the chosen command; called after every cycle)."""

    def fused_term(self) -> FusedTerm | None:
        """The compiled term of :meth:`score`, or None (the planner then runs the parts)."""


class CriticHooks:
    """The defaults of a critic's optional members (:class:`Critic`): a critic derives from it.

    No episode state, no preparation, no rejection, no debrief and no compiled term.
    """

    def reset(self, problem: Problem) -> None:
        """Nothing to forget."""

    def prepare(self, cycle: Cycle) -> None:
        """Nothing to prepare."""

    def reject(self, cycle: Cycle) -> BoolArray | None:
        """Rejects nothing."""
        return None

    def debrief(self, decision: Decision) -> None:
        """Nothing to learn."""

    def fused_term(self) -> FusedTerm | None:
        """No compiled term."""
        return None


@runtime_checkable
class WeightPolicy(Protocol):
    """Sets the critics' weights every cycle.

    ``bind`` runs once, when the planner is assembled, with its critics' names (a policy
    checks its weights against them there); ``reset`` at every episode. Defaults (nothing):
    :class:`WeightPolicyBase`.
    """

    def bind(self, critics: tuple[str, ...]) -> None:
        """Learn the planner's critics, in record order."""

    def reset(self, problem: Problem) -> None:
        """Start an episode."""

    def weights(self, obs: Observation, target: tuple[float, float],
                critics: tuple[str, ...]) -> tuple[dict[str, float], Mapping[str, float]]:
        """``({critic name: weight}, inputs to record)`` for this cycle."""


class WeightPolicyBase:
    """The defaults of a weight policy's optional members: nothing to bind or reset."""

    def bind(self, critics: tuple[str, ...]) -> None:
        """Nothing to check."""

    def reset(self, problem: Problem) -> None:
        """Nothing to reset."""


@runtime_checkable
class TargetPolicy(Protocol):
    """Says where the local planner aims.

    ``reset`` and ``target`` are its own; the route members (``global_path``, ``subgoals``,
    ``subgoal_index``, ``can_replan``, ``replan``, ``detour``) have the defaults of a policy
    without a route in :class:`TargetPolicyBase`.
    """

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

    @property
    def subgoal_index(self) -> int | None:
        """The index of the sub-goal aimed at (in :attr:`subgoals`), if any."""

    @property
    def can_replan(self) -> bool:
        """Whether :meth:`replan` can plan a route."""

    def replan(self, obs: Observation, margin_m: float) -> bool:
        """Plan the route again from the robot with A* inflated by radius + ``margin_m``."""

    def detour(self, obs: Observation, lanes: LaneCells, max_ratio: float,
               ahead_s: float = 0.0) -> bool:
        """Take a route round the lanes if the route ahead crosses one (True: taken)."""


class TargetPolicyBase:
    """The defaults of a target policy's route members: a policy without a route."""

    @property
    def global_path(self) -> FloatArray | None:
        """No global path."""
        return None

    @property
    def subgoals(self) -> FloatArray | None:
        """No sub-goals."""
        return None

    @property
    def subgoal_index(self) -> int | None:
        """No sub-goal."""
        return None

    @property
    def can_replan(self) -> bool:
        """No route to replan."""
        return False

    def replan(self, obs: Observation, margin_m: float) -> bool:
        """No route: nothing planned."""
        return False

    def detour(self, obs: Observation, lanes: LaneCells, max_ratio: float,
               ahead_s: float = 0.0) -> bool:
        """No route: no detour."""
        return False


@runtime_checkable
class SampleScale(Protocol):
    """A factor in ``[0, 1]`` on each sample's total, by the end point of its rollout.

    It only ranks: a sample it scales down stays admissible. The window's safety-margin
    factor (:func:`~fuzzydwa.planning.core.window.margin_factor`, part of the window's rules, and
    of the fused cycle's bounds) is the first scale of every planner; a planner is assembled
    with further ones (``SampledLocalPlanner(scales=...)``; the lane memory,
    :class:`~fuzzydwa.planning.parts.lanes.LaneMemory`), whose factors multiply it in order.
    """

    name: str

    def reset(self, problem: Problem | None = None) -> None:
        """Start an episode."""

    def update(self, obs: Observation) -> None:
        """See this cycle's observation (before any sample is scaled)."""

    def factor(self, ex: FloatArray, ey: FloatArray, radius_m: float) -> FloatArray | None:
        """Each end point's factor ``(B,)``; None when every one is 1."""


def missing_members(part: object, contract: type) -> list[str]:
    """The members of the protocol ``contract`` that ``part`` lacks (empty: it fulfils it)."""
    names = {n for n in (*vars(contract), *getattr(contract, "__annotations__", {}))
             if not n.startswith("_")}
    return [n for n in sorted(names) if not hasattr(part, n)]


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
