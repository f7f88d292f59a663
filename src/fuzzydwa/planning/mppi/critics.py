"""The critics of Nav2 MPPI (``src/critics/*.cpp``), as registered parts.

Each critic adds its weighted cost ``(weight * term) ** power`` to ``data.costs`` ``(B,)``
(:meth:`MppiCritic.add_costs`, Nav2's ``score``), from a :class:`CriticData`: the sampled
velocities and their trajectories ``(B, T)``, the local path, the costmap. Defaults are the
C++ defaults of each critic (what Nav2's unit tests check); the planner ``mppi`` passes the
values of nav2_bringup's ``nav2_params.yaml`` (:data:`fuzzydwa.planning.mppi.planner.NAV2_CRITICS`).

Registered in :data:`fuzzydwa.planning.core.parts.CRITICS` as ``mppi-constraint``, ``mppi-cost``,
``mppi-goal``, ``mppi-goal-angle``, ``mppi-path-align``, ``mppi-path-follow``,
``mppi-path-angle`` and ``mppi-prefer-forward``, so ``planner: sampled`` can use them too: there
every sample is a constant command held over the window's rollout, the path is the straight line
from the robot to the target policy's point, and the raw score is ``max(cost) - cost`` over the
cycle's samples (larger is better, as the sampled planner's normalisation needs); ``mppi-cost``
rejects the samples it finds in collision.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import RobotConfig, WindowConfig, validate_values
from fuzzydwa.errors import PlannerError
from fuzzydwa.planning.core.parts import CRITICS, CriticHooks, Cycle
from fuzzydwa.planning.core.scoring import pairwise_sum
from fuzzydwa.planning.mppi import utils
from fuzzydwa.planning.mppi.models import (
    AckermannMotionModel,
    Constraints,
    MotionModel,
    OmniMotionModel,
)
from fuzzydwa.planning.mppi.utils import CostGrid, find_closest_path_pt

__all__ = ["CriticData", "MppiCritic", "ConstraintCritic", "CostCritic", "GoalCritic",
           "GoalAngleCritic", "PathAlignCritic", "PathFollowCritic", "PathAngleCritic",
           "PreferForwardCritic", "static_costmap", "motion_model_for"]

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass
class CriticData:
    """What the critics see in one optimisation (Nav2's ``CriticData``).

    Attributes:
        vx, wz, vy: ``(B, T)`` velocities of the samples (``vy`` None when not holonomic).
        x, y, yaws: ``(B, T)`` their trajectories (column 0: one step from the pose).
        path_x, path_y, path_yaws: the local path ``(P,)``.
        pose: the robot's ``(x, y, yaw)``.
        local_path_length: length of the local path (m).
        model_dt: one step (s).
        costs: ``(B,)`` accumulated costs.
        motion_model: the motion model.
        constraints: the optimiser's limits (ConstraintCritic reads ``vx_max``, ``vx_min``,
            ``vy``; PathAngleCritic ``vx_min``).
        costmap: the costmap, or None (no CostCritic, no path validity).
        furthest_reached_path_point, path_pts_valid: computed once by the first critic that
            needs them (:func:`utils.find_furthest_reached_point`, :func:`utils.find_path_costs`).
        fail_flag: set by CostCritic when every trajectory collides.
        in_collision: ``(B,)`` the trajectories CostCritic found in collision.
    """

    vx: FloatArray
    wz: FloatArray
    vy: FloatArray | None
    x: FloatArray
    y: FloatArray
    yaws: FloatArray
    path_x: FloatArray
    path_y: FloatArray
    path_yaws: FloatArray
    pose: tuple[float, float, float]
    local_path_length: float
    model_dt: float
    costs: FloatArray
    motion_model: MotionModel
    constraints: Constraints
    costmap: CostGrid | None = None
    furthest_reached_path_point: int | None = None
    path_pts_valid: BoolArray | None = None
    fail_flag: bool = False
    in_collision: BoolArray | None = None

    def furthest(self) -> int:
        """The furthest reached path point (computed once)."""
        if self.furthest_reached_path_point is None:
            self.furthest_reached_path_point = utils.find_furthest_reached_point(
                self.path_x, self.path_y, self.x, self.y)
        return self.furthest_reached_path_point

    def valid(self) -> BoolArray:
        """Whether each path point (but the last) is valid on the costmap (computed once)."""
        if self.path_pts_valid is None:
            if self.costmap is None:
                self.path_pts_valid = np.ones(max(len(self.path_x) - 1, 0), dtype=bool)
            else:
                self.path_pts_valid = utils.find_path_costs(self.path_x, self.path_y,
                                                            self.costmap)
        return self.path_pts_valid


# --- the sampled planner's side: a cycle's samples as CriticData ---------------------------

def motion_model_for(robot: RobotConfig, constraints: Constraints, model_dt: float,
                     name: str | None = None) -> MotionModel:
    """The MPPI motion model of ``robot``.

    Its robot model's ``mppi_motion_model``, or the one named.
    """
    from fuzzydwa.planning.mppi.models import MOTION_MODELS
    from fuzzydwa.robot import robot_model
    model = robot_model(robot)
    kind = name or model.mppi_motion_model
    cls: Any = MOTION_MODELS.get(kind, "mppi.motion_model")
    if cls is AckermannMotionModel or issubclass(cls, AckermannMotionModel):
        return cls(constraints, model_dt, float(robot.min_turning_radius_m))
    return cls(constraints, model_dt)


def robot_constraints(robot: RobotConfig) -> Constraints:
    """The robot's limits as MPPI constraints (symmetric acceleration and braking).

    ``vy`` and ``ay`` are an omnidirectional robot's ``vy_max_mps`` and ``a_vy_mps2`` (0 for
    the others, whose motion models have no ``vy``).
    """
    return Constraints(vx_max=robot.v_max_mps, vx_min=robot.v_min_mps,
                       vy=float(robot.vy_max_mps), wz=robot.w_max_radps,
                       ax_max=robot.a_v_mps2, ax_min=-robot.a_v_mps2, ay_max=robot.a_vy_mps2,
                       ay_min=-robot.a_vy_mps2, az_max=robot.a_w_radps2)


NAV2_INFLATION_RADIUS_M = 0.70
"""nav2_bringup's ``inflation_radius`` (for its ``robot_radius`` 0.22 m)."""
NAV2_ROBOT_RADIUS_M = 0.22
"""nav2_bringup's ``robot_radius``."""
NAV2_COST_SCALING_FACTOR = 3.0
"""nav2_bringup's ``cost_scaling_factor`` (1/m)."""


