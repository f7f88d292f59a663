"""MCAP export: read-back of channels, schemas, counts and timestamps; CLI flags; missing extra."""

from __future__ import annotations

import json
import sys
from collections import defaultdict
from pathlib import Path

import pytest
from click.testing import CliRunner

pytest.importorskip("mcap")

from mcap.reader import make_reader  # noqa: E402

from fuzzydwa.cli import cli  # noqa: E402
from fuzzydwa.export.mcap import (  # noqa: E402
    MCAP_EXTRA_HINT,
    SCHEMAS,
    TOPICS,
    compare_mcap_path,
    write_episode_mcap,
)
from fuzzydwa.scenario import load_scenario  # noqa: E402
from fuzzydwa.study.run import run_episode  # noqa: E402

PER_INSTANT = ("/scene/robot", "/scene/obstacles", "/tf", "/robot/pose", "/robot/state")
ONCE = ("/scene/map", "/scene/path", "/scene/trajectory", "/episode/metrics")


def _read(path: Path):
    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        messages = [(ch.topic, sch.name, msg) for sch, ch, msg in
                    reader.iter_messages(log_time_order=False)]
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
    channels = {c.id: c for c in summary.channels.values()}
    assert {c.topic for c in channels.values()} == set(TOPICS)
    schemas = summary.schemas
    for c in channels.values():
        assert c.message_encoding == "json"
        s = schemas[c.schema_id]
        assert s.encoding == "jsonschema"
        assert s.name == TOPICS[c.topic]
        assert json.loads(s.data) == SCHEMAS[s.name]
    counts = {channels[i].topic: n for i, n in summary.statistics.channel_message_counts.items()}
    for topic in PER_INSTANT:
        assert counts[topic] == cycles + 1, topic
    assert counts["/planner/decision"] == cycles
    for topic in ONCE:
        assert counts[topic] == 1, topic
    assert sum(counts.values()) == len(messages)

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


def test_a_planner_without_global_path_and_a_static_world(tmp_path):
    ep = run_episode("open-field", "dwa", 0, params={"recovery": {"enabled": False}})
    path = tmp_path / "deep" / "dir" / "ep.mcap"
    write_episode_mcap(path, ep, load_scenario("open-field").setup(0))
    summary, _, _ = _read(path)
    topics = {c.topic for c in summary.channels.values()}
    assert topics == set(TOPICS) - {"/scene/path", "/scene/obstacles"}


def test_run_flag_writes_a_file(tmp_path, tiny_room):
    out = tmp_path / "run.mcap"
    result = CliRunner().invoke(cli, ["run", str(tiny_room()), "--planner", "dwa", "--seed",
                                      "0", "--mcap", str(out)])
    assert result.exit_code == 0, result.output
    assert f"wrote {out}" in result.output
    summary, messages, _ = _read(out)
    assert summary.statistics.message_count == len(messages) > 0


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
