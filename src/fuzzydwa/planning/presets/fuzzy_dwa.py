"""Fuzzy DWA: the paper's method (Sun et al. 2023, sections 3.2 and 3.3).

* Weights ``(alpha, beta, gamma)`` come every cycle from the Mamdani controller of
  :mod:`fuzzydwa.fuzzy` (inputs: distance to the current target, distance to the nearest sensed
  obstacle); the initial weights (0.08, 0.2, 0.1) apply before the first fuzzy evaluation and
  gamma is capped at 0.3 (Table 2).
* Improved terms: heading restricted to the passable area, ``Dist = a Dist_obstacle + b
  Dist_goal`` and ``NewVelocity = m Velocity + n ΔVelocity``
  (:mod:`fuzzydwa.planning.parts.critics`).
* Moving obstacles predicted along each rollout at their sensed velocity (the paper's), except,
  by default, an obstacle whose own track shows it repeating a motion
  (:mod:`fuzzydwa.planning.core.prediction`, ``prediction: constant-velocity`` for the paper's
  alone); a stop among predicted obstacles must stay clear for ``rest_horizon_s`` (6 s) beyond the
  horizon (beyond the paper, ``rest_horizon_s: 0`` gives its check).
* Key sub-goals from A*, replanning, and position adjustment back onto the global path.

Each part of ``Dist`` and ``NewVelocity`` is first scaled to [0, 1] by its known range (the
clearance cap, the longest possible progress, the largest closing speed), so ``a, b, m, n`` mix
comparable quantities; the sum is then normalised over samples like every other term.
"""

from __future__ import annotations

import inspect
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fuzzydwa.config import RobotConfig, WindowConfig, read_yaml, validate_finite
from fuzzydwa.errors import ConfigError, PlannerError
from fuzzydwa.fields import Problem, field_problem, param_problem
from fuzzydwa.fuzzy import FuzzyWeightController
from fuzzydwa.planning.core.parts import PLANNERS
from fuzzydwa.planning.core.prediction import anticipation
from fuzzydwa.planning.parts.critics import DistCritic, NewVelocityCritic, PassableHeadingCritic
from fuzzydwa.planning.parts.lanes import lane_memory
from fuzzydwa.planning.parts.targeting import RouteTarget
from fuzzydwa.planning.parts.weighting import FuzzyWeights
from fuzzydwa.planning.presets.dwa import validate_weights
from fuzzydwa.planning.presets.local import SampledLocalPlanner
from fuzzydwa.planning.presets.settings import PRESETS, Preset, paper_params
from fuzzydwa.registry import suggest

__all__ = ["fuzzy_dwa_planner", "fuzzy_dwa_paper_planner", "fuzzy_dwa_crowd_planner",
           "improved_terms", "ImprovedTerms", "PAPER_MAX_GAMMA", "PLANNER_SETTINGS",
           "load_controller"]

PAPER_MAX_GAMMA = 0.3
"""The paper's cap on the velocity weight gamma (Table 2)."""

# The additions' values below were chosen on development campaigns, not the acceptance ones;
# each sweep's numbers are in docs/design.md ("Safety"), and each key's provenance, unit and
# range in fuzzydwa.planning.presets.settings (``fuzzydwa planners --params fuzzy-dwa``).

REST_HORIZON_S = 6.0
"""How long, once stopped, a braking continuation must stay clear of predicted moving obstacles
beyond the horizon (s; ``examples/campaigns/dynamic-dev.yaml``)."""

LANE_PENALTY = 0.5
"""The largest share of a sample's score taken for a rollout ending where a moving obstacle has
been (:mod:`fuzzydwa.planning.parts.lanes`)."""

LANE_GAP_M = 0.75
"""How close (m) a rollout's end comes to a lane before the penalty starts
(:class:`~fuzzydwa.planning.parts.lanes.LaneMemory`'s ``gap_m``;
``examples/campaigns/lane-gap.yaml``)."""

LANE_PATIENCE_S = 5.0
"""After this long within 0.3 m of one place the lane penalty fades out over as long (s)."""

LANE_DETOUR_RATIO = 1.5
"""How much longer (times the rest of the route, plus a metre) a route around the lanes may be
to be taken (:meth:`RouteTarget.detour <fuzzydwa.planning.parts.targeting.RouteTarget.detour>`)."""

LANE_DETOUR_EVERY_S = 2.0
"""How often (s) the route ahead is checked against the lanes."""

