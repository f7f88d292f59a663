"""Contract tests that every registered planner must pass (after OMPL's PlannerTest).

No planner is named here: each test runs over the planner registry, with default parameters.
"""

import inspect
import math

import numpy as np
import pytest

from fuzzydwa.config import RobotConfig, SensorConfig, WindowConfig
from fuzzydwa.errors import FuzzyDWAError, PlannerError
from fuzzydwa.planning import PLANNERS as REGISTRY
from fuzzydwa.planning import PlanStatus, make_planner, planner_names
from fuzzydwa.planning.core.base import Observation, Problem
from fuzzydwa.sim import METRIC_KEYS, SimSetup, Simulator
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.obstacles import BackAndForth, DynamicObstacle, Rect, rasterise
from fuzzydwa.world.world import World

PLANNERS = planner_names()


def _hall(dynamic: bool) -> SimSetup:
    grid = OccupancyGrid(np.zeros((60, 120), dtype=bool), 0.1)
    occ = grid.occupied.copy()
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    occ |= rasterise(grid, [Rect(5.5, 4.2, 6.5, 5.0)])  # beside the straight course
    known = grid.with_occupied(occ)
    dyn = (DynamicObstacle("square", 0.2, BackAndForth((9.0, 1.0), (9.0, 5.0), 0.3)),) \
        if dynamic else ()
    world = World(known, known, dyn)
    return SimSetup(world, RobotConfig(), WindowConfig(), SensorConfig(), (1.0, 3.0, 0.0),
                    (11.0, 3.0), 40.0, "hall")


@pytest.mark.parametrize("name", PLANNERS)
def test_same_setup_same_episode(name: str) -> None:
    setup = _hall(dynamic=True)
    runs = [Simulator(setup).run(make_planner(name, setup.robot, setup.window))
            for _ in range(2)]
    a, b = runs
    for key in a.series:
        if key != "compute_ms":
            np.testing.assert_array_equal(a.series[key], b.series[key], err_msg=key)
    assert {k: v for k, v in a.metrics.items() if k != "compute_ms_per_cycle_mean"} == \
        {k: v for k, v in b.metrics.items() if k != "compute_ms_per_cycle_mean"}


@pytest.mark.parametrize("name", PLANNERS)
def test_decision_shapes_and_limits(name: str) -> None:
    setup = _hall(dynamic=False)
    planner = make_planner(name, setup.robot, setup.window)
    planner.reset(Problem(setup.start_pose, setup.goal_xy, setup.world.known, setup.robot,
                          setup.window))
    obs = Observation(0.0, setup.start_pose, (0.3, 0.0), setup.world.known, 0,
                      setup.world.obstacles_at(0.0), setup.goal_xy)
    d = planner.plan(obs)
    assert d.status is PlanStatus.OK
    v, w = d.command
    r, win = setup.robot, setup.window
    assert r.v_min_mps <= v <= r.v_max_mps and abs(w) <= r.w_max_radps + 1e-12
    assert abs(v - 0.3) <= r.a_v_mps2 * win.dt_s + 1e-12
    names = [t.name for t in d.terms]
    assert names == list(planner.term_names)
    assert len(d.weights) == len(names) and all(math.isfinite(x) for x in d.weights)
    assert all(math.isfinite(t.raw) for t in d.terms)
    assert 0 < d.n_admissible <= d.n_samples and 0 <= d.best_index < d.n_samples


@pytest.mark.parametrize("name", PLANNERS)
def test_no_collision_and_goal_on_a_known_safe_static_world(name: str) -> None:
    setup = _hall(dynamic=False)
    ep = Simulator(setup).run(make_planner(name, setup.robot, setup.window))
    assert ep.metrics["collisions"] == 0
    assert ep.metrics["min_clearance_m"] > 0
    assert ep.metrics["success"], ep.outcome
    assert set(METRIC_KEYS) <= set(ep.metrics)


@pytest.mark.parametrize("name", PLANNERS)
def test_bad_parameters_are_rejected_at_construction(name: str) -> None:
    r, w = RobotConfig(), WindowConfig()
    with pytest.raises(PlannerError, match="no parameter 'bogus'"):
        make_planner(name, r, w, {"bogus": 1})
    # every numeric parameter refuses NaN (a number, or each number of a tuple of them)
    numeric = 0
    for key, p in inspect.signature(REGISTRY.get(name)).parameters.items():
        d = p.default
        if isinstance(d, bool) or key in ("robot", "window"):
            continue
        if isinstance(d, int | float):
            bad = float("nan")
        elif isinstance(d, tuple) and d and all(isinstance(x, int | float) for x in d):
            bad = (float("nan"), *d[1:])
        else:
            continue
        numeric += 1
        with pytest.raises(FuzzyDWAError):
            make_planner(name, r, w, {key: bad})
    assert numeric or not REGISTRY.parameters(name)


def test_unknown_planner_suggests_a_name() -> None:
    name = PLANNERS[0]
    with pytest.raises(PlannerError, match=f"did you mean '{name}'"):
        make_planner(name[:-1] + "#", RobotConfig(), WindowConfig())


def test_nominal_decision_is_the_constructors() -> None:
    """The planners' per-cycle constructor gives the same frozen Decision as ``Decision(...)``."""
    import dataclasses

    from fuzzydwa.planning.core.base import Decision, TermScore, nominal_decision

    terms = (TermScore("heading", 1.0, 0.5, 0.2),)
    args = ((0.1, -0.2), PlanStatus.OK, (1.0, 2.0), (0.2,), terms, 55, 40, {"margin": 3}, 7,
            {"dist_goal": 1.5})
    fast = nominal_decision(*args, ("heading",))
    slow = Decision(*args, weight_names=("heading",))
    assert fast == slow
    assert vars(fast) == vars(slow)
    assert list(vars(fast)) == [f.name for f in dataclasses.fields(Decision)]
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.mode = "rotate"  # type: ignore[misc]
    assert dataclasses.replace(fast, mode="wait").mode == "wait"


def test_term_scores_are_the_constructors() -> None:
    """The fused cycle's term records equal ``TermScore(...)`` field for field and stay frozen."""
    import dataclasses

    from fuzzydwa.planning.core.base import TermScore, term_scores

    names, raw, nrm, weights = ("a", "b"), [1.5, -2.0], [0.25, 0.75], (0.2, 1)
    fast = term_scores(names, raw, nrm, weights)
    slow = tuple(TermScore(n, raw[t], nrm[t], float(weights[t])) for t, n in enumerate(names))
    assert fast == slow
    assert [vars(f) for f in fast] == [vars(s) for s in slow]
    assert type(fast[1].weight) is float and fast[1].weighted == 0.75
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast[0].raw = 0.0  # type: ignore[misc]
