"""MCAP export: read-back of channels, schemas, counts and timestamps; CLI flags; missing extra;
what the planner was told in a run with realism (estimated pose, tracks, lidar returns)."""

from __future__ import annotations

import base64
import dataclasses
import json
import math
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

pytest.importorskip("mcap")

from mcap.reader import make_reader  # noqa: E402

from fuzzydwa.cli import cli  # noqa: E402
from fuzzydwa.export.mcap import (  # noqa: E402
    MCAP_EXTRA_HINT,
    REALISM_TOPICS,
    SCHEMAS,
    TOPICS,
    _ellipse,
    compare_mcap_path,
    write_episode_mcap,
)
from fuzzydwa.export.ros2_mcap import ROS2_TOPICS  # noqa: E402
from fuzzydwa.scenario import load_scenario  # noqa: E402
from fuzzydwa.scenario.build import with_realism  # noqa: E402
from fuzzydwa.sim.simulator import Simulator  # noqa: E402
from fuzzydwa.study.run import run_episode  # noqa: E402

# A small random world with two moving obstacles: the lidar tracks them.
REALISM_REF = ("random:3?size_m=10,10&density=0.04&dynamic=2&min_separation_m=6"
               "&time_limit_s=20")

PER_INSTANT = ("/scene/robot", "/scene/obstacles", "/tf", "/robot/pose", "/robot/state")
ONCE = ("/scene/map", "/scene/trajectory", "/episode/metrics")


def _read(path: Path):
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        messages = [(ch.topic, sch.name, msg) for sch, ch, msg in
                    reader.iter_messages(log_time_order=False)
                    if ch.message_encoding == "json"]  # ROS 2's: test_ros2_mcap.py
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    return summary, messages, metadata


def _conforms(value, schema, where="$"):
    """A small JSON Schema check: types, required keys, nested properties and items."""
    types = schema.get("type")
    if types is not None:
        names = types if isinstance(types, list) else [types]
        ok = {"object": isinstance(value, dict), "array": isinstance(value, list),
              "string": isinstance(value, str), "boolean": isinstance(value, bool),
              "null": value is None,
              "integer": isinstance(value, int) and not isinstance(value, bool),
              "number": isinstance(value, int | float) and not isinstance(value, bool)}
        assert any(ok[n] for n in names), f"{where}: {value!r} is not {names}"
    if "oneOf" in schema:
        assert value in [c["const"] for c in schema["oneOf"]], where
    if isinstance(value, dict):
        for key in schema.get("required", []):
            assert key in value, f"{where}: missing '{key}'"
        props = schema.get("properties", {})
        for key, sub in value.items():
            if key in props:
                _conforms(sub, props[key], f"{where}.{key}")
            elif isinstance(schema.get("additionalProperties"), dict):
                _conforms(sub, schema["additionalProperties"], f"{where}.{key}")
    if isinstance(value, list) and "items" in schema:
        for i, sub in enumerate(value):
            _conforms(sub, schema["items"], f"{where}[{i}]")


@pytest.fixture(scope="module")
def fuzzy_episode(tmp_path_factory, tiny_room):
    """fuzzy-dwa in the tiny room (moving obstacles, a global path) written as MCAP."""
    ref = str(tiny_room())
    ep = run_episode(ref, "fuzzy-dwa", 1)
    path = tmp_path_factory.mktemp("mcap") / "ep.mcap"
    write_episode_mcap(path, ep, load_scenario(ref).setup(ep.seed))
    return ep, path


