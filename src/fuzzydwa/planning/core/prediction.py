"""How the planners predict moving obstacles: constant velocity, or repeated motion from tracks.

A predictor turns the sensed moving obstacles into the centres the clearance kernels check,
``(K, T, 2)`` at the rollout times. Predictors are registered parts (:data:`PREDICTORS`), chosen
in a planner's parameters (``prediction: history``) and kept by the planner for an episode:
:meth:`Predictor.reset` at its start, :meth:`Predictor.observe` once per cycle, then
:meth:`Predictor.predict` as often as the cycle's checks need.

* ``constant-velocity``: each obstacle keeps its sensed velocity (the paper's prediction).
* ``history``: each obstacle's track (the sensor's obstacle index is its identity) is kept; when
  the obstacle is now where it was at least ``min_lag_s`` ago, moving the same way, it is taken
  to repeat what it did then (a shuttle reverses where it reversed before, a patrol turns at
  the same corners), for as long as the track covers; beyond that, and for obstacles seen
  doing nothing like it before, constant velocity. Constant-velocity prediction cannot foresee
  a reversal, and most contacts with shuttling obstacles follow one.

Beyond the rollout horizon, :class:`Anticipation` ranks each sample by when going on straight
from its rollout's end meets a predicted obstacle (a velocity-obstacle test over seconds, the
predicted discs grown with time for the prediction's uncertainty): the crowd setting, where
people who do not see the robot walk through wherever it stands (docs/performance.md, Issue 26).
"""

from __future__ import annotations

import inspect
import math
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numba
import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import validate_values
from fuzzydwa.errors import FuzzyDWAError, PlannerError
from fuzzydwa.registry import Registry
from fuzzydwa.world.world import ObstacleState

__all__ = ["Predictor", "PREDICTORS", "ConstantVelocityPredictor", "HistoryPredictor",
           "build_predictor", "Anticipation", "anticipation"]

FloatArray = NDArray[np.float64]


@runtime_checkable
class Predictor(Protocol):
    """Predicts the centres of sensed moving obstacles."""

    name: str

    def reset(self) -> None:
        """Forget every track (a new episode)."""

    def observe(self, t: float, obstacles: ObstacleState,
                covariance: FloatArray | None = None) -> None:
        """Take this cycle's sensed obstacles at time ``t`` (s).

        ``covariance``: their ``(K, 4, 4)`` covariance of ``(x, y, vx, vy)`` when they are
        estimates (a tracker's), else None.
        """

    def predict(self, obstacles: ObstacleState, times: FloatArray) -> FloatArray:
        """Centres ``(K, T, 2)`` of ``obstacles`` at ``times`` ``(T,)`` from now (s)."""


PREDICTORS: Registry[Any] = Registry("predictor", error=PlannerError)
"""Registered predictors by name (``constant-velocity``, ``history``)."""


@PREDICTORS.register("constant-velocity")
class ConstantVelocityPredictor:
    """Each obstacle keeps its sensed velocity."""

    name = "constant-velocity"

    def reset(self) -> None:
        """Nothing to forget."""

    def observe(self, t: float, obstacles: ObstacleState,
                covariance: FloatArray | None = None) -> None:
        """Nothing to keep."""

    def predict(self, obstacles: ObstacleState, times: FloatArray) -> FloatArray:
        """Constant-velocity centres ``(K, T, 2)``."""
        return np.ascontiguousarray(obstacles.predict(times), dtype=np.float64)


class _Track:
    """One obstacle's observed centres and velocities, in time order (grown in blocks)."""

    __slots__ = ("t", "p", "v", "n", "base")

    def __init__(self) -> None:
        self.t = np.empty(256)
        self.p = np.empty((256, 2))
        self.v = np.empty((256, 2))
        self.n = 0
        self.base = 0  # samples forgotten from its start: sample i is absolute base + i

    def add(self, t: float, p: FloatArray, v: FloatArray) -> bool:
        if self.n and t <= self.t[self.n - 1]:
            return False  # the same cycle observed twice
        if self.n == len(self.t):
            self.t = np.concatenate([self.t, np.empty(len(self.t))])
            self.p = np.concatenate([self.p, np.empty_like(self.p)])
            self.v = np.concatenate([self.v, np.empty_like(self.v)])
        self.t[self.n], self.p[self.n], self.v[self.n] = t, p, v
        self.n += 1
        return True

    def drop_before(self, t: float) -> None:
        k = int(np.searchsorted(self.t[:self.n], t))
        if k > 0:
            m = self.n - k
            self.t[:m], self.p[:m], self.v[:m] = self.t[k:self.n], self.p[k:self.n], \
                self.v[k:self.n]
            self.n = m
            self.base += k


