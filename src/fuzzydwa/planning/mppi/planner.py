"""The planner ``mppi``: Nav2's MPPI controller on our A* route, costmap and robot.

Per cycle:

* **global path**: the A* route of the ``route`` target policy (replanned when new obstacles
  block it, as fuzzy-dwa's), resampled every ``path_resolution_m`` (0.05 m, nav2_bringup's
  global costmap resolution) with each point's yaw towards the next;
* **path handler** (Nav2's ``FeasiblePathHandler``, ``prune_distance`` 2.0): the path point
  closest to the robot within half the local costmap's extent of the last one (the path behind
  it is dropped), and the path from there on up to ``prune_distance_m`` along it, inside the
  local costmap; its length is the critics' ``local_path_length``;
* **local costmap**: a rolling window around the robot, wide enough for the fastest rollout
  plus the inflation radius, at the map's resolution: the known map's occupied cells (outside
  the map: occupied) and the sensed moving obstacles where they are now (as Nav2's obstacle
  layer marks them), inflated as Nav2's inflation layer does
  (:func:`fuzzydwa.perception.costmap.inflation_costs`: 254 lethal, 253 within the robot's
  radius, ``252 exp(-cost_scaling_factor (d - radius))`` out to the inflation radius);
* **optimiser** (:class:`~fuzzydwa.planning.mppi.optimizer.Optimizer`) with the eight critics;
  when it fails the robot brakes (status ``no_admissible``) and the recovery layer, if any,
  takes over as Nav2's behaviour tree would.

Velocity and acceleration limits are the robot's (``vx_max = v_max_mps``,
``vx_min = v_min_mps``, ``wz_max = w_max_radps``, ``ax_max = -ax_min = a_v_mps2``,
``az_max = a_w_radps2``, and an omnidirectional robot's ``vy_max = vy_max_mps``,
``ay_max = -ay_min = a_vy_mps2``); the motion model is the robot model's (``diff-drive`` ->
``diff_drive``, ``ackermann`` -> ``ackermann`` with its minimum turning radius, ``omni`` ->
``omni``: ``vy`` sampled with ``vy_std`` 0.2, as nav2_bringup's file; its command is then
``(v, w, vy)``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import RobotConfig, WindowConfig, validate_values
from fuzzydwa.errors import PlannerError
from fuzzydwa.planning.core.base import Decision, Observation, PlanStatus, Problem, term_scores
from fuzzydwa.planning.core.parts import CRITICS, PLANNERS
from fuzzydwa.planning.core.window import brake_command
from fuzzydwa.planning.mppi import utils
from fuzzydwa.planning.mppi.critics import (
    NAV2_COST_SCALING_FACTOR,
    MppiCritic,
    inflation_radius_for,
    motion_model_for,
    robot_constraints,
)
from fuzzydwa.planning.mppi.optimizer import MppiSettings, Optimizer
from fuzzydwa.planning.mppi.utils import CostGrid
from fuzzydwa.planning.parts.targeting import TargetingRoute
from fuzzydwa.world.grid import OccupancyGrid

__all__ = ["MppiPlanner", "mppi_planner", "NAV2_CRITICS", "PathHandler", "local_costmap"]

FloatArray = NDArray[np.float64]

NAV2_CRITICS: tuple[Mapping[str, Any], ...] = (
    {"type": "mppi-constraint", "cost_power": 1, "cost_weight": 4.0},
    {"type": "mppi-cost", "cost_power": 1, "cost_weight": 3.81, "near_collision_cost": 253,
     "critical_cost": 300.0, "collision_cost": 1_000_000.0, "near_goal_distance": 1.0,
     "trajectory_point_step": 2},
    {"type": "mppi-goal", "cost_power": 1, "cost_weight": 5.0, "threshold_to_consider": 1.4},
    {"type": "mppi-goal-angle", "cost_power": 1, "cost_weight": 3.0,
     "threshold_to_consider": 0.5},
    {"type": "mppi-path-align", "cost_power": 1, "cost_weight": 14.0,
     "max_path_occupancy_ratio": 0.05, "trajectory_point_step": 4,
     "threshold_to_consider": 0.5, "offset_from_furthest": 20, "use_path_orientations": False},
    {"type": "mppi-path-follow", "cost_power": 1, "cost_weight": 5.0,
     "offset_from_furthest": 5, "threshold_to_consider": 1.4},
    {"type": "mppi-path-angle", "cost_power": 1, "cost_weight": 2.0, "offset_from_furthest": 4,
     "threshold_to_consider": 0.5, "max_angle_to_furthest": 1.0, "mode": 0},
    {"type": "mppi-prefer-forward", "cost_power": 1, "cost_weight": 5.0,
     "threshold_to_consider": 0.5},
)
"""The critics of nav2_bringup's ``nav2_params.yaml`` (``FollowPath``), in its order, with its
values (its GoalAngleCritic has no ``symmetric_yaw_tolerance``: false)."""


class PathHandler:
    """Nav2's ``FeasiblePathHandler`` on a global path ``(P, 2)`` with yaws ``(P,)``.

    Args:
        prune_distance_m: how much path ahead of the closest point is kept (m).
        search_distance_m: how far along the path from its start the closest point is looked
            for (m; Nav2: half the local costmap's extent).
    """

    def __init__(self, prune_distance_m: float, search_distance_m: float) -> None:
        self.prune = float(prune_distance_m)
        self.search = float(search_distance_m)
        self.set_plan(np.zeros((0, 2)), np.zeros(0))

    def set_plan(self, path: FloatArray, yaws: FloatArray) -> None:
        """A new global path: the search starts at its beginning."""
        self.path = np.asarray(path, dtype=np.float64)
        self.yaws = np.asarray(yaws, dtype=np.float64)
        self.start = 0
        seg = np.hypot(*np.diff(self.path, axis=0).T) if len(self.path) > 1 else np.zeros(0)
        self.cum = np.concatenate([[0.0], np.cumsum(seg)])

    def local_plan(self, xy: tuple[float, float], inside: Any = None
                   ) -> tuple[FloatArray, FloatArray]:
        """``(path (n, 2), yaws (n,))`` ahead of the robot; the path behind it is pruned."""
        p, cum, s0 = self.path, self.cum, self.start
        if len(p) == 0:
            return np.zeros((0, 2)), np.zeros(0)
        # first_after_integrated_distance from the start: poses within search distance
        hi = int(np.searchsorted(cum, cum[s0] + self.search, side="right"))
        hi = max(min(hi + 1, len(p)), s0 + 1)
        d = np.hypot(p[s0:hi, 0] - xy[0], p[s0:hi, 1] - xy[1])
        closest = s0 + int(np.argmin(d))
        if len(p) > 1 and closest == len(p) - 1:
            closest -= 1
        end = int(np.searchsorted(cum, cum[closest] + self.prune, side="right"))
        end = min(max(end, closest + 1), len(p))
        seg = p[closest:end]
        yaws = self.yaws[closest:end]
        if inside is not None and len(seg):
            ok = inside(seg)
            stop = int(np.argmin(ok)) if not ok.all() else len(seg)
            seg, yaws = seg[:stop], yaws[:stop]
        self.start = closest
        return seg, yaws


def resample_path(path: FloatArray, step_m: float) -> FloatArray:
    """``path`` ``(n, 2)`` with points every ``step_m`` along it (its ends kept)."""
    path = np.asarray(path, dtype=np.float64)
    if len(path) < 2:
        return path.copy()
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))])
    total = float(cum[-1])
    if total <= 0:
        return path[:1].copy()
    s = np.append(np.arange(0.0, total, step_m), total)
    return np.stack([np.interp(s, cum, path[:, 0]), np.interp(s, cum, path[:, 1])], axis=1)


def local_costmap(grid: OccupancyGrid, centre: tuple[float, float], half_extent_m: float,
                  obstacles: Any, robot: RobotConfig, inflation_radius_m: float,
                  cost_scaling_factor: float) -> CostGrid:
    """The rolling local costmap around ``centre``.

    The map's occupied cells (occupied outside the map) and the moving ``obstacles`` now, inflated
    for ``robot``.
    """
    from fuzzydwa.perception.costmap import inflation_costs
    res = grid.resolution_m
    ox, oy = grid.origin_xy_m
    n = int(math.ceil(half_extent_m / res))
    cx = int(math.floor((centre[0] - ox) / res))
    cy = int(math.floor((centre[1] - oy) / res))
    x0, y0 = cx - n, cy - n
    size = 2 * n + 1
    h, w = grid.occupied.shape
    occ = np.ones((size, size), dtype=bool)
    sx0, sy0 = max(x0, 0), max(y0, 0)
    sx1, sy1 = min(x0 + size, w), min(y0 + size, h)
    if sx1 > sx0 and sy1 > sy0:
        occ[sy0 - y0:sy1 - y0, sx0 - x0:sx1 - x0] = grid.occupied[sy0:sy1, sx0:sx1]
    origin = (ox + x0 * res, oy + y0 * res)
    if obstacles is not None and len(obstacles):
        cs = origin[0] + (np.arange(size) + 0.5) * res
        rs = origin[1] + (np.arange(size) + 0.5) * res
        for (px, py), r, sq in zip(obstacles.position, obstacles.size, obstacles.is_square,
                                   strict=True):
            ix = np.nonzero(np.abs(cs - px) <= r + 0.5 * res)[0]
            iy = np.nonzero(np.abs(rs - py) <= r + 0.5 * res)[0]
            if not len(ix) or not len(iy):
                continue
            if sq:
                occ[iy[0]:iy[-1] + 1, ix[0]:ix[-1] + 1] = True
            else:
                gx, gy = np.meshgrid(cs[ix], rs[iy])
                occ[iy[0]:iy[-1] + 1, ix[0]:ix[-1] + 1] |= np.hypot(gx - px, gy - py) <= r
    local = OccupancyGrid(occ, res, origin)
    costs = inflation_costs(local, float(robot.radius_m), float(inflation_radius_m),
                            float(cost_scaling_factor))
    return CostGrid(costs, res, origin)


class MppiPlanner(TargetingRoute):
    """Nav2's MPPI controller as a planner (see the module's docstring).

    Args:
        name: the planner's name in records.
        robot, window: configs (``window.dt_s`` is the control period).
        settings: the optimiser's settings.
        critics: the MPPI critics, in order.
        targeting: the target policy giving the global route (``route``).
        prune_distance_m: the path handler's ``prune_distance`` (m).
        path_resolution_m: spacing of the global path's points (m).
        inflation_radius_m: the inflation radius (m; None: 0.48 m beyond the robot's radius,
            nav2_bringup's 0.70 m for its 0.22 m robot).
        cost_scaling_factor: the inflation's decay rate (1/m; nav2_bringup's 3.0).
        motion_model: Nav2's motion model name (None: the robot model's).
    """

    def __init__(self, *, name: str, robot: RobotConfig, window: WindowConfig,
                 settings: MppiSettings, critics: Sequence[MppiCritic], targeting: Any,
                 prune_distance_m: float = 2.0, path_resolution_m: float = 0.05,
                 inflation_radius_m: float | None = None,
                 cost_scaling_factor: float = NAV2_COST_SCALING_FACTOR,
                 motion_model: str | None = None) -> None:
        validate_values({"prune_distance_m": prune_distance_m,
                         "path_resolution_m": path_resolution_m,
                         "cost_scaling_factor": cost_scaling_factor}, name,
                        positive=("prune_distance_m", "path_resolution_m"),
                        non_negative=("cost_scaling_factor",))
        self.name = name
        self.robot = robot
        self.window = window
        self.settings = settings
        self.critics = tuple(critics)
        names = [c.name for c in self.critics]
        if len(set(names)) != len(names):
            raise PlannerError(f"critic names must differ, got {names}", name)
        self.targeting = targeting
        self.constraints = robot_constraints(robot)
        self.model = motion_model_for(robot, self.constraints, settings.model_dt, motion_model)
        self.optimizer = Optimizer(settings, self.constraints, self.model, self.critics,
                                   window.dt_s)
        self.path_resolution_m = float(path_resolution_m)
        self.inflation_radius_m = (inflation_radius_for(robot) if inflation_radius_m is None
                                   else float(inflation_radius_m))
        if self.inflation_radius_m < 0:
            raise PlannerError(f"inflation_radius_m must be >= 0, got {inflation_radius_m}",
                               name)
        self.cost_scaling_factor = float(cost_scaling_factor)
        horizon = settings.time_steps * settings.model_dt
        reach = max(abs(robot.v_max_mps), abs(robot.v_min_mps)) * horizon
        self.half_extent_m = max(1.5, reach + self.inflation_radius_m + robot.radius_m)
        self.handler = PathHandler(prune_distance_m, self.half_extent_m)
        self.critic_names = tuple(names)
        self.term_names = self.critic_names
        self.weights = tuple(c.weight for c in self.critics)
        self._route: Any = None
        self._problem: Problem | None = None
        self.costmap: CostGrid | None = None

    # -- the planner contract -------------------------------------------------------------
    def reset(self, problem: Problem) -> None:
        """Start an episode: the route is planned, the critics and the optimiser reset."""
        self._problem = problem
        self.targeting.reset(problem)
        for c in self.critics:
            c.reset(problem)
        self.optimizer.reset()
        self._route = None

    def _path(self, obs: Observation) -> tuple[FloatArray, FloatArray]:
        route = self.targeting.global_path
        if route is None:
            route = np.array([obs.pose[:2], obs.goal_xy], dtype=float)
        if route is not self._route:
            self._route = route
            path = resample_path(route, self.path_resolution_m)
            self.handler.set_plan(path, utils.path_yaws(path))
        cm = self.costmap
        assert cm is not None
        h, w = cm.costs.shape

        def inside(seg: FloatArray) -> NDArray[np.bool_]:
            fx = (seg[:, 0] - cm.origin_xy_m[0]) / cm.resolution_m
            fy = (seg[:, 1] - cm.origin_xy_m[1]) / cm.resolution_m
            return np.asarray((fx >= 0) & (fy >= 0) & (fx < w) & (fy < h))

        return self.handler.local_plan((obs.pose[0], obs.pose[1]), inside)

    def plan(self, obs: Observation) -> Decision:
        """One MPPI cycle; brake (``no_admissible``) when the optimiser finds no control."""
        if self._problem is None:
            raise PlannerError("plan() called before reset()", self.name)
        target = self.targeting.target(obs)
        self.costmap = local_costmap(obs.known_grid, (obs.pose[0], obs.pose[1]),
                                     self.half_extent_m, obs.obstacles, self.robot,
                                     self.inflation_radius_m, self.cost_scaling_factor)
        path, yaws = self._path(obs)
        if len(path) == 0:
            path = np.array([obs.pose[:2]], dtype=float)
            yaws = np.array([obs.pose[2]])
        length = float(np.hypot(*np.diff(path, axis=0).T).sum()) if len(path) > 1 else 0.0
        vel = obs.velocity
        speed = (float(vel[0]), float(vel[2]) if len(vel) > 2 else 0.0, float(vel[1]))
        cmd = self.optimizer.eval_control(obs.pose, speed, path, yaws, length, self.costmap)
        data = self.optimizer.last_data
        n = self.settings.batch_size
        n_ok = n if data is None or data.in_collision is None else int(
            n - data.in_collision.sum())
        # (the phases' times stay in optimizer.timings: decisions must replay exactly)
        info = {"local_path_length": length}  # terms: each critic's softmax-expected cost
        if cmd is None:
            return Decision(brake_command(obs.velocity, self.robot, self.window),
                            PlanStatus.NO_ADMISSIBLE, target, self.weights, (), n, 0,
                            {"collision": n}, -1, info, weight_names=self.critic_names)
        raw = self.optimizer.expected_costs()
        total = sum(raw)
        terms = term_scores(self.critic_names, raw,
                            [r / total if total > 0 else 0.0 for r in raw], self.weights)
        # Nav2's (vx, vy, wz) as our command, (v, w) or a holonomic model's (v, w, vy)
        command = (cmd[0], cmd[2], cmd[1]) if self.optimizer.holonomic else (cmd[0], cmd[2])
        return Decision(command, PlanStatus.OK, target, self.weights, terms, n, n_ok,
                        {"collision": n - n_ok} if n_ok < n else {}, 0, info,
                        weight_names=self.critic_names)


@PLANNERS.register("mppi")
def mppi_planner(*, robot: RobotConfig, window: WindowConfig,
                 critics: Sequence[str | Mapping[str, Any]] | None = None,
                 target: str | Mapping[str, Any] | None = None, name: str = "mppi",
                 prune_distance_m: float = 2.0, path_resolution_m: float = 0.05,
                 inflation_radius_m: float | None = None,
                 cost_scaling_factor: float = NAV2_COST_SCALING_FACTOR,
                 motion_model: str | None = None, batch_size: int = 2000,
                 time_steps: int = 56, model_dt: float = 0.05, iteration_count: int = 1,
                 temperature: float = 0.3, gamma: float = 0.015, vx_std: float = 0.2,
                 vy_std: float = 0.2, wz_std: float = 0.4, retry_attempt_limit: int = 1,
                 sgf_order: int = 2, collision_lookahead_s: float = 2.0, seed: int = 0
                 ) -> MppiPlanner:
    """Nav2's MPPI controller with nav2_bringup's settings and critics.

    Args:
        robot: robot limits and footprint.
        window: the window configs (``dt_s`` is the control period).
        critics: critic names or ``{type: name, **params}`` (default :data:`NAV2_CRITICS`);
            only the MPPI critics (``mppi-*``) fit.
        target: the route policy (default ``{type: route}``).
        name: the planner's name in records.
        prune_distance_m: the path handler's ``prune_distance`` (m).
        path_resolution_m: spacing of the global path's points (m).
        inflation_radius_m: the inflation radius (m; None: see :class:`MppiPlanner`).
        cost_scaling_factor: the inflation's decay rate (1/m).
        motion_model: Nav2's motion model name (None: the robot model's).
        batch_size: samples per iteration.
        time_steps: steps per sample.
        model_dt: one step (s).
        iteration_count: optimisations per cycle.
        temperature: the softmax temperature.
        gamma: the control-effort weight.
        vx_std: sampling noise of ``vx``.
        vy_std: sampling noise of ``vy`` (holonomic models).
        wz_std: sampling noise of ``wz``.
        retry_attempt_limit: resets tried after a failed optimisation.
        sgf_order: the Savitzky-Golay filter's order (1 or 2).
        collision_lookahead_s: how far the optimal trajectory is validated (s).
        seed: the noise's seed.
    """
    from fuzzydwa.planning.core.parts import TARGETS
    from fuzzydwa.planning.presets.local import build_part
    settings = MppiSettings(
        batch_size=batch_size, time_steps=time_steps, model_dt=model_dt,
        iteration_count=iteration_count, temperature=temperature, gamma=gamma, vx_std=vx_std,
        vy_std=vy_std, wz_std=wz_std, retry_attempt_limit=retry_attempt_limit,
        sgf_order=sgf_order, collision_lookahead_s=collision_lookahead_s, seed=seed)
    specs = NAV2_CRITICS if critics is None else critics
    if isinstance(specs, str | Mapping) or not isinstance(specs, Sequence):
        raise PlannerError("critics must be a list of critic names or {type: ...} entries",
                           name)
    parts = [build_part(CRITICS, dict(c) if isinstance(c, Mapping) else c, f"critics.{i}",
                        robot=robot, window=window) for i, c in enumerate(specs)]
    for i, part in enumerate(parts):
        if not isinstance(part, MppiCritic):
            raise PlannerError(f"'{getattr(part, 'name', part)}' is not an MPPI critic "
                               f"(mppi takes the mppi-* critics)", f"{name}: critics.{i}")
    targeting = build_part(TARGETS, target if target is not None else {"type": "route"},
                           "target", robot=robot, window=window)
    return MppiPlanner(name=name, robot=robot, window=window, settings=settings,
                       critics=parts, targeting=targeting, prune_distance_m=prune_distance_m,
                       path_resolution_m=path_resolution_m,
                       inflation_radius_m=inflation_radius_m,
                       cost_scaling_factor=cost_scaling_factor, motion_model=motion_model)
