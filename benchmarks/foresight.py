"""How much of a planner's collisions its predictor causes: a campaign rerun with foresight.

Every run of ``--planner`` in a campaign is run again with the planner's predictor replaced by
one that knows the true motion of every sensed moving obstacle for the next ``H`` seconds
(then goes on at the true velocity of that instant), once for each ``H`` of ``--foresight``
(``inf``: the whole future). The planner, its checks, its sensing and the world are unchanged,
so the difference to the first row (the planner's own predictor) is what better prediction
alone would buy, and what is left at ``inf`` is the share of the planner itself (its window,
horizon and checks, the robot's limits). A measuring instrument, not a planner option: no
robot knows the future.

    .venv/bin/python benchmarks/foresight.py examples/campaigns/dynamic.yaml \
        --planner fuzzy-dwa --foresight 1,3,inf --workers 2

Prints one JSON line per row: ``foresight_s`` (null: the planner's own predictor; ``"inf"``:
the whole future), runs, successes, runs with a collision and their share, first contacts with
moving obstacles, the hits on a stopped robot, static collisions and timeouts.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import functools
import json
import math
import multiprocessing
import sys
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.bench.runner import RunTask, plan_runs
from fuzzydwa.bench.spec import load_campaign_file
from fuzzydwa.errors import FuzzyDWAError
from fuzzydwa.scenario.sources import Source, source_from_data
from fuzzydwa.sim.simulator import Simulator
from fuzzydwa.world.world import ObstacleState, World

FloatArray = NDArray[np.float64]


class Foresight:
    """A predictor (``fuzzydwa.planning.core.prediction.Predictor``) that reads the true future.

    Args:
        world: the episode's world; its moving obstacles' motion models are asked directly.
        horizon_s: how far ahead the truth is known (s, ``inf`` for all of it); beyond it the
            obstacle goes on at its true velocity of that instant.
    """

    name = "foresight"

    def __init__(self, world: World, horizon_s: float) -> None:
        if not horizon_s >= 0:
            raise ValueError(f"foresight must be >= 0 s, got {horizon_s}")
        self.world = world
        self.horizon_s = float(horizon_s)
        self._now = 0.0

    def reset(self) -> None:
        """Nothing is remembered but the time."""
        self._now = 0.0

    def observe(self, t: float, obstacles: ObstacleState,
                covariance: FloatArray | None = None) -> None:
        """Note the time of the observation (the truth needs no track nor covariance)."""
        self._now = float(t)

    def predict(self, obstacles: ObstacleState, times: FloatArray) -> FloatArray:
        """True centres ``(K, T, 2)`` up to the horizon, then the true velocity held."""
        tau = np.asarray(times, dtype=float)
        known = np.minimum(tau, self.horizon_s)
        out = np.empty((len(obstacles), len(tau), 2))
        for j, k in enumerate(obstacles.index):
            motion = self.world.dynamic[int(k)].motion
            out[j] = np.asarray(motion.position(self._now + known), dtype=float).reshape(-1, 2)
            beyond = tau - known
            if beyond.any():
                v = np.asarray(motion.velocity_at(np.array([self._now + self.horizon_s])),
                               dtype=float).reshape(2)
                out[j] += beyond[:, None] * v[None, :]
        return out


def _local_planner(planner: Any) -> Any:
    """The sampled local planner inside wrappers (the recovery layer)."""
    while hasattr(planner, "inner"):
        planner = planner.inner
    return planner


@functools.lru_cache(maxsize=8)
def _source(spec_json: str, base_dir: str) -> Source:
    return source_from_data(json.loads(spec_json), Path(base_dir))


def _build(task: RunTask) -> tuple[Any, Any]:
    """The run's simulator setup and planner, as the campaign builds them."""
    source = _source(json.dumps(task.source_spec, sort_keys=True), str(task.base_dir))
    scenario = source.scenario(task.world)
    return scenario.setup(task.seed), scenario.planner(task.planner_name, dict(task.params))


def _predicting(planner: Any, label: str) -> Any:
    """The sampled planner inside ``planner``; an error if it does not predict obstacles."""
    local = _local_planner(planner)
    if not getattr(local, "predict_obstacles", False):
        raise FuzzyDWAError(f"planner {label!r} does not predict moving obstacles: foresight "
                            "changes nothing for it", "--planner")
    return local


def run_one(task: RunTask, horizon_s: float | None) -> dict[str, Any]:
    """One run of ``task``, with foresight ``horizon_s`` (None: the planner's own predictor)."""
    setup, planner = _build(task)
    if horizon_s is not None:
        _predicting(planner, task.planner).predictor = Foresight(setup.world, horizon_s)
    episode = Simulator(setup).run(planner)
    m = episode.metrics
    return {"success": bool(m["success"]), "collided": int(m["collisions"]) > 0,
            "moving": int(m["collisions_moving"]), "stopped": int(m["collisions_while_stopped"]),
            "static": int(m["collisions_static"]), "timeout": episode.outcome == "timeout"}


def row(horizon_s: float | None, results: list[dict[str, Any]]) -> dict[str, Any]:
    """The counts over one foresight's runs."""
    n = len(results)
    collided = sum(r["collided"] for r in results)
    label: float | str | None = "inf" if horizon_s is not None and math.isinf(horizon_s) \
        else horizon_s
    return {"foresight_s": label, "runs": n,
            "success": sum(r["success"] for r in results),
            "runs_with_collision": collided,
            "collision_rate": round(collided / n, 3) if n else math.nan,
            "moving_contacts": sum(r["moving"] for r in results),
            "while_stopped": sum(r["stopped"] for r in results),
            "static_collisions": sum(r["static"] for r in results),
            "timeouts": sum(r["timeout"] for r in results)}


def _horizons(text: str) -> list[float]:
    out = []
    for part in text.split(","):
        try:
            h = float(part)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not a number of seconds: {part!r}") from None
        if not h >= 0:
            raise argparse.ArgumentTypeError(f"foresight must be >= 0 s, got {part!r}")
        out.append(h)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("campaign", type=Path, help="a campaign file")
    ap.add_argument("--planner", default="fuzzy-dwa", help="planner label (default fuzzy-dwa)")
    ap.add_argument("--foresight", type=_horizons, default=[1.0, 3.0, math.inf],
                    help="comma-separated seconds of true future, inf for all (default 1,3,inf)")
    ap.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    args = ap.parse_args(argv)
    try:
        campaign = load_campaign_file(args.campaign)
        tasks = [t for t in plan_runs(campaign) if t.planner == args.planner]
        if not tasks:
            labels = sorted({t.planner for t in plan_runs(campaign)})
            raise FuzzyDWAError(f"no runs of planner {args.planner!r} (planners: "
                                f"{', '.join(labels)})", str(args.campaign))
        _predicting(_build(tasks[0])[1], args.planner)
        horizons: list[float | None] = [None, *args.foresight]
        jobs = [(t, h) for h in horizons for t in tasks]
        if args.workers > 1:
            ctx = multiprocessing.get_context("spawn")
            with cf.ProcessPoolExecutor(max_workers=args.workers, mp_context=ctx) as ex:
                done = list(ex.map(run_one, *zip(*jobs, strict=True), chunksize=4))
        else:
            done = [run_one(t, h) for t, h in jobs]
    except FuzzyDWAError as err:
        print(f"foresight: {err}", file=sys.stderr)
        return 2
    for i, h in enumerate(horizons):
        print(json.dumps(row(h, done[i * len(tasks):(i + 1) * len(tasks)])), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
