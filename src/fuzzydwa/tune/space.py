"""The search space of ``fuzzydwa tune``, declared in one place (:data:`PARAMETERS`).

Every parameter is a :class:`Param`; :class:`SearchSpace` turns a set of values into the
``fuzzy-dwa`` planner parameters (:meth:`SearchSpace.planner_params`). Four groups:

``membership`` (20 floats)
    The membership functions of the five variables (inputs ``dist_goal``, ``dist_obstacle``;
    outputs ``alpha``, ``beta``, ``gamma``). Each keeps the paper's layout, three sets forming a
    Ruspini partition (memberships sum to 1 everywhere): ``PS = (lo, lo, t1, t2)``,
    ``PM = (t1, t2, t3)``, ``PB = (t2, t3, hi, hi)`` on the variable's fixed domain. The three
    interior breakpoints are not searched directly: four positive gaps ``mf.VAR.gap0..gap3`` are
    (each in [0.1, 1]), and ``t_j = lo + (hi - lo) * (gap0 + ... + gap_{j-1}) / sum(gaps)``.
    Whatever the sampler proposes, the breakpoints are strictly ordered and inside the domain
    (each gap is at least 0.1 / 3.1 = 3.2 % of the domain), so every proposal is a valid
    controller. The gaps are scale-free (only their ratios matter); all equal is the paper's
    uniform split (0.5 each).
``rules`` (27 categoricals)
    The consequents of the nine rules: ``rule.DG.DO.OUT`` in {PS, PM, PB} for each antecedent
    pair ``(dist_goal DG, dist_obstacle DO)`` and output ``OUT``. The antecedents stay the full
    3 x 3 grid, so every input is covered by some rule.
``gamma`` (1 float)
    ``max_gamma``, the planner's cap on the velocity weight, in [0.05, 1] (paper: 0.3).
``terms`` (9 numbers)
    The constants of the improved terms
    (:class:`~fuzzydwa.planning.presets.fuzzy_dwa.ImprovedTerms`):
    ``terms.a``, ``terms.b`` (Dist = a clearance + b progress) and ``terms.m``, ``terms.n``
    (NewVelocity = m v + n ΔV), log-uniform in [0.1, 10] (paper: 1; each sum is normalised over
    the samples, so only the ratios a : b and m : n change a choice); ``terms.sectors`` (8..72,
    paper 36) and ``terms.passable_range_m`` ([0.5, 4] m, paper 2) of the passable-area
    histogram; ``terms.blocked_floor`` ([0, 1], paper 0.2); ``terms.dynamic_range_m``
    ([0.5, 6] m, paper 3) and ``terms.velocity_step`` (1..20, paper 10) of ΔVelocity.

The paper's controller is one point of the space (:meth:`SearchSpace.paper_values`), and every
study starts with it as trial 0.

**mppi** (``fuzzydwa tune --planner mppi``) has its own space (:data:`MPPI_PARAMETERS`), with
nav2_bringup's values as its trial 0 (where the reports say "paper", read "Nav2's"):

``critics`` (8 floats)
    ``critics.NAME.cost_weight`` of each of the eight critics of
    :data:`~fuzzydwa.planning.mppi.planner.NAV2_CRITICS` (``mppi-constraint`` ...
    ``mppi-prefer-forward``), log-uniform from a quarter to four times nav2_bringup's weight
    (``mppi-path-align``: 14, so [3.5, 56]); the critics' other settings stay Nav2's.
``temperature`` (1 float)
    the softmax temperature, log-uniform in [0.1, 1] (nav2_bringup: 0.3).

A trial's planner parameters are ``critics`` (the eight entries with their weights) and
``temperature``; ``best.yaml`` is that mapping, the ``params:`` of an ``mppi`` planner entry in a
campaign (or ``planner_params: {mppi: ...}`` in a scenario).

A space file (``fuzzydwa tune --space FILE``) narrows the space; every key is optional and
unknown keys or parameter names are errors with a suggestion::

    search: [membership, rules, gamma, terms]   # groups searched (default: all four)
    fixed: {terms.sectors: 36, max_gamma: 0.3}  # held at a value
    ranges: {terms.a: [0.5, 2.0]}               # another range for a numeric parameter

A parameter that is neither searched nor fixed keeps the paper's value.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal, Protocol

import numpy as np

from fuzzydwa.config import read_yaml
from fuzzydwa.errors import ConfigError
from fuzzydwa.fuzzy import (
    INPUT_NAMES,
    OUTPUT_NAMES,
    FuzzyRule,
    FuzzyVariable,
    FuzzyWeightController,
    MembershipFunction,
)
from fuzzydwa.planning.mppi.planner import NAV2_CRITICS
from fuzzydwa.planning.presets.fuzzy_dwa import PAPER_MAX_GAMMA, ImprovedTerms
from fuzzydwa.registry import suggest
from fuzzydwa.study.records import stable_hash

__all__ = [
    "GROUPS",
    "MPPI_GROUPS",
    "MPPI_PARAMETERS",
    "WEIGHT_GROUPS",
    "TUNABLES",
    "Tunable",
    "SET_NAMES",
    "Param",
    "PARAMETERS",
    "SearchSpace",
    "TrialLike",
    "breakpoints",
    "paper_values",
]

Value = float | int | str
Kind = Literal["float", "int", "categorical"]

GROUPS: tuple[str, ...] = ("membership", "rules", "gamma", "terms")
"""The parameter groups, in the order of :data:`PARAMETERS`."""

SET_NAMES: tuple[str, str, str] = ("PS", "PM", "PB")
"""The three fuzzy sets of every variable, smallest first."""

_PAPER = FuzzyWeightController.paper()
_DOMAINS: dict[str, tuple[float, float]] = {
    v.name: v.domain for v in (*_PAPER.inputs, *_PAPER.outputs)
}
_PAPER_RULES: dict[tuple[str, str], tuple[str, str, str]] = {
    r.antecedent: r.consequent for r in _PAPER.rules
}
_PAPER_TERMS = ImprovedTerms()
_GAP_PAPER = 0.5


@dataclass(frozen=True)
class Param:
    """One searched quantity.

    Attributes:
        name: the Optuna parameter name (``group.detail``; ``max_gamma`` alone).
        group: one of :data:`GROUPS`.
        kind: ``float``, ``int`` or ``categorical``.
        paper: the value that gives the paper's planner.
        low, high: search range of a numeric parameter (inclusive).
        log: sample on a log scale.
        choices: the values of a categorical parameter.
        limits: the values a valid planner accepts (a space file's ranges must stay inside).
        doc: what it is, with its unit.
    """

    name: str
    group: str
    kind: Kind
    paper: Value
    low: float = 0.0
    high: float = 0.0
    log: bool = False
    choices: tuple[str, ...] = ()
    limits: tuple[float, float] = (-math.inf, math.inf)
    doc: str = ""

    def suggest(self, trial: TrialLike) -> Value:
        """Ask ``trial`` (an Optuna trial) for a value."""
        if self.kind == "categorical":
            return str(trial.suggest_categorical(self.name, list(self.choices)))
        if self.kind == "int":
            return int(trial.suggest_int(self.name, int(self.low), int(self.high), log=self.log))
        return float(trial.suggest_float(self.name, self.low, self.high, log=self.log))

    def draw(self, rng: np.random.Generator) -> Value:
        """A value drawn uniformly (log-uniformly when ``log``) from the range."""
        if self.kind == "categorical":
            return str(self.choices[int(rng.integers(len(self.choices)))])
        if self.kind == "int":
            return int(rng.integers(int(self.low), int(self.high) + 1))
        if self.log:
            return float(math.exp(rng.uniform(math.log(self.low), math.log(self.high))))
        return float(rng.uniform(self.low, self.high))

    def check(self, value: Any, where: str) -> Value:
        """``value`` as this parameter's type, or a :class:`ConfigError`."""
        if self.kind == "categorical":
            if value not in self.choices:
                raise ConfigError(f"{self.name} must be one of {', '.join(self.choices)}, got "
                                  f"{value!r}", where)
            return str(value)
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"{self.name} must be a number, got {value!r}", where)
        if self.kind == "int" and not float(value).is_integer():
            raise ConfigError(f"{self.name} must be an integer, got {value!r}", where)
        lo, hi = self.limits
        if not (math.isfinite(value) and lo <= value <= hi):
            raise ConfigError(f"{self.name} must be in [{lo:g}, {hi:g}], got {value!r}", where)
        return int(value) if self.kind == "int" else float(value)

    def describe(self) -> dict[str, Any]:
        """JSON-ready description (stored with a study, compared on ``--resume``)."""
        if self.kind == "categorical":
            return {"name": self.name, "kind": self.kind, "choices": list(self.choices)}
        return {"name": self.name, "kind": self.kind, "low": self.low, "high": self.high,
                "log": self.log}


