"""An episode as an MCAP file for Foxglove (extra ``[mcap]``): the scene, the pose and plots.

:func:`write_episode_mcap` writes one episode with the ``mcap`` library, JSON-encoded messages
and Foxglove's well-known schemas (``foxglove.SceneUpdate``, ``foxglove.FrameTransform``,
``foxglove.PoseInFrame``, ``foxglove.PointCloud``; field names as documented at
https://docs.foxglove.dev/docs/visualization/message-schemas/scene-update/,
https://docs.foxglove.dev/docs/visualization/message-schemas/frame-transform/,
https://docs.foxglove.dev/docs/visualization/message-schemas/pose-in-frame/ and
https://docs.foxglove.dev/docs/visualization/message-schemas/point-cloud/), so the file opens
in Foxglove's 3D panel with the timeline, and plain JSON messages (schemas ``fuzzydwa.*``) whose
fields plot in its Plot panel (e.g. ``/planner/decision.weights.heading``).

Times are simulated: a message about instant ``t`` (s) is logged and published at ``t`` ns
after the epoch. Frames: ``map`` (the world frame) and ``base_link`` (the robot).

Topics (``n`` = the episode's cycles; "per instant" = the start and after each cycle, n + 1):

=========================  =======================  ===========  ===================================
topic                      schema                   messages     content
=========================  =======================  ===========  ===================================
``/scene/map``             foxglove.SceneUpdate     1 (t = 0)    true static map (cubes, one per run
                                                                 of occupied cells in a row; grey:
                                                                 known at the start, orange: new),
                                                                 start arrow and goal disc
``/scene/path``            foxglove.SceneUpdate     per route    the planner's global route (line)
                                                                 and its key sub-goals (spheres):
                                                                 one message each time it took a
                                                                 new one (its first plan, every
                                                                 replan and detour) at the time of
                                                                 that cycle, replacing the last one;
                                                                 only when it has one
``/scene/obstacles``       foxglove.SceneUpdate     per instant  moving obstacles (cylinders, cubes
                                                                 for squares); only when there are
``/scene/robot``           foxglove.SceneUpdate     per instant  footprint disc and heading arrow,
                                                                 and the point the planner aims at;
                                                                 with realism also the estimated
                                                                 pose (orange outline and arrow;
                                                                 deleted at the last instant, which
                                                                 has none)
``/scene/trajectory``      foxglove.SceneUpdate     1 (end)      the path driven (line)
``/tf``                    foxglove.FrameTransform  per instant  ``map`` -> ``base_link``
``/robot/pose``            foxglove.PoseInFrame     per instant  the robot's pose in ``map``
``/robot/estimated_pose``  foxglove.PoseInFrame     n            realism only: the pose estimate the
                                                                 planner was given, per cycle at the
                                                                 time it ran
``/robot/state``           fuzzydwa.RobotState      per instant  t, x, y, theta, v, w, clearance,
                                                                 distance to goal
``/planner/decision``      fuzzydwa.Decision        n            per cycle, at the time it ran: the
                                                                 command applied (v, w), weights and
                                                                 inputs by name (fuzzy-dwa: its
                                                                 controller inputs), mode, status,
                                                                 target, the route held and the key
                                                                 sub-goal it headed for, evaluation
                                                                 terms, compute time
``/perception/tracks``     foxglove.SceneUpdate     n            realism only: per cycle the
                                                                 obstacles reported to the planner,
                                                                 one entity ``track-ID`` each: a
                                                                 disc of the reported size, the
                                                                 velocity as an arrow 1 s long, the
                                                                 2-sigma position covariance ellipse
                                                                 (a flat cylinder; none when the
                                                                 covariance is unknown) and the id
                                                                 as a label; an ``ALL`` deletion
                                                                 first clears the last cycle's
``/perception/scan``       foxglove.PointCloud      n            realism with ``perception: lidar``:
                                                                 per cycle the lidar returns in
                                                                 ``map`` (float32 x, y)
``/episode/metrics``       fuzzydwa.EpisodeMetrics  1 (end)      the metrics and outcome
=========================  =======================  ===========  ===================================

Beside them, ROS 2 messages (``ros2msg`` schemas, CDR; :mod:`fuzzydwa.export.ros2_mcap`):
``/odom`` (nav_msgs/Odometry), ``/cmd_vel`` (geometry_msgs/Twist), ``/plan`` (nav_msgs/Path),
``/scan`` (sensor_msgs/LaserScan, cast noise-free from the true pose) and ``/obstacles``
(visualization_msgs/MarkerArray, only when there are moving obstacles), which ROS 2 tools read.

An ideal run (no realism) has none of the realism topics. Cycle
``c`` (from 0) of the perception topics ran at ``t_c``, as ``/planner/decision`` cycle
``c + 1``.

Non-finite numbers are written as JSON ``null``. The file also carries a metadata record
``fuzzydwa.episode`` (scenario, planner, seed, outcome).
"""

from __future__ import annotations

import base64
import json
import math
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.errors import FuzzyDWAError
from fuzzydwa.planning.core.base import MODE_CODES
from fuzzydwa.sim.episode import Episode, PerceptionLog, RouteLog
from fuzzydwa.sim.simulator import SimSetup

