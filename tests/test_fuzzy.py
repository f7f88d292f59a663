"""Tests for fuzzydwa.fuzzy: agreement with scikit-fuzzy, hand-derived values, config validation."""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
import skfuzzy as fuzz
import yaml
from skfuzzy import control as skctrl

from fuzzydwa.errors import ConfigError
from fuzzydwa.fuzzy import (
    INPUT_NAMES,
    OUTPUT_NAMES,
    FuzzyRule,
    FuzzyVariable,
    FuzzyWeightController,
    MembershipFunction,
    paper_yaml_path,
)

# scikit-fuzzy 0.5 calls np.maximum with a positional ``out``; not ours to fix.
pytestmark = pytest.mark.filterwarnings("ignore:Passing more than 2 positional:DeprecationWarning")

STEP = 0.0005  # scikit-fuzzy universe resolution, in the variable's unit
TOL = 1e-3


# ---------------------------------------------------------------------------------------------
# scikit-fuzzy references built from the same rule base
# ---------------------------------------------------------------------------------------------
def _universe(var: FuzzyVariable) -> np.ndarray:
    lo, hi = var.domain
    return np.linspace(lo, hi, int(round((hi - lo) / STEP)) + 1)


def _sk_mf(universe: np.ndarray, mf: MembershipFunction) -> np.ndarray:
    if mf.kind == "trapezoid":
        return fuzz.trapmf(universe, list(mf.points))
    return fuzz.trimf(universe, list(mf.points))


def _sk_simulation(c: FuzzyWeightController) -> skctrl.ControlSystemSimulation:
    """One skfuzzy.control simulation (min AND/implication, max aggregation, centroid)."""
    ants = []
    for var in c.inputs:
        ant = skctrl.Antecedent(_universe(var), var.name)
        for mf in var.sets:
            ant[mf.name] = _sk_mf(ant.universe, mf)
        ants.append(ant)
    cons = []
    for var in c.outputs:
        con = skctrl.Consequent(_universe(var), var.name, defuzzify_method="centroid")
        for mf in var.sets:
            con[mf.name] = _sk_mf(con.universe, mf)
        cons.append(con)
    rules = [
        skctrl.Rule(
            ants[0][r.antecedent[0]] & ants[1][r.antecedent[1]],
            [cons[i][r.consequent[i]] for i in range(3)],
        )
        for r in c.rules
    ]
    return skctrl.ControlSystemSimulation(skctrl.ControlSystem(rules), cache=False)


def _sk_control(sim: skctrl.ControlSystemSimulation, points: np.ndarray) -> np.ndarray:
    out = np.empty((len(points), 3))
    for i, (dg, do) in enumerate(points):
        sim.input["dist_goal"] = float(dg)
        sim.input["dist_obstacle"] = float(do)
        sim.compute()
        out[i] = [sim.output[name] for name in OUTPUT_NAMES]
    return out


def _sk_lowlevel(c: FuzzyWeightController, points: np.ndarray) -> np.ndarray:
    """The same Mamdani inference with scikit-fuzzy's building blocks (no control graph).

    Fuzzification with ``interp_membership``, AND/implication with ``np.fmin``, aggregation with
    ``np.fmax`` and ``skfuzzy.defuzz(..., "centroid")`` on the sampled universe.
    """
    in_u = [_universe(v) for v in c.inputs]
    in_mfs = [{mf.name: _sk_mf(u, mf) for mf in v.sets}
              for u, v in zip(in_u, c.inputs, strict=True)]
    out_u = [_universe(v) for v in c.outputs]
    out_mfs = [{mf.name: _sk_mf(u, mf) for mf in v.sets}
               for u, v in zip(out_u, c.outputs, strict=True)]
    out = np.empty((len(points), 3))
    for i, point in enumerate(points):
        x = [float(np.clip(p, *v.domain)) for p, v in zip(point, c.inputs, strict=True)]
        mu = [{n: fuzz.interp_membership(in_u[j], m, x[j]) for n, m in in_mfs[j].items()}
              for j in range(2)]
        for o in range(3):
            agg = np.zeros_like(out_u[o])
            for r in c.rules:
                strength = np.fmin(mu[0][r.antecedent[0]], mu[1][r.antecedent[1]])
                agg = np.fmax(agg, np.fmin(strength, out_mfs[o][r.consequent[o]]))
            out[i, o] = fuzz.defuzz(out_u[o], agg, "centroid")
    return out