def inflation_radius_for(robot: RobotConfig) -> float:
    """The inflation radius for ``robot``.

    nav2_bringup's 0.48 m beyond the robot's radius (0.70 m for its 0.22 m robot), so the cost
    profile outside the footprint is Nav2's.
    """
    return float(robot.radius_m) + NAV2_INFLATION_RADIUS_M - NAV2_ROBOT_RADIUS_M


def static_costmap(grid: Any, robot: RobotConfig,
                   inflation_radius_m: float | None = None,
                   cost_scaling_factor: float = NAV2_COST_SCALING_FACTOR) -> CostGrid:
    """The inflation layer's costs of an occupancy grid for ``robot``.

    The inscribed radius is the robot's radius, :func:`fuzzydwa.perception.costmap.inflation_costs`.
    """
    from fuzzydwa.perception.costmap import inflation_costs
    radius = inflation_radius_for(robot) if inflation_radius_m is None else inflation_radius_m
    costs = inflation_costs(grid, float(robot.radius_m), float(radius),
                            float(cost_scaling_factor))
    return CostGrid(costs, grid.resolution_m, grid.origin_xy_m)


def _flag(value: object, name: str, where: str) -> bool:
    """``value`` as a bool; anything but True or False is refused."""
    if not isinstance(value, bool | np.bool_):
        raise PlannerError(f"{name} must be true or false, got {value!r}", where)
    return bool(value)