LANE_DETOUR_AHEAD_S = 4.5
"""How long (s) a detour also keeps clear of each sensed moving obstacle's straight way ahead."""

PLANNER_SETTINGS: tuple[str, ...] = ("max_gamma", "terms")
"""Keys a controller file's optional ``planner:`` section may hold (see :func:`load_controller`)."""


@dataclass(frozen=True)
class ImprovedTerms:
    """Constants of the improved evaluation terms (the paper leaves them open).

    Attributes:
        a, b: weights of obstacle clearance and sub-goal progress inside ``Dist``.
        m, n: weights of speed and ΔVelocity inside ``NewVelocity``.
        sectors: sectors of the passable-area histogram.
        passable_range_m: how far each sector is probed for obstacles (m).
        blocked_floor: heading factor left to a fully blocked sector.
        dynamic_range_m: a moving obstacle closer than this engages ΔVelocity (m).
        velocity_step: rollout step whose heading gives the robot's velocity direction.
    """

    a: float = 1.0
    b: float = 1.0
    m: float = 1.0
    n: float = 1.0
    sectors: int = 36
    passable_range_m: float = 2.0
    blocked_floor: float = 0.2
    dynamic_range_m: float = 3.0
    velocity_step: int = 10

    def __post_init__(self) -> None:
        validate_finite(self, "fuzzy-dwa terms", positive=("sectors", "passable_range_m",
                                                           "dynamic_range_m"),
                        non_negative=("a", "b", "m", "n", "blocked_floor", "velocity_step"))
        if self.blocked_floor > 1:
            raise PlannerError(f"blocked_floor must be in [0, 1], got {self.blocked_floor}",
                               "fuzzy-dwa")


def load_controller(source: Mapping[str, Any] | str | Path
                    ) -> tuple[FuzzyWeightController, dict[str, Any]]:
    """A controller and its file's ``planner:`` settings, from a YAML path or its content.

    The controller schema is :mod:`fuzzydwa.fuzzy`'s; the optional top-level section
    ``planner: {max_gamma: 0.42, terms: {a: 1.3, ...}}`` holds fuzzy-dwa settings tuned together
    with the rule base (``fuzzydwa tune`` writes it). Its keys are :data:`PLANNER_SETTINGS`.

    Raises:
        ConfigError: unreadable file, bad YAML, an invalid controller or ``planner`` section.
    """
    if isinstance(source, Mapping):
        data: Any = source
        where = "controller"
    else:
        where = str(Path(source))
        data = read_yaml(source)
    controller = FuzzyWeightController.from_dict(data, where=where)
    section = data.get("planner") or {}
    if not isinstance(section, Mapping):
        raise ConfigError(f"must be a mapping with keys {', '.join(PLANNER_SETTINGS)}",
                          f"{where}.planner")
    for key in section:
        if key not in PLANNER_SETTINGS:
            raise ConfigError(f"unknown key {key!r} (allowed: {', '.join(PLANNER_SETTINGS)})"
                              f"{suggest(str(key), PLANNER_SETTINGS)}", f"{where}.planner")
    problem = param_problem(fuzzy_dwa_planner, section)
    if problem is None and isinstance(section.get("terms"), Mapping):
        problem = field_problem(ImprovedTerms, section["terms"])
        if problem is not None:
            problem = Problem(problem.key, f"terms: {problem.message}")
    if problem is not None:
        raise ConfigError(problem.message, f"{where}.planner")
    return controller, dict(section)