@pytest.fixture(scope="module")
def paper() -> FuzzyWeightController:
    return FuzzyWeightController.paper()


@pytest.fixture(scope="module")
def sk_paper(paper: FuzzyWeightController) -> skctrl.ControlSystemSimulation:
    return _sk_simulation(paper)


def _random_points(n: int, seed: int, c: FuzzyWeightController) -> np.ndarray:
    rng = np.random.default_rng(seed)
    (g0, g1), (o0, o1) = c.inputs[0].domain, c.inputs[1].domain
    return np.column_stack([rng.uniform(g0, g1, n), rng.uniform(o0, o1, n)])


def _edge_points(c: FuzzyWeightController) -> np.ndarray:
    """Corners, points along every domain edge and every input breakpoint, all combined."""
    axes = []
    for var in c.inputs:
        pts = {var.domain[0], var.domain[1]}
        for mf in var.sets:
            pts.update(mf.points)
        pts.update(np.linspace(*var.domain, 9))
        axes.append(sorted(pts))
    g, o = np.meshgrid(axes[0], axes[1], indexing="ij")
    return np.column_stack([g.ravel(), o.ravel()])


# ---------------------------------------------------------------------------------------------
# The paper's controller
# ---------------------------------------------------------------------------------------------
SPEC_TABLE = {
    ("PS", "PS"): ("PB", "PM", "PS"), ("PS", "PM"): ("PB", "PM", "PS"),
    ("PS", "PB"): ("PB", "PS", "PS"), ("PM", "PS"): ("PS", "PB", "PS"),
    ("PM", "PM"): ("PM", "PM", "PS"), ("PM", "PB"): ("PM", "PS", "PB"),
    ("PB", "PS"): ("PS", "PB", "PS"), ("PB", "PM"): ("PM", "PM", "PM"),
    ("PB", "PB"): ("PB", "PS", "PB"),
}


def test_paper_rule_base_is_table_1(paper: FuzzyWeightController) -> None:
    assert len(paper.rules) == 9
    assert {r.antecedent: r.consequent for r in paper.rules} == SPEC_TABLE


def test_paper_membership_functions_are_spec_defaults(paper: FuzzyWeightController) -> None:
    def sets(var: FuzzyVariable) -> dict[str, tuple[str, tuple[float, ...]]]:
        return {mf.name: (mf.kind, mf.points) for mf in var.sets}

    assert [v.name for v in paper.inputs] == ["dist_goal", "dist_obstacle"]
    assert [v.name for v in paper.outputs] == ["alpha", "beta", "gamma"]
    assert paper.inputs[0].domain == (0.0, 4.0)
    assert sets(paper.inputs[0]) == {"PS": ("trapezoid", (0, 0, 1, 2)),
                                     "PM": ("triangle", (1, 2, 3)),
                                     "PB": ("trapezoid", (2, 3, 4, 4))}
    assert paper.inputs[1].domain == (0.0, 2.0)
    assert sets(paper.inputs[1]) == {"PS": ("trapezoid", (0, 0, 0.5, 1)),
                                     "PM": ("triangle", (0.5, 1, 1.5)),
                                     "PB": ("trapezoid", (1, 1.5, 2, 2))}
    for var in paper.outputs:
        assert var.domain == (0.0, 1.0)
        assert sets(var) == {"PS": ("trapezoid", (0, 0, 0.25, 0.5)),
                             "PM": ("triangle", (0.25, 0.5, 0.75)),
                             "PB": ("trapezoid", (0.5, 0.75, 1, 1))}