class MppiCritic(CriticHooks):
    """Base of the MPPI critics: a name, Nav2's ``enabled``, ``cost_weight``, ``cost_power``.

    Args:
        robot, window: the planner's configs (for use in ``planner: sampled``).
        name: the term's name (default: the class's ``default_name``).
        enabled: score at all.
        cost_weight: the weight inside the power (>= 0).
        cost_power: the power, an integer >= 1.
    """

    default_name = ""
    default_weight = 1.0
    term = ""

    def __init__(self, *,
                 robot: RobotConfig | None = None, window: WindowConfig | None = None,
                 name: str | None = None, enabled: bool = True,
                 cost_weight: float | None = None, cost_power: int = 1) -> None:
        self.robot = robot
        self.window = window
        self.name = str(name) if name is not None else self.default_name
        self.enabled = _flag(enabled, "enabled", self.name)
        self.weight = float(self.default_weight if cost_weight is None else cost_weight)
        if isinstance(cost_power, bool) or int(cost_power) != cost_power or cost_power < 1:
            raise PlannerError(f"cost_power must be an integer >= 1, got {cost_power}",
                               self.name)
        self.power = int(cost_power)
        validate_values({"cost_weight": self.weight}, self.name, non_negative=("cost_weight",))
        self._costmap_key: Any = None
        self._costmap: CostGrid | None = None

    def add_costs(self, data: CriticData) -> None:  # pragma: no cover - abstract
        """Add this critic's costs to ``data.costs``."""
        raise NotImplementedError

    def _add(self, data: CriticData, term: FloatArray, weight: float | None = None) -> None:
        w = self.weight if weight is None else weight
        if self.power > 1:
            data.costs += (term * w) ** self.power
        else:
            data.costs += term * w

    # -- the Critic protocol of the sampled planner ----------------------------------------
    def prepare(self, cycle: Cycle) -> None:
        """Nothing: :meth:`score` builds the data."""

    def cycle_data(self, cycle: Cycle) -> CriticData:
        """The cycle's samples as constant-command trajectories.

        With the straight path from the robot to the target and the static costmap (shared between
        the MPPI critics).
        """
        data = cycle.shared.get("mppi")
        if isinstance(data, CriticData):
            data.costs = np.zeros(len(data.costs))
            data.fail_flag = False
            return data
        batch, obs = cycle.batch, cycle.obs
        robot = cycle.robot
        b, t = batch.rollouts.shape[:2]
        vx = np.repeat(batch.commands[:, :1], t, axis=1)
        wz = np.repeat(batch.commands[:, 1:2], t, axis=1)
        grid = obs.known_grid
        if self._costmap_key is not grid:
            self._costmap = static_costmap(grid, robot)
            self._costmap_key = grid
        res = grid.resolution_m
        px, py = obs.pose[0], obs.pose[1]
        tx, ty = cycle.target
        length = math.hypot(tx - px, ty - py)
        n = max(2, int(math.ceil(length / res)) + 1)
        s = np.linspace(0.0, 1.0, n)
        path = np.stack([px + s * (tx - px), py + s * (ty - py)], axis=1)
        constraints = robot_constraints(robot)
        data = CriticData(vx=vx, wz=wz, vy=None, x=np.ascontiguousarray(batch.rollouts[:, :, 0]),
                          y=np.ascontiguousarray(batch.rollouts[:, :, 1]),
                          yaws=np.ascontiguousarray(batch.rollouts[:, :, 2]),
                          path_x=path[:, 0], path_y=path[:, 1], path_yaws=utils.path_yaws(path),
                          pose=obs.pose, local_path_length=length, model_dt=cycle.window.dt_s,
                          costs=np.zeros(b),
                          motion_model=motion_model_for(robot, constraints, cycle.window.dt_s),
                          constraints=constraints, costmap=self._costmap)
        cycle.shared["mppi"] = data
        return data

    def score(self, cycle: Cycle) -> FloatArray:
        """``max(cost) - cost`` over the cycle's samples (collisions left out of the max)."""
        data = self.cycle_data(cycle)
        self.add_costs(data)
        cost = data.costs
        finite = cost < CostCritic.COLLISION_FLOOR
        top = float(cost[finite].max()) if finite.any() else 0.0
        return np.asarray(np.maximum(top - cost, 0.0))

    def reject(self, cycle: Cycle) -> BoolArray | None:
        """Rejects nothing."""
        return None

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r})"


