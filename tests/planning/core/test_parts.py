"""The parts planners are assembled from: every registered critic's contract, weight and target
policies, critics that reject, planners of other shapes built from a scenario file, and the
registry's rules. No built-in critic is named in the contract tests: they run over the registry.
"""

from __future__ import annotations

from importlib import resources

import numpy as np
import pytest

from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.errors import ConfigError, PlannerError
from fuzzydwa.planning import make_planner
from fuzzydwa.planning.core.base import Observation, PlanStatus, Problem
from fuzzydwa.planning.core.parts import (
    CRITICS,
    PLANNERS,
    TARGETS,
    WEIGHTINGS,
    Critic,
    Cycle,
    TargetPolicyBase,
)
from fuzzydwa.planning.core.window import evaluate_window
from fuzzydwa.planning.parts.critics import CriticBase, HeadingCritic
from fuzzydwa.planning.presets.local import SampledLocalPlanner
from fuzzydwa.registry import Registry, suggest
from fuzzydwa.scenario.build import load_scenario
from fuzzydwa.sim import Simulator
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.obstacles import Rect, rasterise
from fuzzydwa.world.world import ObstacleState

ROBOT, WINDOW = RobotConfig(), WindowConfig()


def _world(seed: int):
    rng = np.random.default_rng(seed)
    grid = OccupancyGrid(np.zeros((80, 100), dtype=bool), 0.1)
    occ = grid.occupied.copy()
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    rects = [Rect(x, y, x + rng.uniform(0.2, 1.0), y + rng.uniform(0.2, 1.0))
             for x, y in rng.uniform(1.0, 7.0, (5, 2))]
    known = grid.with_occupied(occ | rasterise(grid, rects))
    k = 3
    obstacles = ObstacleState(rng.uniform(2.0, 7.0, (k, 2)), rng.uniform(-0.6, 0.6, (k, 2)),
                              rng.uniform(0.1, 0.3, k), rng.random(k) < 0.5, np.arange(k))
    return known, obstacles


def _cycle(seed: int, moving: bool = True) -> Cycle:
    known, obstacles = _world(seed)
    if not moving:
        obstacles = ObstacleState.empty()
    pose, vel = (1.0, 1.0, 0.6), (0.4, 0.05)
    obs = Observation(0.0, pose, vel, known, 0, obstacles, (9.0, 7.0))
    batch = evaluate_window(pose, vel, known.distance, obstacles, ROBOT, WINDOW, predict=True)
    return Cycle(obs, batch, (6.0, 5.0), ROBOT, WINDOW)


# -- every registered critic ----------------------------------------------------------------

@pytest.mark.parametrize("name", CRITICS.names())
@pytest.mark.parametrize("seed, moving", [(0, True), (1, True), (2, False)])
def test_critic_contract(name: str, seed: int, moving: bool) -> None:
    critic = CRITICS.build(name, {}, robot=ROBOT, window=WINDOW)
    assert isinstance(critic, Critic) and critic.name
    cycle = _cycle(seed, moving)
    before = cycle.batch.rollouts.copy()
    critic.prepare(cycle)
    s = np.asarray(critic.score(cycle))
    assert s.shape == (len(cycle.batch),) and s.dtype == np.float64
    assert np.isfinite(s).all()
    np.testing.assert_array_equal(cycle.batch.rollouts, before)  # does not touch the batch
    # deterministic: a fresh cycle and a fresh critic give the same scores
    again = CRITICS.build(name, {}, robot=ROBOT, window=WINDOW)
    c2 = _cycle(seed, moving)
    again.prepare(c2)
    np.testing.assert_array_equal(again.score(c2), s)
    mask = critic.reject(cycle)
    assert mask is None or (np.asarray(mask).shape == s.shape and np.asarray(mask).dtype == bool)