class TrialLike(Protocol):
    """The part of ``optuna.trial.Trial`` the space uses."""

    def suggest_float(self, name: str, low: float, high: float, *, log: bool = False
                      ) -> float:
        """A float in ``[low, high]``."""

    def suggest_int(self, name: str, low: int, high: int, *, log: bool = False) -> int:
        """An integer in ``[low, high]``."""

    def suggest_categorical(self, name: str, choices: Sequence[Any]) -> Any:
        """One of ``choices``."""


def _declare() -> tuple[Param, ...]:
    out: list[Param] = []
    for var in INPUT_NAMES + OUTPUT_NAMES:
        lo, hi = _DOMAINS[var]
        for k in range(4):
            out.append(Param(
                f"mf.{var}.gap{k}", "membership", "float", _GAP_PAPER, 0.1, 1.0,
                limits=(1e-3, 1e3),
                doc=f"relative width of gap {k} between the breakpoints of {var} on "
                    f"[{lo:g}, {hi:g}]"))
    for dg, do in itertools.product(SET_NAMES, SET_NAMES):
        for o, out_name in enumerate(OUTPUT_NAMES):
            out.append(Param(
                f"rule.{dg}.{do}.{out_name}", "rules", "categorical", _PAPER_RULES[(dg, do)][o],
                choices=SET_NAMES,
                doc=f"{out_name} of the rule IF dist_goal is {dg} AND dist_obstacle is {do}"))
    out.append(Param("max_gamma", "gamma", "float", PAPER_MAX_GAMMA, 0.05, 1.0,
                     limits=(1e-3, 1.0), doc="cap on the velocity weight gamma"))
    t = _PAPER_TERMS
    for name in ("a", "b", "m", "n"):
        out.append(Param(f"terms.{name}", "terms", "float", getattr(t, name), 0.1, 10.0,
                         log=True, limits=(1e-3, 1e3),
                         doc={"a": "weight of clearance in Dist", "b": "weight of progress in "
                              "Dist", "m": "weight of speed in NewVelocity",
                              "n": "weight of ΔVelocity in NewVelocity"}[name]))
    out += [
        Param("terms.sectors", "terms", "int", t.sectors, 8, 72, limits=(1, 360),
              doc="sectors of the passable-area histogram"),
        Param("terms.passable_range_m", "terms", "float", t.passable_range_m, 0.5, 4.0,
              limits=(0.05, 20.0), doc="probe range of each sector (m)"),
        Param("terms.blocked_floor", "terms", "float", t.blocked_floor, 0.0, 1.0,
              limits=(0.0, 1.0), doc="heading factor left to a blocked sector"),
        Param("terms.dynamic_range_m", "terms", "float", t.dynamic_range_m, 0.5, 6.0,
              limits=(0.05, 50.0), doc="a moving obstacle closer than this engages ΔV (m)"),
        Param("terms.velocity_step", "terms", "int", t.velocity_step, 1, 20, limits=(0, 1000),
              doc="rollout step whose heading gives the robot's velocity direction"),
    ]
    names = [f.name for f in fields(ImprovedTerms)]
    declared = {p.name.removeprefix("terms.") for p in out if p.group == "terms"}
    assert declared == set(names), "every ImprovedTerms field must be declared here"
    return tuple(out)


