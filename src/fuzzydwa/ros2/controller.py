"""The ``fuzzydwa_controller`` node: a fuzzydwa planner on ROS 2 topics (imports rclpy).

Subscribes ``scan`` (sensor_msgs/LaserScan), ``odom`` (nav_msgs/Odometry), ``map``
(nav_msgs/OccupancyGrid, transient-local, optional: without it the map is unknown),
``goal_pose`` (geometry_msgs/PoseStamped) and ``plan`` (nav_msgs/Path: its last pose is the
goal; the planner plans its own route to it). Publishes ``cmd_vel`` (geometry_msgs/Twist, or
TwistStamped with ``cmd_vel_stamped``) every cycle, ``local_plan`` (nav_msgs/Path, the chosen
command rolled out), ``~/markers`` (visualization_msgs/MarkerArray: the chosen and, with
``publish_rollouts``, the evaluated rollouts, and the tracks) and ``diagnostics``
(diagnostic_msgs/DiagnosticArray: mode, status, weights, terms, cycle time).

An omni robot (``robot.model: omni``, e.g. ``robot.preset: ridgeback``) commands ``(v, w,
vy)``: ``vy``, its body-frame sideways speed, is ``cmd_vel``'s ``linear.y`` (0 for a two-axis
robot), and its velocity's ``vy`` is read from the odometry's ``twist.twist.linear.y``.

Bad input never raises out of a callback: a scan that cannot be read, a map that cannot, a
rejected parameter change are one logged line each (once per distinct problem), and the node
keeps running; the watchdog stops the robot while the data are missing.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from typing import Any

import rclpy
from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid as GridMsg
from nav_msgs.msg import Odometry, Path
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import LaserScan

from fuzzydwa.errors import FuzzyDWAError
from fuzzydwa.ros2 import messages as M
from fuzzydwa.ros2.core import ControllerCore, CycleResult, diagnostics
from fuzzydwa.ros2.params import (
    NODE_NAME,
    REBUILD_PARAMS,
    ControllerSettings,
    ParamSpec,
    check_value,
    param_specs,
)

__all__ = ["ControllerNode", "MAP_QOS", "descriptor"]

MAP_QOS = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     reliability=ReliabilityPolicy.RELIABLE)
"""The map's QoS (map_server's): a late subscriber still gets the last map."""

_TYPES = {"str": ParameterType.PARAMETER_STRING, "float": ParameterType.PARAMETER_DOUBLE,
          "int": ParameterType.PARAMETER_INTEGER, "bool": ParameterType.PARAMETER_BOOL,
          "float_list": ParameterType.PARAMETER_DOUBLE_ARRAY}


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """The ROS descriptor of a parameter: type, description, range, read-only."""
    d = ParameterDescriptor(name=spec.name, type=_TYPES[spec.kind], read_only=spec.read_only)
    d.description = spec.description
    if spec.choices:
        d.additional_constraints = "one of: " + ", ".join(spec.choices)
    if spec.kind == "float" and spec.low is not None and spec.high is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(spec.low),
                                                     to_value=float(spec.high), step=0.0)]
    if spec.kind == "int" and spec.low is not None and spec.high is not None:
        d.integer_range = [IntegerRange(from_value=int(spec.low), to_value=int(spec.high),
                                        step=1)]
    return d


def _value(p: Parameter) -> Any:
    v = p.value
    if p.type_ == Parameter.Type.DOUBLE_ARRAY:
        return [float(x) for x in v]
    return v


class ControllerNode(Node):
    """The controller node (see the module docstring).

    Args:
        settings: validated parameters (:func:`fuzzydwa.ros2.params.controller_settings`);
            they are declared as the node's parameters.
    """

    def __init__(self, settings: ControllerSettings, **kwargs: Any) -> None:
        super().__init__(NODE_NAME, **kwargs)
        self.settings = settings
        self.core = ControllerCore(settings)
        self._problems: set[str] = set()
        specs = param_specs(settings.robot, settings.window)
        for spec in specs:
            value = settings.values[spec.name]
            if spec.kind == "float_list":
                value = [float(v) for v in value]
            self.declare_parameter(spec.name, value, descriptor(spec))
        self._specs = {s.name: s for s in specs}
        self.add_pre_set_parameters_callback(self._pre_set)
        self.add_on_set_parameters_callback(self._on_set)
        s = settings
        self.frame = str(s["global_frame"])
        self.stamped = bool(s["cmd_vel_stamped"])
        cmd_type = TwistStamped if self.stamped else Twist
        self.cmd_pub = self.create_publisher(cmd_type, "cmd_vel", 10)
        self.plan_pub = self.create_publisher(Path, "local_plan", 10)
        self.marker_pub = self.create_publisher(M.MarkerArray, "~/markers", 10)
        self.diag_pub = self.create_publisher(M.DiagnosticArray, "diagnostics", 10)
        self.create_subscription(LaserScan, "scan", self._on_scan, qos_profile_sensor_data)
        self.create_subscription(Odometry, "odom", self._on_odom, 20)
        self.create_subscription(GridMsg, "map", self._on_map, MAP_QOS)
        self.create_subscription(PoseStamped, "goal_pose", self._on_goal, 10)
        self.create_subscription(Path, "plan", self._on_plan, 10)
        self.cycle_on = str(s["cycle_on"])
        self._scan_wait = float(s["scan_wait_s"])
        self._pending: Any = None  # cycle_on odom: the timer waiting for a scan
        self._last_odom_t = -math.inf
        self._map_topic = self.resolve_topic_name("map")
        self._owed: float | None = None  # cycle_on odom: a cycle asked for, not yet run
        period = 1.0 / float(s["controller_frequency"])
        # timer: the cycles; odom: the watchdog's check while nothing arrives (wall clock,
        # so it runs when the data and a simulator's clock have stopped alike)
        if self.cycle_on == "timer":
            self.create_timer(period, self._on_timer)
        else:
            self.create_timer(period, self._on_watch,
                              clock=Clock(clock_type=ClockType.STEADY_TIME))
        self._wall_last = time.monotonic()
        self.last: CycleResult | None = None
        self.get_logger().info(
            f"{s.planner} at {float(s['controller_frequency']):g} Hz ({self.cycle_on}), "
            f"watchdog {float(s['watchdog_s']):g} s, cmd_vel "
            f"{'TwistStamped' if self.stamped else 'Twist'}")

    # -- problems: one line each, once ------------------------------------------------------
    def problem(self, text: str) -> None:
        """Log ``text`` as one error line, once per distinct text."""
        if text not in self._problems:
            self._problems.add(text)
            self.get_logger().error(text)

    # -- parameters ---------------------------------------------------------------------------
    def _pre_set(self, params: list[Parameter]) -> list[Parameter]:
        """Log a change that the descriptors will refuse (ROS refuses it without a line)."""
        for p in params:
            spec = self._specs.get(p.name)
            if spec is None:
                continue
            if spec.read_only:
                self.get_logger().error(f"parameter change rejected: {NODE_NAME}: {p.name} is "
                                        f"read-only at run time")
                continue
            try:
                check_value(spec, _value(p))
            except FuzzyDWAError as exc:
                self.get_logger().error(f"parameter change rejected: {exc}")
        return params

    def _each_valid(self, changes: Mapping[str, Any]) -> bool:
        try:
            for name, value in changes.items():
                check_value(self._specs[name], value)
        except FuzzyDWAError:
            return False
        return True

    def _on_set(self, params: list[Parameter]) -> SetParametersResult:
        changes: dict[str, Any] = {}
        for p in params:
            spec = self._specs.get(p.name)
            if spec is None:
                continue  # ROS's own (use_sim_time, qos overrides)
            changes[p.name] = _value(p)
        if not changes:
            return SetParametersResult(successful=True)
        try:
            new = self.settings.with_values(changes)
        except FuzzyDWAError as exc:
            if self._each_valid(changes):  # else _pre_set has logged it
                self.get_logger().error(f"parameter change rejected: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        self.settings = new
        if any(k in REBUILD_PARAMS for k in changes):
            self.core.configure(new)
            self.get_logger().info(f"parameters changed ({', '.join(sorted(changes))}): "
                                   f"planner rebuilt")
        return SetParametersResult(successful=True)

    # -- inputs -------------------------------------------------------------------------------
    def _on_scan(self, msg: LaserScan) -> None:
        try:
            self.core.on_scan(M.scan_data(msg), self.resolve_topic_name("scan"))
        except FuzzyDWAError as exc:
            self.problem(f"scan ignored: {exc}")
            return
        self._wall_last = time.monotonic()
        if self._pending is not None and self.core.odom is not None and \
                self.core.scan is not None and self.core.scan.time_s >= self.core.odom.time_s:
            self._cancel_pending()
            self._run(self.core.odom.time_s)

    def _on_odom(self, msg: Odometry) -> None:
        odom = M.odom_data(msg)
        if not all(math.isfinite(v) for v in (*odom.pose, *odom.velocity)):
            self.problem(f"{self.resolve_topic_name('odom')}: odometry ignored: not finite")
            return
        self.core.on_odom(odom)
        if self.cycle_on != "odom" or odom.time_s <= self._last_odom_t:
            return
        self._last_odom_t = odom.time_s
        scan = self.core.scan
        if scan is not None and scan.time_s >= odom.time_s:
            self._run(odom.time_s)
        elif self._scan_wait <= 0:
            self._run(odom.time_s)
        else:
            self._cancel_pending()
            self._pending = self.create_timer(self._scan_wait, self._on_scan_wait,
                                              clock=Clock(clock_type=ClockType.STEADY_TIME))

    def _cancel_pending(self) -> None:
        if self._pending is not None:
            self._pending.cancel()
            self.destroy_timer(self._pending)
            self._pending = None

    def _on_scan_wait(self) -> None:
        self._cancel_pending()
        if self.core.odom is not None:
            self._run(self.core.odom.time_s)  # with the last scan: older, maybe stale

    def _on_map(self, msg: GridMsg) -> None:
        try:
            grid = M.grid_of(msg, self._map_topic)
        except FuzzyDWAError as exc:
            self.problem(f"map ignored: {exc}")
            return
        self.core.set_map(grid)
        self.get_logger().info(f"map {grid.shape[1]} x {grid.shape[0]} at "
                               f"{grid.resolution_m:g} m")
        self._pay_owed()

    def _pay_owed(self) -> None:
        """cycle_on odom: run the cycle an odometry message asked for before all was there."""
        if self._owed is not None and self.core.ready:
            self._run(self._owed)

    def _on_goal(self, msg: PoseStamped) -> None:
        self._set_goal(msg.pose.position.x, msg.pose.position.y, msg.header.frame_id)

    def _on_plan(self, msg: Path) -> None:
        if not msg.poses:
            self.problem(f"{self.resolve_topic_name('plan')}: empty path ignored")
            return
        p = msg.poses[-1]
        self._set_goal(p.pose.position.x, p.pose.position.y, msg.header.frame_id or
                       p.header.frame_id)

    def _set_goal(self, x: float, y: float, frame: str) -> None:
        if not (math.isfinite(x) and math.isfinite(y)):
            self.problem("goal ignored: not finite")
            return
        if frame and frame != self.frame:
            self.problem(f"goal in frame '{frame}' taken as '{self.frame}' (no tf here)")
        if self.core.goal != (float(x), float(y)):
            self.core.set_goal((x, y))
            self.get_logger().info(f"goal ({x:.2f}, {y:.2f})")
        self._pay_owed()

    # -- cycles -------------------------------------------------------------------------------
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_timer(self) -> None:
        self._run(self._now())

    def _on_watch(self) -> None:
        """cycle_on odom: zero velocity when nothing has come for longer than the watchdog."""
        if self.core.ready and time.monotonic() - self._wall_last > float(
                self.settings["watchdog_s"]):
            self._publish_cmd((0.0, 0.0), self._now())

    def _run(self, now: float) -> None:
        if self.core.known is None and self.count_publishers(self._map_topic) > 0:
            # a map is on its way (transient-local): plan on it, not without it
            self._owed = now if self.cycle_on == "odom" else None
            return
        try:
            result = self.core.cycle(now)
        except FuzzyDWAError as exc:
            self.problem(f"cycle failed: {exc}")
            self._publish_cmd((0.0, 0.0), now)
            return
        if result is None:
            self._owed = now if self.cycle_on == "odom" else None
            return
        self._owed = None
        self._wall_last = time.monotonic()
        self.last = result
        self._publish_cmd(result.command, now)
        self.plan_pub.publish(M.path_msg(now, result.local_plan, self.frame))
        rollouts = None
        d = result.decision
        if d is not None and d.rollouts is not None:
            rollouts = list(d.rollouts[0])
        tracks = result.perceived.obstacles if result.perceived is not None else None
        self.marker_pub.publish(M.marker_array(now, self.frame, chosen=result.local_plan,
                                               rollouts=rollouts, obstacles=tracks))
        self.diag_pub.publish(M.diagnostics_msg(now, f"{NODE_NAME}: {self.settings.planner}",
                                                diagnostics(result),
                                                ok=result.mode != "watchdog",
                                                message=result.mode))

    def _publish_cmd(self, command: tuple[float, ...], now: float) -> None:
        """Publish ``command`` on cmd_vel: ``(v, w)``, or an omni robot's ``(v, w, vy)``.

        ``vy`` is ``linear.y`` (0 for a two-axis command).
        """
        if self.stamped:
            m = TwistStamped()
            m.header.stamp = M.stamp(now)
            m.header.frame_id = str(self.settings["robot_base_frame"])
            M.set_twist(m.twist, command)
        else:
            m = M.set_twist(Twist(), command)
        self.cmd_pub.publish(m)


def spin_controller(settings: ControllerSettings, *, args: list[str] | None = None,
                    overrides: Mapping[str, Any] | None = None,
                    use_sim_time: bool = False) -> None:
    """Run the node until interrupted (the ``fuzzydwa ros2 controller`` command)."""
    from rclpy.executors import ExternalShutdownException

    rclpy.init(args=args)
    node = None
    try:
        node = ControllerNode(settings, parameter_overrides=[
            Parameter("use_sim_time", Parameter.Type.BOOL, bool(use_sim_time))])
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
