"""The episode viewer: one self-contained HTML page that replays every planner of a seed.

:func:`write_viewer` writes ``viewer.html``: plain JavaScript on a ``<canvas>`` (``viewer.js``
beside this module, inlined; no library, no network) with the data inlined as well. It shows
the planners of one seed (a seed selector) side by side or overlaid, at the time of a slider
(with a play button): the map (known static cells, new ones pale until that planner's sensor
has seen them), the moving obstacles at that time and their paths, the global route the
planner held at that time (``Episode.routes``: every replan and detour from the cycle it was
taken) with its key sub-goals and the one it headed for, the robot footprint (red when
touching), the sensor range, the chosen rollout and, when the episodes were recorded with
rollouts (``fuzzydwa compare --record-rollouts``), every evaluated rollout of the window
coloured by its score. In a run with realism (:mod:`fuzzydwa.sim.realism`) it also shows
what the planner was told each cycle: the pose estimate (a hollow dashed marker beside the
true footprint), the reported obstacles (tracks: their size, a velocity arrow 1 s long, the
2-sigma position ellipse and the id) and the lidar returns (dots). Below it a strip chart of
``v``, ``ω``, the weights and the planner inputs (``input_<name>``) with a cursor at the
slider's time: one weight row per term of the evaluation function (:func:`weight_terms`:
dwa's ``weight_clearance`` and fuzzy-dwa's ``weight_dist`` share the row ``dist``).

Format (see docs/design.md, "Episode viewer"): a JSON manifest in
``<script id="fdwa-manifest">``, then one ``<script id="fdwa-seed-N">`` per seed holding
base64 of a zlib stream (inflated in the page with ``DecompressionStream``) of: a little-endian
``uint32`` header length, the JSON header, padding to 8 bytes, then the arrays the header
names by ``{"$a": index}`` (``[dtype, byte offset, length]`` each, offsets from the start of the
array section). Only the shown seed is inflated. Positions are float32 metres; rollouts are
int16 centimetres relative to the robot at their cycle, with uint8 scores (0: not admissible,
1..255: the cycle's lowest to highest score).

Each planner's ``routes`` (null without a route): ``cycle`` (int32, the first cycle of each
route held), ``p_off`` / ``s_off`` (int32 offsets) into ``p_xy`` / ``s_xy`` (float32 pairs: each
route's points and key sub-goals), ``cur`` (int16 per cycle: the current key sub-goal's index
in that cycle's route, -1 unknown) and ``t`` (each route's first time, s); ``path`` and
``subgoals`` are the last route. ``weight_names`` (the header's) are the rows' terms, with
``weight_labels``; a planner's ``series`` holds its weights under ``weight_<term>`` and its
``weight_terms`` maps its own names to them.

A planner of a run with realism has two more keys (an ideal run has neither): ``est`` (``x``,
``y``, ``theta``: float32 per state, NaN at the last) and ``perception``: per cycle ``c`` (the
cycle run from state ``c``) the tracks ``t_off[c]:t_off[c + 1]`` (int32 offsets) of ``t_xy``,
``t_v`` (float32 pairs), ``t_size``, ``t_ell`` (float32 triples: the 2-sigma ellipse's
semi-axes and the major axis' angle, zeros when the covariance is unknown) and ``t_id``
(int32); and, with ``perception: lidar`` and under the scan cap, ``scan`` (``off``: int32
offsets, ``xy``: int16 centimetres relative to the robot's true position at the cycle; null
when left out).

Moving obstacles (``obstacles``: ``k``, ``n``, ``size``, ``square``, ``name``, ``xy``: float32
``(n, k, 2)`` positions at ``i * dt``) are the same for every planner, except in a world with
people who react (a crowd, :mod:`fuzzydwa.world.crowd`): they walk differently for each robot,
so ``xy`` is null and each planner holds its own ``obstacles_xy`` (float32 ``(planner n, k,
2)``: every moving obstacle of its run, the people walked again along its recorded path by
:func:`~fuzzydwa.sim.simulator.replay_crowd`), and ``obstacles.goal`` holds each person's
goal ``[x, y]`` (null for an obstacle that is not a person), drawn as a small cross.

Self-test: opened with ``#selftest`` the page moves its own slider, switches layout and seed,
presses play, and writes what it drew (hashes of the canvas pixels before and after, draw
counters, script errors) as JSON into ``<pre id="selftest">`` (used by
``tests/viz/test_viewer.py`` with headless Chromium's ``--dump-dom``).
"""