PARAMETERS: tuple[Param, ...] = _declare()
"""Every parameter of the space, in a fixed order (see the module docstring)."""
_BY_NAME: dict[str, Param] = {p.name: p for p in PARAMETERS}

MPPI_GROUPS: tuple[str, ...] = ("critics", "temperature")
"""The groups of mppi's space, in the order of :data:`MPPI_PARAMETERS`."""
_NAV2_TEMPERATURE = 0.3


def _declare_mppi() -> tuple[Param, ...]:
    out = []
    for c in NAV2_CRITICS:
        w = float(c["cost_weight"])
        out.append(Param(f"critics.{c['type']}.cost_weight", "critics", "float", w, w / 4,
                         4 * w, log=True, limits=(1e-6, 1e6),
                         doc=f"cost_weight of {c['type']} (nav2_bringup: {w:g})"))
    out.append(Param("temperature", "temperature", "float", _NAV2_TEMPERATURE, 0.1, 1.0,
                     log=True, limits=(1e-6, 1e6),
                     doc=f"the softmax temperature (nav2_bringup: {_NAV2_TEMPERATURE:g})"))
    return tuple(out)


MPPI_PARAMETERS: tuple[Param, ...] = _declare_mppi()
"""mppi's space: the eight critics' weights and the temperature (see the module docstring)."""