class _Pool:
    """Every track's samples in one time-ordered table.

    Time, centre, velocity, track and absolute sample index: the search for a matching visit
    is one vectorised pass over it.
    """

    __slots__ = ("t", "p", "v", "key", "at", "n")

    def __init__(self) -> None:
        self.t = np.empty(1024)
        self.p = np.empty((1024, 2))
        self.v = np.empty((1024, 2))
        self.key = np.empty(1024, dtype=np.int64)
        self.at = np.empty(1024, dtype=np.int64)
        self.n = 0

    def add(self, t: float, p: FloatArray, v: FloatArray, key: int, at: int) -> None:
        if self.n == len(self.t):
            self.t = np.concatenate([self.t, np.empty(len(self.t))])
            self.p = np.concatenate([self.p, np.empty_like(self.p)])
            self.v = np.concatenate([self.v, np.empty_like(self.v)])
            self.key = np.concatenate([self.key, np.empty_like(self.key)])
            self.at = np.concatenate([self.at, np.empty_like(self.at)])
        n = self.n
        self.t[n], self.p[n], self.v[n], self.key[n], self.at[n] = t, p, v, key, at
        self.n += 1

    def drop_before(self, t: float) -> None:
        k = int(np.searchsorted(self.t[:self.n], t))
        if k > 0:
            m = self.n - k
            for a in (self.t, self.p, self.v, self.key, self.at):
                a[:m] = a[k:self.n]
            self.n = m


