"""Stuck and oscillation detection with recovery behaviours, around any registered planner.

The layer plays the part of Nav2's behaviour tree around its controller server (or ROS 1
``move_base``'s recovery behaviours): it passes the wrapped planner's decision through while the
robot makes progress, and when it detects that the robot is stuck it takes over with recovery
behaviours, in order, until one of them lets the planner make progress again.

Detection (each cycle, on what the simulator reports):

* **no progress**: over the last ``stuck_time_s`` the robot came no closer than
  ``progress_m`` to the goal than its best distance before that window *and* moved less than
  ``progress_m`` from where the window began;
* **no admissible motion**: ``no_admissible_cycles`` cycles in a row with status
  ``NO_ADMISSIBLE`` (the planner had to fall back to braking);
* **oscillation**: within the last ``oscillation_time_s`` the commanded turn rate changed sign
  at least ``oscillation_flips`` times (counting only turns above a tenth of the limit) while
  the robot moved less than ``oscillation_distance_m``.

Behaviours (the order of ``behaviours``; each later detection starts the next one, round
robin, as Nav2's recovery node does):

* ``rotate``: turn in place toward an open sector of a polar histogram of the known map and
  the sensed moving obstacles (probed up to ``open_range_m`` with the footprint plus its
  margin): of the sectors at least half as free as the freest one, the one nearest the
  planner's target (the freest alone is often the way the robot came); ends when facing it
  within ``rotate_tolerance_deg`` or after ``rotate_time_s``.
* ``backup``: reverse at no more than ``backup_speed_mps`` for at most ``backup_distance_m``
  (the only time a robot with ``v_min_mps = 0`` may reverse); ends early if reversing further
  would come closer to an obstacle than the footprint's margin.
* ``replan``: ask the planner for a new global path with another inflation (planners that
  have one: ``astar-dwa``, ``fuzzy-dwa``); the inflations of ``replan_inflations_m`` are tried
  in turn. A planner without a global path skips it.
* ``wait``: brake and stand still for ``wait_time_s`` (a moving obstacle may clear the way).

Every recovery command goes through the same contact check as a planner's samples
(:func:`fuzzydwa.planning.core.window.continuation_check`): a motion whose braking continuation
would touch an obstacle is never sent; the behaviour brakes instead and, when that persists,
ends. After a behaviour the planner drives again, with the detector's history cleared.
"""

from __future__ import annotations

import bisect
import dataclasses
import itertools
import logging
import math
from collections import deque
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import validate_finite
from fuzzydwa.errors import ConfigError, PlannerError
from fuzzydwa.fields import field_problem
from fuzzydwa.planning.core.base import (
    MODE_CODES,
    Decision,
    Observation,
    PlannerLayer,
    PlanStatus,
    Problem,
)
from fuzzydwa.planning.core.window import brake_command, continuation_check
from fuzzydwa.planning.parts.critics import passable_sectors, wrap_angle
from fuzzydwa.robot import planar_speed

__all__ = ["RecoveryConfig", "RecoveringPlanner", "RECOVERY_BEHAVIOURS", "MODE_CODES",
           "recovery_config", "with_recovery"]

log = logging.getLogger(__name__)

FloatArray = NDArray[np.float64]

RECOVERY_BEHAVIOURS = ("rotate", "backup", "replan", "wait")
"""Recovery behaviour names, in their default order."""

# MODE_CODES (the recorded code of each behaviour's Decision.mode) belongs to the Decision
# contract (fuzzydwa.planning.core.base); it is re-exported here, where the behaviours are.


