"""ROS 2 messages in MCAP: the schemas are ROS's own, and the messages decode to the episode."""

from __future__ import annotations

import importlib.util
import os
from pathlib import Path

import numpy as np
import pytest

from fuzzydwa.export.mcap import write_episode_mcap
from fuzzydwa.export.ros2_schemas import MSGDEFS, msgdef_from_share
from fuzzydwa.scenario import load_scenario
from fuzzydwa.study.run import simulate


def _share() -> Path | None:
    spec = importlib.util.find_spec("sensor_msgs")
    if spec is None or not spec.submodule_search_locations:
        return None
    # the wheels install share/ beside lib/ of the environment
    for base in Path(next(iter(spec.submodule_search_locations))).parents:
        if (base / "share" / "sensor_msgs" / "msg" / "LaserScan.msg").is_file():
            return base / "share"
    return None


def test_embedded_definitions_are_the_installed_ros_ones() -> None:
    share = _share()
    if share is None:
        if os.environ.get("FUZZYDWA_REQUIRE_ROS2"):
            pytest.fail("the ROS 2 message packages are required here")
        pytest.skip("ROS 2 message packages not installed (extra [ros2])")
    for datatype, text in MSGDEFS.items():
        assert msgdef_from_share(datatype, share) == text, datatype


def test_run_mcap_ros2_topics_decode_to_the_episode(tiny_room, tmp_path: Path) -> None:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    sc = load_scenario(tiny_room("ros2-mcap"))
    episode, setup = simulate(sc, "fuzzy-dwa", 0)  # a planner with a route
    out = tmp_path / "ep.mcap"
    write_episode_mcap(out, episode, setup)
    got: dict[str, list] = {}
    with out.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, ros in reader.iter_decoded_messages(
                topics=["/odom", "/cmd_vel", "/scan", "/plan", "/obstacles"]):
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            got.setdefault(channel.topic, []).append((message.log_time, ros))
    s = episode.series
    n = len(s["t"])
    assert len(got["/odom"]) == n and len(got["/scan"]) == n
    assert len(got["/cmd_vel"]) == n - 1
    xs = np.array([m.pose.pose.position.x for _, m in got["/odom"]])
    np.testing.assert_allclose(xs, s["x"])
    np.testing.assert_allclose([m.linear.x for _, m in got["/cmd_vel"]], s["v"][1:])
    scan = got["/scan"][0][1]
    assert len(scan.ranges) == int(round((scan.angle_max - scan.angle_min)
                                         / scan.angle_increment)) + 1
    assert np.isfinite(np.asarray(scan.ranges)).any()  # the room's walls are in range
    assert got["/plan"] and len(got["/plan"][0][1].poses) > 1
    assert {m.id for m in got["/obstacles"][0][1].markers[1:]} == {0, 1}


def _require_ros_types() -> None:
    if importlib.util.find_spec("rclpy") is not None:
        return
    if os.environ.get("FUZZYDWA_REQUIRE_ROS2"):
        pytest.fail("rclpy is required here (FUZZYDWA_REQUIRE_ROS2) but not installed")
    pytest.skip("rclpy not installed (extra [ros2])")


def _validate(path: Path) -> dict[str, int]:
    """Check ``path`` as a standard MCAP reader would and return each topic's message count.

    The whole file is read record by record with every CRC checked (chunks, data section,
    summary); the summary has a schema for every channel and statistics equal to the messages
    found; every message decodes: a ``cdr`` one with mcap-ros2-support from its embedded
    ``ros2msg`` schema and with ROS 2's own deserialiser (rclpy) into the installed message
    class of the schema's name, to the same values; a ``json`` one as JSON.
    """
    import json

    from mcap import records
    from mcap.reader import make_reader
    from mcap.stream_reader import StreamReader
    from mcap_ros2.decoder import DecoderFactory
    from rclpy.serialization import deserialize_message

    with path.open("rb") as f:
        kinds = [type(r) for r in StreamReader(f, validate_crcs=True).records]
    assert kinds[0] is records.Header and kinds[-1] is records.Footer
    assert records.DataEnd in kinds and records.Statistics in kinds
    counts: dict[int, int] = {}
    times: list[int] = []
    factory = DecoderFactory()
    with path.open("rb") as f:
        reader = make_reader(f, validate_crcs=True)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        assert summary.chunk_indexes, "no chunk index: readers cannot seek"
        for ch in summary.channels.values():
            assert ch.schema_id in summary.schemas, ch.topic
        for schema, channel, message in reader.iter_messages():
            counts[channel.id] = counts.get(channel.id, 0) + 1
            times.append(message.log_time)
            if channel.message_encoding == "cdr":
                assert schema.encoding == "ros2msg", channel.topic
                ours = factory.decoder_for("cdr", schema)(message.data)
                pkg, _, name = schema.name.split("/")  # e.g. sensor_msgs/msg/LaserScan
                cls = getattr(importlib.import_module(f"{pkg}.msg"), name)
                ros = deserialize_message(message.data, cls)
                assert _same(ours, ros), (channel.topic, ours, ros)
            else:
                assert channel.message_encoding == "json", channel.topic
                json.loads(message.data)
    st = summary.statistics
    assert st.channel_message_counts == counts
    assert st.message_count == sum(counts.values()) == len(times)
    assert (st.message_start_time, st.message_end_time) == (min(times), max(times))
    assert st.channel_count == len(summary.channels) and st.schema_count == len(summary.schemas)
    return {summary.channels[c].topic: n for c, n in counts.items()}


