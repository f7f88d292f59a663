"""A commented scenario file to start a world from (``fuzzydwa new world``).

:func:`world_template` writes every section of :class:`~fuzzydwa.scenario.schema.ScenarioSpec`
in the file's order: the ones it fills (from a bundled scenario, a map file, or a small example
room) with their values, each settings section (robot, window, sensor, recovery) with its other
keys as commented lines holding their defaults, units and one line of documentation. The
comments come from the same docstrings as ``docs/scenarios.md``, so they cannot drift from
what the file accepts; the text is checked by parsing it before it is returned.
"""

from __future__ import annotations

import dataclasses
import math
import os
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from fuzzydwa.config import ROBOT_PRESETS, RobotConfig, SensorConfig, WindowConfig
from fuzzydwa.errors import ScenarioError
from fuzzydwa.fields import doc_attributes
from fuzzydwa.scenario.schema import MapSpec, ScenarioSpec, parse_scenario

__all__ = ["world_template", "example_room"]


def example_room() -> dict[str, Any]:
    """The world of a template without ``--from`` or ``--map`` (a new copy every call).

    A 10 m x 8 m room with one obstacle of each kind: a known box and disc, an unseen box and a
    shuttling square.
    """
    return {
        "map": {"size_m": [10.0, 8.0], "resolution_m": 0.1, "border": True},
        "start": {"x": 1.0, "y": 1.0, "theta_deg": 0.0},
        "goal": {"x": 9.0, "y": 7.0},
        "obstacles": {
            "static": [{"rect": [4.0, 0.0, 4.5, 4.5]}, {"disc": [7.0, 4.0, 0.5]}],
            "new": [{"rect": [2.0, 4.0, 2.6, 4.6]}],
            "dynamic": [{"shape": "square", "size_m": 0.2,
                         "motion": {"type": "back_and_forth", "a": [6.0, 6.5], "b": [6.0, 1.5],
                                    "speed_mps": 0.5}}],
        },
        "randomize": {"start_jitter_m": 0.2, "heading_jitter_deg": 10.0, "phase_jitter_s": 2.0},
        "time_limit_s": 60.0,
    }


_WIDTH = 100


def _flow(value: Any) -> str:
    """``value`` as one line of flow-style YAML."""
    return str(yaml.safe_dump(value, default_flow_style=True, sort_keys=False,
                              width=10_000)).strip().removesuffix("...").strip()


def _wrap(text: str, indent: str = "") -> list[str]:
    """``text`` as comment lines of at most :data:`_WIDTH` characters."""
    words = text.split()
    lines: list[str] = []
    line = f"{indent}#"
    for w in words:
        if len(line) + 1 + len(w) > _WIDTH and line != f"{indent}#":
            lines.append(line)
            line = f"{indent}#"
        line += " " + w
    lines.append(line)
    return lines


def _first_sentence(text: str, room: int) -> str:
    head = text.split(". ")[0].split("; ")[0].rstrip(".")
    return head if len(head) <= room else head[:max(room - 3, 0)].rstrip() + "..."


def _default_text(value: Any) -> str:
    if isinstance(value, float) and not math.isfinite(value):
        return ".inf" if value > 0 else "-.inf"
    if isinstance(value, float):
        return f"{value:.6g}"
    return _flow(list(value) if isinstance(value, tuple) else value)


def _commented_fields(cls: type[Any], skip: set[str], indent: str = "  ") -> list[str]:
    """``#   key: default   # what it is`` for each field of ``cls`` not in ``skip``."""
    docs = doc_attributes(cls)
    rows = []
    for f in dataclasses.fields(cls):
        if f.name in skip:
            continue
        default = f.default if f.default is not dataclasses.MISSING else (
            f.default_factory() if f.default_factory is not dataclasses.MISSING else None)
        rows.append((f"{indent}# {f.name}: {_default_text(default)}", docs.get(f.name, "")))
    pad = max((len(a) for a, _ in rows), default=0) + 2
    return [f"{a:<{pad}}# {_first_sentence(b, _WIDTH - pad - 2)}" if b else a for a, b in rows]


