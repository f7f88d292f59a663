"""Moving-obstacle detection and tracking from 2-D lidar scan points.

Each cycle :meth:`Tracker.update` takes the hit points of one scan in the world frame, in beam
order, and gives back the confirmed tracks as the :class:`~fuzzydwa.world.world.ObstacleState`
the planners consume (centre, velocity, radius; ``index`` is the track id).

Pipeline, per scan:

1. **Static points dropped.** A point whose distance-field value on the known map is under
   ``static_tol_cells`` cells is a hit on a known wall (the field is distance to the occupied
   cells' surface; a wall hit reads about 0, give or take half a cell of rasterisation).
   Points outside the known map count as static too, as the border counts as a wall
   (:class:`~fuzzydwa.world.grid.DistanceField`).
2. **Segmentation by scan order.** Consecutive beams of a scan are neighbours in angle, so a
   cluster is a run of consecutive points: a break falls between two points when their beam
   indices are more than ``max_beam_gap`` apart or their distance exceeds
   ``break_m + break_range_k * range * angle_increment_rad * beam_gap`` (the adaptive
   breakpoint of Dietmayer et al. 2001, ``range`` the nearer point's). One pass, O(M). DBSCAN
   (scikit-learn's is a fine implementation, not a dependency here) would rediscover this
   adjacency with a neighbour search, O(M log M) at best, and its fixed ``eps`` cannot follow
   the beam spacing, which grows with range; it would only help for unordered point clouds.
   A scan that is a full turn (``full_turn``) is a ring: its last and first beams are
   neighbours too, so a cluster across the seam is one cluster.
3. **Clusters kept.** ``min_points`` to ``max_points`` points, and the diagonal of the
   cluster's axis-aligned bounding box (between its diameter and ``sqrt(2)`` times it) at most
   ``max_extent_m``: longer segments are walls or other structure, not movers.
4. **Circle estimate.** A lidar sees the near side of a disc only, so the centroid of the
   points sits about ``pi / 4`` radius in front of the centre. The radius comes from the
   angle the cluster subtends: tangents at half-angle ``a`` from a disc of radius ``r`` whose
   nearest point is at range ``rho`` give ``r = rho sin a / (1 - sin a)``, with ``2 a`` the
   bearing span of the first and last points plus one beam increment (on average each extreme
   beam falls half an increment inside the tangent). The centre is then the least-squares fit
   of a circle of that fixed radius (two Gauss-Newton steps from the centroid pushed
   ``pi / 4 * r`` away from the sensor). In a one-off check (300 random discs for each of
   r 0.1 to 0.5 m at 1 to 6 m, 0.5 deg beams, 1 and 2 cm range noise, 4 to 120 points) this
   gave centre RMSEs of 1.1 to 5 cm. The algebraic (Kasa) fit was as good with many points
   and 1 cm noise, but 1.5 to 2 times worse at 2 cm noise and broke down with 4 points
   (metre-scale errors); the plain fixed-offset centroid was 3 to 14 cm off on large near
   discs. The radius is clipped to ``[min_size_m, max_size_m]``. A partly hidden disc reads
   smaller and its centre shifts toward the seen part, so a cluster is flagged *partial*
   when the beam beyond one of its ends returned nearer (something in front hides the rest)
   or that end is the edge of a scan that is not a full turn.
5. **Tracking.** A constant-velocity Kalman filter per track, state ``(x, y, vx, vy)``,
   piecewise-constant white acceleration of standard deviation ``accel_std_mps2`` over each
   interval, centre measurements of standard deviation ``meas_std_m`` (``partial_std_m`` for
   a partial detection: gated like any other, it pulls its track only loosely and leaves its
   size alone). The filter is vectorised over all tracks: predict and update are batched
   numpy on ``(T, 4)`` states and ``(T, 4, 4)`` covariances. (filterpy's ``KalmanFilter`` is a
   well-kept library, but it is one object per track, and its Python calls cost about 3 us
   per predict and 11 us per update: measured with filterpy 2.0 and numpy 2.4, 20 tracks'
   predicts and updates took 270 us, where the target is 100 us for the whole cycle.)
   With ``manoeuvre_accel_std_mps2`` above 0 a track is an interacting multiple model filter
   (Blom and Bar-Shalom 1988; Bar-Shalom, Li and Kirubarajan, *Estimation with Applications
   to Tracking and Navigation*, 2001, section 11.6) of two constant-velocity models, a
   cruising one (``accel_std_mps2``) and a manoeuvring one, switching with
   ``manoeuvre_switch_prob`` per period: each scan the two estimates are mixed by the mode
   probabilities, predicted, updated with the same detection, and the mode probabilities
   re-weighted by each model's likelihood of it. A single constant-velocity filter must
   choose between lag and noise: at 0.5 m/s^2 a shuttle that reverses at 0.6 m/s is reported
   coming on at its old velocity for half a second; the IMM follows a reversal within a few
   scans and is as quiet as the cruising model between them. The association and the output
   use the combined estimate and its covariance (the spread of the models included). The
   models are one batch of filters: predict and update run on ``(T * 2, 4)`` states.
6. **Association.** Squared Mahalanobis distances tracks x detections through each track's
   innovation covariance ``S``, gated at ``gate_chi2`` (chi-square, 2 dof: 9.21 is 99 %), then
   :func:`scipy.optimize.linear_sum_assignment` on the negative log-likelihood ``d2 + ln det S``
   (so a coasting track's wide gate does not win over a fresh track's tight one). When no
   track and no detection has two gated candidates the pairs are taken as they are.
7. **Lifecycle.** A detection outside every track's gate, and not partial, starts a tentative
   track (zero velocity, ``init_speed_std_mps`` uncertainty): where a near obstacle passes in
   front of a far one, the far one's biased partial fits would otherwise start a second track
   beside its own. A tentative track is confirmed after ``confirm_hits`` updates within its
   first ``confirm_window`` cycles and dropped as soon as it can no longer make it. Any track
   not updated for more than ``max_coast_s`` seconds is dropped; until then it coasts
   (predict only). The size is an exponential moving average of the detections' radii
   (``size_alpha``).

Reported tracks: only confirmed ones; tentative tracks are not reported at all (neither
position nor velocity: their velocity has not converged). A confirmed track slower than
``min_speed_mps`` is still reported, with zero velocity: clusters that stand still but are not
on the known map (new static obstacles, parked robots, standing people) are obstacles the
planners should see, and zeroing the velocity stops their position jitter from being
extrapolated into motion.

All of it is deterministic (no randomness); the segmentation and circle fit are one compiled
(numba) pass.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import NamedTuple

import numba
import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment

from fuzzydwa.config import validate_finite, validate_values
from fuzzydwa.errors import ConfigError
from fuzzydwa.world.grid import OccupancyGrid, bilinear_at
from fuzzydwa.world.world import ObstacleState

__all__ = ["TrackerConfig", "Tracker", "Tracks", "Detections", "TrackMatch", "detect_clusters",
           "tracks_to_obstacles", "match_tracks"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

_WHERE = "tracker"
_INT_FIELDS = ("n_beams", "max_beam_gap", "min_points", "max_points", "confirm_hits",
               "confirm_window")
_BOOL_FIELDS = ("full_turn",)
_BIG = 1.0e12  # cost of a gated-out pair for the assignment
_NO_FIELD = np.zeros((0, 0))
_NO_FIELD.setflags(write=False)  # read-only like a distance field's values: one specialisation
_NO_BEAMS = np.zeros(0, dtype=np.int64)
_ADJUGATE_SIGN = np.array([[1.0, -1.0], [-1.0, 1.0]])  # S^-1 = S[::-1, ::-1] * this / det


@dataclass(frozen=True)
class TrackerConfig:
    """Settings of the detector and tracker (see the module docstring for the pipeline).

    Attributes:
        angle_increment_rad: angle between consecutive beams (rad); 0.5 deg.
        n_beams: beams in one scan (0: not known). Needed with ``full_turn``.
        full_turn: the scan is a full 360 deg ring, so its last and first beams are
            neighbours; ``n_beams * angle_increment_rad`` must then be one turn.
        break_m: fixed part of the breakpoint distance between consecutive points (m); 0.1.
        break_range_k: range-proportional part, in beam spacings: a break falls where the gap
            exceeds ``break_m + break_range_k * range * angle_increment_rad * beam_gap``; 3.
        max_beam_gap: consecutive points further apart in beam index than this are in
            different clusters (2: one missing return is bridged); 2.
        min_points, max_points: points a cluster needs to be a detection; 3 and 400.
        max_extent_m: clusters whose bounding-box diagonal exceeds this are walls (m); 1.5.
        min_size_m, max_size_m: clip of the estimated radius (m); 0.05 and 0.6.
        static_tol_cells: points whose known-map distance-field value is under this many cells
            lie on known static obstacles and are dropped; 1.5.
        accel_std_mps2: process noise, standard deviation of the white acceleration
            (piecewise constant over each interval) of the constant-velocity model (m/s^2);
            0.5.
        manoeuvre_accel_std_mps2: the same for a second, manoeuvring constant-velocity model
            (m/s^2); above 0 each track is an interacting multiple model (IMM) filter of the
            two (see the module docstring); 0 (the default): one model.
        manoeuvre_switch_prob: the IMM's probability per scan period of switching from one
            model to the other (the Markov chain's off-diagonal); 0.05.
        meas_std_m: standard deviation of a detected centre on each axis (m); 0.03.
        partial_std_m: the same for a partial detection (one end hidden or cut by the field of
            view, see :class:`Detections`), whose fit is biased by up to about a radius (m);
            0.15.
        init_speed_std_mps: velocity standard deviation of a new track on each axis (m/s); 1.0.
        gate_chi2: Mahalanobis gate on the squared distance (chi-square, 2 dof); 9.21 (99 %).
        confirm_hits, confirm_window: a tentative track is confirmed after ``confirm_hits``
            updates within its first ``confirm_window`` cycles (birth counts as one); 3 of 5.
        max_coast_s: a track not updated for longer than this is deleted (s); 1.0.
        min_speed_mps: confirmed tracks slower than this are reported with zero velocity
            (still reported); 0.05.
        size_alpha: weight of a new radius in the size's moving average, in (0, 1]; 0.2.
    """

    angle_increment_rad: float = math.radians(0.5)
    n_beams: int = 0
    full_turn: bool = False
    break_m: float = 0.1
    break_range_k: float = 3.0
    max_beam_gap: int = 2
    min_points: int = 3
    max_points: int = 400
    max_extent_m: float = 1.5
    min_size_m: float = 0.05
    max_size_m: float = 0.6
    static_tol_cells: float = 1.5
    accel_std_mps2: float = 0.5
    manoeuvre_accel_std_mps2: float = 0.0
    manoeuvre_switch_prob: float = 0.05
    meas_std_m: float = 0.03
    partial_std_m: float = 0.15
    init_speed_std_mps: float = 1.0
    gate_chi2: float = 9.21
    confirm_hits: int = 3
    confirm_window: int = 5
    max_coast_s: float = 1.0
    min_speed_mps: float = 0.05
    size_alpha: float = 0.2

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name in _BOOL_FIELDS:
                if not isinstance(value, bool | np.bool_):
                    raise ConfigError(f"{f.name} must be true or false, got {value!r}", _WHERE,
                                      f.name)
            elif f.name in _INT_FIELDS:
                if isinstance(value, bool) or not isinstance(value, int | np.integer):
                    raise ConfigError(f"{f.name} must be an integer, got {value!r}", _WHERE,
                                      f.name)
            elif isinstance(value, bool) or not isinstance(value, int | float | np.number):
                raise ConfigError(f"{f.name} must be a number, got {value!r}", _WHERE, f.name)
        validate_finite(self, _WHERE, positive=(
            "angle_increment_rad", "break_m", "max_beam_gap", "min_points", "max_points",
            "max_extent_m", "min_size_m", "max_size_m", "meas_std_m", "partial_std_m",
            "init_speed_std_mps", "gate_chi2", "confirm_hits", "confirm_window", "max_coast_s",
            "size_alpha"),
            non_negative=("n_beams", "break_range_k", "static_tol_cells", "accel_std_mps2",
                          "manoeuvre_accel_std_mps2", "manoeuvre_switch_prob",
                          "min_speed_mps"))
        if self.manoeuvre_switch_prob >= 1:
            raise ConfigError(f"manoeuvre_switch_prob must be below 1, got "
                              f"{self.manoeuvre_switch_prob}", _WHERE, "manoeuvre_switch_prob")
        if self.max_points < self.min_points:
            raise ConfigError(f"max_points ({self.max_points}) is below min_points "
                              f"({self.min_points})", _WHERE, "max_points")
        if self.max_size_m < self.min_size_m:
            raise ConfigError(f"max_size_m ({self.max_size_m}) is below min_size_m "
                              f"({self.min_size_m})", _WHERE, "max_size_m")
        if self.confirm_window < self.confirm_hits:
            raise ConfigError(f"confirm_window ({self.confirm_window}) is below confirm_hits "
                              f"({self.confirm_hits})", _WHERE, "confirm_window")
        if self.size_alpha > 1:
            raise ConfigError(f"size_alpha must be <= 1, got {self.size_alpha}", _WHERE,
                              "size_alpha")
        if self.full_turn:
            if self.n_beams < 3:
                raise ConfigError(f"full_turn needs n_beams >= 3, got {self.n_beams}", _WHERE,
                                  "n_beams")
            turn = self.n_beams * self.angle_increment_rad
            if abs(turn - 2 * math.pi) > self.angle_increment_rad:
                raise ConfigError(f"full_turn needs n_beams * angle_increment_rad = 2 pi, got "
                                  f"{turn:.6g} rad", _WHERE, "angle_increment_rad")


@dataclass(frozen=True)
class Tracks:
    """What a :meth:`Tracker.update` cycle reports.

    Attributes:
        t: the scan's time (s).
        obstacles: the K confirmed tracks: centres, velocities (zero under ``min_speed_mps``),
            radii, ``is_square`` all False, ``index`` the track ids.
        covariance: ``(K, 4, 4)`` state covariance of each confirmed track, ``(x, y, vx, vy)``.
        ids: ``(K,)`` track ids (int64; the same as ``obstacles.index``).
        detections: ``(D, 2)`` centres detected in this scan (all of them, for records).
    """

    t: float
    obstacles: ObstacleState
    covariance: FloatArray
    ids: IntArray
    detections: FloatArray

    def __len__(self) -> int:
        return len(self.ids)


class Detections(NamedTuple):
    """:func:`detect_clusters`' result, over the D clusters kept.

    Attributes:
        centres: ``(D, 2)`` fitted centres (m).
        radii: ``(D,)`` fitted radii, clipped to ``[min_size_m, max_size_m]`` (m).
        partial: ``(D,)`` True where the cluster may go on unseen: the beam beyond one of its
            ends returned nearer (an occluder in front), or, in a scan that is not a full
            turn, that end is the scan's first beam (0) or last (``n_beams - 1``, when
            ``n_beams`` is set). Such a fit is biased (too small, shifted toward the seen
            part). A neighbouring beam without a return is free space, not an occluder.
    """

    centres: FloatArray
    radii: FloatArray
    partial: NDArray[np.bool_]


class TrackMatch(NamedTuple):
    """:func:`match_tracks`' result: RMSEs over the matched pairs, and the unmatched counts.

    Attributes:
        pos_rmse: root mean square centre error of the matched pairs (m; NaN without any).
        vel_rmse: root mean square velocity error of the matched pairs (m/s; NaN without any).
        missed: true obstacles matched to no track.
        false: tracks matched to no true obstacle.
    """

    pos_rmse: float
    vel_rmse: float
    missed: int
    false: int


# ---------------------------------------------------------------------------------------------
# Detection: segmentation and circle fit (one compiled pass)
# ---------------------------------------------------------------------------------------------

@numba.njit(cache=True, inline="always")
def _joined(pts: FloatArray, i: int, j: int, ri: float, rj: float, gap: int, max_gap: int,
            break_m: float, break_k: float, inc: float) -> bool:
    if gap <= 0 or gap > max_gap:
        return False
    dx = pts[j, 0] - pts[i, 0]
    dy = pts[j, 1] - pts[i, 1]
    return math.sqrt(dx * dx + dy * dy) <= break_m + break_k * min(ri, rj) * inc * gap


@numba.njit(cache=True, inline="always")
def _hidden_side(pts: FloatArray, beam: IntArray, has_beams: bool, full_turn: bool,
                 n_beams: int, max_gap: int, sx: float, sy: float, i: int, step: int,
                 r_edge: float) -> bool:
    """Whether the cluster ending at point ``i`` may go on unseen beyond it (``step`` +-1).

    True when the neighbouring beam's return is nearer than the edge point (something in front
    hides the rest), or when the edge is the end of a scan that is not a full turn (the field
    of view cuts it). False when the neighbouring beam has no return: free space.
    """
    m = pts.shape[0]
    bi = beam[i] if has_beams else i
    j = i + step
    wrapped = False
    if j < 0 or j >= m:
        if not full_turn:
            if step < 0:
                return bi <= 0
            return n_beams > 0 and bi >= n_beams - 1
        j = m - 1 if step < 0 else 0
        wrapped = True
    bj = beam[j] if has_beams else j
    gap = (bi - bj) if step < 0 else (bj - bi)
    if wrapped:
        gap += n_beams
    if gap <= 0 or gap > max_gap:
        return False
    x = pts[j, 0]
    y = pts[j, 1]
    if not (math.isfinite(x) and math.isfinite(y)):
        return False
    return math.sqrt((x - sx) * (x - sx) + (y - sy) * (y - sy)) < r_edge


@numba.njit(cache=True)
def _detect_kernel(pts: FloatArray, beam: IntArray, sx: float, sy: float, n_beams: int,
                   full_turn: bool, inc: float, break_m: float, break_k: float, max_gap: int,
                   field: FloatArray, ox: float, oy: float, res: float, static_tol_m: float,
                   min_pts: int, max_pts: int, max_extent: float, min_size: float,
                   max_size: float) -> FloatArray:
    m = pts.shape[0]
    keep = np.empty(m, dtype=np.int64)
    rng = np.empty(m)
    has_beams = beam.shape[0] > 0
    use_map = field.shape[0] > 0
    n = 0
    for i in range(m):
        x = pts[i, 0]
        y = pts[i, 1]
        if not (math.isfinite(x) and math.isfinite(y)):
            continue
        if use_map and bilinear_at(field, ox, oy, res, x, y) < static_tol_m:
            continue
        keep[n] = i
        rng[n] = math.sqrt((x - sx) * (x - sx) + (y - sy) * (y - sy))
        n += 1
    out = np.empty((n, 4))
    if n == 0:
        return out
    # join[k]: kept points k and k + 1 (mod n on a ring) belong to one cluster
    join = np.zeros(n, dtype=np.bool_)
    for k in range(n - 1):
        i = keep[k]
        j = keep[k + 1]
        gap = (beam[j] - beam[i]) if has_beams else (j - i)
        join[k] = _joined(pts, i, j, rng[k], rng[k + 1], gap, max_gap, break_m, break_k, inc)
    if full_turn and n >= 2:
        i = keep[n - 1]
        j = keep[0]
        gap = (beam[j] + n_beams - beam[i]) if has_beams else (j + n_beams - i)
        join[n - 1] = _joined(pts, i, j, rng[n - 1], rng[0], gap, max_gap, break_m, break_k,
                              inc)
    start = 0
    if join[n - 1]:  # a cluster runs across the seam: begin after the first break
        for k in range(n - 1):
            if not join[k]:
                start = k + 1
                break
    d = 0
    s = 0
    while s < n:
        e = s
        while e < n - 1 and join[(start + e) % n]:
            e += 1
        count = e - s + 1
        q0 = (start + s) % n
        q1 = (start + e) % n
        s_next = e + 1
        if count < min_pts or count > max_pts:
            s = s_next
            continue
        xmin = np.inf
        xmax = -np.inf
        ymin = np.inf
        ymax = -np.inf
        mx = 0.0
        my = 0.0
        rho = np.inf
        for q in range(s, e + 1):
            kq = (start + q) % n
            x = pts[keep[kq], 0]
            y = pts[keep[kq], 1]
            xmin = min(xmin, x)
            xmax = max(xmax, x)
            ymin = min(ymin, y)
            ymax = max(ymax, y)
            mx += x
            my += y
            rho = min(rho, rng[kq])
        if math.hypot(xmax - xmin, ymax - ymin) > max_extent:
            s = s_next
            continue
        mx /= count
        my /= count
        # radius from the subtended angle: r = rho sin(a) / (1 - sin(a))
        ax = pts[keep[q0], 0] - sx
        ay = pts[keep[q0], 1] - sy
        bx = pts[keep[q1], 0] - sx
        by = pts[keep[q1], 1] - sy
        span = abs(math.atan2(ax * by - ay * bx, ax * bx + ay * by))
        sa = math.sin(min(0.5 * (span + inc), 0.5 * math.pi))
        r = rho * sa / (1.0 - sa) if sa < 0.999 else max_size
        r = min(max(r, min_size), max_size)
        # centroid pushed pi/4 r away from the sensor, then a fixed-radius least-squares fit
        ux = mx - sx
        uy = my - sy
        un = math.hypot(ux, uy)
        if un > 0:
            ux /= un
            uy /= un
        c0x = mx + 0.25 * math.pi * r * ux
        c0y = my + 0.25 * math.pi * r * uy
        cx = c0x
        cy = c0y
        for _ in range(2):
            a00 = 0.0
            a01 = 0.0
            a11 = 0.0
            g0 = 0.0
            g1 = 0.0
            for q in range(s, e + 1):
                kq = keep[(start + q) % n]
                dx = pts[kq, 0] - cx
                dy = pts[kq, 1] - cy
                dn = math.sqrt(dx * dx + dy * dy)
                if dn < 1e-9:
                    continue
                jx = -dx / dn
                jy = -dy / dn
                rr = dn - r
                a00 += jx * jx
                a01 += jx * jy
                a11 += jy * jy
                g0 += jx * rr
                g1 += jy * rr
            det = a00 * a11 - a01 * a01
            if det <= 1e-9 * (a00 + a11) ** 2:
                break
            cx -= (a11 * g0 - a01 * g1) / det
            cy -= (a00 * g1 - a01 * g0) / det
        if not (math.hypot(cx - c0x, cy - c0y) <= 2.0 * r):  # diverged (or NaN): the start
            cx = c0x
            cy = c0y
        out[d, 0] = cx
        out[d, 1] = cy
        out[d, 2] = r
        partial = _hidden_side(pts, beam, has_beams, full_turn, n_beams, max_gap, sx, sy,
                               keep[q0], -1, rng[q0]) or \
            _hidden_side(pts, beam, has_beams, full_turn, n_beams, max_gap, sx, sy, keep[q1],
                         1, rng[q1])
        out[d, 3] = 1.0 if partial else 0.0
        d += 1
        s = s_next
    return out[:d]


def detect_clusters(points: FloatArray, sensor_xy: FloatArray, config: TrackerConfig,
                    known_grid: OccupancyGrid | None = None,
                    beam_index: NDArray[np.integer] | None = None) -> Detections:
    """Disc detections in one scan: centres, radii and which ones may be partial.

    Steps 1 to 4 of the module docstring: known-map points dropped, consecutive-point
    segmentation, wall-sized and too small or large clusters dropped, a circle per cluster.

    Args:
        points: ``(M, 2)`` hit points in the world frame, in beam order. Non-finite rows are
            ignored.
        sensor_xy: ``(2,)`` sensor position in the world frame.
        config: the detector's settings.
        known_grid: the static map the robot knows, or None to keep every point.
        beam_index: ``(M,)`` beam number of each point, increasing, for scans that leave out
            beams without a return; without it the points are beams ``0 .. M - 1``.

    Raises:
        ValueError: ``points``, ``sensor_xy`` or ``beam_index`` of the wrong shape.
    """
    pts = np.ascontiguousarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        if pts.size == 0:
            pts = np.zeros((0, 2))
        else:
            raise ValueError(f"points must have shape (M, 2), got {pts.shape}")
    s = np.asarray(sensor_xy, dtype=np.float64).reshape(-1)
    if s.shape != (2,):
        raise ValueError(f"sensor_xy must have 2 values, got {s.size}")
    if beam_index is None:
        beams = _NO_BEAMS
    else:
        beams = np.ascontiguousarray(beam_index, dtype=np.int64).reshape(-1)
        if beams.shape[0] != pts.shape[0]:
            raise ValueError(f"beam_index has {beams.shape[0]} entries for {pts.shape[0]} "
                             "points")
    if known_grid is None:
        values, ox, oy, res, tol = _NO_FIELD, 0.0, 0.0, 1.0, 0.0
    else:
        values = known_grid.distance.values
        ox, oy = known_grid.origin_xy_m
        res = known_grid.resolution_m
        tol = config.static_tol_cells * res
    c = config
    out = _detect_kernel(pts, beams, float(s[0]), float(s[1]), c.n_beams, bool(c.full_turn),
                         c.angle_increment_rad, c.break_m, c.break_range_k, c.max_beam_gap,
                         values, ox, oy, res, tol, c.min_points, c.max_points,
                         c.max_extent_m, c.min_size_m, c.max_size_m)
    return Detections(out[:, :2], out[:, 2], out[:, 3] > 0.5)


# ---------------------------------------------------------------------------------------------
# Tracks
# ---------------------------------------------------------------------------------------------

def tracks_to_obstacles(state: FloatArray, size: FloatArray, ids: NDArray[np.integer],
                        min_speed_mps: float = 0.0) -> ObstacleState:
    """Discs ``ObstacleState`` of filter states ``(K, 4)`` ``(x, y, vx, vy)``.

    Velocities slower than ``min_speed_mps`` are reported as zero; ``index`` is ``ids``.
    """
    x = np.asarray(state, dtype=np.float64).reshape(-1, 4)
    vel = x[:, 2:].copy()
    if min_speed_mps > 0 and len(vel):
        slow = vel[:, 0] * vel[:, 0] + vel[:, 1] * vel[:, 1] < min_speed_mps * min_speed_mps
        vel[slow] = 0.0
    return ObstacleState(x[:, :2].copy(), vel, np.asarray(size, dtype=np.float64).copy(),
                         np.zeros(len(x), dtype=bool), np.asarray(ids, dtype=np.int64).copy())


class Tracker:
    """Multi-target tracker of moving obstacles in lidar scans (see the module docstring).

    Args:
        config: detector and tracker settings.
        dt_hint: the nominal scan period (s): the motion model's matrices are kept for it,
            and ``max_coast_s`` must be at least one period.

    Raises:
        ConfigError: ``dt_hint`` not positive and finite, or ``max_coast_s`` under it.
    """

    def __init__(self, config: TrackerConfig | None = None, dt_hint: float = 0.1) -> None:
        self.config = config if config is not None else TrackerConfig()
        if isinstance(dt_hint, bool) or not isinstance(dt_hint, int | float | np.number):
            raise ConfigError(f"dt_hint must be a number, got {dt_hint!r}", _WHERE, "dt_hint")
        validate_values({"dt_hint": dt_hint}, _WHERE, positive=("dt_hint",))
        if self.config.max_coast_s < dt_hint:
            raise ConfigError(f"max_coast_s ({self.config.max_coast_s}) is shorter than "
                              f"dt_hint ({dt_hint})", _WHERE, "max_coast_s")
        self.dt_hint = float(dt_hint)
        self._r2 = self.config.meas_std_m ** 2
        self._r = self._r2 * np.eye(2)
        self._r_partial = self.config.partial_std_m ** 2 * np.eye(2)
        self._model_hint = self._model(self.dt_hint)
        # IMM: two models (cruising, manoeuvring) with the Markov chain's transition matrix
        self._imm = self.config.manoeuvre_accel_std_mps2 > 0
        sw = self.config.manoeuvre_switch_prob
        self._switch = np.array([[1.0 - sw, sw], [sw, 1.0 - sw]])
        self._q_scale = np.array([1.0, (self.config.manoeuvre_accel_std_mps2
                                        / max(self.config.accel_std_mps2, 1e-12)) ** 2])
        self.reset()

    def reset(self) -> None:
        """Forget every track; ids start again from 0."""
        self._t: float | None = None
        self._next_id = 0
        self._x = np.zeros((0, 4))
        self._p = np.zeros((0, 4, 4))
        self._id = np.zeros(0, dtype=np.int64)
        self._size = np.zeros(0)
        self._hits = np.zeros(0, dtype=np.int64)
        self._age = np.zeros(0, dtype=np.int64)
        self._confirmed = np.zeros(0, dtype=bool)
        self._last = np.zeros(0)
        # IMM: each model's state and covariance, and the mode probabilities (T, 2)
        self._xm = np.zeros((0, 2, 4))
        self._pm = np.zeros((0, 2, 4, 4))
        self._mu = np.zeros((0, 2))

    # -- state views ---------------------------------------------------------------------------
    @property
    def live_ids(self) -> IntArray:
        """Ids of every live track, tentative ones included."""
        return self._id.copy()

    @property
    def confirmed_ids(self) -> IntArray:
        """Ids of the confirmed tracks."""
        return self._id[self._confirmed]

    # -- the cycle -----------------------------------------------------------------------------
    def _model(self, dt: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``(F^T, (F kron F)^T, vec Q)`` of the constant-velocity model over ``dt``.

        ``Q`` is ``sigma_a^2 G G^T`` per axis with ``G = (dt^2 / 2, dt)``: white acceleration,
        constant over the interval.
        """
        f = np.eye(4)
        f[0, 2] = f[1, 3] = dt
        g = np.array([0.5 * dt * dt, dt])
        blk = self.config.accel_std_mps2 ** 2 * np.outer(g, g)
        q = np.zeros((4, 4))
        q[np.ix_([0, 2], [0, 2])] = blk
        q[np.ix_([1, 3], [1, 3])] = blk
        ff = np.ascontiguousarray(np.kron(f, f).T, dtype=np.float64)
        return f.T.copy(), ff, q.reshape(16)

    def update(self, t: float, points: FloatArray, sensor_xy: FloatArray,
               known_grid: OccupancyGrid | None = None,
               beam_index: NDArray[np.integer] | None = None) -> Tracks:
        """Detect obstacles in one scan, update the tracks, and report the confirmed ones.

        Args:
            t: the scan's time (s), not before the previous scan's.
            points: ``(M, 2)`` hit points in the world frame, in beam order.
            sensor_xy: ``(2,)`` sensor position in the world frame.
            known_grid: the static map the robot knows; points on it are dropped.
            beam_index: ``(M,)`` beam number of each point (see :func:`detect_clusters`).

        Raises:
            ValueError: ``t`` not finite or earlier than the previous scan, or inputs of the
                wrong shape.
        """
        t = float(t)
        if not math.isfinite(t):
            raise ValueError(f"t must be finite, got {t}")
        if self._t is not None and t < self._t:
            raise ValueError(f"t ({t}) is before the previous scan ({self._t})")
        cfg = self.config
        z, radius, partial = detect_clusters(points, sensor_xy, cfg, known_grid, beam_index)
        dt = 0.0 if self._t is None else t - self._t
        self._t = t
        n_t = len(self._id)
        births: NDArray[np.bool_] | None = None
        if n_t:
            self._predict(dt)
            if len(z):
                births = self._associate_correct(z, radius, partial, t)
            self._lifecycle(t)
        births = ~partial if births is None else births & ~partial
        if births.any():
            self._birth(z[births], radius[births], t)
        conf = self._confirmed
        if conf.all():  # the usual case: no masking (tracks_to_obstacles copies)
            obstacles = tracks_to_obstacles(self._x, self._size, self._id, cfg.min_speed_mps)
            cov = self._p.copy()
        else:
            obstacles = tracks_to_obstacles(self._x[conf], self._size[conf], self._id[conf],
                                            cfg.min_speed_mps)
            cov = self._p[conf]
        return Tracks(t, obstacles, cov, obstacles.index, z)

    def _predict(self, dt: float) -> None:
        """Constant-velocity prediction of every track over ``dt``: ``F x``, ``F P F^T + Q``.

        ``F P F^T`` of all ``(T, 4, 4)`` covariances is one ``(T, 16) @ (16, 16)`` product of
        their flattened views with ``(F kron F)^T`` (``vec(F P F^T) = (F kron F) vec(P)``).
        """
        if abs(dt - self.dt_hint) < 1e-12:
            ft, ff, q = self._model_hint
        else:
            ft, ff, q = self._model(dt)
        n = len(self._x)
        if not self._imm:
            self._x = self._x @ ft
            self._p = (self._p.reshape(n, 16) @ ff + q).reshape(n, 4, 4)
            return
        # IMM mixing (c_j = sum_i mu_i pi_ij; each model j starts from the mu_i pi_ij / c_j
        # weighted mean of the models and their covariances with the spread), then each
        # model's prediction, F P F^T + its Q, as above on the (T * 2) batch
        x0, p0, self._mu = _imm_mix(self._mu, self._xm, self._pm, self._switch)
        self._xm = x0 @ ft
        self._pm = (p0.reshape(2 * n, 16) @ ff
                    + q[None, :] * np.tile(self._q_scale, n)[:, None]).reshape(n, 2, 4, 4)
        self._x, self._p = _imm_combine(self._mu, self._xm, self._pm)

    def _associate_correct(self, z: FloatArray, radius: FloatArray,
                           partial: NDArray[np.bool_], t: float) -> NDArray[np.bool_]:
        """Assign detections to tracks and update those tracks; which detections fall in no gate.

        A detection that fell in a gate but lost the assignment is taken for a second return
        of that obstacle, not a new one. Partial detections update the state, not the size.
        """
        x, p = self._x, self._p
        s = p[:, :2, :2] + self._r
        inv_det = 1.0 / (s[:, 0, 0] * s[:, 1, 1] - s[:, 0, 1] * s[:, 1, 0])
        sinv = s[:, ::-1, ::-1] * (_ADJUGATE_SIGN * inv_det[:, None, None])  # (T, 2, 2)
        nu = z[None, :, :] - x[:, None, :2]  # innovations, (T, D, 2)
        w = nu @ sinv
        d2 = w[:, :, 0] * nu[:, :, 0] + w[:, :, 1] * nu[:, :, 1]  # Mahalanobis^2, (T, D)
        gated = d2 <= self.config.gate_chi2
        ti, di = np.nonzero(gated)
        births = np.ones(len(z), dtype=bool)
        births[di] = False
        if len(ti) == 0:
            return births
        n_t = len(x)
        if np.bincount(ti, minlength=n_t).max() > 1 or \
                np.bincount(di, minlength=len(z)).max() > 1:  # conflicts: assignment
            rows = np.unique(ti)
            cols = np.unique(di)
            ok = gated[np.ix_(rows, cols)]
            # negative log-likelihood: d2 + ln det S (ln det S = -ln inv_det)
            cost = np.where(ok, d2[np.ix_(rows, cols)] - np.log(inv_det[rows])[:, None], _BIG)
            ri, ci = linear_sum_assignment(cost)
            keep = ok[ri, ci]
            ti, di = rows[ri[keep]], cols[ci[keep]]
        # Kalman update of the assigned tracks, K = P H^T S^-1: x += K nu, P -= K H P. Every
        # track goes through it, with a zero gain where none was assigned.
        assigned = np.zeros(n_t, dtype=bool)
        assigned[ti] = True
        if self._imm:  # each model's own S, partial fits' noise included (_imm_update)
            self._update_models(z, ti, di, assigned, partial)
        else:
            loose = partial[di]
            if loose.any():  # partial fits: S again with their looser measurement noise
                tp = ti[loose]
                s[tp] += self._r_partial - self._r
                inv_det[tp] = 1.0 / (s[tp, 0, 0] * s[tp, 1, 1] - s[tp, 0, 1] * s[tp, 1, 0])
                sinv[tp] = s[tp, ::-1, ::-1] * (_ADJUGATE_SIGN * inv_det[tp, None, None])
            innov = np.zeros((n_t, 2))
            innov[ti] = nu[ti, di]
            _kalman_update(x, p, innov, sinv, assigned)
        whole = ~partial[di]
        ts = ti[whole]
        self._size[ts] += self.config.size_alpha * (radius[di[whole]] - self._size[ts])
        self._hits[ti] += 1
        self._last[ti] = t
        return births

    def _update_models(self, z: FloatArray, ti: IntArray, di: IntArray,
                       assigned: NDArray[np.bool_], partial: NDArray[np.bool_]) -> None:
        """The IMM's update of the assigned tracks (unassigned ones keep their prediction).

        Each model is updated with the detection, and the mode probabilities are re-weighted
        by each model's likelihood of it.
        """
        n = len(self._x)
        zt = np.zeros((n, 2))
        zt[ti] = z[di]
        r2 = np.full(n, self._r2)
        r2[ti[partial[di]]] = self.config.partial_std_m ** 2
        # a mode never below a thousandth of the chance of switching into it: neither model
        # is forgotten for good after a long run of the other
        _imm_update(self._xm, self._pm, self._mu, zt, assigned, r2, self._switch[0, 1] * 1e-3)
        self._x, self._p = _imm_combine(self._mu, self._xm, self._pm)

    def _lifecycle(self, t: float) -> None:
        """Ages, confirmations and deaths after a cycle's updates."""
        cfg = self.config
        self._age += 1
        confirmed = self._confirmed
        dead = (t - self._last) > cfg.max_coast_s + 1e-9
        if not confirmed.all():
            hits = self._hits
            confirmed |= hits >= cfg.confirm_hits
            dead |= ~confirmed & (hits + (cfg.confirm_window - self._age) < cfg.confirm_hits)
        if dead.any():
            live = ~dead
            self._x = self._x[live]
            self._p = self._p[live]
            self._id = self._id[live]
            self._size = self._size[live]
            self._hits = self._hits[live]
            self._age = self._age[live]
            self._confirmed = self._confirmed[live]
            self._last = self._last[live]
            if self._imm:
                self._xm = self._xm[live]
                self._pm = self._pm[live]
                self._mu = self._mu[live]

    def _birth(self, z: FloatArray, radius: FloatArray, t: float) -> None:
        """Tentative tracks at ``z`` (confirmed at once when ``confirm_hits`` is 1)."""
        cfg = self.config
        n = len(z)
        x = np.zeros((n, 4))
        x[:, :2] = z
        p = np.zeros((n, 4, 4))
        p[:, 0, 0] = p[:, 1, 1] = self._r2
        p[:, 2, 2] = p[:, 3, 3] = cfg.init_speed_std_mps ** 2
        ids = np.arange(self._next_id, self._next_id + n, dtype=np.int64)
        self._next_id += n
        self._x = np.concatenate([self._x, x])
        self._p = np.concatenate([self._p, p])
        self._id = np.concatenate([self._id, ids])
        self._size = np.concatenate([self._size, radius])
        self._hits = np.concatenate([self._hits, np.ones(n, dtype=np.int64)])
        self._age = np.concatenate([self._age, np.ones(n, dtype=np.int64)])
        self._confirmed = np.concatenate([self._confirmed,
                                          np.full(n, cfg.confirm_hits <= 1)])
        self._last = np.concatenate([self._last, np.full(n, t)])
        if self._imm:
            self._xm = np.concatenate([self._xm, np.repeat(x[:, None], 2, axis=1)])
            self._pm = np.concatenate([self._pm, np.repeat(p[:, None], 2, axis=1)])
            # a new track's velocity is unknown: both models equally likely
            self._mu = np.concatenate([self._mu, np.full((n, 2), 0.5)])