__all__ = ["write_episode_mcap", "write_scenario_episode", "require_mcap", "compare_mcap_path",
           "TOPICS", "REALISM_TOPICS", "SCHEMAS", "MCAP_EXTRA_HINT"]

MCAP_EXTRA_HINT = ("the mcap package is not installed; install the extra: "
                   "pip install 'fuzzydwa[mcap]'")
"""The message of the one-line error when the ``mcap`` package is missing."""

MAP_FRAME = "map"
ROBOT_FRAME = "base_link"

# ---------------------------------------------------------------------------------------------
# Schemas (JSON Schema, as Foxglove's well-known JSON schemas define the fields)
# ---------------------------------------------------------------------------------------------


def _num(description: str = "") -> dict[str, Any]:
    out: dict[str, Any] = {"type": "number"}
    if description:
        out["description"] = description
    return out


def _obj(title: str, properties: Mapping[str, Any], description: str = "",
         required: bool = True, optional: tuple[str, ...] = ()) -> dict[str, Any]:
    out: dict[str, Any] = {"title": title, "type": "object", "properties": dict(properties)}
    if description:
        out["description"] = description
    if required:
        out["required"] = [k for k in properties if k not in optional]
    return out


def _arr(items: Mapping[str, Any]) -> dict[str, Any]:
    return {"type": "array", "items": dict(items)}