def test_channels_schemas_counts_and_timestamps(fuzzy_episode):
    ep, path = fuzzy_episode
    summary, messages, metadata = _read(path)
    cycles = ep.metrics["cycles"]
    assert cycles > 10
    all_channels = {c.id: c for c in summary.channels.values()}
    # beside the JSON topics, the ROS 2 ones (tests/export/test_ros2_mcap.py)
    ros = {i: c for i, c in all_channels.items() if c.message_encoding == "cdr"}
    assert {c.topic for c in ros.values()} == set(ROS2_TOPICS)
    channels = {i: c for i, c in all_channels.items() if i not in ros}
    assert {c.topic for c in channels.values()} == set(TOPICS) - REALISM_TOPICS
    schemas = {i: sc for i, sc in summary.schemas.items() if sc.encoding != "ros2msg"}
    assert {s.name for s in schemas.values()} == set(SCHEMAS) - {"foxglove.PointCloud"}
    for c in channels.values():
        assert c.message_encoding == "json"
        s = schemas[c.schema_id]
        assert s.encoding == "jsonschema"
        assert s.name == TOPICS[c.topic]
        assert json.loads(s.data) == SCHEMAS[s.name]
    counts = {all_channels[i].topic: n
              for i, n in summary.statistics.channel_message_counts.items()}
    for topic in PER_INSTANT:
        assert counts[topic] == cycles + 1, topic
    assert counts["/planner/decision"] == cycles
    for topic in ONCE:
        assert counts[topic] == 1, topic
    assert counts["/scene/path"] == len(ep.routes)  # one message per route held
    assert sum(n for t, n in counts.items() if t not in ROS2_TOPICS) == len(messages)

    by_topic = defaultdict(list)
    order = []
    for topic, _, msg in messages:
        by_topic[topic].append(msg)
        order.append(msg.log_time)
    assert order == sorted(order)  # the file is written in time order
    t_end_ns = round(ep.metrics["time_s"] * 1e9)
    for topic, msgs in by_topic.items():
        times = [m.log_time for m in msgs]
        assert times == sorted(times), topic
        assert all(m.publish_time == m.log_time for m in msgs)
        assert [m.sequence for m in msgs] == list(range(len(msgs)))
        assert 0 <= times[0] and times[-1] <= t_end_ns
    # Sim time: state i at t_i, the decision of cycle i at the time it ran (t_{i-1}).
    t = ep.series["t"]
    assert [m.log_time for m in by_topic["/robot/state"]] == [round(x * 1e9) for x in t]
    assert [m.log_time for m in by_topic["/planner/decision"]] == \
        [round(x * 1e9) for x in t[:-1]]
    assert by_topic["/episode/metrics"][0].log_time == t_end_ns
    assert metadata["fuzzydwa.episode"]["planner"] == "fuzzy-dwa"


def test_messages_conform_to_their_schemas_and_carry_the_series(fuzzy_episode):
    ep, path = fuzzy_episode
    _, messages, _ = _read(path)
    decoded = defaultdict(list)
    for topic, schema, msg in messages:
        body = json.loads(msg.data)
        _conforms(body, SCHEMAS[schema], topic)
        decoded[topic].append(body)
    s = ep.series
    states = decoded["/robot/state"]
    assert [m["x"] for m in states] == pytest.approx(list(s["x"]))
    assert [m["v"] for m in states] == pytest.approx(list(s["v"]))
    dec = decoded["/planner/decision"]
    first = ep.weight_names[0]
    assert [m["weights"][first] for m in dec] == pytest.approx(list(s[f"weight_{first}"][1:]))
    assert all(set(m["weights"]) == set(ep.weight_names) for m in dec)
    assert [m["command"]["w"] for m in dec] == pytest.approx(list(s["w"][1:]))
    assert [m["inputs"]["dist_goal"] for m in dec] == \
        pytest.approx(list(s["input_dist_goal"][1:]))
    assert {m["mode_name"] for m in dec} <= {"nominal", "rotate", "backup", "replan", "wait"}
    assert set(dec[0]["terms"]) == set(ep.term_names)
    tf = decoded["/tf"][-1]
    assert (tf["parent_frame_id"], tf["child_frame_id"]) == ("map", "base_link")
    assert tf["translation"]["x"] == pytest.approx(s["x"][-1])
    scene = decoded["/scene/map"][0]["entities"]
    assert {e["id"] for e in scene} == {"map", "start", "goal"}
    assert len(scene[0]["cubes"]) > 0
    assert len(decoded["/scene/obstacles"][0]["entities"]) == 2  # the tiny room's shuttles
    path_ids = {e["id"] for e in decoded["/scene/path"][0]["entities"]}
    assert "global_path" in path_ids
    metrics = decoded["/episode/metrics"][0]
    assert metrics["cycles"] == ep.metrics["cycles"] and metrics["outcome"] == ep.outcome
    # An ideal run: no estimated pose in the robot's scene.
    for body in decoded["/scene/robot"]:
        assert body["deletions"] == []
        assert {e["id"] for e in body["entities"]} <= {"footprint", "target"}