from __future__ import annotations

import base64
import html
import json
import logging
import math
import struct
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.scenario.build import ScenarioLike
from fuzzydwa.sim.episode import Episode
from fuzzydwa.sim.simulator import SimSetup, replay_crowd
from fuzzydwa.viz.plots import KNOWN_COLOR, MOVING_FACE, MOVING_PATH, NEW_COLOR, planner_color
from fuzzydwa.world.sensor import RangeSensor

__all__ = [
    "VIEWER_FILE",
    "ViewerInfo",
    "write_viewer",
    "render_viewer",
    "encode_seed",
    "decode_seed",
    "viewer_link_html",
    "seen_steps",
    "weight_terms",
]

_log = logging.getLogger(__name__)

VIEWER_FILE = "viewer.html"
"""The viewer's file name beside ``report.html``."""

MAX_BYTES = 40_000_000
"""Default cap on the whole file: seeds beyond it are left out (and listed in the page)."""
ROLLOUT_BYTES = 20_000_000
"""Default cap on the embedded rollouts: later seeds are embedded without them."""
SCAN_BYTES = 10_000_000
"""Default cap on the embedded lidar returns (realism): later seeds are embedded without them."""

_CM = 100.0  # rollout quantisation: centimetres


@dataclass(frozen=True)
class ViewerInfo:
    """What :func:`write_viewer` wrote.

    Attributes:
        path: the file.
        bytes: its size.
        seeds: the seeds embedded, in the order given.
        with_rollouts: the embedded seeds whose evaluated rollouts are embedded too.
        omitted: seeds left out to keep the file under ``max_bytes``.
        seed_bytes: embedded (base64) size of each seed.
        with_scan: the embedded seeds whose lidar returns (realism) are embedded too.
    """

    path: Path
    bytes: int
    seeds: tuple[int, ...]
    with_rollouts: tuple[int, ...] = ()
    omitted: tuple[int, ...] = ()
    seed_bytes: dict[int, int] = field(default_factory=dict)
    with_scan: tuple[int, ...] = ()


class _Packer:
    """Arrays in one binary section, referred to from the JSON header as ``{"$a": i}``."""

    _CODES = {np.dtype(np.float32): "f32", np.dtype(np.int16): "i16",
              np.dtype(np.int32): "i32", np.dtype(np.uint8): "u8"}

    def __init__(self) -> None:
        self.chunks: list[bytes] = []
        self.table: list[list[Any]] = []
        self.size = 0

    def add(self, a: NDArray[Any], dtype: Any) -> dict[str, int]:
        arr = np.ascontiguousarray(np.asarray(a).astype(dtype, copy=False).reshape(-1))
        arr = arr.astype(arr.dtype.newbyteorder("<"), copy=False)
        pad = (-self.size) % 8
        if pad:
            self.chunks.append(b"\0" * pad)
            self.size += pad
        self.table.append([self._CODES[np.dtype(dtype)], self.size, int(arr.size)])
        raw = arr.tobytes()
        self.chunks.append(raw)
        self.size += len(raw)
        return {"$a": len(self.table) - 1}

    def f32(self, a: NDArray[Any] | None) -> dict[str, int] | None:
        return None if a is None else self.add(np.asarray(a, dtype=float), np.float32)

    def pack(self, data: Mapping[str, Any]) -> bytes:
        header = json.dumps({"arrays": self.table, "data": data}, separators=(",", ":"),
                            allow_nan=False).encode()
        head = struct.pack("<I", len(header)) + header
        head += b"\0" * ((-len(head)) % 8)
        return head + b"".join(self.chunks)


def _finite(v: Any) -> Any:
    if isinstance(v, bool | int | str) or v is None:
        return v
    try:
        f = float(v)
    except (TypeError, ValueError):
        return str(v)
    return f if math.isfinite(f) else None


