"""Run one episode from a scenario reference: shared by ``run``, ``compare`` and ``bench``."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fuzzydwa.config import RobotConfig
from fuzzydwa.scenario.build import ScenarioLike, load_scenario, with_robot
from fuzzydwa.sim.episode import Episode
from fuzzydwa.sim.simulator import Simulator

__all__ = ["run_episode"]


def run_episode(scenario: str | Path | ScenarioLike, planner: str | None = None,
                seed: int | None = None, *, weights: tuple[float, float, float] | None = None,
                params: dict[str, Any] | None = None, robot: RobotConfig | None = None,
                record_obstacles: bool = True) -> Episode:
    """Simulate one episode.

    Args:
        scenario: a bundled name, a YAML path, a source reference (``barn:...``), or a
            loaded scenario (:class:`~fuzzydwa.scenario.build.ScenarioLike`).
        planner: planner name (the scenario's when None).
        seed: episode seed (the scenario's when None).
        weights: fixed ``(alpha, beta, gamma)`` override (for planners with fixed weights).
        params: other planner parameters, overriding the scenario's (``{"recovery":
            {"enabled": False}}`` runs the bare planner, without the recovery layer).
        robot: replaces the scenario's whole robot (setup and planner; e.g. a preset of
            :data:`fuzzydwa.config.ROBOT_PRESETS`).
        record_obstacles: keep moving-obstacle positions per cycle (for plots and animations).
    """
    # Anything with ``setup`` and ``planner`` (a Scenario, or a campaign source's scenario such
    # as a BARN world) runs the same way.
    sc: ScenarioLike = load_scenario(scenario) if isinstance(scenario, str | Path) else scenario
    sc = with_robot(sc, robot)
    overrides = dict(params or {})
    if weights is not None:
        overrides["weights"] = weights
    setup = sc.setup(seed)
    plan = sc.planner(planner, overrides)
    episode = Simulator(setup, record_obstacles=record_obstacles).run(plan)
    extra = getattr(sc, "extra_metrics", None)
    if extra is not None:  # source-specific metrics, e.g. the BARN score
        episode.metrics.update(extra(episode.metrics))
    return episode