@CRITICS.register("mppi-constraint")
class ConstraintCritic(MppiCritic):
    """Velocities beyond the limits, integrated over time.

    Ackermann: also motion tighter than the minimum turning radius. Nav2 default weight 4.
    """

    default_name = "mppi-constraint"
    default_weight = 4.0

    def add_costs(self, data: CriticData) -> None:
        """Add this critic's costs to ``data.costs``."""
        if not self.enabled:
            return
        c = data.constraints
        model = data.motion_model
        kind, min_r = 0, 0.0
        if isinstance(model, OmniMotionModel) and data.vy is not None:
            kind = 1
        elif isinstance(model, AckermannMotionModel):
            kind, min_r = 2, model.min_turning_r
        self._add(data, _constraint_kernel(data.vx, data.wz, data.vx if data.vy is None
                                           else data.vy, kind, c.vx_max, c.vx_min, c.vy,
                                           min_r, data.model_dt))


@numba.njit(cache=True)
def _constraint_kernel(vx: FloatArray, wz: FloatArray, vy: FloatArray, kind: int,
                       vx_max: float, vx_min: float, vy_max: float, min_r: float, dt: float
                       ) -> FloatArray:
    # per sample: sum_t dt * (vx beyond [vx_min, vx_max], + |vy| beyond vy_max (kind 1), +
    # the radius short of min_r (kind 2, |wz| at least 1e-6)), summed as NumPy sums a row
    b, t = vx.shape
    out = np.empty(b)
    row = np.empty(t)
    for i in range(b):
        for j in range(t):
            v = vx[i, j]
            e = utils.np_maximum(v - vx_max, 0.0) + utils.np_maximum(vx_min - v, 0.0)
            if kind == 1:
                e = e + utils.np_maximum(abs(vy[i, j]) - vy_max, 0.0)
            elif kind == 2:
                e = e + utils.np_maximum(
                    min_r - abs(v) / utils.np_maximum(abs(wz[i, j]), 1e-6), 0.0)
            row[j] = e * dt
        out[i] = pairwise_sum(row, 0, t)
    return out


@CRITICS.register("mppi-cost")
class CostCritic(MppiCritic):
    """Costmap costs along each trajectory (every ``trajectory_point_step``-th point).

    A point in a lethal or inscribed cell (or off the map, or unknown while unknown space is
    not tracked) is a collision: the trajectory's cost becomes ``collision_cost``. A point at
    ``near_collision_cost`` or above adds ``critical_cost``; any other cost adds itself unless
    the path left is shorter than ``near_goal_distance``. The sum is weighted by
    ``cost_weight / 254`` per point evaluated. Circular checks (``consider_footprint``
    false, the shipped value): the cost at the trajectory's point.
    """

    default_name = "mppi-cost"
    default_weight = 3.81
    COLLISION_FLOOR = 1e5
    """Costs from here on are collisions (for the sampled planner's score)."""

    def __init__(self, *, critical_cost: float = 300.0, near_collision_cost: int = 253,
                 collision_cost: float = 1_000_000.0, near_goal_distance: float = 0.5,
                 trajectory_point_step: int = 2,
                 robot: RobotConfig | None = None, window: WindowConfig | None = None,
                 name: str | None = None, enabled: bool = True,
                 cost_weight: float | None = None, cost_power: int = 1) -> None:
        super().__init__(robot=robot, window=window, name=name, enabled=enabled,
                         cost_weight=cost_weight, cost_power=cost_power)
        validate_values({"critical_cost": critical_cost, "collision_cost": collision_cost,
                         "near_goal_distance": near_goal_distance,
                         "trajectory_point_step": trajectory_point_step}, self.name,
                        positive=("trajectory_point_step",),
                        non_negative=("critical_cost", "collision_cost", "near_goal_distance"))
        if not 0 <= int(near_collision_cost) <= 255:
            raise PlannerError(f"near_collision_cost must be in [0, 255], got "
                               f"{near_collision_cost}", self.name)
        self.critical_cost = float(critical_cost)
        self.near_collision_cost = int(near_collision_cost)
        self.collision_cost = float(collision_cost)
        self.near_goal_distance = float(near_goal_distance)
        self.step = int(trajectory_point_step)

    def add_costs(self, data: CriticData) -> None:
        """Add this critic's costs to ``data.costs``."""
        if not self.enabled or data.costmap is None:
            return
        cm = data.costmap
        near_goal = data.local_path_length < self.near_goal_distance
        repulsive, collide = _cost_kernel(
            data.x, data.y, self.step, cm.costs, float(cm.origin_xy_m[0]),
            float(cm.origin_xy_m[1]), float(cm.resolution_m), bool(cm.track_unknown),
            near_goal, self.critical_cost, float(self.near_collision_cost),
            self.collision_cost)
        cols = (data.x.shape[1] - 1) // self.step + 1
        self._add(data, repulsive, self.weight / 254.0 / cols)
        data.in_collision = collide
        data.fail_flag = bool(collide.all())

    def reject(self, cycle: Cycle) -> BoolArray | None:
        """The samples whose trajectory is in collision on the costmap."""
        data = cycle.shared.get("mppi")
        if not isinstance(data, CriticData) or data.in_collision is None:
            return None
        return data.in_collision


