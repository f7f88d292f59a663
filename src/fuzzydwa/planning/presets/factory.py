"""Building planners by name: the registry of presets, plus the recovery layer around them."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.planning.core.base import Planner
from fuzzydwa.planning.core.parts import PLANNERS
from fuzzydwa.planning.presets.settings import (
    BARE_PLANNERS,
    FUZZY_DWA_SETTINGS,
    LAYERS,
    PRESETS,
    defaults_of,
    rows,
    shown,
)
from fuzzydwa.planning.wrappers.compensation import compensation_config, with_compensation
from fuzzydwa.planning.wrappers.recovery import recovery_config, with_recovery

__all__ = ["make_planner", "planner_names", "planner_rows"]


def planner_names() -> list[str]:
    """Registered planner names, sorted."""
    return PLANNERS.names()


def make_planner(name: str, robot: RobotConfig, window: WindowConfig,
                 params: Mapping[str, Any] | None = None) -> Planner:
    """Build the planner registered under ``name``.

    The recovery layer (:mod:`fuzzydwa.planning.wrappers.recovery`) wraps any planner when the
    parameters hold ``recovery`` (``{enabled: false}`` or ``false`` leaves it bare). The
    compensation layer (:mod:`fuzzydwa.planning.wrappers.compensation`: pose and obstacle filters,
    latency compensation, watchdog) wraps that when the parameters hold ``compensation`` (a
    mapping of its fields, ``{}`` for its typical defaults; ``false`` leaves it out). Scenarios
    and campaign sources pass ``compensation: {}`` unless told otherwise, so every planner a
    user runs has it. Neither wraps the paper's algorithm (``fuzzy-dwa-paper``,
    :data:`~fuzzydwa.planning.presets.settings.BARE_PLANNERS`).

    Raises:
        PlannerError: unknown name (with a suggestion) or invalid parameters.
    """
    params = dict(params or {})
    recovery = recovery_config(params.pop("recovery", None)) if "recovery" in params else None
    compensation = (compensation_config(params.pop("compensation"))
                    if "compensation" in params else None)
    if name in BARE_PLANNERS:  # the paper's algorithm: the layers are additions
        recovery = compensation = None
    planner: Planner = PLANNERS.build(name, params, where=name, robot=robot, window=window)
    if recovery is not None:
        planner = with_recovery(planner, recovery)
    if compensation is not None:
        planner = with_compensation(planner, compensation)
    return planner


def planner_rows(name: str) -> list[dict[str, str]]:
    """A registered planner's settings table (:func:`fuzzydwa.planning.presets.settings.rows`).

    fuzzy-dwa and its presets have one (a preset's defaults are its own; a key it sets says so,
    with fuzzy-dwa's default; :data:`~fuzzydwa.planning.presets.settings.PRESETS` says where its
    values come from); another planner lists its keys and defaults.

    Raises:
        PlannerError: ``name`` is not a registered planner (with a suggestion).
    """
    from fuzzydwa.planning.presets.fuzzy_dwa import ImprovedTerms

    factory = PLANNERS.get(name, "planners --params")
    if name == "fuzzy-dwa":
        return rows(factory, terms=ImprovedTerms)
    if name in PRESETS:
        preset = PRESETS[name]
        table = rows(factory, terms=ImprovedTerms)
        fuzzy = rows(PLANNERS.get("fuzzy-dwa"), terms=ImprovedTerms)
        for r, f in zip(table, fuzzy, strict=True):
            r["paper"] = f["paper"]  # the paper preset's value, not the preset's default
            if r["key"] in preset.values:
                r["source"] = f"{name}'s value (fuzzy-dwa: {f['default']}). {r['source']}"
        return table
    if name in BARE_PLANNERS:
        keys = set(defaults_of(factory, ImprovedTerms)) - set(LAYERS)
        return rows(factory, [s for s in FUZZY_DWA_SETTINGS if s.key in keys],
                    terms=ImprovedTerms, layers=False)
    return [{"key": k, "default": shown(d), "unit": "-", "range": "-", "provenance": "-",
             "paper": "-", "source": "no settings table for this planner yet"}
            for k, d in defaults_of(factory, None, layers=False).items()]