def seen_steps(setup: SimSetup, episode: Episode) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """When the episode's robot first saw each new static cell: ``(cells (M, 2) ix iy, state)``.

    The sensor is replayed along the recorded states exactly as the simulator ran it (once per
    cycle, from the state the cycle starts in), so ``state[j]`` is the index of the state from
    which cell ``j`` was first seen.
    """
    xs, ys = episode.series["x"], episode.series["y"]
    cycles = len(xs) - 1
    if not setup.world.new_mask.any() or cycles <= 0:
        return np.zeros((0, 2), dtype=np.int64), np.zeros(0, dtype=np.int64)
    sensor = RangeSensor(setup.world, setup.sensor)
    cells: list[NDArray[np.int64]] = []
    steps: list[NDArray[np.int64]] = []
    for i in range(cycles):
        c = sensor.sense_static(np.array([xs[i], ys[i]]))
        if len(c):
            cells.append(np.asarray(c, dtype=np.int64))
            steps.append(np.full(len(c), i, dtype=np.int64))
    if not cells:
        return np.zeros((0, 2), dtype=np.int64), np.zeros(0, dtype=np.int64)
    out_cells, out_steps = np.vstack(cells), np.concatenate(steps)
    if len(out_cells) != len(episode.seen_cells_xy):
        _log.warning("sensor replay of %s seed %d found %d new cells, the episode recorded %d",
                     episode.planner, episode.seed, len(out_cells), len(episode.seen_cells_xy))
    return out_cells, out_steps


def _rollouts(p: _Packer, ep: Episode) -> dict[str, Any] | None:
    log = ep.rollouts
    if log is None or log.cycles == 0 or len(log.scores) == 0:
        return None
    x = np.asarray(ep.series["x"], dtype=float)
    y = np.asarray(ep.series["y"], dtype=float)
    counts = np.diff(log.offsets)
    cycles = log.cycles
    cyc = np.repeat(np.arange(cycles), counts)
    rel = np.asarray(log.paths, dtype=float).copy()
    rel[:, :, 0] -= x[cyc][:, None]
    rel[:, :, 1] -= y[cyc][:, None]
    q = np.clip(np.round(rel * _CM), -32767, 32767).astype(np.int16)
    s = np.asarray(log.scores, dtype=float)
    ok = np.isfinite(s)
    lo = np.full(cycles, np.inf)
    hi = np.full(cycles, -np.inf)
    np.minimum.at(lo, cyc[ok], s[ok])
    np.maximum.at(hi, cyc[ok], s[ok])
    span = hi[cyc] - lo[cyc]
    with np.errstate(invalid="ignore", divide="ignore"):
        z = np.where(span > 0, (s - lo[cyc]) / np.where(span > 0, span, 1.0), 1.0)
    u8 = np.where(ok, 1 + np.round(254 * np.clip(z, 0, 1)), 0).astype(np.uint8)
    # The chosen sample: the highest score, ties to the lowest index (as the planner picks).
    best = np.full(cycles, np.iinfo(np.int32).max, dtype=np.int64)
    is_best = ok & (s == hi[cyc])
    rows = np.arange(len(s))
    np.minimum.at(best, cyc[is_best], rows[is_best])
    best = np.where(best == np.iinfo(np.int32).max, -1, best - log.offsets[:-1])
    return {"k": int(log.paths.shape[1]), "off": p.add(log.offsets, np.int32),
            "xy": p.add(q, np.int16), "score": p.add(u8, np.uint8),
            "best": p.add(best, np.int32)}


def weight_terms(ep: Episode) -> dict[str, str]:
    """Each of ``ep``'s weight names and the strip-chart row it is drawn in.

    The row is the critic's canonical term (``Episode.critic_terms``; dwa's ``clearance``
    and fuzzy-dwa's ``dist`` share the row ``dist``), or the name itself where none is
    recorded or where two of the planner's weights would share one row.
    """
    out: dict[str, str] = {}
    for n in ep.weight_names:
        t = ep.critic_terms.get(n, n)
        out[n] = t if t not in out.values() else n
    return out


def _routes(p: _Packer, ep: Episode) -> dict[str, Any] | None:
    """Every route the planner held, for the page (None: none).

    ``cycle``: the first cycle of each, int32; ``p_off``, ``s_off``: int32 offsets into
    ``p_xy``, ``s_xy``: float32 pairs; ``cur``: int16 per cycle, the index of the current key
    sub-goal in its route (-1: not known); ``t``: each route's first time (s).
    """
    log = ep.routes
    if log is None or not len(log):
        return None
    return {"cycle": p.add(log.cycles, np.int32), "p_off": p.add(log.path_offsets, np.int32),
            "p_xy": p.f32(log.path_xy), "s_off": p.add(log.subgoal_offsets, np.int32),
            "s_xy": p.f32(log.subgoal_xy),
            "cur": p.add(np.clip(log.current, -1, np.iinfo(np.int16).max), np.int16),
            "t": [round(float(t), 6) for t in log.times]}