@numba.njit(cache=True)
def _cost_kernel(xs: FloatArray, ys: FloatArray, step: int, costs: NDArray[np.uint8],
                 ox: float, oy: float, res: float, track_unknown: bool, near_goal: bool,
                 critical: float, near_collision: float, collision: float
                 ) -> tuple[FloatArray, BoolArray]:
    b, t = xs.shape
    h, w = costs.shape
    out = np.zeros(b)
    hit = np.zeros(b, dtype=np.bool_)
    for i in range(b):
        acc = 0.0
        for j in range(0, t, step):
            x = xs[i, j]
            y = ys[i, j]
            if x < ox or y < oy:
                c = 255.0
            else:
                mx = int((x - ox) / res)
                my = int((y - oy) / res)
                if mx < w and my < h:
                    c = float(costs[my, mx])
                    if c < 1.0:
                        continue
                else:
                    c = 255.0
            if c == 254.0 or c == 253.0 or (c == 255.0 and not track_unknown):
                acc = collision
                hit[i] = True
                break
            if c >= near_collision:
                acc += critical
            elif not near_goal:
                acc += c
        out[i] = acc
    return out, hit


@CRITICS.register("mppi-goal")
class GoalCritic(MppiCritic):
    """Mean distance of each trajectory to the path's last point.

    Once the path left is no longer than ``threshold_to_consider`` (1.4 m). Nav2 default weight 5.
    """

    default_name = "mppi-goal"
    default_weight = 5.0

    def __init__(self, *, threshold_to_consider: float = 1.4,
                 robot: RobotConfig | None = None, window: WindowConfig | None = None,
                 name: str | None = None, enabled: bool = True,
                 cost_weight: float | None = None, cost_power: int = 1) -> None:
        super().__init__(robot=robot, window=window, name=name, enabled=enabled,
                         cost_weight=cost_weight, cost_power=cost_power)
        validate_values({"threshold_to_consider": threshold_to_consider}, self.name,
                        non_negative=("threshold_to_consider",))
        self.threshold = float(threshold_to_consider)

    def add_costs(self, data: CriticData) -> None:
        """Add this critic's costs to ``data.costs``."""
        if not self.enabled or data.local_path_length > self.threshold or not len(data.path_x):
            return
        self._add(data, _goal_kernel(data.x, data.y, float(data.path_x[-1]),
                                     float(data.path_y[-1])))


@numba.njit(cache=True)
def _goal_kernel(xs: FloatArray, ys: FloatArray, gx: float, gy: float) -> FloatArray:
    # per sample: the mean over its points of the distance to (gx, gy), as NumPy's mean
    b, t = xs.shape
    out = np.empty(b)
    row = np.empty(t)
    for i in range(b):
        for j in range(t):
            row[j] = math.hypot(xs[i, j] - gx, ys[i, j] - gy)
        out[i] = pairwise_sum(row, 0, t) / t
    return out


@CRITICS.register("mppi-goal-angle")
class GoalAngleCritic(MppiCritic):
    """Mean angle of each trajectory's yaws to the path's last yaw.

    Once the path left is no longer than ``threshold_to_consider`` (0.5 m); with
    ``symmetric_yaw_tolerance`` the goal
    yaw turned by pi counts as well. Nav2 default weight 3.
    """

    default_name = "mppi-goal-angle"
    default_weight = 3.0

    def __init__(self, *, threshold_to_consider: float = 0.5,
                 symmetric_yaw_tolerance: bool = False,
                 robot: RobotConfig | None = None, window: WindowConfig | None = None,
                 name: str | None = None, enabled: bool = True,
                 cost_weight: float | None = None, cost_power: int = 1) -> None:
        super().__init__(robot=robot, window=window, name=name, enabled=enabled,
                         cost_weight=cost_weight, cost_power=cost_power)
        validate_values({"threshold_to_consider": threshold_to_consider}, self.name,
                        non_negative=("threshold_to_consider",))
        self.threshold = float(threshold_to_consider)
        self.symmetric = _flag(symmetric_yaw_tolerance, "symmetric_yaw_tolerance", self.name)

    def add_costs(self, data: CriticData) -> None:
        """Add this critic's costs to ``data.costs``."""
        if not self.enabled or data.local_path_length > self.threshold or not len(data.path_x):
            return
        goal_yaw = float(data.path_yaws[-1])
        flipped = float(utils.normalize_angles(goal_yaw + math.pi))
        self._add(data, _goal_angle_kernel(data.yaws, goal_yaw, flipped, self.symmetric))