def test_bundled_yaml_equals_paper(paper: FuzzyWeightController) -> None:
    loaded = FuzzyWeightController.from_yaml(paper_yaml_path())
    assert loaded == paper
    pts = _random_points(500, 7, paper)
    np.testing.assert_array_equal(loaded(pts[:, 0], pts[:, 1]), paper(pts[:, 0], pts[:, 1]))


def _centroid(pieces: list[tuple[Fraction, Fraction]]) -> float:
    """Centroid of a shape given as (area, centroid x) pieces."""
    area = sum(a for a, _ in pieces)
    return float(sum(a * x for a, x in pieces) / area)


F = Fraction
# Trapezoid (0.5, 0.75, 1, 1) at full height: rising triangle + rectangle.
PB_FULL = _centroid([(F(1, 8), F(1, 2) + F(2, 3) * F(1, 4)), (F(1, 4), F(7, 8))])
PS_FULL = 1.0 - PB_FULL  # mirror image of PB
# PB clipped at 1/2: triangle from 0.5 to 0.625 (height 1/2) + rectangle [0.625, 1] x 1/2.
PB_HALF = _centroid([(F(1, 2) * F(1, 8) * F(1, 2), F(1, 2) + F(2, 3) * F(1, 8)),
                     (F(3, 8) * F(1, 2), F(13, 16))])
# max(PS, PM) both clipped at 1/2: rectangle [0, 0.625] x 1/2 + falling triangle to 0.75.
PS_PM_HALF = _centroid([(F(5, 8) * F(1, 2), F(5, 16)),
                        (F(1, 2) * F(1, 8) * F(1, 2), F(5, 8) + F(1, 3) * F(1, 8))])


@pytest.mark.parametrize(
    ("dist_goal", "dist_obstacle", "expected"),
    [
        # Only (PS, PB) fires, at 1: PB / PS / PS at full height.
        (0.0, 2.0, (PB_FULL, PS_FULL, PS_FULL)),
        # Only (PB, PB) fires: PB / PS / PB.
        (4.0, 2.0, (PB_FULL, PS_FULL, PB_FULL)),
        # Only (PM, PM) fires: PM is a symmetric triangle around 0.5.
        (2.0, 1.0, (0.5, 0.5, PS_FULL)),
        # Only (PM, PS) fires: PS / PB / PS.
        (2.0, 0.0, (PS_FULL, PB_FULL, PS_FULL)),
        # dist_obstacle 1.25 is PM 1/2, PB 1/2: (PS,PM) -> PB PM PS and (PS,PB) -> PB PS PS at 1/2.
        (0.5, 1.25, (PB_HALF, PS_PM_HALF, 1.0 - PB_HALF)),
    ],
)
def test_hand_derived_values(paper: FuzzyWeightController, dist_goal: float,
                             dist_obstacle: float, expected: tuple[float, float, float]) -> None:
    assert PB_FULL == pytest.approx(29 / 36)
    got = paper(dist_goal, dist_obstacle)
    np.testing.assert_allclose(got[0], expected, rtol=0, atol=1e-12)


def test_agrees_with_skfuzzy_control_random(paper: FuzzyWeightController,
                                            sk_paper: skctrl.ControlSystemSimulation) -> None:
    pts = _random_points(1000, 20230, paper)  # the 1,000 inputs, all through control
    ref = _sk_control(sk_paper, pts)
    got = paper(pts[:, 0], pts[:, 1])
    assert np.max(np.abs(got - ref)) <= TOL


