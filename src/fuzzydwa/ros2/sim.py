"""The ``fuzzydwa_sim`` node: the project's simulator on ROS 2 topics (imports rclpy).

Runs one episode of a scenario (a bundled name, a YAML file, ``barn:N``, a crowd world) with
the simulator's own code (:class:`~fuzzydwa.sim.simulator.SimRun`), under ``perception:
lidar`` (a ROS robot drives on its lidar): publishes ``/clock``, ``scan`` (the lidar model's
scan, :mod:`fuzzydwa.world.lidar`, with its noise and dropouts), ``odom`` (the odometry-frame
pose, velocity and the localiser's covariance), ``map`` (the known map, transient-local),
``goal_pose`` (transient-local) and ``obstacles`` (the true moving obstacles as markers); takes
``cmd_vel`` (Twist, or TwistStamped) and applies it as the planner's command is applied in
``fuzzydwa run``: ``(linear.x, angular.z)``, and for an omni robot (``model: omni``) its
body-frame sideways speed ``linear.y`` as the command's ``vy`` (the odometry's twist carries
it back in ``linear.y``; a two-axis robot ignores ``linear.y``). The episode is recorded as
``fuzzydwa run`` records it (``run.json``), with the ROS loop's own numbers beside it
(``ros2.json``: the wall time from publishing a cycle's data to the command's arrival, per
cycle; ``cmd_vy`` for an omni robot).

Two ways to step:

* ``sync`` (default): a cycle's data are published, then the simulator waits for the command
  (at most ``step_timeout_s`` of wall time; then the last command holds and the cycle counts
  as missed). The run does not depend on how fast the machine is: with ``fuzzydwa ros2
  controller`` (``cycle_on: odom``) it makes the decisions ``fuzzydwa run`` makes on the same
  seed.
* ``realtime``: one cycle per control period of wall time (times ``rate``), with whatever
  command came last, as a robot's base does.

A cycle whose data are lost (``data_loss`` of the realism) publishes no scan and no odometry
(``fuzzydwa run`` gives the planner the last observation again; a ROS controller sees the data
stop, its watchdog's case).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import rclpy
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid as GridMsg
from nav_msgs.msg import Odometry
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import LaserScan

from fuzzydwa.errors import FuzzyDWAError
from fuzzydwa.planning.core.base import Decision, PlanStatus
from fuzzydwa.robot import robot_model
from fuzzydwa.ros2 import messages as M
from fuzzydwa.sim.episode import Episode
from fuzzydwa.sim.simulator import SimRun, SimSetup

__all__ = ["SimNode", "SimOptions", "SimResult", "run_sim_node"]

LATCHED = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     reliability=ReliabilityPolicy.RELIABLE)


@dataclass(frozen=True)
class SimOptions:
    """How the node runs.

    Attributes:
        sync: wait for each cycle's command (else real time).
        rate: real time's speed-up (2: twice as fast as the clock it publishes).
        step_timeout_s: sync: the longest wait for a command (wall s).
        wait_s: the longest wait for a controller before the first cycle, and for the first
            command (wall s; a controller starting cold loads its compiled code first).
        drop_scan_after_s: stop publishing ``scan`` from this simulated time on (the
            publisher is destroyed: a sensor driver that died; None: never).
        cmd_vel_stamped: take TwistStamped on ``cmd_vel``.
        frame: the world frame of poses, the map and markers.
        base_frame, laser_frame: the robot's and the lidar's frames.
        label: the planner name the records carry.
    """

    sync: bool = True
    rate: float = 1.0
    step_timeout_s: float = 2.0
    wait_s: float = 120.0
    drop_scan_after_s: float | None = None
    cmd_vel_stamped: bool = False
    frame: str = "odom"
    base_frame: str = "base_link"
    laser_frame: str = "laser"
    label: str = "ros2"


@dataclass
class SimResult:
    """What the node measured besides the episode.

    Attributes:
        round_trip_ms: per cycle, wall time from its data published to its command (sync;
            NaN: missed).
        controller_ms: the controller's own cycle times by the time stamp of its cycle (from
            its diagnostics; a fuzzydwa controller's perception and planning).
        commands: per cycle, the command applied ``(v, w)``; ``(v, w, vy)`` for an omni robot.
        missed: cycles without a command in time.
        wall_s: wall time of the episode.
    """

    round_trip_ms: list[float] = field(default_factory=list)
    commands: list[tuple[float, ...]] = field(default_factory=list)
    missed: int = 0
    wall_s: float = 0.0
    controller_ms: dict[float, float] = field(default_factory=dict)

    def to_dict(self, dt: float, epoch: float = 0.0) -> dict[str, Any]:
        """JSON-ready: per-cycle series and their summary."""
        rt = np.asarray(self.round_trip_ms, dtype=float)
        ok = rt[np.isfinite(rt)]
        ts = [round(k * dt, 6) for k in range(len(self.commands))]
        ctrl = np.asarray([self.controller_ms.get(round(t + epoch, 6), math.nan) for t in ts],
                          dtype=float)
        both = np.isfinite(ctrl) & np.isfinite(rt)
        both[:1] = False  # the first cycle builds the planner
        extra = rt[both] - ctrl[both]
        all_ctrl = np.asarray(list(self.controller_ms.values()), dtype=float)
        return {"cycles": len(self.commands), "missed_commands": self.missed,
                "controller_cycle_ms_median": (float(np.median(all_ctrl[1:]))
                                               if len(all_ctrl) > 1 else None),
                "controller_cycle_ms_p95": (float(np.percentile(all_ctrl[1:], 95))
                                            if len(all_ctrl) > 1 else None),
                "controller_cycle_ms_max": (float(np.max(all_ctrl[1:]))
                                            if len(all_ctrl) > 1 else None),
                "transport_ms_median": float(np.median(extra)) if len(extra) else None,
                "transport_ms_p95": float(np.percentile(extra, 95)) if len(extra) else None,
                "wall_s": round(self.wall_s, 3),
                "round_trip_ms_median": float(np.median(ok)) if len(ok) else None,
                "round_trip_ms_p95": float(np.percentile(ok, 95)) if len(ok) else None,
                "t": ts,
                "controller_ms": [None if not math.isfinite(v) else round(v, 4) for v in ctrl],
                "round_trip_ms": [None if not math.isfinite(v) else round(v, 4)
                                  for v in self.round_trip_ms],
                "cmd_v": [round(c[0], 6) for c in self.commands],
                "cmd_w": [round(c[1], 6) for c in self.commands],
                **({"cmd_vy": [round(c[2], 6) for c in self.commands]}
                   if self.commands and len(self.commands[0]) > 2 else {})}


class SimNode(Node):
    """Publishes a :class:`SimRun`'s data and takes its commands (see the module)."""

    def __init__(self, setup: SimSetup, options: SimOptions, recorder: Any = None,
                 **kwargs: Any) -> None:
        super().__init__("fuzzydwa_sim", **kwargs)
        self.setup, self.options = setup, options
        self.recorder = recorder
        o = options
        self.clock_pub = self.create_publisher(Clock, "/clock", 10)
        self.scan_pub: Any = self.create_publisher(LaserScan, "scan", 10)
        self.odom_pub = self.create_publisher(Odometry, "odom", 10)
        self.map_pub = self.create_publisher(GridMsg, "map", LATCHED)
        # volatile, as RViz's: a goal tool's subscriber is volatile, and a transient-local
        # publisher would not reach it; sent again every cycle
        self.goal_pub = self.create_publisher(PoseStamped, "goal_pose", 10)
        self.obstacle_pub = self.create_publisher(M.MarkerArray, "obstacles", 10)
        cmd_type = TwistStamped if o.cmd_vel_stamped else Twist
        self.create_subscription(cmd_type, "cmd_vel", self._on_cmd, 10)
        # a controller's own cycle time, when it says it (fuzzydwa_controller does): what of
        # the round trip is the controller's, what DDS's
        self.controller_ms: dict[float, float] = {}
        self.create_subscription(M.DiagnosticArray, "diagnostics", self._on_diagnostics, 50)
        self.epoch = 0.0
        """Added to every stamp and the clock: 0 in lock-step; in real time the wall clock's
        time at the start, so a controller on the wall clock reads the stamps' ages right."""
        self._axes = len(robot_model(setup.robot).command_axes)
        self.command: tuple[float, ...] = (0.0,) * self._axes
        self.received = 0  # commands received so far

    def _on_cmd(self, msg: Any) -> None:
        tw = msg.twist if isinstance(msg, TwistStamped) else msg
        cmd = M.twist_command(tw, self._axes)  # linear.y: an omni robot's vy
        if not all(math.isfinite(c) for c in cmd):
            self.get_logger().error("cmd_vel ignored: not finite")
            return
        self.command = cmd
        self.received += 1
        if self.recorder is not None:
            self.recorder.write("cmd_vel", msg, self._t)

    def _on_diagnostics(self, msg: Any) -> None:
        for st in msg.status:
            values = {kv.key: kv.value for kv in st.values}
            if "cycle_ms" in values and values.get("mode") not in ("watchdog", "goal_reached"):
                try:
                    self.controller_ms[round(M.seconds(msg.header.stamp), 6)] = float(
                        values["cycle_ms"])
                except ValueError:
                    pass

    _t = 0.0

    def _pub(self, pub: Any, topic: str, msg: Any) -> None:
        pub.publish(msg)
        if self.recorder is not None:
            self.recorder.write(topic, msg, self._t)

    def publish_static(self) -> None:
        """The map (transient-local: a late controller still gets it)."""
        s = self.setup
        self._pub(self.map_pub, "map", M.grid_msg(0.0, s.world.known, self.options.frame))

    def publish_cycle(self, run: SimRun) -> None:
        """The cycle's clock, goal, scan, odometry and obstacles (after ``run.observe()``)."""
        o, t = self.options, self.epoch + run.t
        self._t = run.t
        clock = Clock()
        clock.clock = M.stamp(t)
        self._pub(self.clock_pub, "/clock", clock)
        self._pub(self.goal_pub, "goal_pose", M.pose_msg(t, self.setup.goal_xy, o.frame))
        if run.fresh:
            if self.scan_pub is not None and o.drop_scan_after_s is not None and \
                    run.t >= o.drop_scan_after_s - 1e-9:
                self.destroy_publisher(self.scan_pub)
                self.scan_pub = None
                self.get_logger().warning(f"scan publisher stopped at t = {run.t:.2f} s")
            scan = run.scan
            if self.scan_pub is not None and scan is not None:
                lidar = run._lidar.lidar.config if run._lidar is not None else None
                assert lidar is not None
                self._pub(self.scan_pub, "scan", M.scan_msg(t, scan.ranges, lidar,
                                                            o.laser_frame))
            pose = run.odometry if run.odometry is not None else run.pose
            cov = run._pose_model.covariance() if run._real else None
            self._pub(self.odom_pub, "odom", M.odom_msg(t, pose, run.velocity, cov, o.frame,
                                                        o.base_frame))
        w = self.setup.world
        if w.dynamic:
            self._pub(self.obstacle_pub, "obstacles",
                      M.marker_array(t, o.frame, obstacles=w.obstacles_at(run.t),
                                     ns_obstacles="obstacles",
                                     rgba_obstacles=(0.9, 0.3, 0.2, 0.8)))

    def controller_present(self) -> bool:
        """Whether something takes ``scan`` and gives ``cmd_vel``."""
        return (self.count_subscribers(self.resolve_topic_name("scan")) > 0
                and self.count_publishers(self.resolve_topic_name("cmd_vel")) > 0)