@numba.njit(cache=True)
def _goal_angle_kernel(yaws: FloatArray, goal_yaw: float, flipped: float, symmetric: bool
                       ) -> FloatArray:
    # per sample: the mean of |shortest_angular_distance(yaw, goal_yaw)| (with symmetric, the
    # smaller of it and the distance to the flipped goal yaw), as NumPy's mean
    b, t = yaws.shape
    out = np.empty(b)
    row = np.empty(t)
    for i in range(b):
        for j in range(t):
            d = abs(utils.normalize_angle(goal_yaw - yaws[i, j]))
            if symmetric:
                d = utils.np_minimum(d, abs(utils.normalize_angle(flipped - yaws[i, j])))
            row[j] = d
        out[i] = pairwise_sum(row, 0, t) / t
    return out


@CRITICS.register("mppi-prefer-forward")
class PreferForwardCritic(MppiCritic):
    """Reverse motion integrated over time.

    While the path left is at least ``threshold_to_consider`` (0.5 m). Nav2 default weight 5.
    """

    default_name = "mppi-prefer-forward"
    default_weight = 5.0

    def __init__(self, *, threshold_to_consider: float = 0.5,
                 robot: RobotConfig | None = None, window: WindowConfig | None = None,
                 name: str | None = None, enabled: bool = True,
                 cost_weight: float | None = None, cost_power: int = 1) -> None:
        super().__init__(robot=robot, window=window, name=name, enabled=enabled,
                         cost_weight=cost_weight, cost_power=cost_power)
        validate_values({"threshold_to_consider": threshold_to_consider}, self.name,
                        non_negative=("threshold_to_consider",))
        self.threshold = float(threshold_to_consider)

    def add_costs(self, data: CriticData) -> None:
        """Add this critic's costs to ``data.costs``."""
        if not self.enabled or data.local_path_length < self.threshold:
            return
        self._add(data, _prefer_forward_kernel(data.vx, data.model_dt))


@numba.njit(cache=True)
def _prefer_forward_kernel(vx: FloatArray, dt: float) -> FloatArray:
    # per sample: sum_t dt * max(-vx, 0), summed as NumPy sums a row
    b, t = vx.shape
    out = np.empty(b)
    row = np.empty(t)
    for i in range(b):
        for j in range(t):
            row[j] = utils.np_maximum(-vx[i, j], 0.0) * dt
        out[i] = pairwise_sum(row, 0, t)
    return out


@CRITICS.register("mppi-path-follow")
class PathFollowCritic(MppiCritic):
    """Distance of each trajectory's end to a path point ahead.

    The first valid one ``offset_from_furthest`` (6) points beyond the furthest reached one, while
    the path left is
    at least ``threshold_to_consider`` (1.4 m). Nav2 default weight 5.
    """

    default_name = "mppi-path-follow"
    default_weight = 5.0

    def __init__(self, *, threshold_to_consider: float = 1.4, offset_from_furthest: int = 6,
                 robot: RobotConfig | None = None, window: WindowConfig | None = None,
                 name: str | None = None, enabled: bool = True,
                 cost_weight: float | None = None, cost_power: int = 1) -> None:
        super().__init__(robot=robot, window=window, name=name, enabled=enabled,
                         cost_weight=cost_weight, cost_power=cost_power)
        validate_values({"threshold_to_consider": threshold_to_consider,
                         "offset_from_furthest": offset_from_furthest}, self.name,
                        non_negative=("threshold_to_consider", "offset_from_furthest"))
        self.threshold = float(threshold_to_consider)
        self.offset = int(offset_from_furthest)

    def add_costs(self, data: CriticData) -> None:
        """Add this critic's costs to ``data.costs``."""
        if not self.enabled or len(data.path_x) < 2 \
                or data.local_path_length < self.threshold:
            return
        last = len(data.path_x) - 1
        idx = min(data.furthest() + self.offset, last)
        valid = data.valid()
        while idx < last - 1 and not valid[idx]:
            idx += 1
        self._add(data, np.hypot(data.x[:, -1] - data.path_x[idx],
                                 data.y[:, -1] - data.path_y[idx]))


