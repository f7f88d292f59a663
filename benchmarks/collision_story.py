"""What led to each collision of a campaign: replays the runs with contacts and tells their story.

For every run of ``--planner`` that a results database records with a collision, the run is
replayed exactly as the campaign ran it (same source, world, seed and parameters) and, at each
first contact (the step a contact begins), the script reports:

* ``lead_s``: how long before the contact the planner last had an admissible sample (an
  ``OK`` cycle);
* ``v_mps``: the robot's speed after the contact step; ``stopped``: the simulator counted it
  as a collision while stopped (the robot was hit);
* ``prediction_error_m``: how far the obstacle touched was, at the contact, from where the
  planner's predictor *at that last OK cycle* put it for that instant (None when the obstacle
  was not sensed then). Large errors mean the obstacle did something not foreseen (a first
  reversal, a corner); about zero means it came as predicted;
* ``motion``: the touched obstacle's motion model; ``tracked_s``: over how long the history
  predictor had seen it by then (None for other predictors);
* ``admitted_by``: whether that cycle's command was admissible by its braking continuation
  (``brake``) or only by its evasive one (``evasion``), as the planner judges it.

    .venv/bin/fuzzydwa bench examples/campaigns/dynamic.yaml --db dynamic.sqlite --workers 2
    .venv/bin/python benchmarks/collision_story.py examples/campaigns/dynamic.yaml \
        dynamic.sqlite --planner fuzzy-dwa

The predictor is asked at the last OK cycle itself: a stateful one (``history``) asked after the
contact would use the track up to the contact and report errors of zero that no planner had.
Only first contacts with moving obstacles are described (static contacts have no prediction).
Prints one JSON line per contact, then a summary line. ``--source NAME`` replays only that
source's runs (a campaign with several, e.g. peers-crowd.yaml's invisible and visible robot).
"""

from __future__ import annotations

import argparse
import json
import math
import sqlite3
import sys
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fuzzydwa.bench.runner import RunTask, plan_runs
from fuzzydwa.bench.spec import load_campaign_file
from fuzzydwa.planning.core.base import PlanStatus
from fuzzydwa.scenario.sources import source_from_data
from fuzzydwa.sim.simulator import Simulator

TAUS_S = np.round(np.arange(1, 201) * 0.1, 10)  # predictions kept up to 20 s ahead


