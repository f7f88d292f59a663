"""The sampled local planner: one loop that assembles a window, critics and two policies.

Every built-in planner is this loop with other parts (the presets ``dwa``, ``astar-dwa``,
``fuzzy-dwa`` in their modules); ``sampled`` builds one from named parts, e.g. in a scenario
file::

    planner: sampled
    planner_params:
      critics: [heading, {type: clearance}, {type: velocity, name: speed}]
      weighting: {type: fixed, weights: [0.6, 0.2, 0.2]}
      target: {type: route, rejoin: true}
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import RobotConfig, WindowConfig, validate_values
from fuzzydwa.errors import PlannerError
from fuzzydwa.planning.core.base import Decision, Observation, PlanStatus, Problem
from fuzzydwa.planning.core.parts import (
    CRITICS,
    PLANNERS,
    TARGETS,
    WEIGHTINGS,
    Critic,
    CriticHooks,
    Cycle,
    SampleScale,
    TargetPolicy,
    WeightPolicy,
    missing_members,
)
from fuzzydwa.planning.core.prediction import (
    Anticipation,
    ConstantVelocityPredictor,
    Predictor,
    build_predictor,
)
from fuzzydwa.planning.core.scoring import score
from fuzzydwa.planning.core.window import (
    RolloutBatch,
    command_tuple,
    continuation_check,
    evaluate_window,
    fallback_command,
)
from fuzzydwa.planning.fused.cycle import FusedCycle, fused_terms
from fuzzydwa.planning.parts.lanes import LaneMemory, lane_memory
from fuzzydwa.planning.parts.targeting import TargetingRoute

__all__ = ["SampledLocalPlanner", "sampled_planner", "build_part", "ROLLOUT_RECORD_POINTS",
           "ROLLOUT_RECORD_MAX", "record_rollouts"]

FloatArray = NDArray[np.float64]

ROLLOUT_RECORD_POINTS = 6
"""Points kept of each evaluated rollout when rollouts are recorded for the episode viewer
(evenly spaced steps, the last one the rollout's end point)."""
ROLLOUT_RECORD_MAX = 256
"""Samples kept per cycle when rollouts are recorded: a larger window (a fast robot's) keeps
this many, evenly spaced in sample order, the chosen one always among them."""


class SampledLocalPlanner(TargetingRoute):
    """Sample the window, let the critics score it under the policies' weights, pick the best.

    Args:
        name: the planner's name in records.
        robot, window: configs.
        critics: the critics, in the order their terms are recorded (names must differ).
        weighting: sets one weight per critic every cycle.
        targeting: says where to aim.
        predict_obstacles: advance moving obstacles along rollouts (False: held where they
            are, as classic DWA).
        prediction: how they are advanced when predicted: a predictor name
            (:data:`~fuzzydwa.planning.core.prediction.PREDICTORS`: ``constant-velocity``,
            ``history``), ``{type: name, **params}`` or a predictor.
        dynamic_margin_m: clearance kept from moving obstacles beyond the footprint (m).
        rest_horizon_s: with predicted moving obstacles, how long a sample's braking
            continuation must stay clear once stopped, beyond the rollout horizon (s; 0: the
            horizon alone); see :func:`~fuzzydwa.planning.core.window.continuation_check`.
        record_rollouts: attach every evaluated sample (thinned path, score) to each
            :class:`Decision` (``Decision.rollouts``, for the episode viewer); off by default.
        lanes: remember where moving obstacles have been and rank samples whose rollout ends
            there lower (:mod:`fuzzydwa.planning.parts.lanes`); None, off. The lane memory is the
            first of the planner's sample scales, and what its route detours keep clear of.
        scales: further sample scales (:class:`~fuzzydwa.planning.core.parts.SampleScale`): each
            one's factor of a sample's end point multiplies the window's safety-margin factor,
            in order.
        lane_detour_ratio: with lanes and a target policy that has a route: when the route
            ahead crosses a lane, take a route around the lanes that is at most this many times
            as long as the rest of the route in use, plus a metre (0: never; see
            :meth:`RouteTarget.detour <fuzzydwa.planning.parts.targeting.RouteTarget.detour>`).
            Looked for every ``lane_detour_every_s``, when the robot has waited at one place as
            long as the lanes' patience, and first in the recovery layer's ``replan``.
        lane_detour_every_s: how often the route is checked against the lanes (s).
        lane_detour_ahead_s: the detour also keeps clear of each sensed moving obstacle's
            straight way ahead for this long at its velocity (s).
        anticipation: rank samples whose straight way on from the rollout's end meets a
            predicted moving obstacle soon lower
            (:class:`~fuzzydwa.planning.core.prediction.Anticipation`); None, off.

    When every critic has a compiled term (the built-in ones do) the cycle runs fused
    (:mod:`fuzzydwa.planning.fused.cycle`): the same decision, computed in two compiled calls.
    ``fuse = False`` (an attribute) runs the named parts every cycle instead; so do a critic
    without a kernel (the planner warns once, naming it: that path is several times slower)
    and ``record_rollouts``.

    Every part must fulfil its contract (:class:`~fuzzydwa.planning.core.parts.Critic`,
    :class:`~fuzzydwa.planning.core.parts.WeightPolicy`,
    :class:`~fuzzydwa.planning.core.parts.TargetPolicy`, ``SampleScale``), optional members
    included (their base classes in :mod:`fuzzydwa.planning.core.parts` hold the defaults); a part
    that lacks one is refused when the planner is assembled. Each episode resets every part;
    each cycle ends with every critic's ``debrief`` of the decision.
    """

    def __init__(self, *, name: str, robot: RobotConfig, window: WindowConfig,
                 critics: Sequence[Critic], weighting: WeightPolicy, targeting: TargetPolicy,
                 predict_obstacles: bool = False, dynamic_margin_m: float = 0.0,
                 record_rollouts: bool = False,
                 prediction: str | Mapping[str, Any] | Predictor = "constant-velocity",
                 rest_horizon_s: float = 0.0, lanes: LaneMemory | None = None,
                 lane_detour_ratio: float = 0.0, lane_detour_every_s: float = 2.0,
                 lane_detour_ahead_s: float = 0.0, scales: Sequence[SampleScale] = (),
                 anticipation: Anticipation | None = None) -> None:
        if not isinstance(robot, RobotConfig) or not isinstance(window, WindowConfig):
            raise PlannerError("robot and window must be RobotConfig and WindowConfig", name)
        self.name = name
        self.robot = robot
        self.window = window
        self.critics = tuple(critics)
        if not self.critics:
            raise PlannerError("a planner needs at least one critic", name)
        for i, c in enumerate(self.critics):
            _fulfils(c, Critic, f"critic {i}", "derive it from "
                     "fuzzydwa.planning.core.parts.CriticHooks or "
                     "fuzzydwa.planning.parts.critics.CriticBase", name)
        self.critic_names = tuple(c.name for c in self.critics)
        self.term_names = self.critic_names
        if len(set(self.critic_names)) != len(self.critic_names):
            raise PlannerError(f"critic names must differ, got {list(self.critic_names)}", name)
        _fulfils(weighting, WeightPolicy, "weighting",
                 "derive it from fuzzydwa.planning.core.parts.WeightPolicyBase", name)
        _fulfils(targeting, TargetPolicy, "target",
                 "derive it from fuzzydwa.planning.core.parts.TargetPolicyBase", name)
        self.weighting = weighting
        weighting.bind(self.critic_names)
        self.targeting = targeting
        self.predict_obstacles = bool(predict_obstacles)
        self.predictor = build_predictor(
            dict(prediction) if isinstance(prediction, Mapping) else prediction,
            f"{name}: prediction")
        validate_values({"dynamic_margin_m": dynamic_margin_m, "rest_horizon_s": rest_horizon_s},
                        name, non_negative=("dynamic_margin_m", "rest_horizon_s"))
        self.dynamic_margin_m = float(dynamic_margin_m)
        self.rest_horizon_s = float(rest_horizon_s)
        self.record_rollouts = bool(record_rollouts)
        self.lanes = lanes
        for i, sc in enumerate(scales):
            _fulfils(sc, SampleScale, f"scale {i}", "see fuzzydwa.planning.core.parts.SampleScale",
                     name)
        self.scales: tuple[SampleScale, ...] = ((lanes,) if lanes is not None else ()) \
            + tuple(scales)
        # the critics that learn from decisions (the hook's default learns nothing)
        self._debriefed = tuple(c for c in self.critics
                                if type(c).debrief is not CriticHooks.debrief)
        self._warned_slow = False
        validate_values({"lane_detour_ratio": lane_detour_ratio,
                         "lane_detour_every_s": lane_detour_every_s,
                         "lane_detour_ahead_s": lane_detour_ahead_s}, name,
                        positive=("lane_detour_every_s",),
                        non_negative=("lane_detour_ratio", "lane_detour_ahead_s"))
        self.lane_detour_ratio = float(lane_detour_ratio)
        self.lane_detour_every_s = float(lane_detour_every_s)
        self.lane_detour_ahead_s = float(lane_detour_ahead_s)
        self.detours = 0
        self._detour_checked_s = 0.0
        self.anticipation = anticipation
        self.fuse = True
        self._problem: Problem | None = None
        self._fused: FusedCycle | None = None
        self._fused_key: tuple[Any, ...] = ()

    def critic(self, name: str) -> Critic:
        """The critic named ``name``."""
        for c in self.critics:
            if c.name == name:
                return c
        raise PlannerError(f"no critic '{name}' (critics: {', '.join(self.critic_names)})",
                           self.name)

    def reset(self, problem: Problem) -> None:
        """Start an episode: every part resets (the policies: a route is planned)."""
        self._problem = problem
        self.targeting.reset(problem)
        self.weighting.reset(problem)
        for c in self.critics:
            c.reset(problem)
        self.predictor.reset()
        for sc in self.scales:
            sc.reset(problem)
        self.detours = 0
        self._detour_checked_s = 0.0

    @property
    def prediction(self) -> bool | Predictor:
        """What the window checks are given to advance moving obstacles (``predict``)."""
        if not self.predict_obstacles:
            return False
        return True if isinstance(self.predictor, ConstantVelocityPredictor) else self.predictor

    @property
    def problem(self) -> Problem:
        """The current episode's problem (after :meth:`reset`)."""
        if self._problem is None:
            raise PlannerError("plan() called before reset()", self.name)
        return self._problem

    def replan_route(self, obs: Observation, margin_m: float) -> bool:
        """Replan the route with A* inflated by radius + ``margin_m``.

        The recovery layer's ``replan`` behaviour; False for a target policy without a route.
        """
        if not self.can_replan:
            return False
        if self._detour(obs):
            # Around the lanes first (a detour is only taken when the route ahead crosses
            # one); a route back across them is what the robot was stuck on.
            self.detours += 1
            return True
        return super().replan_route(obs, margin_m)

    def _detour_due(self, obs: Observation, lanes: LaneMemory) -> bool:
        """Whether to look for a route around the lanes this cycle (see ``lane_detour_*``)."""
        if self.lane_detour_ratio <= 0:
            return False
        periodic = obs.time_s - self._detour_checked_s >= self.lane_detour_every_s - 1e-9
        if periodic:
            self._detour_checked_s = obs.time_s
        waited = lanes.detour_due(lanes.patience_s)
        if waited:  # once per waiting place, whether or not the periodic check is due too
            lanes.mark_detour_tried()
        return waited or periodic

    def _detour(self, obs: Observation) -> bool:
        """A route around the lanes from here, taken when the route ahead crosses one."""
        if self.lanes is None or self.lane_detour_ratio <= 0:
            return False
        return bool(self.targeting.detour(obs, self.lanes, self.lane_detour_ratio,
                                          self.lane_detour_ahead_s))

    def plan(self, obs: Observation) -> Decision:
        """Sample the window, score every admissible rollout, return the best command."""
        _ = self.problem
        if self.predict_obstacles:
            self.predictor.observe(obs.time_s, obs.obstacles, obs.obstacle_covariance)
        scales = self.scales
        for sc in scales:
            sc.update(obs)
        lanes = self.lanes
        if lanes is not None and self._detour_due(obs, lanes) and self._detour(obs):
            self.detours += 1
        fused = self._fused_cycle() if self.fuse and not self.record_rollouts else None
        if fused is None:
            batch = self._batch(obs)
        target = self.targeting.target(obs)
        by_name, info = self.weighting.weights(obs, target, self.critic_names)
        weights = tuple([float(by_name[n]) for n in self.critic_names])
        anticipate = self._anticipate(obs)
        if fused is not None:
            decision = fused.run(obs, target, weights, info, self.critic_names, scales=scales,
                                 anticipate=anticipate)
            if decision is not None:
                for c in self._debriefed:
                    c.debrief(decision)
                return decision
            # Cycles the fused path hands back (the fallback): the parts, from scratch.
            batch = self._batch(obs)
        decision = self._decide(obs, batch, target, weights, info, anticipate)
        for c in self._debriefed:
            c.debrief(decision)
        return decision

    def _decide(self, obs: Observation, batch: RolloutBatch, target: tuple[float, float],
                weights: tuple[float, ...], info: Mapping[str, float],
                anticipate: Callable[[FloatArray, FloatArray], FloatArray | None] | None = None
                ) -> Decision:
        """The cycle's decision by the named parts.

        The critics, the scales, the anticipation (``anticipate``), the scoring.
        """
        cycle = Cycle(obs, batch, target, self.robot, self.window)
        for c in self.critics:
            c.prepare(cycle)
        terms = {c.name: c.score(cycle) for c in self.critics}
        admissible = batch.admissible
        rejected = dict(batch.rejected)
        for c in self.critics:
            mask = c.reject(cycle)
            if mask is not None:
                newly = admissible & np.asarray(mask, dtype=bool)
                if newly.any():
                    rejected[c.name] = rejected.get(c.name, 0) + int(newly.sum())
                    admissible = admissible & ~newly
        scale = batch.margin_factor  # the window's own scale, then the planner's, in order
        for sc in self.scales:
            f = sc.factor(batch.rollouts[:, -1, 0], batch.rollouts[:, -1, 1],
                          self.robot.radius_m)
            if f is not None:
                scale = scale * f
        ahead = None if anticipate is None else anticipate(batch.rollouts[:, -1, :3],
                                                           batch.commands[:, 0])
        if ahead is not None:
            scale = scale * ahead
        best, total, breakdown = score(terms, weights, admissible, scale)
        # Episode viewer: the evaluated samples, only on request.
        rollouts = _thinned_rollouts(batch.rollouts, total) if self.record_rollouts else None
        if best < 0:
            return Decision(fallback_command(batch), PlanStatus.NO_ADMISSIBLE, target, weights,
                            (), len(batch), 0, rejected, -1, info,
                            weight_names=self.critic_names, rollouts=rollouts)
        return Decision(command_tuple(batch.commands[best]), PlanStatus.OK, target, weights,
                        breakdown, len(batch), int(admissible.sum()), rejected, best, info,
                        weight_names=self.critic_names, rollouts=rollouts)

    def _anticipate(self, obs: Observation
                    ) -> Callable[[FloatArray, FloatArray], FloatArray | None] | None:
        """This cycle's anticipation factor of end poses and speeds, or None (off)."""
        ant = self.anticipation
        if ant is None or not self.predict_obstacles or not len(obs.obstacles):
            return None
        rollout_s = self.window.steps * self.window.dt_s
        radius = self.robot.radius_m

        def factor(end: FloatArray, speed: FloatArray) -> FloatArray | None:
            return ant.factor(end, speed, rollout_s, obs.obstacles, self.predictor, radius)

        return factor

    def keeps_out_of_contact(self, obs: Observation, command: tuple[float, ...]) -> bool:
        """Whether ``command``'s braking continuation keeps out of contact.

        Judged as this planner judges its samples (its prediction, dynamic margin and rest
        horizon); the recovery layer checks every command of its behaviours with it.
        """
        check = continuation_check(obs.pose, np.asarray([command], dtype=float),
                                   obs.known_grid.distance, obs.obstacles, self.robot,
                                   self.window, predict=self.prediction,
                                   dynamic_margin_m=self.dynamic_margin_m,
                                   rest_horizon_s=self.rest_horizon_s)
        return bool(check.clear(0.0)[0])

    def _batch(self, obs: Observation) -> RolloutBatch:
        """The window evaluated by the parts' path (:func:`evaluate_window`)."""
        return evaluate_window(obs.pose, obs.velocity, obs.known_grid.distance, obs.obstacles,
                               self.robot, self.window, predict=self.prediction,
                               dynamic_margin_m=self.dynamic_margin_m,
                               rest_horizon_s=self.rest_horizon_s)

    def _fused_cycle(self) -> FusedCycle | None:
        """The fused cycle of these parts, or None when a critic has no compiled term."""
        key = self._fused_key
        prediction = self.prediction
        if not key or key[0] is not self.robot or key[1] is not self.window \
                or key[2] is not self.critics or key[3] is not prediction \
                or key[4] != self.dynamic_margin_m or key[5] != self.rest_horizon_s:
            key = (self.robot, self.window, self.critics, prediction, self.dynamic_margin_m,
                   self.rest_horizon_s)
            terms = fused_terms(self.critics)
            if terms is None and not self._warned_slow:
                self._warned_slow = True
                slow = [c.name for c in self.critics if fused_terms((c,)) is None]
                warnings.warn(f"planner '{self.name}': critic(s) {', '.join(slow)} have no "
                              f"compiled term (fused_term), so every cycle runs the named "
                              f"parts, several times slower than the fused cycle",
                              RuntimeWarning, stacklevel=4)
            self._fused = None if terms is None else FusedCycle(
                self.robot, self.window, terms, predict=prediction,
                dynamic_margin_m=self.dynamic_margin_m, rest_horizon_s=self.rest_horizon_s)
            self._fused_key = key
        return self._fused


def _fulfils(part: object, contract: type, what: str, hint: str, where: str) -> None:
    """Refuse ``part`` unless it has every member of ``contract`` (optional ones included)."""
    missing = missing_members(part, contract)
    if missing:
        raise PlannerError(f"{what} ({type(part).__name__}) lacks {', '.join(missing)} of the "
                           f"{contract.__name__} contract; {hint}", where)


# --- Episode viewer: recording the evaluated rollouts (off unless asked for) ----------------

def _thinned_rollouts(rollouts: FloatArray, total: FloatArray
                      ) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """``(paths (B, K, 2), scores (B,))`` as float32; NaN scores where not admissible.

    At most :data:`ROLLOUT_RECORD_MAX` samples, the best-scoring one always among them.
    """
    b, t = rollouts.shape[:2]
    k = min(t, ROLLOUT_RECORD_POINTS)
    steps = np.ceil(np.arange(1, k + 1) * t / k).astype(np.int64) - 1
    rows = np.arange(b)
    if b > ROLLOUT_RECORD_MAX:
        rows = np.unique(np.round(np.linspace(0, b - 1, ROLLOUT_RECORD_MAX - 1)).astype(np.int64))
        if np.isfinite(total).any():
            rows = np.union1d(rows, [int(np.argmax(total))])
    paths = np.ascontiguousarray(rollouts[rows][:, steps, :2], dtype=np.float32)
    sel = total[rows]
    scores = np.where(np.isfinite(sel), sel, np.nan).astype(np.float32)
    return paths, scores


def record_rollouts(planner: Any, enabled: bool = True) -> int:
    """Turn rollout recording on (or off) in ``planner`` and the planners it wraps.

    Follows ``inner`` (the recovery layer, :mod:`fuzzydwa.planning.wrappers.recovery`) down to every
    :class:`SampledLocalPlanner`; returns how many were set (0: the planner records nothing).
    """
    n = 0
    seen: set[int] = set()
    p = planner
    while p is not None and id(p) not in seen:
        seen.add(id(p))
        if isinstance(p, SampledLocalPlanner):
            p.record_rollouts = bool(enabled)
            n += 1
        p = p.__dict__.get("inner") if hasattr(p, "__dict__") else None
    return n


def build_part(registry: Any, spec: str | Mapping[str, Any], where: str, *,
               robot: RobotConfig, window: WindowConfig) -> Any:
    """A part from ``"name"`` or ``{type: name, **params}`` (an already built part passes)."""
    if isinstance(spec, str):
        return registry.build(spec, {}, where=where, robot=robot, window=window)
    if isinstance(spec, Mapping):
        params = dict(spec)
        kind = params.pop("type", None)
        if not isinstance(kind, str):
            raise PlannerError(f"needs 'type' (one of: {', '.join(registry.names())})", where)
        return registry.build(kind, params, where=where, robot=robot, window=window)
    return spec


_FOX: Mapping[str, Any] = {"type": "fixed", "weights": (0.8, 0.1, 0.1)}


@PLANNERS.register("sampled")
def sampled_planner(*, robot: RobotConfig, window: WindowConfig,
                    critics: Sequence[str | Mapping[str, Any]] = ("heading", "clearance",
                                                                  "velocity"),
                    weighting: str | Mapping[str, Any] | None = None,
                    weights: Sequence[float] | Mapping[str, float] | None = None,
                    target: str | Mapping[str, Any] = "goal", predict_obstacles: bool = False,
                    dynamic_margin_m: float = 0.0, name: str = "sampled",
                    prediction: str | Mapping[str, Any] = "constant-velocity",
                    rest_horizon_s: float = 0.0, lane_penalty: float = 0.0,
                    lane_gap_m: float = 0.5, lane_patience_s: float = math.inf
                    ) -> SampledLocalPlanner:
    """A planner assembled from registered parts.

    The defaults are classic DWA's parts (Fox et al.'s three critics and weights, aiming at
    the goal).

    Args:
        robot: robot limits and footprint.
        window: sampling settings.
        critics: each a critic name or ``{type: name, name: label, **params}``.
        weighting: a weight policy name or ``{type: fixed, weights: [...]}`` /
            ``{type: fuzzy, ...}`` (default: fixed, Fox et al.'s 0.8, 0.1, 0.1).
        weights: shorthand for ``weighting: {type: fixed, weights: ...}``.
        target: ``goal`` or ``{type: route, ...}``.
        predict_obstacles: advance moving obstacles along rollouts.
        dynamic_margin_m: clearance kept from moving obstacles beyond the footprint (m).
        name: the planner's name in records.
        prediction: how predicted obstacles move (``constant-velocity``, ``history`` or
            ``{type: history, **params}``).
        rest_horizon_s: how long a stop must stay clear of predicted obstacles (s).
        lane_penalty: the largest share of a sample's score taken for a rollout that ends
            where a moving obstacle has been (:mod:`fuzzydwa.planning.parts.lanes`; 0, off).
        lane_gap_m: the penalty starts once the end point comes this close to such a place
            (m).
        lane_patience_s: how long the robot may stay within 0.3 m of one place at a lane
            before the penalty fades (s; :class:`LaneMemory`; ``inf``, never: off here by
            default).
    """
    if isinstance(critics, str | Mapping) or not isinstance(critics, Sequence):
        raise PlannerError("critics must be a list of critic names or {type: ...} entries",
                           "sampled")
    if weights is not None:
        if weighting is not None:
            raise PlannerError("give either weights or weighting, not both", "sampled")
        weighting = {"type": "fixed", "weights": weights}
    parts = [build_part(CRITICS, c, f"critics.{i}", robot=robot, window=window)
             for i, c in enumerate(critics)]
    return SampledLocalPlanner(
        name=name, robot=robot, window=window, critics=parts,
        weighting=build_part(WEIGHTINGS, weighting if weighting is not None else _FOX,
                             "weighting", robot=robot, window=window),
        targeting=build_part(TARGETS, target, "target", robot=robot, window=window),
        predict_obstacles=predict_obstacles, dynamic_margin_m=dynamic_margin_m,
        prediction=prediction, rest_horizon_s=rest_horizon_s,
        lanes=lane_memory(lane_penalty, lane_gap_m, name, lane_patience_s))