def test_every_route_held_is_published_when_it_was_taken(tmp_path):
    # corridor-crossing's fuzzy-dwa replans when it sees the new box
    sc = load_scenario("corridor-crossing")
    setup = dataclasses.replace(sc.setup(0), time_limit_s=16.0)
    ep = Simulator(setup).run(sc.planner("fuzzy-dwa"))
    log = ep.routes
    assert log is not None and len(log) >= 3
    path = tmp_path / "replans.mcap"
    write_episode_mcap(path, ep, setup)
    _, messages, _ = _read(path)
    scenes = [(m.log_time, json.loads(m.data)) for topic, _, m in messages
              if topic == "/scene/path"]
    assert [t for t, _ in scenes] == [round(x * 1e9) for x in log.times]
    for r, (_, body) in enumerate(scenes):
        ents = {e["id"]: e for e in body["entities"]}
        line = [(p["x"], p["y"]) for p in ents["global_path"]["lines"][0]["points"]]
        np.testing.assert_allclose(line, log.path(r))
        spheres = [(s["pose"]["position"]["x"], s["pose"]["position"]["y"])
                   for s in ents["subgoals"]["spheres"]]
        np.testing.assert_allclose(spheres, log.subgoals(r))
    decisions = [json.loads(m.data) for topic, _, m in messages if topic == "/planner/decision"]
    assert [d["route"] for d in decisions] == [log.at_cycle(c) for c in range(len(decisions))]
    for c, d in enumerate(decisions):
        want = log.current_subgoal(c)
        assert d["subgoal"]["index"] == int(log.current[c])
        assert (d["subgoal"]["x"], d["subgoal"]["y"]) == pytest.approx(want)
        _conforms(d, SCHEMAS["fuzzydwa.Decision"], f"cycle {c}")


def test_a_planner_without_global_path_and_a_static_world(tmp_path):
    ep = run_episode("open-field", "dwa", 0, params={"recovery": {"enabled": False}})
    path = tmp_path / "deep" / "dir" / "ep.mcap"
    write_episode_mcap(path, ep, load_scenario("open-field").setup(0))
    summary, _, _ = _read(path)
    topics = {c.topic for c in summary.channels.values() if c.message_encoding == "json"}
    assert topics == set(TOPICS) - {"/scene/path", "/scene/obstacles"} - REALISM_TOPICS
    ros = {c.topic for c in summary.channels.values() if c.message_encoding == "cdr"}
    assert ros == set(ROS2_TOPICS) - {"/plan", "/obstacles"}  # no route, nothing moving


def test_run_flag_writes_a_file(tmp_path, tiny_room):
    out = tmp_path / "run.mcap"
    result = CliRunner().invoke(cli, ["run", str(tiny_room()), "--planner", "dwa", "--seed",
                                      "0", "--mcap", str(out)])
    assert result.exit_code == 0, result.output
    assert f"wrote {out}" in result.output
    summary, messages, _ = _read(out)
    ros = {i for i, c in summary.channels.items() if c.message_encoding == "cdr"}
    n_ros = sum(n for i, n in summary.statistics.channel_message_counts.items() if i in ros)
    assert summary.statistics.message_count == len(messages) + n_ros > n_ros > 0


