"""Conversions between the project's types and ROS 2 messages (imports the message packages).

Frames: the simulator's world frame is ``map`` and, its odometry drifting from the truth
only under realism, ``odom`` is the same frame at the start; poses and maps are sent in the
controller's ``global_frame`` (``odom`` by default, as Nav2's local costmap).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence

import numpy as np
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import Point, PoseStamped, Quaternion, Twist
from nav_msgs.msg import OccupancyGrid as GridMsg
from nav_msgs.msg import Odometry, Path
from numpy.typing import NDArray
from sensor_msgs.msg import LaserScan
from visualization_msgs.msg import Marker, MarkerArray

from fuzzydwa.ros2.core import OdomData, ScanData
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.lidar import LidarConfig
from fuzzydwa.world.world import ObstacleState

__all__ = ["stamp", "seconds", "quaternion", "yaw_of", "scan_msg", "scan_data", "odom_msg",
           "odom_data", "set_twist", "twist_command", "grid_msg", "grid_of", "path_msg",
           "pose_msg", "marker_array", "diagnostics_msg", "OCCUPIED", "FREE", "UNKNOWN"]

OCCUPIED, FREE, UNKNOWN = 100, 0, -1
"""nav_msgs/OccupancyGrid cell values."""


def stamp(t: float) -> Time:
    """A ``builtin_interfaces/Time`` of ``t`` seconds (nanosecond rounding)."""
    ns = int(round(t * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def seconds(msg_stamp: Time) -> float:
    """Seconds of a ``builtin_interfaces/Time``."""
    return float(msg_stamp.sec) + 1e-9 * float(msg_stamp.nanosec)


def quaternion(theta: float) -> Quaternion:
    """The rotation by ``theta`` about z."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * theta), w=math.cos(0.5 * theta))


