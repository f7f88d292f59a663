"""Helpers of Nav2 MPPI's ``tools/utils.hpp``, on numpy arrays.

Trajectories are ``(B, T)`` arrays (``x``, ``y``, ``yaws``), a path is three ``(P,)`` arrays,
a control sequence is ``(T, 3)`` (columns ``vx``, ``vy``, ``wz``). Angles are radians.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["normalize_angles", "normalize_angle", "np_maximum", "np_minimum",
           "shortest_angular_distance", "pose_point_angle",
           "pose_point_angle_yaw", "find_closest_path_pt", "shift_columns_by_one_place",
           "normalize_yaws_between_points", "normalize_yaws_to_goal", "clamp_velocity_by_accel",
           "savitzky_golay_filter", "CostGrid", "find_path_costs", "find_furthest_reached_point",
           "path_yaws", "LETHAL", "INSCRIBED", "NO_INFORMATION", "VX", "VY", "WZ"]

FloatArray = NDArray[np.float64]

LETHAL = 254
"""``nav2_costmap_2d::LETHAL_OBSTACLE``."""
INSCRIBED = 253
"""``nav2_costmap_2d::INSCRIBED_INFLATED_OBSTACLE``."""
NO_INFORMATION = 255
"""``nav2_costmap_2d::NO_INFORMATION``."""

VX, VY, WZ = 0, 1, 2
"""Columns of a ``(T, 3)`` control sequence."""


def _normalize_angle_py(a: float) -> float:
    r = np.fmod(a + math.pi, 2.0 * math.pi)
    return r + math.pi if r < 0.0 else r - math.pi


normalize_angle = numba.njit(cache=True, inline="always")(_normalize_angle_py)
"""One angle to ``[-pi, pi)`` (compiled): :func:`normalize_angles`'s rule, for kernels."""
_normalize_angles = numba.vectorize(["float64(float64)"], cache=True)(_normalize_angle_py)


@numba.njit(cache=True, inline="always")
def np_maximum(a: float, b: float) -> float:
    """``np.maximum`` of two floats: ``a`` where ``a > b`` or ``a`` is NaN, else ``b``."""
    return a if a > b or a != a else b


@numba.njit(cache=True, inline="always")
def np_minimum(a: float, b: float) -> float:
    """``np.minimum`` of two floats: ``a`` where ``a < b`` or ``a`` is NaN, else ``b``."""
    return a if a < b or a != a else b


def normalize_angles(a: ArrayLike) -> FloatArray:
    """Angles to ``[-pi, pi)``.

    ``fmod(a + pi, 2 pi)``, shifted by ``+pi`` when negative, else ``-pi`` (element by element
    with :data:`normalize_angle`).
    """
    return np.asarray(_normalize_angles(np.asarray(a, dtype=np.float64)))


def shortest_angular_distance(a_from: ArrayLike, a_to: ArrayLike) -> FloatArray:
    """``normalize_angles(to - from)``."""
    return normalize_angles(np.asarray(a_to, dtype=np.float64) - np.asarray(a_from, np.float64))


def _norm(a: float) -> float:
    return float(normalize_angles(a))


def pose_point_angle(pose: tuple[float, float, float], px: float, py: float,
                     forward_preference: bool) -> float:
    """Angle between the pose's heading and the direction to the point (rad, >= 0).

    Without a forward preference the smaller of the angle to the heading and to the heading
    turned by pi.
    """
    yaw = math.atan2(py - pose[1], px - pose[0])
    ahead = abs(_norm(pose[2] - yaw))
    if forward_preference:
        return ahead
    return min(ahead, abs(_norm(_norm(pose[2] + math.pi) - yaw)))


def pose_point_angle_yaw(pose: tuple[float, float, float], px: float, py: float,
                         point_yaw: float) -> float:
    """As :func:`pose_point_angle`, with the point's own yaw.

    The direction to the point is reversed when it differs from the point's own yaw by more than
    pi/2 (a path that is followed backwards).
    """
    yaw = math.atan2(py - pose[1], px - pose[0])
    if abs(_norm(point_yaw - yaw)) > math.pi / 2:
        yaw = _norm(yaw + math.pi)
    return abs(_norm(pose[2] - yaw))