_TIME = {"type": "object", "title": "time",
         "properties": {"sec": {"type": "integer", "minimum": 0},
                        "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}}
_DURATION = {"type": "object", "title": "duration",
             "properties": {"sec": {"type": "integer"},
                            "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}}}
_VECTOR3 = _obj("foxglove.Vector3", {"x": _num(), "y": _num(), "z": _num()})
_POINT3 = _obj("foxglove.Point3", {"x": _num(), "y": _num(), "z": _num()})
_QUATERNION = _obj("foxglove.Quaternion", {"x": _num(), "y": _num(), "z": _num(), "w": _num()})
_POSE = _obj("foxglove.Pose", {"position": _VECTOR3, "orientation": _QUATERNION})
_COLOR = _obj("foxglove.Color", {"r": _num(), "g": _num(), "b": _num(), "a": _num()},
              "RGBA, each between 0 and 1")
_KEY_VALUE = _obj("foxglove.KeyValuePair", {"key": {"type": "string"},
                                            "value": {"type": "string"}})
_INDICES = _arr({"type": "integer", "minimum": 0})
_ARROW = _obj("foxglove.ArrowPrimitive", {
    "pose": _POSE, "shaft_length": _num(), "shaft_diameter": _num(), "head_length": _num(),
    "head_diameter": _num(), "color": _COLOR})
_CUBE = _obj("foxglove.CubePrimitive", {"pose": _POSE, "size": _VECTOR3, "color": _COLOR})
_SPHERE = _obj("foxglove.SpherePrimitive", {"pose": _POSE, "size": _VECTOR3, "color": _COLOR})
_CYLINDER = _obj("foxglove.CylinderPrimitive", {
    "pose": _POSE, "size": _VECTOR3, "bottom_scale": _num(), "top_scale": _num(),
    "color": _COLOR})
_LINE_TYPE = {"title": "foxglove.LineType",
              "oneOf": [{"title": "LINE_STRIP", "const": 0}, {"title": "LINE_LOOP", "const": 1},
                        {"title": "LINE_LIST", "const": 2}]}
_LINE = _obj("foxglove.LinePrimitive", {
    "type": _LINE_TYPE, "pose": _POSE, "thickness": _num(),
    "scale_invariant": {"type": "boolean"}, "points": _arr(_POINT3), "color": _COLOR,
    "colors": _arr(_COLOR), "indices": _INDICES})
_TRIANGLES = _obj("foxglove.TriangleListPrimitive", {
    "pose": _POSE, "points": _arr(_POINT3), "color": _COLOR, "colors": _arr(_COLOR),
    "indices": _INDICES})
_TEXT = _obj("foxglove.TextPrimitive", {
    "pose": _POSE, "billboard": {"type": "boolean"}, "font_size": _num(),
    "scale_invariant": {"type": "boolean"}, "color": _COLOR, "text": {"type": "string"}})
_MODEL = _obj("foxglove.ModelPrimitive", {
    "pose": _POSE, "scale": _VECTOR3, "color": _COLOR, "override_color": {"type": "boolean"},
    "url": {"type": "string"}, "media_type": {"type": "string"},
    "data": {"type": "string", "contentEncoding": "base64"}})
_ENTITY = _obj("foxglove.SceneEntity", {
    "timestamp": _TIME, "frame_id": {"type": "string"}, "id": {"type": "string"},
    "lifetime": _DURATION, "frame_locked": {"type": "boolean"}, "metadata": _arr(_KEY_VALUE),
    "arrows": _arr(_ARROW), "cubes": _arr(_CUBE), "spheres": _arr(_SPHERE),
    "cylinders": _arr(_CYLINDER), "lines": _arr(_LINE), "triangles": _arr(_TRIANGLES),
    "texts": _arr(_TEXT), "models": _arr(_MODEL)}, "A visual element in a 3D scene")
_DELETION = _obj("foxglove.SceneEntityDeletion", {
    "timestamp": _TIME,
    "type": {"title": "foxglove.SceneEntityDeletionType",
             "oneOf": [{"title": "MATCHING_ID", "const": 0}, {"title": "ALL", "const": 1}]},
    "id": {"type": "string"}})
_SCENE_UPDATE = _obj("foxglove.SceneUpdate", {"deletions": _arr(_DELETION),
                                             "entities": _arr(_ENTITY)},
                    "An update to the entities displayed in a 3D scene")
_FRAME_TRANSFORM = _obj("foxglove.FrameTransform", {
    "timestamp": _TIME, "parent_frame_id": {"type": "string"},
    "child_frame_id": {"type": "string"}, "translation": _VECTOR3, "rotation": _QUATERNION},
    "A transform between two reference frames in 3D space")
_POSE_IN_FRAME = _obj("foxglove.PoseInFrame", {
    "timestamp": _TIME, "frame_id": {"type": "string"}, "pose": _POSE},
    "A timestamped pose for an object or reference frame in 3D space")

_NUMERIC_TYPE = {"title": "foxglove.NumericType",
                 "oneOf": [{"title": name, "const": k} for k, name in enumerate(
                     ("UNKNOWN", "UINT8", "INT8", "UINT16", "INT16", "UINT32", "INT32",
                      "FLOAT32", "FLOAT64"))]}
_PACKED_FIELD = _obj("foxglove.PackedElementField", {
    "name": {"type": "string"}, "offset": {"type": "integer", "minimum": 0},
    "type": _NUMERIC_TYPE}, "A field present within each element in a byte array of packed "
    "elements")
_POINT_CLOUD = _obj("foxglove.PointCloud", {
    "timestamp": _TIME, "frame_id": {"type": "string"}, "pose": _POSE,
    "point_stride": {"type": "integer", "minimum": 0}, "fields": _arr(_PACKED_FIELD),
    "data": {"type": "string", "contentEncoding": "base64"}},
    "A collection of N-dimensional points, which may contain additional fields with "
    "information like normals, intensity, etc.")

_NUM_OR_NULL = {"type": ["number", "null"]}
_ROBOT_STATE = _obj("fuzzydwa.RobotState", {
    k: {**_NUM_OR_NULL, "description": d} for k, d in (
        ("t", "simulated time (s)"), ("x", "m"), ("y", "m"), ("theta", "heading (rad)"),
        ("v", "linear speed (m/s)"), ("w", "angular speed (rad/s)"),
        ("vy", "sideways speed, body frame (m/s; a holonomic robot model's, else absent)"),
        ("clearance", "footprint clearance to the true obstacles (m)"),
        ("distance_to_goal", "m"))},
    "The robot's state at one recorded instant", optional=("vy",))
_DECISION = _obj("fuzzydwa.Decision", {
    "cycle": {"type": "integer", "description": "cycle number, from 1"},
    "t": {**_NUM_OR_NULL, "description": "time the cycle ran (s)"},
    "command": _obj("fuzzydwa.Command", {"v": _NUM_OR_NULL, "w": _NUM_OR_NULL,
                                         "vy": _NUM_OR_NULL},
                    "command applied after the dynamic-window clamp (m/s, rad/s; vy: a "
                    "holonomic robot model's sideways speed, else absent)", optional=("vy",)),
    "weights": {"type": "object", "additionalProperties": _NUM_OR_NULL,
                "description": "evaluation weights used this cycle, by critic name"},
    "inputs": {"type": "object", "additionalProperties": _NUM_OR_NULL,
               "description": "the planner's recorded inputs by name (fuzzy-dwa: the fuzzy "
                              "controller's dist_goal and dist_obstacle)"},
    "mode": {"type": "integer", "description": "0 nominal, 1 rotate, 2 backup, 3 replan, 4 wait"},
    "mode_name": {"type": "string"},
    "status_ok": {"type": "boolean", "description": "a command was chosen among admissible "
                                                    "samples"},
    "n_admissible": {"type": ["integer", "null"]},
    "target": _obj("fuzzydwa.Target", {"x": _NUM_OR_NULL, "y": _NUM_OR_NULL},
                   "the point the local planner aimed at (m)"),
    "route": {"type": ["integer", "null"],
              "description": "the global route held, from 0: the index of its /scene/path "
                             "message (null: no route)"},
    "subgoal": _obj("fuzzydwa.Subgoal", {"index": {"type": ["integer", "null"]},
                                         "x": _NUM_OR_NULL, "y": _NUM_OR_NULL},
                    "the key sub-goal of that route the planner headed for (its index in the "
                    "route's sub-goals and position, m; null when unknown)"),
    "compute_ms": _NUM_OR_NULL,
    "terms": {"type": "object", "additionalProperties": _NUM_OR_NULL,
              "description": "weighted normalised evaluation terms of the chosen command"},
}, "What the planner decided in one control cycle")
_EPISODE_METRICS = {"title": "fuzzydwa.EpisodeMetrics", "type": "object",
                   "description": "The episode's metrics (see fuzzydwa.sim.episode.METRIC_KEYS)",
                   "properties": {"scenario": {"type": "string"}, "planner": {"type": "string"},
                                  "seed": {"type": "integer"}, "outcome": {"type": "string"}},
                   "additionalProperties": True}

SCHEMAS: Mapping[str, dict[str, Any]] = MappingProxyType({str(s["title"]): s for s in (
    _SCENE_UPDATE, _FRAME_TRANSFORM, _POSE_IN_FRAME, _ROBOT_STATE, _DECISION, _EPISODE_METRICS,
    _POINT_CLOUD)})
"""The JSON schemas that may be written, by name (a file registers the ones its topics use)."""

TOPICS: Mapping[str, str] = MappingProxyType({
    "/scene/map": "foxglove.SceneUpdate",
    "/scene/path": "foxglove.SceneUpdate",
    "/scene/obstacles": "foxglove.SceneUpdate",
    "/scene/robot": "foxglove.SceneUpdate",
    "/scene/trajectory": "foxglove.SceneUpdate",
    "/tf": "foxglove.FrameTransform",
    "/robot/pose": "foxglove.PoseInFrame",
    "/robot/estimated_pose": "foxglove.PoseInFrame",
    "/robot/state": "fuzzydwa.RobotState",
    "/planner/decision": "fuzzydwa.Decision",
    "/perception/tracks": "foxglove.SceneUpdate",
    "/perception/scan": "foxglove.PointCloud",
    "/episode/metrics": "fuzzydwa.EpisodeMetrics",
})
"""Every topic an episode may have, with its schema (``/scene/path`` and ``/scene/obstacles``
only when the planner has a global path and the world has moving obstacles, the
:data:`REALISM_TOPICS` only in a run with realism)."""

REALISM_TOPICS: frozenset[str] = frozenset(
    {"/robot/estimated_pose", "/perception/tracks", "/perception/scan"})
"""The topics of what the planner was told in a run with realism (``/robot/estimated_pose``
when the episode has ``est_x``, ``est_y``, ``est_theta``, ``/perception/tracks`` when it has
a :class:`~fuzzydwa.sim.episode.PerceptionLog`, ``/perception/scan`` when that log has lidar
points)."""

_MODE_NAMES = {code: name for name, code in MODE_CODES.items()}

# ---------------------------------------------------------------------------------------------
# Message pieces
# ---------------------------------------------------------------------------------------------


def _ns(t: float) -> int:
    return max(0, int(round(float(t) * 1e9)))


def _time(t: float) -> dict[str, int]:
    ns = _ns(t)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _f(v: Any) -> float | None:
    x = float(v)
    return x if math.isfinite(x) else None


def _vec(x: float, y: float, z: float = 0.0) -> dict[str, float]:
    return {"x": float(x), "y": float(y), "z": float(z)}


def _yaw(theta: float) -> dict[str, float]:
    return {"x": 0.0, "y": 0.0, "z": math.sin(theta / 2.0), "w": math.cos(theta / 2.0)}


def _pose(x: float, y: float, z: float = 0.0, theta: float = 0.0) -> dict[str, Any]:
    return {"position": _vec(x, y, z), "orientation": _yaw(theta)}


def _color(r: float, g: float, b: float, a: float = 1.0) -> dict[str, float]:
    return {"r": r, "g": g, "b": b, "a": a}


def _entity(t: float, eid: str, **primitives: list[dict[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {"timestamp": _time(t), "frame_id": MAP_FRAME, "id": eid,
                           "lifetime": {"sec": 0, "nsec": 0}, "frame_locked": False,
                           "metadata": []}
    for kind in ("arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts",
                 "models"):
        out[kind] = primitives.get(kind, [])
    return out


def _scene(*entities: dict[str, Any]) -> dict[str, Any]:
    return {"deletions": [], "entities": list(entities)}


def _line(points: np.ndarray, color: dict[str, float], thickness: float, z: float = 0.02
          ) -> dict[str, Any]:
    return {"type": 0, "pose": _pose(0.0, 0.0), "thickness": thickness,
            "scale_invariant": False,
            "points": [_vec(px, py, z) for px, py in np.asarray(points, dtype=float)],
            "color": color, "colors": [], "indices": []}


def _cylinder(x: float, y: float, radius: float, height: float, color: dict[str, float]
              ) -> dict[str, Any]:
    return {"pose": _pose(x, y, height / 2.0), "size": _vec(2 * radius, 2 * radius, height),
            "bottom_scale": 1.0, "top_scale": 1.0, "color": color}


def _arrow(x: float, y: float, theta: float, length: float, color: dict[str, float],
           z: float = 0.1) -> dict[str, Any]:
    return {"pose": _pose(x, y, z, theta), "shaft_length": 0.7 * length,
            "shaft_diameter": 0.05 * length + 0.01, "head_length": 0.3 * length,
            "head_diameter": 0.15 * length + 0.02, "color": color}


_WALL_H = 0.4
_KNOWN = _color(0.35, 0.35, 0.38)
_NEW = _color(0.95, 0.55, 0.15, 0.9)


def _map_cubes(setup: SimSetup) -> list[dict[str, Any]]:
    """One cube per run of equal occupied cells in a grid row (known / new at the start)."""
    world = setup.world
    true, res = world.true, world.true.resolution_m
    ox, oy = true.origin_xy_m
    kind = np.where(world.known.occupied, 1, np.where(world.new_mask, 2, 0)).astype(np.int8)
    cubes: list[dict[str, Any]] = []
    for iy in np.flatnonzero(kind.any(axis=1)):
        row = kind[iy]
        edges = np.flatnonzero(np.diff(np.concatenate([[0], row, [0]])) != 0)
        for a, b in zip(edges[:-1], edges[1:], strict=True):
            if row[a] == 0:
                continue
            cubes.append({"pose": _pose(ox + (a + b) / 2.0 * res, oy + (iy + 0.5) * res,
                                        _WALL_H / 2.0),
                          "size": _vec((b - a) * res, res, _WALL_H),
                          "color": _KNOWN if row[a] == 1 else _NEW})
    return cubes


_ESTIMATE = _color(1.0, 0.55, 0.0)  # the estimated pose: orange
_TRACK = _color(0.55, 0.2, 0.85, 0.55)  # reported obstacles: purple
_TRACK_SIGMA = 2.0
"""The covariance ellipses drawn are this many standard deviations."""


def _circle(x: float, y: float, radius: float, color: dict[str, float], z: float = 0.2,
            n: int = 32) -> dict[str, Any]:
    """A circle outline (a line loop) in ``map``."""
    a = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    pts = np.stack([x + radius * np.cos(a), y + radius * np.sin(a)], axis=1)
    return {**_line(pts, color, 0.03, z), "type": 1}


def _ellipse(cov: np.ndarray, sigma: float = _TRACK_SIGMA) -> tuple[float, float, float] | None:
    """The ``sigma`` ellipse of a 2x2 position covariance: ``(semi-major, semi-minor, angle)``.

    Closed-form eigen-decomposition; the angle is the major axis' from ``x``. None when the
    covariance is zero (unknown) or not finite.
    """
    c = np.asarray(cov, dtype=float)
    if c.shape != (2, 2) or not np.all(np.isfinite(c)):
        return None
    a, b, d = c[0, 0], 0.5 * (c[0, 1] + c[1, 0]), c[1, 1]
    mid, rad = 0.5 * (a + d), math.hypot(0.5 * (a - d), b)
    big, small = mid + rad, max(mid - rad, 0.0)
    if not big > 0:
        return None
    return (sigma * math.sqrt(big), sigma * math.sqrt(small), 0.5 * math.atan2(2 * b, a - d))


def _track_entities(t: float, log: PerceptionLog, c: int) -> list[dict[str, Any]]:
    """The entities of the obstacles reported to the planner in cycle ``c``."""
    xy, v, size, cov, ids = log.tracks(c)
    ents = []
    for k in range(len(xy)):
        px, py = float(xy[k, 0]), float(xy[k, 1])
        vx, vy = float(v[k, 0]), float(v[k, 1])
        r, tid = float(size[k]), int(ids[k])
        speed = math.hypot(vx, vy) if math.isfinite(vx) and math.isfinite(vy) else 0.0
        arrows = [_arrow(px, py, math.atan2(vy, vx), speed, _color(0.45, 0.1, 0.7), 0.35)
                  ] if speed > 1e-3 else []  # 1 s of travel
        cylinders = [_cylinder(px, py, max(r, 0.01), 0.3, _TRACK)]
        ell = _ellipse(cov[k])
        if ell is not None:
            major, minor, angle = ell
            cylinders.append({"pose": _pose(px, py, 0.31, angle),
                              "size": _vec(2 * major, max(2 * minor, 1e-3), 0.01),
                              "bottom_scale": 1.0, "top_scale": 1.0,
                              "color": _color(0.55, 0.2, 0.85, 0.3)})
        texts = [{"pose": _pose(px, py, 0.6), "billboard": True, "font_size": 14.0,
                  "scale_invariant": True, "color": _color(0.3, 0.05, 0.5), "text": str(tid)}]
        ent = _entity(t, f"track-{tid}", arrows=arrows, cylinders=cylinders, texts=texts)
        ent["metadata"] = [{"key": "track_id", "value": str(tid)},
                           {"key": "size_m", "value": f"{r:.3f}"},
                           {"key": "speed_mps", "value": f"{speed:.3f}"}]
        ents.append(ent)
    return ents


def _point_cloud(t: float, points: np.ndarray) -> dict[str, Any]:
    """A ``foxglove.PointCloud`` of 2D points in ``map`` (float32 x, y)."""
    data = np.ascontiguousarray(np.asarray(points, dtype="<f4").reshape(-1, 2))
    return {"timestamp": _time(t), "frame_id": MAP_FRAME, "pose": _pose(0.0, 0.0),
            "point_stride": 8,  # FLOAT32 is NumericType 7
            "fields": [{"name": "x", "offset": 0, "type": 7},
                       {"name": "y", "offset": 4, "type": 7}],
            "data": base64.b64encode(data.tobytes()).decode("ascii")}


def _estimate(s: Mapping[str, np.ndarray], i: int) -> tuple[float, float, float] | None:
    """The estimated pose at state ``i``, None where the episode has none."""
    if "est_x" not in s:
        return None
    ex, ey, eth = (float(s[k][i]) for k in ("est_x", "est_y", "est_theta"))
    return (ex, ey, eth) if math.isfinite(ex) and math.isfinite(ey) and math.isfinite(eth) \
        else None


def _json(msg: Mapping[str, Any]) -> bytes:
    return json.dumps(msg, separators=(",", ":"), allow_nan=False).encode()


# ---------------------------------------------------------------------------------------------
# Writing
# ---------------------------------------------------------------------------------------------


def require_mcap() -> None:
    """Check that the ``mcap`` package is importable.

    Raises:
        FuzzyDWAError: it is not (the one-line error names the extra to install).
    """
    try:
        import mcap.writer  # noqa: F401
        import mcap_ros2  # noqa: F401
    except ImportError:
        raise FuzzyDWAError(MCAP_EXTRA_HINT, "--mcap") from None


def compare_mcap_path(target: str | Path, scenario: str, planner: str, seed: int) -> Path:
    """Where ``compare --mcap TARGET`` writes one planner's episode on one seed.

    A ``TARGET`` that is an existing directory or ends with a path separator is a directory:
    ``TARGET/SCENARIO_PLANNER_seedN.mcap``. Anything else is a prefix:
    ``TARGET_PLANNER_seedN.mcap`` (``runs/ep`` -> ``runs/ep_fuzzy-dwa_seed0.mcap``).
    """
    text = str(target)
    p = Path(text)
    if p.is_dir() or text.endswith(("/", "\\")):
        return p / f"{_safe(scenario)}_{_safe(planner)}_seed{seed}.mcap"
    return p.with_name(f"{p.name}_{_safe(planner)}_seed{seed}.mcap")


def _route_messages(episode: Episode
                    ) -> list[tuple[int, NDArray[np.float64] | None, NDArray[np.float64] | None]]:
    """The routes to publish on ``/scene/path``: ``(first state, points, key sub-goals)``.

    Every route of ``Episode.routes``, at the cycle it was taken (that cycle ran at the time
    of the state of the same index); an episode without a route log but with a global path
    has that one at the start; none without either.
    """
    log = episode.routes
    if log is not None and len(log):
        return [(int(log.cycles[r]), log.path(r), log.subgoals(r)) for r in range(len(log))]
    path, sub = episode.global_path, episode.subgoals
    if (path is not None and len(path) > 1) or (sub is not None and len(sub) > 0):
        return [(0, path, sub)]
    return []


def _route_scene(t: float, path: NDArray[np.float64] | None,
                 subgoals: NDArray[np.float64] | None) -> dict[str, Any]:
    """A ``/scene/path`` update: the route's line and its key sub-goals.

    The same entity ids every time, so each new route replaces the last in Foxglove.
    """
    ents = []
    if path is not None and len(path) > 1:
        ents.append(_entity(t, "global_path", lines=[
            _line(np.asarray(path), _color(0.1, 0.6, 0.9), 0.04)]))
    if subgoals is not None and len(subgoals) > 0:
        ents.append(_entity(t, "subgoals", spheres=[
            {"pose": _pose(float(px), float(py), 0.1), "size": _vec(0.2, 0.2, 0.2),
             "color": _color(0.6, 0.2, 0.8)} for px, py in np.asarray(subgoals)]))
    return _scene(*ents)


def _route_fields(log: RouteLog | None, c: int, has_route: bool) -> dict[str, Any]:
    """The decision's ``route`` and ``subgoal`` in cycle ``c`` (0-based)."""
    none = {"index": None, "x": None, "y": None}
    if log is None or not len(log):
        return {"route": 0 if has_route else None, "subgoal": none}
    xy = log.current_subgoal(c)
    sub = none if xy is None else {"index": int(log.current[c]), "x": _f(xy[0]),
                                   "y": _f(xy[1])}
    return {"route": log.at_cycle(c), "subgoal": sub}


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-._" else "-" for c in str(name)) or "x"


def write_episode_mcap(path: str | Path | IO[bytes], episode: Episode, setup: SimSetup) -> None:
    """Write ``episode`` (run on ``setup``) as MCAP to ``path`` (a file path or binary stream).

    ``setup`` must be the one the episode ran on (``scenario.setup(episode.seed)`` rebuilds
    it): it gives the map, the robot's footprint and the moving obstacles at each instant.

    Raises:
        FuzzyDWAError: the ``mcap`` package is not installed.
        OSError: the file cannot be written.
    """
    require_mcap()
    from mcap.writer import Writer

    if isinstance(path, str | Path):
        p = Path(path)
        if p.parent != Path(""):
            p.parent.mkdir(parents=True, exist_ok=True)
        with p.open("wb") as f:
            _write(Writer(f), episode, setup)
    else:
        _write(Writer(path), episode, setup)


def _write(writer: Any, episode: Episode, setup: SimSetup) -> None:
    from fuzzydwa import __version__

    writer.start(profile="", library=f"fuzzydwa {__version__}")
    s = episode.series
    vy = s.get("vy")  # a holonomic robot model's sideways speed
    ts = np.asarray(s["t"], dtype=float)
    n_states = len(ts)
    world = setup.world
    routes = _route_messages(episode)
    log = episode.perception
    has = {"/scene/obstacles": bool(world.dynamic), "/scene/path": bool(routes),
           "/robot/estimated_pose": all(k in s for k in ("est_x", "est_y", "est_theta")),
           "/perception/tracks": log is not None,
           "/perception/scan": log is not None and len(log.points_xy) > 0}
    topics = [t for t in TOPICS if has.get(t, True)]
    used = {TOPICS[t] for t in topics}
    schema_ids = {name: writer.register_schema(name=name, encoding="jsonschema",
                                               data=json.dumps(schema).encode())
                  for name, schema in SCHEMAS.items() if name in used}
    perceived = min(log.cycles, n_states) if log is not None else 0
    channels = {t: writer.register_channel(topic=t, message_encoding="json",
                                           schema_id=schema_ids[TOPICS[t]])
                for t in topics}
    seq: dict[str, int] = dict.fromkeys(topics, 0)

    def put(topic: str, t: float, msg: Mapping[str, Any]) -> None:
        ns = _ns(t)
        writer.add_message(channel_id=channels[topic], log_time=ns, publish_time=ns,
                           sequence=seq[topic], data=_json(msg))
        seq[topic] += 1

    writer.add_metadata("fuzzydwa.episode", {"scenario": episode.scenario,
                                             "planner": episode.planner,
                                             "seed": str(episode.seed),
                                             "outcome": episode.outcome})
    r = setup.robot.radius_m
    sx, sy, sth = setup.start_pose
    gx, gy = setup.goal_xy
    tol = setup.window.goal_tolerance_m
    put("/scene/map", 0.0, _scene(
        _entity(0.0, "map", cubes=_map_cubes(setup)),
        _entity(0.0, "start", arrows=[_arrow(sx, sy, sth, 2 * r, _color(0.2, 0.4, 1.0))]),
        _entity(0.0, "goal", cylinders=[_cylinder(gx, gy, tol, 0.02,
                                                  _color(0.1, 0.8, 0.2, 0.5))])))
    ros = _Ros2Stream(writer, episode, setup)
    terms = [(name, s.get(f"term_{name}")) for name in episode.term_names]
    route_log = episode.routes
    next_route = 0
    for i in range(n_states):
        t = float(ts[i])
        while next_route < len(routes) and routes[next_route][0] <= i:
            put("/scene/path", t, _route_scene(t, *routes[next_route][1:]))
            next_route += 1
        x, y, th = float(s["x"][i]), float(s["y"][i]), float(s["theta"][i])
        if world.dynamic:
            moving = world.obstacles_at(t)
            ents = []
            for k in range(len(moving)):
                px, py = (float(c) for c in moving.position[k])
                size = float(moving.size[k])
                red = _color(0.9, 0.15, 0.15, 0.9)
                eid = f"obstacle-{int(moving.index[k])}"
                if moving.is_square[k]:
                    ents.append(_entity(t, eid, cubes=[{
                        "pose": _pose(px, py, _WALL_H / 2.0),
                        "size": _vec(2 * size, 2 * size, _WALL_H), "color": red}]))
                else:
                    ents.append(_entity(t, eid, cylinders=[_cylinder(px, py, size, _WALL_H,
                                                                     red)]))
            put("/scene/obstacles", t, _scene(*ents))
        robot_ents = [_entity(t, "footprint",
                              cylinders=[_cylinder(x, y, r, 0.2, _color(0.2, 0.4, 1.0, 0.6))],
                              arrows=[_arrow(x, y, th, 2 * r, _color(1.0, 1.0, 1.0), 0.22)])]
        tx, ty = s["target_x"][i], s["target_y"][i]
        if math.isfinite(float(tx)) and math.isfinite(float(ty)):
            robot_ents.append(_entity(t, "target", spheres=[{
                "pose": _pose(float(tx), float(ty), 0.1), "size": _vec(0.15, 0.15, 0.15),
                "color": _color(1.0, 0.85, 0.1)}]))
        est = _estimate(s, i) if "/robot/estimated_pose" in channels else None
        robot_scene = _scene(*robot_ents)
        if est is not None:
            ex, ey, eth = est
            robot_scene["entities"].append(_entity(
                t, "estimated_pose", lines=[_circle(ex, ey, r, _ESTIMATE, 0.21)],
                arrows=[_arrow(ex, ey, eth, 2 * r, _ESTIMATE, 0.24)]))
        elif "/robot/estimated_pose" in channels:  # none at this instant: drop the last one
            robot_scene["deletions"].append({"timestamp": _time(t), "type": 0,
                                             "id": "estimated_pose"})
        put("/scene/robot", t, robot_scene)
        put("/tf", t, {"timestamp": _time(t), "parent_frame_id": MAP_FRAME,
                       "child_frame_id": ROBOT_FRAME, "translation": _vec(x, y),
                       "rotation": _yaw(th)})
        put("/robot/pose", t, {"timestamp": _time(t), "frame_id": MAP_FRAME,
                               "pose": _pose(x, y, 0.0, th)})
        if est is not None:
            put("/robot/estimated_pose", t, {"timestamp": _time(t), "frame_id": MAP_FRAME,
                                             "pose": _pose(est[0], est[1], 0.0, est[2])})
        put("/robot/state", t, {
            "t": _f(t), "x": _f(x), "y": _f(y), "theta": _f(th), "v": _f(s["v"][i]),
            "w": _f(s["w"][i]), **({"vy": _f(vy[i])} if vy is not None else {}),
            "clearance": _f(s["clearance"][i]),
            "distance_to_goal": _f(math.hypot(gx - x, gy - y))})
        if i + 1 < n_states:  # cycle i + 1 ran at t_i and led to state i + 1
            j = i + 1
            mode = float(s["mode"][j])
            code = int(mode) if math.isfinite(mode) else -1
            n_adm = float(s["n_admissible"][j])
            put("/planner/decision", t, {
                "cycle": j, "t": _f(t),
                "command": {"v": _f(s["v"][j]), "w": _f(s["w"][j]),
                            **({"vy": _f(vy[j])} if vy is not None else {})},
                "weights": {n: _f(s[f"weight_{n}"][j]) for n in episode.weight_names},
                "inputs": {n: _f(s[f"input_{n}"][j]) for n in episode.input_names},
                "mode": code, "mode_name": _MODE_NAMES.get(code, "unknown"),
                "status_ok": bool(float(s["status_ok"][j]) == 1.0),
                "n_admissible": int(n_adm) if math.isfinite(n_adm) else None,
                "target": {"x": _f(s["target_x"][j]), "y": _f(s["target_y"][j])},
                **_route_fields(route_log, i, bool(routes)),
                "compute_ms": _f(s["compute_ms"][j]),
                "terms": {name: _f(v[j]) for name, v in terms if v is not None}})
        if log is not None and i < perceived:  # what the planner was told in cycle i (at t_i)
            put("/perception/tracks", t, {
                "deletions": [{"timestamp": _time(t), "type": 1, "id": ""}],
                "entities": _track_entities(t, log, i)})
            if "/perception/scan" in channels:
                put("/perception/scan", t, _point_cloud(t, log.points(i)))
        ros.flush(t)

    ros.flush(math.inf)
    t_end = float(ts[-1]) if n_states else 0.0
    driven = np.stack([np.asarray(s["x"], dtype=float), np.asarray(s["y"], dtype=float)], axis=1)
    put("/scene/trajectory", t_end, _scene(_entity(t_end, "trajectory", lines=[
        _line(driven, _color(0.2, 0.4, 1.0), 0.03)])))
    metrics: dict[str, Any] = {"scenario": episode.scenario, "planner": episode.planner,
                               "seed": int(episode.seed), "outcome": episode.outcome}
    for key, value in episode.metrics.items():
        if isinstance(value, bool | int | str) or value is None:
            metrics[key] = value
        else:
            metrics[key] = _f(value)
    put("/episode/metrics", t_end, metrics)
    writer.finish()


class _Ros2Stream:
    """The episode's ROS 2 topics (:mod:`fuzzydwa.export.ros2_mcap`), CDR-encoded.

    Written up to each instant as the JSON ones are, so the file stays in time order.
    """

    def __init__(self, writer: Any, episode: Episode, setup: SimSetup) -> None:
        from fuzzydwa.export.ros2_mcap import ROS2_TOPICS, register_ros2, ros2_channels

        skip = {"/obstacles"} if not setup.world.dynamic else set()
        if not _route_messages(episode):
            skip.add("/plan")
        topics = [t for t in ROS2_TOPICS if t not in skip]
        self.writer = writer
        self.channels, self.encoders = register_ros2(writer, topics)
        self.seq = dict.fromkeys(topics, 0)
        self.messages = ros2_channels(episode, setup, MAP_FRAME, ROBOT_FRAME)
        self.next: tuple[str, float, dict[str, Any]] | None = next(self.messages, None)

    def flush(self, until: float) -> None:
        """Write the messages of times up to ``until``."""
        while self.next is not None and self.next[1] <= until:
            topic, t, msg = self.next
            ns = _ns(t)
            self.writer.add_message(channel_id=self.channels[topic], log_time=ns,
                                    publish_time=ns, sequence=self.seq[topic],
                                    data=self.encoders[topic](msg))
            self.seq[topic] += 1
            self.next = next(self.messages, None)


def write_scenario_episode(path: str | Path, scenario: Any, episode: Episode,
                           robot: Any = None) -> Path:
    """Write an episode of ``scenario`` (a reference or a loaded scenario) to ``path``.

    The setup is rebuilt from the episode's seed (setups are a pure function of the seed), with
    ``robot`` (a :class:`~fuzzydwa.config.RobotConfig`) replacing the scenario's as in the run;
    people who react walk again along the episode's robot path
    (:func:`~fuzzydwa.sim.simulator.replay_crowd`).
    """
    from fuzzydwa.scenario.build import load_scenario, with_robot
    from fuzzydwa.sim.simulator import replay_crowd

    sc = load_scenario(scenario) if isinstance(scenario, str | Path) else scenario
    setup = with_robot(sc, robot).setup(episode.seed)
    replay_crowd(setup, episode)
    write_episode_mcap(path, episode, setup)
    return Path(path)