def _ellipses(cov: NDArray[Any], sigma: float = 2.0) -> NDArray[np.float64]:
    """The ``sigma`` ellipses of ``(N, 2, 2)`` position covariances as ``(N, 3)``.

    Each row: semi-major and semi-minor axis and the major axis' angle from ``x``
    (closed-form eigen-decomposition); zeros where the covariance is zero or not finite.
    """
    c = np.asarray(cov, dtype=float).reshape(-1, 2, 2)
    a, b, d = c[:, 0, 0], 0.5 * (c[:, 0, 1] + c[:, 1, 0]), c[:, 1, 1]
    mid, rad = 0.5 * (a + d), np.hypot(0.5 * (a - d), b)
    big, small = mid + rad, np.maximum(mid - rad, 0.0)
    ok = np.isfinite(c).all(axis=(1, 2)) & (big > 0)
    with np.errstate(invalid="ignore"):
        out = np.stack([sigma * np.sqrt(np.where(ok, big, 0.0)),
                        sigma * np.sqrt(np.where(ok, small, 0.0)),
                        np.where(ok, 0.5 * np.arctan2(2 * b, a - d), 0.0)], axis=1)
    return np.where(ok[:, None], out, 0.0)


def _has_scan(ep: Episode) -> bool:
    return ep.perception is not None and len(ep.perception.points_xy) > 0


def _realism(p: _Packer, ep: Episode, scan: bool) -> dict[str, Any]:
    """A planner's realism keys (``est``, ``perception``), empty for an ideal run."""
    s = ep.series
    out: dict[str, Any] = {}
    if all(k in s for k in ("est_x", "est_y", "est_theta")):
        out["est"] = {"x": p.f32(s["est_x"]), "y": p.f32(s["est_y"]),
                      "theta": p.f32(s["est_theta"])}
    log = ep.perception
    if log is None:
        return out
    scan_data: dict[str, Any] | None = None
    cycles = min(log.cycles, len(s["x"]))
    if scan and _has_scan(ep) and cycles > 0:
        counts = np.diff(log.point_offsets[:cycles + 1])
        cyc = np.repeat(np.arange(cycles), counts)
        rel = np.asarray(log.points_xy[:len(cyc)], dtype=float).copy()
        rel[:, 0] -= np.asarray(s["x"], dtype=float)[cyc]
        rel[:, 1] -= np.asarray(s["y"], dtype=float)[cyc]
        q = np.clip(np.round(np.nan_to_num(rel) * _CM), -32767, 32767).astype(np.int16)
        scan_data = {"off": p.add(log.point_offsets[:cycles + 1], np.int32),
                     "xy": p.add(q, np.int16)}
    n = int(log.track_offsets[cycles])
    out["perception"] = {
        "t_off": p.add(log.track_offsets[:cycles + 1], np.int32),
        "t_xy": p.f32(log.track_xy[:n]), "t_v": p.f32(log.track_v[:n]),
        "t_size": p.f32(log.track_size[:n]), "t_ell": p.f32(_ellipses(log.track_cov[:n])),
        "t_id": p.add(log.track_id[:n], np.int32), "scan": scan_data}
    return out


def encode_seed(setup: SimSetup, episodes: Sequence[Episode], *, rollouts: bool = True,
                colors: Mapping[str, str] | None = None, scan: bool = True) -> bytes:
    """One seed's data, zlib-compressed (the format in the module docstring).

    Args:
        setup: the seed's simulation setup (map, moving obstacles, robot, sensor, goal).
        episodes: every planner's episode on that seed.
        rollouts: embed the evaluated rollouts where the episodes recorded them.
        colors: planner colours by name (default :func:`~fuzzydwa.viz.plots.planner_color`).
        scan: embed the lidar returns of runs with realism (``perception: lidar``).
    """
    return _encode(setup, episodes, rollouts=rollouts, colors=colors, scan=scan, seen={})


