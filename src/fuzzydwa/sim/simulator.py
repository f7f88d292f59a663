"""Fixed-step simulation of a unicycle robot driven by a planner among static and moving obstacles.

The simulator owns the truth (true map, moving obstacles), the sensor and the robot's knowledge
(the known map, which grows as new static obstacles are seen). Each cycle it builds an
:class:`~fuzzydwa.planning.core.base.Observation`, asks the planner for a command, clamps the
command to what the robot can reach in one step, moves the robot and the obstacles by ``dt``, and
records. With ``realism`` ideal (the default) it is deterministic: nothing in it draws random
numbers (scenario randomness is applied when the world is built from a seed). Otherwise the planner
gets a localiser's estimate of the pose, a tracker's report of the moving obstacles, sometimes
stale data, and its commands act late on a base with lags and noise, integrated at a finer
step (:mod:`fuzzydwa.sim.realism`), all drawn from the episode's seed.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import RobotConfig, SensorConfig, WindowConfig
from fuzzydwa.errors import ScenarioError
from fuzzydwa.perception.pipeline import LidarPerception, lidar_with
from fuzzydwa.perception.tracking import match_tracks
from fuzzydwa.planning.core.base import (
    MODE_CODES,
    Decision,
    Observation,
    Planner,
    PlanStatus,
    Problem,
    planner_hooks,
)
from fuzzydwa.planning.core.window import current_clearance
from fuzzydwa.robot import planar_speed, robot_model
from fuzzydwa.sim.episode import (
    POINTS_PER_CYCLE,
    Episode,
    PerceptionLog,
    RolloutLog,
    RouteLog,
    compute_metrics,
)
from fuzzydwa.sim.realism import IDEAL, Actuator, ObstaclePerception, PoseModel, RealismConfig
from fuzzydwa.world.crowd import Crowd
from fuzzydwa.world.footprint import footprint_of
from fuzzydwa.world.lidar import Scan, lidar_preset
from fuzzydwa.world.sensor import RangeSensor
from fuzzydwa.world.world import ObstacleState, World

__all__ = ["Simulator", "SimRun", "SimSetup", "STATE_KEYS", "DECISION_KEYS",
           "planner_critic_terms", "exact_clearance_m", "replay_crowd"]

STATE_KEYS = ("t", "x", "y", "theta", "v", "w", "clearance")
"""Series of the robot's state at each recorded instant (clearance: footprint to true obstacles).