WEIGHT_GROUPS: tuple[str, ...] = ("weights",)
"""The group of the fixed-weight planners' spaces (``dwa``, ``astar-dwa``)."""
_WEIGHT_NAMES = ("heading", "clearance", "velocity")


def _declare_weights(planner: str) -> tuple[Param, ...]:
    """A fixed-weight planner's space: its three weights, trial 0 at its factory's default."""
    import inspect

    from fuzzydwa.planning.core.parts import PLANNERS

    default = inspect.signature(PLANNERS.get(planner)).parameters["weights"].default
    return tuple(Param(f"weights.{n}", "weights", "float", float(w), 0.01, 1.0, log=True,
                       limits=(0.0, 1e3), doc=f"the {n} weight ({planner}'s default: {w:g})")
                 for n, w in zip(_WEIGHT_NAMES, default, strict=True))


def _weights_params(planner: str) -> Any:
    params = _declare_weights(planner)

    def make(values: Mapping[str, Value]) -> dict[str, Any]:
        v = {p.name: p.paper for p in params} | dict(values)
        return {"weights": [float(v[f"weights.{n}"]) for n in _WEIGHT_NAMES]}
    return make


def _fuzzy_params(values: Mapping[str, Value]) -> dict[str, Any]:
    space = SearchSpace()
    return {"controller": space.controller(values).to_dict(), **space.settings(values)}


def _fuzzy_document(values: Mapping[str, Value]) -> dict[str, Any]:
    space = SearchSpace()
    return {**space.controller(values).to_dict(), "planner": space.settings(values)}


def _mppi_params(values: Mapping[str, Value]) -> dict[str, Any]:
    v = {p.name: p.paper for p in MPPI_PARAMETERS} | dict(values)
    critics = [{**c, "cost_weight": float(v[f"critics.{c['type']}.cost_weight"])}
               for c in NAV2_CRITICS]
    return {"critics": critics, "temperature": float(v["temperature"])}