def test_agrees_with_skfuzzy_control_edges(paper: FuzzyWeightController,
                                           sk_paper: skctrl.ControlSystemSimulation) -> None:
    pts = _edge_points(paper)
    assert len(pts) >= 80
    ref = _sk_control(sk_paper, pts)
    got = paper(pts[:, 0], pts[:, 1])
    assert np.max(np.abs(got - ref)) <= TOL


def test_agrees_with_skfuzzy_building_blocks_random(paper: FuzzyWeightController) -> None:
    pts = _random_points(800, 8260, paper)  # more inputs, through skfuzzy's building blocks
    ref = _sk_lowlevel(paper, pts)
    got = paper(pts[:, 0], pts[:, 1])
    assert np.max(np.abs(got - ref)) <= TOL


def _custom() -> FuzzyWeightController:
    """Uneven, overlapping sets (three output sets overlap at once) and a four-set output."""
    dg = FuzzyVariable("dist_goal", (0.0, 4.0), (
        MembershipFunction("near", "trapezoid", (0.0, 0.0, 0.5, 2.5)),
        MembershipFunction("mid", "triangle", (0.3, 1.7, 3.9)),
        MembershipFunction("far", "trapezoid", (1.5, 3.5, 4.0, 4.0)),
    ))
    do = FuzzyVariable.uniform("dist_obstacle", (0.0, 2.0), ("S", "B"))
    alpha = FuzzyVariable("alpha", (0.0, 1.0), (
        MembershipFunction("lo", "trapezoid", (0.0, 0.1, 0.3, 0.9)),
        MembershipFunction("md", "triangle", (0.2, 0.45, 0.95)),
        MembershipFunction("hi", "trapezoid", (0.4, 0.9, 1.0, 1.0)),
    ))
    beta = FuzzyVariable("beta", (0.1, 0.7), (
        MembershipFunction("lo", "triangle", (0.1, 0.1, 0.5)),
        MembershipFunction("hi", "triangle", (0.3, 0.7, 0.7)),
    ))
    gamma = FuzzyVariable.uniform("gamma", (0.0, 1.0), ("a", "b", "c", "d"))
    table = [
        ("near", "S", "hi", "lo", "a"), ("near", "B", "md", "hi", "d"),
        ("mid", "S", "lo", "hi", "b"), ("mid", "B", "hi", "lo", "c"),
        ("far", "S", "md", "hi", "a"), ("far", "B", "lo", "lo", "d"),
    ]
    rules = tuple(FuzzyRule((r[0], r[1]), (r[2], r[3], r[4])) for r in table)
    return FuzzyWeightController((dg, do), (alpha, beta, gamma), rules)


def test_custom_controller_agrees_with_skfuzzy() -> None:
    c = _custom()
    pts = np.vstack([_random_points(60, 3, c), _edge_points(c)])
    ref = _sk_control(_sk_simulation(c), pts)
    got = c(pts[:, 0], pts[:, 1])
    assert np.max(np.abs(got - ref)) <= TOL
    more = _random_points(240, 4, c)
    assert np.max(np.abs(c(more[:, 0], more[:, 1]) - _sk_lowlevel(c, more))) <= TOL


# ---------------------------------------------------------------------------------------------
# Evaluation contract
# ---------------------------------------------------------------------------------------------
def test_inputs_saturate(paper: FuzzyWeightController) -> None:
    do = np.linspace(0.0, 2.0, 21)
    np.testing.assert_array_equal(paper(np.full(21, 20.0), do), paper(np.full(21, 4.0), do))
    np.testing.assert_array_equal(paper(np.full(21, np.inf), do), paper(np.full(21, 4.0), do))
    dg = np.linspace(0.0, 4.0, 21)
    np.testing.assert_array_equal(paper(dg, np.full(21, 7.5)), paper(dg, np.full(21, 2.0)))
    np.testing.assert_array_equal(paper(dg, np.full(21, -1.0)), paper(dg, np.full(21, 0.0)))