def test_compare_flag_writes_one_file_per_planner_and_seed(tmp_path, tiny_room):
    ref = str(tiny_room())
    prefix = tmp_path / "runs" / "ep"
    result = CliRunner().invoke(cli, ["compare", ref, "--planners", "dwa,fuzzy-dwa", "--seeds",
                                      "2", "--no-progress", "--mcap", str(prefix)])
    assert result.exit_code == 0, result.output
    names = sorted(p.name for p in (tmp_path / "runs").iterdir())
    assert names == ["ep_dwa_seed0.mcap", "ep_dwa_seed1.mcap", "ep_fuzzy-dwa_seed0.mcap",
                     "ep_fuzzy-dwa_seed1.mcap"]
    _, messages, metadata = _read(tmp_path / "runs" / "ep_fuzzy-dwa_seed1.mcap")
    assert metadata["fuzzydwa.episode"]["seed"] == "1"
    assert messages


def test_compare_paths_for_a_directory_or_a_prefix(tmp_path):
    assert compare_mcap_path(tmp_path, "open-field", "dwa", 3) == \
        tmp_path / "open-field_dwa_seed3.mcap"
    assert compare_mcap_path(f"{tmp_path}/new/", "s", "fuzzy-dwa", 0) == \
        tmp_path / "new" / "s_fuzzy-dwa_seed0.mcap"
    assert compare_mcap_path(tmp_path / "p", "s", "astar-dwa", 1) == \
        tmp_path / "p_astar-dwa_seed1.mcap"


@pytest.mark.parametrize("command", [["run", "open-field", "--mcap", "x.mcap"],
                                     ["compare", "open-field", "--seeds", "1", "--mcap", "d/"]])
def test_missing_extra_is_one_line_and_non_zero(monkeypatch, tmp_path, command):
    monkeypatch.chdir(tmp_path)
    for name in [m for m in sys.modules if m == "mcap" or m.startswith("mcap.")]:
        monkeypatch.setitem(sys.modules, name, None)
    monkeypatch.setitem(sys.modules, "mcap", None)
    result = CliRunner().invoke(cli, command)
    assert result.exit_code == 2
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert lines == [f"error: --mcap: {MCAP_EXTRA_HINT}"]
    assert "pip install 'fuzzydwa[mcap]'" in lines[0]
    assert not list(tmp_path.iterdir())  # nothing ran, nothing written


def test_bad_scenario_with_mcap_is_one_line(tmp_path):
    result = CliRunner().invoke(cli, ["run", "nope", "--mcap", str(tmp_path / "x.mcap")])
    assert result.exit_code == 2
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "no bundled scenario or file named 'nope'" in lines[0]


# ------------------------------------------------------------------ realism


@pytest.fixture(scope="module")
def realism_episode(tmp_path_factory):
    """fuzzy-dwa with the typical realism (lidar, tracks, pose noise) written as MCAP."""
    sc = with_realism(load_scenario(REALISM_REF), "typical")
    ep = Simulator(sc.setup(0)).run(sc.planner("fuzzy-dwa"))
    path = tmp_path_factory.mktemp("mcap-realism") / "ep.mcap"
    write_episode_mcap(path, ep, sc.setup(0))
    return ep, path


def _decoded(path: Path) -> dict[str, list[tuple[int, dict]]]:
    _, messages, _ = _read(path)
    out = defaultdict(list)
    for topic, schema, msg in messages:
        body = json.loads(msg.data)
        _conforms(body, SCHEMAS[schema], topic)
        out[topic].append((msg.log_time, body))
    return out