def _section(name: str, value: Any, cls: type[Any] | None = None,
             skip: frozenset[str] = frozenset()) -> list[str]:
    """A settings section: its values, then its other fields commented out."""
    if cls is None:
        return [f"{name}: {_flow(value)}"]
    given = dict(value)
    lines = [f"{name}:" + ("" if given else "   # the defaults; uncomment a key to change it")]
    lines += [f"  {k}: {_flow(v)}" for k, v in given.items()]
    return lines + _commented_fields(cls, set(given) | set(skip))


def world_template(path: str | Path, *, base: ScenarioSpec | None = None,
                   base_dir: Path | None = None, map_file: str | Path | None = None,
                   origin: str = "") -> str:
    """The text of a commented scenario file to be written at ``path``.

    Args:
        path: where the file will be written (its stem is the scenario's name; map files are
            written relative to its folder).
        base: a scenario whose values fill the file (``--from``); None for the example room.
        base_dir: the folder ``base``'s relative map file is resolved against.
        map_file: a map file (ROS YAML, Moving AI ``.map``, ``.npy`` or image) for the world,
            with a start and a goal drawn in its free space (``--map``).
        origin: what the world was made from, for the header.

    Raises:
        ScenarioError: the map has no free start-goal pair, or ``base`` cannot be rewritten.
        MapError: the map file is missing or malformed.
    """
    from fuzzydwa.planning import planner_names
    from fuzzydwa.planning.wrappers.recovery import RecoveryConfig

    out = Path(path)
    data: dict[str, Any] = {}
    if base is not None:
        data = base.model_dump(mode="json", exclude_unset=True)
        data.pop("name", None)
        m = data.get("map", {})
        if "file" in m and base_dir is not None and not Path(m["file"]).is_absolute():
            m["file"] = _relative(base_dir / m["file"], out)
    elif map_file is None:
        data = {"description": "my world: a room with one obstacle of each kind",
                **example_room()}
    if map_file is not None:
        data.update(_map_world(Path(map_file), out))
    spec_fields = ScenarioSpec.model_fields
    docs = doc_attributes(ScenarioSpec)
    lines = [f"# A fuzzydwa scenario, written by `fuzzydwa new world`{origin}.",
             f"# Run it with: fuzzydwa run {out.as_posix()}",
             "# Every key, its unit and range: docs/scenarios.md, or `fuzzydwa schema scenario`",
             "# (JSON Schema for editors). Units are in the names: _m metres, _s seconds,",
             "# _mps m/s, _radps rad/s, _mps2 m/s², _deg degrees. Lines starting with # are",
             "# comments.",
             ""]
    for key in spec_fields:
        lines += _wrap(docs.get(key, key))
        if key == "name":
            lines.append(f"name: {_flow(out.stem)}")
        elif key == "description":
            lines.append(f"description: {_flow(data.get('description', ''))}")
        elif key == "robot":
            robot = dict(data.get("robot", {"preset": "paper"}))
            lines += _wrap(f"Presets: {', '.join(ROBOT_PRESETS)}.")
            lines += _section("robot", robot, RobotConfig, frozenset({"preset"}))
        elif key == "window":
            lines += _section("window", data.get("window", {}), WindowConfig)
        elif key == "sensor":
            lines += _section("sensor", data.get("sensor", {}), SensorConfig)
        elif key == "recovery":
            lines += _section("recovery", data.get("recovery", {}), RecoveryConfig)
        elif key == "planner":
            lines.append(f"planner: {data.get('planner', 'fuzzy-dwa')}   # one of: "
                         f"{', '.join(planner_names())}")
        elif key == "planner_params":
            params = data.get("planner_params", {})
            lines.append(f"planner_params: {_flow(params)}" if params else "planner_params: {}")
            lines.append("  # e.g. {dwa: {weights: [0.8, 0.1, 0.1]}, fuzzy-dwa: {controller: "
                         "best.yaml}}")
        elif key == "obstacles":
            lines += _obstacles(data.get("obstacles", {}))
        elif key == "realism":
            lines.append(f"realism: {_flow(data.get('realism', 'ideal'))}")
        elif key in data:
            lines.append(f"{key}: {_flow(data[key])}")
        else:
            default = spec_fields[key].get_default(call_default_factory=True)
            if hasattr(default, "model_dump"):
                default = default.model_dump(mode="json")
            lines.append(f"{key}: {_flow(default)}")
        lines.append("")
    text = "\n".join(lines)
    parse_scenario(yaml.safe_load(text), str(out))  # what is written must be accepted
    return text


