import json

import pytest
from click.testing import CliRunner

from fuzzydwa.bench.db import ResultsDB
from fuzzydwa.bench.readout import report_from_db
from fuzzydwa.bench.spec import CampaignError
from fuzzydwa.cli import cli
from fuzzydwa.study.records import RunRecord
from fuzzydwa.study.stats import wilson_interval
from fuzzydwa.study.summary import ALL, summarise


def record(planner, world, seed, *, success=True, time_s=20.0, length=10.0, source="s",
           kind="random", collisions=0, reached=None, score=None, status="ok"):
    metrics = {} if status != "ok" else {
        "success": success, "reached_goal": success if reached is None else reached,
        "collisions": collisions, "time_s": time_s, "path_length_m": length}
    if score is not None:
        metrics["barn_score"] = score
    return RunRecord("made-up", source, kind, "h" + source, world, planner, "dwa", {},
                     "p" + planner, seed, status, "reached" if success else "timeout", metrics,
                     None if status == "ok" else "Boom: x", None, 0.01, "test:1", "0.0")


@pytest.fixture
def made_up_db(tmp_path):
    path = tmp_path / "made.sqlite"
    with ResultsDB(path) as db:
        for w in range(5):
            for seed in (0, 1):
                t = 30.0 + 3 * w + seed
                db.insert(record("base", f"w{w}", seed, time_s=t, length=12.0 + w))
                # 'fast' is 2 s faster and 0.5 m shorter on every paired problem, but fails
                # (a timeout) on world 4.
                ok = w != 4
                db.insert(record("fast", f"w{w}", seed, success=ok, time_s=t - 2,
                                 length=11.5 + w))
        for seed in range(4):
            db.insert(record("base", "world_000", seed, source="barn", kind="barn",
                             success=seed < 2, score=0.25 if seed < 2 else 0.0))
            db.insert(record("fast", "world_000", seed, source="barn", kind="barn",
                             success=True, collisions=1 if seed == 0 else 0, score=0.4,
                             reached=True))
        db.insert(record("fast", "world_001", 0, source="barn", kind="barn", status="error"))
    return path


def test_summary_statistics_on_made_up_runs(made_up_db):
    with ResultsDB(made_up_db, create=False) as db:
        report = summarise(db.records(), baseline="base", name="made-up")
    g = {(x.source, x.planner): x for x in report.groups}
    fast = g[("s", "fast")]
    assert fast.runs == 10 and fast.errors == 0
    assert fast.success == wilson_interval(8, 10)
    assert fast.timeout == wilson_interval(2, 10)
    assert fast.d_time_s.estimate == pytest.approx(-2.0)
    assert (fast.d_time_s.low, fast.d_time_s.high) == pytest.approx((-2.0, -2.0))
    assert fast.d_time_s.n == 8                   # pairs where both succeeded
    assert fast.d_length_m.estimate == pytest.approx(-0.5)
    assert g[("s", "base")].d_time_s is None      # the baseline has no difference
    assert g[("s", "fast")].barn_score is None
    barn_fast = g[("barn", "fast")]
    assert barn_fast.errors == 1 and barn_fast.runs == 5 and barn_fast.finished == 4
    # seeds 1-3 of 'fast' on world_000 are identical records (a deterministic replay): one
    # observation, so the collision rate is 1 of 2 distinct finished runs, not 1 of 4
    assert barn_fast.distinct == 3  # the two finished observations and the run that raised
    assert barn_fast.collision == wilson_interval(1, 2)
    # the run that raised is a failure: in the success rate and, scoring 0, the BARN score
    assert barn_fast.success == wilson_interval(2, 3)
    assert barn_fast.barn_score.estimate == pytest.approx((0.4 + 0.4 + 0.0) / 3)
    base_barn = g[("barn", "base")]
    assert base_barn.distinct == 2 and base_barn.success == wilson_interval(1, 2)
    assert base_barn.barn_score.estimate == pytest.approx(0.125)
    pooled = g[(ALL, "fast")]
    assert pooled.runs == 15 and pooled.distinct == 13 and pooled.d_time_s.n == 8 + 2
    assert report.replays == 4  # two of base's and two of fast's BARN rows
    assert report.planners == ["base", "fast"] and report.sources == ["barn", "s"]