@dataclass(frozen=True)
class RecoveryConfig:
    """When the robot counts as stuck and how it recovers (see the module docstring).

    Attributes:
        enabled: wrap the planner in the recovery layer (False: the bare algorithm).
        stuck_time_s: window of the no-progress test (s).
        progress_m: progress that counts inside that window (m).
        no_admissible_cycles: NO_ADMISSIBLE cycles in a row that count as stuck.
        oscillation_time_s, oscillation_flips, oscillation_distance_m: the oscillation test.
        behaviours: recovery behaviours in order (names of :data:`RECOVERY_BEHAVIOURS`).
        open_range_m: how far the rotate behaviour probes each sector (m).
        rotate_tolerance_deg: rotate ends within this angle of the open direction (deg).
        rotate_time_s: longest rotation (s).
        backup_speed_mps: largest reverse speed (m/s).
        backup_distance_m: longest reverse distance (m).
        backup_time_s: longest back-up (s).
        replan_inflations_m: extra A* inflations beyond the footprint the replan behaviour
            tries in turn (m).
        wait_time_s: how long the wait behaviour stands still (s).
        yield_range_m: while a sensed moving obstacle is this close to the footprint, the
            planner keeps control (m): the no-admissible detection is suspended and a rotate
            or back-up in progress hands back. Those behaviours are for static traps; among
            moving obstacles "nothing admissible" means that every motion meets one, and the
            planner's evasive fallback, not a turn in place, is the way out. 0 turns it off.
    """

    enabled: bool = True
    stuck_time_s: float = 6.0
    progress_m: float = 0.3
    no_admissible_cycles: int = 10
    oscillation_time_s: float = 4.0
    oscillation_flips: int = 6
    oscillation_distance_m: float = 0.3
    behaviours: tuple[str, ...] = RECOVERY_BEHAVIOURS
    open_range_m: float = 2.0
    rotate_tolerance_deg: float = 10.0
    rotate_time_s: float = 10.0
    backup_speed_mps: float = 0.15
    backup_distance_m: float = 0.3
    backup_time_s: float = 4.0
    replan_inflations_m: tuple[float, ...] = (0.3, 0.05)
    wait_time_s: float = 2.0
    yield_range_m: float = 2.0

    def __post_init__(self) -> None:
        validate_finite(self, "recovery", positive=(
            "stuck_time_s", "progress_m", "no_admissible_cycles", "oscillation_time_s",
            "oscillation_flips", "open_range_m", "rotate_time_s", "backup_time_s"),
            non_negative=("oscillation_distance_m", "rotate_tolerance_deg", "backup_speed_mps",
                          "backup_distance_m", "wait_time_s", "yield_range_m"))
        if not self.behaviours:
            raise PlannerError("behaviours must name at least one behaviour", "recovery")
        for b in self.behaviours:
            if b not in RECOVERY_BEHAVIOURS:
                raise PlannerError(f"unknown behaviour '{b}' (known: "
                                   f"{', '.join(RECOVERY_BEHAVIOURS)})", "recovery")
        for m in self.replan_inflations_m:
            if not math.isfinite(m) or m < 0:
                raise PlannerError(f"replan_inflations_m must be >= 0, got {m}", "recovery")


def recovery_config(value: RecoveryConfig | Mapping[str, Any] | bool | None) -> RecoveryConfig:
    """A :class:`RecoveryConfig` from a config, a mapping of its fields, a bool or None.

    ``None`` gives the defaults (enabled); ``False`` disables recovery.

    Raises:
        PlannerError: an unknown key (with the allowed ones) or an invalid value.
    """
    if value is None:
        return RecoveryConfig()
    if isinstance(value, RecoveryConfig):
        return value
    if isinstance(value, bool):
        return RecoveryConfig(enabled=value)
    if not isinstance(value, Mapping):
        raise PlannerError(f"must be a mapping of recovery settings (e.g. {{enabled: false}}), "
                           f"got {value!r}", "recovery")
    problem = field_problem(RecoveryConfig, value)  # unknown keys, a value of the wrong type
    if problem is not None:
        raise PlannerError(problem.message, "recovery")
    kwargs: dict[str, Any] = {
        key: tuple(v) if isinstance(v, Sequence) and not isinstance(v, str) else v
        for key, v in value.items()}
    try:
        return RecoveryConfig(**kwargs)
    except ConfigError as exc:
        raise PlannerError(exc.message, "recovery") from None
    except (TypeError, ValueError) as exc:
        raise PlannerError(str(exc), "recovery") from None


