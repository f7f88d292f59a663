"""benchmarks/collision_story.py replays a campaign's collisions and tells what preceded them."""

from __future__ import annotations

import importlib.util
import sqlite3
import sys
from pathlib import Path

from fuzzydwa.world.obstacles import MOTIONS

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("collision_story",
                                               ROOT / "benchmarks" / "collision_story.py")
assert _spec is not None and _spec.loader is not None
story = importlib.util.module_from_spec(_spec)
sys.modules["collision_story"] = story  # its dataclass looks its module up
_spec.loader.exec_module(story)

MOTION_CLASSES = {MOTIONS.get(name).__name__ for name in MOTIONS.names()}


def _moving(db: Path, planner: str) -> dict[tuple[str, int], tuple[int, int]]:
    with sqlite3.connect(db) as con:
        rows = con.execute(
            "SELECT world, seed, json_extract(metrics_json, '$.collisions_moving'), "
            "json_extract(metrics_json, '$.collisions_while_stopped') FROM runs "
            "WHERE planner = ? AND collisions > 0", (planner,)).fetchall()
    return {(w, int(s)): (int(m), int(st)) for w, s, m, st in rows}


def test_every_moving_contact_of_the_database_is_replayed_and_described(moving_campaign):
    camp, db = moving_campaign
    tasks = story.plan_runs(story.load_campaign_file(camp))
    for planner, predicts in (("dwa", False), ("fuzzy-cv", True)):
        want = _moving(db, planner)
        assert any(m for m, _ in want.values()), f"{planner} touched no moving obstacle"
        assert set(story.collided_runs(db, planner)) == {("random", w, s) for w, s in want}
        for task in tasks:
            if task.planner != planner or (task.world, task.seed) not in want:
                continue
            contacts = list(story.replay(task))
            moving, stopped = want[(task.world, task.seed)]
            # the replay is the run: its contacts are the ones the database counted
            assert len(contacts) == moving
            assert sum(c.stopped for c in contacts) == stopped
            for c in contacts:
                assert c.t_s > 0 and (c.lead_s is None or c.lead_s > 0)
                assert c.motion in MOTION_CLASSES
                assert c.tracked_s is None  # neither planner uses the history predictor
                if c.lead_s is None:  # hit before the planner had any admissible sample
                    assert c.admitted_by is None and c.prediction_error_m is None
                elif predicts:  # the predictor was asked at the last OK cycle
                    assert c.admitted_by in ("brake", "evasion")
                    if c.prediction_error_m is not None:
                        assert c.prediction_error_m >= 0
                else:  # obstacles held where they are: nothing was predicted
                    assert c.prediction_error_m is None


def test_the_summary_counts_the_contacts():
    mk = story.Contact
    contacts = [mk("s", "w", 0, 5.0, 1.0, 0.0, True, 0.0, "brake", "nominal", "BackAndForth"),
                mk("s", "w", 0, 9.0, 3.0, 0.4, False, 1.5, "evasion", "nominal",
                   "WaypointLoop"),
                mk("s", "w", 1, 2.0, None, 0.3, False, None, None, None, "WaypointLoop")]
    s = story.summary(contacts)
    assert s == {"contacts": 3, "with_a_prediction": 2, "prediction_error_over_0.25_m": 1,
                 "unforeseen_by_motion": {"WaypointLoop": 1},
                 "while_stopped": 1, "admitted_by_evasion": 1, "median_lead_s": 2.0}


def test_a_missing_database_is_a_one_line_error(tmp_path, capsys):
    assert story.main([str(tmp_path / "c.yaml"), str(tmp_path / "none.sqlite")]) == 2
    err = capsys.readouterr().err.strip()
    assert "none.sqlite" in err and len(err.splitlines()) == 1


def test_an_unknown_source_is_a_one_line_error_naming_the_sources(moving_campaign, capsys):
    camp, db = moving_campaign
    assert story.main([str(camp), str(db), "--planner", "dwa", "--source", "randon"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "'randon'" in err and "(random)" in err
