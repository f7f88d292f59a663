"""``compare`` and ``bench`` are one study layer: every source kind, one record, one summary."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from fuzzydwa.bench.db import ResultsDB
from fuzzydwa.bench.readout import report_from_db
from fuzzydwa.bench.runner import plan_runs, run_chunk
from fuzzydwa.bench.spec import SOURCE_KINDS, parse_campaign
from fuzzydwa.compare.runner import compare
from fuzzydwa.compare.verdict import N_BOOT
from fuzzydwa.errors import ConfigError
from fuzzydwa.study.stats import REPLAY_KEYS

DATA = Path(__file__).resolve().parents[2].parent / "shared" / "data"

FAST = "time_limit_s=2"
REFERENCES = {
    "scenario": ("scenario:open-field?" + FAST, None),
    "random": ("random:0?size_m=8,8&min_separation_m=3&dynamic=1"
               "&dynamic_motions=back_and_forth&" + FAST, None),
    "barn": (f"barn:{DATA / 'barn' / 'world_030.npy'}?" + FAST, DATA / "barn"),
    "ros": (f"ros:{DATA / 'ros_maps' / 'turtlebot3_world' / 'map.yaml'}?min_separation_m=2&"
            + FAST, DATA / "ros_maps"),
    "movingai": (f"movingai:{DATA / 'movingai' / 'maps' / 'arena.map'}?" + FAST,
                 DATA / "movingai"),
    "crowd": ("crowd:circle_crossing?human_num=2&time_limit_s=3", None),
}
"""A reference of every source kind ``bench`` takes."""


def test_every_source_kind_has_a_reference_here():
    assert set(REFERENCES) == set(SOURCE_KINDS.names())


@pytest.mark.parametrize("kind", sorted(REFERENCES))
def test_compare_runs_every_source_kind_that_bench_takes(kind, tmp_path):
    ref, data = REFERENCES[kind]
    if data is not None and not data.exists():
        pytest.skip(f"shared test data not found at {data}")
    res = compare(ref, ["dwa"], 2, out_dir=tmp_path, progress=False, figures=False,
                  warmup=False)
    assert [r.source_kind for r in res.runs] == [kind, kind] and all(r.ok for r in res.runs)
    means = json.loads((tmp_path / "summary.json").read_text())["dwa"]
    page = (tmp_path / "report.html").read_text()
    assert 'id="results-table"' in page and res.scenario.name in page
    # a source's own metrics reach the summary: the BARN score, failures scoring 0
    barn = kind == "barn"
    assert ("barn_score" in means) == barn and ("BARN score" in page) == barn
    if kind == "barn":
        g = res.summary["dwa"]
        assert g.barn_score is not None
        assert means["barn_score"] == pytest.approx(g.barn_score.estimate)


def test_a_reference_names_its_own_seeds():
    ref = "random:0?size_m=8,8&min_separation_m=3&time_limit_s=1&seeds=2-3"
    res = compare(ref, ["dwa"], progress=False, warmup=False)
    assert res.seeds == (2, 3) and [r.seed for r in res.runs] == [2, 3]
    with pytest.raises(ConfigError, match="not both"):
        compare(ref, ["dwa"], 2, progress=False, warmup=False)


def test_compare_and_bench_give_the_same_records_and_the_same_numbers(tmp_path):
    entry = {"type": "random", "worlds": [0], "size_m": [8, 8], "min_separation_m": 3,
             "time_limit_s": 3, "dynamic": 1}
    ref = "random:0?size_m=8,8&min_separation_m=3&time_limit_s=3&dynamic=1"
    planners = ["dwa", "fuzzy-dwa"]
    res = compare(ref, planners, 3, progress=False, warmup=False)
    campaign = parse_campaign({"name": "same", "seeds": 3, "planners": planners,
                               "sources": [entry]}, base_dir=tmp_path)
    with ResultsDB(tmp_path / "r.sqlite") as db:
        for rec in run_chunk(plan_runs(campaign)):
            db.insert(rec)
        stored = {(r.planner, r.seed): r for r in db.records()}
    assert len(stored) == len(res.runs) == 6
    for r in res.runs:
        b = stored[(r.planner, r.seed)]
        assert (r.status, r.outcome, r.time_limit_s) == (b.status, b.outcome, b.time_limit_s)
        assert {k: r.metrics[k] for k in REPLAY_KEYS} == {k: b.metrics[k] for k in REPLAY_KEYS}
    report, _ = report_from_db(tmp_path / "r.sqlite", tmp_path / "report", n_boot=N_BOOT)
    for p in planners:
        ours, theirs = res.summary[p], report.group("random", p)
        assert theirs is not None
        for attr in ("runs", "errors", "successes", "distinct", "distinct_successes",
                     "success", "collision", "timeout", "time_s", "length_m", "d_time_s",
                     "d_length_m"):
            assert getattr(ours, attr) == getattr(theirs, attr), (p, attr)
        assert {k: ours.mean[k] for k in REPLAY_KEYS} == {k: theirs.mean[k] for k in REPLAY_KEYS}
