"""Fixed-step simulation of a unicycle robot driven by a planner among static and moving obstacles.

The simulator owns the truth (true map, moving obstacles), the sensor and the robot's knowledge
(the known map, which grows as new static obstacles are seen). Each cycle it builds an
:class:`~fuzzydwa.planning.base.Observation`, asks the planner for a command, clamps the command
to what the robot can reach in one step, moves the robot and the obstacles by ``dt``, and records.
It is deterministic: nothing in it draws random numbers (scenario randomness is applied when the
world is built from a seed).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from fuzzydwa.config import RobotConfig, SensorConfig, WindowConfig
from fuzzydwa.errors import ScenarioError
from fuzzydwa.planning.base import Observation, Planner, PlanStatus, Problem
from fuzzydwa.planning.recovery import MODE_CODES
from fuzzydwa.sim.episode import Episode, compute_metrics
from fuzzydwa.world.sensor import RangeSensor
from fuzzydwa.world.world import World

__all__ = ["Simulator", "SimSetup", "STATE_KEYS", "DECISION_KEYS"]

STATE_KEYS = ("t", "x", "y", "theta", "v", "w", "clearance")
"""Series of the robot's state at each recorded instant (clearance: footprint to true obstacles)."""
DECISION_KEYS = ("target_x", "target_y", "alpha", "beta", "gamma", "compute_ms", "n_admissible",
                 "status_ok", "dist_goal_in", "dist_obstacle_in", "mode")
"""Series of what the planner decided in the cycle that led to each instant (``mode``: the code
of :data:`fuzzydwa.planning.recovery.MODE_CODES`, 0 = the planner itself drove)."""

STOPPED_MPS = 0.05
"""A collision that starts while the robot is slower than this counts as the robot being hit
(``collisions_while_stopped``)."""


@dataclass(frozen=True)
class SimSetup:
    """Everything a run needs besides the planner.

    Attributes:
        world: obstacles.
        robot, window, sensor: configs.
        start_pose: ``(x, y, theta)``.
        goal_xy: goal.
        time_limit_s: simulated time limit (s).
        name: scenario name for records.
        seed: the seed the world was built with (recorded).
    """

    world: World
    robot: RobotConfig
    window: WindowConfig
    sensor: SensorConfig
    start_pose: tuple[float, float, float]
    goal_xy: tuple[float, float]
    time_limit_s: float
    name: str = "scenario"
    seed: int = 0

    def __post_init__(self) -> None:
        if not math.isfinite(self.time_limit_s) or self.time_limit_s <= 0:
            raise ScenarioError(f"time limit must be > 0, got {self.time_limit_s}", self.name)
        r = self.robot.radius_m
        sxy = np.array([self.start_pose[:2]])
        gxy = np.array([self.goal_xy])
        if not np.all(np.isfinite(self.start_pose)) or not np.all(np.isfinite(self.goal_xy)):
            raise ScenarioError("start and goal must be finite", self.name)
        if float(self.world.true.distance.lookup(sxy)[0]) < r:
            raise ScenarioError(f"start {tuple(self.start_pose[:2])} is inside an obstacle "
                                f"(the footprint of radius {r} m overlaps it)", self.name)
        if float(self.world.true.distance.lookup(gxy)[0]) < r:
            raise ScenarioError(f"goal {tuple(self.goal_xy)} is inside an obstacle "
                                f"(the footprint of radius {r} m overlaps it)", self.name)
        # Reachability on the known map, with the most lenient inflation the global planners
        # fall back to (half the footprint radius), so only a truly closed-off goal is refused.
        from fuzzydwa.planning.astar import plan_path

        route = plan_path(self.world.known, self.start_pose[:2], self.goal_xy, inflate_m=0.5 * r)
        if not route.found:
            raise ScenarioError(f"goal {tuple(self.goal_xy)} is unreachable from start "
                                f"{tuple(self.start_pose[:2])} on the known map "
                                f"({route.status.value})", self.name)


