"""The planner contract: what a planner is given and what it returns.

A planner is constructed from validated configs and parameters, ``reset`` once per episode with
the :class:`Problem`, then asked once per control cycle for a :class:`Decision` given an
:class:`Observation`. Planners do not plot, print or time themselves.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.world import ObstacleState

__all__ = [
    "PlanStatus",
    "MODE_CODES",
    "Problem",
    "Observation",
    "TermScore",
    "Decision",
    "nominal_decision",
    "term_scores",
    "Planner",
    "PlannerBase",
    "planner_hooks",
    "PlannerLayer",
    "innermost",
]

FloatArray = NDArray[np.float64]


class PlanStatus(enum.Enum):
    """Outcome of one control cycle."""

    OK = "ok"
    """A command was chosen among admissible samples."""
    NO_ADMISSIBLE = "no_admissible"
    """No sample of the window is admissible: the robot brakes."""
    NO_GLOBAL_PATH = "no_global_path"
    """The global planner found no path: the robot brakes."""


MODE_CODES: Mapping[str, int] = MappingProxyType(
    {"nominal": 0, "rotate": 1, "backup": 2, "replan": 3, "wait": 4, "watchdog": 5})
"""Numeric code of each :attr:`Decision.mode` in the recorded ``mode`` series: the planner
itself (``nominal``), a recovery behaviour (:mod:`fuzzydwa.planning.wrappers.recovery`) or the
compensation layer's stop on stale sensor data (``watchdog``,
:mod:`fuzzydwa.planning.wrappers.compensation`). A mode not listed is recorded as -1."""


@dataclass(frozen=True)
class Problem:
    """What a planner learns once per episode.

    Attributes:
        start_pose: ``(x, y, theta)`` (m, m, rad).
        goal_xy: goal position (m).
        known_grid: the static map known at the start.
        robot: robot limits and footprint.
        window: dynamic-window sampling and evaluation settings.
    """

    start_pose: tuple[float, float, float]
    goal_xy: tuple[float, float]
    known_grid: OccupancyGrid
    robot: RobotConfig
    window: WindowConfig


@dataclass(frozen=True)
class Observation:
    """What a planner sees in one control cycle.

    Attributes:
        time_s: simulated time (s).
        pose: ``(x, y, theta)``.
        velocity: current command ``(v, w)`` (m/s, rad/s); ``(v, w, vy)`` on a holonomic
            robot model (its :attr:`~fuzzydwa.robot.DiffDrive.command_axes`).
        known_grid: static map known now (grows as new obstacles are sensed).
        map_version: increases each time ``known_grid`` changes.
        obstacles: moving obstacles sensed now (position and velocity).
        goal_xy: the goal.
        pose_covariance: ``(3, 3)`` covariance of ``pose`` when it is an estimate (a
            localiser's), None when unknown or exact.
        obstacle_covariance: ``(K, 4, 4)`` covariance of each obstacle's ``(x, y, vx, vy)``
            when they come from a tracker, None when unknown or exact.
        age_s: how old the newest sensor data behind this observation is (s; 0: fresh). The
            compensation layer's watchdog stops the robot when it is too old.
    """

    time_s: float
    pose: tuple[float, float, float]
    velocity: tuple[float, ...]
    known_grid: OccupancyGrid
    map_version: int
    obstacles: ObstacleState
    goal_xy: tuple[float, float]
    pose_covariance: FloatArray | None = field(default=None, compare=False)
    obstacle_covariance: FloatArray | None = field(default=None, compare=False)
    age_s: float = 0.0


@dataclass(frozen=True)
class TermScore:
    """One evaluation term of the chosen command (after Nav2 dwb_msgs CriticScore).

    Attributes:
        name: term name.
        raw: raw value of the chosen sample (the term's own units).
        normalised: raw divided by the sum over admissible samples.
        weight: the weight applied.
    """

    name: str
    raw: float
    normalised: float
    weight: float

    @property
    def weighted(self) -> float:
        """``weight * normalised``: this term's share of the total score."""
        return self.weight * self.normalised


@dataclass(frozen=True)
class Decision:
    """What a planner decided in one cycle.

    Attributes:
        command: ``(v, w)`` to apply for the next ``dt``; ``(v, w, vy)`` for a holonomic
            robot model (body-frame sideways speed ``vy`` last; a model with three axes takes
            a ``(v, w)`` as ``vy = 0``).
        status: outcome of the cycle.
        target_xy: the point the local planner aimed at (sub-goal or goal).
        weights: the weight of each term this cycle, in the planner's critic order.
        weight_names: the critic each weight belongs to (recorded as ``weight_<name>``;
            unnamed weights are recorded as ``weight_w0``, ``weight_w1``, ...).
        terms: per-term breakdown of the chosen command (empty without an admissible sample).
        n_samples: samples in the window.
        n_admissible: samples that passed the admissibility check.
        rejected: samples rejected, per reason.
        best_index: index of the chosen sample, or -1.
        info: planner-specific scalars for records, by name (e.g. the fuzzy inputs
            ``dist_goal``, ``dist_obstacle``; recorded as ``input_<name>``).
        mode: what produced the command: ``"nominal"`` (the planner), a recovery behaviour
            (``"rotate"``, ``"backup"``, ``"replan"``, ``"wait"``; see
            :mod:`fuzzydwa.planning.wrappers.recovery`) or ``"watchdog"``; one of
            :data:`MODE_CODES`.
        reverse_mps: largest reverse speed this command may use (m/s); 0 outside a back-up
            recovery, so the simulator keeps the robot's own ``v_min_mps`` then.
        rollouts: the evaluated samples of the window, only when the planner was asked to
            record them (``SampledLocalPlanner(record_rollouts=True)``; None otherwise):
            ``(paths, scores)`` with ``paths`` ``(B, K, 2)`` float32, the ``(x, y)`` of each
            sample's rollout thinned to K points (the last one its end point), and ``scores``
            ``(B,)`` float32, the total score G of each sample, NaN where it is not admissible
            (see :data:`fuzzydwa.planning.presets.local.ROLLOUT_RECORD_POINTS`; a window of more
            than :data:`~fuzzydwa.planning.presets.local.ROLLOUT_RECORD_MAX` samples is thinned
            evenly).
    """

    command: tuple[float, ...]
    status: PlanStatus
    target_xy: tuple[float, float]
    weights: tuple[float, ...]
    terms: tuple[TermScore, ...] = ()
    n_samples: int = 0
    n_admissible: int = 0
    rejected: Mapping[str, int] = field(default_factory=dict)
    best_index: int = -1
    info: Mapping[str, float] = field(default_factory=dict)
    mode: str = "nominal"
    reverse_mps: float = 0.0
    weight_names: tuple[str, ...] = ()
    # Episode viewer (fuzzydwa.viz.viewer): recorded only on request; never compared.
    rollouts: tuple[NDArray[np.float32], NDArray[np.float32]] | None = field(
        default=None, compare=False, repr=False)

    @property
    def mode_code(self) -> int:
        """The code of :attr:`mode` in :data:`MODE_CODES` (-1 for a mode not listed)."""
        return MODE_CODES.get(self.mode, -1)

    @property
    def reverse_floor_mps(self) -> float:
        """How fast this command may reverse beyond the robot's own ``v_min_mps`` (m/s, >= 0).

        :attr:`reverse_mps`, never negative: what the simulator and the compensation layer
        clamp the command with (:meth:`fuzzydwa.robot.RobotModel.clamp`'s ``reverse_mps``).
        """
        return max(0.0, float(self.reverse_mps))


def term_scores(names: tuple[str, ...], raw: list[float], normalised: list[float],
                weights: tuple[float, ...]) -> tuple[TermScore, ...]:
    """``TermScore(names[t], raw[t], normalised[t], float(weights[t]))`` for every term.

    The same frozen records, their fields set at once (see :func:`nominal_decision`).
    """
    out = []
    for t, name in enumerate(names):
        ts = object.__new__(TermScore)
        ts.__dict__.update(name=name, raw=raw[t], normalised=normalised[t],
                           weight=float(weights[t]))
        out.append(ts)
    return tuple(out)


def nominal_decision(command: tuple[float, ...], status: PlanStatus,
                     target_xy: tuple[float, float], weights: tuple[float, ...],
                     terms: tuple[TermScore, ...], n_samples: int, n_admissible: int,
                     rejected: Mapping[str, int], best_index: int, info: Mapping[str, float],
                     weight_names: tuple[str, ...]) -> Decision:
    """``Decision(command, ..., info, weight_names=weight_names)``: the planner's own decision.

    The same object as the constructor's (mode ``"nominal"``, no reverse speed, no rollouts),
    frozen all the same, for the planners' per-cycle path: a frozen dataclass's ``__init__``
    sets its 14 fields one ``object.__setattr__`` at a time, which is most of its cost; here
    they are set at once.
    """
    d = object.__new__(Decision)
    d.__dict__.update(command=command, status=status, target_xy=target_xy, weights=weights,
                      terms=terms, n_samples=n_samples, n_admissible=n_admissible,
                      rejected=rejected, best_index=best_index, info=info, mode="nominal",
                      reverse_mps=0.0, weight_names=weight_names, rollouts=None)
    return d


class Planner(Protocol):
    """A local planner.

    Required: ``name``, :meth:`reset`, :meth:`plan`, :attr:`global_path`, :attr:`subgoals`.
    The other members are optional; :class:`PlannerBase` holds their defaults (a planner that
    derives from it overrides what it offers), and a caller reaches them through
    :func:`planner_hooks`, so a planner with only the required members works everywhere.
    """

    name: str

    def reset(self, problem: Problem) -> None:
        """Start a new episode."""

    def plan(self, obs: Observation) -> Decision:
        """Choose the command for this cycle."""

    @property
    def global_path(self) -> FloatArray | None:
        """Global path ``(n, 2)`` in use, if any (for records and plots)."""

    @property
    def subgoals(self) -> FloatArray | None:
        """Key sub-goals ``(m, 2)`` in use, if any."""


class PlannerBase:
    """The planner contract's optional members, with their defaults.

    Each default is what a planner without the feature means: no sub-goal index, no route to
    replan, no judgement of contact of its own and no named critics. A planner derives from
    this class and overrides what it offers; :func:`planner_hooks` gives these defaults for a
    planner that does not derive from it.
    """

    @property
    def subgoal_index(self) -> int | None:
        """The index (in ``subgoals``) of the key sub-goal the planner heads for (default: None)."""
        return None

    @property
    def can_replan(self) -> bool:
        """Whether :meth:`replan_route` can plan a route (default: False, no route)."""
        return False

    def replan_route(self, obs: Observation, margin_m: float) -> bool:
        """Plan the route again from the robot, with A* inflated by radius + ``margin_m``.

        The recovery layer's ``replan`` behaviour; True when a route was planned (default:
        False, no route).
        """
        return False

    def keeps_out_of_contact(self, obs: Observation, command: tuple[float, ...]
                             ) -> bool | None:
        """Whether ``command``'s braking continuation keeps out of contact, as the planner judges.

        The recovery layer checks every command of its behaviours with it. Default: None, no
        judgement of its own (the layer then checks with the moving obstacles held).
        """
        return None

    critics: tuple[Any, ...] = ()
    """The planner's named critics (each with a ``name``), for records (default: none)."""

    term_names: tuple[str, ...] = ()
    """The names of the terms its decisions break down into, in order (default: none)."""


_DEFAULTS = PlannerBase()


def planner_hooks(planner: object) -> PlannerBase:
    """``planner``'s optional members: the planner itself, or :class:`PlannerBase`'s defaults.

    The one place a planner that does not derive from :class:`PlannerBase` (a test's, a
    user's with only the required members) gets the defaults.
    """
    return planner if isinstance(planner, PlannerBase) else _DEFAULTS


def innermost(planner: object) -> object:
    """The planner inside every layer around ``planner`` (``planner`` itself when bare)."""
    while isinstance(planner, PlannerLayer):
        planner = planner.inner
    return planner


class PlannerLayer(PlannerBase):
    """A planner wrapped by a layer (recovery, compensation): what every layer delegates.

    The wrapped planner is ``inner``; the layer takes its ``name``, ``critics`` and
    ``term_names`` and, explicitly, every other member of the planner contract it does not
    change itself: ``global_path``, ``subgoals`` and the optional ones of
    :class:`PlannerBase` (the inner planner's or their defaults).
    What is particular to one planner (its ``follower``, ``controller``, ...) is reached
    through ``inner``.
    """

    def __init__(self, inner: Any) -> None:
        self.inner: Any = inner
        self.name: str = inner.name
        hooks = planner_hooks(inner)
        self.critics = hooks.critics  # (a planner's parts are fixed once it is built)
        self.term_names = hooks.term_names

    @property
    def global_path(self) -> FloatArray | None:
        """The wrapped planner's global path."""
        return self.inner.global_path  # type: ignore[no-any-return, unused-ignore]

    @property
    def subgoals(self) -> FloatArray | None:
        """The wrapped planner's key sub-goals."""
        return self.inner.subgoals  # type: ignore[no-any-return, unused-ignore]

    @property
    def subgoal_index(self) -> int | None:
        """The index of the key sub-goal the wrapped planner heads for, if it says."""
        return planner_hooks(self.inner).subgoal_index

    @property
    def can_replan(self) -> bool:
        """Whether the wrapped planner has a route to replan."""
        return planner_hooks(self.inner).can_replan

    def replan_route(self, obs: Observation, margin_m: float) -> bool:
        """The wrapped planner's :meth:`~PlannerBase.replan_route`."""
        return planner_hooks(self.inner).replan_route(obs, margin_m)

    def keeps_out_of_contact(self, obs: Observation, command: tuple[float, ...]
                             ) -> bool | None:
        """The wrapped planner's judgement of ``command`` (None: it has none)."""
        return planner_hooks(self.inner).keeps_out_of_contact(obs, command)

