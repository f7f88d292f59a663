"""Every setting of fuzzy-dwa in one table: unit, range, and where its value comes from.

Each key a user can give ``fuzzy-dwa`` (the planner's parameters, the improved terms'
constants, the two layers) has one :class:`Setting` here. Its **default** is not written here:
it is read from the one place that defines it, the planner factory's signature
(:func:`~fuzzydwa.planning.presets.fuzzy_dwa.fuzzy_dwa_planner`) or :class:`ImprovedTerms
<fuzzydwa.planning.presets.fuzzy_dwa.ImprovedTerms>`'s fields, so the table cannot drift from the
code. Its **provenance** is one of

* ``paper``: the paper says so (the section or table is named);
* ``reading``: the paper is silent or ambiguous and this is how the project reads it (the reason
  is given; ``../shared/SPEC.md`` records the readings);
* ``addition``: not in the paper; what it adds and the campaign that chose its value (the
  numbers are in docs/performance.md). ``paper`` is the value that leaves it out.

The additions' ``paper`` values make the paper's algorithm as one preset, ``fuzzy-dwa-paper``
(:func:`paper_params`): its rules exactly, the project's readings where it is silent, none of
the additions. :data:`PRESETS` holds fuzzy-dwa's other presets: fuzzy-dwa itself with other
defaults for a few keys and where those values were chosen (``fuzzy-dwa-crowd``, the crowd
setting). ``fuzzydwa planners --params fuzzy-dwa`` prints the table, and docs/design.md holds it
as :func:`markdown_table` writes it (a test keeps the two equal).
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Literal

__all__ = ["Setting", "FUZZY_DWA_SETTINGS", "BARE_PLANNERS", "paper_params", "rows",
           "markdown_table", "LAYERS", "defaults_of", "shown", "Preset", "PRESETS"]

Provenance = Literal["paper", "reading", "addition"]

_SAME = object()
"""The paper preset keeps the default (a ``paper`` or ``reading`` setting, or an addition that
does nothing once another is off)."""

LAYERS = ("recovery", "compensation")
"""The layers around a planner (:func:`~fuzzydwa.planning.presets.factory.make_planner`), listed
as keys."""


@dataclass(frozen=True)
class Setting:
    """One key of a planner: what it means, in what unit, within what, and why this value.

    Attributes:
        key: the parameter (``terms.a`` for a field of the improved terms).
        unit: ``m``, ``s``, ``m/s``, ``-`` (none), ...
        range: the accepted values, as the validation checks them.
        provenance: ``paper``, ``reading`` or ``addition``.
        source: the paper's section or table; the reading's reason; the addition's purpose
            and the campaign that chose its value.
        paper: the paper preset's value (an addition's "off"); the default when not given.
    """

    key: str
    unit: str
    range: str
    provenance: Provenance
    source: str
    paper: Any = _SAME

    def __post_init__(self) -> None:
        if self.provenance not in ("paper", "reading", "addition"):
            raise ValueError(f"{self.key}: unknown provenance {self.provenance!r}")
        if self.provenance != "addition" and self.paper is not _SAME:
            raise ValueError(f"{self.key}: only an addition has a paper value of its own")


_PERF = "docs/performance.md"

FUZZY_DWA_SETTINGS: tuple[Setting, ...] = (
    Setting("controller", "-", "a controller YAML, mapping or None", "paper",
            "Table 1's nine rules, Mamdani min/max, centroid (section 3.2.1); the membership "
            "functions are a reading: Figure 3 is not in the text, so even trapezoid/triangle "
            "splits of each domain (SPEC 3)"),
    Setting("initial_weights", "-", "3 numbers >= 0", "paper",
            "Table 2: heading 0.08, clearance 0.2, velocity 0.1 before the first evaluation"),
    Setting("max_gamma", "-", "> 0", "paper", "Table 2: the velocity weight capped at 0.3 "
            "(None: the controller file's, else 0.3)"),
    Setting("terms.a", "-", ">= 0", "reading",
            "Dist = a Dist_obstacle + b Dist_goal (section 3.2.2) gives no constants: equal "
            "weights of parts scaled to [0, 1]"),
    Setting("terms.b", "-", ">= 0", "reading", "as terms.a"),
    Setting("terms.m", "-", ">= 0", "reading",
            "NewVelocity = m Velocity + n dVelocity (section 3.2.2) gives no constants: equal "
            "weights"),
    Setting("terms.n", "-", ">= 0", "reading", "as terms.m"),
    Setting("terms.sectors", "-", ">= 1", "reading",
            "heading restricted to the passable area (section 3.2.2): a polar histogram of "
            "10 degree sectors"),
    Setting("terms.passable_range_m", "m", "> 0", "reading",
            "how far a sector is probed: the range in which the paper's figures show the "
            "heading term reacting"),
    Setting("terms.blocked_floor", "-", "[0, 1]", "reading",
            "heading factor left to a blocked sector, so a blocked direction loses score "
            "without being forbidden (the admissibility check forbids)"),
    Setting("terms.dynamic_range_m", "m", "> 0", "reading",
            "dVelocity engages for a moving obstacle this close: the paper gives none"),
    Setting("terms.velocity_step", "-", ">= 0", "reading",
            "rollout step whose heading is the robot's direction of motion in dVelocity"),
    Setting("predict_obstacles", "-", "true/false", "paper",
            "moving obstacles advanced along each rollout (section 3.2.2)"),
    Setting("rejoin", "-", "true/false", "paper",
            "position adjustment back onto the global path (section 3.3)"),
    Setting("rejoin_threshold_m", "m", ">= 0", "reading",
            "lateral offset past which the robot aims back at the path: the paper gives none"),
    Setting("lookahead_m", "m", "> 0", "reading",
            "how far ahead of its projection on the path the robot aims when rejoining"),
    Setting("replan", "-", "true/false", "addition",
            "A* again when newly seen static obstacles block the route ahead (the paper plans "
            "once, section 3.3); the unknown-map BARN campaigns need it", paper=False),
    Setting("inflation_margin_m", "m", ">= 0", "addition",
            "A* keeps this far beyond the footprint from known obstacles, dropped when it "
            "closes every route (the paper inflates by the footprint)", paper=0.0),
    Setting("line_of_sight", "-", "true/false", "addition",
            "aim only at route points the footprint reaches in a straight line (the paper "
            "aims at the sub-goal)", paper=False),
    Setting("prediction", "-", "constant-velocity, history or {type: ...}", "addition",
            "history: an obstacle whose own track shows a repeated motion (a shuttle "
            "reversing where it reversed before) is predicted to repeat it; constant velocity "
            f"otherwise (the paper's). {_PERF}, Safety", paper="constant-velocity"),
    Setting("rest_horizon_s", "s", ">= 0", "addition",
            "a stop among predicted moving obstacles must stay clear this long beyond the "
            "horizon; chosen on dynamic-dev.yaml: runs with a collision 39 -> 33 of 156 "
            f"against 0 s ({_PERF}, Safety)", paper=0.0),
    Setting("lane_penalty", "-", "[0, 1]", "addition",
            "share of a sample's score taken for a rollout ending where a moving obstacle has "
            "been (planning.parts.lanes); chosen on the development worlds: 0.3 changed "
            f"little, 0.8 froze the robot ({_PERF}, Safety)", paper=0.0),
    Setting("lane_gap_m", "m", "> 0", "addition",
            "the lane penalty starts this close to a lane; lane-gap.yaml: 0.75 m 365 "
            "successes / 51 runs with a collision of 456 (0.5 m 349 / 58, 1.0 m 369 / 51, "
            "but 28 of 156 on dynamic-dev.yaml's worlds)"),
    Setting("lane_patience_s", "s", "> 0 (inf: never)", "addition",
            "after this long within 0.3 m of one place the lane penalty fades out; "
            "dynamic-dev.yaml: successes 122 -> 128 of 156 at the same 15 runs with a "
            "collision"),
    Setting("lane_detour_ratio", "-", ">= 0 (0: never)", "addition",
            "take a route around the remembered lanes when at most this many times as long "
            "(plus 1 m); dynamic-dev.yaml and dynamic-dev-large.yaml: 1.5 gave 148 / 5 and 412 "
            "/ 16 successes / runs with a collision", paper=0.0),
    Setting("lane_detour_every_s", "s", "> 0", "addition",
            "how often the route is checked against the lanes; dynamic-dev-large.yaml: 1, 2, "
            "3 s gave 406 / 28, 406 / 26, 403 / 25"),
    Setting("lane_detour_ahead_s", "s", ">= 0", "addition",
            "a detour also keeps clear of each moving obstacle's straight way ahead this long; "
            "612 development runs: 4.5 s 144 / 4 and 405 / 11, 0 s 136 / 8 and 406 / 26"),
    Setting("anticipation_s", "s", ">= 0 (0: off)", "addition",
            "rank samples lower whose straight way on from the rollout's end meets a "
            "predicted moving obstacle within this long (planning.prediction.Anticipation); "
            "off by default, on in fuzzy-dwa-crowd (CrowdNav's validation cases, "
            f"{_PERF}, Issue 26)", paper=0.0),
    Setting("anticipation_penalty", "-", "[0, 1]", "addition",
            "share of a sample's score taken for a way on that meets a predicted obstacle "
            "right after the rollout (none at anticipation_s)"),
    Setting("anticipation_growth_mps", "m/s", ">= 0", "addition",
            "how fast each predicted obstacle's disc grows with time in that check, the "
            "prediction's uncertainty"),
    Setting("recovery", "-", "a mapping of its settings, or false", "addition",
            "stuck detection and recovery behaviours (rotate, back up, replan, wait; "
            f"planning.wrappers.recovery; {_PERF}, Safety)", paper=False),
    Setting("compensation", "-", "a mapping of its settings, or false", "addition",
            "pose and obstacle filters, latency compensation, watchdog "
            f"(planning.wrappers.compensation; {_PERF}, Realism)", paper=False),
)
"""fuzzy-dwa's keys, in the order of the printed table."""

