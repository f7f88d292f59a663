"""No module-level mutable state outside the registries.

Shared tables are read-only (``MappingProxyType``, tuples, frozen dataclasses), so no caller can
change what another one sees; extension points are :class:`fuzzydwa.registry.Registry` objects.
The only module-level memos left are of pure results, listed here with why they are no state.
"""

from __future__ import annotations

import collections
import functools
import importlib
import pkgutil

import fuzzydwa
from fuzzydwa.registry import Registry

MUTABLE = (dict, list, set, bytearray, collections.deque)

PURE_MEMOS = {
    # (h, w) -> bit widths of the A* heap key: arithmetic on two ints
    "fuzzydwa.planning.astar._key_bits",
    # (vertices, radius) -> the Footprint of a robot: frozen, its arrays only read
    "fuzzydwa.world.footprint._footprint",
}


def _modules():
    for info in pkgutil.walk_packages(fuzzydwa.__path__, "fuzzydwa."):
        try:
            yield importlib.import_module(info.name)
        except ImportError:  # an optional extra (optuna, mcap, gymnasium) not installed
            continue


def test_no_public_module_level_container_is_mutable():
    mutable = sorted(f"{m.__name__}.{k}" for m in _modules() for k, v in vars(m).items()
                     if not k.startswith("_") and isinstance(v, MUTABLE))
    assert mutable == []


def test_module_level_memos_are_the_pure_ones():
    memos = set()
    for m in _modules():
        for k, v in vars(m).items():
            if isinstance(v, functools._lru_cache_wrapper) and v.__module__ == m.__name__:
                memos.add(f"{m.__name__}.{k}")
    assert memos == PURE_MEMOS


def test_the_registries_are_the_extension_points():
    registries = {f"{m.__name__}.{k}" for m in _modules() for k, v in vars(m).items()
                  if isinstance(v, Registry) and not k.startswith("_")}
    assert {"fuzzydwa.planning.parts.PLANNERS", "fuzzydwa.planning.parts.CRITICS",
            "fuzzydwa.world.obstacles.MOTIONS", "fuzzydwa.campaign.spec.SOURCE_KINDS",
            "fuzzydwa.robot.ROBOT_MODELS", "fuzzydwa.scenario.build.REFERENCES"} <= registries