@PLANNERS.register("fuzzy-dwa")
def fuzzy_dwa_planner(*, robot: RobotConfig, window: WindowConfig,
                      controller: FuzzyWeightController | Mapping[str, Any] | str | Path | None
                      = None,
                      initial_weights: Sequence[float] = (0.08, 0.2, 0.1),
                      max_gamma: float | None = None,
                      terms: ImprovedTerms | Mapping[str, Any] | None = None,
                      predict_obstacles: bool = True, rejoin: bool = True,
                      rejoin_threshold_m: float = 0.3, lookahead_m: float = 2.0,
                      replan: bool = True, inflation_margin_m: float = 0.15,
                      line_of_sight: bool = True,
                      prediction: str | Mapping[str, Any] = "history",
                      rest_horizon_s: float = REST_HORIZON_S,
                      lane_penalty: float = LANE_PENALTY, lane_gap_m: float = LANE_GAP_M,
                      lane_patience_s: float = LANE_PATIENCE_S,
                      lane_detour_ratio: float = LANE_DETOUR_RATIO,
                      lane_detour_every_s: float = LANE_DETOUR_EVERY_S,
                      lane_detour_ahead_s: float = LANE_DETOUR_AHEAD_S,
                      anticipation_s: float = 0.0, anticipation_penalty: float = 1.0,
                      anticipation_growth_mps: float = 0.1) -> SampledLocalPlanner:
    """The paper's fuzzy dynamic window planner.

    Args:
        robot: robot limits and footprint.
        window: sampling settings (R1 sets the margin kept from moving obstacles).
        controller: a :class:`FuzzyWeightController`, a path to its YAML, the YAML's content
            as a mapping, or None for the paper's (Table 1, default membership functions). A
            file or mapping may carry a ``planner:`` section (``max_gamma``, ``terms``; what
            ``fuzzydwa tune`` writes), used where this planner's own parameters leave them unset.
        initial_weights: weights before the first fuzzy evaluation (Table 2: 0.08, 0.2, 0.1).
        max_gamma: cap on the velocity weight (default: the controller file's, else Table 2's
            0.3).
        terms: constants of the improved terms, as :class:`ImprovedTerms` or a mapping
            (default: the controller file's, else :class:`ImprovedTerms`'s defaults).
        predict_obstacles: advance moving obstacles along rollouts (on).
        rejoin: position adjustment back onto the global path (on).
        rejoin_threshold_m: lateral offset beyond which the robot aims back at the path (m).
        lookahead_m: how far ahead of its projection it aims when rejoining (m); see
            :class:`~fuzzydwa.planning.route.following.FollowerConfig`.
        replan: replan A* when newly seen static obstacles block the path ahead.
        inflation_margin_m: A* keeps this far beyond the footprint from known obstacles.
        line_of_sight: aim only at route points the footprint reaches in a straight line
            (:class:`~fuzzydwa.planning.route.following.FollowerConfig`).
        prediction: how predicted obstacles move (:mod:`fuzzydwa.planning.core.prediction`):
            ``history`` (default; beyond the paper) is the paper's constant velocity except
            for an obstacle whose own track shows it repeating a motion (a shuttle reversing
            where it reversed before); ``constant-velocity`` is the paper's prediction alone.
        rest_horizon_s: how long, once stopped, a sample's braking continuation must stay clear
            of the predicted moving obstacles beyond the 3 s horizon (s; beyond the paper, 0
            for the paper's check alone).
        lane_penalty: the largest share of a sample's score taken for a rollout that ends
            where a sensed moving obstacle has been (beyond the paper; 0 for none): obstacles
            come back along the ways they used (:mod:`fuzzydwa.planning.parts.lanes`).
        lane_gap_m: the penalty starts once the end point comes this close to such a place
            (m).
        lane_patience_s: once the robot has stayed within 0.3 m of one place this long, the
            lane penalty fades out over as long again, so the robot crosses a lane it has been
            held at (s; ``inf``: never).
        lane_detour_ratio: when the route's next 5 m cross a lane, take a route around
            every remembered lane (and the sensed obstacles' way ahead) if it is at most this
            many times as long as the rest of the route, plus a metre (beyond the paper; 0:
            never). Checked every ``lane_detour_every_s``, when the patience runs out, and
            first when the recovery layer replans.
        lane_detour_every_s: how often the route is checked against the lanes (s).
        lane_detour_ahead_s: a detour keeps clear of each sensed moving obstacle's straight
            way ahead for this long (s).
        anticipation_s: rank samples lower whose straight way on from the rollout's end meets
            a predicted moving obstacle within this long from now (s; beyond the paper, 0:
            off; :class:`~fuzzydwa.planning.core.prediction.Anticipation`). The crowd presets'
            setting: people who do not see the robot walk through wherever it stands.
        anticipation_penalty: the largest share of a sample's score taken for a way on that
            meets one right after the rollout.
        anticipation_growth_mps: how fast each predicted obstacle's disc grows with time
            for that check (m/s), the prediction's uncertainty.

    Every key's unit, range and provenance (paper, reading or addition):
    :mod:`fuzzydwa.planning.presets.settings` (``fuzzydwa planners --params fuzzy-dwa``).
    """
    return _fuzzy_dwa("fuzzy-dwa", robot, window, controller, initial_weights, max_gamma, terms,
                      predict_obstacles=predict_obstacles, rejoin=rejoin,
                      rejoin_threshold_m=rejoin_threshold_m, lookahead_m=lookahead_m,
                      replan=replan, inflation_margin_m=inflation_margin_m,
                      line_of_sight=line_of_sight, prediction=prediction,
                      rest_horizon_s=rest_horizon_s, lane_penalty=lane_penalty,
                      lane_gap_m=lane_gap_m, lane_patience_s=lane_patience_s,
                      lane_detour_ratio=lane_detour_ratio,
                      lane_detour_every_s=lane_detour_every_s,
                      lane_detour_ahead_s=lane_detour_ahead_s, anticipation_s=anticipation_s,
                      anticipation_penalty=anticipation_penalty,
                      anticipation_growth_mps=anticipation_growth_mps)