@numba.njit(cache=True)
def _imm_mix(mu: FloatArray, xm: FloatArray, pm: FloatArray, switch: FloatArray
             ) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The IMM's mixing over ``(T, 2)`` models.

    Returns each model's starting state and covariance, and the predicted mode probabilities
    ``c``. A compiled loop: numpy's einsum over these small axes took most of a tracking cycle.
    """
    n = mu.shape[0]
    m = mu.shape[1]
    x0 = np.zeros((n, m, 4))
    p0 = np.zeros((n, m, 4, 4))
    c = np.zeros((n, m))
    for t in range(n):
        for j in range(m):
            cj = 0.0
            for i in range(m):
                cj += mu[t, i] * switch[i, j]
            c[t, j] = cj
            for i in range(m):
                w = mu[t, i] * switch[i, j] / cj
                for a in range(4):
                    x0[t, j, a] += w * xm[t, i, a]
            for i in range(m):
                w = mu[t, i] * switch[i, j] / cj
                for a in range(4):
                    da = xm[t, i, a] - x0[t, j, a]
                    for b in range(4):
                        p0[t, j, a, b] += w * (pm[t, i, a, b] + da * (xm[t, i, b] - x0[t, j, b]))
    return x0, p0, c


@numba.njit(cache=True)
def _imm_combine(mu: FloatArray, xm: FloatArray, pm: FloatArray
                 ) -> tuple[FloatArray, FloatArray]:
    """The IMM's combined estimate: the mode-weighted mean and covariance (with the spread)."""
    n = mu.shape[0]
    m = mu.shape[1]
    x = np.zeros((n, 4))
    p = np.zeros((n, 4, 4))
    for t in range(n):
        for j in range(m):
            for a in range(4):
                x[t, a] += mu[t, j] * xm[t, j, a]
        for j in range(m):
            for a in range(4):
                da = xm[t, j, a] - x[t, a]
                for b in range(4):
                    p[t, a, b] += mu[t, j] * (pm[t, j, a, b] + da * (xm[t, j, b] - x[t, b]))
    return x, p


