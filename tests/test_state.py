"""No module-level mutable state outside the registries.

Shared tables are read-only (``MappingProxyType``, tuples, frozen dataclasses), so no caller can
change what another one sees; extension points are :class:`fuzzydwa.registry.Registry` objects.
The only module-level memos left are of pure results, listed here with why they are no state.
"""

from __future__ import annotations

import collections
import copy
import functools
import importlib
import pkgutil
from importlib import resources

import fuzzydwa
from fuzzydwa.registry import Registry

MUTABLE = (dict, list, set, bytearray, collections.deque)

PURE_MEMOS = {
    # (h, w) -> bit widths of the A* heap key: arithmetic on two ints
    "fuzzydwa.planning.route.astar._key_bits",
    # (vertices, radius) -> the Footprint of a robot: frozen, its arrays only read
    "fuzzydwa.world.footprint._footprint",
    # (resolved path, modification time, size) -> a YAML file's parse: handed out as copies
    "fuzzydwa.scenario.schema._parse_yaml",
    # (source, resolution, origin, shape, cell bytes) -> an OccupancyGrid: immutable, like its
    # distance field
    "fuzzydwa.scenario.build._grid_of",
    # a dataclass or callable -> the types its fields or parameters declare: read from the
    # source, which does not change while the process runs
    "fuzzydwa.fields._declared_types",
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


def _containers() -> dict[str, object]:
    return {f"{m.__name__}.{k}": v for m in _modules() for k, v in vars(m).items()
            if not k.startswith("__") and isinstance(v, MUTABLE)}


def test_no_module_level_container_changes_while_the_package_works(tmp_path):
    """Private tables too: after campaigns of a scenario file and a random world, all are as before.

    A module-level cache that the code fills while it runs would be state shared by every
    caller; the memos above are the only caches.
    """
    from click.testing import CliRunner

    from fuzzydwa.bench.runner import plan_runs, run_chunk
    from fuzzydwa.bench.spec import load_campaign_file
    from fuzzydwa.cli import cli

    bundled = resources.files("fuzzydwa.scenario.bundled") / "corridor-crossing.yaml"
    (tmp_path / "s.yaml").write_text(bundled.read_text())
    (tmp_path / "c.yaml").write_text(
        "name: state\nseeds: [0, 1]\nplanners: [fuzzy-dwa, dwa]\ntime_limit_s: 3\nsources:\n"
        "  - {type: scenario, refs: [s.yaml]}\n"
        "  - {type: random, worlds: 1, size_m: [8, 8], density: 0.05, dynamic: 1,"
        " min_separation_m: 4}\n")
    before = {k: copy.deepcopy(v) for k, v in _containers().items()}
    for db in ("a.sqlite", "b.sqlite"):  # twice: the second reads and sets up from the memos
        result = CliRunner().invoke(cli, ["bench", str(tmp_path / "c.yaml"), "--db",
                                          str(tmp_path / db), "--workers", "1"])
        assert result.exit_code == 0, result.output
    # the same runs in this process (bench's workers are processes of their own)
    tasks = plan_runs(load_campaign_file(tmp_path / "c.yaml"))
    assert all(r.status != "error" for r in run_chunk(tasks) + run_chunk(tasks))
    after = _containers()
    assert sorted(after) == sorted(before)
    assert sorted(k for k, v in after.items() if v != before[k]) == []


def test_the_registries_are_the_extension_points():
    registries = {f"{m.__name__}.{k}" for m in _modules() for k, v in vars(m).items()
                  if isinstance(v, Registry) and not k.startswith("_")}
    assert {"fuzzydwa.planning.core.parts.PLANNERS", "fuzzydwa.planning.core.parts.CRITICS",
            "fuzzydwa.world.obstacles.MOTIONS", "fuzzydwa.scenario.kinds.SOURCE_KINDS",
            "fuzzydwa.robot.ROBOT_MODELS", "fuzzydwa.scenario.build.REFERENCES"} <= registries
