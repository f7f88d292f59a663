"""compare(): files, keys, row counts, report numbers, error handling, on a tiny scenario."""

from __future__ import annotations

import csv
import json
import math
from html import escape as html_escape
from html.parser import HTMLParser

import pytest
from PIL import Image

from fuzzydwa.errors import ConfigError, PlannerError
from fuzzydwa.experiments import compare as compare_mod
from fuzzydwa.experiments.compare import RECORD_KEYS, compare, default_planners
from fuzzydwa.experiments.runner import run_episode
from fuzzydwa.sim.episode import METRIC_KEYS

SEEDS = 2
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


PLANNERS = ["dwa", "astar-dwa", "fuzzy-dwa"]


@pytest.fixture(scope="module")
def result(tmp_path_factory, tiny_room):
    d = tmp_path_factory.mktemp("compare")
    out = d / "out"
    res = compare(tiny_room(), PLANNERS, SEEDS, out_dir=out, progress=False)
    return res, out


def test_writes_every_file(result):
    res, out = result
    names = ["metrics.csv", "metrics.json", "summary.json", "report.html", "trajectories.png",
             "snapshots.png", "attitude.png", "velocities.png", "summary.png"]
    if "fuzzy-dwa" in res.planners:
        names.append("weights.png")
    for n in names:
        assert (out / n).is_file() and (out / n).stat().st_size > 0, n
        assert res.files[n] == out / n
    assert not res.figure_errors


def test_metrics_tables_have_one_record_per_run(result, tmp_path):
    res, out = result
    n = len(res.planners) * SEEDS
    with (out / "metrics.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    records = json.loads((out / "metrics.json").read_text())
    assert len(rows) == len(records) == n
    # the keys of run.json (Episode.to_dict(series=False)) plus status and error
    ep = run_episode(res.scenario, res.planners[0], 0)
    run_keys = set(ep.to_dict(series=False))
    for keys in (set(rows[0]), set(records[0])):
        assert run_keys <= keys
        assert {"planner", "seed", "status", "error"} <= keys
    assert list(rows[0])[: len(RECORD_KEYS)] == list(RECORD_KEYS)
    assert {(r["planner"], r["seed"]) for r in records} == {
        (p, s) for p in res.planners for s in range(SEEDS)}
    assert all(r["status"] == "ok" for r in records)
    # the recorded metrics are the episode's own
    first = next(r for r in records if r["planner"] == res.planners[0] and r["seed"] == 0)
    for k in METRIC_KEYS:
        if k != "compute_ms_per_cycle_mean":  # wall-clock, differs between runs
            assert first[k] == pytest.approx(ep.to_dict(series=False)[k])


def test_summary_json_means(result):
    res, out = result
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary) == list(res.planners)
    records = json.loads((out / "metrics.json").read_text())
    for p, row in summary.items():
        assert set(METRIC_KEYS) | {"success_rate"} <= set(row)
        assert set(row) - {"success_rate"} <= set(records[0])  # the same key names
        mine = [r for r in records if r["planner"] == p]
        for k in ("time_s", "path_length_m", "collisions", "min_clearance_m"):
            assert row[k] == pytest.approx(sum(float(r[k]) for r in mine) / len(mine))
        assert row["success_rate"] == pytest.approx(sum(bool(r["success"]) for r in mine)
                                                    / len(mine))
    std = json.loads((out / "summary_std.json").read_text())
    assert std[res.planners[0]]["runs"] == SEEDS


class _TableParser(HTMLParser):
    """Collects the cells of the table with id ``summary-table``."""

    def __init__(self) -> None:
        super().__init__()
        self.in_table = False
        self.cell: dict[str, str] | None = None
        self.cells: list[tuple[dict[str, str], str]] = []
        self.text = ""

    def handle_starttag(self, tag, attrs):
        a = {k: v or "" for k, v in attrs}
        if tag == "table" and a.get("id") == "summary-table":
            self.in_table = True
        elif self.in_table and tag == "td" and "data-key" in a:
            self.cell, self.text = a, ""

    def handle_endtag(self, tag):
        if tag == "table":
            self.in_table = False
        elif tag == "td" and self.cell is not None:
            self.cells.append((self.cell, self.text))
            self.cell = None

    def handle_data(self, data):
        if self.cell is not None:
            self.text += data


def test_report_table_numbers_equal_summary_json(result):
    res, out = result
    summary = json.loads((out / "summary.json").read_text())
    parser = _TableParser()
    parser.feed((out / "report.html").read_text())
    assert parser.cells
    seen = set()
    for attrs, text in parser.cells:
        p, k = attrs["data-planner"], attrs["data-key"]
        want = summary[p][k]
        shown = text.split("±")[0].strip()
        if want is None:
            assert shown == "n/a"
        else:
            assert float(shown) == pytest.approx(want, abs=5e-4)
            assert float(attrs["data-mean"]) == want
        seen.add((p, k))
    assert {k for _, k in seen} >= {"success_rate", "collisions", "time_s", "path_length_m",
                                    "min_clearance_m", "heading_change_rad", "v_variation",
                                    "w_variation", "compute_ms_per_cycle_mean"}
    assert {p for p, _ in seen} == set(res.planners)