@CRITICS.register("mppi-path-angle")
class PathAngleCritic(MppiCritic):
    """Angle between each trajectory's end yaw and the way to a path point ahead.

    The direction is from its end to the path point ``offset_from_furthest`` (4) beyond the furthest
    reached, once the robot faces more than
    ``max_angle_to_furthest`` (0.785 rad) away from that point, while the path left is at
    least ``threshold_to_consider`` (0.5 m). ``mode`` 0: forward preference, 1: no directional
    preference, 2: consider feasible path orientations (mode 1 without reversing becomes 0).
    Nav2 default weight 2.2.
    """

    default_name = "mppi-path-angle"
    default_weight = 2.2
    MODES = ("Forward Preference", "No Directional Preference",
             "Consider Feasible Path Orientations")

    def __init__(self, *, threshold_to_consider: float = 0.5, offset_from_furthest: int = 4,
                 max_angle_to_furthest: float = 0.785398, mode: int = 0,
                 reversing_allowed: bool | None = None,
                 robot: RobotConfig | None = None, window: WindowConfig | None = None,
                 name: str | None = None, enabled: bool = True,
                 cost_weight: float | None = None, cost_power: int = 1) -> None:
        super().__init__(robot=robot, window=window, name=name, enabled=enabled,
                         cost_weight=cost_weight, cost_power=cost_power)
        validate_values({"threshold_to_consider": threshold_to_consider,
                         "offset_from_furthest": offset_from_furthest,
                         "max_angle_to_furthest": max_angle_to_furthest}, self.name,
                        non_negative=("threshold_to_consider", "offset_from_furthest",
                                      "max_angle_to_furthest"))
        if mode not in (0, 1, 2):
            raise PlannerError(f"mode must be 0, 1 or 2, got {mode}", self.name)
        self.threshold = float(threshold_to_consider)
        self.offset = int(offset_from_furthest)
        self.max_angle = float(max_angle_to_furthest)
        self.mode = int(mode)
        self.reversing_allowed = (None if reversing_allowed is None else
                                  _flag(reversing_allowed, "reversing_allowed", self.name))

    def add_costs(self, data: CriticData) -> None:
        """Add this critic's costs to ``data.costs``."""
        if not self.enabled or data.local_path_length < self.threshold or not len(data.path_x):
            return
        mode = self.mode
        reversing = (self.reversing_allowed if self.reversing_allowed is not None
                     else data.constraints.vx_min < -1e-6)
        if mode == 1 and not reversing:
            mode = 0
        idx = min(data.furthest() + self.offset, len(data.path_x) - 1)
        gx, gy, gyaw = (float(data.path_x[idx]), float(data.path_y[idx]),
                        float(data.path_yaws[idx]))
        if mode == 2:
            angle = utils.pose_point_angle_yaw(data.pose, gx, gy, gyaw)
        else:
            angle = utils.pose_point_angle(data.pose, gx, gy, mode == 0)
        if angle < self.max_angle:
            return
        last_yaws = data.yaws[:, -1]
        between = np.arctan2(gy - data.y[:, -1], gx - data.x[:, -1])
        if mode == 1:
            between = utils.normalize_yaws_between_points(last_yaws, between)
        elif mode == 2:
            between = utils.normalize_yaws_to_goal(gyaw, between)
        self._add(data, np.abs(utils.shortest_angular_distance(last_yaws, between)))