@dataclass
class Contact:
    """One first contact with a moving obstacle and what preceded it."""

    source: str
    world: str
    seed: int
    t_s: float
    lead_s: float | None
    v_mps: float
    stopped: bool
    prediction_error_m: float | None
    admitted_by: str | None
    mode: str | None
    motion: str = ""
    tracked_s: float | None = None

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready, rounded."""
        def r(x: float | None, n: int = 2) -> float | None:
            return None if x is None else round(float(x), n)
        return {"source": self.source, "world": self.world, "seed": self.seed,
                "t_s": r(self.t_s, 1), "lead_s": r(self.lead_s, 1), "v_mps": r(self.v_mps),
                "stopped": self.stopped,
                "prediction_error_m": r(self.prediction_error_m),
                "admitted_by": self.admitted_by, "mode": self.mode,
                "motion": self.motion, "tracked_s": r(self.tracked_s, 1)}


def _local_planner(planner: Any) -> Any:
    """The sampled local planner inside wrappers (the recovery layer)."""
    while hasattr(planner, "inner"):
        planner = planner.inner
    return planner


def replay(task: RunTask) -> Iterator[Contact]:
    """The first contacts with moving obstacles of one run, replayed."""
    scenario = source_from_data(task.source_spec, Path(task.base_dir)).scenario(task.world)
    setup = scenario.setup(task.seed)
    planner = scenario.planner(task.planner_name, dict(task.params))
    local = _local_planner(planner)
    run = Simulator(setup).start()
    planner.reset(run.problem)
    last_ok: tuple[float, list[int], Any, str | None, str | None, dict[int, float]] | None = None
    while not run.done:
        obs = run.observe()
        decision = planner.plan(obs)
        if decision.status == PlanStatus.OK:
            sensed = obs.obstacles
            index = [int(i) for i in sensed.index] if len(sensed) else []
            predictor = getattr(local, "predictor", None)
            predicted = (predictor.predict(sensed, TAUS_S)
                         if predictor is not None and getattr(local, "predict_obstacles", False)
                         and len(sensed) else None)
            admitted = None
            check = getattr(local, "keeps_out_of_contact", None)
            if check is not None:
                admitted = "brake" if check(obs, decision.command) else "evasion"
            tracked_s = getattr(predictor, "tracked_s", None)  # the history predictor's
            seen = {k: tracked_s(k) for k in index} if tracked_s is not None else {}
            last_ok = (run.t, index, predicted, admitted, getattr(decision, "mode", None), seen)
        before = run.collision_kinds
        run.advance(decision)
        after = run.collision_kinds
        if after["moving"] <= before["moving"]:
            continue  # no new contact, or one with the static map (nothing was predicted)
        truth = setup.world.obstacles_at(run.t)
        gaps = np.hypot(*(truth.position - np.asarray(run.pose[:2])).T) - truth.size
        k = int(np.argmin(gaps))  # the obstacle touched: the nearest surface
        lead = err = None
        admitted = mode = None
        tracked = None
        if last_ok is not None:
            t_ok, index, predicted, admitted, mode, seen = last_ok
            tracked = seen.get(k)
            lead = run.t - t_ok
            step = int(round(lead / 0.1)) - 1
            if predicted is not None and k in index and 0 <= step < len(TAUS_S):
                err = float(np.hypot(*(predicted[index.index(k), step] - truth.position[k])))
        yield Contact(task.source, task.world, task.seed, run.t, lead, float(run.velocity[0]),
                      after["stopped"] > before["stopped"], err, admitted, mode,
                      type(setup.world.dynamic[k].motion).__name__, tracked)


def collided_runs(db: Path, planner: str) -> set[tuple[str, str, int]]:
    """(source, world, seed) of the runs of ``planner`` with a collision."""
    with sqlite3.connect(f"file:{db}?mode=ro", uri=True) as con:
        rows = con.execute("SELECT source, world, seed FROM runs WHERE planner = ? AND "
                           "collisions > 0", (planner,)).fetchall()
    return {(str(s), str(w), int(seed)) for s, w, seed in rows}


def summary(contacts: list[Contact]) -> dict[str, Any]:
    """Counts over the contacts: foreseen or not, stopped or not, how admitted."""
    known = [c for c in contacts if c.prediction_error_m is not None]
    return {
        "contacts": len(contacts),
        "with_a_prediction": len(known),
        "prediction_error_over_0.25_m": sum(c.prediction_error_m > 0.25 for c in known
                                            if c.prediction_error_m is not None),
        "unforeseen_by_motion": dict(sorted(Counter(
            c.motion for c in known if c.prediction_error_m is not None
            and c.prediction_error_m > 0.25).items())),
        "while_stopped": sum(c.stopped for c in contacts),
        "admitted_by_evasion": sum(c.admitted_by == "evasion" for c in contacts),
        "median_lead_s": (float(np.median([c.lead_s for c in contacts if c.lead_s is not None]))
                          if any(c.lead_s is not None for c in contacts) else math.nan),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("campaign", type=Path, help="the campaign file the database was made from")
    ap.add_argument("db", type=Path, help="its results database")
    ap.add_argument("--planner", default="fuzzy-dwa", help="planner label (default fuzzy-dwa)")
    ap.add_argument("--source", default=None, help="only this source's runs (default: all)")
    args = ap.parse_args(argv)
    if not args.db.is_file():
        print(f"collision_story: no results database at {args.db}", file=sys.stderr)
        return 2
    wanted = collided_runs(args.db, args.planner)
    planned = plan_runs(load_campaign_file(args.campaign))
    if args.source is not None:
        names = sorted({t.source for t in planned})
        if args.source not in names:
            print(f"collision_story: --source {args.source!r} is not a source of "
                  f"{args.campaign} ({', '.join(names)})", file=sys.stderr)
            return 2
        planned = [t for t in planned if t.source == args.source]
    tasks = [t for t in planned
             if t.planner == args.planner and (t.source, t.world, t.seed) in wanted]
    contacts: list[Contact] = []
    for task in tasks:
        for c in replay(task):
            contacts.append(c)
            print(json.dumps(c.as_dict()), flush=True)
    print(json.dumps({"summary": summary(contacts), "runs": len(tasks)}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