def test_realism_topics_one_message_per_cycle(realism_episode):
    ep, path = realism_episode
    summary, messages, _ = _read(path)
    log = ep.perception
    assert log is not None and len(log.points_xy) > 0 and len(log.track_xy) > 0
    cycles = ep.metrics["cycles"]
    assert log.cycles == cycles
    channels = {c.id: c for c in summary.channels.values()}
    topics = {c.topic for c in channels.values()}
    assert REALISM_TOPICS <= topics
    assert TOPICS["/perception/scan"] == "foxglove.PointCloud"
    assert TOPICS["/robot/estimated_pose"] == TOPICS["/robot/pose"]
    counts = {channels[i].topic: n
              for i, n in summary.statistics.channel_message_counts.items()}
    for topic in REALISM_TOPICS:
        assert counts[topic] == cycles, topic
    for topic in PER_INSTANT:  # the rest as in an ideal run
        assert counts[topic] == cycles + 1, topic
    assert [m.log_time for _, _, m in messages] == sorted(m.log_time for _, _, m in messages)
    # Cycle c was told at t_c, like the decision of cycle c + 1.
    t_ns = [round(x * 1e9) for x in ep.series["t"][:-1]]
    dec = _decoded(path)
    for topic in (*REALISM_TOPICS, "/planner/decision"):
        assert [lt for lt, _ in dec[topic]] == t_ns, topic


def test_realism_estimated_pose_and_scene_marker(realism_episode):
    ep, path = realism_episode
    dec = _decoded(path)
    s = ep.series
    est = [body for _, body in dec["/robot/estimated_pose"]]
    assert [m["pose"]["position"]["x"] for m in est] == pytest.approx(list(s["est_x"][:-1]))
    assert [m["pose"]["position"]["y"] for m in est] == pytest.approx(list(s["est_y"][:-1]))
    q = est[3]["pose"]["orientation"]
    assert 2 * math.atan2(q["z"], q["w"]) == pytest.approx(s["est_theta"][3])
    assert est[0]["frame_id"] == "map"
    # The true pose is not the estimate.
    assert not np.allclose(s["est_x"][:-1], s["x"][:-1])
    robot = [body for _, body in dec["/scene/robot"]]
    for body in robot[:-1]:
        ids = [e["id"] for e in body["entities"]]
        assert "footprint" in ids and "estimated_pose" in ids and body["deletions"] == []
        marker = body["entities"][ids.index("estimated_pose")]
        assert marker["lines"][0]["type"] == 1 and len(marker["arrows"]) == 1
    # The last state has no estimate: its marker is deleted.
    assert "estimated_pose" not in [e["id"] for e in robot[-1]["entities"]]
    assert robot[-1]["deletions"] == [
        {"timestamp": robot[-1]["entities"][0]["timestamp"], "type": 0, "id": "estimated_pose"}]


def test_realism_tracks_scene_per_cycle(realism_episode):
    ep, path = realism_episode
    log = ep.perception
    tracks = [body for _, body in _decoded(path)["/perception/tracks"]]
    per_cycle = np.diff(log.track_offsets)
    assert [len(b["entities"]) for b in tracks] == per_cycle.tolist()
    assert all(b["deletions"][0]["type"] == 1 for b in tracks)  # ALL: clears the last cycle's
    c = int(np.argmax(per_cycle))
    assert per_cycle[c] > 0
    xy, v, size, cov, ids = log.tracks(c)
    ents = tracks[c]["entities"]
    assert [e["id"] for e in ents] == [f"track-{int(i)}" for i in ids]
    for k, e in enumerate(ents):
        disc = e["cylinders"][0]
        assert disc["pose"]["position"]["x"] == pytest.approx(float(xy[k, 0]))
        assert disc["size"]["x"] == pytest.approx(2 * max(float(size[k]), 0.01))
        assert e["texts"][0]["text"] == str(int(ids[k]))
        speed = float(np.hypot(*v[k]))
        if speed > 1e-3:  # the arrow is 1 s of travel
            a = e["arrows"][0]
            assert a["shaft_length"] + a["head_length"] == pytest.approx(speed)
            q = a["pose"]["orientation"]
            heading = 2 * math.atan2(q["z"], q["w"])
            assert math.cos(heading - math.atan2(v[k, 1], v[k, 0])) == pytest.approx(1.0)
        if np.any(cov[k] != 0):  # the 2-sigma ellipse: a flat cylinder
            ell = e["cylinders"][1]
            lam = np.linalg.eigvalsh(cov[k].astype(float))
            assert ell["size"]["x"] == pytest.approx(4 * math.sqrt(lam[1]), rel=1e-4)
            assert ell["size"]["y"] == pytest.approx(4 * math.sqrt(max(lam[0], 0)), rel=1e-3,
                                                     abs=1e-3)
            assert ell["size"]["z"] < 0.05
        else:
            assert len(e["cylinders"]) == 1