def test_nan_input_raises(paper: FuzzyWeightController) -> None:
    with pytest.raises(ValueError, match=r"dist_obstacle is NaN at index 2"):
        paper([1.0, 2.0, 3.0], [0.5, 0.5, math.nan])
    with pytest.raises(ValueError, match=r"dist_goal is NaN at index 0"):
        paper(math.nan, 1.0)


def test_shapes_and_dtype(paper: FuzzyWeightController) -> None:
    assert paper(1.0, 1.0).shape == (1, 3)
    out = paper(np.linspace(0, 4, 7), np.linspace(0, 2, 7))
    assert out.shape == (7, 3) and out.dtype == np.float64
    assert paper(np.linspace(0, 4, 5), 0.3).shape == (5, 3)  # broadcast
    assert paper(np.array([], dtype=float), np.array([], dtype=float)).shape == (0, 3)
    np.testing.assert_array_equal(paper([1, 2], [1, 1]), paper([1.0, 2.0], [1.0, 1.0]))
    with pytest.raises(ValueError, match="1-D"):
        paper(np.ones((2, 2)), np.ones((2, 2)))


def test_batch_equals_one_by_one(paper: FuzzyWeightController) -> None:
    pts = _random_points(50, 11, paper)
    batch = paper(pts[:, 0], pts[:, 1])
    single = np.vstack([paper(g, o) for g, o in pts])
    np.testing.assert_array_equal(batch, single)


def test_never_nan_and_within_domain(paper: FuzzyWeightController) -> None:
    g, o = np.meshgrid(np.linspace(-1, 5, 241), np.linspace(-1, 3, 161), indexing="ij")
    out = paper(g.ravel(), o.ravel())
    assert np.all(np.isfinite(out))
    assert np.all((out >= 0.0) & (out <= 1.0))
    # Centroids of clipped sets never reach the domain ends.
    assert out.min() >= PS_FULL - 1e-12 and out.max() <= PB_FULL + 1e-12


def test_no_rule_fires_gives_domain_midpoints() -> None:
    dg = FuzzyVariable("dist_goal", (0.0, 4.0),
                       (MembershipFunction("PS", "trapezoid", (0.0, 0.0, 1.0, 2.0)),))
    do = FuzzyVariable.uniform("dist_obstacle", (0.0, 2.0))
    outs = (FuzzyVariable.uniform("alpha", (0.0, 1.0)), FuzzyVariable.uniform("beta", (0.2, 0.6)),
            FuzzyVariable.uniform("gamma", (0.0, 0.3)))
    c = FuzzyWeightController((dg, do), outs, (FuzzyRule(("PS", "PB"), ("PB", "PS", "PM")),))
    np.testing.assert_allclose(c([3.0, 4.0], [2.0, 2.0]), [[0.5, 0.4, 0.15]] * 2, atol=1e-15)
    fired = c(0.0, 2.0)[0]
    assert fired[0] == pytest.approx(PB_FULL)
    assert fired[2] == pytest.approx(0.15)  # PM triangle of [0, 0.3] is symmetric about 0.15