@dataclass(frozen=True)
class Tunable:
    """One planner's search space and what its values become.

    Attributes:
        planner: the planner's name.
        parameters: every parameter of its space, in a fixed order.
        groups: the parameter groups, in that order.
        keys: the planner parameters a trial sets (a campaign's own values for them are dropped).
        baseline: what trial 0 (every parameter at its ``paper`` value) is, for reports.
        use: how to use ``best.yaml``, for its header.
        params: the planner parameters of a complete set of values (JSON-ready).
        document: what ``best.yaml`` holds for a complete set of values.
    """

    planner: str
    parameters: tuple[Param, ...]
    groups: tuple[str, ...]
    keys: tuple[str, ...]
    baseline: str
    use: str
    params: Any  # Callable[[Mapping[str, Value]], dict[str, Any]]
    document: Any  # Callable[[Mapping[str, Value]], dict[str, Any]]

    @property
    def by_name(self) -> dict[str, Param]:
        """The parameters by name."""
        return {p.name: p for p in self.parameters}


TUNABLES: Mapping[str, Tunable] = MappingProxyType({
    "fuzzy-dwa": Tunable(
        "fuzzy-dwa", PARAMETERS, GROUPS, ("controller", "max_gamma", "terms"),
        "the paper's planner",
        "fuzzydwa run SCENARIO --planner fuzzy-dwa --controller {name}, or\n"
        "# params: {{controller: {name}}} for fuzzy-dwa in a scenario or campaign.",
        _fuzzy_params, _fuzzy_document),
    "mppi": Tunable(
        "mppi", MPPI_PARAMETERS, MPPI_GROUPS, ("critics", "temperature"),
        "nav2_bringup's MPPI",
        "this mapping as the params: of an mppi planner entry in a campaign, or\n"
        "# planner_params: {{mppi: ...}} in a scenario.",
        _mppi_params, _mppi_params),
    **{name: Tunable(
        name, _declare_weights(name), WEIGHT_GROUPS, ("weights",),
        f"{name}'s default weights",
        "this mapping as the params: of a " + name + " planner entry in a campaign, or\n"
        "# planner_params: {{" + name + ": ...}} in a scenario.",
        _weights_params(name), _weights_params(name)) for name in ("dwa", "astar-dwa")},
})
"""The planners ``fuzzydwa tune`` can tune, by name."""


def paper_values() -> dict[str, Value]:
    """Every parameter at the paper's value (the paper's planner, whatever a space searches)."""
    return {p.name: p.paper for p in PARAMETERS}


def breakpoints(domain: tuple[float, float], gaps: Sequence[float]) -> tuple[float, float, float]:
    """The interior breakpoints ``t1 < t2 < t3`` of a domain split by four positive gaps."""
    lo, hi = domain
    total = float(sum(gaps))
    c = np.cumsum(np.asarray(gaps, dtype=float))[:3] / total
    t = lo + (hi - lo) * c
    return (float(t[0]), float(t[1]), float(t[2]))


def _variable(name: str, values: Mapping[str, Value]) -> FuzzyVariable:
    lo, hi = _DOMAINS[name]
    t1, t2, t3 = breakpoints((lo, hi), [float(values[f"mf.{name}.gap{k}"]) for k in range(4)])
    return FuzzyVariable(name, (lo, hi), (
        MembershipFunction("PS", "trapezoid", (lo, lo, t1, t2)),
        MembershipFunction("PM", "triangle", (t1, t2, t3)),
        MembershipFunction("PB", "trapezoid", (t2, t3, hi, hi)),
    ))