@pytest.mark.parametrize("name", CRITICS.names())
def test_critic_scores_tell_samples_apart(name: str) -> None:
    # Over a few worlds every critic varies across the window somewhere: none is a constant.
    spread = 0.0
    # Nav2's conditional critics, set so that they score in these cycles (their thresholds).
    params = {"mppi-goal": {"threshold_to_consider": 100.0},
              "mppi-goal-angle": {"threshold_to_consider": 100.0},
              "mppi-path-align": {"offset_from_furthest": 0, "threshold_to_consider": 0.0},
              "mppi-path-angle": {"max_angle_to_furthest": 0.0, "threshold_to_consider": 0.0},
              }.get(name, {})
    for seed in range(4):
        cycle = _cycle(seed)
        c = CRITICS.build(name, params, robot=ROBOT, window=WINDOW)
        c.prepare(cycle)
        s = c.score(cycle)
        spread = max(spread, float(s.max() - s.min()))
    if name in ("mppi-constraint", "mppi-prefer-forward"):
        # Nav2's ConstraintCritic scores only motion beyond the limits and PreferForward only
        # reversing, which this forward-only diff-drive window never samples: constant here
        # (their values: tests/planning/mppi).
        assert spread == 0
        return
    assert spread > 0


@pytest.mark.parametrize("name", CRITICS.names())
def test_critic_refuses_unknown_and_bad_parameters(name: str) -> None:
    with pytest.raises(PlannerError, match="no parameter 'bogus'"):
        CRITICS.build(name, {"bogus": 1}, robot=ROBOT, window=WINDOW)
    for key in CRITICS.parameters(name):
        if key == "name":
            continue
        with pytest.raises(PlannerError):
            CRITICS.build(name, {key: float("nan")}, robot=ROBOT, window=WINDOW)


# -- rejection, four critics, a critic of one's own ----------------------------------------

class _NoTurnRight(CriticBase):
    """Test critic: forbids turning right, scores nothing."""

    default_name = "no-right"

    def score(self, cycle: Cycle) -> np.ndarray:
        return np.zeros(len(cycle.batch))

    def reject(self, cycle: Cycle) -> np.ndarray:
        return cycle.batch.commands[:, 1] < -1e-9


@pytest.fixture
def no_right():
    CRITICS.add("test-no-right", _NoTurnRight)
    yield "test-no-right"
    CRITICS.remove("test-no-right")