@PREDICTORS.register("history")
class HistoryPredictor:
    """Repeated motion from the tracks seen, constant velocity otherwise.

    The obstacle is taken to repeat what an obstacle did at least ``min_lag_s`` ago where it
    was where this one is now, moving the same way: its own earlier pass, or, with ``shared``
    (the default), any track's. A lidar tracker breaks one obstacle's track into several
    whenever it is hidden for longer than the tracker coasts (behind another obstacle, out of
    the field of view); on dynamic.yaml's random worlds under ``realism: typical`` one mover
    was reported under 1 to 10 track ids in one run (docs/performance.md, Realism), and a
    history kept per id was lost at every break. The shared search finds the earlier pieces
    by where and how they moved, as a map of motion patterns does (a corridor's walkers
    follow it the same way). With the simulator's exact identities and one obstacle per path
    the shared and the per-id searches find the same visits.

    Args:
        match_position_m: how close the obstacle must be now to where it was (m).
        match_velocity_mps: how close its velocity must be to what it was then (m/s).
        match_sigmas: both are widened by this many standard deviations of the obstacle's
            position and velocity estimates, when the observation has their covariance (a
            tracker's estimates, :meth:`observe`).
        min_lag_s: how long ago "then" must be at least (s): a motion that repeats, not the
            last few cycles of the same pass.
        max_gap_s: a track with a longer gap between observations is not followed past it (s).
        memory_s: how much of each track is kept (s).
        cover_s: how far ahead a matched visit should be followed (s). The latest visit whose
            track covers this long after the match is taken; when none does (an obstacle
            unseen for a while after each, e.g. behind another one or out of range), the
            visit covering the longest. Taking the latest visit alone left a shuttle watched
            for 76 s at constant velocity because it had been unseen for 2 s after its last
            pass there (``dynamic.yaml``, random-011 seed 2, hit while the robot stood).
        shared: search every track's history, not only the obstacle's own.
    """

    name = "history"

    def __init__(self, *, match_position_m: float = 0.1, match_velocity_mps: float = 0.05,
                 match_sigmas: float = 2.0, min_lag_s: float = 2.0, max_gap_s: float = 0.35,
                 memory_s: float = 300.0, cover_s: float = 10.0, shared: bool = True) -> None:
        validate_values({"match_position_m": match_position_m,
                         "match_velocity_mps": match_velocity_mps, "min_lag_s": min_lag_s,
                         "max_gap_s": max_gap_s, "memory_s": memory_s, "cover_s": cover_s},
                        "history",
                        positive=("match_position_m", "match_velocity_mps", "min_lag_s",
                                  "max_gap_s", "memory_s", "cover_s"))
        validate_values({"match_sigmas": match_sigmas}, "history",
                        non_negative=("match_sigmas",))
        if not isinstance(shared, bool):
            raise PlannerError(f"shared must be true or false, got {shared!r}", "history")
        self.cover_s = float(cover_s)
        self.match_position_m = float(match_position_m)
        self.match_velocity_mps = float(match_velocity_mps)
        self.match_sigmas = float(match_sigmas)
        self.min_lag_s = float(min_lag_s)
        self.max_gap_s = float(max_gap_s)
        self.memory_s = float(memory_s)
        self.shared = shared
        self._tracks: dict[int, _Track] = {}
        self._pool = _Pool()
        self._sigmas: dict[int, tuple[float, float]] = {}
        self._matches: dict[tuple[int, float, float, float, float], _Repeat | None] = {}
        self._now = 0.0

    def reset(self) -> None:
        """Forget every track."""
        self._tracks = {}
        self._pool = _Pool()
        self._sigmas = {}
        self._matches = {}
        self._now = 0.0

    def observe(self, t: float, obstacles: ObstacleState,
                covariance: FloatArray | None = None) -> None:
        """Append each sensed obstacle's centre and velocity to its track.

        ``covariance``: ``(K, 4, 4)`` of each obstacle's ``(x, y, vx, vy)`` when the obstacles
        are estimates (a tracker's); the match tolerances of this cycle widen with it.
        """
        self._now = float(t)
        self._matches = {}
        self._sigmas = {}
        for j, k in enumerate(obstacles.index):
            key = int(k)
            track = self._tracks.get(key)
            if track is None:
                track = self._tracks[key] = _Track()
            if track.add(self._now, obstacles.position[j], obstacles.velocity[j]):
                self._pool.add(self._now, obstacles.position[j], obstacles.velocity[j], key,
                               track.base + track.n - 1)
            if covariance is not None and self.match_sigmas > 0:
                c = covariance[j]
                self._sigmas[key] = (math.sqrt(max(0.5 * (c[0, 0] + c[1, 1]), 0.0)),
                                     math.sqrt(max(0.5 * (c[2, 2] + c[3, 3]), 0.0)))
        horizon = self._now - self.memory_s
        if self._pool.n and self._pool.t[0] < horizon:
            self._pool.drop_before(horizon)
            for key in list(self._tracks):
                track = self._tracks[key]
                track.drop_before(horizon)
                if track.n == 0:
                    del self._tracks[key]

    def predict(self, obstacles: ObstacleState, times: FloatArray) -> FloatArray:
        """Centres ``(K, T, 2)``: repeated motion where a track matches, else constant velocity."""
        out = np.ascontiguousarray(obstacles.predict(times), dtype=np.float64)
        tau = np.asarray(times, dtype=float)
        for j, k in enumerate(obstacles.index):
            p_now, v_now = obstacles.position[j], obstacles.velocity[j]
            # A cycle's checks ask for the same obstacles at other times: the tracks are
            # searched once per cycle and state (observe() forgets the matches).
            key = (int(k), float(p_now[0]), float(p_now[1]), float(v_now[0]), float(v_now[1]))
            if key in self._matches:
                rep = self._matches[key]
            else:
                rep = self._matches[key] = self._match(int(k), p_now, v_now)
            if rep is not None:
                rep.apply(p_now, tau, out[j])
        return out

    def tracked_s(self, index: int) -> float | None:
        """Over how long obstacle ``index`` has been seen, as far as the track keeps (s)."""
        track = self._tracks.get(int(index))
        return float(track.t[track.n - 1] - track.t[0]) if track is not None and track.n \
            else None

    def _match(self, own: int, p_now: FloatArray, v_now: FloatArray) -> _Repeat | None:
        """Where a track repeats the obstacle's present motion, if one does."""
        pool = self._pool
        old = int(np.searchsorted(pool.t[:pool.n], self._now - self.min_lag_s, side="right"))
        if old == 0:
            return None
        sp, sv = self._sigmas.get(own, (0.0, 0.0))
        tol_p = self.match_position_m + self.match_sigmas * sp
        tol_v = self.match_velocity_mps + self.match_sigmas * sv
        ps, vs = pool.p[:old], pool.v[:old]
        dp = np.hypot(ps[:, 0] - p_now[0], ps[:, 1] - p_now[1])
        ok = dp <= tol_p
        if not self.shared:
            ok &= pool.key[:old] == own
        cand = np.flatnonzero(ok)
        if len(cand) == 0:
            return None
        dv = np.hypot(vs[cand, 0] - v_now[0], vs[cand, 1] - v_now[1])
        hits = cand[dv <= tol_v]
        if len(hits) == 0:
            return None
        # Visits: runs of consecutive samples of one track among the hits. Each, latest first,
        # at its closest sample, refined along the velocity to the instant it was exactly
        # abreast of where the obstacle is now, and followed up to its track's first gap after
        # it (or its end). The latest visit that covers cover_s is taken; failing that, the
        # one covering the longest.
        keys, ats, dps, tss = pool.key[hits], pool.at[hits], dp[hits], pool.t[hits]
        order = np.lexsort((ats, keys))
        keys, ats, dps, tss = keys[order], ats[order], dps[order], tss[order]
        brk = (np.diff(keys) != 0) | (np.diff(ats) != 1)
        starts = np.concatenate(([0], np.flatnonzero(brk) + 1))
        stops = np.concatenate((starts[1:], [len(keys)]))
        closest = [a + int(np.argmin(dps[a:b])) for a, b in zip(starts, stops, strict=True)]
        closest.sort(key=lambda c: tss[c], reverse=True)  # latest first
        visits = [(int(ats[c]), int(keys[c])) for c in closest]
        best: tuple[float, _Track, int, float, int] | None = None
        for at, tkey in visits:
            tr = self._tracks[tkey]
            i = at - tr.base
            n = tr.n
            ts, tps, tvs = tr.t[:n], tr.p[:n], tr.v[:n]
            speed2 = float(tvs[i] @ tvs[i])
            lo = ts[i - 1] - ts[i] if i > 0 else 0.0
            hi = ts[i + 1] - ts[i] if i + 1 < n else 0.0
            shift = float(np.clip((p_now - tps[i]) @ tvs[i] / speed2, lo, hi)) \
                if speed2 > 0 else 0.0
            t_match = ts[i] + shift
            gaps = np.flatnonzero(np.diff(ts[i:]) > self.max_gap_s)  # the first gap after i
            end = i + int(gaps[0]) if len(gaps) else n - 1
            if end <= i or ts[end] <= t_match:
                continue
            cover = float(ts[end] - t_match)
            if best is None or cover > best[0]:
                best = (cover, tr, i, t_match, end)
            if cover >= self.cover_s:
                break
        if best is None:
            return None
        _, tr, i, t_match, end = best
        ts, tps, tvs = tr.t[:tr.n], tr.p[:tr.n], tr.v[:tr.n]
        first = max(i - 1, 0)
        # copies: the track's arrays shift when it grows or forgets
        span_t, span_p = ts[first:end + 1].copy(), tps[first:end + 1].copy()
        at_ = np.array([t_match])
        px0 = float(np.interp(at_, span_t, span_p[:, 0])[0])
        py0 = float(np.interp(at_, span_t, span_p[:, 1])[0])
        return _Repeat(t_match, px0, py0, span_t, span_p, float(ts[end]), tvs[end].copy())