def _spin_until(executor: SingleThreadedExecutor, done: Any, deadline: float) -> bool:
    while not done():
        left = deadline - time.monotonic()
        if left <= 0:
            return False
        executor.spin_once(timeout_sec=min(left, 0.05))
    return True


def run_sim_node(setup: SimSetup, options: SimOptions, *, args: list[str] | None = None,
                 recorder: Any = None, log: Any = print) -> tuple[Episode, SimResult]:
    """One episode of ``setup`` as a ROS 2 node (the ``fuzzydwa ros2 sim`` command).

    Raises:
        FuzzyDWAError: no controller appeared within ``options.wait_s``.
    """
    from fuzzydwa.sim.simulator import Simulator

    rclpy.init(args=args)
    node = SimNode(setup, options, recorder)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    result = SimResult()
    try:
        node.publish_static()
        o = options
        if not _spin_until(executor, node.controller_present, time.monotonic() + o.wait_s):
            raise FuzzyDWAError(f"no controller subscribed to scan and publishing cmd_vel "
                                f"after {o.wait_s:g} s", "ros2 sim")
        run = Simulator(setup).start()
        dt = run.dt
        if not o.sync:
            node.epoch = time.time()
        t_wall0 = time.monotonic()
        first = True
        while not run.done:
            run.observe()
            before = node.received
            p0 = time.monotonic()
            node.publish_cycle(run)
            if o.sync:
                limit = o.wait_s if first else o.step_timeout_s
                got = _spin_until(executor, lambda b=before: node.received > b, p0 + limit)
                rt = (time.monotonic() - p0) * 1e3 if got else math.nan
                if not got:
                    result.missed += 1
            else:
                _spin_until(executor, lambda: False, t_wall0 + (run.step + 1) * dt / o.rate)
                rt = math.nan
            first = False
            cmd = node.command
            result.round_trip_ms.append(rt)
            result.commands.append(cmd)
            run.advance(Decision(cmd, PlanStatus.OK, setup.goal_xy, (),
                                 reverse_mps=max(0.0, -cmd[0])),
                        compute_ms=0.0 if math.isnan(rt) else rt)
        result.wall_s = time.monotonic() - t_wall0
        _spin_until(executor, lambda: False, time.monotonic() + 0.2)  # the last diagnostics
        result.controller_ms = dict(node.controller_ms)
        # the last state's clock, so a controller on sim time sees the episode end
        node._t = run.t
        clock = Clock()
        clock.clock = M.stamp(node.epoch + run.t)
        node.clock_pub.publish(clock)
        episode = run.episode(o.label)
        log(f"{setup.name} / seed {setup.seed}: {episode.outcome} in "
            f"{episode.metrics['time_s']:.1f} s simulated, {result.wall_s:.1f} s wall, "
            f"{result.missed} cycles without a command")
        return episode, result
    except (KeyboardInterrupt, ExternalShutdownException):
        raise FuzzyDWAError("interrupted before the episode ended", "ros2 sim") from None
    finally:
        executor.remove_node(node)
        node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()


def write_records(out_dir: Path, episode: Episode, result: SimResult, dt: float) -> list[Path]:
    """``run.json`` (as ``fuzzydwa run --out`` writes it) and ``ros2.json``."""
    out_dir.mkdir(parents=True, exist_ok=True)
    run_json = out_dir / "run.json"
    run_json.write_text(json.dumps(episode.to_dict(), allow_nan=False))
    ros_json = out_dir / "ros2.json"
    ros_json.write_text(json.dumps(result.to_dict(dt), allow_nan=False))
    return [run_json, ros_json]