@numba.njit(cache=True)
def find_closest_path_pt(vec: FloatArray, dist: float, init: int = 0) -> int:
    """Index of the path point whose integrated distance ``vec`` is closest to ``dist``.

    Searching from ``init`` on (the first point past ``dist`` or the one before it).
    """
    distim1 = vec[init] if init != 0 else 0.0
    size = vec.shape[0]
    for i in range(init + 1, size):
        disti = vec[i]
        if disti > dist:
            if i > 0 and dist - distim1 < disti - dist:
                return i - 1
            return i
        distim1 = disti
    return size - 1


def shift_columns_by_one_place(e: NDArray[np.float64], direction: int) -> None:
    """Shift along the last axis by one place, in place.

    ``1`` right (the first column kept),
    ``-1`` left (the last column kept). A single value is left as it is.

    Raises:
        ValueError: ``direction`` is not 1 or -1.
    """
    if e.size == 1:
        return
    if abs(direction) != 1:
        raise ValueError("invalid direction, only 1 and -1 are valid values")
    if direction == 1:
        e[..., 1:] = e[..., :-1].copy()
    else:
        e[..., :-1] = e[..., 1:].copy()


def normalize_yaws_between_points(last_yaws: ArrayLike, yaw_between_points: ArrayLike
                                  ) -> FloatArray:
    """Each direction turned by pi where it is pi/2 or more away from ``last_yaws``."""
    ybp = np.asarray(yaw_between_points, dtype=np.float64)
    away = np.abs(shortest_angular_distance(last_yaws, ybp))
    return np.where(away < math.pi / 2, ybp, normalize_angles(ybp + math.pi))


def normalize_yaws_to_goal(goal_yaw: float, yaw_between_points: ArrayLike) -> FloatArray:
    """Each direction turned by pi where it is pi/2 or more away from ``goal_yaw``."""
    ybp = np.asarray(yaw_between_points, dtype=np.float64)
    away = np.abs(normalize_angles(ybp - goal_yaw))
    return np.where(away < math.pi / 2, ybp, normalize_angles(ybp + math.pi))


def clamp_velocity_by_accel(last: float, curr: float, min_delta: float, max_delta: float
                            ) -> float:
    """``curr`` within one step of acceleration of ``last`` (the bounds mirror when reversing)."""
    if last >= 0:
        return min(last + max_delta, max(curr, last + min_delta))
    return min(last - min_delta, max(curr, last - max_delta))


def _frozen(a: FloatArray) -> FloatArray:
    a.setflags(write=False)
    return a


# read-only constants: no module-level state a run could change (tests/test_state.py)
_SG: Mapping[int, FloatArray] = MappingProxyType({
    2: _frozen(np.array([-21.0, 14.0, 39.0, 54.0, 59.0, 54.0, 39.0, 14.0, -21.0]) / 231.0),
    1: _frozen(np.full(9, 1.0 / 9.0))})


def savitzky_golay_filter(sequence: FloatArray, history: FloatArray, order: int = 2,
                          shift: bool = True) -> None:
    """Nav2's 9-point Savitzky-Golay smoothing of a ``(T, 3)`` control sequence, in place.

    The window reaches four points back into ``history`` ``(4, 3)`` (the commands sent in the
    last four cycles, oldest first) and repeats the last point forward; the last entry is left
    as it is. A sequence of fewer than 21 steps is not smoothed. Afterwards ``history`` moves
    on by one, its newest row the command this cycle sends (row 1 with ``shift``, else row 0).
    ``order`` 2 is the quadratic filter, 1 a moving average.
    """
    n = sequence.shape[0] - 1
    if n < 20:
        return
    coef = _SG[order]
    init = sequence.copy()
    padded = np.concatenate([history, init[:n + 1], np.repeat(init[n:n + 1], 4, axis=0)])
    # point idx of the output sees padded[idx .. idx + 8] (4 back, itself, 4 ahead; past the
    # end the ahead points repeat initial[n])
    windows = np.lib.stride_tricks.sliding_window_view(padded[:n + 8], 9, axis=0)  # (n, 3, 9)
    sequence[:n] = windows @ coef
    history[:3] = history[1:].copy()
    history[3] = sequence[1 if shift else 0]


@dataclass(frozen=True)
class CostGrid:
    """A costmap.

    ``costs[iy, ix]`` uint8 (Nav2's values), the lower-left corner at
    ``origin_xy_m``, square cells of ``resolution_m``; ``track_unknown`` as the layered
    costmap's ``isTrackingUnknown``.
    """

    costs: NDArray[np.uint8]
    resolution_m: float
    origin_xy_m: tuple[float, float]
    track_unknown: bool = False


