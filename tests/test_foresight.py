"""benchmarks/foresight.py reruns a campaign's runs with a predictor that knows the future."""

from __future__ import annotations

import importlib.util
import json
import sqlite3
import sys
from pathlib import Path

import numpy as np
import pytest

from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.obstacles import BackAndForth, DynamicObstacle
from fuzzydwa.world.world import World

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("foresight", ROOT / "benchmarks" / "foresight.py")
assert _spec is not None and _spec.loader is not None
foresight = importlib.util.module_from_spec(_spec)
sys.modules["foresight"] = foresight
_spec.loader.exec_module(foresight)


def _shuttle_world() -> World:
    grid = OccupancyGrid(np.zeros((60, 120), dtype=bool), 0.1)
    dyn = (DynamicObstacle("disc", 0.2, BackAndForth((9.0, 1.0), (9.0, 5.0), 0.3)),)
    return World(grid, grid, dyn)


def test_it_predicts_the_truth_up_to_its_horizon_then_the_true_velocity_of_that_instant():
    world = _shuttle_world()
    t0 = 12.0  # at y = 4.6 going up; the shuttle reverses at b after 13.33 s
    sensed = world.obstacles_at(t0)
    tau = np.round(np.arange(1, 51) * 0.1, 10)
    pred = foresight.Foresight(world, 3.0)
    pred.reset()
    pred.observe(t0, sensed)
    out = pred.predict(sensed, tau)
    assert out.shape == (1, 50, 2)
    for j, t in enumerate(tau):
        if t <= 3.0:
            want = world.obstacles_at(round(t0 + t, 10)).position[0]
        else:
            at_h = world.obstacles_at(t0 + 3.0)
            want = at_h.position[0] + (t - 3.0) * at_h.velocity[0]
        np.testing.assert_allclose(out[0, j], want, atol=1e-9)
    # it foresaw the reversal that constant velocity does not
    cv = sensed.predict(tau)
    assert abs(out[0, 29, 1] - cv[0, 29, 1]) > 0.5
    # the whole future
    inf = foresight.Foresight(world, float("inf"))
    inf.observe(t0, sensed)
    far = inf.predict(sensed, np.array([20.0]))
    np.testing.assert_allclose(far[0, 0], world.obstacles_at(t0 + 20.0).position[0], atol=1e-9)
    with pytest.raises(ValueError, match="foresight"):
        foresight.Foresight(world, -1.0)


def test_rows_count_every_run_and_zero_foresight_is_constant_velocity(moving_campaign, capsys):
    camp, db = moving_campaign
    assert foresight.main([str(camp), "--planner", "fuzzy-cv", "--foresight", "0,inf"]) == 0
    rows = [json.loads(line) for line in capsys.readouterr().out.splitlines()]
    assert [r["foresight_s"] for r in rows] == [None, 0.0, "inf"]
    with sqlite3.connect(db) as con:
        n, success, collided, moving, stopped = con.execute(
            "SELECT count(*), sum(success), sum(collisions > 0), "
            "sum(json_extract(metrics_json, '$.collisions_moving')), "
            "sum(json_extract(metrics_json, '$.collisions_while_stopped')) FROM runs "
            "WHERE planner = 'fuzzy-cv'").fetchone()
    own, zero, full = rows
    # the planner's own row is the campaign's runs
    assert (own["runs"], own["success"], own["runs_with_collision"], own["moving_contacts"],
            own["while_stopped"]) == (n, success, collided, moving, stopped)
    assert collided > 0, "the campaign no longer collides: the comparison says nothing"
    # no foresight at all is the true present held at its velocity: constant velocity, the
    # planner's own prediction, so the rerun with the predictor swapped is the same
    assert {k: v for k, v in zero.items() if k != "foresight_s"} == \
        {k: v for k, v in own.items() if k != "foresight_s"}
    assert full["runs"] == n


def test_a_planner_that_does_not_predict_or_is_not_in_the_campaign_is_one_line_exit_2(
        moving_campaign, capsys):
    camp, _ = moving_campaign
    assert foresight.main([str(camp), "--planner", "dwa", "--foresight", "inf"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "does not predict moving obstacles" in err
    assert foresight.main([str(camp), "--planner", "nope"]) == 2
    err = capsys.readouterr().err.strip()
    assert "no runs of planner 'nope'" in err and "fuzzy-cv" in err