_D = {k: p.default for k, p in inspect.signature(fuzzy_dwa_planner).parameters.items()}
"""fuzzy-dwa's defaults: the paper preset's keys default to them (one definition each)."""


@PLANNERS.register("fuzzy-dwa-paper")
def fuzzy_dwa_paper_planner(*, robot: RobotConfig, window: WindowConfig,
                            controller: FuzzyWeightController | Mapping[str, Any] | str | Path
                            | None = _D["controller"],
                            initial_weights: Sequence[float] = _D["initial_weights"],
                            max_gamma: float | None = _D["max_gamma"],
                            terms: ImprovedTerms | Mapping[str, Any] | None = _D["terms"],
                            predict_obstacles: bool = _D["predict_obstacles"],
                            rejoin: bool = _D["rejoin"],
                            rejoin_threshold_m: float = _D["rejoin_threshold_m"],
                            lookahead_m: float = _D["lookahead_m"]) -> SampledLocalPlanner:
    """The paper's algorithm: fuzzy-dwa with its rules and readings and none of the additions.

    Takes the settings of provenance ``paper`` and ``reading`` (their defaults are
    :func:`fuzzy_dwa_planner`'s); every addition has its paper value
    (:func:`fuzzydwa.planning.presets.settings.paper_params`), and no layer is wrapped around it
    (:data:`~fuzzydwa.planning.presets.settings.BARE_PLANNERS`).
    """
    return _fuzzy_dwa("fuzzy-dwa-paper", robot, window, controller, initial_weights, max_gamma,
                      terms, predict_obstacles=predict_obstacles, rejoin=rejoin,
                      rejoin_threshold_m=rejoin_threshold_m, lookahead_m=lookahead_m,
                      **_paper_additions())


def _paper_additions() -> dict[str, Any]:
    """fuzzy-dwa's keys that the paper preset does not take, as it builds them.

    The additions at their paper values, the rest (additions inactive once those are off) at
    fuzzy-dwa's defaults.
    """
    own = inspect.signature(fuzzy_dwa_paper_planner).parameters
    defaults = {k: p.default for k, p in inspect.signature(fuzzy_dwa_planner).parameters.items()
                if k not in own and p.default is not inspect.Parameter.empty}
    return {**defaults, **paper_params()}


def _preset_planner(preset: Preset) -> Any:
    """fuzzy-dwa under ``preset``'s name, its keys defaulting to the preset's values.

    The factory's signature is fuzzy-dwa's with those defaults (the registry checks keys and
    types against it, the settings table reads the defaults from it), so every key of fuzzy-dwa
    is still given and nothing of fuzzy-dwa's signature is written twice.
    """
    sig = inspect.signature(fuzzy_dwa_planner)
    sig = sig.replace(parameters=[p.replace(default=preset.values.get(k, p.default))
                                  for k, p in sig.parameters.items()])
    defaults = {k: p.default for k, p in sig.parameters.items()
                if p.default is not inspect.Parameter.empty}

    def planner(*, robot: RobotConfig, window: WindowConfig, **params: Any
                ) -> SampledLocalPlanner:
        return _fuzzy_dwa(preset.name, robot, window, **{**defaults, **params})

    planner.__signature__ = sig  # type: ignore[attr-defined]
    planner.__name__ = planner.__qualname__ = preset.name.replace("-", "_") + "_planner"
    planner.__doc__ = (f"fuzzy-dwa with {', '.join(f'{k}={v:g}' for k, v in preset.values.items())}"
                       f": {preset.source}.")
    return planner


fuzzy_dwa_crowd_planner = PLANNERS.register("fuzzy-dwa-crowd")(
    _preset_planner(PRESETS["fuzzy-dwa-crowd"]))
