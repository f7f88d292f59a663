"""Global path following: the A* path, its key sub-goals, switching, replanning, rejoining.

Shared by ``astar-dwa`` and ``fuzzy-dwa``. The route is planned once per episode on the known
map inflated by the footprint (plus a margin when that still leaves a path), and again whenever
newly sensed static obstacles block the part of the path still ahead of the robot.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numba
import numpy as np
from numpy.typing import NDArray

from fuzzydwa.errors import ScenarioError
from fuzzydwa.planning.route.astar import SearchWorkspace, WorldPath, plan_path
from fuzzydwa.planning.route.subgoals import PathTracker, key_subgoals
from fuzzydwa.world.grid import DistanceField, OccupancyGrid, bilinear_at

__all__ = ["RouteFollower", "FollowerConfig"]

FloatArray = NDArray[np.float64]
log = logging.getLogger(__name__)


DETOUR_AHEAD_M = 5.0
"""How much of the route ahead (m) :meth:`RouteFollower.detour` looks at: a detour is sought
only when the route crosses the cells to avoid within this distance."""


@dataclass(frozen=True)
class FollowerConfig:
    """How the route is planned and followed.

    Attributes:
        subgoal_radius_m: R2: move on to the next key sub-goal within this distance (m).
        inflation_margin_m: extra inflation beyond the footprint radius for A*, dropped when
            it closes every route (m).
        rejoin: enable position adjustment (return to the global path after an avoidance).
        rejoin_threshold_m: lateral offset from the path beyond which the robot aims back at
            the path instead of at the sub-goal (m).
        lookahead_m: how far ahead of its projection on the path the robot aims when rejoining
            (m).
        replan: replan when new static obstacles block the path ahead.
        line_of_sight: aim only at points the footprint can reach in a straight line. When
            the straight segment from the robot to its target (sub-goal or rejoin point) would
            cross an obstacle, the robot aims at the farthest point of the path before that
            target that it can see; see :meth:`RouteFollower.target`.
        sight_step_m: spacing of the path points tried for line of sight (m).
    """

    subgoal_radius_m: float = 1.5
    inflation_margin_m: float = 0.15
    rejoin: bool = False
    rejoin_threshold_m: float = 0.3
    lookahead_m: float = 2.0
    replan: bool = True
    line_of_sight: bool = True
    sight_step_m: float = 0.25


class RouteFollower:
    """Holds the global path, the key sub-goals and the index of the current one."""

    def __init__(self, config: FollowerConfig, radius_m: float, margin_m: float = 0.0) -> None:
        self.config = config
        self.radius_m = radius_m
        self.margin_m = float(margin_m)
        self.inflation_m = radius_m
        self.path: FloatArray | None = None
        self.subgoals: FloatArray | None = None
        self.replans = 0
        self._tracker: PathTracker | None = None
        # the sub-goals and their arc lengths along the path, as floats (the per-cycle advance)
        self._sub_xy: list[tuple[float, float]] = []
        self._sub_s: list[float] = []
        self._index = 0
        self._s_last = 0.0
        self._map_version = -1
        self._goal: tuple[float, float] = (0.0, 0.0)
        self._grid: OccupancyGrid | None = None
        self._search = SearchWorkspace()  # A* work arrays, reused by every (re)plan

    # -- planning ---------------------------------------------------------------------------
    @property
    def index(self) -> int:
        """The index of the current key sub-goal (the one :meth:`target` heads for)."""
        return self._index

    @property
    def goal_xy(self) -> tuple[float, float]:
        """The goal of the route (that of the episode, after :meth:`start`)."""
        return self._goal

    def inflations(self) -> list[float]:
        """A* inflations tried in turn, widest first (m).

        Radius + the route margin; radius + the robot's safety margin and + half of it (when
        the route margin closes every way); the radius; half the radius (a start or goal
        near a wall).
        """
        r = self.radius_m
        m = self.margin_m
        out = [r + self.config.inflation_margin_m, r + m, r + 0.5 * m, r, 0.5 * r]
        return sorted({round(x, 9) for x in out if x > 0}, reverse=True)

    def _plan(self, grid: OccupancyGrid, start: tuple[float, float]) -> WorldPath:
        result: WorldPath | None = None
        for inflate in self.inflations():
            result = plan_path(grid, start, self._goal, inflate_m=inflate, workspace=self._search)
            if result.found:
                self.inflation_m = inflate
                return result
        assert result is not None
        return result

    def _set_path(self, path: WorldPath, grid: OccupancyGrid, *, inflated: bool = False,
                  clearance: DistanceField | None = None) -> None:
        pts = np.asarray(path.points, dtype=float)
        self.path = pts
        # Shortcuts between key sub-goals keep the clearance the path was planned with (at
        # least the footprint), so the local planner is not led along the walls. ``inflated``:
        # ``grid`` holds the cells the centre keeps out of already (a detour's).
        self.subgoals = key_subgoals(
            pts, grid, inflate_m=0.0 if inflated else max(self.inflation_m, self.radius_m),
            clearance_field=clearance)
        self._tracker = PathTracker(pts)
        self._sub_s = [float(self._tracker.project(p)[0]) for p in self.subgoals]
        self._sub_xy = [(x, y) for x, y in self.subgoals.tolist()]
        self._index = 0
        self._s_last = 0.0

    def start(self, grid: OccupancyGrid, start_xy: tuple[float, float],
              goal_xy: tuple[float, float]) -> None:
        """Plan the route of a new episode.

        Raises:
            ScenarioError: the goal is unreachable from the start on the known map.
        """
        self._goal = goal_xy
        self._grid = grid
        self.replans = 0
        path = self._plan(grid, start_xy)
        if not path.found:
            raise ScenarioError(f"goal {goal_xy} is unreachable from start {start_xy} on the "
                                f"known map ({path.status.value})", "global planner")
        self._set_path(path, grid)
        self._map_version = 0

    def update(self, grid: OccupancyGrid, map_version: int, xy: tuple[float, float]) -> bool:
        """Replan when the known map changed and now blocks the path ahead; True if replanned.

        If no route exists any more the old one is kept (the local planner still avoids what
        blocks it) and the event is logged.
        """
        self._grid = grid
        if map_version == self._map_version or not self.config.replan or self.path is None:
            self._map_version = map_version
            return False
        self._map_version = map_version
        assert self._tracker is not None
        s_now = self._tracker.project(np.asarray(xy))[0]
        ahead = self.path[self._tracker.arc_lengths >= s_now]
        if len(ahead) == 0 or float(grid.distance.lookup(ahead).min()) >= self.radius_m:
            return False
        path = self._plan(grid, xy)
        if not path.found:
            log.info("replanning failed (%s); keeping the old route", path.status.value)
            return False
        self._adopt(path, grid)
        return True

    def replan(self, grid: OccupancyGrid, xy: tuple[float, float], margin_m: float) -> bool:
        """Plan the route again from ``xy`` with A* inflated by radius + ``margin_m``.

        Used by the recovery layer when the robot is stuck: a wider inflation routes around a
        passage the robot cannot get through, a narrower one opens one the default closed.
        Returns whether a route was found (the old one is kept otherwise).
        """
        if self.path is None:
            return False
        inflate = self.radius_m + float(margin_m)
        path = plan_path(grid, xy, self._goal, inflate_m=inflate, workspace=self._search)
        if not path.found:
            return False
        self.inflation_m = inflate
        self._adopt(path, grid)
        return True

    def detour(self, grid: OccupancyGrid, xy: tuple[float, float], blocked: NDArray[np.bool_],
               max_ratio: float) -> bool:
        """Plan a route from ``xy`` whose robot centre keeps out of the ``blocked`` cells too.

        ``blocked`` ``(H, W)`` marks the cells the robot's centre should keep out of besides
        the known map grown by the route's inflation (where moving obstacles have been, grown
        by the footprint and a gap: :meth:`LaneMemory.blocked_cells
        <fuzzydwa.planning.parts.lanes.LaneMemory.blocked_cells>`). Nothing is sought when the
        route's next ``DETOUR_AHEAD_M`` keeps out of them. The new route is planned with the
        route's usual inflation (A* on the known map's inflated cells, cached, and
        ``blocked``: no distance transform) and taken only when it is at most ``max_ratio``
        times as long as what is left of the route in use, plus a metre; its key sub-goals
        are chosen on the same cells, so the shortcuts between them keep out of them too.
        Returns whether it was taken (the route in use is kept otherwise).
        """
        if self.path is None or self._tracker is None or not blocked.any():
            return False
        s_now = float(self._tracker.project(np.asarray(xy, dtype=float))[0])
        left = float(self._tracker.arc_lengths[-1]) - s_now
        ahead = self._tracker.point_at(np.arange(s_now, s_now + min(left, DETOUR_AHEAD_M),
                                                 0.5 * grid.resolution_m))
        cells = grid.world_to_cell(ahead)
        inside = grid.in_bounds(cells)
        if not blocked[cells[inside, 1], cells[inside, 0]].any():
            return False  # the route ahead keeps out of them: nothing to go round
        inflate = self.radius_m + self.config.inflation_margin_m
        centre = grid.with_occupied(grid.inflated(inflate).occupied | blocked)
        path = plan_path(centre, xy, self._goal, workspace=self._search)
        if not path.found or path.length_m > max_ratio * left + 1.0:
            return False
        self.inflation_m = inflate
        self._adopt(path, centre, inflated=True, clearance=grid.distance)
        return True

    def _adopt(self, path: WorldPath, grid: OccupancyGrid, *, inflated: bool = False,
               clearance: DistanceField | None = None) -> None:
        """Take a replanned route (and count it); see :meth:`_set_path` for the keywords."""
        self._set_path(path, grid, inflated=inflated, clearance=clearance)
        self.replans += 1

    # -- targets ----------------------------------------------------------------------------
    def _advance(self, px: float, py: float, s_now: float) -> tuple[float, float]:
        """Move on past every sub-goal reached (within R2) or passed along the path."""
        sub, sub_s = self._sub_xy, self._sub_s
        last = len(sub) - 1
        while self._index < last:
            gx, gy = sub[self._index]
            near = math.hypot(gx - px, gy - py) <= self.config.subgoal_radius_m
            if near or s_now >= sub_s[self._index]:
                self._index += 1
            else:
                break
        return sub[self._index]

    def target(self, xy: tuple[float, float]) -> tuple[float, float]:
        """Where to aim: the current key sub-goal, or, with position adjustment, the path.

        The current sub-goal moves on when the robot comes within R2 of it or passes it along
        the path. Position adjustment rule: when the robot is more than ``rejoin_threshold_m``
        from the global path (it left it to avoid an obstacle), it aims at the path point
        ``lookahead_m`` ahead of its projection on the path, capped at the current sub-goal's
        position along the path. So after an avoidance it converges back onto the path instead
        of cutting straight across to the next sub-goal. Near the final goal (within
        ``lookahead_m``) it aims at the goal itself.

        With ``line_of_sight``, a target the robot cannot reach in a straight line (the
        segment would pass closer to an obstacle than the footprint, see :meth:`_visible`) is
        replaced by the farthest path point before it that the robot can reach so; when none
        is (the robot is pressed against a wall beside the path) by the path point a step
        ahead of its projection. Sub-goals switch within R2, which in clutter (BARN) is often
        behind a wall from the robot; the heading critic would then pull the robot into it.
        """
        assert self._tracker is not None
        px, py = float(xy[0]), float(xy[1])
        # Search near the last projection: the robot moves at most v_max dt per cycle, but an
        # avoidance can take it sideways, so the window is generous; a robot far off it (more
        # than the window from every point in it) gets a full search.
        s_now, lateral, _ = self._tracker.project_between((px, py), self._s_last - 3.0,
                                                          self._s_last + 6.0)
        if lateral > 3.0:
            s_now, lateral, _ = self._tracker.project((px, py))
        self._s_last = s_now
        sg = self._advance(px, py, s_now)
        s_target = self._sub_s[self._index]
        out = sg
        rejoining = self.config.rejoin and lateral > self.config.rejoin_threshold_m
        final = self._index == len(self._sub_s) - 1
        if rejoining and not (final and math.hypot(sg[0] - px, sg[1] - py)
                              <= self.config.lookahead_m):
            s_target = min(s_now + self.config.lookahead_m, s_target)
            q = self._tracker.point_at(s_target)
            out = (float(q[0]), float(q[1]))
        if not self.config.line_of_sight or self._grid is None:
            return out
        return self._in_sight(px, py, out, s_now, s_target)

    def _in_sight(self, px: float, py: float, out: tuple[float, float], s_now: float,
                  s_target: float) -> tuple[float, float]:
        """``out`` if the robot sees it, else the farthest visible path point before it."""
        assert self._grid is not None
        field = self._grid.distance
        if _visible_one(field.values, field.origin_xy_m[0], field.origin_xy_m[1],
                        field.resolution_m, px, py, out[0], out[1], float(self.radius_m)):
            return out
        assert self._tracker is not None
        step = self.config.sight_step_m
        s_lo = min(s_now + step, s_target)
        ss = np.arange(s_target, s_lo - 1e-9, -step)
        if len(ss) == 0:
            ss = np.array([s_lo])
        pts = self._tracker.point_at(ss)
        ok = self._visible(np.array([px, py]), pts)
        q = pts[int(np.argmax(ok))] if ok.any() else self._tracker.point_at(s_lo)
        return (float(q[0]), float(q[1]))

    def _visible(self, p: FloatArray, targets: FloatArray) -> NDArray[np.bool_]:
        """``(k,)`` whether the footprint can move straight from ``p`` to each target.

        Sampled on the known map's distance field every half cell: the segment must keep the
        footprint radius, or the clearance of its own ends where that is less (a robot beside a
        wall, a path through a passage the route needed the narrow inflation for).
        """
        assert self._grid is not None
        field = self._grid.distance
        out = np.empty(len(targets), dtype=bool)
        _visible_kernel(field.values, field.origin_xy_m[0], field.origin_xy_m[1],
                        field.resolution_m, float(p[0]), float(p[1]),
                        np.ascontiguousarray(targets, dtype=np.float64), float(self.radius_m),
                        out)
        return out


@numba.njit(cache=True)
def _visible_one(values: FloatArray, ox: float, oy: float, res: float, px: float, py: float,
                 tx: float, ty: float, radius: float) -> bool:
    # _visible_kernel of one target
    targets = np.empty((1, 2))
    targets[0, 0] = tx
    targets[0, 1] = ty
    out = np.empty(1, dtype=np.bool_)
    _visible_kernel(values, ox, oy, res, px, py, targets, radius, out)
    return bool(out[0])


@numba.njit(cache=True)
def _visible_kernel(values: FloatArray, ox: float, oy: float, res: float, px: float,
                    py: float, targets: FloatArray, radius: float, out: NDArray[np.bool_]
                    ) -> None:
    # RouteFollower._visible: every segment sampled at the same n points (linspace over the
    # longest), each point's clearance at least min(its ends', radius) - 1e-6.
    k = targets.shape[0]
    longest = 0.0
    for i in range(k):
        longest = max(longest, math.hypot(targets[i, 0] - px, targets[i, 1] - py))
    n = max(int(math.ceil(longest / (0.5 * res))), 1) + 1
    step = 1.0 / (n - 1)
    for i in range(k):
        dx = targets[i, 0] - px
        dy = targets[i, 1] - py
        d0 = bilinear_at(values, ox, oy, res, px + 0.0 * dx, py + 0.0 * dy)
        d1 = bilinear_at(values, ox, oy, res, px + 1.0 * dx, py + 1.0 * dy)
        need = min(min(d0, d1), radius) - 1e-6
        ok = d0 >= need and d1 >= need
        j = 1
        while ok and j < n - 1:
            t = j * step
            if bilinear_at(values, ox, oy, res, px + t * dx, py + t * dy) < need:
                ok = False
            j += 1
        out[i] = ok