def _one_decision(planner):
    """One cycle in an open room, heading 34 deg left of a goal ahead."""
    occ = np.zeros((80, 100), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    known = OccupancyGrid(occ, 0.1)
    pose, goal = (1.0, 1.5, 0.6), (9.0, 1.5)
    planner.reset(Problem(pose, goal, known, ROBOT, WINDOW))
    d = planner.plan(Observation(0.0, pose, (0.4, 0.05), known, 0, ObstacleState.empty(), goal))
    assert d.status is PlanStatus.OK
    return d


def test_a_rejecting_critic_is_obeyed_and_counted(no_right) -> None:
    # A critic of one's own, registered from this file, used by name: nothing else changes.
    plain = _one_decision(make_planner("sampled", ROBOT, WINDOW))
    ruled = _one_decision(make_planner("sampled", ROBOT, WINDOW, {
        "critics": ["heading", "clearance", "velocity", no_right],
        "weights": [0.8, 0.1, 0.1, 0.1]}))
    assert plain.command[1] < 0  # unconstrained, this cycle turns right
    assert ruled.status is PlanStatus.OK and ruled.command[1] >= -1e-9
    assert ruled.rejected["no-right"] > 0
    assert ruled.n_admissible == plain.n_admissible - ruled.rejected["no-right"]


def test_a_four_critic_planner_from_a_scenario_file(tmp_path) -> None:
    src = tmp_path / "field.yaml"
    text = resources.files("fuzzydwa.scenario.bundled").joinpath("open-field.yaml").read_text()
    text = text.replace("planner_params: {dwa: {weights: [0.8, 0.1, 0.1]}}", "")
    text += ("\nplanner: sampled\nplanner_params:\n  sampled:\n"
             "    critics: [heading, clearance, velocity, {type: dist, name: progress, b: 2.0}]\n"
             "    weighting: {type: fuzzy, others: {progress: 0.1}}\n"
             "    target: {type: route, rejoin: true}\n    predict_obstacles: true\n")
    src.write_text(text)
    sc = load_scenario(src)
    planner = sc.planner()
    assert planner.inner.term_names == ("heading", "clearance", "velocity", "progress")
    ep = Simulator(sc.setup(0)).run(planner)
    assert ep.term_names == ("heading", "clearance", "velocity", "progress")
    assert ep.metrics["collisions"] == 0 and ep.metrics["success"]
    assert np.isfinite(ep.series["term_progress"][1:]).all()


def test_parts_refuse_inconsistent_assemblies() -> None:
    with pytest.raises(PlannerError, match="critic names must differ"):
        make_planner("sampled", ROBOT, WINDOW, {"critics": ["heading", "heading"],
                                                "weights": [1, 1]})
    with pytest.raises(PlannerError, match="2 numbers"):
        make_planner("sampled", ROBOT, WINDOW, {"critics": ["heading", "velocity"]})
    with pytest.raises(PlannerError, match="without a weight"):
        make_planner("sampled", ROBOT, WINDOW, {
            "critics": ["heading", "clearance", "velocity", "dist"], "weighting": "fuzzy"})
    with pytest.raises(PlannerError, match="unknown critic 'heding'.*did you mean 'heading'"):
        make_planner("sampled", ROBOT, WINDOW, {"critics": ["heding"], "weights": [1]})
    with pytest.raises(PlannerError, match="unknown target policy"):
        make_planner("sampled", ROBOT, WINDOW, {"target": "gaol"})


def test_the_presets_are_assemblies_of_parts() -> None:
    dwa = make_planner("dwa", ROBOT, WINDOW)
    fuzzy = make_planner("fuzzy-dwa", ROBOT, WINDOW)
    same = make_planner("sampled", ROBOT, WINDOW)  # defaults: classic DWA's parts
    assert type(dwa) is type(fuzzy) is SampledLocalPlanner
    assert dwa.term_names == same.term_names == ("heading", "clearance", "velocity")
    assert _one_decision(dwa).command == _one_decision(same).command
    assert fuzzy.term_names == ("heading", "dist", "velocity")
    assert {"fixed", "fuzzy"} <= set(WEIGHTINGS.names())
    assert {"goal", "route"} <= set(TARGETS.names())
    assert {"dwa", "astar-dwa", "fuzzy-dwa", "sampled"} <= set(PLANNERS.names())


# -- the registry ---------------------------------------------------------------------------

def test_registry_refuses_duplicates_suggests_names_and_checks_parameters() -> None:
    reg: Registry = Registry("widget", error=PlannerError, fixed=("robot",))

    @reg.register("gear")
    def gear(*, robot, teeth: int = 12):
        return ("gear", robot, teeth)

    with pytest.raises(PlannerError, match="'gear' is already registered"):
        reg.add("gear", gear)
    assert reg.build("gear", {"teeth": 3}, robot="r") == ("gear", "r", 3)
    with pytest.raises(PlannerError, match="unknown widget 'geer'.*did you mean 'gear'"):
        reg.get("geer")
    with pytest.raises(PlannerError, match="no parameter 'teth'; did you mean 'teeth'"):
        reg.build("gear", {"teth": 3}, robot="r")
    assert reg.parameters("gear") == ["teeth"] and reg.names() == ["gear"]


def test_a_factory_error_is_placed_once() -> None:
    reg: Registry = Registry("widget", error=PlannerError)

    @reg.register("gear")
    def gear(*, teeth: int = 12, where: str = "gear"):
        if teeth < 0:
            raise ConfigError(f"teeth must be >= 0, got {teeth}", where, "teeth")
        if teeth == 0:
            raise ValueError("no teeth")
        return teeth

    # an error that names the part's own place is not prefixed again
    with pytest.raises(PlannerError) as own:
        reg.build("gear", {"teeth": -1})
    assert str(own.value) == "gear: teeth must be >= 0, got -1"
    # one placed inside the part, or elsewhere, is nested under it
    with pytest.raises(PlannerError) as inside:
        reg.build("gear", {"teeth": -1, "where": "gear.axle"})
    assert str(inside.value) == "gear.axle: teeth must be >= 0, got -1"
    with pytest.raises(PlannerError) as other:
        reg.build("gear", {"teeth": -1, "where": "axle"})
    assert str(other.value) == "gear: axle: teeth must be >= 0, got -1"
    with pytest.raises(PlannerError) as plain:
        reg.build("gear", {"teeth": 0})
    assert str(plain.value) == "gear: no teeth"
    # the planners' own validation, through the planner registry
    with pytest.raises(PlannerError) as planner:
        make_planner("fuzzy-dwa", RobotConfig(), WindowConfig(), {"rest_horizon_s": -1})
    assert str(planner.value) == "fuzzy-dwa: rest_horizon_s must be >= 0, got -1"


def test_suggest_finds_the_closest_name_case_and_cutoff_as_asked() -> None:
    assert suggest("heding", ["heading", "clearance"]) == "; did you mean 'heading'?"
    assert suggest("zzz", ["heading"], " (allowed: heading)") == " (allowed: heading)"
    # fuzzy set names: case-insensitive, answered in the choice's own spelling
    assert suggest("Pm", ["PS", "PM", "PB"]) == ""
    assert suggest("Pm", ["PS", "PM", "PB"], ignore_case=True) == "; did you mean 'PM'?"
    # a lower cutoff reaches further (two-letter names differ by half their letters)
    assert suggest("PX", ["PM"]) == ""
    assert suggest("NX", ["PM"], cutoff=0.5) == ""
    assert suggest("PX", ["PM"], cutoff=0.5) == "; did you mean 'PM'?"
    assert suggest("PX", ["PM"], cutoff=0.9) == ""


def test_registry_imports_its_builtin_modules_only_when_asked(monkeypatch) -> None:
    import sys

    reg: Registry = Registry("thing", builtin=("json.tool",))
    monkeypatch.delitem(sys.modules, "json.tool", raising=False)
    assert "json.tool" not in sys.modules
    assert reg.names() == []
    assert "json.tool" in sys.modules


def test_critics_of_the_same_term_share_a_canonical_name_across_planners():
    from fuzzydwa.planning.parts.critics import critic_term
    from fuzzydwa.sim.simulator import planner_critic_terms

    dwa, fuzzy = make_planner("dwa", ROBOT, WINDOW), make_planner("fuzzy-dwa", ROBOT, WINDOW)
    # the records keep each planner's own names ...
    assert dwa.critic_names == ("heading", "clearance", "velocity")
    assert fuzzy.critic_names == ("heading", "dist", "velocity")
    # ... and the term each fills is the same: G = α·heading + β·dist + γ·velocity
    assert planner_critic_terms(dwa) == {"heading": "heading", "clearance": "dist",
                                         "velocity": "velocity"}
    assert planner_critic_terms(fuzzy) == {"heading": "heading", "dist": "dist",
                                           "velocity": "velocity"}
    # a user's critic without a term is its own; two critics of one planner on one term keep
    # their own names
    assert critic_term(CriticBase(robot=ROBOT, window=WINDOW, name="mine")) == "mine"
    both = make_planner("sampled", ROBOT, WINDOW, {
        "critics": ["heading", "passable-heading", "clearance"], "weights": [1, 1, 1]})
    assert planner_critic_terms(both) == {"heading": "heading",
                                          "passable-heading": "passable-heading",
                                          "clearance": "dist"}


# -- declared contracts: every part's optional members ------------------------------------

class _Debriefed(HeadingCritic):
    """The heading critic, also told of every episode and every decision (its kernel kept)."""

    def __init__(self, **kw) -> None:
        super().__init__(**kw)
        self.resets: list[Problem] = []
        self.decisions: list[object] = []

    def reset(self, problem: Problem) -> None:
        self.resets.append(problem)

    def debrief(self, decision) -> None:
        self.decisions.append(decision)


@pytest.mark.parametrize("fuse", [True, False])
def test_a_critic_is_reset_every_episode_and_debriefed_every_cycle(fuse: bool) -> None:
    base = make_planner("sampled", ROBOT, WINDOW)
    critic = _Debriefed(robot=ROBOT, window=WINDOW)
    planner = SampledLocalPlanner(name="told", robot=ROBOT, window=WINDOW,
                                  critics=[critic, *base.critics[1:]],
                                  weighting=base.weighting, targeting=base.targeting)
    planner.fuse = fuse
    assert planner._fused_cycle() is not None  # reset and debrief keep the kernel
    occ = np.zeros((80, 100), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    known = OccupancyGrid(occ, 0.1)
    pose, goal = (1.0, 1.5, 0.6), (9.0, 1.5)
    problem = Problem(pose, goal, known, ROBOT, WINDOW)
    planner.reset(problem)
    got = [planner.plan(Observation(0.1 * t, pose, (0.4, 0.05), known, 0,
                                    ObstacleState.empty(), goal)) for t in range(3)]
    assert critic.resets == [problem]
    assert len(critic.decisions) == 3
    assert all(a is b for a, b in zip(critic.decisions, got, strict=True))
    planner.reset(problem)
    assert len(critic.resets) == 2


class _Bare:
    """A critic with only the members the protocol had before its hooks were declared."""

    name = "bare"

    def prepare(self, cycle: Cycle) -> None:
        pass

    def score(self, cycle: Cycle) -> np.ndarray:
        return np.zeros(len(cycle.batch))

    def reject(self, cycle: Cycle) -> None:
        return None


def test_a_part_without_the_contracts_hooks_is_refused_by_name() -> None:
    base = make_planner("sampled", ROBOT, WINDOW)
    with pytest.raises(PlannerError, match=r"critic 1 \(_Bare\) lacks debrief, fused_term, "
                                           r"reset of the Critic contract"):
        SampledLocalPlanner(name="p", robot=ROBOT, window=WINDOW,
                            critics=[base.critics[0], _Bare()], weighting=base.weighting,
                            targeting=base.targeting)
    with pytest.raises(PlannerError, match="target .* lacks .*can_replan"):
        SampledLocalPlanner(name="p", robot=ROBOT, window=WINDOW, critics=base.critics,
                            weighting=base.weighting, targeting=object())
    # the bases give the defaults: a target policy of one's own that aims at the goal
    class Aim(TargetPolicyBase):
        def reset(self, problem: Problem) -> None:
            pass

        def target(self, obs: Observation) -> tuple[float, float]:
            return obs.goal_xy

    p = SampledLocalPlanner(name="p", robot=ROBOT, window=WINDOW, critics=base.critics,
                            weighting=base.weighting, targeting=Aim())
    assert not p.can_replan and p.subgoal_index is None and p.global_path is None
    assert _one_decision(p).command == _one_decision(base).command


class _PreferRight:
    """A sample scale of one's own: every end point but the rightmost counts a fifth."""

    name = "prefer-right"

    def __init__(self) -> None:
        self.resets = self.updates = 0

    def reset(self, problem: Problem | None = None) -> None:
        self.resets += 1

    def update(self, obs: Observation) -> None:
        self.updates += 1

    def factor(self, ex: np.ndarray, ey: np.ndarray, radius_m: float) -> np.ndarray:
        return np.where(ey <= ey.min() + 1e-9, 1.0, 0.2)


@pytest.mark.parametrize("fuse", [True, False])
def test_a_sample_scale_ranks_samples_alike_in_both_paths(fuse: bool) -> None:
    base = make_planner("sampled", ROBOT, WINDOW)
    plain = _one_decision(base)
    scale = _PreferRight()
    scaled = SampledLocalPlanner(name="s", robot=ROBOT, window=WINDOW, critics=base.critics,
                                 weighting=base.weighting, targeting=base.targeting,
                                 scales=[scale])
    scaled.fuse = fuse
    d = _one_decision(scaled)
    assert scale.resets == scale.updates == 1
    assert d.command != plain.command  # the scale changed the choice ...
    assert d.n_admissible == plain.n_admissible  # ... and rejected nothing
    other = SampledLocalPlanner(name="s", robot=ROBOT, window=WINDOW, critics=base.critics,
                                weighting=base.weighting, targeting=base.targeting,
                                scales=[_PreferRight()])
    other.fuse = not fuse
    assert _one_decision(other) == d  # the fused cycle and the parts agree
