import math

import numpy as np
import pytest

from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.errors import ConfigError
from fuzzydwa.fuzzy import FuzzyWeightController
from fuzzydwa.planning.presets.factory import make_planner
from fuzzydwa.planning.presets.fuzzy_dwa import ImprovedTerms, improved_terms
from fuzzydwa.tune.space import GROUPS, PARAMETERS, SearchSpace, breakpoints


def assert_valid(space: SearchSpace, values: dict) -> FuzzyWeightController:
    ctrl = space.controller(values)
    xs_cache = {}
    for var in (*ctrl.inputs, *ctrl.outputs):
        lo, hi = var.domain
        ps, pm, pb = var.sets
        t1, t2, t3 = pm.points
        assert lo < t1 < t2 < t3 < hi, (var.name, pm.points)
        assert ps.points == (lo, lo, t1, t2) and pb.points == (t2, t3, hi, hi)
        xs = xs_cache.setdefault(var.domain, np.linspace(lo, hi, 301))
        total = ps(xs) + pm(xs) + pb(xs)
        np.testing.assert_allclose(total, 1.0, atol=1e-12)  # a Ruspini partition: no gaps
    # The controller is a valid YAML document and evaluates anywhere to its domains.
    again = FuzzyWeightController.from_dict(ctrl.to_dict())
    assert again == ctrl
    rng = np.random.default_rng(0)
    w = ctrl(rng.uniform(0, 5, 64), rng.uniform(0, 3, 64))
    assert np.all(np.isfinite(w)) and np.all((w >= 0) & (w <= 1))
    settings = space.settings(values)
    ImprovedTerms(**settings["terms"])
    assert 0 < settings["max_gamma"] <= 1
    return ctrl


def test_the_space_is_declared_once_with_every_improved_term():
    counts = {g: sum(p.group == g for p in PARAMETERS) for g in GROUPS}
    assert counts == {"membership": 20, "rules": 27, "gamma": 1, "terms": 9}
    names = [p.name for p in PARAMETERS]
    assert len(set(names)) == len(names)
    import dataclasses
    assert {f"terms.{f.name}" for f in dataclasses.fields(ImprovedTerms)} == \
        {p.name for p in PARAMETERS if p.group == "terms"}


def test_random_draws_always_give_a_valid_controller_and_planner():
    space = SearchSpace.default()
    rng = np.random.default_rng(1)
    for i in range(300):
        values = space.draw(rng)
        assert_valid(space, values)
        if i % 50 == 0:  # the planner accepts the parameters as a campaign passes them
            planner = make_planner("fuzzy-dwa", RobotConfig(), WindowConfig(),
                                   space.planner_params(values))
            assert planner.weighting.max_gamma == pytest.approx(values["max_gamma"])
            assert improved_terms(planner).a == pytest.approx(values["terms.a"])


def test_optuna_samplers_and_the_range_edges_give_valid_controllers():
    optuna = pytest.importorskip("optuna")
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    space = SearchSpace.default()
    for sampler in (optuna.samplers.TPESampler(seed=3, n_startup_trials=5),
                    optuna.samplers.RandomSampler(seed=4)):
        study = optuna.create_study(direction="maximize", sampler=sampler)
        for _ in range(25):
            trial = study.ask()
            values = space.suggest(trial)
            ctrl = assert_valid(space, values)
            study.tell(trial, float(ctrl(1.0, 0.5)[0, 0]))  # any signal for TPE to follow
    # Extreme gaps: one at the top of its range, the others at the bottom, and vice versa.
    for hot in range(4):
        for lo, hi in ((0.1, 1.0), (1.0, 0.1)):
            values = space.draw(np.random.default_rng(hot))
            for var in ("dist_goal", "dist_obstacle", "alpha", "beta", "gamma"):
                for k in range(4):
                    values[f"mf.{var}.gap{k}"] = hi if k == hot else lo
            assert_valid(space, values)


def test_the_paper_point_is_the_paper_planner():
    space = SearchSpace.default()
    values = space.complete(space.paper_values())
    assert space.controller(values) == FuzzyWeightController.paper()
    assert space.settings(values) == {"max_gamma": 0.3,
                                      "terms": ImprovedTerms().__dict__}
    assert breakpoints((0.0, 4.0), [0.5] * 4) == (1.0, 2.0, 3.0)