class _Repeat(NamedTuple):
    """A matched stretch of track: the obstacle is taken to repeat it from ``t_match``."""

    t_match: float
    px0: float
    py0: float
    span_t: FloatArray
    span_p: FloatArray
    t_end: float
    v_end: FloatArray

    def apply(self, p_now: FloatArray, tau: FloatArray, out: FloatArray) -> None:
        """Write the centres at ``tau`` from now into ``out`` ``(T, 2)``."""
        s = self.t_match + tau
        sx = np.interp(np.minimum(s, self.t_end), self.span_t, self.span_p[:, 0])
        sy = np.interp(np.minimum(s, self.t_end), self.span_t, self.span_p[:, 1])
        # Past the covered span: constant velocity from where the repeat leaves off, at the
        # velocity the track had there.
        beyond = np.maximum(s - self.t_end, 0.0)
        sx = sx + beyond * self.v_end[0]
        sy = sy + beyond * self.v_end[1]
        out[:, 0] = p_now[0] + (sx - self.px0)
        out[:, 1] = p_now[1] + (sy - self.py0)


def build_predictor(spec: str | dict[str, Any] | Predictor, where: str) -> Predictor:
    """A predictor from a name, ``{type: name, **params}`` or an instance.

    Raises:
        PlannerError: an unknown name, a mapping without ``type``, or a predictor whose
            ``observe`` does not take the observation's covariance (the contract's third
            argument; a predictor written before it took two).
    """
    if isinstance(spec, str):
        return _checked(PREDICTORS.build(spec, {}, where=where), where)
    if isinstance(spec, dict):
        params = dict(spec)
        kind = params.pop("type", None)
        if not isinstance(kind, str):
            raise PlannerError(f"prediction needs 'type' (one of: "
                               f"{', '.join(PREDICTORS.names())})", where)
        return _checked(PREDICTORS.build(kind, params, where=where), where)
    if isinstance(spec, Predictor):
        return _checked(spec, where)
    raise PlannerError(f"prediction must be a name or a mapping, got {spec!r}", where)