def _encode(setup: SimSetup, episodes: Sequence[Episode], *, rollouts: bool,
            colors: Mapping[str, str] | None, scan: bool,
            seen: dict[int, tuple[NDArray[np.int64], NDArray[np.int64]]]) -> bytes:
    """:func:`encode_seed`, with ``seen`` caching each episode's :func:`seen_steps` by index."""
    p = _Packer()
    world, robot, window = setup.world, setup.robot, setup.window
    grid = world.true
    cells = np.where(world.known.occupied, 1, np.where(world.new_mask, 2, 0)).astype(np.uint8)
    n_states = max((len(e.series["t"]) for e in episodes), default=1)
    ts = np.arange(n_states, dtype=np.float64) * window.dt_s
    dyn = world.dynamic
    people = world.crowd is not None and len(world.crowd.motions) > 0
    obs_xy: NDArray[np.float64] | None = None  # with people: each planner's own, in its entry
    if dyn and not people:
        obs_xy = np.stack([np.asarray(d.motion.position(ts), dtype=float) for d in dyn], axis=1)
    elif not dyn:
        obs_xy = np.zeros((n_states, 0, 2))
    weight_names: list[str] = []
    weight_aliases: dict[str, list[str]] = {}
    input_names: list[str] = []
    planners: list[dict[str, Any]] = []
    for i, ep in enumerate(episodes):
        s = ep.series
        terms = weight_terms(ep)
        for n in ep.weight_names:
            t = terms[n]
            if t not in weight_names:
                weight_names.append(t)
            names = weight_aliases.setdefault(t, [])
            if n != t and n not in names:
                names.append(n)
        input_names += [n for n in ep.input_names if n not in input_names]
        if i not in seen:
            seen[i] = seen_steps(setup, ep)
        seen_c, seen_s = seen[i]
        named = {k: p.f32(s[k]) for k in s if k.startswith(("input_", "term_"))}
        named.update({f"weight_{terms[n]}": p.f32(s[f"weight_{n}"]) for n in ep.weight_names
                      if f"weight_{n}" in s})
        planners.append({
            "name": ep.planner,
            "color": (colors or {}).get(ep.planner, planner_color(ep.planner, i)),
            "outcome": ep.outcome,
            "metrics": {k: _finite(ep.metrics.get(k)) for k in (
                "success", "time_s", "path_length_m", "collisions", "min_clearance_m",
                "recoveries", "no_admissible_cycles")},
            "n": len(s["t"]),
            **{k: p.f32(s[k]) for k in ("x", "y", "theta", "v", "w", "clearance",
                                        "target_x", "target_y")},
            # a holonomic robot model's sideways speed, drawn under v and w
            **({"vy": p.f32(s["vy"])} if "vy" in s else {}),
            "mode": p.add(np.nan_to_num(s.get("mode", np.zeros(len(s["t"]))), nan=0), np.int16),
            "ok": p.add(np.nan_to_num(s.get("status_ok", np.ones(len(s["t"]))), nan=1),
                        np.uint8),
            "path": p.f32(ep.global_path), "subgoals": p.f32(ep.subgoals),
            "routes": _routes(p, ep),
            "seen": {"cells": p.add(seen_c, np.int16), "step": p.add(seen_s, np.int32)},
            "series": named,
            "weight_names": list(ep.weight_names), "weight_terms": terms,
            "input_names": list(ep.input_names),
            "rollouts": _rollouts(p, ep) if rollouts else None,
            **_realism(p, ep, scan),
            **({"obstacles_xy": _people_xy(p, setup, ep, ts)} if people else {}),
        })
    if people:
        world.reset_crowd()  # the setup as it was given: the people at their starts
    data = {
        "scenario": setup.name, "seed": int(setup.seed), "dt": window.dt_s,
        "steps": window.steps, "radius": robot.radius_m, "sensor_range": setup.sensor.range_m,
        "footprint": _footprint(robot),
        "goal": list(map(float, setup.goal_xy)), "goal_tol": window.goal_tolerance_m,
        "start": list(map(float, setup.start_pose)), "time_limit": setup.time_limit_s,
        "map": {"w": int(grid.shape[1]), "h": int(grid.shape[0]), "res": grid.resolution_m,
                "ox": float(grid.origin_xy_m[0]), "oy": float(grid.origin_xy_m[1]),
                "cells": p.add(cells, np.uint8)},
        "obstacles": {"k": len(dyn), "n": n_states,
                      "size": [float(d.size_m) for d in dyn],
                      "square": [bool(d.is_square) for d in dyn],
                      "name": [d.name for d in dyn], "xy": p.f32(obs_xy),
                      **({"goal": _people_goals(world)} if people else {})},
        "planners": planners, "weight_names": weight_names,
        "weight_labels": {t: " / ".join([t, *weight_aliases.get(t, [])]) for t in weight_names},
        "input_names": input_names,
    }
    return zlib.compress(p.pack(data), 6)


def _people_xy(p: _Packer, setup: SimSetup, ep: Episode, ts: NDArray[np.float64]
               ) -> dict[str, int] | None:
    """Every moving obstacle of ``ep``'s run over its states, the people walked again.

    The people who react (:func:`~fuzzydwa.sim.simulator.replay_crowd`) walk along the
    episode's recorded robot path, so these are the positions the run recorded
    (``Episode.obstacle_positions``), which differ from planner to planner.
    """
    replay_crowd(setup, ep)
    t = ts[:len(ep.series["t"])]
    return p.f32(np.stack([np.asarray(d.motion.position(t), dtype=float)
                           for d in setup.world.dynamic], axis=1))