BARE_PLANNERS = frozenset({"fuzzy-dwa-paper"})
"""Planners that are the paper's algorithm: :func:`make_planner
<fuzzydwa.planning.presets.factory.make_planner>` wraps no layer around them (the layers are
additions; ``fuzzy-dwa`` with its parameters has them)."""


@dataclass(frozen=True)
class Preset:
    """fuzzy-dwa under another name with other defaults for some keys (every key still given).

    Attributes:
        name: the registered planner name.
        values: key -> the preset's default (keys of :data:`FUZZY_DWA_SETTINGS`, no layer).
        source: where those values come from: the cases they were chosen on, and the document
            holding the numbers.
    """

    name: str
    values: Mapping[str, Any]
    source: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "values", MappingProxyType(dict(self.values)))
        known = {s.key for s in FUZZY_DWA_SETTINGS} - set(LAYERS)
        unknown = sorted(set(self.values) - known)
        if unknown:
            raise ValueError(f"preset {self.name}: not a key of fuzzy-dwa: {unknown}")


PRESETS: Mapping[str, Preset] = MappingProxyType({p.name: p for p in (
    Preset("fuzzy-dwa-crowd",
           {"anticipation_s": 8.0, "anticipation_penalty": 0.9, "anticipation_growth_mps": 0.2,
            "lane_penalty": 0.0, "lane_detour_ratio": 0.0},
           "the crowd setting: people who do not see the robot walk through wherever it "
           "stands, so the robot anticipates their straight walks 8 s ahead (discs grown "
           "0.2 m/s) and keeps no lanes (a crowd's wake is where it is safe to be); chosen on "
           "CrowdNav's validation cases 0-99 (its phase val, seeds 0-99, none of the 500 test "
           f"cases): most successes, then fewest collisions, then the shortest time ({_PERF}, "
           "Issue 26)"),
)})
"""fuzzy-dwa's presets by name: fuzzy-dwa with other defaults, and the layers as fuzzy-dwa has
them (:func:`make_planner <fuzzydwa.planning.presets.factory.make_planner>`)."""


