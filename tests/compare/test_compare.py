"""compare(): files, keys, row counts, report numbers, error handling, on a tiny scenario."""

from __future__ import annotations

import csv
import json
import math
import re
from html import escape as html_escape
from html.parser import HTMLParser
from pathlib import Path

import pytest
from PIL import Image

from fuzzydwa.compare.outcome import Showcase, median_run
from fuzzydwa.compare.runner import (
    compare,
    default_planners,
    default_seed_count,
    figure_seed_list,
)
from fuzzydwa.errors import ConfigError, PlannerError
from fuzzydwa.sim.episode import METRIC_KEYS
from fuzzydwa.study import run as run_mod
from fuzzydwa.study.records import OUTCOME_KEYS, RECORD_KEYS, outcome_label
from fuzzydwa.study.run import run_episode
from fuzzydwa.study.stats import wilson_interval

BARN_DIR = Path(__file__).resolve().parents[2].parent / "shared" / "data" / "barn"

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
             "snapshots.png", "attitude.png", "velocities.png", "summary.png", "seeds.png",
             "differences.png"]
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
        assert set(row) - {"success_rate", "success_rate_low", "success_rate_high"} <= \
            set(records[0])  # the same key names
        mine = [r for r in records if r["planner"] == p]
        good = [r for r in mine if r["success"]]
        # how runs end: over every finished run
        for k in OUTCOME_KEYS:
            assert row[k] == pytest.approx(sum(float(r[k]) for r in mine) / len(mine))
        # everything else: over the successful runs only (None when there are none)
        for k in ("time_s", "path_length_m", "min_clearance_m", "compute_ms_per_cycle_mean"):
            if good:
                assert row[k] == pytest.approx(sum(float(r[k]) for r in good) / len(good))
            else:
                assert row[k] is None
        k = sum(bool(r["success"]) for r in mine)
        assert row["success_rate"] == pytest.approx(k / len(mine))
        ci = wilson_interval(k, len(mine))
        assert (row["success_rate_low"], row["success_rate_high"]) == pytest.approx(
            (ci.low, ci.high))
    std = json.loads((out / "summary_std.json").read_text())
    assert std[res.planners[0]]["runs"] == SEEDS
    assert std[res.planners[0]]["n"]["time_s"] == res.summary[res.planners[0]].successes


class _TableParser(HTMLParser):
    """Collects the cells that carry summary numbers (``data-key``) of the results and means
    tables."""

    def __init__(self) -> None:
        super().__init__()
        self.in_table = False
        self.cell: dict[str, str] | None = None
        self.cells: list[tuple[dict[str, str], str]] = []
        self.text = ""

    def handle_starttag(self, tag, attrs):
        a = {k: v or "" for k, v in attrs}
        if tag == "table" and a.get("id") in ("summary-table", "results-table"):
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
        shown = text.split("±")[0].split("[")[0].strip()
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
            assert html_escape(c.label) in html
            assert html_escape(c.reason) in html
    # two seeds never give a decided claim
    assert all(c.status.value in ("inconclusive", "cannot be checked") for c in res.verdict.claims)
    # the verdict table first, the prose (the reconstruction's caveat) after it
    section = html[html.index("Verdict"):html.index("Method")]
    if res.verdict.claims:
        assert section.index('id="verdict-table"') < section.index('class="caveat"')
    # robot limits read as a person writes them, angles in degrees too
    assert "|ω| ≤ 0.35 rad/s (20°/s)" in html and "0.87 rad/s² (50°/s²)" in html
    verdict = json.loads((out / "verdict.json").read_text())
    for c in verdict["claims"]:
        assert {"n", "p_value", "difference", "change_pct", "label"} <= set(c)
        if c["n"]:
            assert c["difference"]["low"] <= c["difference"]["estimate"] <= \
                c["difference"]["high"]