def _people_goals(world: Any) -> list[list[float] | None]:
    """Each moving obstacle's goal ``[x, y]`` for a person who walks to one, None otherwise."""
    goals: list[list[float] | None] = [None] * len(world.dynamic)
    for i, m in zip(world.crowd.index.tolist(), world.crowd.motions, strict=True):
        goals[i] = [float(m.goal[0]), float(m.goal[1])]
    return goals


def _footprint(robot: Any) -> list[list[float]] | None:
    """A polygon footprint's body-frame vertices, None for a disc."""
    verts = getattr(robot, "footprint", None)
    return None if verts is None else [[float(x), float(y)] for x, y in verts]


def decode_seed(blob: bytes) -> dict[str, Any]:
    """The inverse of :func:`encode_seed` (arrays as numpy), for tests and tools."""
    raw = zlib.decompress(blob)
    (hlen,) = struct.unpack_from("<I", raw, 0)
    header = json.loads(raw[4:4 + hlen])
    base = 4 + hlen + ((-(4 + hlen)) % 8)
    dtypes = {"f32": "<f4", "i16": "<i2", "i32": "<i4", "u8": "u1"}
    arrays = [np.frombuffer(raw, dtype=dtypes[d], count=n, offset=base + off)
              for d, off, n in header["arrays"]]

    def resolve(o: Any) -> Any:
        if isinstance(o, list):
            return [resolve(v) for v in o]
        if isinstance(o, dict):
            if set(o) == {"$a"}:
                return arrays[o["$a"]]
            return {k: resolve(v) for k, v in o.items()}
        return o

    out: dict[str, Any] = resolve(header["data"])
    return out


def _script() -> str:
    js = resources.files("fuzzydwa.viz").joinpath("viewer.js").read_text(encoding="utf-8")
    if "</script" in js.lower():
        raise ValueError("viewer.js must not contain '</script'")
    return js


_SCAN_COLOR = "#0a9396"  # as viewer.js COLORS.scan
_TRACK_COLOR = "#8e24aa"  # as viewer.js COLORS.track

_STYLE = f"""
:root{{--known:{KNOWN_COLOR};--new:{NEW_COLOR};--moving:{MOVING_FACE};--mpath:{MOVING_PATH}}}
body{{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:0 auto;
max-width:1400px;padding:.6em 1em;color:#222}}
h1{{font-size:1.25em;margin:.2em 0 .5em}}
.bar{{display:flex;flex-wrap:wrap;gap:.4em 1em;align-items:center;font-size:.9em;
margin:.3em 0}}
.bar label{{white-space:nowrap}}#slider{{flex:1 1 300px}}
#time{{font-variant-numeric:tabular-nums;min-width:7em;display:inline-block}}
canvas{{display:block;width:100%;border:1px solid #ddd;background:#fff;touch-action:none}}
#strip{{margin-top:.4em;cursor:crosshair}}
#readout{{font-size:.85em;border-collapse:collapse;margin:.4em 0}}
#readout td,#readout th{{border:1px solid #ddd;padding:.15em .5em;text-align:right;
font-variant-numeric:tabular-nums}}#readout th{{background:#f4f4f4}}
#errors{{background:#fbe3e3;color:#900;padding:.5em;white-space:pre-wrap}}
.note{{font-size:.85em;color:#555}}.sw{{display:inline-block;width:.9em;height:.9em;
vertical-align:-.1em;border:1px solid #888;margin-right:.2em}}
button{{min-width:4.5em}}
"""


_PERCEPTION_LEGEND = (
    '<p class="note" id="perception-legend">Perception (runs with realism; what the planner '
    'was told in the cycle run from that instant): '
    f'<span class="sw" style="background:{_SCAN_COLOR}"></span>lidar returns (dots) '
    f'<span class="sw" style="background:{_TRACK_COLOR}"></span>reported obstacles (tracks: '
    "circle of the reported size, arrow: 1 s of the reported velocity, shaded: 2σ position "
    "ellipse, number: track id) · hollow dashed marker in the planner's colour: the pose "
    "estimate the planner was given (the filled disc is the true pose). The checkbox "
    "<i>perception</i> hides them.</p>")