@CRITICS.register("mppi-path-align")
class PathAlignCritic(MppiCritic):
    """Mean distance of trajectory points to the path.

    Every ``trajectory_point_step``-th trajectory point, to the path point at the same distance
    along the path, over valid path points, while the path left is at
    least ``threshold_to_consider`` (0.5 m), once the furthest reached point is at least
    ``offset_from_furthest`` (20) points along, and unless more than
    ``max_path_occupancy_ratio`` (0.07) of the path up to there is blocked. With
    ``use_path_orientations`` the yaw difference counts too. Nav2 default weight 10.
    """

    default_name = "mppi-path-align"
    default_weight = 10.0

    def __init__(self, *, threshold_to_consider: float = 0.5, offset_from_furthest: int = 20,
                 trajectory_point_step: int = 4, max_path_occupancy_ratio: float = 0.07,
                 use_path_orientations: bool = False,
                 robot: RobotConfig | None = None, window: WindowConfig | None = None,
                 name: str | None = None, enabled: bool = True,
                 cost_weight: float | None = None, cost_power: int = 1) -> None:
        super().__init__(robot=robot, window=window, name=name, enabled=enabled,
                         cost_weight=cost_weight, cost_power=cost_power)
        validate_values({"threshold_to_consider": threshold_to_consider,
                         "offset_from_furthest": offset_from_furthest,
                         "trajectory_point_step": trajectory_point_step,
                         "max_path_occupancy_ratio": max_path_occupancy_ratio}, self.name,
                        positive=("trajectory_point_step",),
                        non_negative=("threshold_to_consider", "offset_from_furthest",
                                      "max_path_occupancy_ratio"))
        self.threshold = float(threshold_to_consider)
        self.offset = int(offset_from_furthest)
        self.step = int(trajectory_point_step)
        self.max_ratio = float(max_path_occupancy_ratio)
        self.use_orientations = _flag(use_path_orientations, "use_path_orientations",
                                      self.name)

    def add_costs(self, data: CriticData) -> None:
        """Add this critic's costs to ``data.costs``."""
        if not self.enabled or data.local_path_length < self.threshold:
            return
        count = data.furthest()
        if count < self.offset:
            return
        valid = data.valid()
        count = min(count, len(valid))  # a furthest point is never past the path's last
        if count < 1:
            return
        invalid = np.cumsum(~valid[:count]).astype(np.float64)
        if np.any((invalid / float(count) > self.max_ratio) & (invalid > 2.0)):
            return
        px = np.ascontiguousarray(data.path_x[:count], dtype=np.float64)
        py = np.ascontiguousarray(data.path_y[:count], dtype=np.float64)
        pyaw = np.ascontiguousarray(data.path_yaws[:count], dtype=np.float64)
        integrated = np.zeros(count)
        if count > 1:
            integrated[1:] = np.cumsum(np.hypot(np.diff(px), np.diff(py)))
        cost = _align_kernel(data.x, data.y, data.yaws, self.step, px, py, pyaw, integrated,
                             np.ascontiguousarray(valid[:count]), self.use_orientations)
        self._add(data, cost)


@numba.njit(cache=True)
def _align_kernel(xs: FloatArray, ys: FloatArray, yaws: FloatArray, step: int, px: FloatArray,
                  py: FloatArray, pyaw: FloatArray, integrated: FloatArray, valid: BoolArray,
                  use_yaw: bool) -> FloatArray:
    b, t = xs.shape
    out = np.zeros(b)
    lengths = np.empty(t)
    for i in range(b):
        # the arc lengths first (independent library calls), then the path points they reach
        length = 0.0
        lx = xs[i, 0]
        ly = ys[i, 0]
        k = 0
        for j in range(step, t, step):
            tx = xs[i, j]
            ty = ys[i, j]
            length += math.hypot(tx - lx, ty - ly)
            lx = tx
            ly = ty
            lengths[k] = length
            k += 1
        summed = 0.0
        n = 0
        pt = 0
        k = 0
        for j in range(step, t, step):
            pt = find_closest_path_pt(integrated, lengths[k], pt)
            k += 1
            if valid[pt]:
                dx = px[pt] - xs[i, j]
                dy = py[pt] - ys[i, j]
                n += 1
                if use_yaw:
                    dyaw = utils.normalize_angle(yaws[i, j] - pyaw[pt])
                    summed += math.sqrt(dx * dx + dy * dy + dyaw * dyaw)
                else:
                    summed += math.sqrt(dx * dx + dy * dy)
        out[i] = summed / n if n > 0 else 0.0
    return out