class _VisibleText(HTMLParser):
    """Visible text of a page (no style, script, code or attributes), and the header cells."""

    def __init__(self) -> None:
        super().__init__()
        self.skip = 0
        self.text: list[str] = []
        self.in_th = False
        self.headers: dict[str, list[str]] = {}
        self.table = ""

    def handle_starttag(self, tag, attrs):
        if tag in ("style", "script", "code", "title"):
            self.skip += 1
        if tag == "table":
            self.table = dict(attrs).get("id") or ""
        if tag == "th":
            self.in_th = True
            self.headers.setdefault(self.table, []).append("")

    def handle_endtag(self, tag):
        if tag in ("style", "script", "code", "title"):
            self.skip -= 1
        if tag == "th":
            self.in_th = False

    def handle_data(self, data):
        if not self.skip:
            self.text.append(data)
            if self.in_th:
                self.headers[self.table][-1] += data


def test_report_speaks_human_and_names_the_weights(result):
    res, out = result
    page = _VisibleText()
    page.feed((out / "report.html").read_text())
    visible = " ".join(page.text)
    # no raw metric keys (time_s, path_length_m, reached_with_collision, ...) as visible text
    assert re.findall(r"\b[a-z]+_[a-z_]+\b", visible) == []
    runs_head = page.headers["runs-table"]
    assert runs_head[:3] == ["planner", "seed", "outcome"]
    assert "time (s)" in runs_head and "length (m)" in runs_head
    # the title carries the weights: the tiny room gives dwa 0.05, 0.2, 0.1
    html = (out / "report.html").read_text()
    title = re.search(r"<title>(.*?)</title>", html).group(1)
    assert "dwa" in res.weights and res.weights["dwa"] == "α, β, γ = 0.05, 0.2, 0.1"
    assert "0.05, 0.2, 0.1" in title
    h1 = re.search(r"<h1>(.*?)</h1>", html, re.S).group(1)
    assert "0.05, 0.2, 0.1" in h1 and "fuzzy weights" in h1
    # every run's outcome, with its collisions
    cells = re.findall(r'<td>(\d+)</td><td class="l">([^<]*)</td>', html)
    assert len(cells) == len(res.runs)
    for (seed, text), r in zip(cells, res.runs, strict=True):
        assert int(seed) == r.seed
        assert text == outcome_label(r.outcome, r.metrics["collisions"])


def test_outcome_label():
    assert outcome_label("timeout", 1) == "timeout, 1 collision"
    assert outcome_label("timeout", 0) == "timeout"
    assert outcome_label("reached_with_collision", 2) == "reached, 2 collisions"
    assert outcome_label("reached", 0) == "reached"
    assert outcome_label("error", None) == "error"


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


def test_weights_in_titles_tell_two_reports_apart(tmp_path, tiny_room):
    titles = []
    for w in ((0.8, 0.1, 0.1), (0.08, 0.2, 0.1)):
        out = tmp_path / str(w)
        compare(tiny_room(), ["dwa"], 1, out_dir=out, progress=False, figures=False,
                planner_params={"dwa": {"weights": w}})
        titles.append(re.search(r"<title>(.*?)</title>",
                                (out / "report.html").read_text()).group(1))
    assert titles[0] != titles[1]
    assert "0.8, 0.1, 0.1" in titles[0] and "0.08, 0.2, 0.1" in titles[1]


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
    real = run_mod.simulate

    def flaky(scenario, planner=None, seed=None, *args, **kw):
        if seed == 1:
            raise RuntimeError("boom on seed 1")
        return real(scenario, planner, seed, *args, **kw)

    monkeypatch.setattr(run_mod, "simulate", flaky)
    planner = PLANNERS[0]
    out = tmp_path / "out"
    res = compare(tiny_room(), [planner], 3, out_dir=out, progress=False,
                  figures=False)
    assert [r.status for r in res.runs] == ["ok", "error", "ok"]
    # the small multiples show the showcase seed and every seed on which a planner failed;
    # the showcase is a seed on which the planner finished
    failed = {r.seed for r in res.runs if not r.succeeded}
    assert res.showcase_seed() in (0, 2)
    assert res.figure_seeds == tuple(sorted({res.showcase_seed()} | failed))
    assert 1 in res.figure_seeds
    assert "boom on seed 1" in (res.runs[1].error or "")
    records = json.loads((out / "metrics.json").read_text())
    assert [r["status"] for r in records] == ["ok", "error", "ok"]
    assert records[1]["outcome"] == "error" and records[1]["time_s"] is None
    s = res.summary[planner]
    assert s.runs == 3 and s.errors == 1
    assert s.success_rate == pytest.approx(sum(bool(r["success"]) for r in records) / 3)
    summary = json.loads((out / "summary.json").read_text())
    good = [r for r in (records[0], records[2]) if r["success"]]
    assert summary[planner]["time_s"] == (
        pytest.approx(sum(r["time_s"] for r in good) / len(good)) if good else None)


