import sqlite3

import pytest
from campaign_testkit import planner_entries, tiny_campaign, write_campaign
from click.testing import CliRunner

from fuzzydwa.cli import cli


def one_line_error(result):
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:"), result.stderr
    return lines[0]


@pytest.mark.parametrize(("edit", "needle"), [
    (lambda d: d.update(planers=d.pop("planners")), "did you mean 'planners'"),
    (lambda d: d["planners"].append("no-such-planner"), "unknown planner 'no-such-planner'"),
    (lambda d: d["sources"].append({"type": "barn", "dir": "/no/such/barn", "worlds": [0]}),
     "BARN folder not found"),
    (lambda d: d["sources"].append({"type": "movingai", "maps": ["/no/such.map"]}),
     "map file not found"),
    (lambda d: d["sources"].append({"type": "scenario", "name": "mine",
                                    "refs": ["missing.yaml"]}), "scenario file not found"),
    (lambda d: d["sources"].append({"type": "scenario", "refs": ["open-field"]}),
     "sources.2: source names must be unique"),
    (lambda d: d.update(seeds="x"), "seeds"),
])
def test_bad_campaigns_are_one_line_errors(tmp_path, edit, needle):
    data = tiny_campaign(bad_source=False)
    edit(data)
    path = write_campaign(tmp_path / "bad.yaml", data)
    line = one_line_error(CliRunner().invoke(
        cli, ["bench", str(path), "--db", str(tmp_path / "r.sqlite"), "--workers", "1"]))
    assert needle in line


def test_bench_cli_runs_refuses_a_rerun_and_reports(tmp_path):
    data = {"name": "cli", "seeds": [0], "time_limit_s": 1.0,
            "planners": planner_entries()[:1],
            "sources": [{"type": "scenario", "refs": ["open-field"]}]}
    path = write_campaign(tmp_path / "c.yaml", data)
    db = tmp_path / "r.sqlite"
    runner = CliRunner()
    first = runner.invoke(cli, ["bench", str(path), "--db", str(db), "--workers", "1"])
    assert first.exit_code == 0, first.output
    assert "cli: 1 runs, 0 already stored, 1 ok, 0 errors" in first.output
    assert "--resume" in one_line_error(
        runner.invoke(cli, ["bench", str(path), "--db", str(db), "--workers", "1"]))
    resumed = runner.invoke(cli, ["bench", str(path), "--db", str(db), "--resume",
                                  "--no-progress"])
    assert resumed.exit_code == 0 and "1 already stored" in resumed.output
    with sqlite3.connect(db) as con:
        assert con.execute("SELECT planner, source, world, seed, status FROM runs").fetchall() \
            == [(data["planners"][0] if isinstance(data["planners"][0], str)
                 else data["planners"][0]["label"], "scenario", "open-field", 0, "ok")]
    both = runner.invoke(cli, ["bench", str(path), "--db", str(db), "--workers", "2",
                               "--scheduler", "tcp://127.0.0.1:1"])
    assert both.exit_code == 2
    not_db = tmp_path / "junk.sqlite"
    not_db.write_text("this is not a database" * 100)
    assert "database" in one_line_error(
        runner.invoke(cli, ["bench", str(path), "--db", str(not_db), "--workers", "1"]))