def _obstacles(obstacles: dict[str, Any]) -> list[str]:
    docs = doc_attributes(ScenarioSpec.model_fields["obstacles"].annotation)
    lines = ["obstacles:"]
    examples = {"static": "{rect: [xmin, ymin, xmax, ymax]} or {disc: [x, y, radius]} (m)",
                "new": "the same shapes, unknown until the sensor sees them",
                "dynamic": "{shape: square, size_m: 0.2, motion: {type: back_and_forth, "
                           "a: [x, y], b: [x, y], speed_mps: 0.5}}"}
    for kind in ("static", "new", "dynamic"):
        lines += _wrap(f"{docs.get(kind, kind)} Each one: {examples[kind]}.", "  ")
        items = obstacles.get(kind, [])
        if not items:
            lines.append(f"  {kind}: []")
            continue
        lines.append(f"  {kind}:")
        lines += [f"    - {_flow(item)}" for item in items]
    from fuzzydwa.world.obstacles import MOTIONS

    lines += _wrap(f"Motions (type): {', '.join(MOTIONS.names())}; their parameters in "
                   f"docs/scenarios.md.", "  ")
    return lines


def _relative(target: Path, out: Path) -> str:
    """``target`` relative to ``out``'s folder (absolute when on another drive)."""
    try:
        return Path(os.path.relpath(os.path.abspath(target),
                                    os.path.abspath(out.parent))).as_posix()
    except ValueError:
        return Path(os.path.abspath(target)).as_posix()


def _map_world(map_file: Path, out: Path) -> dict[str, Any]:
    """The ``map``, ``start`` and ``goal`` of a world on ``map_file``.

    The start and the goal are the pair :func:`fuzzydwa.scenario.generator.sample_start_goal`
    draws with seed 0 for the paper's robot: both clear of every obstacle (unknown cells of a
    ROS map count as obstacles), joined by a free path, at least half the map's smaller side
    apart (at most 10 m), the map's being the extent of its free cells (a ROS map is mostly
    unknown space round a small known area).
    """
    from fuzzydwa.scenario.generator import sample_start_goal
    from fuzzydwa.world.grid import load_map

    spec = MapSpec(file=str(map_file))  # the defaults a scenario's map section has
    grid = load_map(map_file, resolution_m=spec.resolution_m, origin_xy_m=spec.origin_xy_m)
    iy, ix = np.nonzero(~grid.occupied)
    if not len(ix):
        raise ScenarioError("the map has no free cell", str(map_file))
    span = np.ptp(grid.cell_to_world(np.column_stack([ix, iy])), axis=0)
    separation = min(10.0, 0.5 * float(span.min()))
    radius = RobotConfig().radius_m
    try:
        start, goal = sample_start_goal(grid, radius, np.random.default_rng(0),
                                        min_separation_m=separation)
    except ScenarioError:
        start, goal = sample_start_goal(grid, radius, np.random.default_rng(0),
                                        min_separation_m=0.0)
    heading = math.degrees(math.atan2(goal[1] - start[1], goal[0] - start[0]))
    return {"description": f"my world on {map_file.name}",
            "map": {"file": _relative(map_file, out)},
            "start": {"x": round(start[0], 3), "y": round(start[1], 3),
                      "theta_deg": round(heading, 1)},
            "goal": {"x": round(goal[0], 3), "y": round(goal[1], 3)}}