def paper_params() -> dict[str, Any]:
    """The additions' paper values: ``fuzzy-dwa`` with these is the paper's algorithm."""
    return {s.key: s.paper for s in FUZZY_DWA_SETTINGS
            if s.paper is not _SAME and s.key not in LAYERS}


def defaults_of(factory: Callable[..., Any], terms: type | None, *, layers: bool = True
              ) -> dict[str, Any]:
    """Each key's default, from the factory's signature and the terms' fields."""
    out: dict[str, Any] = {}
    for name, p in inspect.signature(factory).parameters.items():
        if name in ("robot", "window") or p.default is inspect.Parameter.empty \
                or name == "terms" and terms is not None:  # listed field by field
            continue
        out[name] = p.default
    if terms is not None:
        for f in dataclasses.fields(terms):
            out[f"terms.{f.name}"] = f.default
    for layer in LAYERS if layers else ():
        out[layer] = "on"
    return out


def shown(value: Any) -> str:
    """A default as the table prints it (``true``, ``0.08, 0.2, 0.1``, ``6``)."""
    if value is None:
        return "None"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, tuple):
        return ", ".join(shown(v) for v in value)
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def rows(factory: Callable[..., Any], settings: Sequence[Setting] = FUZZY_DWA_SETTINGS,
         terms: type | None = None, *, layers: bool = True) -> list[dict[str, str]]:
    """The table: ``key, default, unit, range, provenance, paper, source`` per key.

    Raises:
        ValueError: a key of the factory (or the terms) has no setting, or a setting names a
            key the factory does not have: the table and the code disagree.
    """
    defaults = defaults_of(factory, terms, layers=layers)
    known = {s.key for s in settings}
    missing = [k for k in defaults if k not in known]
    extra = [k for k in known if k not in defaults]
    if missing or extra:
        raise ValueError(f"settings table out of date: without an entry {missing}, "
                         f"not a key {extra}")
    out = []
    for s in settings:
        d = defaults[s.key]
        paper = d if s.paper is _SAME else s.paper
        if s.key in LAYERS:
            paper = "off" if s.paper is False else "on"
        out.append({"key": s.key, "default": shown(d), "unit": s.unit, "range": s.range,
                    "provenance": s.provenance, "paper": shown(paper), "source": s.source})
    return out


def markdown_table(factory: Callable[..., Any], terms: type | None = None) -> str:
    """:func:`rows` as the Markdown table docs/design.md holds, a column per preset.

    A preset's column holds its value where it differs from the default, and is empty where
    the preset keeps it.
    """
    presets = list(PRESETS.values())
    lines = [" | ".join(["key", "default", "unit", "range", "provenance", "fuzzy-dwa-paper",
                         *(p.name for p in presets), "source"]),
             "|".join(["---"] * (7 + len(presets)))]
    for r in rows(factory, terms=terms):
        own = [shown(p.values[r["key"]]) if r["key"] in p.values else "" for p in presets]
        cells = [f"`{r['key']}`", r["default"], r["unit"], r["range"], r["provenance"],
                 r["paper"], *own, r["source"]]
        lines.append(" | ".join(c.replace("|", "/") for c in cells))
    return "\n".join(lines) + "\n"