def render_viewer(blobs: Mapping[int, bytes], manifest: Mapping[str, Any]) -> str:
    """The page, given each seed's compressed data and the manifest."""
    title = str(manifest.get("title", "fuzzydwa episode viewer"))
    real = any(m.get("perception") for m in manifest.get("seeds", []))
    man = json.dumps(manifest, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    parts = [
        '<!DOCTYPE html><html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width,initial-scale=1">',
        f"<title>{html.escape(title)}</title><style>{_STYLE}</style></head><body>",
        f"<h1>{html.escape(title)}</h1>",
        '<div class="bar">',
        '<label>seed <select id="seed"></select></label>',
        '<label>layout <select id="layout"><option value="side">side by side</option>'
        '<option value="overlay">overlaid</option></select></label>',
        '<label id="focuswrap">rollouts and map of <select id="focus"></select></label>',
        '<label><input type="checkbox" id="show-rollouts" checked> evaluated rollouts</label>',
        '<label><input type="checkbox" id="show-sensor" checked> sensor range</label>',
        '<label><input type="checkbox" id="show-path" checked> global path</label>',
        '<label><input type="checkbox" id="show-trail" checked> trail</label>',
        *(['<label><input type="checkbox" id="show-perception" checked> perception</label>']
          if real else []),
        '<label><input type="checkbox" id="follow"> follow the robot</label>',
        '</div><div class="bar">',
        '<button id="play" type="button">play</button>',
        '<label>speed <select id="speed"><option>0.5</option><option selected>1</option>'
        '<option>2</option><option>5</option><option>10</option></select>×</label>',
        '<input type="range" id="slider" min="0" max="0" value="0" step="1">',
        '<span id="time">t = 0.0 s</span>',
        "</div>",
        '<pre id="errors" hidden></pre>',
        '<canvas id="map" width="1200" height="600" aria-label="map"></canvas>',
        '<canvas id="strip" width="1200" height="360" aria-label="strip chart"></canvas>',
        '<table id="readout"></table>',
        '<p class="note" id="status">loading…</p>',
        '<p class="note"><span class="sw" style="background:var(--known)"></span>known static '
        '<span class="sw" style="background:var(--new)"></span>new static, seen '
        '<span class="sw" style="background:#f9dcc0"></span>new static, not yet seen '
        '<span class="sw" style="background:var(--moving)"></span>moving obstacle '
        "(dotted: its path) · disc: robot footprint (red outline: touching an obstacle), "
        "dashed circle: sensor range, thick line: the chosen rollout (the command applied "
        "next, rolled out over the horizon), thin lines: the evaluated rollouts of the window "
        "(purple: lowest to yellow: highest score of the cycle; grey: not admissible), "
        "dashed: the global route the planner held at that time (each replan and detour "
        "replaces it when it happened; the panel title says which route, of how many, since "
        "when) with its key sub-goals (diamonds; the one it heads for larger, outlined), ×: the "
        "point it aims at (that sub-goal, or the farthest point of the route before it in "
        "line of sight), ring: goal tolerance. Strip chart: one row per term of the "
        "evaluation function across planners (a row such as <i>dist / clearance</i> holds "
        "the critics that fill the same term under their own names). Wheel: zoom; drag: pan; "
        "double-click: reset. Keys ←/→ step, space plays. The address may carry "
        "<code>#t=30&amp;seed=1&amp;layout=overlay&amp;focus=2&amp;follow&amp;zoom=4&amp;"
        "hide=trail,sensor</code> (<code>hide</code>: path, trail, sensor, rollouts, "
        "perception).</p>",
        *([_PERCEPTION_LEGEND] if real else []),
        '<pre id="selftest" hidden></pre>',
        f'<script type="application/json" id="fdwa-manifest">{man}</script>',
    ]
    for seed, blob in blobs.items():
        parts.append(f'<script type="application/octet-stream" id="fdwa-seed-{int(seed)}">'
                     f"{base64.b64encode(blob).decode('ascii')}</script>")
    parts += [f"<script>{_script()}</script>", "</body></html>"]
    return "\n".join(parts)


def write_viewer(path: str | Path, scenario: ScenarioLike,
                 episodes: Mapping[int, Sequence[Episode]], *, title: str | None = None,
                 colors: Mapping[str, str] | None = None, max_bytes: int = MAX_BYTES,
                 rollout_bytes: int = ROLLOUT_BYTES, scan_bytes: int = SCAN_BYTES
                 ) -> ViewerInfo:
    """Write the viewer of ``episodes`` (by seed: every planner's episode on it).

    Seeds are embedded in the order given (put the ones that matter first): a seed that would
    take the file over ``max_bytes`` is left out (the first one never is); the lidar returns of
    runs with realism, then rollouts, where recorded, are embedded while their totals stay
    under ``scan_bytes`` and ``rollout_bytes``, later seeds without them (the pose estimate
    and the tracks always are). The page lists what was left out.

    Args:
        path: the HTML file to write.
        scenario: gives each seed's setup (``scenario.setup(seed)``).
        episodes: ``{seed: [episode, ...]}``; seeds without any episode are skipped.
        title: the page title (default: the scenario's name).
        colors: planner colours by name.
        max_bytes: cap on the whole file.
        rollout_bytes: cap on the rollouts embedded.
        scan_bytes: cap on the lidar returns embedded.
    """
    out = Path(path)
    blobs: dict[int, bytes] = {}
    seeds_meta: list[dict[str, Any]] = []
    omitted: list[int] = []
    with_rollouts: list[int] = []
    with_scan: list[int] = []
    planners: list[str] = []
    total = 0
    roll_total = 0
    scan_total = 0
    for seed, eps in episodes.items():
        eps = [e for e in eps if e is not None]
        if not eps:
            continue
        setup = scenario.setup(int(seed))
        has_roll = any(e.rollouts is not None for e in eps)
        has_scan = any(_has_scan(e) for e in eps)
        seen: dict[int, tuple[NDArray[np.int64], NDArray[np.int64]]] = {}
        blob = _encode(setup, eps, rollouts=False, colors=colors, scan=False, seen=seen)
        size = _b64_len(blob)
        scan = False
        if has_scan:
            full = _encode(setup, eps, rollouts=False, colors=colors, scan=True, seen=seen)
            extra = _b64_len(full) - size
            if scan_total + extra <= scan_bytes and total + size + extra <= max_bytes:
                blob, size, scan = full, size + extra, True
                scan_total += extra
        roll = False
        if has_roll:
            full = _encode(setup, eps, rollouts=True, colors=colors, scan=scan, seen=seen)
            extra = _b64_len(full) - size
            if roll_total + extra <= rollout_bytes and total + size + extra <= max_bytes:
                blob, size, roll = full, size + extra, True
                roll_total += extra
        if blobs and total + size > max_bytes:
            omitted.append(int(seed))
            continue
        blobs[int(seed)] = blob
        total += size
        if roll:
            with_rollouts.append(int(seed))
        if scan:
            with_scan.append(int(seed))
        planners += [e.planner for e in eps if e.planner not in planners]
        meta: dict[str, Any] = {"seed": int(seed), "rollouts": roll,
                                "rollouts_recorded": has_roll, "bytes": size,
                                "outcomes": {e.planner: e.outcome for e in eps}}
        if any(e.perception is not None or "est_x" in e.series for e in eps):  # realism
            meta.update({"perception": True, "scan": scan, "scan_recorded": has_scan})
        seeds_meta.append(meta)
    name = str(getattr(scenario, "name", "scenario"))
    manifest = {
        "title": title or f"Episode viewer: {name}", "scenario": name,
        "seeds": sorted(seeds_meta, key=lambda m: m["seed"]),
        "first_seed": seeds_meta[0]["seed"] if seeds_meta else None,
        "planners": planners, "omitted": omitted,
    }
    text = render_viewer(blobs, manifest)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text, encoding="utf-8")
    return ViewerInfo(out, out.stat().st_size, tuple(blobs), tuple(with_rollouts),
                      tuple(omitted), {s: _b64_len(b) for s, b in blobs.items()},
                      tuple(with_scan))


def _b64_len(blob: bytes) -> int:
    return 4 * ((len(blob) + 2) // 3)


def viewer_link_html(name: str = VIEWER_FILE, info: ViewerInfo | None = None) -> str:
    """An HTML paragraph linking the viewer from ``report.html`` (beside it)."""
    what = ""
    if info is not None:
        what = f" ({len(info.seeds)} seed(s), {info.bytes / 1e6:.1f} MB"
        what += f"; evaluated rollouts for seed(s) {', '.join(map(str, info.with_rollouts))})" \
            if info.with_rollouts else ")"
    return (f'<p class="viewer-link"><a href="{html.escape(name)}">Episode viewer</a>{what}: '
            "every planner of a seed replayed with a time slider, the window's rollouts and a "
            "strip chart of v, ω, the weights and the fuzzy inputs.</p>")