"""fuzzy-dwa set for crowds (:data:`~fuzzydwa.planning.presets.settings.PRESETS`)."""


def _fuzzy_dwa(name: str, robot: RobotConfig, window: WindowConfig,
               controller: FuzzyWeightController | Mapping[str, Any] | str | Path | None,
               initial_weights: Sequence[float], max_gamma: float | None,
               terms: ImprovedTerms | Mapping[str, Any] | None, *, predict_obstacles: bool,
               rejoin: bool, rejoin_threshold_m: float, lookahead_m: float, replan: bool,
               inflation_margin_m: float, line_of_sight: bool,
               prediction: str | Mapping[str, Any], rest_horizon_s: float,
               lane_penalty: float, lane_gap_m: float, lane_patience_s: float,
               lane_detour_ratio: float, lane_detour_every_s: float,
               lane_detour_ahead_s: float, anticipation_s: float = 0.0,
               anticipation_penalty: float = 1.0, anticipation_growth_mps: float = 0.1
               ) -> SampledLocalPlanner:
    settings: dict[str, Any] = {}
    if controller is None:
        ctrl = FuzzyWeightController.paper()
    elif isinstance(controller, FuzzyWeightController):
        ctrl = controller
    else:
        ctrl, settings = load_controller(controller)
    if max_gamma is None:
        max_gamma = settings.get("max_gamma", PAPER_MAX_GAMMA)
    if terms is None:
        terms = settings.get("terms")
    if not isinstance(max_gamma, int | float) or not math.isfinite(max_gamma) or max_gamma <= 0:
        raise PlannerError(f"max_gamma must be > 0, got {max_gamma}", name)
    if terms is None:
        t = ImprovedTerms()
    elif isinstance(terms, ImprovedTerms):
        t = terms
    else:
        problem = field_problem(ImprovedTerms, terms)  # unknown keys, mistyped values
        if problem is not None:
            raise PlannerError(f"terms: {problem.message}", name)
        t = ImprovedTerms(**dict(terms))
    initial = validate_weights(initial_weights, name)
    critics = (
        PassableHeadingCritic(robot=robot, window=window, name="heading", sectors=t.sectors,
                              passable_range_m=t.passable_range_m,
                              blocked_floor=t.blocked_floor),
        DistCritic(robot=robot, window=window, name="dist", a=t.a, b=t.b),
        NewVelocityCritic(robot=robot, window=window, name="velocity", m=t.m, n=t.n,
                          dynamic_range_m=t.dynamic_range_m, velocity_step=t.velocity_step),
    )
    return SampledLocalPlanner(
        name=name, robot=robot, window=window, critics=critics,
        weighting=FuzzyWeights(robot=robot, window=window, controller=ctrl, initial=initial,
                               max_gamma=float(max_gamma)),
        targeting=RouteTarget(robot=robot, window=window, inflation_margin_m=inflation_margin_m,
                              rejoin=rejoin, rejoin_threshold_m=rejoin_threshold_m,
                              lookahead_m=lookahead_m, replan=replan,
                              line_of_sight=line_of_sight),
        predict_obstacles=predict_obstacles, prediction=prediction,
        rest_horizon_s=rest_horizon_s,
        lanes=lane_memory(lane_penalty, lane_gap_m, name, lane_patience_s),
        lane_detour_ratio=lane_detour_ratio, lane_detour_every_s=lane_detour_every_s,
        lane_detour_ahead_s=lane_detour_ahead_s,
        anticipation=anticipation(anticipation_s, anticipation_penalty,
                                  anticipation_growth_mps, name),
        # R1, the conflict radius: a rollout whose footprint comes within R1 - r of a moving
        # obstacle's predicted surface is in conflict with it (treated as contact).
        dynamic_margin_m=max(window.conflict_radius_m - robot.radius_m, 0.0))


def improved_terms(planner: Any) -> ImprovedTerms:
    """The improved terms' constants of a fuzzy-dwa planner, read back from its critics."""
    heading = planner.critic("heading")
    dist = planner.critic("dist")
    vel = planner.critic("velocity")
    return ImprovedTerms(a=dist.a, b=dist.b, m=vel.m, n=vel.n, sectors=heading.sectors,
                         passable_range_m=heading.passable_range_m,
                         blocked_floor=heading.blocked_floor,
                         dynamic_range_m=vel.dynamic_range_m, velocity_step=vel.velocity_step)