def test_rectangular_sets_are_exact() -> None:
    """Sets with two vertical edges have no sloped piece; the aggregate is piecewise constant."""
    rect = (MembershipFunction("lo", "trapezoid", (0.0, 0.0, 0.5, 0.5)),
            MembershipFunction("hi", "trapezoid", (0.5, 0.5, 1.0, 1.0)))
    dg = FuzzyVariable.uniform("dist_goal", (0.0, 4.0), ("S", "B"))
    do = FuzzyVariable.uniform("dist_obstacle", (0.0, 2.0), ("S", "B"))
    outs = tuple(FuzzyVariable(n, (0.0, 1.0), rect) for n in OUTPUT_NAMES)
    rules = (FuzzyRule(("S", "S"), ("lo", "lo", "hi")), FuzzyRule(("B", "S"), ("hi", "lo", "hi")))
    c = FuzzyWeightController((dg, do), (outs[0], outs[1], outs[2]), rules)
    # Two sets on [0, 4] (q = 4/3): S falls from 1 at 4/3 to 0 at 8/3, so S(2) = B(2) = 1/2;
    # dist_obstacle 0 is S = 1. alpha: lo at a, hi at b; beta: lo only; gamma: hi only.
    a, b = 0.5, 0.5
    np.testing.assert_allclose(c(2.0, 0.0)[0], [(a * 0.125 + b * 0.375) / (0.5 * a + 0.5 * b),
                                                0.25, 0.75], atol=1e-12)
    a, b = 0.75, 0.25  # dist_goal 5/3: S = 3/4, B = 1/4
    np.testing.assert_allclose(c(5.0 / 3.0, 0.0)[0, 0], (a * 0.125 + b * 0.375) / (0.5 * (a + b)),
                               atol=1e-12)


def test_membership_function_matches_skfuzzy() -> None:
    x = np.linspace(-0.5, 4.5, 2001)
    for mf in [MembershipFunction("a", "trapezoid", (0.0, 0.0, 1.0, 2.0)),
               MembershipFunction("b", "triangle", (1.0, 2.0, 3.0)),
               MembershipFunction("c", "trapezoid", (2.0, 3.0, 4.0, 4.0)),
               MembershipFunction("d", "trapezoid", (0.5, 1.5, 1.5, 3.0))]:
        np.testing.assert_allclose(mf(x), _sk_mf(x, mf), atol=1e-12)


# ---------------------------------------------------------------------------------------------
# YAML and validation
# ---------------------------------------------------------------------------------------------
def test_yaml_round_trip(tmp_path, paper: FuzzyWeightController) -> None:
    c = _custom()
    path = tmp_path / "custom.yaml"
    c.to_yaml(path)
    back = FuzzyWeightController.from_yaml(path)
    assert back == c and back != paper
    pts = _random_points(100, 5, c)
    np.testing.assert_array_equal(back(pts[:, 0], pts[:, 1]), c(pts[:, 0], pts[:, 1]))
    assert FuzzyWeightController.from_dict(paper.to_dict()) == paper


def _paper_dict() -> dict:
    return yaml.safe_load(paper_yaml_path().read_text())


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda d: d.update(rule=d.pop("rules")),
         r"unknown key 'rule' \(allowed: .*\); did you mean 'rules'\?"),
        (lambda d: d["inputs"]["dist_goal"].update(domian=[0, 4]),
         r"unknown key 'domian' \(allowed: domain, sets\); did you mean 'domain'\?"),
        (lambda d: d["inputs"].update(dist_gaol=d["inputs"].pop("dist_goal")),
         r"did you mean 'dist_goal'"),
        (lambda d: d["outputs"]["beta"]["sets"]["PS"].update(pionts=[0, 1]),
         r"outputs\.beta\.sets\.PS: unknown key 'pionts' .*; did you mean 'points'\?"),
        (lambda d: d["rules"][3].update(alhpa="PS"), r"rules\[3\].*did you mean 'alpha'"),
        (lambda d: d["outputs"].pop("gamma"), r"outputs: missing key 'gamma'"),
        (lambda d: d["rules"][0].update(alpha="PX"),
         r"rule 1: alpha has no set 'PX' \(known: PS, PM, PB\)"),
        (lambda d: d["rules"][2].update(beta="Pm"), r"did you mean 'PM'"),
        (lambda d: d["rules"].append(dict(d["rules"][0])), r"rule 10: repeats the antecedent"),
        (lambda d: d.update(rules=[]), r"rule base is empty"),
        (lambda d: d["inputs"]["dist_obstacle"]["sets"]["PB"].update(points=[1, 1.5, 2, 2.5]),
         r"dist_obstacle.*leave the domain"),
        (lambda d: d["inputs"]["dist_goal"]["sets"]["PM"].update(points=[1, 3, 2]),
         r"dist_goal\.sets\.PM: points must be sorted"),
        (lambda d: d["inputs"]["dist_goal"]["sets"]["PM"].update(points=[1, 2, 3, 4]),
         r"a triangle needs 3 points, got 4"),
        (lambda d: d["inputs"]["dist_goal"]["sets"]["PM"].update(kind="triangel"),
         r"did you mean 'triangle'"),
        (lambda d: d["inputs"]["dist_goal"]["sets"]["PM"].update(points=[1, "x", 3]),
         r"points must be numbers"),
        (lambda d: d["inputs"]["dist_goal"].update(domain=[4, 0]), r"lo < hi"),
        (lambda d: d["rules"][0].update(gamma=3), r"gamma must be a set name"),
        (lambda d: d["outputs"]["alpha"]["sets"].update({True: {"kind": "x", "points": []}}),
         r"set names must be strings"),
    ],
)
def test_invalid_configs_are_rejected(mutate, message: str) -> None:
    d = _paper_dict()
    mutate(d)
    with pytest.raises(ConfigError, match=message):
        FuzzyWeightController.from_dict(d)