def test_without_out_dir_nothing_is_written_and_seeds_default(tmp_path, monkeypatch,
                                                               tiny_room):
    monkeypatch.chdir(tmp_path)
    yaml_path = tiny_room()
    res = compare(yaml_path, PLANNERS[:1], 2, progress=False)
    assert res.seeds == (0, 1) and res.files == {}
    assert list(tmp_path.iterdir()) == []  # nothing written to the working directory
    # the showcase: the median run by time, of two the faster
    times = {s: res.episode(res.planners[0], s).metrics["time_s"] for s in res.seeds}
    assert res.showcase_seed() == min(times, key=lambda s: (times[s], s))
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


def test_paper_scenarios_default_to_twenty_seeds(monkeypatch, tiny_room):
    assert default_seed_count("paper-one-way") == default_seed_count("paper-round-trip") == 20
    assert default_seed_count("open-field") == 5

    def nothing(*a, **kw):
        raise RuntimeError("not run in this test")

    monkeypatch.setattr(run_mod, "simulate", nothing)
    res = compare(tiny_room("paper-round-trip-tiny"), ["dwa"], progress=False, warmup=False)
    assert res.seeds == tuple(range(20))
    res = compare(tiny_room(), ["dwa"], progress=False, warmup=False)
    assert res.seeds == tuple(range(5))


def test_figure_seed_list():
    seeds = (0, 1, 2, 3)
    assert figure_seed_list("default", seeds, (2,)) == (0, 2)
    assert figure_seed_list(None, seeds, ()) == (0,)
    assert figure_seed_list("default", seeds, (2,), showcase=3) == (2, 3)
    assert figure_seed_list("all", seeds, (), showcase=3) == seeds
    assert figure_seed_list("all", seeds, ()) == seeds
    assert figure_seed_list("none", seeds, (1,)) == ()
    assert figure_seed_list([3, 1, 3], seeds, ()) == (3, 1)
    with pytest.raises(ConfigError, match="not run"):
        figure_seed_list([7], seeds, ())
    with pytest.raises(ConfigError):
        figure_seed_list("some", seeds, ())


def test_compare_on_a_random_reference_writes_its_outputs(tmp_path):
    # issue 9: GridScenario has no world(); compare must take any scenario reference
    out = tmp_path / "out"
    res = compare("random:0?size_m=8,8&min_separation_m=3", ["dwa"], 1, out_dir=out,
                  progress=False)
    assert not res.figure_errors
    for name in ("metrics.json", "report.html", "trajectories.png", "seeds.png"):
        assert (out / name).is_file(), name
    html = (out / "report.html").read_text()
    assert "GridScenario" in html and "m/cell" in html
    setup = res.scenario.setup(0)
    ep = res.episode("dwa", 0)
    assert ep is not None and (float(ep.series["x"][0]), float(ep.series["y"][0])) == \
        pytest.approx(setup.start_pose[:2])


@pytest.mark.skipif(not (BARN_DIR / "world_000.npy").is_file(),
                    reason=f"BARN data not found at {BARN_DIR}")
def test_compare_on_a_barn_reference(tmp_path):
    out = tmp_path / "out"
    res = compare(f"barn:{BARN_DIR / 'world_000.npy'}?time_limit_s=2", ["dwa"], 1,
                  out_dir=out, progress=False)
    assert not res.figure_errors and (out / "trajectories.png").is_file()
    assert "barn-000" in (out / "report.html").read_text()


def test_the_showcase_is_the_median_run_by_time():
    assert median_run({0: 99.3, 1: 55.6, 2: 46.9}) == 1
    assert median_run({0: 99.3, 1: 55.6, 2: 46.9, 3: 52.5}) == 3  # of four: the faster middle
    assert median_run({4: 10.0, 2: 10.0, 9: 10.0}) == 4  # ties: by seed
    assert median_run({7: 90.0}) == 7
    with pytest.raises(ValueError):
        median_run({})
    show = Showcase(11, "fuzzy-dwa", 20, 57.0)
    assert show.sentence() == "seed 11, the median of 20 fuzzy-dwa runs by time (57.0 s)"


