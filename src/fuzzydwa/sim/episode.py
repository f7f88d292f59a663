"""What an episode leaves behind: per-cycle time series and the metrics computed from them."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["Episode", "METRIC_KEYS", "compute_metrics", "RolloutLog", "PerceptionLog",
           "RouteLog", "outcome_label"]

FloatArray = NDArray[np.float64]

METRIC_KEYS: tuple[str, ...] = (
    "success",
    "reached_goal",
    "collisions",
    "collisions_static",
    "collisions_moving",
    "collisions_while_stopped",
    "time_s",
    "path_length_m",
    "min_clearance_m",
    "heading_change_rad",
    "v_variation",
    "w_variation",
    "cycles",
    "no_admissible_cycles",
    "recoveries",
    "stuck_time_s",
    "compute_ms_per_cycle_mean",
)
"""Metric names, in the order tables show them.

* success: reached the goal within the time limit with no collision (bool).
* reached_goal: reached the goal within the time limit, collisions or not (bool).
* collisions: collision events (the footprint starts to overlap a true obstacle).
* collisions_static, collisions_moving: of these, the ones with a static obstacle (the map,
  known or not) and with a moving obstacle (static first when both touch at once).
* collisions_while_stopped: of these, the ones that began while the robot moved slower than
  0.05 m/s: it was hit (a moving obstacle drove into it) rather than drove into something.
* time_s: simulated time to the goal, or the elapsed time when not reached (s).
* path_length_m: distance travelled (m).
* min_clearance_m: smallest footprint clearance to any true obstacle (m). Negative once the
  footprint overlaps an obstacle: then it is minus the penetration depth, how far the footprint
  reaches into the obstacle at the deepest contact of the run (-0.28: 28 cm inside).