class Simulator:
    """Runs episodes of one :class:`SimSetup`."""

    def __init__(self, setup: SimSetup, *, clock: Callable[[], float] = time.perf_counter,
                 record_obstacles: bool = True) -> None:
        self.setup = setup
        self._clock = clock
        self._record_obstacles = record_obstacles

    def run(self, planner: Planner) -> Episode:
        """Run one episode to the goal or the time limit."""
        s = self.setup
        world, robot, window = s.world, s.robot, s.window
        dt = window.dt_s
        planner.reset(Problem(s.start_pose, s.goal_xy, world.known, robot, window))
        sensor = RangeSensor(world, s.sensor)
        known_grid = world.known
        # Clearance must be exact up to the largest distance a planner looks at.
        exact_m = max(window.clearance_cap_m, 3.0) + robot.radius_m
        version = 0
        x, y, th = (float(v) for v in s.start_pose)
        v, w = 0.0, 0.0
        t = 0.0
        n_max = int(math.ceil(s.time_limit_s / dt - 1e-9))
        gx, gy = s.goal_xy
        tol = window.goal_tolerance_m

        states: dict[str, list[float]] = {k: [] for k in STATE_KEYS}
        decisions: list[list[float]] = []  # one row of DECISION_KEYS per cycle
        term_rows: list[list[float]] = []
        term_names: tuple[str, ...] = ()
        obstacle_xy: list[np.ndarray] = []
        seen: list[np.ndarray] = []

        def record() -> tuple[float, float]:
            """Append the current state; return its footprint clearance (static, moving)."""
            xy = np.array([[x, y]])
            c_static = float(world.true.distance.lookup(xy)[0]) - robot.radius_m
            c_moving = math.inf
            if world.dynamic:
                moving = world.obstacles_at(t)
                c_moving = float(moving.clearance(xy)[0]) - robot.radius_m
                if self._record_obstacles:
                    obstacle_xy.append(moving.position)
            c = min(c_static, c_moving)
            for k, val in zip(STATE_KEYS, (t, x, y, th, v, w, c), strict=True):
                states[k].append(val)
            return c_static, c_moving

        c_static, c_moving = record()  # state 0
        in_collision = min(c_static, c_moving) < 0
        collisions = 0
        kinds = {"static": 0, "moving": 0, "stopped": 0}
        no_admissible = 0
        reached = math.hypot(gx - x, gy - y) <= tol
        step = 0
        while not reached and step < n_max:
            new_cells = sensor.sense_static(np.array([x, y]))
            if len(new_cells):
                known_grid = known_grid.with_cells_occupied(new_cells, exact_within_m=exact_m)
                version += 1
                seen.append(world.true.cell_to_world(new_cells))
            obs = Observation(t, (x, y, th), (v, w), known_grid, version,
                              sensor.sense_dynamic(np.array([x, y]), t), s.goal_xy)
            t0 = self._clock()
            decision = planner.plan(obs)
            compute_ms = (self._clock() - t0) * 1e3
            if decision.status is PlanStatus.NO_ADMISSIBLE:
                no_admissible += 1
            v_prev = v
            v, w = _clamp(decision.command, (v, w), robot, dt,
                          reverse_mps=max(0.0, float(decision.reverse_mps)))
            x += v * math.cos(th) * dt
            y += v * math.sin(th) * dt
            th += w * dt
            step += 1
            t = step * dt
            if decision.terms:
                term_names = tuple(ts.name for ts in decision.terms)
            term_rows.append([ts.weighted for ts in decision.terms])
            decisions.append([
                decision.target_xy[0], decision.target_xy[1], *decision.weights, compute_ms,
                float(decision.n_admissible), float(decision.status is PlanStatus.OK),
                float(decision.info.get("dist_goal_in", math.nan)),
                float(decision.info.get("dist_obstacle_in", math.nan)),
                float(MODE_CODES.get(decision.mode, -1))])
            c_static, c_moving = record()
            touching = min(c_static, c_moving) < 0
            if touching and not in_collision:
                collisions += 1
                kinds["static" if c_static < 0 else "moving"] += 1
                # Hit while (nearly) standing: the speed over the step that ended in contact.
                if max(abs(v_prev), abs(v)) < STOPPED_MPS:
                    kinds["stopped"] += 1
            in_collision = touching
            reached = math.hypot(gx - x, gy - y) <= tol
        series = {k: np.asarray(vals, dtype=float) for k, vals in states.items()}
        # Decision values at index i are those of the cycle that led to state i; state 0 gets
        # the first cycle's (NaN, and 0 ms, when no cycle ran: the start was at the goal).
        if decisions:
            dec = np.asarray([decisions[0], *decisions], dtype=float)
        else:
            dec = np.full((1, len(DECISION_KEYS)), math.nan)
            dec[:, DECISION_KEYS.index("compute_ms")] = 0.0
        series.update({k: dec[:, i] for i, k in enumerate(DECISION_KEYS)})
        if term_names:
            width = len(term_names)
            rows = [r if len(r) == width else [math.nan] * width for r in term_rows]
            arr = np.asarray([rows[0], *rows], dtype=float)
            for i, name in enumerate(term_names):
                series[f"term_{name}"] = arr[:, i]
        metrics = compute_metrics(series, reached=reached, collisions=collisions,
                                  no_admissible=no_admissible, collision_kinds=kinds)
        outcome = "reached" if reached else "timeout"
        if reached and collisions:
            outcome = "reached_with_collision"
        return Episode(
            scenario=s.name, planner=getattr(planner, "name", type(planner).__name__),
            seed=s.seed, outcome=outcome, metrics=metrics, series=series,
            global_path=planner.global_path, subgoals=planner.subgoals, term_names=term_names,
            obstacle_positions=(np.asarray(obstacle_xy) if obstacle_xy
                                else np.zeros((0, 0, 2))),
            seen_cells_xy=np.vstack(seen) if seen else np.zeros((0, 2)),
        )


def _clamp(command: tuple[float, float], current: tuple[float, float], robot: RobotConfig,
           dt: float, *, reverse_mps: float = 0.0) -> tuple[float, float]:
    """The command limited to the robot's speed range and one step of acceleration.

    ``reverse_mps`` lowers the speed range's floor to ``-reverse_mps`` for this step (a back-up
    recovery on a robot whose ``v_min_mps`` is 0).
    """
    v, w = float(command[0]), float(command[1])
    if not (math.isfinite(v) and math.isfinite(w)):
        v, w = 0.0, 0.0
    dv = robot.a_v_mps2 * dt
    dw = robot.a_w_radps2 * dt
    v_min = min(robot.v_min_mps, -reverse_mps)
    v = min(max(v, current[0] - dv, v_min), current[0] + dv, robot.v_max_mps)
    w = min(max(w, current[1] - dw, -robot.w_max_radps), current[1] + dw, robot.w_max_radps)
    return v, w