def find_path_costs(path_x: FloatArray, path_y: FloatArray, costmap: CostGrid
                    ) -> NDArray[np.bool_]:
    """``(P - 1,)`` whether each path point but the last is valid.

    Valid: on the map and neither
    lethal nor inscribed (unknown is valid only when the costmap tracks it).
    """
    n = max(len(path_x) - 1, 0)
    res = costmap.resolution_m
    ox, oy = costmap.origin_xy_m
    h, w = costmap.costs.shape
    fx = (np.asarray(path_x[:n], dtype=np.float64) - ox) / res
    fy = (np.asarray(path_y[:n], dtype=np.float64) - oy) / res
    inside = (fx >= 0) & (fy >= 0) & (fx < w) & (fy < h)
    ix = np.where(inside, fx, 0).astype(np.int64)
    iy = np.where(inside, fy, 0).astype(np.int64)
    cost = costmap.costs[iy, ix]
    valid = inside & (cost != LETHAL) & (cost != INSCRIBED)
    if not costmap.track_unknown:
        valid &= cost != NO_INFORMATION
    return np.asarray(valid)


@numba.njit(cache=True, fastmath={"reassoc", "nsz", "contract"})
def _arc_length_bound(tx: FloatArray, ty: FloatArray, r: int) -> float:
    # row r's arc length with sqrt for hypot, summed in any order: within a few ulps per
    # segment, and the rounding of this sum and of the exact one within about cols ulps, so
    # within 1e-9 of the exact length, relatively, for any row shorter than a million points
    # (the caller's margin)
    total = 0.0
    for c in range(1, tx.shape[1]):
        dx = tx[r, c] - tx[r, c - 1]
        dy = ty[r, c] - ty[r, c - 1]
        total += math.sqrt(dx * dx + dy * dy)
    return total


@numba.njit(cache=True)
def _furthest_kernel(path_x: FloatArray, path_y: FloatArray, tx: FloatArray, ty: FloatArray
                     ) -> int:
    n_cols = path_x.shape[0]
    rows, cols = tx.shape
    integrated = np.zeros(n_cols)
    for i in range(1, n_cols):
        integrated[i] = integrated[i - 1] + math.hypot(path_x[i] - path_x[i - 1],
                                                       path_y[i] - path_y[i - 1])
    max_idx = 0
    for r in range(rows):
        # a row whose arc length's bound from above reaches no further than the furthest
        # point so far cannot move it (its closest point is never past its reach)
        bound = _arc_length_bound(tx, ty, r) * (1.0 + 1e-9)
        if min(np.searchsorted(integrated, bound), n_cols - 1) <= max_idx:
            continue
        length = 0.0
        for c in range(1, cols):
            length += math.hypot(tx[r, c] - tx[r, c - 1], ty[r, c] - ty[r, c - 1])
        reach = np.searchsorted(integrated, length)  # lower_bound
        if reach > n_cols - 1:
            reach = n_cols - 1
        ex = tx[r, cols - 1]
        ey = ty[r, cols - 1]
        best = 0
        best_d = np.inf
        for k in range(reach + 1):
            d = (path_x[k] - ex) ** 2 + (path_y[k] - ey) ** 2
            if d < best_d:
                best_d = d
                best = k
        if best > max_idx:
            max_idx = best
        if max_idx == n_cols - 1:
            break
    return max_idx


def find_furthest_reached_point(path_x: FloatArray, path_y: FloatArray, traj_x: FloatArray,
                                traj_y: FloatArray) -> int:
    """The furthest path index any trajectory's end point is closest to.

    Each trajectory is searched only as far along the path as its own arc length reaches; 0 for an
    empty
    path or batch.
    """
    if len(path_x) == 0 or traj_x.size == 0:
        return 0
    return int(_furthest_kernel(np.ascontiguousarray(path_x, dtype=np.float64),
                                np.ascontiguousarray(path_y, dtype=np.float64),
                                np.ascontiguousarray(traj_x, dtype=np.float64),
                                np.ascontiguousarray(traj_y, dtype=np.float64)))


def path_yaws(xy: FloatArray) -> FloatArray:
    """``(P,)`` yaw of each point of a path ``(P, 2)``.

    Towards the next point (the last one
    keeps the yaw of its segment), as the orientations of a Nav2 global plan.
    """
    if len(xy) < 2:
        return np.zeros(len(xy))
    d = np.diff(xy, axis=0)
    yaw = np.arctan2(d[:, 1], d[:, 0])
    return np.append(yaw, yaw[-1])