* heading_change_rad: sum of |Δθ| over the cycles (rad).
* v_variation, w_variation: sum of |Δv| (m/s) and |Δω| (rad/s) over the cycles.
* cycles: control cycles run.
* no_admissible_cycles: cycles in which no sample was admissible (the robot braked).
* recoveries: recovery behaviours started (:mod:`fuzzydwa.planning.wrappers.recovery`).
* stuck_time_s: time a recovery behaviour drove instead of the planner (s).
* compute_ms_per_cycle_mean: wall-clock milliseconds the planner took per cycle.
"""


def outcome_label(outcome: str | None, collisions: Any = 0) -> str:
    """An outcome in words, with its collisions: ``"timeout, 1 collision"``, ``"reached"``.

    ``reached_with_collision`` with 2 collisions reads ``"reached, 2 collisions"``; an error
    reads ``"error"``.
    """
    text = str(outcome or "").replace("_with_collision", "").replace("_", " ") or "unknown"
    try:
        n = int(collisions or 0)
    except (TypeError, ValueError):
        n = 0
    if n > 0 and text != "error":
        text += f", {n} collision{'s' if n != 1 else ''}"
    return text


@dataclass(frozen=True, eq=False)
class RolloutLog:
    """The evaluated rollouts of every cycle of an episode (for the episode viewer).

    Recorded only when the planner was asked to (``fuzzydwa compare --record-rollouts``,
    :func:`fuzzydwa.planning.presets.local.record_rollouts`); see ``Decision.rollouts``.

    Attributes:
        paths: ``(N, K, 2)`` float32, every cycle's samples one after another: each rollout's
            ``(x, y)`` thinned to K points.
        scores: ``(N,)`` float32 total score G of each sample, NaN where not admissible.
        offsets: ``(cycles + 1,)`` int64: the samples of cycle ``c`` (0-based, the cycle run
            from state ``c``) are rows ``offsets[c]:offsets[c + 1]`` (none when that cycle
            recorded none).
    """

    paths: NDArray[np.float32]
    scores: NDArray[np.float32]
    offsets: NDArray[np.int64]

    @property
    def cycles(self) -> int:
        """Cycles covered."""
        return int(len(self.offsets) - 1)

    def cycle(self, c: int) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
        """``(paths, scores)`` of cycle ``c``."""
        a, b = int(self.offsets[c]), int(self.offsets[c + 1])
        return self.paths[a:b], self.scores[a:b]


@dataclass(frozen=True)
class PerceptionLog:
    """What the planner was told each cycle of a run with realism (for the viewer and MCAP).

    Ragged per-cycle arrays, like :class:`RolloutLog`: cycle ``c`` (the cycle run from state
    ``c``) has the tracks ``track_offsets[c]:track_offsets[c + 1]`` and the scan points
    ``point_offsets[c]:point_offsets[c + 1]``.

    Attributes:
        track_xy: ``(N, 2)`` float32 each reported obstacle's centre (map frame).
        track_v: ``(N, 2)`` float32 its velocity.
        track_size: ``(N,)`` float32 its radius or half side as reported.
        track_cov: ``(N, 2, 2)`` float32 its position covariance (zeros when unknown).
        track_id: ``(N,)`` int64 its index or track id.
        track_offsets: ``(cycles + 1,)`` int64.
        points_xy: ``(M, 2)`` float32 the lidar returns placed by the robot (``perception:
            lidar``; none otherwise), at most :data:`POINTS_PER_CYCLE` a cycle.
        point_offsets: ``(cycles + 1,)`` int64.
    """

    track_xy: NDArray[np.float32]
    track_v: NDArray[np.float32]
    track_size: NDArray[np.float32]
    track_cov: NDArray[np.float32]
    track_id: NDArray[np.int64]
    track_offsets: NDArray[np.int64]
    points_xy: NDArray[np.float32]
    point_offsets: NDArray[np.int64]

    @property
    def cycles(self) -> int:
        """Cycles covered."""
        return int(len(self.track_offsets) - 1)

    def tracks(self, c: int) -> tuple[NDArray[np.float32], NDArray[np.float32],
                                      NDArray[np.float32], NDArray[np.float32],
                                      NDArray[np.int64]]:
        """``(xy, v, size, cov, id)`` of cycle ``c``."""
        a, b = int(self.track_offsets[c]), int(self.track_offsets[c + 1])
        return (self.track_xy[a:b], self.track_v[a:b], self.track_size[a:b],
                self.track_cov[a:b], self.track_id[a:b])

    def points(self, c: int) -> NDArray[np.float32]:
        """The scan points of cycle ``c``."""
        a, b = int(self.point_offsets[c]), int(self.point_offsets[c + 1])
        return self.points_xy[a:b]


@dataclass(frozen=True, eq=False)
class RouteLog:
    """Every global route a planner held during an episode, each from the cycle it took it.

    Recorded compactly: a route is stored once, when the planner's route changes (its first
    plan, a replan when new obstacles block it, a recovery's replan, a detour round the lanes
    of moving obstacles), with the cycle from which it was held; plus, per cycle, which of the
    held route's key sub-goals was the current one. Cycle ``c`` (0-based) is the cycle run
    from state ``c``, at time ``t_c``; the route it aimed along is :meth:`at_cycle`.

    Attributes:
        cycles: ``(R,)`` int64, strictly increasing: route ``r`` was held from cycle
            ``cycles[r]`` until the next route's.
        times: ``(R,)`` float64: the time of that cycle (s).
        path_xy: ``(N, 2)`` float64: the routes' points one after another; route ``r`` is
            rows ``path_offsets[r]:path_offsets[r + 1]``.
        path_offsets: ``(R + 1,)`` int64.
        subgoal_xy: ``(M, 2)`` float64: the routes' key sub-goals, likewise.
        subgoal_offsets: ``(R + 1,)`` int64.
        current: ``(cycles,)`` int32: per cycle, the index (into its route's key sub-goals)
            of the sub-goal the planner was heading for; -1 where the planner did not say.
    """

    cycles: NDArray[np.int64]
    times: FloatArray
    path_xy: FloatArray
    path_offsets: NDArray[np.int64]
    subgoal_xy: FloatArray
    subgoal_offsets: NDArray[np.int64]
    current: NDArray[np.int32]

    def __len__(self) -> int:
        return int(len(self.cycles))

    def path(self, r: int) -> FloatArray:
        """The points ``(n, 2)`` of route ``r``."""
        return self.path_xy[int(self.path_offsets[r]):int(self.path_offsets[r + 1])]

    def subgoals(self, r: int) -> FloatArray:
        """The key sub-goals ``(m, 2)`` of route ``r``."""
        return self.subgoal_xy[int(self.subgoal_offsets[r]):int(self.subgoal_offsets[r + 1])]

    def at_cycle(self, c: int) -> int:
        """The route held in cycle ``c`` (the first one before any was taken)."""
        return max(int(np.searchsorted(self.cycles, int(c), side="right")) - 1, 0)

    def at_state(self, i: int) -> int:
        """The route held at recorded instant ``i``.

        That of the cycle run from it (the last cycle's at the last instant, from which none
        ran).
        """
        return self.at_cycle(min(int(i), max(len(self.current) - 1, 0)))

    def current_subgoal(self, c: int) -> tuple[float, float] | None:
        """The key sub-goal the planner was heading for in cycle ``c`` (None if unknown)."""
        if not 0 <= c < len(self.current) or self.current[c] < 0:
            return None
        sub = self.subgoals(self.at_cycle(c))
        k = int(self.current[c])
        return (float(sub[k, 0]), float(sub[k, 1])) if k < len(sub) else None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: each route's first cycle, time, points and key sub-goals.

        And per cycle the current sub-goal's index (``current_subgoal``).
        """
        return {"cycle": self.cycles.tolist(), "t": [round(float(t), 6) for t in self.times],
                "paths": [_jsonable(self.path(r)) for r in range(len(self))],
                "subgoals": [_jsonable(self.subgoals(r)) for r in range(len(self))],
                "current_subgoal": self.current.tolist()}


POINTS_PER_CYCLE = 360
"""Scan points kept per cycle in :class:`PerceptionLog` (a longer scan is thinned evenly)."""


@dataclass
class Episode:
    """One simulated run.

    ``series`` holds equal-length arrays over recorded instants: index 0 is the start state,
    index i > 0 the state after cycle i. Per-cycle decision values (weights, target, terms,
    compute time, status) at index i are those of the cycle that led to state i (index 0 holds
    the first cycle's values, repeated, so every series has the same length).

    Named per-cycle values: ``term_<name>`` (the weighted normalised term of the chosen command,
    :attr:`term_names`), ``weight_<name>`` (:attr:`weight_names`) and ``input_<name>`` (what
    the planner reported in ``Decision.info``, :attr:`input_names`); NaN in cycles without
    them.
    """

    scenario: str
    planner: str
    seed: int
    outcome: str
    metrics: dict[str, Any]
    series: dict[str, FloatArray]
    global_path: FloatArray | None = None
    subgoals: FloatArray | None = None
    term_names: tuple[str, ...] = ()
    weight_names: tuple[str, ...] = ()
    input_names: tuple[str, ...] = ()
    obstacle_positions: FloatArray = field(default_factory=lambda: np.zeros((0, 0, 2)))
    seen_cells_xy: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    rollouts: RolloutLog | None = None
    """The evaluated rollouts per cycle, when recorded (never in :meth:`to_dict`)."""
    perception: PerceptionLog | None = None
    """What the planner was told per cycle in a run with realism (never in :meth:`to_dict`;
    the estimated pose is in ``series``: ``est_x``, ``est_y``, ``est_theta``)."""
    routes: RouteLog | None = None
    """Every global route the planner held, from the cycle it took it, and the current key
    sub-goal per cycle (None for a planner without a route). ``global_path`` and ``subgoals``
    are the last of them."""
    critic_terms: dict[str, str] = field(default_factory=dict)
    """The term of the evaluation function each weight name fills (``weight_<name>``), by
    :func:`fuzzydwa.planning.parts.critics.critic_term`: the same term under another name in
    another planner (dwa's ``clearance``, fuzzy-dwa's ``dist``) shares one canonical name."""

    def route_at(self, i: int) -> tuple[FloatArray | None, FloatArray | None]:
        """``(global path, key sub-goals)`` the planner held at recorded instant ``i``.

        From :attr:`routes`; an episode recorded without them gives the last route.
        """
        if self.routes is None or not len(self.routes):
            return self.global_path, self.subgoals
        r = self.routes.at_state(i)
        return self.routes.path(r), self.routes.subgoals(r)

    def to_dict(self, *, series: bool = True) -> dict[str, Any]:
        """A JSON-ready dict: metrics at the top level under their key names, then series."""
        out: dict[str, Any] = {"scenario": self.scenario, "planner": self.planner,
                               "seed": self.seed, "outcome": self.outcome}
        out.update({k: _jsonable(v) for k, v in self.metrics.items()})
        if series:
            out["series"] = {k: _jsonable(np.asarray(v)) for k, v in self.series.items()}
            out["term_names"] = list(self.term_names)
            out["weight_names"] = list(self.weight_names)
            out["input_names"] = list(self.input_names)
            out["global_path"] = _jsonable(self.global_path)
            out["subgoals"] = _jsonable(self.subgoals)
            out["routes"] = self.routes.to_dict() if self.routes is not None else None
            out["critic_terms"] = dict(self.critic_terms)
            out["obstacle_positions"] = _jsonable(self.obstacle_positions)
            out["seen_cells_xy"] = _jsonable(self.seen_cells_xy)
        return out


def _jsonable(v: Any) -> Any:
    if v is None:
        return None
    if isinstance(v, np.ndarray):
        if v.dtype.kind == "f":
            return [_jsonable(x) for x in v] if v.ndim > 1 else [
                (None if not math.isfinite(x) else round(float(x), 6)) for x in v]
        return v.tolist()
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def compute_metrics(series: dict[str, FloatArray], *, reached: bool, collisions: int,
                    no_admissible: int, collision_kinds: dict[str, int] | None = None
                    ) -> dict[str, Any]:
    """Metrics from the time series (see :data:`METRIC_KEYS`).

    ``collision_kinds`` counts the collisions by kind (``static``, ``moving``, ``stopped``).
    """
    kinds = collision_kinds or {}
    # mode[i] is the mode of the cycle that led from state i to state i + 1.
    mode = np.asarray(series.get("mode", np.zeros(len(series["x"]))), dtype=float)[1:]
    in_recovery = np.nan_to_num(mode, nan=0.0) != 0
    starts = int(np.sum(in_recovery & np.concatenate([[True], mode[1:] != mode[:-1]])))
    stuck_s = float(np.diff(series["t"])[in_recovery].sum())
    x, y, th = series["x"], series["y"], series["theta"]
    v, w = series["v"], series["w"]
    cycles = max(len(x) - 1, 0)
    length = float(np.hypot(np.diff(x), np.diff(y)).sum()) if cycles else 0.0
    dth = np.diff(th)
    compute = series["compute_ms"][1:] if cycles else np.zeros(0)
    return {
        "success": bool(reached and collisions == 0),
        "reached_goal": bool(reached),
        "collisions": int(collisions),
        "collisions_static": int(kinds.get("static", 0)),
        "collisions_moving": int(kinds.get("moving", 0)),
        "collisions_while_stopped": int(kinds.get("stopped", 0)),
        "time_s": float(series["t"][-1]),
        "path_length_m": length,
        "min_clearance_m": float(np.min(series["clearance"])),
        "heading_change_rad": float(np.abs(np.arctan2(np.sin(dth), np.cos(dth))).sum()),
        "v_variation": float(np.abs(np.diff(v)).sum()),
        "w_variation": float(np.abs(np.diff(w)).sum()),
        "cycles": int(cycles),
        "no_admissible_cycles": int(no_admissible),
        "recoveries": starts,
        "stuck_time_s": stuck_s,
        "compute_ms_per_cycle_mean": float(compute.mean()) if len(compute) else 0.0,
    }
