"""Mamdani fuzzy controller that turns two distances into the three DWA weights.

This is the paper's section 3.2.1 (SPEC section 3): every control cycle the planner asks the
controller for the heading, clearance and velocity weights ``(alpha, beta, gamma)`` given

* ``dist_goal`` (m): the distance from the robot to its current target, domain ``[0, 4]``;
* ``dist_obstacle`` (m): the distance to the nearest sensed obstacle, domain ``[0, 2]``.

Inference is textbook Mamdani: ``min`` for AND and for implication, ``max`` aggregation and
centroid defuzzification. Inputs outside a domain saturate (they are clipped to it), so "farther
than 4 m" behaves like 4 m; ``inf`` is a valid "nothing sensed" distance. The outputs are not
capped here (the paper caps ``gamma`` at 0.3; that belongs to the planner).

Membership functions are trapezoids ``(a, b, c, d)`` (0 at ``a``, 1 on ``[b, c]``, 0 at ``d``) or
triangles ``(a, b, c)`` (the trapezoid ``(a, b, b, c)``). A vertical edge (``a == b`` or
``c == d``) takes the value 1 at the edge, as scikit-fuzzy's ``trapmf`` does.

YAML schema (see ``data/fuzzy_paper.yaml``; every key is required and unknown keys are errors
with a "did you mean" suggestion)::

    inputs:                       # exactly dist_goal and dist_obstacle
      dist_goal:
        domain: [0.0, 4.0]        # [lo, hi] in metres, finite, lo < hi
        sets:                     # set name -> membership function, at least one set
          PS: {kind: trapezoid, points: [0.0, 0.0, 1.0, 2.0]}
          PM: {kind: triangle, points: [1.0, 2.0, 3.0]}
          PB: {kind: trapezoid, points: [2.0, 3.0, 4.0, 4.0]}
      dist_obstacle: {domain: ..., sets: ...}
    outputs:                      # exactly alpha, beta, gamma (dimensionless weights)
      alpha: {domain: [0.0, 1.0], sets: ...}
      beta: ...
      gamma: ...
    rules:                        # list; each rule names one set of every variable
      - {dist_goal: PS, dist_obstacle: PS, alpha: PB, beta: PM, gamma: PS}

Points must be sorted, finite, inside the variable's domain, with ``first < last``. An optional
top-level ``planner:`` section (settings of the ``fuzzy-dwa`` planner tuned with this rule base,
see :func:`fuzzydwa.planning.presets.fuzzy_dwa.load_controller`) is ignored here.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal, NamedTuple

import numba
import numpy as np
import yaml
from numpy.typing import ArrayLike, NDArray

from fuzzydwa.config import read_yaml
from fuzzydwa.errors import ConfigError
from fuzzydwa.registry import suggest

__all__ = [
    "INPUT_NAMES",
    "OUTPUT_NAMES",
    "MembershipFunction",
    "FuzzyVariable",
    "FuzzyRule",
    "FuzzyWeightController",
    "paper_yaml_path",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Names of the two inputs, in the order :meth:`FuzzyWeightController.__call__` takes them.
INPUT_NAMES: tuple[str, str] = ("dist_goal", "dist_obstacle")
#: Names of the three outputs, in the column order of the controller's result.
OUTPUT_NAMES: tuple[str, str, str] = ("alpha", "beta", "gamma")

MFKind = Literal["trapezoid", "triangle"]
_POINT_COUNT: dict[str, int] = {"trapezoid": 4, "triangle": 3}


def _suggest(word: str, choices: Sequence[str]) -> str:
    """The project's ``"; did you mean 'x'?"`` (:func:`fuzzydwa.registry.suggest`).

    Case-insensitive, with a cutoff low enough for two-letter set names (``PN`` -> ``PM``).
    """
    return suggest(word, choices, ignore_case=True, cutoff=0.5)


# --------------------------------------------------------------------------------------------
# Configuration objects
# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class MembershipFunction:
    """One fuzzy set: a trapezoid or triangle membership function.

    Attributes:
        name: set name, e.g. ``"PS"``; unique within its variable.
        kind: ``"trapezoid"`` (4 points ``a <= b <= c <= d``) or ``"triangle"``
            (3 points ``a <= b <= c``), with ``first < last``.
        points: breakpoints in the variable's unit (m for inputs, dimensionless for outputs).
    """

    name: str
    kind: MFKind
    points: tuple[float, ...]

    def __post_init__(self) -> None:
        where = f"membership function {self.name!r}"
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError(f"name must be a non-empty string, got {self.name!r}", where)
        if self.kind not in _POINT_COUNT:
            raise ConfigError(
                f"kind must be 'trapezoid' or 'triangle', got {self.kind!r}"
                + _suggest(str(self.kind), list(_POINT_COUNT)),
                where,
            )
        try:
            pts = tuple(_as_float(p) for p in self.points)
        except (TypeError, ValueError):
            raise ConfigError(f"points must be numbers, got {self.points!r}", where) from None
        need = _POINT_COUNT[self.kind]
        if len(pts) != need:
            raise ConfigError(f"a {self.kind} needs {need} points, got {len(pts)}", where)
        if not all(math.isfinite(p) for p in pts):
            raise ConfigError(f"points must be finite, got {pts}", where)
        if any(p1 > p2 for p1, p2 in zip(pts, pts[1:], strict=False)):
            raise ConfigError(f"points must be sorted ascending, got {pts}", where)
        if not pts[0] < pts[-1]:
            raise ConfigError(f"points must span a positive width, got {pts}", where)
        object.__setattr__(self, "points", pts)

    @property
    def abcd(self) -> tuple[float, float, float, float]:
        """The set as a trapezoid ``(a, b, c, d)`` (a triangle repeats its peak)."""
        p = self.points
        if self.kind == "triangle":
            return (p[0], p[1], p[1], p[2])
        return (p[0], p[1], p[2], p[3])

    def __call__(self, x: ArrayLike) -> FloatArray:
        """Membership degree in ``[0, 1]`` of each value of ``x`` (any shape, float64)."""
        a, b, c, d = self.abcd
        xs = np.asarray(x, dtype=np.float64)
        rise = np.where(xs >= b, 1.0, (xs - a) / (b - a) if b > a else 0.0)
        fall = np.where(xs <= c, 1.0, (d - xs) / (d - c) if d > c else 0.0)
        inside = (xs >= a) & (xs <= d)
        out: FloatArray = np.where(inside, np.clip(np.minimum(rise, fall), 0.0, 1.0), 0.0)
        return out


def _as_float(value: object) -> float:
    """Convert a YAML/Python number to float, refusing booleans and strings."""
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating | np.integer):
        raise TypeError(f"not a number: {value!r}")
    return float(value)


@dataclass(frozen=True)
class FuzzyVariable:
    """A linguistic variable: a domain and the fuzzy sets defined on it.

    Attributes:
        name: variable name (one of :data:`INPUT_NAMES` or :data:`OUTPUT_NAMES` when used in a
            :class:`FuzzyWeightController`).
        domain: ``(lo, hi)``, finite, ``lo < hi``; inputs are clipped to it.
        sets: the fuzzy sets, every breakpoint inside ``domain``, names unique.
    """

    name: str
    domain: tuple[float, float]
    sets: tuple[MembershipFunction, ...]

    def __post_init__(self) -> None:
        where = f"fuzzy variable {self.name!r}"
        if not isinstance(self.name, str) or not self.name:
            raise ConfigError(f"name must be a non-empty string, got {self.name!r}", where)
        try:
            lo, hi = (_as_float(v) for v in self.domain)
        except (TypeError, ValueError):
            raise ConfigError(
                f"domain must be two numbers [lo, hi], got {self.domain!r}", where
            ) from None
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ConfigError(f"domain must be finite with lo < hi, got {(lo, hi)}", where)
        sets = tuple(self.sets)
        if not sets:
            raise ConfigError("needs at least one fuzzy set", where)
        seen: set[str] = set()
        for mf in sets:
            if not isinstance(mf, MembershipFunction):
                raise ConfigError(f"sets must be MembershipFunction, got {type(mf).__name__}",
                                  where)
            if mf.name in seen:
                raise ConfigError(f"set name {mf.name!r} is used twice", where)
            seen.add(mf.name)
            if mf.points[0] < lo or mf.points[-1] > hi:
                raise ConfigError(
                    f"set {mf.name!r} points {mf.points} leave the domain [{lo}, {hi}]", where
                )
        object.__setattr__(self, "domain", (lo, hi))
        object.__setattr__(self, "sets", sets)

    @property
    def set_names(self) -> tuple[str, ...]:
        """Names of the sets, in order."""
        return tuple(mf.name for mf in self.sets)

    def index(self, set_name: str) -> int:
        """Position of ``set_name`` in :attr:`sets`.

        Raises:
            ConfigError: when no set has that name (with a suggestion).
        """
        names = self.set_names
        if set_name not in names:
            raise ConfigError(
                f"unknown set {set_name!r} (known: {', '.join(names)})"
                + _suggest(str(set_name), names),
                f"fuzzy variable {self.name!r}",
            )
        return names.index(set_name)

    @classmethod
    def uniform(
        cls,
        name: str,
        domain: tuple[float, float],
        set_names: Sequence[str] = ("PS", "PM", "PB"),
    ) -> FuzzyVariable:
        """Split ``domain`` evenly: shoulder trapezoids at both ends, triangles in between.

        With ``n`` sets and ``q = (hi - lo) / (n + 1)``: the first set is the trapezoid
        ``(lo, lo, lo + q, lo + 2q)``, set ``i`` (0-based, middle) the triangle
        ``(lo + i q, lo + (i + 1) q, lo + (i + 2) q)`` and the last the trapezoid
        ``(hi - 2q, hi - q, hi, hi)``. For ``[0, 4]`` and three sets this is SPEC's default
        ``PS (0, 0, 1, 2)``, ``PM (1, 2, 3)``, ``PB (2, 3, 4, 4)``.

        Args:
            name: variable name.
            domain: ``(lo, hi)``.
            set_names: at least two names, smallest first.

        Returns:
            The variable.
        """
        n = len(set_names)
        if n < 2:
            raise ConfigError(f"uniform() needs at least two set names, got {n}",
                              f"fuzzy variable {name!r}")
        lo, hi = float(domain[0]), float(domain[1])
        q = (hi - lo) / (n + 1)
        sets = [MembershipFunction(set_names[0], "trapezoid", (lo, lo, lo + q, lo + 2 * q))]
        for i in range(1, n - 1):
            sets.append(
                MembershipFunction(set_names[i], "triangle", (lo + i * q, lo + (i + 1) * q,
                                                              lo + (i + 2) * q))
            )
        sets.append(MembershipFunction(set_names[-1], "trapezoid", (hi - 2 * q, hi - q, hi, hi)))
        return cls(name, (lo, hi), tuple(sets))


@dataclass(frozen=True)
class FuzzyRule:
    """One row of the rule base: IF dist_goal is A AND dist_obstacle is B THEN alpha, beta, gamma.

    Attributes:
        antecedent: set names for ``(dist_goal, dist_obstacle)``.
        consequent: set names for ``(alpha, beta, gamma)``.
    """

    antecedent: tuple[str, str]
    consequent: tuple[str, str, str]

    def __post_init__(self) -> None:
        ante = tuple(self.antecedent)
        cons = tuple(self.consequent)
        if len(ante) != len(INPUT_NAMES) or not all(isinstance(s, str) for s in ante):
            raise ConfigError(f"antecedent must be {len(INPUT_NAMES)} set names, got {ante!r}",
                              "fuzzy rule")
        if len(cons) != len(OUTPUT_NAMES) or not all(isinstance(s, str) for s in cons):
            raise ConfigError(f"consequent must be {len(OUTPUT_NAMES)} set names, got {cons!r}",
                              "fuzzy rule")
        object.__setattr__(self, "antecedent", ante)
        object.__setattr__(self, "consequent", cons)


class _Tables(NamedTuple):
    """Precomputed arrays the numba kernel reads (built once per controller).

    Membership rows are ``[a, b, c, d, 1/(b-a) or 0, 1/(d-c) or 0]``.
    """

    in_mf: FloatArray  # (2, S, 6)
    in_n: IntArray  # (2,)
    in_dom: FloatArray  # (2, 2)
    rule_in: IntArray  # (R, 2)
    rule_out: IntArray  # (R, 3)
    out_mf: FloatArray  # (3, K, 6)
    out_n: IntArray  # (3,)
    out_dom: FloatArray  # (3, 2)
    fixed: FloatArray  # (3, F) sorted candidate breakpoints, padded
    n_fixed: IntArray  # (3,)
    piece: FloatArray  # (3, P, 2) sloped pieces as x(level) = x0 + level * dx
    n_piece: IntArray  # (3,)


@dataclass(frozen=True)
class FuzzyWeightController:
    """Mamdani controller ``(dist_goal, dist_obstacle) -> (alpha, beta, gamma)``.

    Build it with :meth:`paper`, :meth:`from_yaml` or :meth:`from_dict`, then call it once per
    control cycle (or on a batch). It is immutable and thread-safe; every lookup table is built
    at construction.

    Attributes:
        inputs: the two input variables, named as :data:`INPUT_NAMES`, in that order.
        outputs: the three output variables, named as :data:`OUTPUT_NAMES`, in that order.
        rules: the rule base; set names must exist, each antecedent pair may appear only once.
    """

    inputs: tuple[FuzzyVariable, FuzzyVariable]
    outputs: tuple[FuzzyVariable, FuzzyVariable, FuzzyVariable]
    rules: tuple[FuzzyRule, ...]
    _tables: _Tables = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        where = "fuzzy controller"
        ins, outs, rules = tuple(self.inputs), tuple(self.outputs), tuple(self.rules)
        for label, got, want in (("inputs", ins, INPUT_NAMES), ("outputs", outs, OUTPUT_NAMES)):
            names = tuple(getattr(v, "name", None) for v in got)
            if names != want or not all(isinstance(v, FuzzyVariable) for v in got):
                raise ConfigError(f"{label} must be FuzzyVariables named {want}, got {names}",
                                  where)
        if not rules:
            raise ConfigError("the rule base is empty", where)
        seen: dict[tuple[str, ...], int] = {}
        for i, rule in enumerate(rules):
            rwhere = f"{where}: rule {i + 1}"
            if not isinstance(rule, FuzzyRule):
                raise ConfigError(f"must be a FuzzyRule, got {type(rule).__name__}", rwhere)
            for var, set_name in zip(ins + outs, rule.antecedent + rule.consequent, strict=True):
                if set_name not in var.set_names:
                    raise ConfigError(
                        f"{var.name} has no set {set_name!r} (known: {', '.join(var.set_names)})"
                        + _suggest(set_name, var.set_names),
                        rwhere,
                    )
            if rule.antecedent in seen:
                raise ConfigError(
                    f"repeats the antecedent {rule.antecedent} of rule {seen[rule.antecedent]}",
                    rwhere,
                )
            seen[rule.antecedent] = i + 1
        object.__setattr__(self, "inputs", ins)
        object.__setattr__(self, "outputs", outs)
        object.__setattr__(self, "rules", rules)
        object.__setattr__(self, "_tables", _build_tables(ins, outs, rules))

    # -- construction ------------------------------------------------------------------------
    @classmethod
    def paper(cls) -> FuzzyWeightController:
        """The paper's controller: SPEC's default membership functions and Table 1."""
        inputs = (FuzzyVariable.uniform("dist_goal", (0.0, 4.0)),
                  FuzzyVariable.uniform("dist_obstacle", (0.0, 2.0)))
        outputs = (FuzzyVariable.uniform("alpha", (0.0, 1.0)),
                   FuzzyVariable.uniform("beta", (0.0, 1.0)),
                   FuzzyVariable.uniform("gamma", (0.0, 1.0)))
        rules = tuple(FuzzyRule((r[0], r[1]), (r[2], r[3], r[4])) for r in _PAPER_TABLE)
        return cls(inputs, outputs, rules)

    @classmethod
    def from_yaml(cls, path: str | Path) -> FuzzyWeightController:
        """Load a controller from a YAML file (schema in the module docstring).

        Raises:
            ConfigError: unreadable file, bad YAML, or an invalid configuration.
        """
        return cls.from_dict(read_yaml(path), where=str(Path(path)))

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], where: str = "fuzzy") -> FuzzyWeightController:
        """Build a controller from a mapping with the YAML schema of the module docstring.

        Args:
            data: the parsed mapping.
            where: prefix for error locations (a file name, a config section).

        Raises:
            ConfigError: missing or unknown keys (with a suggestion), bad values.
        """
        if isinstance(data, Mapping) and "planner" in data:  # fuzzy-dwa's settings, not ours
            data = {k: v for k, v in data.items() if k != "planner"}
        top = _keys(data, where, ("inputs", "outputs", "rules"))
        ins_d = _keys(top["inputs"], f"{where}.inputs", INPUT_NAMES)
        outs_d = _keys(top["outputs"], f"{where}.outputs", OUTPUT_NAMES)
        inputs = tuple(_variable(n, ins_d[n], f"{where}.inputs.{n}") for n in INPUT_NAMES)
        outputs = tuple(_variable(n, outs_d[n], f"{where}.outputs.{n}") for n in OUTPUT_NAMES)
        rules_d = top["rules"]
        if not isinstance(rules_d, list):
            raise ConfigError(f"must be a list of rules, got {type(rules_d).__name__}",
                              f"{where}.rules")
        rules = []
        for i, row in enumerate(rules_d):
            r = _keys(row, f"{where}.rules[{i}]", INPUT_NAMES + OUTPUT_NAMES)
            for k, v in r.items():
                if not isinstance(v, str):
                    raise ConfigError(f"{k} must be a set name, got {v!r} (quote it in YAML)",
                                      f"{where}.rules[{i}]")
            rules.append(FuzzyRule((r["dist_goal"], r["dist_obstacle"]),
                                   (r["alpha"], r["beta"], r["gamma"])))
        try:
            return cls((inputs[0], inputs[1]), (outputs[0], outputs[1], outputs[2]), tuple(rules))
        except ConfigError as exc:
            inner = f"{where}: {exc.where}" if exc.where else where
            raise ConfigError(exc.message, inner) from None

    def to_dict(self) -> dict[str, Any]:
        """The configuration as plain data in the YAML schema (inverse of :meth:`from_dict`)."""

        def var(v: FuzzyVariable) -> dict[str, Any]:
            return {
                "domain": list(v.domain),
                "sets": {mf.name: {"kind": mf.kind, "points": list(mf.points)} for mf in v.sets},
            }

        return {
            "inputs": {v.name: var(v) for v in self.inputs},
            "outputs": {v.name: var(v) for v in self.outputs},
            "rules": [
                dict(zip(INPUT_NAMES + OUTPUT_NAMES, r.antecedent + r.consequent, strict=True))
                for r in self.rules
            ],
        }

    def to_yaml(self, path: str | Path) -> None:
        """Write :meth:`to_dict` to ``path`` as YAML."""
        Path(path).write_text(yaml.safe_dump(self.to_dict(), sort_keys=False), encoding="utf-8")

    # -- evaluation --------------------------------------------------------------------------
    def __call__(self, dist_goal: ArrayLike, dist_obstacle: ArrayLike) -> FloatArray:
        """Evaluate the weights for a batch of inputs.

        Args:
            dist_goal: distance to the current target in m, shape ``(N,)`` or scalar.
            dist_obstacle: distance to the nearest obstacle in m, shape ``(N,)`` or scalar.
                The two are broadcast together; values outside a domain (``inf`` included)
                saturate to its edge.

        Returns:
            float64 array ``(N, 3)`` of ``alpha, beta, gamma`` (``(1, 3)`` for two scalars).
            Each value lies in its output domain. If no rule fires for a sample (possible only
            with membership functions that leave gaps), that sample's outputs are the midpoints
            of the output domains.

        Raises:
            ValueError: an input contains NaN or has more than one dimension.
        """
        dg = np.asarray(dist_goal, dtype=np.float64)
        do = np.asarray(dist_obstacle, dtype=np.float64)
        if dg.ndim > 1 or do.ndim > 1:
            raise ValueError(
                f"dist_goal and dist_obstacle must be scalars or 1-D, got shapes {dg.shape} and "
                f"{do.shape}"
            )
        if dg.shape != do.shape:
            dg, do = np.broadcast_arrays(dg, do)
        dg = np.ascontiguousarray(dg.reshape(-1))
        do = np.ascontiguousarray(do.reshape(-1))
        out = np.empty((dg.shape[0], 3), dtype=np.float64)
        t = self._tables
        bad = _evaluate(dg, do, t.in_mf, t.in_n, t.in_dom, t.rule_in, t.rule_out, t.out_mf,
                        t.out_n, t.out_dom, t.fixed, t.n_fixed, t.piece, t.n_piece, out)
        if bad >= 0:
            name = "dist_goal" if math.isnan(dg[bad]) else "dist_obstacle"
            raise ValueError(f"{name} is NaN at index {bad}; distances must be numbers")
        return out

    def evaluate(self, dist_goal: float, dist_obstacle: float) -> tuple[float, float, float]:
        """One evaluation (a planner's per-cycle call): ``self([dg], [do])[0]`` as floats."""
        if math.isnan(dist_goal) or math.isnan(dist_obstacle):
            vals = self(dist_goal, dist_obstacle)[0]  # raises the NaN error of __call__
            return float(vals[0]), float(vals[1]), float(vals[2])
        t = self._tables
        return _evaluate_one(float(dist_goal), float(dist_obstacle), t.in_mf, t.in_n, t.in_dom,
                             t.rule_in, t.rule_out, t.out_mf, t.out_n, t.out_dom, t.fixed,
                             t.n_fixed, t.piece, t.n_piece)


def paper_yaml_path() -> Path:
    """Path of the bundled ``fuzzy_paper.yaml`` (the paper's controller as YAML)."""
    return Path(str(resources.files("fuzzydwa").joinpath("data", "fuzzy_paper.yaml")))


# Table 1: (dist_goal, dist_obstacle) -> (alpha, beta, gamma).
_PAPER_TABLE: tuple[tuple[str, str, str, str, str], ...] = (
    ("PS", "PS", "PB", "PM", "PS"),
    ("PS", "PM", "PB", "PM", "PS"),
    ("PS", "PB", "PB", "PS", "PS"),
    ("PM", "PS", "PS", "PB", "PS"),
    ("PM", "PM", "PM", "PM", "PS"),
    ("PM", "PB", "PM", "PS", "PB"),
    ("PB", "PS", "PS", "PB", "PS"),
    ("PB", "PM", "PM", "PM", "PM"),
    ("PB", "PB", "PB", "PS", "PB"),
)


# --------------------------------------------------------------------------------------------
# YAML edge helpers
# --------------------------------------------------------------------------------------------
def _keys(data: object, where: str, allowed: Sequence[str]) -> dict[str, Any]:
    """Check ``data`` is a mapping with exactly the keys ``allowed``; return it as a dict."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"must be a mapping with keys {', '.join(allowed)}, got "
                          f"{type(data).__name__}", where)
    for key in data:
        if key not in allowed:
            raise ConfigError(
                f"unknown key {key!r} (allowed: {', '.join(allowed)})"
                + _suggest(str(key), allowed),
                where,
            )
    for key in allowed:
        if key not in data:
            raise ConfigError(f"missing key {key!r}", where)
    return dict(data)


def _variable(name: str, data: object, where: str) -> FuzzyVariable:
    """Parse one variable section ``{domain: [lo, hi], sets: {name: {kind, points}}}``."""
    d = _keys(data, where, ("domain", "sets"))
    domain = d["domain"]
    if not isinstance(domain, list | tuple) or len(domain) != 2:
        raise ConfigError(f"must be [lo, hi], got {domain!r}", f"{where}.domain")
    sets_d = d["sets"]
    if not isinstance(sets_d, Mapping) or not sets_d:
        raise ConfigError("must be a non-empty mapping of set name -> {kind, points}",
                          f"{where}.sets")
    sets = []
    for set_name, mf_d in sets_d.items():
        swhere = f"{where}.sets.{set_name}"
        if not isinstance(set_name, str):
            raise ConfigError(f"set names must be strings, got {set_name!r} (quote it in YAML)",
                              f"{where}.sets")
        m = _keys(mf_d, swhere, ("kind", "points"))
        if not isinstance(m["points"], list | tuple):
            raise ConfigError(f"must be a list of numbers, got {m['points']!r}", f"{swhere}.points")
        try:
            sets.append(MembershipFunction(set_name, m["kind"], tuple(m["points"])))
        except ConfigError as exc:
            raise ConfigError(exc.message, swhere) from None
    try:
        return FuzzyVariable(name, (domain[0], domain[1]), tuple(sets))
    except ConfigError as exc:
        raise ConfigError(exc.message, where) from None


# --------------------------------------------------------------------------------------------
# Exact centroid
# --------------------------------------------------------------------------------------------
# Why this is hand-written instead of calling scikit-fuzzy: ``skfuzzy.control`` walks its
# networkx rule graph on every ``compute()``, rebuilds per-simulation state, samples each output
# on a discrete universe and defuzzifies with a Python loop over the universe points; that costs
# tens of milliseconds per evaluation (25-75 ms at the 0.0005 universe step the agreement tests
# use, depending on the machine and its load), far too slow for a per-cycle call on a batch, and
# its answer carries a sampling error. This kernel takes about 10 us per call (see
# benchmarks/bench_fuzzy.py).
# Here the aggregated output membership is piecewise linear, so its centroid is computed exactly.
#
# For one output with set levels w_k (the max firing strength of the rules that name set k),
# the aggregate is mu(x) = max_k min(w_k, mf_k(x)). It is linear between consecutive points of:
#   * every membership breakpoint and the domain ends             (fixed, precomputed),
#   * every crossing of two sloped pieces of different sets       (fixed, precomputed),
#   * every x where a sloped piece equals a level w_j             (per sample: x0 + w_j * dx).
# These cover all kinks of each clipped set and of their maximum (a sloped piece against a
# constant level, or two sloped pieces). Between two such points mu is linear, so from its value
# f_m and slope s at the segment midpoint m, with width h:
#   int mu dx = h f_m,     int x mu dx = h m f_m + s h^3 / 12.
# Evaluating at midpoints (not at breakpoints) also makes vertical edges harmless.


def _sloped_pieces(mf: MembershipFunction) -> list[tuple[float, float, float, float]]:
    """Sloped pieces of a set as ``(x_start, x_end, slope, intercept)`` lines."""
    a, b, c, d = mf.abcd
    out = []
    if b > a:
        out.append((a, b, 1.0 / (b - a), -a / (b - a)))
    if d > c:
        out.append((c, d, -1.0 / (d - c), d / (d - c)))
    return out


def _mf_rows(var: FuzzyVariable, width: int) -> FloatArray:
    """Kernel rows ``[a, b, c, d, 1/(b-a), 1/(d-c)]`` (0 for vertical edges), padded."""
    rows = np.zeros((width, 6), dtype=np.float64)
    for k, mf in enumerate(var.sets):
        a, b, c, d = mf.abcd
        rows[k] = (a, b, c, d, 1.0 / (b - a) if b > a else 0.0, 1.0 / (d - c) if d > c else 0.0)
    return rows


def _build_tables(
    ins: tuple[FuzzyVariable, ...], outs: tuple[FuzzyVariable, ...], rules: tuple[FuzzyRule, ...]
) -> _Tables:
    """Precompute everything :func:`_evaluate` needs."""
    s_max = max(len(v.sets) for v in ins)
    k_max = max(len(v.sets) for v in outs)
    fixed_lists: list[list[float]] = []
    piece_lists: list[list[tuple[float, float]]] = []
    for var in outs:
        lo, hi = var.domain
        pts = {lo, hi}
        pieces: list[tuple[float, float]] = []
        lines: list[tuple[int, tuple[float, float, float, float]]] = []
        for k, mf in enumerate(var.sets):
            pts.update(mf.points)
            a, b, c, d = mf.abcd
            if b > a:
                pieces.append((a, b - a))  # rising: x(w) = a + w (b - a)
            if d > c:
                pieces.append((d, -(d - c)))  # falling: x(w) = d - w (d - c)
            lines.extend((k, ln) for ln in _sloped_pieces(mf))
        for i, (ki, (s0, e0, m0, q0)) in enumerate(lines):
            for kj, (s1, e1, m1, q1) in lines[i + 1:]:
                if ki == kj or m0 == m1:
                    continue
                x = (q1 - q0) / (m0 - m1)
                if max(s0, s1) < x < min(e0, e1):
                    pts.add(x)
        fixed_lists.append(sorted(p for p in pts if lo <= p <= hi))
        piece_lists.append(pieces)
    f_max = max(len(f) for f in fixed_lists)
    p_max = max(1, max(len(p) for p in piece_lists))
    fixed = np.zeros((len(outs), f_max), dtype=np.float64)
    piece = np.zeros((len(outs), p_max, 2), dtype=np.float64)
    for o in range(len(outs)):
        fixed[o, : len(fixed_lists[o])] = fixed_lists[o]
        if piece_lists[o]:
            piece[o, : len(piece_lists[o])] = piece_lists[o]
    tables = _Tables(
        in_mf=np.stack([_mf_rows(v, s_max) for v in ins]),
        in_n=np.array([len(v.sets) for v in ins], dtype=np.int64),
        in_dom=np.array([v.domain for v in ins], dtype=np.float64),
        rule_in=np.array([[v.index(s) for v, s in zip(ins, r.antecedent, strict=True)]
                          for r in rules], dtype=np.int64),
        rule_out=np.array([[v.index(s) for v, s in zip(outs, r.consequent, strict=True)]
                           for r in rules], dtype=np.int64),
        out_mf=np.stack([_mf_rows(v, k_max) for v in outs]),
        out_n=np.array([len(v.sets) for v in outs], dtype=np.int64),
        out_dom=np.array([v.domain for v in outs], dtype=np.float64),
        fixed=fixed,
        n_fixed=np.array([len(f) for f in fixed_lists], dtype=np.int64),
        piece=piece,
        n_piece=np.array([len(p) for p in piece_lists], dtype=np.int64),
    )
    for arr in tables:
        arr.setflags(write=False)
    return tables


@numba.njit(cache=True, inline="always")
def _membership(x: float, row: FloatArray) -> float:  # pragma: no cover - compiled
    """Membership of ``x`` in the set ``row = [a, b, c, d, 1/(b-a), 1/(d-c)]``."""
    if x < row[0] or x > row[3]:
        return 0.0
    if x < row[1]:
        return (x - row[0]) * row[4]
    if x <= row[2]:
        return 1.0
    return (row[3] - x) * row[5]


@numba.njit(cache=True, inline="always")
def _slope(x: float, row: FloatArray) -> float:  # pragma: no cover - compiled
    """Derivative of the membership at a point ``x`` that is not a breakpoint."""
    if x < row[0] or x > row[3]:
        return 0.0
    if x < row[1]:
        return row[4]
    if x <= row[2]:
        return 0.0
    return -row[5]


@numba.njit(cache=True, nogil=True)
def _evaluate(
    dg: FloatArray, do: FloatArray, in_mf: FloatArray, in_n: IntArray, in_dom: FloatArray,
    rule_in: IntArray, rule_out: IntArray, out_mf: FloatArray, out_n: IntArray,
    out_dom: FloatArray, fixed: FloatArray, n_fixed: IntArray, piece: FloatArray,
    n_piece: IntArray, out: FloatArray,
) -> int:  # pragma: no cover - compiled
    """Fill ``out`` (N, 3); return the index of the first NaN input, or -1."""
    n_samples = dg.shape[0]
    n_rules = rule_in.shape[0]
    n_out = out_mf.shape[0]
    s_max = in_mf.shape[1]
    k_max = out_mf.shape[1]
    mu_in = np.zeros((2, s_max))
    strength = np.zeros(n_rules)
    level = np.zeros(k_max)
    buf = np.empty(fixed.shape[1] + piece.shape[1] * k_max)
    for n in range(n_samples):
        xs = (dg[n], do[n])
        if math.isnan(xs[0]) or math.isnan(xs[1]):
            return n
        # Fuzzify the clipped inputs.
        for v in range(2):
            x = min(max(xs[v], in_dom[v, 0]), in_dom[v, 1])
            for s in range(in_n[v]):
                mu_in[v, s] = _membership(x, in_mf[v, s])
        # Firing strength of each rule: min for AND.
        for r in range(n_rules):
            strength[r] = min(mu_in[0, rule_in[r, 0]], mu_in[1, rule_in[r, 1]])
        for o in range(n_out):
            n_sets = out_n[o]
            lo = out_dom[o, 0]
            hi = out_dom[o, 1]
            # Level of each output set: max over the rules naming it.
            any_fired = False
            for k in range(n_sets):
                level[k] = 0.0
            for r in range(n_rules):
                k = rule_out[r, o]
                if strength[r] > level[k]:
                    level[k] = strength[r]
                    any_fired = True
            if not any_fired:
                out[n, o] = 0.5 * (lo + hi)
                continue
            # Candidate breakpoints: fixed ones plus level crossings; insertion sort.
            m = n_fixed[o]
            for i in range(m):
                buf[i] = fixed[o, i]
            for p in range(n_piece[o]):
                for k in range(n_sets):
                    if level[k] <= 0.0 or level[k] >= 1.0:
                        continue  # the crossing is a set breakpoint, already in buf
                    x = piece[o, p, 0] + level[k] * piece[o, p, 1]
                    x = min(max(x, lo), hi)
                    j = m
                    while j > 0 and buf[j - 1] > x:
                        buf[j] = buf[j - 1]
                        j -= 1
                    buf[j] = x
                    m += 1
            # Integrate the piecewise-linear aggregate exactly, segment by segment.
            area = 0.0
            moment = 0.0
            for i in range(m - 1):
                h = buf[i + 1] - buf[i]
                if h <= 0.0:
                    continue
                xm = 0.5 * (buf[i] + buf[i + 1])
                best = 0.0
                slope = 0.0
                for k in range(n_sets):
                    w = level[k]
                    if w <= best:
                        continue
                    mu = _membership(xm, out_mf[o, k])
                    if mu >= w:
                        best = w
                        slope = 0.0
                    elif mu > best:
                        best = mu
                        slope = _slope(xm, out_mf[o, k])
                area += h * best
                moment += h * xm * best + slope * h * h * h / 12.0
            if area > 0.0:
                c = moment / area
                out[n, o] = min(max(c, lo), hi)
            else:
                out[n, o] = 0.5 * (lo + hi)
    return -1


@numba.njit(cache=True, nogil=True)
def _evaluate_one(
    dg: float, do: float, in_mf: FloatArray, in_n: IntArray, in_dom: FloatArray,
    rule_in: IntArray, rule_out: IntArray, out_mf: FloatArray, out_n: IntArray,
    out_dom: FloatArray, fixed: FloatArray, n_fixed: IntArray, piece: FloatArray,
    n_piece: IntArray,
) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """:func:`_evaluate` of one input pair (no NaN), as ``(alpha, beta, gamma)``."""
    xg = np.empty(1)
    xg[0] = dg
    xo = np.empty(1)
    xo[0] = do
    out = np.empty((1, 3))
    _evaluate(xg, xo, in_mf, in_n, in_dom, rule_in, rule_out, out_mf, out_n, out_dom, fixed,
              n_fixed, piece, n_piece, out)
    return out[0, 0], out[0, 1], out[0, 2]