def _same(dyn: object, ros: object) -> bool:
    """A message decoded by mcap-ros2-support equals the same bytes through rclpy."""
    if hasattr(ros, "get_fields_and_field_types"):
        return all(_same(getattr(dyn, k), getattr(ros, k))
                   for k in ros.get_fields_and_field_types())
    if isinstance(ros, list | tuple) or (hasattr(ros, "__len__") and not isinstance(ros, str)):
        a, b = list(dyn), list(ros)  # type: ignore[call-overload]
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(ros, float):
        return bool(ros == dyn or (np.isnan(ros) and np.isnan(dyn)))  # type: ignore[arg-type]
    return bool(dyn == ros)


def test_run_mcap_validates_and_every_channel_decodes(tiny_room, tmp_path: Path) -> None:
    _require_ros_types()
    sc = load_scenario(tiny_room("ros2-mcap-all"))
    episode, setup = simulate(sc, "fuzzy-dwa", 0)
    out = tmp_path / "ep.mcap"
    write_episode_mcap(out, episode, setup)
    counts = _validate(out)
    n = len(episode.series["t"])
    assert counts["/odom"] == counts["/scan"] == counts["/obstacles"] == n
    assert counts["/cmd_vel"] == n - 1
    assert len(counts) > 5  # the Foxglove JSON channels beside the ROS 2 ones


def test_topic_recorder_output_validates(tmp_path: Path) -> None:
    # what `fuzzydwa ros2 sim --mcap` writes: rclpy's own messages
    _require_ros_types()
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import LaserScan

    from fuzzydwa.export.ros2_mcap import TopicRecorder

    rec = TopicRecorder(tmp_path / "topics.mcap")
    for k in range(5):
        odom = Odometry()
        odom.pose.pose.position.x = 0.1 * k
        scan = LaserScan(angle_min=-1.0, angle_max=1.0, angle_increment=0.5, range_max=5.0,
                         ranges=[1.0, float("inf"), 2.0, 3.0, 4.0])
        rec.write("odom", odom, 0.1 * k)
        rec.write("/scan", scan, 0.1 * k)
        rec.write("/cmd_vel", Twist(), 0.1 * k + 0.05)
    rec.close()
    assert _validate(tmp_path / "topics.mcap") == {"/odom": 5, "/scan": 5, "/cmd_vel": 5}


def test_run_mcap_shows_people_where_they_walked(tmp_path: Path) -> None:
    # run --mcap rebuilds the setup; ORCA people must be where the run had them
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from fuzzydwa.export.mcap import write_scenario_episode

    f = tmp_path / "people.yaml"
    f.write_text("name: people\nmap: {size_m: [12, 6], resolution_m: 0.1, border: true}\n"
                 "start: {x: 1.0, y: 3.0, theta_deg: 0}\ngoal: {x: 11.0, y: 3.0}\n"
                 "obstacles:\n  dynamic:\n    - {shape: disc, size_m: 0.3, motion: {type: orca, "
                 "start: [10, 2.7], goal: [2, 2.7]}}\ntime_limit_s: 5\n")
    sc = load_scenario(f)
    episode, _ = simulate(sc, "fuzzy-dwa", 0)
    out = write_scenario_episode(tmp_path / "people.mcap", sc, episode)
    with out.open("rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory()])
        xs = [ros.markers[1].pose.position.x for _, _, _, ros in
              reader.iter_decoded_messages(topics=["/obstacles"])]
    np.testing.assert_allclose(xs, episode.obstacle_positions[:, 0, 0])
    assert xs[-1] < 9.0  # walked west from x = 10