def test_report_files_and_defaults(made_up_db, tmp_path):
    out = tmp_path / "rep"
    report, files = report_from_db(made_up_db, out)
    assert report.baseline == "base"              # no 'dwa': the first planner
    names = {f.name for f in files}
    assert {"report.md", "report.html", "summary.json", "success_rate.png", "time_diff.png",
            "length_diff.png", "barn_score.png"} <= names
    md = (out / "report.md").read_text()
    assert "| s | fast | 10 | 0 | 0.80 [0.49, 0.94]" in md
    assert "-2.0 [-2.0, -2.0] (n=8)" in md
    page = (out / "report.html").read_text()
    assert 'id="results-table"' in page and 'id="summary-table"' in page and "<style>" in page
    # every chart is embedded, the heat map included, and the metrics are defined
    assert page.count("data:image/png;base64,") == len([n for n in names if n.endswith(".png")])
    assert "outcomes.png" in names and "Metric definitions" in page
    assert "identical replays" in page
    data = json.loads((out / "summary.json").read_text())
    assert data["baseline"] == "base" and len(data["groups"]) == 6
    again, _ = report_from_db(made_up_db, tmp_path / "rep2")
    assert again == report                        # seeded bootstrap: same report
    with pytest.raises(CampaignError, match="did you mean 'fast'"):
        report_from_db(made_up_db, out, baseline="fats")


def test_report_cli(made_up_db, tmp_path):
    runner = CliRunner()
    ok = runner.invoke(cli, ["report", str(made_up_db), "--out", str(tmp_path / "r"),
                             "--baseline", "fast"])
    assert ok.exit_code == 0, ok.output
    assert "baseline fast" in ok.output
    for args in (["report", str(tmp_path / "none.sqlite"), "--out", str(tmp_path / "x")],
                 ["report", str(made_up_db), "--out", str(tmp_path / "x"), "--baseline", "zz"],
                 ["report", str(made_up_db), "--out", str(tmp_path / "x"), "--campaign", "b"]):
        bad = runner.invoke(cli, args)
        assert bad.exit_code == 2, (args, bad.output)
        lines = bad.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error:")


def test_identical_replays_are_one_observation(tmp_path):
    """Ten seeds that change nothing are one run: the intervals must not shrink with them."""
    path = tmp_path / "replays.sqlite"
    with ResultsDB(path) as db:
        for seed in range(10):
            db.insert(record("base", "w0", seed, time_s=30.0, length=12.0))
            db.insert(record("fast", "w0", seed, time_s=28.0, length=11.0))
            # a second world whose seeds do change the run
            db.insert(record("base", "w1", seed, time_s=30.0 + seed, length=12.0))
            db.insert(record("fast", "w1", seed, time_s=28.0 + seed, length=11.0))
    with ResultsDB(path, create=False) as db:
        rows = db.records()
    report = summarise(rows, baseline="base")
    fast = {(g.source, g.planner): g for g in report.groups}[("s", "fast")]
    assert fast.runs == 20 and fast.distinct == 11
    assert fast.success == wilson_interval(11, 11)
    assert fast.d_time_s.n == 11 and fast.d_time_s.estimate == pytest.approx(-2.0)
    only_w0 = summarise([r for r in rows if r.world == "w0"], baseline="base")
    g0 = {(g.source, g.planner): g for g in only_w0.groups}[("s", "fast")]
    assert g0.distinct == 1 and g0.success == wilson_interval(1, 1)
    assert g0.d_time_s.n == 1
    assert g0.success.low < 0.25  # one observation: a wide interval, not [0.72, 1] of 10