@dataclass(frozen=True)
class SearchSpace:
    """The searched parameters, and the values held for the others.

    Build it with :meth:`default` (everything searched) or :meth:`from_file`.

    Attributes:
        searched: the parameters a trial samples, in :data:`PARAMETERS` order.
        fixed: values of the parameters that are not searched.
    """

    searched: tuple[Param, ...] = PARAMETERS
    fixed: Mapping[str, Value] = field(default_factory=dict)
    planner: str = "fuzzy-dwa"

    @property
    def tunable(self) -> Tunable:
        """The planner's space (:data:`TUNABLES`)."""
        return TUNABLES[self.planner]

    @classmethod
    def default(cls, planner: str = "fuzzy-dwa") -> SearchSpace:
        """The whole space of ``planner`` (the module docstring)."""
        return cls(_tunable(planner).parameters, {}, planner)

    @classmethod
    def from_file(cls, path: str | Path, planner: str = "fuzzy-dwa") -> SearchSpace:
        """Read a space file of ``planner`` (format in the module docstring).

        Raises:
            ConfigError: unreadable file, bad YAML, unknown keys, groups or parameters, a bad
                value or range.
        """
        return cls.from_dict(read_yaml(path) or {}, str(Path(path)), planner)

    @classmethod
    def from_dict(cls, data: Any, where: str = "space", planner: str = "fuzzy-dwa"
                  ) -> SearchSpace:
        """Build a space from a parsed space file (see :meth:`from_file`)."""
        tunable = _tunable(planner)
        every, all_groups, by_name = tunable.parameters, tunable.groups, tunable.by_name
        if not isinstance(data, Mapping):
            raise ConfigError("a space file must be a mapping with keys search, fixed, ranges",
                              where)
        allowed = ("search", "fixed", "ranges")
        for key in data:
            if key not in allowed:
                raise ConfigError(f"unknown key {key!r} (allowed: {', '.join(allowed)})"
                                  f"{suggest(str(key), allowed)}", where)
        groups = data.get("search", list(all_groups))
        if isinstance(groups, str):
            groups = [groups]
        if not isinstance(groups, list):
            raise ConfigError(f"search must be a list of groups ({', '.join(all_groups)})", where)
        for g in groups:
            if g not in all_groups:
                raise ConfigError(f"unknown group {g!r} (groups: {', '.join(all_groups)})"
                                  f"{suggest(str(g), all_groups)}", f"{where}: search")
        fixed_d = data.get("fixed") or {}
        ranges_d = data.get("ranges") or {}
        for key, block in (("fixed", fixed_d), ("ranges", ranges_d)):
            if not isinstance(block, Mapping):
                raise ConfigError(f"{key} must be a mapping of parameter name -> value", where)
            for name in block:
                if name not in by_name:
                    raise ConfigError(f"unknown parameter {name!r}{suggest(str(name), by_name)}",
                                      f"{where}: {key}")
        fixed: dict[str, Value] = {}
        for name, value in fixed_d.items():
            fixed[name] = by_name[name].check(value, f"{where}: fixed")
        searched: list[Param] = []
        for prm in every:
            if prm.name in ranges_d:
                prm = _with_range(prm, ranges_d[prm.name], f"{where}: ranges")
                if prm.name in fixed:
                    raise ConfigError(f"{prm.name} is both fixed and given a range",
                                      f"{where}: ranges")
            if prm.name in fixed:
                continue
            if prm.group in groups or prm.name in ranges_d:
                searched.append(prm)
            else:
                fixed[prm.name] = prm.paper
        if not searched:
            raise ConfigError("nothing left to search", where)
        return cls(tuple(searched), fixed, planner)

    # -- values ------------------------------------------------------------------------------
    def paper_values(self) -> dict[str, Value]:
        """The searched parameters at the paper's values (a study's trial 0)."""
        return {p.name: p.paper for p in self.searched}

    def suggest(self, trial: TrialLike) -> dict[str, Value]:
        """Every parameter's value for an Optuna trial (the fixed ones included)."""
        out: dict[str, Value] = dict(self.fixed)
        for p in self.searched:
            out[p.name] = p.suggest(trial)
        return out

    def draw(self, rng: np.random.Generator) -> dict[str, Value]:
        """Every parameter's value with the searched ones drawn at random (for tests)."""
        out: dict[str, Value] = dict(self.fixed)
        for p in self.searched:
            out[p.name] = p.draw(rng)
        return out

    def complete(self, values: Mapping[str, Any]) -> dict[str, Value]:
        """``values`` of the searched parameters (a trial's ``params``) plus the fixed ones.

        Raises:
            ConfigError: a searched parameter is missing or of the wrong type.
        """
        out: dict[str, Value] = dict(self.fixed)
        for p in self.searched:
            if p.name not in values:
                raise ConfigError(f"no value for {p.name}", "search space")
            out[p.name] = p.check(values[p.name], "search space")
        return out

    def controller(self, values: Mapping[str, Value]) -> FuzzyWeightController:
        """The fuzzy controller of a complete set of values."""
        v = {p.name: p.paper for p in PARAMETERS} | dict(values)
        inputs = (_variable("dist_goal", v), _variable("dist_obstacle", v))
        outputs = (_variable("alpha", v), _variable("beta", v), _variable("gamma", v))
        rules = tuple(
            FuzzyRule((dg, do), (str(v[f"rule.{dg}.{do}.alpha"]), str(v[f"rule.{dg}.{do}.beta"]),
                                 str(v[f"rule.{dg}.{do}.gamma"])))
            for dg, do in itertools.product(SET_NAMES, SET_NAMES))
        return FuzzyWeightController(inputs, outputs, rules)

    def settings(self, values: Mapping[str, Value]) -> dict[str, Any]:
        """The planner settings (``max_gamma``, ``terms``) of a complete set of values."""
        v = {p.name: p.paper for p in PARAMETERS} | dict(values)
        terms = {f.name: v[f"terms.{f.name}"] for f in fields(ImprovedTerms)}
        return {"max_gamma": float(v["max_gamma"]), "terms": terms}

    def default_values(self) -> dict[str, Value]:
        """Every parameter of the planner's space at its trial-0 value (the paper's, Nav2's)."""
        return {p.name: p.paper for p in self.tunable.parameters}

    def planner_params(self, values: Mapping[str, Value]) -> dict[str, Any]:
        """The planner's parameters of ``values``.

        ``fuzzy-dwa``: ``controller`` (as YAML-schema data), ``max_gamma``, ``terms``; ``mppi``:
        ``critics`` and ``temperature``. JSON-ready, so they travel in a campaign's run tasks
        and hash like any parameters.
        """
        return dict(self.tunable.params(values))

    def controller_document(self, values: Mapping[str, Value]) -> dict[str, Any]:
        """What ``best.yaml`` holds.

        fuzzy-dwa: the controller YAML document with its ``planner:`` section; mppi: its
        parameters.
        """
        return dict(self.tunable.document(values))

    def describe(self) -> dict[str, Any]:
        """JSON-ready description of the space."""
        return {"searched": [p.describe() for p in self.searched],
                "fixed": {k: self.fixed[k] for k in sorted(self.fixed)}}

    @property
    def key(self) -> str:
        """Hash of :meth:`describe` (a resumed study must have the same space)."""
        return stable_hash(self.describe())


def _tunable(planner: str) -> Tunable:
    if planner not in TUNABLES:
        raise ConfigError(f"no search space for '{planner}' (tunable: {', '.join(TUNABLES)})"
                          f"{suggest(planner, TUNABLES)}", "--planner")
    return TUNABLES[planner]


def _with_range(prm: Param, value: Any, where: str) -> Param:
    if prm.kind == "categorical":
        raise ConfigError(f"{prm.name} is categorical; it takes no range", where)
    if not isinstance(value, list | tuple) or len(value) != 2:
        raise ConfigError(f"{prm.name} needs a range [low, high], got {value!r}", where)
    low = prm.check(value[0], where)
    high = prm.check(value[1], where)
    assert not isinstance(low, str) and not isinstance(high, str)
    if not low < high:
        raise ConfigError(f"{prm.name} needs low < high, got {list(value)}", where)
    if prm.log and low <= 0:
        raise ConfigError(f"{prm.name} is searched on a log scale; its low must be > 0", where)
    return replace(prm, low=float(low), high=float(high))
