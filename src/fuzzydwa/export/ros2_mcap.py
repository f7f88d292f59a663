"""ROS 2 messages in MCAP (extra ``[mcap]``; ``mcap-ros2-support`` encodes CDR without ROS).

Two writers of ``ros2msg`` schemas (:data:`fuzzydwa.export.ros2_schemas.MSGDEFS`) and CDR
messages, the encoding rosbag2 records and Foxglove and ``ros2 bag``'s MCAP reader read:

* :class:`TopicRecorder`: what the ROS 2 simulator node publishes and receives, message by
  message (``fuzzydwa ros2 sim --mcap``; rclpy serialises them).
* :func:`ros2_channels`: an episode's ROS 2 topics beside the Foxglove JSON ones of
  ``run --mcap`` (:mod:`fuzzydwa.export.mcap`): ``/odom`` (nav_msgs/Odometry, the true pose
  and velocity per instant), ``/cmd_vel`` (geometry_msgs/Twist, each cycle's command as
  applied), ``/plan`` (nav_msgs/Path, each route the planner took), ``/scan``
  (sensor_msgs/LaserScan per instant, cast noise-free from the true pose with the run's
  lidar, rplidar-a2 under ``perception: ideal``: the scan the pose saw, not the noisy one the
  planner got) and ``/obstacles`` (visualization_msgs/MarkerArray of the moving obstacles).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from fuzzydwa.export.ros2_schemas import MSGDEFS
from fuzzydwa.sim.episode import Episode
from fuzzydwa.sim.simulator import SimSetup

__all__ = ["TopicRecorder", "ros2_channels", "ROS2_TOPICS", "ros_stamp"]

ROS2_TOPICS: Mapping[str, str] = MappingProxyType({
    "/odom": "nav_msgs/msg/Odometry", "/cmd_vel": "geometry_msgs/msg/Twist",
    "/plan": "nav_msgs/msg/Path", "/scan": "sensor_msgs/msg/LaserScan",
    "/obstacles": "visualization_msgs/msg/MarkerArray"})
"""The ROS 2 topics of ``run --mcap`` and their types."""

_TYPES_BY_MSG = {"LaserScan": "sensor_msgs/msg/LaserScan", "Odometry": "nav_msgs/msg/Odometry",
                 "Twist": "geometry_msgs/msg/Twist",
                 "TwistStamped": "geometry_msgs/msg/TwistStamped", "Path": "nav_msgs/msg/Path",
                 "MarkerArray": "visualization_msgs/msg/MarkerArray",
                 "OccupancyGrid": "nav_msgs/msg/OccupancyGrid",
                 "PoseStamped": "geometry_msgs/msg/PoseStamped",
                 "Clock": "rosgraph_msgs/msg/Clock",
                 "DiagnosticArray": "diagnostic_msgs/msg/DiagnosticArray"}


def ros_stamp(t: float) -> dict[str, int]:
    """A ``builtin_interfaces/Time`` as a dict."""
    ns = int(round(t * 1e9))
    return {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000}


class TopicRecorder:
    """Record ROS 2 messages (rclpy objects) to an MCAP file, each at a simulated time.

    Args:
        path: the file.
    """

    def __init__(self, path: str | Path) -> None:
        from mcap.writer import Writer

        from fuzzydwa import __version__

        p = Path(path)
        if p.parent != Path(""):
            p.parent.mkdir(parents=True, exist_ok=True)
        self._file = p.open("wb")
        self._writer = Writer(self._file)
        self._writer.start(profile="ros2", library=f"fuzzydwa {__version__}")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._seq: dict[str, int] = {}
        self.messages = 0

    def write(self, topic: str, msg: Any, t: float) -> None:
        """Write ``msg`` on ``topic`` at simulated time ``t`` (s)."""
        from rclpy.serialization import serialize_message

        name = type(msg).__name__
        datatype = _TYPES_BY_MSG[name]
        topic = topic if topic.startswith("/") else f"/{topic}"
        if datatype not in self._schemas:
            self._schemas[datatype] = self._writer.register_schema(
                name=datatype, encoding="ros2msg", data=MSGDEFS[datatype].encode())
        if topic not in self._channels:
            self._channels[topic] = self._writer.register_channel(
                topic=topic, message_encoding="cdr", schema_id=self._schemas[datatype])
            self._seq[topic] = 0
        ns = int(round(t * 1e9))
        self._writer.add_message(channel_id=self._channels[topic], log_time=ns,
                                 publish_time=ns, sequence=self._seq[topic],
                                 data=serialize_message(msg))
        self._seq[topic] += 1
        self.messages += 1

    def close(self) -> None:
        """Finish the file."""
        if not self._file.closed:
            self._writer.finish()
            self._file.close()


def _quat(theta: float) -> dict[str, float]:
    return {"x": 0.0, "y": 0.0, "z": math.sin(0.5 * theta), "w": math.cos(0.5 * theta)}


def _pose_stamped(t: float, frame: str, x: float, y: float, th: float = 0.0) -> dict[str, Any]:
    return {"header": {"stamp": ros_stamp(t), "frame_id": frame},
            "pose": {"position": {"x": x, "y": y, "z": 0.0}, "orientation": _quat(th)}}


def _lidar_of(setup: SimSetup) -> Any:
    from fuzzydwa.perception.pipeline import lidar_with
    from fuzzydwa.world.lidar import lidar_preset

    r = setup.realism
    return lidar_with(lidar_preset(r.lidar), r.lidar_dropout or None)


def ros2_channels(episode: Episode, setup: SimSetup, frame: str, robot_frame: str
                  ) -> Iterator[tuple[str, float, dict[str, Any]]]:
    """The episode's ROS 2 messages in time order: ``(topic, t, message as a dict)``."""
    from fuzzydwa.world.lidar import Lidar

    s = episode.series
    ts = np.asarray(s["t"], dtype=float)
    lidar = Lidar(_lidar_of(setup))
    c = lidar.config
    world = setup.world
    log = episode.routes
    routes: list[tuple[int, np.ndarray]] = []
    if log is not None and len(log):
        routes = [(int(log.cycles[r]), log.path(r)) for r in range(len(log))]
    elif episode.global_path is not None and len(episode.global_path) > 1:
        routes = [(0, np.asarray(episode.global_path))]
    nxt = 0
    for i, t in enumerate(ts.tolist()):
        x, y, th = float(s["x"][i]), float(s["y"][i]), float(s["theta"][i])
        while nxt < len(routes) and routes[nxt][0] <= i:
            pts = np.asarray(routes[nxt][1], dtype=float).reshape(-1, 2)
            yield "/plan", t, {"header": {"stamp": ros_stamp(t), "frame_id": frame},
                               "poses": [_pose_stamped(t, frame, float(px), float(py))
                                         for px, py in pts]}
            nxt += 1
        yield "/odom", t, {
            "header": {"stamp": ros_stamp(t), "frame_id": frame}, "child_frame_id": robot_frame,
            "pose": {"pose": {"position": {"x": x, "y": y, "z": 0.0}, "orientation": _quat(th)},
                     "covariance": [0.0] * 36},
            "twist": {"twist": {"linear": {"x": float(s["v"][i]), "y": _vy(s, i), "z": 0.0},
                                "angular": {"x": 0.0, "y": 0.0, "z": float(s["w"][i])}},
                      "covariance": [0.0] * 36}}
        scan = lidar.scan_world(world, (x, y, th), t, None)
        ranges = np.where(np.isfinite(scan.ranges), scan.ranges,
                          np.where(scan.ranges > 0, np.inf, -np.inf)).astype(np.float32)
        yield "/scan", t, {"header": {"stamp": ros_stamp(t), "frame_id": "laser"},
                           "angle_min": c.angle_min, "angle_max": c.angle_max,
                           "angle_increment": c.angle_increment, "time_increment": 0.0,
                           "scan_time": c.scan_time_s, "range_min": c.min_range_m,
                           "range_max": c.max_range_m, "ranges": ranges.tolist(),
                           "intensities": []}
        if world.dynamic:
            moving = world.obstacles_at(t)
            markers = [{"header": {"stamp": ros_stamp(t), "frame_id": frame}, "action": 3}]
            for k in range(len(moving)):
                d = 2.0 * float(moving.size[k])
                markers.append({
                    "header": {"stamp": ros_stamp(t), "frame_id": frame}, "ns": "obstacles",
                    "id": int(moving.index[k]), "type": 1 if moving.is_square[k] else 3,
                    "action": 0,
                    "pose": {"position": {"x": float(moving.position[k, 0]),
                                          "y": float(moving.position[k, 1]), "z": 0.2},
                             "orientation": _quat(0.0)},
                    "scale": {"x": d, "y": d, "z": 0.4},
                    "color": {"r": 0.9, "g": 0.15, "b": 0.15, "a": 0.9}})
            yield "/obstacles", t, {"markers": markers}
        if i + 1 < len(ts):  # the command of cycle i + 1, decided at t_i
            yield "/cmd_vel", t, {"linear": {"x": float(s["v"][i + 1]), "y": _vy(s, i + 1),
                                             "z": 0.0},
                                  "angular": {"x": 0.0, "y": 0.0, "z": float(s["w"][i + 1])}}


def _vy(series: Mapping[str, Any], i: int) -> float:
    """The sideways speed of state ``i`` (a holonomic robot model's ``vy`` series; else 0)."""
    vy = series.get("vy")
    return 0.0 if vy is None else float(vy[i])


def register_ros2(writer: Any, topics: list[str]
                  ) -> tuple[dict[str, int], dict[str, Callable[[Any], bytes]]]:
    """Register the ROS 2 schemas and channels of ``topics`` on an MCAP ``writer``.

    Returns the channel ids and each topic's CDR encoder.
    """
    from mcap_ros2._dynamic import serialize_dynamic

    channels: dict[str, int] = {}
    encoders: dict[str, Callable[[Any], bytes]] = {}
    schema_ids: dict[str, int] = {}
    for topic in topics:
        dt = ROS2_TOPICS[topic]
        if dt not in schema_ids:
            schema_ids[dt] = writer.register_schema(name=dt, encoding="ros2msg",
                                                    data=MSGDEFS[dt].encode())
        channels[topic] = writer.register_channel(topic=topic, message_encoding="cdr",
                                                  schema_id=schema_ids[dt])
        encoders[topic] = serialize_dynamic(dt, MSGDEFS[dt])[dt]
    return channels, encoders