A holonomic robot model (``omni``) adds ``vy``, its body-frame sideways speed; the others have
none, so their records are what they always were."""
DECISION_KEYS = ("target_x", "target_y", "compute_ms", "n_admissible", "status_ok", "mode")
"""Series of what the planner decided in the cycle that led to each instant (``mode``: the code
of :data:`fuzzydwa.planning.core.base.MODE_CODES`, 0 = the planner itself drove)."""

FloatArray = NDArray[np.float64]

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
        realism: what the robot knows and how its base moves (:mod:`fuzzydwa.sim.realism`;
            ideal by default).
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
    realism: RealismConfig = IDEAL

    def __post_init__(self) -> None:
        if not math.isfinite(self.time_limit_s) or self.time_limit_s <= 0:
            raise ScenarioError(f"time limit must be > 0, got {self.time_limit_s}", self.name)
        self.realism.check_run(self.time_limit_s, self.window.dt_s, f"{self.name}: realism")
        robot_model(self.robot)  # an unknown model name fails here, with the setup
        fp = footprint_of(self.robot)
        r = self.robot.radius_m
        sxy = np.array([self.start_pose[:2]])
        gxy = np.array([self.goal_xy])
        if not np.all(np.isfinite(self.start_pose)) or not np.all(np.isfinite(self.goal_xy)):
            raise ScenarioError("start and goal must be finite", self.name)
        if fp.is_disc:
            start_clear = float(self.world.true.distance.lookup(sxy)[0]) - r
        else:  # the start pose's polygon; at the goal (any heading) its inscribed disc
            x0, y0, th0 = (float(v) for v in self.start_pose)
            start_clear = current_clearance((x0, y0, th0), self.world.true.distance,
                                            ObstacleState.empty(), r, footprint=fp)[0]
            r = fp.inradius_m
        if start_clear < 0:
            what = f"the footprint of radius {r} m" if fp.is_disc else "the footprint polygon"
            raise ScenarioError(f"start {tuple(self.start_pose[:2])} is inside an obstacle "
                                f"({what} overlaps it)", self.name)
        if float(self.world.true.distance.lookup(gxy)[0]) < r:
            raise ScenarioError(f"goal {tuple(self.goal_xy)} is inside an obstacle "
                                f"(the footprint of radius {r} m overlaps it)", self.name)

    def check_reachable(self) -> None:
        """Refuse a goal that no route reaches from the start on the known map.

        Searched with A* on the known map with the most lenient inflation the global planners
        fall back to (half the footprint's inscribed radius), so only a truly closed-off goal
        is refused. Not part of constructing a setup (that only checks the values): whoever
        builds setups from input that may be closed off calls it (a scenario file's
        ``setup``); sources that sample reachable pairs need not.

        Raises:
            ScenarioError: the goal is unreachable.
        """
        from fuzzydwa.planning.route.astar import plan_path

        fp = footprint_of(self.robot)
        r = self.robot.radius_m if fp.is_disc else fp.inradius_m
        route = plan_path(self.world.known, self.start_pose[:2], self.goal_xy, inflate_m=0.5 * r)
        if not route.found:
            raise ScenarioError(f"goal {tuple(self.goal_xy)} is unreachable from start "
                                f"{tuple(self.start_pose[:2])} on the known map "
                                f"({route.status.value})", self.name)


def exact_clearance_m(robot: RobotConfig, window: WindowConfig) -> float:
    """How far a run's distance fields must be exact: the largest distance a planner looks at.

    The maps a run builds as it senses (the known map, the lidar pipeline's costmap) are kept
    exact up to this clearance (m); the ROS 2 controller node builds its costmap with it too.
    """
    return max(window.clearance_cap_m, 3.0) + robot.radius_m


class Simulator:
    """Runs episodes of one :class:`SimSetup`."""

    def __init__(self, setup: SimSetup, *, clock: Callable[[], float] = time.perf_counter,
                 record_obstacles: bool = True) -> None:
        self.setup = setup
        self._clock = clock
        self._record_obstacles = record_obstacles

    def start(self) -> SimRun:
        """A new episode of the setup, to advance one cycle at a time (see :class:`SimRun`).

        :meth:`run` drives its episodes through this, so an episode stepped from outside (the
        Gymnasium environment, :mod:`fuzzydwa.gym`) is the same code path.
        """
        return SimRun(self.setup, record_obstacles=self._record_obstacles)

    def run(self, planner: Planner) -> Episode:
        """Run one episode to the goal or the time limit."""
        sim = self.start()
        planner.reset(sim.problem)
        while not sim.done:
            obs = sim.observe()
            t0 = self._clock()
            decision = planner.plan(obs)
            ms = (self._clock() - t0) * 1e3
            sim.hold(planner)
            sim.advance(decision, compute_ms=ms)
        return sim.episode(planner.name, planner.global_path, planner.subgoals,
                           critic_terms=planner_critic_terms(planner))


class SimRun:
    """One episode in progress: :meth:`observe` the cycle, :meth:`advance` it with a decision.

    Start state recorded at construction; :attr:`done` once the goal is reached or the time
    limit's cycles have run; :meth:`episode` then gives the records and metrics. Each cycle
    the sensor first updates the known map (in :meth:`observe`, called by :meth:`advance` when
    the caller did not), then the decision's command is clamped to what the robot can reach in
    one step, the robot moves by ``dt`` and the new state is recorded. A caller that drives a
    planner calls :meth:`hold` with it each cycle before :meth:`advance`, so the episode keeps
    every route the planner held (``Episode.routes``).
    """

    def __init__(self, setup: SimSetup, *, record_obstacles: bool = True) -> None:
        s = self.setup = setup
        self._record_obstacles = record_obstacles
        world, robot, window = s.world, s.robot, s.window
        self.dt = window.dt_s
        self.problem = Problem(s.start_pose, s.goal_xy, world.known, robot, window)
        """What a planner is reset with for this episode."""
        self._sensor = RangeSensor(world, s.sensor)
        self.known_grid = world.known
        """The static map the robot knows now."""
        self._exact_m = exact_clearance_m(robot, window)
        self._footprint = footprint_of(robot)
        self._model = robot_model(robot)
        self._version = 0
        x, y, th = (float(v) for v in s.start_pose)
        self.pose = (x, y, th)
        """``(x, y, theta)`` now."""
        axes = self._model.command_axes
        self.velocity: tuple[float, ...] = (0.0,) * len(axes)
        """``(v, w)`` now (the command applied over the last step); ``(v, w, vy)`` on a
        holonomic model (its ``command_axes``, recorded as the ``vy`` series)."""
        self._vy: list[float] | None = [] if len(axes) > 2 else None
        self.t = 0.0
        self.step = 0
        """Cycles run."""
        self.n_max = int(math.ceil(s.time_limit_s / self.dt - 1e-9))
        """Cycles the time limit allows."""
        # People who react (world.crowd) start again from their starts; the robot's velocity
        # over its last step is what they see of its motion.
        world.reset_crowd()
        self._robot_vxy = np.zeros(2)
        # The instants this episode steps through, k * dt as advance() computes them.
        world.tabulate([k * self.dt for k in range(self.n_max + 1)])
        self._states: dict[str, list[float]] = {k: [] for k in STATE_KEYS}
        self._state_columns = [self._states[k] for k in STATE_KEYS]
        self._true_field = world.true.distance
        self._weight_keys: dict[tuple[tuple[str, ...], int, tuple[str, ...]],
                                tuple[str, ...]] = {}
        self._decisions: list[list[float]] = []  # one row of DECISION_KEYS per cycle
        self._term_rows: list[list[float]] = []
        self._term_names: tuple[str, ...] = ()
        # weights and inputs per cycle: (their record names, their values)
        self._named: list[tuple[tuple[str, ...], tuple[float, ...]]] = []
        self._obstacle_xy: list[np.ndarray] = []
        self._seen: list[np.ndarray] = []
        self._pending: Observation | None = None
        # The moving obstacles at the last recorded state's time, which the next observation
        # senses too: (t, state).
        self._moving: tuple[float, ObstacleState] | None = None
        # Episode viewer: Decision.rollouts per cycle, when the planner records them.
        self._rollouts: list[tuple[np.ndarray, np.ndarray] | None] = []
        # The planner's global routes (see hold): (first cycle, points, key sub-goals) each
        # time it changes; the objects last seen (a route unchanged is the same object); the
        # current key sub-goal's index per cycle (-1: not said).
        self._routes: list[tuple[int, FloatArray, FloatArray]] = []
        self._route_seen: tuple[object, object] = (None, None)
        self._current_subgoal: list[int] = []
        self._held = -1
        real = self.realism = s.realism
        self._real = not real.is_ideal
        if self._real:
            rng = np.random.default_rng([int(s.seed) & 0x7FFFFFFF, 0x5EA115])
            self._pose_model = PoseModel(real, rng)
            self._perception = ObstaclePerception(real, rng)
            self._actuator = Actuator(real, robot, self._model, rng)
            self._rng = rng
            self._lidar: LidarPerception | None = None
            if real.perception == "lidar":
                self._lidar = LidarPerception(
                    world, lidar_with(lidar_preset(real.lidar), real.lidar_dropout or None),
                    exact_within_m=self._exact_m, dt_s=self.dt)
        self._last_obs: Observation | None = None
        self._lidar_version = 0
        # Under ``perception: lidar``, what a robot's drivers would publish this cycle (the
        # ROS 2 simulator node, fuzzydwa.ros2.sim): the scan, the odometry-frame pose, and
        # whether the cycle's data arrived (False: lost, ``data_loss``).
        self.scan: Scan | None = None
        self.odometry: tuple[float, float, float] | None = None
        self.fresh = True
        # per cycle: what the planner was told (tracks and scan points), for the viewer
        self._told: list[tuple[Observation, np.ndarray | None]] = []
        self._last_points: np.ndarray | None = None  # the lidar's points of the last observation
        self._est: list[tuple[float, float, float]] = []
        # per cycle: squared position and velocity errors of the reported obstacles, count,
        # obstacles missed, false reports
        self._track_err: list[tuple[float, float, int, int, int]] = []
        c_static, c_moving = self._record()  # state 0
        self.in_collision = min(c_static, c_moving) < 0
        """Whether the footprint overlaps a true obstacle now."""
        self.collisions = 0
        """Collision events so far."""
        self._kinds = {"static": 0, "moving": 0, "stopped": 0}
        self.no_admissible = 0
        gx, gy = s.goal_xy
        self.reached = math.hypot(gx - x, gy - y) <= window.goal_tolerance_m
        """Whether the robot is within the goal tolerance."""

    @property
    def collision_kinds(self) -> dict[str, int]:
        """Collision events so far by kind: ``static``, ``moving``, ``stopped`` (a copy)."""
        return dict(self._kinds)

    @property
    def clearance(self) -> float:
        """Footprint clearance to the true obstacles now (m; < 0: touching)."""
        return self._states["clearance"][-1]

    @property
    def done(self) -> bool:
        """The goal is reached, the time limit's cycles have run, or a crowd's rule ended it."""
        crowd = self.setup.world.crowd
        return self.reached or self.step >= self.n_max or (crowd is not None and crowd.over)

    def _record(self) -> tuple[float, float]:
        """Append the current state; return its footprint clearance (static, moving)."""
        world, r = self.setup.world, self.setup.robot.radius_m
        x, y, th = self.pose
        vel = self.velocity
        v, w = vel[0], vel[1]
        if self._vy is not None:
            self._vy.append(vel[2] if len(vel) > 2 else 0.0)
        fp = self._footprint
        if fp.is_disc:
            c_static = self._true_field.at(x, y) - r
        else:
            c_static = current_clearance(self.pose, self._true_field, ObstacleState.empty(),
                                         r, footprint=fp)[0]
        c_moving = math.inf
        if world.dynamic:
            moving = world.obstacles_at(self.t)
            self._moving = (self.t, moving)
            if fp.is_disc:
                c_moving = moving.clearance_at(x, y) - r
            else:
                c_moving = current_clearance(self.pose, self._true_field, moving, r,
                                             footprint=fp)[1]
            if self._record_obstacles:
                self._obstacle_xy.append(moving.position)
        c = min(c_static, c_moving)
        t_, x_, y_, th_, v_, w_, c_ = self._state_columns  # STATE_KEYS' order
        t_.append(self.t)
        x_.append(x)
        y_.append(y)
        th_.append(th)
        v_.append(v)
        w_.append(w)
        c_.append(c)
        return c_static, c_moving

    def observe(self) -> Observation:
        """What the planner sees this cycle (the sensor updates the known map first).

        Calling it again before :meth:`advance` returns the same observation.
        """
        if self._pending is not None:
            return self._pending
        if self._real and self._lidar is not None:
            self._pending = self._perceived(None)
            return self._pending
        x, y, _ = self.pose
        xy = np.array([x, y])
        new_cells = self._sensor.sense_static(xy)
        if len(new_cells):
            self.known_grid = self.known_grid.with_cells_occupied(new_cells,
                                                                  exact_within_m=self._exact_m)
            self._version += 1
            self._seen.append(self.setup.world.true.cell_to_world(new_cells))
        moving = self._moving
        now = moving[1] if moving is not None and moving[0] == self.t else None
        sensed = self._sensor.sense_dynamic(xy, self.t, now)
        if self._real:
            self._pending = self._perceived(sensed)
            return self._pending
        self._pending = Observation(self.t, self.pose, self.velocity, self.known_grid,
                                    self._version, sensed, self.setup.goal_xy)
        return self._pending

    def _perceived(self, sensed: ObstacleState | None) -> Observation:
        """The observation of a run with realism: estimated pose, reported obstacles.

        ``sensed``: the true obstacles the range sensor sees (None: ``perception: lidar``,
        where the lidar pipeline makes the map and the obstacles).
        """
        real = self.realism
        last = self._last_obs
        estimate: tuple[float, float, float] | None = None
        self.fresh = True
        if last is not None and real.data_loss > 0 and self._rng.random() < real.data_loss:
            self.fresh = False
            # no new data this cycle: the last observation again, older; the map as known now
            obs = dataclasses.replace(last, time_s=self.t, known_grid=self.known_grid,
                                      map_version=self._version,
                                      age_s=last.age_s + (self.t - last.time_s))
        else:
            pose = estimate = self._pose_model.estimate(self.pose)
            grid, version = self.known_grid, self._version
            cov: FloatArray | None = None
            points = None
            if self._lidar is not None:
                odom = self._pose_model.odometry(self.pose)
                p = self._lidar.step(self.t, self.pose, pose, self._rng, odom)
                self.scan, self.odometry = p.scan, odom
                seen, cov = p.obstacles, p.covariance
                points = p.points
                if p.version != self._lidar_version:
                    self._lidar_version = p.version
                    self._version += 1
                grid = self.known_grid = p.grid
                version = self._version
                # The costmap and the tracks are in the odometry frame (as a ROS local costmap
                # is): the planner reads them from the robot's odometry-frame pose, smooth and
                # consistent with them, as Nav2's controller does; the localiser's jitter only
                # moves where the map frame lies (at most the drift's bound here: the goal and
                # the known map are taken as they are).
                pose = odom
            elif real.perception == "tracked":
                assert sensed is not None
                seen, cov = self._perception.perceive(sensed, self.pose)
            else:
                assert sensed is not None
                seen = sensed
            obs = Observation(self.t, pose, self.velocity, grid, version,
                              seen, self.setup.goal_xy,
                              pose_covariance=self._pose_model.covariance(),
                              obstacle_covariance=cov)
            self._last_points = points
        if sensed is None:  # the truth in the sensor's range, for the tracking metrics
            x, y, _ = self.pose
            moving = self._moving
            now = moving[1] if moving is not None and moving[0] == self.t else None
            sensed = self._sensor.sense_dynamic(np.array([x, y]), self.t, now)
        self._last_obs = obs
        self._told.append((obs, self._last_points))
        # the localiser's estimate (map frame), for the pose error; kept through lost data
        if estimate is None:
            estimate = self._est[-1] if self._est else obs.pose
        self._est.append(estimate)
        self._track_err.append(_track_errors(obs.obstacles, sensed,
                                             by_index=self._lidar is None))
        return obs

    def hold(self, planner: Planner) -> None:
        """Record the route ``planner`` holds in this cycle (call after its ``plan``).

        Its ``global_path``, ``subgoals`` and, when it has one, ``subgoal_index`` (the key
        sub-goal it heads for). A route is stored only when it differs from the last one
        stored (the same object is the same route; another object is compared by value), with
        the cycle from which it was held; nothing is stored for a planner without a route.
        Reads only: the run is the same with or without it.
        """
        path = planner.global_path
        subgoals = planner.subgoals
        index = planner_hooks(planner).subgoal_index
        self._held = -1 if index is None else int(index)
        if path is None:
            return
        seen_path, seen_sub = self._route_seen
        if path is seen_path and subgoals is seen_sub:
            return
        self._route_seen = (path, subgoals)
        pts = np.array(path, dtype=float).reshape(-1, 2)
        sub = np.zeros((0, 2)) if subgoals is None else np.array(subgoals,
                                                                 dtype=float).reshape(-1, 2)
        if self._routes:
            c, last_pts, last_sub = self._routes[-1]
            if np.array_equal(pts, last_pts) and np.array_equal(sub, last_sub):
                return
            if c == self.step:  # changed again in the same cycle: the last one holds
                self._routes.pop()
        self._routes.append((self.step, pts, sub))

    def advance(self, decision: Decision, *, compute_ms: float = 0.0) -> None:
        """Run this cycle with ``decision``: clamp its command, move, record.

        Raises:
            RuntimeError: the episode is :attr:`done`.
        """
        if self.done:
            raise RuntimeError("the episode is over (goal reached or time limit)")
        self.observe()
        self._pending = None
        s = self.setup
        dt = self.dt
        if decision.status is PlanStatus.NO_ADMISSIBLE:
            self.no_admissible += 1
        v_prev = planar_speed(self.velocity)
        model = self._model
        if self._real:
            act = self._actuator
            cmd = decision.command
            if not all(math.isfinite(c) for c in cmd):
                cmd = (0.0,) * len(cmd)
            act.command(self.t, tuple([float(c) for c in cmd]),
                        decision.reverse_floor_mps)
            (x, y, th), vel, ds, dth = act.run(self.t, dt, self.pose, self.velocity)
            self._pose_model.advance(ds, dth, dt)
        else:
            vel = model.clamp(decision.command, self.velocity, dt,
                              reverse_mps=decision.reverse_floor_mps)
            x, y, th = model.step(self.pose, vel, dt)
        x0, y0, _ = self.pose
        t0 = self.t
        self.pose, self.velocity = (x, y, th), tuple(vel)
        self.step += 1
        self.t = self.step * dt
        crowd = s.world.crowd
        if crowd is not None:  # the people decide from the state at their instants, then walk
            self._robot_vxy = _people_step(crowd, t0, (x0, y0), self._robot_vxy, self.t, (x, y),
                                           s.robot.radius_m, dt)
        terms = decision.terms
        if terms:
            self._term_names = tuple([ts.name for ts in terms])
        self._term_rows.append([ts.weighted for ts in terms])
        target = decision.target_xy
        self._decisions.append([
            target[0], target[1], compute_ms, float(decision.n_admissible),
            float(decision.status is PlanStatus.OK), float(decision.mode_code)])
        # weights and inputs by name: the names once per distinct set (see _named_keys), the
        # values as they come
        weights, info = decision.weights, decision.info
        key = (decision.weight_names, len(weights), tuple(info))
        keys = self._weight_keys.get(key)
        if keys is None:
            keys = self._weight_keys[key] = _named_keys(*key)
        self._named.append((keys, (*weights, *info.values())))
        self._rollouts.append(decision.rollouts)  # episode viewer (None unless recorded)
        self._current_subgoal.append(self._held)
        self._held = -1
        c_static, c_moving = self._record()
        touching = min(c_static, c_moving) < 0
        if touching and not self.in_collision:
            self.collisions += 1
            self._kinds["static" if c_static < 0 else "moving"] += 1
            # Hit while (nearly) standing: the speed over the step that ended in contact.
            if max(v_prev, planar_speed(vel)) < STOPPED_MPS:
                self._kinds["stopped"] += 1
        self.in_collision = touching
        gx, gy = s.goal_xy
        self.reached = math.hypot(gx - x, gy - y) <= s.window.goal_tolerance_m

    def episode(self, planner: str = "planner", global_path: FloatArray | None = None,
                subgoals: FloatArray | None = None, *,
                critic_terms: Mapping[str, str] | None = None) -> Episode:
        """The records and metrics of the cycles run so far.

        Args:
            planner: the planner's name, for records.
            global_path: the planner's global path, for records and plots.
            subgoals: the planner's key sub-goals, for records and plots.
            critic_terms: the canonical term of each of its weight names
                (:func:`planner_critic_terms`).
        """
        s = self.setup
        series = {k: np.asarray(vals, dtype=float) for k, vals in self._states.items()}
        if self._vy is not None:  # a holonomic model's sideways speed (body frame)
            series["vy"] = np.asarray(self._vy, dtype=float)
        # Decision values at index i are those of the cycle that led to state i; state 0 gets
        # the first cycle's (NaN, and 0 ms, when no cycle ran: the start was at the goal).
        if self._decisions:
            dec = np.asarray([self._decisions[0], *self._decisions], dtype=float)
        else:
            dec = np.full((1, len(DECISION_KEYS)), math.nan)
            dec[:, DECISION_KEYS.index("compute_ms")] = 0.0
        series.update({k: dec[:, i] for i, k in enumerate(DECISION_KEYS)})
        term_names = self._term_names
        if term_names:
            width = len(term_names)
            rows = [r if len(r) == width else [math.nan] * width for r in self._term_rows]
            arr = np.asarray([rows[0], *rows], dtype=float)
            for i, name in enumerate(term_names):
                series[f"term_{name}"] = arr[:, i]
        # the rows of each distinct set of names as one array; where each name's value is in
        # them (the last of equal names, as a dict of the row would keep); NaN in the cycles
        # of other sets
        named = self._named
        groups: dict[tuple[str, ...], list[int]] = {}
        for i, (ks, _) in enumerate(named):
            group = groups.get(ks)
            if group is None:
                groups[ks] = [i]
            else:
                group.append(i)
        where = {ks: {k: j for j, k in enumerate(ks)} for ks in groups}
        columns: dict[str, FloatArray] = {}
        for ks, members in groups.items():
            block = np.asarray([named[i][1] for i in members],
                               dtype=float).reshape(len(members), len(ks))
            at = np.asarray(members)
            for k, j in where[ks].items():
                if k not in columns:
                    columns[k] = np.full(len(named), math.nan)
                columns[k][at] = block[:, j]
        for k, vals in columns.items():
            series[k] = np.concatenate([vals[:1], vals])
        keys = list(columns)
        reached, collisions = self.reached, self.collisions
        if self._real and self._est:
            # the estimate of each state a cycle started from; the last state's when observed
            est = np.full((len(series["x"]), 3), np.nan)
            got = np.asarray(self._est, dtype=float)[:len(est)]
            est[:len(got)] = got
            series["est_x"], series["est_y"], series["est_theta"] = est.T
        metrics = compute_metrics(series, reached=reached, collisions=collisions,
                                  no_admissible=self.no_admissible,
                                  collision_kinds=dict(self._kinds))
        if self._real:
            metrics.update(self._realism_metrics(series))
        outcome = "reached" if reached else "timeout"
        if reached and collisions:
            outcome = "reached_with_collision"
        crowd = s.world.crowd
        if crowd is not None:  # CrowdNav's outcome and measures (success replaced by its own)
            metrics.update(crowd.metrics(reached, s.robot.v_max_mps))
            if metrics["crowd_collision"]:  # a contact by its swept test is a collision too
                outcome = "collision"
                if not metrics["collisions"]:
                    metrics["collisions"] = metrics["collisions_moving"] = 1
        return Episode(
            scenario=s.name, planner=planner, seed=s.seed, outcome=outcome, metrics=metrics,
            series=series, global_path=global_path, subgoals=subgoals, term_names=term_names,
            weight_names=tuple(k[len("weight_"):] for k in keys if k.startswith("weight_")),
            input_names=tuple(k[len("input_"):] for k in keys if k.startswith("input_")),
            obstacle_positions=(np.asarray(self._obstacle_xy) if self._obstacle_xy
                                else np.zeros((0, 0, 2))),
            seen_cells_xy=np.vstack(self._seen) if self._seen else np.zeros((0, 2)),
            rollouts=_rollout_log(self._rollouts),
            perception=_perception_log(self._told) if self._real else None,
            routes=_route_log(self._routes, self._current_subgoal, self.dt),
            critic_terms=_critic_terms(keys, critic_terms),
        )


    def _realism_metrics(self, series: dict[str, FloatArray]) -> dict[str, float]:
        """Localisation and tracking errors, and the time the watchdog held the robot."""
        out: dict[str, float] = {}
        if "est_x" in series:
            ex = series["est_x"] - series["x"]
            ey = series["est_y"] - series["y"]
            out["pose_error_rmse_m"] = float(np.sqrt(np.nanmean(ex ** 2 + ey ** 2)))
        rows = np.asarray(self._track_err, dtype=float).reshape(-1, 5)
        n = rows[:, 2].sum()
        out["track_pos_rmse_m"] = float(np.sqrt(rows[:, 0].sum() / n)) if n else 0.0
        out["track_vel_rmse_mps"] = float(np.sqrt(rows[:, 1].sum() / n)) if n else 0.0
        seen = n + rows[:, 3].sum()
        out["missed_track_share"] = float(rows[:, 3].sum() / seen) if seen else 0.0
        out["false_tracks_per_cycle"] = float(rows[:, 4].mean()) if len(rows) else 0.0
        mode = series["mode"][1:]
        out["watchdog_time_s"] = float(np.sum(mode == MODE_CODES["watchdog"]) * self.dt)
        return out


def _people_step(crowd: Crowd, t0: float, xy0: tuple[float, float], robot_vxy: np.ndarray,
                 t1: float, xy1: tuple[float, float], radius_m: float, dt: float) -> np.ndarray:
    """Advance the people over one robot step from ``xy0`` at ``t0`` to ``xy1`` at ``t1``.

    Returns the robot's velocity the people see at the next step (this step's displacement
    over ``dt``).
    """
    a, b = np.array(xy0, dtype=float), np.array(xy1, dtype=float)
    crowd.advance(t0, a, robot_vxy, t1, b, radius_m)
    return (b - a) / dt


def replay_crowd(setup: SimSetup, episode: Episode) -> None:
    """Walk ``setup``'s people again along ``episode``'s recorded robot path, in place.

    A setup is a pure function of its seed except for the people who react (the world's
    :class:`~fuzzydwa.world.crowd.Crowd`): their track is written by the run as the robot
    moves, so in a setup rebuilt for a figure or a log they would stand at their starts. This
    steps the crowd on the recorded robot states exactly as :meth:`SimRun.advance` did, so
    ``setup.world.obstacles_at(t)`` gives the run's people. Nothing without people.
    """
    world = setup.world
    crowd = world.crowd
    if crowd is None:
        return
    world.reset_crowd()
    s = episode.series
    t, x, y = (np.asarray(s[k], dtype=float) for k in ("t", "x", "y"))
    dt = setup.window.dt_s
    vxy = np.zeros(2)
    for k in range(1, len(t)):
        vxy = _people_step(crowd, float(t[k - 1]), (float(x[k - 1]), float(y[k - 1])), vxy,
                           float(t[k]), (float(x[k]), float(y[k])), setup.robot.radius_m, dt)


def _perception_log(told: list[tuple[Observation, np.ndarray | None]]) -> PerceptionLog:
    """The :class:`~fuzzydwa.sim.episode.PerceptionLog` of the observations of a run."""
    xy, v, size, cov, ids, pts = [], [], [], [], [], []
    t_off, p_off = [0], [0]
    for obs, points in told:
        o = obs.obstacles
        xy.append(o.position)
        v.append(o.velocity)
        size.append(o.size)
        ids.append(o.index)
        c = obs.obstacle_covariance
        cov.append(np.zeros((len(o), 2, 2)) if c is None else np.asarray(c)[:, :2, :2])
        t_off.append(t_off[-1] + len(o))
        if points is None:
            points = np.zeros((0, 2))
        if len(points) > POINTS_PER_CYCLE:
            points = points[np.linspace(0, len(points) - 1, POINTS_PER_CYCLE).astype(np.int64)]
        pts.append(points)
        p_off.append(p_off[-1] + len(points))
    f32 = np.float32
    return PerceptionLog(
        np.concatenate([np.zeros((0, 2)), *xy]).astype(f32),
        np.concatenate([np.zeros((0, 2)), *v]).astype(f32),
        np.concatenate([np.zeros(0), *size]).astype(f32),
        np.concatenate([np.zeros((0, 2, 2)), *cov]).astype(f32),
        np.concatenate([np.zeros(0, dtype=np.int64), *ids]).astype(np.int64),
        np.asarray(t_off, dtype=np.int64),
        np.concatenate([np.zeros((0, 2)), *pts]).astype(f32),
        np.asarray(p_off, dtype=np.int64))


def _track_errors(reported: ObstacleState, truth: ObstacleState, *, by_index: bool = True
                  ) -> tuple[float, float, int, int, int]:
    """Squared errors of the reported obstacles against the truth.

    ``(sum |dp|^2, sum |dv|^2, matched, missed, false)``. Matched by index (a report of the
    true states), or, for a tracker's own ids, by minimum-cost assignment within 1 m
    (:func:`fuzzydwa.perception.tracking.match_tracks`).
    """
    if not len(reported) and not len(truth):
        return (0.0, 0.0, 0, 0, 0)
    if not by_index:
        m = match_tracks(reported, truth, 1.0)
        matched = len(truth) - m.missed
        if matched == 0:
            return (0.0, 0.0, 0, m.missed, m.false)
        return (float(m.pos_rmse) ** 2 * matched, float(m.vel_rmse) ** 2 * matched, matched,
                m.missed, m.false)
    where = {int(i): k for k, i in enumerate(truth.index.tolist())}
    ep = ev = 0.0
    matched = false = 0
    for k, i in enumerate(reported.index.tolist()):
        j = where.get(int(i))
        if j is None:
            false += 1
            continue
        matched += 1
        ep += float(np.sum((reported.position[k] - truth.position[j]) ** 2))
        ev += float(np.sum((reported.velocity[k] - truth.velocity[j]) ** 2))
    return (ep, ev, matched, len(truth) - matched, false)


def _named_keys(weight_names: tuple[str, ...], n_weights: int, inputs: tuple[str, ...]
                ) -> tuple[str, ...]:
    """Record names of a decision's weights and info values, as its values are kept.

    ``weight_<name>`` (unnamed weights ``weight_w0``, ``weight_w1``, ...), then ``input_<name>``,
    in the order of ``(*weights, *info.values())``.
    """
    names = weight_names or tuple(f"w{i}" for i in range(n_weights))
    if len(names) != n_weights:
        raise ValueError(f"{n_weights} weights for {len(names)} weight names {names}")
    return (*(f"weight_{n}" for n in names), *(f"input_{k}" for k in inputs))


def planner_critic_terms(planner: object) -> dict[str, str]:
    """The canonical term of each of ``planner``'s critics, by the name it records weights under.

    ``{}`` for a planner without named critics; see
    :func:`fuzzydwa.planning.parts.critics.critic_term`. Two critics of the planner on one term keep
    their own names.
    """
    from fuzzydwa.planning.parts.critics import critic_term

    critics = planner_hooks(planner).critics
    if not critics:
        return {}
    try:
        terms = {str(c.name): critic_term(c) for c in critics}
    except (AttributeError, TypeError):  # a planner of its own with other "critics"
        return {}
    # two critics of one planner on the same term keep their own names (one row each)
    shared = {t for t in terms.values() if list(terms.values()).count(t) > 1}
    return {n: (n if t in shared else t) for n, t in terms.items()}


def _critic_terms(keys: list[str], terms: Mapping[str, str] | None) -> dict[str, str]:
    """Each recorded weight name's canonical term: the planner's, else the name itself."""
    terms = terms or {}
    names = [k[len("weight_"):] for k in keys if k.startswith("weight_")]
    return {n: terms.get(n, n) for n in names}


def _route_log(routes: list[tuple[int, FloatArray, FloatArray]], current: list[int],
               dt: float) -> RouteLog | None:
    """The :class:`~fuzzydwa.sim.episode.RouteLog` of the routes held (None: none)."""
    if not routes:
        return None
    cycles = np.asarray([c for c, _, _ in routes], dtype=np.int64)
    p_off = np.concatenate([[0], np.cumsum([len(p) for _, p, _ in routes])]).astype(np.int64)
    s_off = np.concatenate([[0], np.cumsum([len(s) for _, _, s in routes])]).astype(np.int64)
    return RouteLog(cycles, cycles.astype(np.float64) * dt,
                    np.vstack([p for _, p, _ in routes]), p_off,
                    np.vstack([s for _, _, s in routes]), s_off,
                    np.asarray(current, dtype=np.int32))


def _rollout_log(per_cycle: list[tuple[np.ndarray, np.ndarray] | None]) -> RolloutLog | None:
    """The episode viewer's record of ``Decision.rollouts`` (None when no cycle had any)."""
    got = [r for r in per_cycle if r is not None]
    if not got:
        return None
    counts = [0 if r is None else len(r[1]) for r in per_cycle]
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    k = got[0][0].shape[1]
    paths = np.concatenate([np.asarray(r[0], dtype=np.float32).reshape(-1, k, 2) for r in got])
    scores = np.concatenate([np.asarray(r[1], dtype=np.float32).reshape(-1) for r in got])
    return RolloutLog(paths, scores, offsets)