def _checked(pred: Predictor, where: str) -> Predictor:
    """``pred``, once its ``observe`` is known to take ``(t, obstacles, covariance)``."""
    try:
        inspect.signature(pred.observe).bind(0.0, ObstacleState.empty(), None)
    except TypeError:
        raise PlannerError(f"predictor '{getattr(pred, 'name', type(pred).__name__)}': observe "
                           f"must take (t, obstacles, covariance=None) (the Predictor "
                           f"contract)", where) from None
    except ValueError:  # no signature to read (a compiled callable): taken as it is
        pass
    return pred




class Anticipation:
    """A score factor for samples whose way on meets a predicted moving obstacle soon.

    A short rollout (0.7 s for a robot turning at pi rad/s; a longer one curls into circles)
    says nothing of the people about to walk where it ends: every sample's *way on*, straight
    from its rollout's end point along its end heading at its speed (standing where it ends
    for a stop), is checked against the predicted obstacles up to ``horizon_s`` from now, each
    disc grown by ``margin_m + growth_mps * t`` (the prediction is less sure the further
    ahead). A sample whose way on first touches one at time ``t`` has its total scaled by ::

        factor = 1 - penalty * clip((horizon_s - t) / (horizon_s - T), 0, 1)

    (``T`` the rollout horizon): full penalty for a contact right after the rollout, none for
    one at the horizon or never. A factor, like the lanes'
    (:mod:`fuzzydwa.planning.parts.lanes`), so it only ranks: admissibility stays the window's
    braking and evasion checks.

    Args:
        horizon_s: how far ahead the ways on are checked (s, from now; no factor unless it
            is longer than the rollout horizon).
        penalty: the largest share of a sample's total taken (0 to 1).
        growth_mps: how fast each predicted disc grows with time (m/s).
        margin_m: clearance kept beyond both footprints at once (m).
        step_s: time step of the check (s).
    """

    def __init__(self, horizon_s: float = 3.0, penalty: float = 1.0, growth_mps: float = 0.1,
                 margin_m: float = 0.05, step_s: float = 0.1) -> None:
        validate_values({"horizon_s": horizon_s, "penalty": penalty, "growth_mps": growth_mps,
                         "margin_m": margin_m, "step_s": step_s}, "anticipation",
                        positive=("step_s",),
                        non_negative=("horizon_s", "penalty", "growth_mps", "margin_m"))
        if penalty > 1:
            raise PlannerError(f"penalty must be in [0, 1], got {penalty}", "anticipation")
        self.horizon_s = float(horizon_s)
        self.penalty = float(penalty)
        self.growth_mps = float(growth_mps)
        self.margin_m = float(margin_m)
        self.step_s = float(step_s)

    def factor(self, end: FloatArray, speed: FloatArray, rollout_s: float,
               obstacles: ObstacleState, predictor: Predictor, radius_m: float
               ) -> FloatArray | None:
        """Each sample's factor ``(B,)`` from its end poses ``(B, 3)`` and speeds ``(B,)``.

        None when nothing is sensed or the horizon ends with the rollout (no factor).
        """
        span = self.horizon_s - rollout_s
        if not len(obstacles) or span <= 1e-9 or self.penalty == 0:
            return None
        s = self.step_s * np.arange(0, int(np.ceil(span / self.step_s - 1e-9)) + 1)
        s = np.minimum(s, span)
        t = rollout_s + s
        centres = predictor.predict(obstacles, t)  # (K, S, 2)
        size = np.where(obstacles.is_square, obstacles.size * math.sqrt(2.0), obstacles.size)
        reach = radius_m + size[:, None] + self.margin_m + self.growth_mps * t[None, :]
        out = np.empty(len(end))
        _anticipation_kernel(np.ascontiguousarray(end, dtype=np.float64),
                             np.ascontiguousarray(speed, dtype=np.float64), s, t,
                             np.ascontiguousarray(centres, dtype=np.float64),
                             np.ascontiguousarray(reach * reach), self.horizon_s, span,
                             self.penalty, out)
        return out