def test_outcome_heat_map_cells(made_up_db):
    with ResultsDB(made_up_db, create=False) as db:
        report = summarise(db.records(), baseline="base")
    cells = {(c.source, c.world, c.planner): c for c in report.cells}
    assert cells[("s", "w4", "fast")].successes == 0 and cells[("s", "w4", "fast")].runs == 2
    assert cells[("s", "w0", "fast")].successes == 2
    assert cells[("barn", "world_000", "fast")].collided == 1
    assert cells[("barn", "world_001", "fast")].errors == 1
    assert ("barn", "world_001", "base") not in cells  # never run


# ------------------------------------------------------------------ charts that fit and say why

ARENA = "../../../shared/data/movingai/maps/arena.map"
DEN = "../../../shared/data/movingai/maps/den312d.map"


def _map_runs():
    """dwa succeeds everywhere; fuzzy-dwa never on the two Moving AI maps (no pairs there)."""
    recs = []
    for seed in range(3):
        for w in (ARENA, DEN):
            recs.append(record("dwa", w, seed, source="movingai", kind="movingai",
                               time_s=40.0 + seed))
            recs.append(record("fuzzy-dwa", w, seed, source="movingai", kind="movingai",
                               success=False, time_s=120.0))
        recs.append(record("dwa", "random-000", seed, source="random", time_s=20.0 + seed))
        recs.append(record("fuzzy-dwa", "random-000", seed, source="random", time_s=18.0 + seed))
    return recs


def test_world_labels_are_short_and_tell_worlds_apart():
    from fuzzydwa.study.writer import world_labels

    labels = world_labels(summarise(_map_runs(), baseline="dwa"))
    assert labels == {("movingai", ARENA): "movingai:arena", ("movingai", DEN): "movingai:den312d",
                      ("random", "random-000"): "random:random-000"}
    # one source: no prefix; two maps of the same stem keep a parent folder each
    recs = [record("dwa", w, 0, source="m", kind="movingai")
            for w in ("a/maps/arena.map", "b/maps/arena.map", "world_003")]
    assert world_labels(summarise(recs, baseline="dwa")) == {
        ("m", "a/maps/arena.map"): "a/maps/arena", ("m", "b/maps/arena.map"): "b/maps/arena",
        ("m", "world_003"): "world_003"}


def test_outcome_heat_map_fits_its_labels_and_colour_bar():
    from fuzzydwa.study.writer import heat_map_figure
    from fuzzydwa.viz.plots import texts_outside

    fig = heat_map_figure(summarise(_map_runs(), baseline="dwa", name="maps"))
    assert texts_outside(fig) == []
    ax = fig.axes[0]
    assert [t.get_text() for t in ax.get_xticklabels()] == [
        "movingai:arena", "movingai:den312d", "random:random-000"]
    assert fig.axes[-1].get_ylabel() == "success share over seeds"  # the colour bar


def test_difference_charts_say_why_a_column_is_empty():
    from fuzzydwa.study.writer import bar_chart_figure
    from fuzzydwa.viz.plots import texts_outside

    summary = summarise(_map_runs(), baseline="dwa")
    fig = bar_chart_figure(summary, "d_time_s", "time minus dwa", "Δ time (s)",
                           skip_baseline=True, missing="no paired successes")
    ax = fig.axes[0]
    notes = [t for t in ax.texts if t.get_text() == "no paired successes"]
    assert len(notes) == 1  # the movingai column; random and ALL have their bar
    sources = [t.get_text() for t in ax.get_xticklabels()]
    assert sources == ["movingai", "random", "ALL"]
    assert round(notes[0].get_position()[0]) == sources.index("movingai")
    assert texts_outside(fig) == []


def test_the_report_lists_each_world_label_with_its_reference_and_defines_clearance(tmp_path):
    from fuzzydwa.study.writer import write_report

    recs = _map_runs()
    write_report(summarise(recs, baseline="dwa", name="maps"), recs, tmp_path, title="maps")
    page = (tmp_path / "report.html").read_text()
    table = page[page.index('id="worlds-table"'):]
    table = table[:table.index("</table>")]
    assert "movingai:arena" in table and f"<code>{ARENA}</code>" in table
    assert "no paired successes" in page  # the chart's caption explains the mark
    assert "penetration depth" in page and "min clearance" in page