@dataclass
class _Sample:
    t: float
    x: float
    y: float
    goal_dist: float
    w_cmd: float


class RecoveringPlanner(PlannerLayer):
    """Any planner inside the stuck detector and the recovery behaviours (module docstring).

    The wrapped planner is asked every cycle, also while a behaviour drives, so its own state
    (sub-goal index, first-cycle weights, route) follows the robot. The layer offers the
    planner contract (:class:`~fuzzydwa.planning.core.base.PlannerLayer`: the wrapped planner's
    route, replanning, contact judgement and critics); anything else of the wrapped planner
    is ``inner``'s.

    Args:
        inner: the planner to wrap.
        config: detection and behaviour settings.
    """

    def __init__(self, inner: Any, config: RecoveryConfig) -> None:
        super().__init__(inner)
        self.config = config
        self._problem: Problem | None = None
        self._history: deque[_Sample] = deque()
        # the history's times and distances to the goal, in parallel
        self._times: deque[float] = deque()
        self._goal_dists: deque[float] = deque()
        # the history's turns (|w| above a tenth of the limit): times, running sign changes
        self._turn_times: deque[float] = deque()
        self._turn_cum: deque[int] = deque()
        self._turn_sign = 0.0
        self._turn_flips = 0
        self._monotone = True
        self._best_goal = math.inf
        self._na_streak = 0
        self._next = 0
        self._best_at_start = math.inf
        self._active: _Behaviour | None = None
        self.replans = 0
        self.recoveries = 0

    # -- the planner contract --------------------------------------------------------------
    def reset(self, problem: Problem) -> None:
        """Start an episode: the wrapped planner's reset, and a clear detector."""
        self.inner.reset(problem)
        self._problem = problem
        self._history.clear()
        self._times.clear()
        self._goal_dists.clear()
        self._turn_times.clear()
        self._turn_cum.clear()
        self._turn_sign = 0.0
        self._turn_flips = 0
        self._monotone = True
        self._best_goal = math.inf
        self._na_streak = 0
        self._next = 0
        self._best_at_start = math.inf
        self._active = None
        self.replans = 0
        self.recoveries = 0

    def plan(self, obs: Observation) -> Decision:
        """The wrapped planner's decision, or a recovery behaviour's command when stuck."""
        if self._problem is None:
            raise PlannerError("plan() called before reset()", self.name)
        decision: Decision = self.inner.plan(obs)
        gd = math.hypot(obs.goal_xy[0] - obs.pose[0], obs.goal_xy[1] - obs.pose[1])
        if gd < self._best_at_start - 2.0 * self.config.progress_m:
            self._next = 0  # real progress since the last recovery: start the order afresh
            self._best_at_start = math.inf
        self._record(obs, decision, gd)
        if self._moving_obstacle_near(obs):
            self._na_streak = 0
            if self._active is not None and self._active.name in ("rotate", "backup"):
                self._active = None
        if self._active is None:
            reason = self._stuck(obs)
            if reason:
                name = self.config.behaviours[self._next % len(self.config.behaviours)]
                self._next += 1
                self._best_at_start = min(self._best_at_start, gd)
                self._active = _BEHAVIOURS[name](self, obs, decision)
                self.recoveries += 1
                log.debug("t=%.1f stuck (%s): %s", obs.time_s, reason, name)
        if self._active is not None:
            step = self._active.step(obs, decision)
            if step is None:
                self._active = None
                self._clear_history()
            else:
                cmd, reverse = step
                return dataclasses.replace(decision, command=cmd, mode=self._active.name,
                                           reverse_mps=reverse)
        return decision

    # -- detection -------------------------------------------------------------------------
    def _record(self, obs: Observation, decision: Decision, goal_dist: float) -> None:
        self._na_streak = 0 if decision.status is PlanStatus.OK else self._na_streak + 1
        t = obs.time_s
        w_cmd = float(decision.command[1])
        if self._times and t < self._times[-1]:
            self._monotone = False
        self._history.append(_Sample(t, obs.pose[0], obs.pose[1], goal_dist, w_cmd))
        self._times.append(t)
        self._goal_dists.append(goal_dist)
        if abs(w_cmd) > 0.1 * self.problem.robot.w_max_radps:  # a turn the oscillation counts
            sign = math.copysign(1.0, w_cmd)
            if self._turn_sign and sign != self._turn_sign:
                self._turn_flips += 1
            self._turn_sign = sign
            self._turn_times.append(t)
            self._turn_cum.append(self._turn_flips)
        keep = max(self.config.stuck_time_s, self.config.oscillation_time_s)
        limit = t - keep - 1e-9
        if self._times[0] < limit:  # (in time order: the times' front is the history's)
            history, times = self._history, self._times
            while history and history[0].t < limit:
                old = history.popleft()
                times.popleft()
                self._goal_dists.popleft()
                self._best_goal = min(self._best_goal, old.goal_dist)
        turn_times = self._turn_times
        while turn_times and turn_times[0] < limit:
            turn_times.popleft()
            self._turn_cum.popleft()

    def _moving_obstacle_near(self, obs: Observation) -> bool:
        r = self.config.yield_range_m
        if r <= 0 or not len(obs.obstacles):
            return False
        c = obs.obstacles.clearance_at(float(obs.pose[0]), float(obs.pose[1]))
        return bool(c - self.problem.robot.radius_m < r)

    def _clear_history(self) -> None:
        for h in self._history:
            self._best_goal = min(self._best_goal, h.goal_dist)
        self._history.clear()
        self._times.clear()
        self._goal_dists.clear()
        self._turn_times.clear()
        self._turn_cum.clear()
        self._monotone = True
        self._na_streak = 0

    def _stuck(self, obs: Observation) -> str | None:
        c = self.config
        if self._na_streak >= c.no_admissible_cycles:
            return "no admissible motion"
        hist = self._history
        if not hist:
            return None
        if self._monotone:
            return self._stuck_in_order(obs)
        # Each test is two conditions; the distance moved (the costlier one) is worked out
        # only when the other holds.
        if hist[0].t <= obs.time_s - c.stuck_time_s + 1e-9:
            window = self._window(obs.time_s, c.stuck_time_s)
            first_t = window[0].t
            before = min([self._best_goal] + [h.goal_dist for h in hist if h.t < first_t])
            if not math.isfinite(before):
                before = window[0].goal_dist
            closer = before - min(h.goal_dist for h in window)
            if closer < c.progress_m and _moved(window) < c.progress_m:
                return "no progress"
        if hist[0].t <= obs.time_s - c.oscillation_time_s + 1e-9:
            window = self._window(obs.time_s, c.oscillation_time_s)
            w_min = 0.1 * self.problem.robot.w_max_radps
            signs = [math.copysign(1.0, h.w_cmd) for h in window if abs(h.w_cmd) > w_min]
            flips = sum(1 for a, b in zip(signs, signs[1:], strict=False) if a != b)
            if flips >= c.oscillation_flips and _moved(window) < c.oscillation_distance_m:
                return "oscillation"
        return None

    def _stuck_in_order(self, obs: Observation) -> str | None:
        """:meth:`_stuck` for a history in time order (always, in a simulation).

        The same tests on the same values: a window is then the history from the first sample
        at or after its start (found by bisection), the samples before it are those earlier
        than its first one, and the per-sample values come from parallel queues.
        """
        c = self.config
        times = self._times  # deques index in O(1) at both ends and bisect without a copy
        now = obs.time_s
        if times[0] <= now - c.stuck_time_s + 1e-9:
            start = bisect.bisect_left(times, now - c.stuck_time_s - 1e-9)
            dists = self._goal_dists
            before = min(self._best_goal, min(itertools.islice(dists, start))) if start \
                else self._best_goal
            if not math.isfinite(before):
                before = dists[start]
            closer = before - min(itertools.islice(dists, start, None))
            if closer < c.progress_m and \
                    _moved(itertools.islice(self._history, start, None)) < c.progress_m:
                return "no progress"
        if times[0] <= now - c.oscillation_time_s + 1e-9:
            limit = now - c.oscillation_time_s - 1e-9
            start = bisect.bisect_left(times, limit)
            # sign changes between the window's turns: the running count of changes at its
            # last turn less that at its first (which counts the change into the window)
            first = bisect.bisect_left(self._turn_times, limit)
            cum = self._turn_cum
            flips = cum[-1] - cum[first] if first < len(cum) else 0
            if flips >= c.oscillation_flips and \
                    _moved(itertools.islice(self._history, start, None)) \
                    < c.oscillation_distance_m:
                return "oscillation"
        return None

    def _window(self, now: float, span_s: float) -> list[_Sample]:
        """The history of the last ``span_s``."""
        limit = now - span_s - 1e-9
        return [h for h in self._history if h.t >= limit]

    # -- what the behaviours share ---------------------------------------------------------
    @property
    def problem(self) -> Problem:
        """The episode's problem."""
        assert self._problem is not None
        return self._problem

    def safe(self, obs: Observation, command: tuple[float, ...]) -> bool:
        """Whether ``command``'s braking continuation keeps out of contact.

        Judged by the wrapped planner's ``keeps_out_of_contact`` (the sampled planners: their
        own prediction and margins); where it has no judgement (None, the default), with the
        moving obstacles held.
        """
        judged = self.keeps_out_of_contact(obs, command)
        if judged is not None:
            return bool(judged)
        p = self.problem
        check = continuation_check(obs.pose, np.asarray([command], dtype=float),
                                   obs.known_grid.distance, obs.obstacles, p.robot, p.window,
                                   predict=False)
        return bool(check.clear(0.0)[0])

    def brake(self, obs: Observation, decision: Decision) -> tuple[float, ...]:
        """The arc-keeping brake, or the planner's own command when braking would touch.

        The planner's command is then an admissible sample or its least dangerous fallback.
        """
        p = self.problem
        cmd = brake_command(obs.velocity, p.robot, p.window)
        return cmd if self.safe(obs, cmd) else decision.command