_CHUNK = 8
"""Steps of the way on bounded together by :func:`_anticipation_kernel` before it looks at
each step."""


@numba.njit(cache=True)
def _anticipation_kernel(end: FloatArray, speed: FloatArray, s: FloatArray, t: FloatArray,
                         centres: FloatArray, reach2: FloatArray, horizon_s: float, span: float,
                         penalty: float, out: FloatArray) -> None:
    """:meth:`Anticipation.factor`'s loop: each way on, step by step, to its first contact.

    Steps go in chunks of :data:`_CHUNK`. An obstacle whose centres over a chunk lie in a box
    that the chunk's points of the way on (a box too: ``s`` does not decrease, so each
    coordinate runs monotonically from the chunk's first point to its last) stay farther
    from than its largest reach there cannot be touched in it, and is not looked at there.
    The test is exact, not a tolerance: rounding is monotone, so the computed squared
    distance of any step of the chunk is at least the computed squared gap of the boxes;
    every factor is the one of the plain loop over every step and obstacle.
    """
    n_s = s.shape[0]
    n_k = centres.shape[0]
    n_q = (n_s + _CHUNK - 1) // _CHUNK
    lo_x = np.empty((n_q, n_k))
    hi_x = np.empty((n_q, n_k))
    lo_y = np.empty((n_q, n_k))
    hi_y = np.empty((n_q, n_k))
    r2 = np.empty((n_q, n_k))
    for q in range(n_q):
        for k in range(n_k):
            j0 = q * _CHUNK
            ax, bx = centres[k, j0, 0], centres[k, j0, 0]
            ay, by = centres[k, j0, 1], centres[k, j0, 1]
            m = reach2[k, j0]
            for j in range(j0 + 1, min(j0 + _CHUNK, n_s)):
                ax = min(ax, centres[k, j, 0])
                bx = max(bx, centres[k, j, 0])
                ay = min(ay, centres[k, j, 1])
                by = max(by, centres[k, j, 1])
                m = max(m, reach2[k, j])
            lo_x[q, k], hi_x[q, k], lo_y[q, k], hi_y[q, k], r2[q, k] = ax, bx, ay, by, m
    near = np.empty(n_k, dtype=np.bool_)
    for b in range(end.shape[0]):
        ex, ey = end[b, 0], end[b, 1]
        ux, uy = speed[b] * math.cos(end[b, 2]), speed[b] * math.sin(end[b, 2])
        first = math.inf
        for q in range(n_q):
            j0 = q * _CHUNK
            j1 = min(j0 + _CHUNK, n_s)
            xa, xb = ex + ux * s[j0], ex + ux * s[j1 - 1]
            ya, yb = ey + uy * s[j0], ey + uy * s[j1 - 1]
            rx_lo, rx_hi = min(xa, xb), max(xa, xb)
            ry_lo, ry_hi = min(ya, yb), max(ya, yb)
            any_near = False
            for k in range(n_k):
                gx = max(lo_x[q, k] - rx_hi, rx_lo - hi_x[q, k], 0.0)
                gy = max(lo_y[q, k] - ry_hi, ry_lo - hi_y[q, k], 0.0)
                near[k] = gx * gx + gy * gy < r2[q, k]
                any_near = any_near or near[k]
            if not any_near:
                continue
            for j in range(j0, j1):
                rx, ry = ex + ux * s[j], ey + uy * s[j]
                for k in range(n_k):
                    if not near[k]:
                        continue
                    dx, dy = rx - centres[k, j, 0], ry - centres[k, j, 1]
                    if dx * dx + dy * dy < reach2[k, j]:
                        first = t[j]
                        break
                if first < math.inf:
                    break
            if first < math.inf:
                break
        late = min(max((horizon_s - first) / span, 0.0), 1.0) if first < math.inf else 0.0
        out[b] = 1.0 - penalty * late


def anticipation(horizon_s: float, penalty: float, growth_mps: float, where: str
                 ) -> Anticipation | None:
    """The anticipation of a planner's settings, or None when ``horizon_s`` is 0 (off).

    Every setting is checked, off or not.
    """
    try:
        ant = Anticipation(horizon_s, penalty, growth_mps)
    except FuzzyDWAError as exc:
        raise PlannerError(f"anticipation: {exc.message}", where) from None
    return None if ant.horizon_s == 0 else ant