@numba.njit(cache=True)
def _imm_update(xm: FloatArray, pm: FloatArray, mu: FloatArray, z: FloatArray,
                assigned: NDArray[np.bool_], r2: FloatArray, floor: float) -> None:
    """The IMM's update in place, of every model of each assigned track.

    Each with its detection ``z`` (isotropic noise ``r2``; :func:`_kalman_update`'s update,
    per model); the mode probabilities re-weighted by each model's Gaussian likelihood of it,
    floored at ``floor`` and normalised.
    """
    n = mu.shape[0]
    m = mu.shape[1]
    for t in range(n):
        if not assigned[t]:
            continue
        total = 0.0
        for j in range(m):
            s00 = pm[t, j, 0, 0] + r2[t]
            s01 = pm[t, j, 0, 1]
            s10 = pm[t, j, 1, 0]
            s11 = pm[t, j, 1, 1] + r2[t]
            det = s00 * s11 - s01 * s10
            i00, i01, i10, i11 = s11 / det, -s01 / det, -s10 / det, s00 / det
            n0 = z[t, 0] - xm[t, j, 0]
            n1 = z[t, 1] - xm[t, j, 1]
            d2 = n0 * (i00 * n0 + i01 * n1) + n1 * (i10 * n0 + i11 * n1)
            like = math.exp(-0.5 * d2) / math.sqrt(det)
            gain = np.empty((4, 2))
            for a in range(4):
                gain[a, 0] = pm[t, j, a, 0] * i00 + pm[t, j, a, 1] * i10
                gain[a, 1] = pm[t, j, a, 0] * i01 + pm[t, j, a, 1] * i11
            for a in range(4):
                xm[t, j, a] += gain[a, 0] * n0 + gain[a, 1] * n1
            upd = np.empty((4, 4))
            for a in range(4):
                for b in range(4):
                    upd[a, b] = pm[t, j, a, b] - (gain[a, 0] * pm[t, j, 0, b]
                                                  + gain[a, 1] * pm[t, j, 1, b])
            for a in range(4):
                for b in range(4):
                    pm[t, j, a, b] = 0.5 * (upd[a, b] + upd[b, a])
            mu[t, j] *= like
            total += mu[t, j]
        if total > 0.0:
            norm = 0.0
            for j in range(m):
                mu[t, j] = max(mu[t, j] / total, floor)
                norm += mu[t, j]
            for j in range(m):
                mu[t, j] /= norm
        else:  # a detection far beyond every model (underflow): both equally likely
            for j in range(m):
                mu[t, j] = 1.0 / m


