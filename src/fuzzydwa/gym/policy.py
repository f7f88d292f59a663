"""Any registered planner as a policy of :class:`~fuzzydwa.gym.env.NavigationEnv`.

A planner needs more than the environment's observation vector (the known map, the sensed
moving obstacles), so the policy is bound to its environment and reads the planner's
:class:`~fuzzydwa.planning.core.base.Observation` from it each step::

    env = gymnasium.make("fuzzydwa/Navigation-v0", scenario="open-field")
    policy = PlannerPolicy(env, "fuzzy-dwa")
    obs, info = env.reset(seed=0)
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        if terminated or truncated:
            break

The planner is built as ``fuzzydwa run`` builds it (the scenario's ``planner_params`` and
recovery settings, then ``params``), reset at the start of each episode, and its whole decision
is handed to the environment (:meth:`NavigationEnv.propose`), so the episode's metrics are those
of ``fuzzydwa run`` on the same scenario, planner and seed (all but the wall-clock
``compute_ms_per_cycle_mean``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

from fuzzydwa.errors import ConfigError
from fuzzydwa.gym.env import NavigationEnv
from fuzzydwa.planning.core.base import Decision, Planner

__all__ = ["PlannerPolicy"]


class PlannerPolicy:
    """A registered planner (by name, with parameters) acting in a :class:`NavigationEnv`.

    Args:
        env: the environment (wrapped or not) the policy acts in.
        planner: planner name (see ``fuzzydwa planners``); the scenario's when None.
        params: planner parameters over the scenario's (``{"weights": (0.05, 0.2, 0.1)}``,
            ``{"recovery": {"enabled": False}}`` for the bare planner, ...).
        clock: timer for the planner's compute time.

    Raises:
        PlannerError: an unknown planner or invalid parameters (with a suggestion).
        ConfigError: ``env`` is not a :class:`NavigationEnv`.
    """

    def __init__(self, env: gym.Env[Any, Any], planner: str | None = None,
                 params: Mapping[str, Any] | None = None, *,
                 clock: Callable[[], float] = time.perf_counter) -> None:
        inner = env.unwrapped
        if not isinstance(inner, NavigationEnv):
            raise ConfigError(f"PlannerPolicy needs a fuzzydwa NavigationEnv, got "
                              f"{type(inner).__name__}", "env")
        self.env: NavigationEnv = inner
        self.params = dict(params or {})
        self.planner: Planner = inner.scenario.planner(planner, dict(self.params))
        """The planner (built at once, so a bad name or parameter fails here)."""
        self.name: str = self.planner.name
        self.decision: Decision | None = None
        """The last decision."""
        self._clock = clock
        self._episode = -1

    def __call__(self, observation: Any = None) -> NDArray[np.float32]:
        """The planner's command ``(v, w)`` for the environment's current step.

        ``observation`` (the environment's) is not needed: the planner reads its own from the
        environment. The command may lie outside the action space where the planner's
        decision allows it (a back-up recovery reversing a robot whose ``v_min_mps`` is 0).
        """
        env = self.env
        if env.episode_id != self._episode:
            self.planner.reset(env.problem)
            self._episode = env.episode_id
        obs = env.planner_observation
        t0 = self._clock()
        decision = self.planner.plan(obs)
        compute_ms = (self._clock() - t0) * 1e3
        self.decision = decision
        env.propose(decision, compute_ms, self.planner)
        return np.asarray(decision.command, dtype=np.float32)