def yaw_of(q: Quaternion) -> float:
    """The yaw of a quaternion."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def scan_msg(t: float, ranges: NDArray[np.float64], lidar: LidarConfig, frame: str
             ) -> LaserScan:
    """A LaserScan of ``ranges`` from ``lidar`` (``+inf``: no return, ``-inf``: too close)."""
    m = LaserScan()
    m.header.stamp = stamp(t)
    m.header.frame_id = frame
    m.angle_min = float(lidar.angle_min)
    m.angle_max = float(lidar.angle_max)
    m.angle_increment = float(lidar.angle_increment)
    m.time_increment = 0.0
    m.scan_time = float(lidar.scan_time_s)
    m.range_min = float(lidar.min_range_m)
    m.range_max = float(lidar.max_range_m)
    m.ranges = np.asarray(ranges, dtype=np.float32)
    return m


def scan_data(m: LaserScan) -> ScanData:
    """The arrays of a LaserScan."""
    return ScanData(seconds(m.header.stamp), np.asarray(m.ranges, dtype=np.float64),
                    float(m.angle_min), float(m.angle_max), float(m.angle_increment),
                    float(m.range_min), float(m.range_max))


def odom_msg(t: float, pose: Sequence[float], velocity: Sequence[float],
             covariance: NDArray[np.float64] | None, frame: str, child: str) -> Odometry:
    """An Odometry of ``pose`` ``(x, y, theta)`` and ``velocity`` ``(v, w)`` or ``(v, w, vy)``.

    ``vy`` (an omni robot's body-frame sideways speed) is the twist's ``linear.y`` (0 without).

    ``covariance``: ``(3, 3)`` of ``(x, y, theta)``, written to the x, y and yaw entries.
    """
    m = Odometry()
    m.header.stamp = stamp(t)
    m.header.frame_id = frame
    m.child_frame_id = child
    m.pose.pose.position.x, m.pose.pose.position.y = float(pose[0]), float(pose[1])
    m.pose.pose.orientation = quaternion(float(pose[2]))
    set_twist(m.twist.twist, velocity)
    if covariance is not None:
        c = np.zeros((6, 6))
        idx = (0, 1, 5)
        c[np.ix_(idx, idx)] = np.asarray(covariance, dtype=float)[:3, :3]
        m.pose.covariance = c.reshape(-1)
    return m


def odom_data(m: Odometry) -> OdomData:
    """The numbers of an Odometry: its pose's yaw, its own theta kept as given.

    The velocity is ``(v, w, vy)``, ``vy`` the twist's ``linear.y`` (the controller keeps the
    axes its robot model has: :meth:`fuzzydwa.ros2.core.ControllerCore.cycle`).

    The covariance is read when it is not all zero (ROS's "unknown").
    """
    p = m.pose.pose
    cov = np.asarray(m.pose.covariance, dtype=float).reshape(6, 6)
    c3 = cov[np.ix_((0, 1, 5), (0, 1, 5))] if cov.any() else None
    return OdomData(seconds(m.header.stamp), (float(p.position.x), float(p.position.y),
                                              yaw_of(p.orientation)),
                    twist_command(m.twist.twist, 3), c3)


def set_twist(tw: Twist, command: Sequence[float]) -> Twist:
    """``tw`` set to ``command`` ``(v, w)`` or ``(v, w, vy)``.

    ``linear.x`` and ``angular.z``, and ``linear.y`` the body-frame sideways speed of an omni
    robot (REP 103's y, to the left; 0 for a two-axis command).
    """
    tw.linear.x, tw.angular.z = float(command[0]), float(command[1])
    tw.linear.y = float(command[2]) if len(command) > 2 else 0.0
    return tw


def twist_command(tw: Twist, axes: int) -> tuple[float, ...]:
    """The command of a Twist on ``axes`` axes: ``(v, w)``, or ``(v, w, vy)`` for 3 (omni).

    A two-axis robot ignores ``linear.y``.
    """
    cmd = (float(tw.linear.x), float(tw.angular.z), float(tw.linear.y))
    return cmd[:axes]


def grid_msg(t: float, grid: OccupancyGrid, frame: str) -> GridMsg:
    """A nav_msgs/OccupancyGrid of ``grid`` (occupied 100, free 0)."""
    m = GridMsg()
    m.header.stamp = stamp(t)
    m.header.frame_id = frame
    h, w = grid.shape
    m.info.resolution = float(grid.resolution_m)
    m.info.width, m.info.height = int(w), int(h)
    m.info.origin.position.x = float(grid.origin_xy_m[0])
    m.info.origin.position.y = float(grid.origin_xy_m[1])
    m.info.origin.orientation.w = 1.0
    m.data = np.where(grid.occupied, OCCUPIED, FREE).astype(np.int8).reshape(-1)
    return m


def grid_of(m: GridMsg, source: str = "/map", *, unknown_occupied: bool = False
            ) -> OccupancyGrid:
    """The OccupancyGrid of a map message: cells >= 50 occupied.

    Unknown cells (-1) are free unless ``unknown_occupied`` (the planner then plans through
    them, as Nav2's ``allow_unknown``). The map's rotation is not read (the project's grids are
    axis-aligned).

    Raises:
        MapError: an empty map or a resolution that is not positive.
    """
    w, h = int(m.info.width), int(m.info.height)
    data = np.asarray(m.data, dtype=np.int16)
    from fuzzydwa.errors import MapError

    if w * h == 0 or data.size != w * h:
        raise MapError(f"{data.size} cells for a {w} x {h} map", source)
    cells = data.reshape(h, w)
    occ = cells >= 50
    if unknown_occupied:
        occ |= cells < 0
    # float32 resolution: the map's own grid, to the float32 the message carries
    res = float(np.float32(m.info.resolution))
    res = float(f"{res:.7g}")
    return OccupancyGrid(occ, res, (float(m.info.origin.position.x),
                                    float(m.info.origin.position.y)), source)


def pose_msg(t: float, xy: Sequence[float] | NDArray[np.float64], frame: str,
             theta: float = 0.0) -> PoseStamped:
    """A PoseStamped at ``xy``."""
    m = PoseStamped()
    m.header.stamp = stamp(t)
    m.header.frame_id = frame
    m.pose.position.x, m.pose.position.y = float(xy[0]), float(xy[1])
    m.pose.orientation = quaternion(theta)
    return m


def path_msg(t: float, points: NDArray[np.float64], frame: str) -> Path:
    """A Path through ``points`` ``(n, 2)``."""
    m = Path()
    m.header.stamp = stamp(t)
    m.header.frame_id = frame
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    heads = np.zeros(len(pts))
    if len(pts) > 1:
        d = np.diff(pts, axis=0)
        heads[:-1] = np.arctan2(d[:, 1], d[:, 0])
        heads[-1] = heads[-2]
    m.poses = [pose_msg(t, p, frame, float(th)) for p, th in zip(pts, heads, strict=True)]
    return m


def _marker(t: float, frame: str, ns: str, mid: int, kind: int,
            rgba: tuple[float, float, float, float]) -> Marker:
    mk = Marker()
    mk.header.stamp = stamp(t)
    mk.header.frame_id = frame
    mk.ns, mk.id, mk.type, mk.action = ns, mid, kind, Marker.ADD
    mk.pose.orientation.w = 1.0
    mk.color.r, mk.color.g, mk.color.b, mk.color.a = rgba
    return mk


def marker_array(t: float, frame: str, *, chosen: NDArray[np.float64] | None = None,
                 rollouts: Iterable[NDArray[np.float32]] | None = None,
                 obstacles: ObstacleState | None = None, ns_obstacles: str = "tracks",
                 rgba_obstacles: tuple[float, float, float, float] = (0.55, 0.2, 0.85, 0.6)
                 ) -> MarkerArray:
    """Markers of a cycle: the chosen rollout, the evaluated ones, obstacles (tracks or truth).

    Every namespace is cleared first (``DELETEALL``), so a marker of an earlier cycle that is
    not drawn again does not linger.
    """
    out = MarkerArray()
    clear = Marker()
    clear.action = Marker.DELETEALL
    clear.header.frame_id = frame
    out.markers.append(clear)
    if chosen is not None and len(chosen) > 1:
        mk = _marker(t, frame, "chosen", 0, Marker.LINE_STRIP, (0.1, 0.8, 0.2, 1.0))
        mk.scale.x = 0.04
        mk.points = [Point(x=float(x), y=float(y), z=0.05) for x, y in chosen]
        out.markers.append(mk)
    if rollouts is not None:
        mk = _marker(t, frame, "rollouts", 0, Marker.LINE_LIST, (0.3, 0.5, 0.9, 0.35))
        mk.scale.x = 0.01
        for path in rollouts:
            p = np.asarray(path, dtype=float)
            for a, b in zip(p[:-1], p[1:], strict=True):
                mk.points.append(Point(x=float(a[0]), y=float(a[1]), z=0.02))
                mk.points.append(Point(x=float(b[0]), y=float(b[1]), z=0.02))
        out.markers.append(mk)
    if obstacles is not None:
        for k in range(len(obstacles)):
            kind = Marker.CUBE if bool(obstacles.is_square[k]) else Marker.CYLINDER
            mk = _marker(t, frame, ns_obstacles, int(obstacles.index[k]), kind,
                         rgba_obstacles)
            mk.pose.position.x = float(obstacles.position[k, 0])
            mk.pose.position.y = float(obstacles.position[k, 1])
            mk.pose.position.z = 0.2
            d = 2.0 * float(obstacles.size[k])
            mk.scale.x, mk.scale.y, mk.scale.z = d, d, 0.4
            out.markers.append(mk)
            vx, vy = (float(v) for v in obstacles.velocity[k])
            if math.hypot(vx, vy) > 1e-3:
                ar = _marker(t, frame, f"{ns_obstacles}_velocity", int(obstacles.index[k]),
                             Marker.ARROW, rgba_obstacles)
                x0, y0 = mk.pose.position.x, mk.pose.position.y
                ar.points = [Point(x=x0, y=y0, z=0.45), Point(x=x0 + vx, y=y0 + vy, z=0.45)]
                ar.scale.x, ar.scale.y, ar.scale.z = 0.03, 0.08, 0.1
                out.markers.append(ar)
    return out


def diagnostics_msg(t: float, name: str, values: Mapping[str, str], *, ok: bool = True,
                    message: str = "") -> DiagnosticArray:
    """A DiagnosticArray with one status of ``values``."""
    m = DiagnosticArray()
    m.header.stamp = stamp(t)
    st = DiagnosticStatus()
    st.level = DiagnosticStatus.OK if ok else DiagnosticStatus.WARN
    st.name = name
    st.message = message
    st.values = [KeyValue(key=str(k), value=str(v)) for k, v in values.items()]
    m.status = [st]
    return m
