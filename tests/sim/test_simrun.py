"""The step-at-a-time episode (Simulator.start / SimRun) is the code path of Simulator.run."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fuzzydwa.planning.core.base import Decision, PlanStatus
from fuzzydwa.scenario import load_scenario
from fuzzydwa.sim import Simulator


def test_stepping_by_hand_gives_the_episode_of_run(tiny_room):
    sc = load_scenario(tiny_room())
    setup = dataclasses.replace(sc.setup(seed=2), time_limit_s=8.0)
    ran = Simulator(setup, clock=lambda: 0.0).run(sc.planner("dwa"))

    planner = sc.planner("dwa")
    sim = Simulator(setup).start()
    planner.reset(sim.problem)
    while not sim.done:
        obs = sim.observe()
        assert sim.observe() is obs  # sensing happens once per cycle
        sim.advance(planner.plan(obs))
    ep = sim.episode(planner.name, planner.global_path, planner.subgoals)
    assert ep.metrics == ran.metrics
    assert ep.outcome == ran.outcome
    assert ep.series.keys() == ran.series.keys()
    for k in ep.series:
        np.testing.assert_array_equal(ep.series[k], ran.series[k], err_msg=k)
    np.testing.assert_array_equal(ep.seen_cells_xy, ran.seen_cells_xy)
    np.testing.assert_array_equal(ep.obstacle_positions, ran.obstacle_positions)
    assert sim.clearance == ran.series["clearance"][-1]
    with pytest.raises(RuntimeError, match="over"):
        sim.advance(Decision((0.0, 0.0), PlanStatus.OK, setup.goal_xy, (0.0, 0.0, 0.0)))


def test_advance_senses_when_the_caller_did_not():
    sc = load_scenario("open-field")
    setup = dataclasses.replace(sc.setup(seed=0), time_limit_s=0.3)
    sim = Simulator(setup).start()
    stop = Decision((0.0, 0.0), PlanStatus.OK, setup.goal_xy, (0.0, 0.0, 0.0))
    while not sim.done:
        sim.advance(stop)
    assert sim.step == sim.n_max == 3
    ep = sim.episode()
    assert ep.planner == "planner" and ep.metrics["cycles"] == 3