def test_report_is_self_contained_and_states_the_verdict(result):
    res, out = result
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") >= 5
    assert "Verdict" in html and "Method" in html
    if "fuzzy-dwa" in res.planners and len(res.planners) > 1:
        for c in res.verdict.claims:
            assert c.status.value in html
            assert html_escape(c.reason) in html


def test_figures_are_valid_pngs(result):
    _, out = result
    for name in ("trajectories.png", "snapshots.png", "velocities.png"):
        data = (out / name).read_bytes()
        assert data[:8] == PNG_SIGNATURE
        with Image.open(out / name) as im:
            im.verify()
        with Image.open(out / name) as im:
            w, h = im.size
            assert w >= 400 and h >= 250
            colors = im.convert("RGB").getcolors(maxcolors=1 << 24)
            assert colors is not None and len(colors) > 10  # not blank


def test_verdict_is_for_fuzzy_dwa_against_each_baseline(result):
    res, _ = result
    v = res.verdict
    assert v.subject == "fuzzy-dwa"
    if "fuzzy-dwa" in res.planners:
        baselines = [p for p in res.planners if p != "fuzzy-dwa"]
        assert v.baselines() == baselines
        assert len(v.claims) == 2 * len(baselines)
        assert len(v.sentences()) == len(baselines)
    else:
        assert v.claims == () and v.notes


def test_paper_scenario_gets_the_paper_claims(tiny_room):
    res = compare(tiny_room("paper-one-way-tiny"), PLANNERS, 1,
                  progress=False)
    v = res.verdict
    assert v.kind == "one-way"
    assert {(c.stats.baseline, c.stats.metric) for c in v.claims} == {
        ("dwa", "time_s"), ("astar-dwa", "time_s"), ("dwa", "path_length_m"),
        ("astar-dwa", "path_length_m")}
    assert all(c.paper is not None for c in v.claims)
    if "fuzzy-dwa" not in res.planners:
        assert all(c.status.value == "cannot be checked" for c in v.claims)


def test_a_failing_run_is_recorded_and_the_rest_goes_on(tmp_path, monkeypatch, tiny_room):
    real = compare_mod.run_episode

    def flaky(scenario, planner=None, seed=None, **kw):
        if seed == 1:
            raise RuntimeError("boom on seed 1")
        return real(scenario, planner, seed, **kw)

    monkeypatch.setattr(compare_mod, "run_episode", flaky)
    planner = PLANNERS[0]
    out = tmp_path / "out"
    res = compare(tiny_room(), [planner], 3, out_dir=out, progress=False,
                  figures=False)
    assert [r.status for r in res.runs] == ["ok", "error", "ok"]
    assert "boom on seed 1" in (res.runs[1].error or "")
    records = json.loads((out / "metrics.json").read_text())
    assert [r["status"] for r in records] == ["ok", "error", "ok"]
    assert records[1]["outcome"] == "error" and records[1]["time_s"] is None
    s = res.summary[planner]
    assert s.runs == 3 and s.errors == 1
    assert s.success_rate == pytest.approx(sum(bool(r["success"]) for r in records) / 3)
    summary = json.loads((out / "summary.json").read_text())
    assert summary[planner]["time_s"] == pytest.approx(
        (records[0]["time_s"] + records[2]["time_s"]) / 2)


def test_without_out_dir_nothing_is_written_and_seeds_default(tmp_path, monkeypatch,
                                                               tiny_room):
    monkeypatch.chdir(tmp_path)
    yaml_path = tiny_room()
    res = compare(yaml_path, PLANNERS[:1], 2, progress=False)
    assert res.seeds == (0, 1) and res.files == {}
    assert list(tmp_path.iterdir()) == []  # nothing written to the working directory
    assert res.showcase_seed() == 0
    assert math.isfinite(res.summary[res.planners[0]].mean["time_s"] or math.nan)


def test_bad_input_fails_before_any_run(tmp_path, tiny_room):
    y = tiny_room()
    with pytest.raises(PlannerError, match="unknown planner"):
        compare(y, ["no-such-planner"], 1, progress=False)
    with pytest.raises(PlannerError, match="repeat"):
        compare(y, ["dwa", "dwa"], 1, progress=False)
    with pytest.raises(ConfigError):
        compare(y, ["dwa"], 0, progress=False)
    with pytest.raises(ConfigError, match="output directory"):
        compare(y, ["dwa"], 1, animate=True, progress=False)
    with pytest.raises(PlannerError, match="not among the planners"):
        compare(y, ["dwa"], 1, progress=False, planner_params={"other": {"weights": (1, 1, 1)}})


def test_default_planners_are_the_paper_three_in_table_order():
    assert default_planners() == ["dwa", "astar-dwa", "fuzzy-dwa"]