def test_report_names_the_showcase_seed_and_why(result):
    res, out = result
    show = res.showcase()
    assert show is not None and show.planner == res.subject and show.n == SEEDS
    times = {s: res.episode(res.subject, s).metrics["time_s"] for s in res.seeds}
    assert show.seed == median_run(times) and show.time_s == times[show.seed]
    html = (out / "report.html").read_text()
    assert f"The showcase figures show {show.sentence()}" in html
    assert show.seed in res.figure_seeds  # seeds.png shows it too


def test_every_figure_of_a_one_seed_comparison_keeps_its_text_inside(tmp_path, monkeypatch,
                                                                      tiny_room):
    from fuzzydwa.viz import plots

    cut: dict[str, list[str]] = {}
    real = plots.save_png

    def checked(fig, path, **kw):
        cut[Path(path).name] = plots.texts_outside(fig)
        return real(fig, path, **kw)

    monkeypatch.setattr(plots, "save_png", checked)
    compare(tiny_room(), PLANNERS, 1, out_dir=tmp_path, progress=False,
            planner_params={"dwa": {"weights": (0.08, 0.2, 0.1)}})
    assert {"seeds.png", "trajectories.png", "snapshots.png", "summary.png"} <= set(cut)
    assert cut == {name: [] for name in cut}


PEOPLE = """name: people-report
map: {size_m: [8, 5], resolution_m: 0.1, border: true}
start: {x: 1.0, y: 2.5, theta_deg: 0}
goal: {x: 7.0, y: 2.5}
obstacles:
  dynamic:
    - {shape: disc, size_m: 0.3, motion: {type: orca, start: [5, 2.3], goal: [1, 2.3]}}
    - {shape: disc, size_m: 0.3, motion: {type: sfm, start: [5, 3.3], goal: [1, 3.0]}}
time_limit_s: 3
"""


def test_the_report_draws_the_people_of_the_run_it_draws(tmp_path, monkeypatch):
    # People who react walk differently around each robot, and a setup rebuilt from the
    # seed has them at their starts: the snapshots draw the subject's people as its run had
    # them, each planner's GIF its own.
    import types

    import numpy as np

    from fuzzydwa.scenario.build import load_scenario
    from fuzzydwa.viz import animate, plots

    drawn: dict[str, np.ndarray] = {}

    def people(world, ep):
        return np.array([world.obstacles_at(t).position for t in ep.series["t"]])

    def snapshots(eps, world, goal, **kw):
        (sub,) = [e for e in eps if e.planner == "fuzzy-dwa"]
        drawn["snapshots"] = people(world, sub)
        return real_snapshots(eps, world, goal, **kw)

    def gif(ep, world, goal, path, **kw):
        drawn[f"gif {ep.planner}"] = people(world, ep)
        path.write_bytes(b"GIF89a")
        return types.SimpleNamespace(path=path)

    real_snapshots = plots.plot_snapshots
    monkeypatch.setattr(plots, "plot_snapshots", snapshots)
    monkeypatch.setattr(animate, "animate_episode", gif)
    f = tmp_path / "people.yaml"
    f.write_text(PEOPLE)
    result = compare(str(f), "dwa,fuzzy-dwa", 1, out_dir=tmp_path / "out", progress=False,
                     animate=True)
    assert not result.figure_errors, result.figure_errors
    sc = load_scenario(f)
    ran = {p: run_mod.simulate(sc, p, 0)[0].obstacle_positions for p in ("dwa", "fuzzy-dwa")}
    np.testing.assert_array_equal(drawn["snapshots"], ran["fuzzy-dwa"])
    for p in ("dwa", "fuzzy-dwa"):
        np.testing.assert_array_equal(drawn[f"gif {p}"], ran[p])
    n = min(len(ran["dwa"]), len(ran["fuzzy-dwa"]))
    assert np.abs(ran["dwa"][:n] - ran["fuzzy-dwa"][:n]).max() > 0.01  # each its own