def test_realism_scan_point_clouds(realism_episode):
    ep, path = realism_episode
    log = ep.perception
    scans = [body for _, body in _decoded(path)["/perception/scan"]]
    assert len(scans) == log.cycles
    for c in (0, len(scans) // 2, len(scans) - 1):
        body = scans[c]
        assert body["frame_id"] == "map" and body["point_stride"] == 8
        assert [(f["name"], f["offset"], f["type"]) for f in body["fields"]] == \
            [("x", 0, 7), ("y", 4, 7)]
        pts = np.frombuffer(base64.b64decode(body["data"]), dtype="<f4").reshape(-1, 2)
        np.testing.assert_array_equal(pts, log.points(c))
        assert len(pts) == np.diff(log.point_offsets)[c] > 0


def test_covariance_ellipse_matches_the_eigen_decomposition():
    rng = np.random.default_rng(0)
    for _ in range(20):
        a = rng.normal(size=(2, 2))
        cov = a @ a.T
        major, minor, angle = _ellipse(cov)
        lam, vec = np.linalg.eigh(cov)
        assert (major, minor) == pytest.approx((2 * math.sqrt(lam[1]), 2 * math.sqrt(lam[0])))
        assert abs(math.cos(angle) * vec[0, 1] + math.sin(angle) * vec[1, 1]) == \
            pytest.approx(1.0)
    assert _ellipse(np.zeros((2, 2))) is None
    assert _ellipse(np.full((2, 2), np.nan)) is None
    assert _ellipse(np.diag([0.04, 0.01])) == pytest.approx((0.4, 0.2, 0.0))


def test_run_flag_with_realism_writes_the_realism_topics(tmp_path):
    out = tmp_path / "real.mcap"
    result = CliRunner().invoke(cli, ["run", "open-field", "--planner", "dwa", "--realism",
                                      "typical", "--mcap", str(out)])
    assert result.exit_code == 0, result.output
    summary, messages, _ = _read(out)
    channels = {c.id: c.topic for c in summary.channels.values()}
    assert REALISM_TOPICS <= set(channels.values())
    counts = {channels[i]: n for i, n in summary.statistics.channel_message_counts.items()}
    assert counts["/perception/scan"] == counts["/perception/tracks"] == \
        counts["/planner/decision"] > 0
    assert "foxglove.PointCloud" in {s.name for s in summary.schemas.values()}


def test_an_omni_robots_sideways_speed_is_in_its_state_and_commands(tmp_path, tiny_room):
    ref = tmp_path / "omni.yaml"
    ref.write_text(Path(tiny_room()).read_text()
                   + "robot: {model: omni, vy_max_mps: 0.5, a_vy_mps2: 1.0}\n")
    ep = run_episode(str(ref), "fuzzy-dwa", 1)
    path = tmp_path / "omni.mcap"
    write_episode_mcap(path, ep, load_scenario(str(ref)).setup(ep.seed))
    decoded = defaultdict(list)
    for topic, schema, msg in _read(path)[1]:
        body = json.loads(msg.data)
        _conforms(body, SCHEMAS[schema], topic)
        decoded[topic].append(body)
    vy = list(ep.series["vy"])
    assert np.max(np.abs(vy)) > 0
    assert [m["vy"] for m in decoded["/robot/state"]] == pytest.approx(vy)
    assert [m["command"]["vy"] for m in decoded["/planner/decision"]] == pytest.approx(vy[1:])


def test_a_diff_drive_state_has_no_vy(fuzzy_episode):
    _, path = fuzzy_episode
    states = [json.loads(m.data) for t, _, m in _read(path)[1] if t == "/robot/state"]
    assert states and not any("vy" in s for s in states)
