"""The planner contract: what a planner is given and what it returns.

A planner is constructed from validated configs and parameters, ``reset`` once per episode with
the :class:`Problem`, then asked once per control cycle for a :class:`Decision` given an
:class:`Observation`. Planners do not plot, print or time themselves.
"""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.world import ObstacleState

__all__ = [
    "PlanStatus",
    "Problem",
    "Observation",
    "TermScore",
    "Decision",
    "nominal_decision",
    "term_scores",
    "Planner",
    "PlannerLayer",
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
        mode: what produced the command: ``"nominal"`` (the planner) or a recovery behaviour
            (``"rotate"``, ``"backup"``, ``"replan"``, ``"wait"``; see
            :mod:`fuzzydwa.planning.recovery`).
        reverse_mps: largest reverse speed this command may use (m/s); 0 outside a back-up
            recovery, so the simulator keeps the robot's own ``v_min_mps`` then.
        rollouts: the evaluated samples of the window, only when the planner was asked to
            record them (``SampledLocalPlanner(record_rollouts=True)``; None otherwise):
            ``(paths, scores)`` with ``paths`` ``(B, K, 2)`` float32, the ``(x, y)`` of each
            sample's rollout thinned to K points (the last one its end point), and ``scores``
            ``(B,)`` float32, the total score G of each sample, NaN where it is not admissible
            (see :data:`fuzzydwa.planning.local.ROLLOUT_RECORD_POINTS`; a window of more than
            :data:`~fuzzydwa.planning.local.ROLLOUT_RECORD_MAX` samples is thinned evenly).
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
    """A local planner."""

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


class PlannerLayer:
    """A planner wrapped by a layer (recovery, compensation): what every layer delegates.

    The wrapped planner is ``inner``; the layer takes its ``name``, its ``global_path``,
    ``subgoals`` and ``subgoal_index``, and any attribute the layer does not define
    (``follower``, ``controller``, ...).
    """

    def __init__(self, inner: Any) -> None:
        self.inner: Any = inner
        self.name: str = inner.name

    def __getattr__(self, item: str) -> object:
        # Only called for attributes not found on the layer: the inner planner's.
        if item == "inner":
            raise AttributeError(item)
        return getattr(self.inner, item)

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
        return getattr(self.inner, "subgoal_index", None)