def _moved(window: Iterable[_Sample]) -> float:
    """How far the robot got from where ``window`` began (m)."""
    it = iter(window)
    first = next(it)
    x0, y0 = first.x, first.y
    return max((math.hypot(h.x - x0, h.y - y0) for h in it), default=0.0)


class _Behaviour:
    """One recovery behaviour: a command per cycle until it is done (None)."""

    name = ""

    def __init__(self, layer: RecoveringPlanner, obs: Observation, decision: Decision) -> None:
        self.layer = layer
        self.t0 = obs.time_s
        self.start_xy = (obs.pose[0], obs.pose[1])

    def step(self, obs: Observation, decision: Decision
             ) -> tuple[tuple[float, ...], float] | None:
        raise NotImplementedError


def _stopped(obs: Observation) -> bool:
    return planar_speed(obs.velocity) < 1e-3


class _Rotate(_Behaviour):
    """Turn in place toward the most open sector (ties to the one nearest the target)."""

    name = "rotate"

    def __init__(self, layer: RecoveringPlanner, obs: Observation, decision: Decision) -> None:
        super().__init__(layer, obs, decision)
        c = layer.config
        p = layer.problem
        n = 36
        free = passable_sectors(obs.pose, obs.known_grid.distance, obs.obstacles, n_sectors=n,
                                range_m=c.open_range_m,
                                radius_m=p.robot.radius_m + p.robot.safety_margin_m,
                                step_m=max(obs.known_grid.resolution_m, 0.05))
        centres = -math.pi + (np.arange(n) + 0.5) * (2 * math.pi / n)
        tx, ty = decision.target_xy
        to_target = math.atan2(ty - obs.pose[1], tx - obs.pose[0])
        off = np.abs(wrap_angle(centres - to_target))
        # Open enough (at least half as free as the freest sector), and of those the one
        # nearest the target: the freest sector alone is often the way the robot came.
        best = np.flatnonzero(free >= 0.5 * free.max())
        self.heading = float(centres[best[np.argmin(off[best])]])

    def step(self, obs: Observation, decision: Decision
             ) -> tuple[tuple[float, ...], float] | None:
        layer = self.layer
        robot, window = layer.problem.robot, layer.problem.window
        if not _stopped(obs):
            return layer.brake(obs, decision), 0.0
        err = math.remainder(self.heading - obs.pose[2], 2 * math.pi)
        tol = math.radians(layer.config.rotate_tolerance_deg)
        timeout = obs.time_s - self.t0 >= layer.config.rotate_time_s
        if (abs(err) <= tol and abs(obs.velocity[1]) < 0.5 * robot.a_w_radps2 * window.dt_s) \
                or timeout:
            return None
        # Turn rate that can still stop at the heading: sqrt(2 a_w |err|), at most w_max.
        w = math.copysign(min(robot.w_max_radps, math.sqrt(2 * robot.a_w_radps2 * abs(err)),
                              abs(err) / window.dt_s), err)
        cmd = (0.0, w)
        if not layer.safe(obs, cmd):
            return None
        return cmd, 0.0


