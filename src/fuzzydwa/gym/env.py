"""``fuzzydwa/Navigation-v0``: one scenario's episodes as a Gymnasium environment.

The environment steps the project's own simulator (:meth:`fuzzydwa.sim.Simulator.start`, the
code path :meth:`~fuzzydwa.sim.Simulator.run` uses), so kinematics, clamping, collisions and
metrics are those of ``fuzzydwa run``.

**Scenario.** Anything ``fuzzydwa run`` accepts: a bundled name (``open-field``), a scenario
YAML path, a source reference (``barn:DIR/world_NNN.npy``, ``random:N``, ``ros:MAP.yaml``,
``movingai:MAP.map``, with ``?key=value`` options), or a loaded scenario (a campaign source's
``source.scenario(world)``).

**Seeds.** ``reset(seed=k)`` gives the world of seed ``k``: the same start, goal and obstacle
phases as ``fuzzydwa run SCENARIO --seed k``. The constructor's ``seed`` is the world seed of
the first ``reset()`` without a seed (the scenario's own seed when it is None too); a later
``reset()`` without a seed draws the next world seed from the environment's generator, which the
last seed given seeded, so a run of resets is reproducible.

**Observation** (a :class:`gymnasium.spaces.Dict` of float32 boxes):

* ``ranges`` ``(n_beams,)``: the range readings (m) of beams cast from the robot's centre over
  a full turn, beam 0 along the heading, counter-clockwise, each capped at the sensor's ``range_m``
  (:func:`fuzzydwa.gym.ranges.range_readings`: first true obstacle, static or moving, or the
  map's edge);
* ``goal`` ``(2,)``: the goal in the robot frame (m; x forward, y to the left), within the map's
  diagonal;
* ``velocity`` ``(2,)``: the current ``(v, w)`` (m/s, rad/s); ``(3,)``, ``(v, w, vy)``, on a
  holonomic robot model (``omni``: body-frame sideways speed ``vy`` last).

``gymnasium.wrappers.FlattenObservation`` turns it into one vector.

**Action**: ``(v, w)`` (m/s, rad/s), a :class:`~gymnasium.spaces.Box` over the robot's speed
range ``[v_min, v_max] x [-w_max, w_max]``. The simulator clamps every command to the dynamic
window of this step: the speed range intersected with what one step of acceleration reaches
from the current velocity, ``v`` in ``[v - a_v dt, v + a_v dt]`` and ``w`` in
``[w - a_w dt, w + a_w dt]``; a non-finite command counts as ``(0, 0)``. The applied command is
the next observation's ``velocity``. On a holonomic robot model an action is ``(v, w, vy)``,
``vy`` in ``[-vy_max, vy_max]`` (within ``a_vy dt`` of the current ``vy``).

**Reward** per step, with the weights of :class:`RewardWeights` (settable with
``reward_weights``)::

    progress * (distance to goal before - after)      # m gained toward the goal
    - collision * (collision events that started)     # the footprint began to touch
    - time * dt                                       # s spent
    + goal * (1 if the goal was reached this step)

**Episode end.** ``terminated`` when the goal is reached (within the window's goal tolerance)
or a collision starts (``terminate_on_collision=False`` lets the episode go on through
collisions, as ``fuzzydwa run`` does); ``truncated`` when the scenario's time limit has run out
(``ceil(time_limit_s / dt)`` steps). ``info`` carries ``time_s``, ``collisions``,
``distance_to_goal_m`` and ``clearance_m`` every step, and at the end also every episode metric
(:data:`fuzzydwa.sim.episode.METRIC_KEYS`, plus the source's extras such as ``barn_score``),
``outcome`` and ``is_success``. :meth:`NavigationEnv.episode` gives the whole
:class:`~fuzzydwa.sim.episode.Episode` (series included), as ``run`` records it.

Planners as policies: :class:`fuzzydwa.gym.PlannerPolicy` hands the environment the planner's
whole :class:`~fuzzydwa.planning.core.base.Decision` (:meth:`NavigationEnv.propose`), so an episode
it drives has the metrics of ``fuzzydwa run`` on the same scenario, planner and seed.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from fuzzydwa.config import RobotConfig, robot_preset
from fuzzydwa.errors import ConfigError, ScenarioError
from fuzzydwa.gym.ranges import range_readings
from fuzzydwa.planning.core.base import Decision, Observation, Planner, PlanStatus, Problem
from fuzzydwa.registry import suggest
from fuzzydwa.robot import robot_model
from fuzzydwa.scenario.build import (
    ScenarioLike,
    load_scenario,
    scenario_hooks,
    with_realism,
    with_robot,
)
from fuzzydwa.sim.episode import Episode
from fuzzydwa.sim.simulator import SimRun, SimSetup, Simulator, planner_critic_terms

__all__ = ["NavigationEnv", "RewardWeights", "ENV_ID"]

ENV_ID = "fuzzydwa/Navigation-v0"
"""The id :func:`gymnasium.make` knows the environment by (after ``import fuzzydwa.gym``)."""

ObsDict = dict[str, NDArray[np.float32]]


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the reward terms (see the module docstring).

    Attributes:
        progress: reward per metre the distance to the goal shrinks (negative when it grows).
        collision: penalty per collision event (the footprint starts to touch an obstacle).
        time: penalty per simulated second.
        goal: bonus once, on the step that reaches the goal.
    """

    progress: float = 1.0
    collision: float = 10.0
    time: float = 0.1
    goal: float = 10.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise ConfigError(f"reward weight '{f.name}' must be a finite number, got {v!r}",
                                  "reward_weights", f.name)

    @classmethod
    def of(cls, value: RewardWeights | Mapping[str, float] | None) -> RewardWeights:
        """Weights from a mapping of some of the fields (the others keep their defaults).

        Raises:
            ConfigError: an unknown key (with a suggestion) or a non-finite weight.
        """
        if value is None:
            return cls()
        if isinstance(value, RewardWeights):
            return value
        if not isinstance(value, Mapping):
            raise ConfigError(f"reward_weights must be a mapping, got {type(value).__name__}",
                              "reward_weights")
        names = [f.name for f in dataclasses.fields(cls)]
        for key in value:
            if key not in names:
                hint = suggest(str(key), names, f" (known: {', '.join(names)})")
                raise ConfigError(f"unknown reward weight '{key}'{hint}", "reward_weights")
        return cls(**{k: value[k] for k in value})