def _kalman_update(x: FloatArray, p: FloatArray, innov: FloatArray, sinv: FloatArray,
                   on: NDArray[np.bool_]) -> None:
    """Kalman update in place of ``(N, 4)`` states ``x`` and covariances ``p``.

    With position innovations ``innov`` ``(N, 2)`` and inverse innovation covariances
    ``sinv``; rows where ``on`` is False are left as they are (a zero gain).
    ``K = P H^T S^-1``, ``x += K nu``, ``P -= K H P``.
    """
    gain = p[:, :, :2] @ sinv
    gain *= on[:, None, None]
    x += (gain @ innov[:, :, None])[:, :, 0]
    p -= gain @ p[:, :2, :]
    p += p.transpose(0, 2, 1)  # symmetric against rounding (numpy buffers the overlap)
    p *= 0.5


# ---------------------------------------------------------------------------------------------
# Evaluation
# ---------------------------------------------------------------------------------------------

def match_tracks(tracks: ObstacleState, truth: ObstacleState, gate_m: float) -> TrackMatch:
    """Match tracks to true obstacles and score them (track RMSE, missed and false tracks).

    Pairs are the assignment of least total centre distance
    (:func:`scipy.optimize.linear_sum_assignment`) among pairs closer than ``gate_m``.

    Args:
        tracks: the tracker's obstacles.
        truth: the true obstacles at the same instant.
        gate_m: the largest centre distance of a matched pair (m).

    Returns:
        ``(pos_rmse, vel_rmse, missed, false)``; the RMSEs are NaN when nothing matched.
    """
    pa = np.asarray(tracks.position, dtype=np.float64).reshape(-1, 2)
    pb = np.asarray(truth.position, dtype=np.float64).reshape(-1, 2)
    if len(pa) == 0 or len(pb) == 0:
        return TrackMatch(math.nan, math.nan, len(pb), len(pa))
    dist = np.hypot(pa[:, None, 0] - pb[None, :, 0], pa[:, None, 1] - pb[None, :, 1])
    ok = dist <= gate_m
    ri, ci = linear_sum_assignment(np.where(ok, dist, _BIG))
    keep = ok[ri, ci]
    ri, ci = ri[keep], ci[keep]
    n = len(ri)
    if n == 0:
        return TrackMatch(math.nan, math.nan, len(pb), len(pa))
    dp = pa[ri] - pb[ci]
    dv = (np.asarray(tracks.velocity, dtype=np.float64).reshape(-1, 2)[ri]
          - np.asarray(truth.velocity, dtype=np.float64).reshape(-1, 2)[ci])
    pos = math.sqrt(float(np.mean(np.sum(dp * dp, axis=1))))
    vel = math.sqrt(float(np.mean(np.sum(dv * dv, axis=1))))
    return TrackMatch(pos, vel, len(pb) - n, len(pa) - n)