def test_yaml_file_errors_name_the_file(tmp_path) -> None:
    with pytest.raises(ConfigError, match="cannot read file"):
        FuzzyWeightController.from_yaml(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("inputs: [unclosed\n")
    with pytest.raises(ConfigError, match="invalid YAML"):
        FuzzyWeightController.from_yaml(bad)
    typo = tmp_path / "typo.yaml"
    text = paper_yaml_path().read_text().replace("  beta:", "  betta:")
    typo.write_text(text)
    with pytest.raises(ConfigError, match=r"typo\.yaml\.outputs: unknown key 'betta'.*'beta'"):
        FuzzyWeightController.from_yaml(typo)


def test_dataclass_validation() -> None:
    with pytest.raises(ConfigError, match="positive width"):
        MembershipFunction("z", "triangle", (1.0, 1.0, 1.0))
    with pytest.raises(ConfigError, match="finite"):
        MembershipFunction("z", "trapezoid", (0.0, 1.0, 2.0, math.inf))
    with pytest.raises(ConfigError, match="used twice"):
        FuzzyVariable("v", (0.0, 1.0), (MembershipFunction("A", "triangle", (0, 0.5, 1)),
                                        MembershipFunction("A", "triangle", (0, 0.2, 1))))
    with pytest.raises(ConfigError, match="at least one"):
        FuzzyVariable("v", (0.0, 1.0), ())
    with pytest.raises(ConfigError, match="consequent must be 3"):
        FuzzyRule(("PS", "PS"), ("PS", "PS"))  # type: ignore[arg-type]
    p = FuzzyWeightController.paper()
    with pytest.raises(ConfigError, match="inputs must be FuzzyVariables named"):
        FuzzyWeightController((p.inputs[1], p.inputs[0]), p.outputs, p.rules)
    assert INPUT_NAMES == ("dist_goal", "dist_obstacle")
    assert OUTPUT_NAMES == ("alpha", "beta", "gamma")
    with pytest.raises(ConfigError, match="did you mean 'PM'"):
        p.inputs[0].index("PMM")


def test_one_evaluation_is_the_batched_one() -> None:
    ctrl = FuzzyWeightController.paper()
    rng = np.random.default_rng(4)
    dg = np.concatenate([rng.uniform(-1, 12, 200), [0.0, math.inf, 3.0]])
    do = np.concatenate([rng.uniform(-1, 4, 200), [math.inf, 0.0, 0.25]])
    want = ctrl(dg, do)
    for i in range(len(dg)):
        assert ctrl.evaluate(float(dg[i]), float(do[i])) == tuple(want[i])
    with pytest.raises(ValueError, match="NaN"):
        ctrl.evaluate(math.nan, 1.0)