class _Backup(_Behaviour):
    """Reverse slowly and straight, a bounded distance, checked for contact every cycle."""

    name = "backup"

    def step(self, obs: Observation, decision: Decision
             ) -> tuple[tuple[float, ...], float] | None:
        layer = self.layer
        c = layer.config
        robot = layer.problem.robot
        if c.backup_speed_mps <= 0 or c.backup_distance_m <= 0:
            return None
        gone = math.hypot(obs.pose[0] - self.start_xy[0], obs.pose[1] - self.start_xy[1])
        timeout = obs.time_s - self.t0 >= c.backup_time_s
        if obs.velocity[0] > 1e-3:
            return layer.brake(obs, decision), 0.0
        # Stop within the distance left: |v| <= sqrt(2 a_v (left)).
        left = c.backup_distance_m - gone
        cmd: tuple[float, ...] = (
            -min(c.backup_speed_mps, math.sqrt(2 * robot.a_v_mps2 * max(left, 0.0))), 0.0)
        if left <= 0 or timeout or not layer.safe(obs, cmd):
            if _stopped(obs):
                return None
            cmd = layer.brake(obs, decision)
        return cmd, c.backup_speed_mps


class _Replan(_Behaviour):
    """A new global path with another inflation, for planners that follow one."""

    name = "replan"

    def __init__(self, layer: RecoveringPlanner, obs: Observation, decision: Decision) -> None:
        super().__init__(layer, obs, decision)
        self.done = False

    def step(self, obs: Observation, decision: Decision
             ) -> tuple[tuple[float, ...], float] | None:
        layer = self.layer
        # A planner offers the behaviour by saying it has a route (PlannerBase.can_replan)
        if self.done or not layer.can_replan or not layer.config.replan_inflations_m:
            return None
        margins = layer.config.replan_inflations_m
        for i in range(len(margins)):
            if layer.replan_route(obs, margins[(layer.replans + i) % len(margins)]):
                break
        layer.replans += 1
        self.done = True
        return layer.brake(obs, decision), 0.0


class _Wait(_Behaviour):
    """Brake and stand still for a while."""

    name = "wait"

    def step(self, obs: Observation, decision: Decision
             ) -> tuple[tuple[float, ...], float] | None:
        layer = self.layer
        if obs.time_s - self.t0 >= layer.config.wait_time_s and _stopped(obs):
            return None
        return layer.brake(obs, decision), 0.0


_BEHAVIOURS: Mapping[str, type[_Behaviour]] = MappingProxyType(
    {"rotate": _Rotate, "backup": _Backup, "replan": _Replan, "wait": _Wait})


def with_recovery(planner: Any, config: RecoveryConfig) -> Any:
    """``planner`` inside the recovery layer when ``config.enabled``, else ``planner`` itself."""
    return RecoveringPlanner(planner, config) if config.enabled else planner