class NavigationEnv(gym.Env[ObsDict, NDArray[np.float32]]):
    """Point-to-goal navigation in one fuzzydwa scenario (see the module docstring).

    Args:
        scenario: a bundled name, a YAML path, a source reference or a loaded scenario.
        seed: world seed of the first ``reset()`` without one (default: the scenario's).
        robot: a robot preset name (``paper``, ``jackal``) or config replacing the scenario's.
        n_beams: range readings per observation.
        reward_weights: :class:`RewardWeights` or a mapping of some of its fields.
        terminate_on_collision: end the episode when a collision starts.
        time_limit_s: replaces the scenario's time limit (s).
        render_mode: only None (the environment does not render; see ``fuzzydwa.viz`` and
            :mod:`fuzzydwa.export.mcap` for looking at episodes).
        realism: what the planner knows and how the base moves (``ideal``, ``typical``,
            ``harsh`` or a mapping over a preset, :mod:`fuzzydwa.sim.realism`); the
            environment's own observation (ranges, goal, velocity) stays the truth's.

    Raises:
        ScenarioError: the scenario cannot be loaded or cannot run (unknown name, missing file,
            goal unreachable, ...).
        ConfigError: an invalid robot preset, beam count, time limit or reward weight.
    """

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(self, scenario: str | Path | ScenarioLike = "open-field", *,
                 seed: int | None = None, robot: str | RobotConfig | None = None,
                 n_beams: int = 36,
                 reward_weights: RewardWeights | Mapping[str, float] | None = None,
                 terminate_on_collision: bool = True, time_limit_s: float | None = None,
                 render_mode: str | None = None,
                 realism: str | Mapping[str, Any] | None = None) -> None:
        if render_mode is not None:
            raise ConfigError(f"render_mode {render_mode!r} is not supported (only None)",
                              "render_mode")
        self.render_mode = render_mode
        if isinstance(n_beams, bool) or not isinstance(n_beams, int) or n_beams < 1:
            raise ConfigError(f"n_beams must be a positive integer, got {n_beams!r}", "n_beams")
        if time_limit_s is not None and not (math.isfinite(time_limit_s) and time_limit_s > 0):
            raise ConfigError(f"time_limit_s must be > 0, got {time_limit_s}", "time_limit_s")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int | np.integer)):
            raise ConfigError(f"seed must be an integer, got {seed!r}", "seed")
        _check_scenario(scenario)
        sc: ScenarioLike = load_scenario(scenario) if isinstance(scenario, str | Path) \
            else scenario
        if isinstance(robot, str):
            robot = robot_preset(robot, "robot")
        self.scenario: ScenarioLike = with_realism(with_robot(sc, robot), realism)
        """The scenario (with the robot replaced when ``robot`` was given)."""
        self.n_beams = n_beams
        self.reward_weights = RewardWeights.of(reward_weights)
        self.terminate_on_collision = bool(terminate_on_collision)
        self.time_limit_s = time_limit_s
        # A setup of the first seed checks that the scenario runs at all and gives the spaces.
        first = self._setup(None if seed is None else int(seed))
        self._default_seed = first.seed
        self._cached = first
        self._spaces(first)
        self._sim: SimRun | None = None
        self._over = False
        self._proposal: tuple[Decision, float, Planner | None] | None = None
        self._planner: Planner | None = None
        self.episode_id = 0
        """Counts resets (a :class:`PlannerPolicy` resets its planner when it changes)."""

    # -- construction -----------------------------------------------------------------------
    def _setup(self, seed: int | None) -> SimSetup:
        setup = self.scenario.setup(seed)
        if self.time_limit_s is not None:
            setup = dataclasses.replace(setup, time_limit_s=float(self.time_limit_s))
        return setup

    def _spaces(self, setup: SimSetup) -> None:
        r = setup.robot
        self._range_m = float(setup.sensor.range_m)
        xmin, xmax, ymin, ymax = setup.world.true.extent
        self._goal_bound = float(math.hypot(xmax - xmin, ymax - ymin))
        v_low = min(r.v_min_mps, -r.v_max_mps)
        f32 = np.float32
        # a holonomic model's third axis, vy (its command_axes)
        third = len(robot_model(r).command_axes) > 2
        extra_low, extra_high = ([-r.vy_max_mps], [r.vy_max_mps]) if third else ([], [])
        self._axes = 3 if third else 2
        self._vel_low = np.array([v_low, -r.w_max_radps, *extra_low], dtype=f32)
        self._vel_high = np.array([r.v_max_mps, r.w_max_radps, *extra_high], dtype=f32)
        self.observation_space = spaces.Dict({  # type: ignore[assignment]
            "ranges": spaces.Box(0.0, self._range_m, shape=(self.n_beams,), dtype=f32),
            "goal": spaces.Box(-self._goal_bound, self._goal_bound, shape=(2,), dtype=f32),
            "velocity": spaces.Box(self._vel_low, self._vel_high, dtype=f32),
        })
        self.action_space = spaces.Box(
            np.array([r.v_min_mps, -r.w_max_radps, *extra_low], dtype=f32),
            np.array([r.v_max_mps, r.w_max_radps, *extra_high], dtype=f32), dtype=f32)

    # -- state for policies -----------------------------------------------------------------
    @property
    def sim(self) -> SimRun:
        """The episode in progress.

        Raises:
            RuntimeError: before the first ``reset()``.
        """
        if self._sim is None:
            raise RuntimeError("call reset() first")
        return self._sim

    @property
    def problem(self) -> Problem:
        """What a planner is reset with for the current episode."""
        return self.sim.problem

    @property
    def planner_observation(self) -> Observation:
        """What a planner sees this step (pose, velocity, known map, sensed obstacles, goal)."""
        return self.sim.observe()

    def propose(self, decision: Decision, compute_ms: float = 0.0,
                planner: Planner | None = None) -> None:
        """Hand the next :meth:`step` the planner decision its action comes from.

        When that step's action equals ``decision.command`` (in float32), the step runs the
        whole decision (command in full precision, weights, mode, status, the reverse speed a
        back-up recovery may use) and records ``compute_ms`` as the cycle's compute time, so
        the episode's records are those of ``fuzzydwa run``; another action drops it.
        ``planner`` names the episode's planner (and gives its global path) in
        :meth:`episode`.
        """
        self._proposal = (decision, float(compute_ms), planner)

    # -- gymnasium API ----------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[ObsDict, dict[str, Any]]:
        """Start an episode of world ``seed`` (see the module docstring for seeds)."""
        if seed is None and self._np_random is None:  # first reset without a seed
            seed = self._default_seed
        super().reset(seed=seed)
        world_seed = int(seed) if seed is not None else int(self.np_random.integers(2**31 - 1))
        # Setups are a pure function of the seed: the last one is kept for the next reset.
        setup = self._cached if self._cached.seed == world_seed else self._setup(world_seed)
        self._cached = setup
        self._sim = Simulator(setup).start()
        self._over = False
        self._proposal = None
        self._planner = None
        self.episode_id += 1
        self._dist = self._distance()
        return self._observation(), self._info()

    def step(self, action: NDArray[np.float32]
             ) -> tuple[ObsDict, SupportsFloat, bool, bool, dict[str, Any]]:
        """Apply ``(v, w)``, clamped to this step's dynamic window, for one ``dt``.

        On a holonomic model the action is ``(v, w, vy)``.
        """
        sim = self.sim
        if self._over:
            raise RuntimeError("the episode is over: call reset()")
        a = np.asarray(action, dtype=float).reshape(-1)
        if a.shape != (self._axes,):
            axes = "(v, w)" if self._axes == 2 else "(v, w, vy)"
            raise ValueError(f"an action is {axes}, got shape {np.shape(action)}")
        decision: Decision | None = None
        compute_ms = 0.0
        if self._proposal is not None:
            prop, ms, planner = self._proposal
            cmd = np.asarray(prop.command, dtype=np.float32)
            if np.array_equal(cmd, a.astype(np.float32), equal_nan=True):
                decision, compute_ms = prop, ms
                if planner is not None:
                    self._planner = planner
                    sim.hold(planner)  # the route it holds, for the episode's records
            self._proposal = None
        if decision is None:
            decision = Decision(tuple([float(c) for c in a]), PlanStatus.OK, sim.setup.goal_xy,
                                ())
        collisions = sim.collisions
        sim.advance(decision, compute_ms=compute_ms)
        new_collisions = sim.collisions - collisions
        dist = self._distance()
        w = self.reward_weights
        reward = (w.progress * (self._dist - dist) - w.collision * new_collisions
                  - w.time * sim.dt + (w.goal if sim.reached else 0.0))
        self._dist = dist
        terminated = sim.reached or (self.terminate_on_collision and new_collisions > 0)
        truncated = not terminated and sim.step >= sim.n_max
        self._over = terminated or truncated
        if not self._over:
            sim.observe()  # the sensor updates the known map where the robot now is
        info = self._info()
        if self._over:
            ep = self.episode()
            info.update(ep.metrics)
            info["outcome"] = ep.outcome
            info["is_success"] = bool(ep.metrics["success"])
        return self._observation(), float(reward), bool(terminated), bool(truncated), info

    # -- records ----------------------------------------------------------------------------
    def episode(self) -> Episode:
        """The current (or last) episode's records and metrics, as ``fuzzydwa run`` keeps them.

        The planner is the one a :class:`PlannerPolicy` proposed the last decision from, else
        ``"agent"``. An episode ended by a collision has the metrics of the cycles run.
        """
        sim = self.sim
        p = self._planner
        if p is None:
            ep = sim.episode("agent")
        else:
            ep = sim.episode(p.name, p.global_path, p.subgoals,
                             critic_terms=planner_critic_terms(p))
        # source-specific metrics, e.g. the BARN score
        ep.metrics.update(scenario_hooks(self.scenario).extra_metrics(ep.metrics))
        return ep

    def _distance(self) -> float:
        x, y, _ = self.sim.pose
        gx, gy = self.sim.setup.goal_xy
        return math.hypot(gx - x, gy - y)

    def _observation(self) -> ObsDict:
        sim = self.sim
        x, y, th = sim.pose
        gx, gy = sim.setup.goal_xy
        dx, dy = gx - x, gy - y
        c, s = math.cos(th), math.sin(th)
        goal = np.clip(np.array([c * dx + s * dy, -s * dx + c * dy]), -self._goal_bound,
                       self._goal_bound)
        ranges = range_readings(sim.setup.world, sim.pose, sim.t, self.n_beams, self._range_m)
        f32 = np.float32
        return {
            "ranges": np.clip(ranges, 0.0, self._range_m).astype(f32),
            "goal": goal.astype(f32),
            "velocity": np.clip(np.asarray(sim.velocity, dtype=f32), self._vel_low,
                                self._vel_high),
        }

    def _info(self) -> dict[str, Any]:
        sim = self.sim
        return {"time_s": float(sim.t), "collisions": int(sim.collisions),
                "distance_to_goal_m": float(self._dist),
                "clearance_m": float(sim.clearance)}


def _check_scenario(scenario: object) -> None:
    if not isinstance(scenario, str | Path) and not hasattr(scenario, "setup"):
        raise ScenarioError(f"not a scenario: {scenario!r}", "scenario")