def test_a_space_file_fixes_narrows_and_switches_off_groups(tmp_path):
    path = tmp_path / "space.yaml"
    path.write_text("search: [rules, gamma]\nfixed: {rule.PS.PS.alpha: PM}\n"
                    "ranges: {max_gamma: [0.2, 0.5], terms.a: [0.5, 2.0]}\n")
    space = SearchSpace.from_file(path)
    searched = {p.name: p for p in space.searched}
    assert "rule.PS.PS.alpha" not in searched and space.fixed["rule.PS.PS.alpha"] == "PM"
    assert (searched["max_gamma"].low, searched["max_gamma"].high) == (0.2, 0.5)
    assert "terms.a" in searched  # a range makes a parameter searched
    assert space.fixed["terms.b"] == 1.0 and space.fixed["mf.alpha.gap0"] == 0.5
    assert len(searched) == 26 + 1 + 1
    rng = np.random.default_rng(0)
    for _ in range(20):
        values = space.draw(rng)
        assert values["rule.PS.PS.alpha"] == "PM" and 0.2 <= values["max_gamma"] <= 0.5
        assert_valid(space, values)
    assert space.key != SearchSpace.default().key


@pytest.mark.parametrize(("text", "needle"), [
    ("fixed: {terms.aa: 1.0}", "unknown parameter 'terms.aa'; did you mean 'terms.a'?"),
    ("ranges: {max_gama: [0.1, 0.2]}", "did you mean 'max_gamma'"),
    ("search: [rule]", "unknown group 'rule' (groups: membership, rules, gamma, terms); did you "
                       "mean 'rules'?"),
    ("serch: [rules]", "unknown key 'serch' (allowed: search, fixed, ranges); did you mean "
                       "'search'?"),
    ("ranges: {rule.PS.PS.alpha: [0, 1]}", "categorical; it takes no range"),
    ("ranges: {max_gamma: [0.5, 0.2]}", "low < high"),
    ("ranges: {terms.blocked_floor: [0.5, 2.0]}", "must be in [0, 1]"),
    ("fixed: {rule.PS.PS.alpha: PX}", "must be one of PS, PM, PB"),
    ("fixed: {terms.sectors: 2.5}", "must be an integer"),
    ("search: []\nfixed: {}", "nothing left to search"),
])
def test_bad_space_files_name_the_problem(tmp_path, text, needle):
    path = tmp_path / "space.yaml"
    path.write_text(text + "\n")
    with pytest.raises(ConfigError) as info:
        SearchSpace.from_file(path)
    assert needle in str(info.value)
    assert str(path) in str(info.value)


def test_gaps_are_scale_free():
    a = breakpoints((0.0, 2.0), [0.2, 0.4, 0.6, 0.8])
    b = breakpoints((0.0, 2.0), [0.1, 0.2, 0.3, 0.4])
    assert all(math.isclose(x, y) for x, y in zip(a, b, strict=True))
    assert a == pytest.approx((0.2, 0.6, 1.2))


def test_mppi_space_is_its_critics_weights_and_temperature_around_nav2():
    from fuzzydwa.planning.mppi.planner import NAV2_CRITICS
    space = SearchSpace.default("mppi")
    names = [p.name for p in space.searched]
    assert names == [f"critics.{c['type']}.cost_weight" for c in NAV2_CRITICS] + ["temperature"]
    # trial 0 is nav2_bringup's planner: the default mppi, critic for critic
    robot, window = RobotConfig(), WindowConfig()
    nav2 = make_planner("mppi", robot, window, space.planner_params(space.default_values()))
    default = make_planner("mppi", robot, window)
    assert nav2.weights == default.weights == tuple(c["cost_weight"] for c in NAV2_CRITICS)
    assert nav2.settings == default.settings
    # every draw stays within a quarter to four times Nav2's weight and builds a planner
    rng = np.random.default_rng(3)
    for _ in range(5):
        values = space.draw(rng)
        planner = make_planner("mppi", robot, window, space.planner_params(values))
        for c, w in zip(NAV2_CRITICS, planner.weights, strict=True):
            assert c["cost_weight"] / 4 <= w <= 4 * c["cost_weight"]
            assert w == values[f"critics.{c['type']}.cost_weight"]
        assert planner.settings.temperature == values["temperature"]
        assert 0.1 <= values["temperature"] <= 1.0


def test_mppi_space_files_know_only_mppi_parameters(tmp_path):
    f = tmp_path / "space.yaml"
    f.write_text("search: [critics]\nfixed: {critics.mppi-cost.cost_weight: 2.0}\n")
    space = SearchSpace.from_file(f, "mppi")
    assert len(space.searched) == 7 and space.fixed["temperature"] == 0.3
    assert space.planner_params(space.complete(space.paper_values()))["critics"][1][
        "cost_weight"] == 2.0
    f.write_text("fixed: {critics.mppi-cost.cost_wieght: 2.0}\n")
    with pytest.raises(ConfigError, match="did you mean 'critics.mppi-cost.cost_weight'"):
        SearchSpace.from_file(f, "mppi")
    f.write_text("fixed: {terms.a: 2.0}\n")
    with pytest.raises(ConfigError, match="unknown parameter 'terms.a'"):
        SearchSpace.from_file(f, "mppi")
    with pytest.raises(ConfigError, match="no search space for 'sampled'"):
        SearchSpace.default("sampled")
