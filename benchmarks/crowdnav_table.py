"""CrowdNav's measures of a crowd campaign, beside the published rows of its Table I.

    python benchmarks/crowdnav_table.py RESULTS.sqlite [--campaign NAME] [--same-as OTHER.sqlite]
        [--pair SUBJECT,BASELINE ...]

Per source and planner, as CrowdNav's ``crowd_nav/utils/explorer.py`` counts them: success,
collision and timeout rates (95% Wilson intervals), the mean time of the successes (95%
bootstrap interval), discomfort frequency (steps with a person closer than the discomfort
distance over all steps; CrowdNav counts a timeout as ``time_limit / time_step`` steps, here as
the steps it ran), the mean distance in those steps, the mean of each run's minimum separation,
the mean discounted reward, the wall seconds of the runs and the planner's compute per cycle (the
median over the runs of each run's mean, ms: a worker's first run of a planner compiles its
kernels, up to seconds a cycle, which a mean over 100 runs would carry). The runs are read in
the order of their seeds (the bootstrap resamples by position: in the order the workers stored
them, the interval's last digit moved from run to run of the same campaign).

``--same-as OTHER.sqlite``: after the table, for each source and planner, how many runs equal
the run of the same source, planner and seed in OTHER (its outcome and every measure but the
planner's compute time): the check that a change left every decision as it was.

``--pair SUBJECT,BASELINE`` (repeatable): per source, the paired differences SUBJECT - BASELINE
of the success and the collision rate over the test cases both ran (each case's 0/1 outcome
paired, percentile-bootstrap 95 % interval, 2000 resamples, seed 0, as ``fuzzydwa report``
pairs times), and the cases only one of them solved.

Published rows: Chen, Liu, Kreiss & Alahi, "Crowd-Robot Interaction: Crowd-aware Robot
Navigation with Attention-based Deep Reinforcement Learning", ICRA 2019, Table I (invisible
robot, 5 people, circle crossing, 500 test cases), as quoted in issue 26.
"""

from __future__ import annotations

import argparse
import json
import sqlite3
from collections import defaultdict

import numpy as np

from fuzzydwa.study.stats import (
    Interval,
    bootstrap_mean,
    bootstrap_paired_difference,
    wilson_interval,
)

PUBLISHED = (  # (method, success, collision, time s): Table I, invisible robot
    ("ORCA (published)", 0.43, 0.57, 10.86),
    ("LSTM-RL (published)", 0.95, 0.03, 11.82),
    ("SARL (published)", 1.00, 0.00, 10.55),
)


def rows(db: str, campaign: str | None) -> dict[tuple[str, str], list[dict[str, float]]]:
    """Metrics of the finished runs by (source, planner)."""
    out: dict[tuple[str, str], list[dict[str, float]]] = defaultdict(list)
    for (source, planner, _), (_, m, wall) in _runs(db, campaign).items():
        d = dict(m)
        d["wall_s"] = wall
        out[(source, planner)].append(d)
    return out


def _runs(db: str, campaign: str | None
          ) -> dict[tuple[str, str, int], tuple[str, dict[str, float], float]]:
    """``(outcome, metrics, wall s)`` of each finished run by (source, planner, seed), in order."""
    con = sqlite3.connect(db)
    q = "select source, planner, seed, outcome, metrics_json, wall_s from runs where status = 'ok'"
    args: tuple[str, ...] = ()
    if campaign:
        q += " and campaign = ?"
        args = (campaign,)
    q += " order by source, planner, seed"
    return {(source, planner, int(seed)): (outcome, json.loads(m), wall)
            for source, planner, seed, outcome, m, wall in con.execute(q, args)}


def same_runs(db: str, other: str, campaign: str | None) -> dict[tuple[str, str], tuple[int, int]]:
    """Per (source, planner): runs equal to ``other``'s of the same seed, and runs."""
    def decided(run: tuple[str, dict[str, float], float]) -> tuple[str, dict[str, float]]:
        return run[0], {k: v for k, v in run[1].items() if not k.startswith("compute_")}

    theirs = _runs(other, None)
    out: dict[tuple[str, str], tuple[int, int]] = {}
    for key, run in _runs(db, campaign).items():
        same, n = out.get(key[:2], (0, 0))
        hit = key in theirs and decided(theirs[key]) == decided(run)
        out[key[:2]] = (same + int(hit), n + 1)
    return out


def summary(runs: list[dict[str, float]]) -> dict[str, object]:
    """CrowdNav's aggregate measures of one group of runs."""
    n = len(runs)
    succ = [r for r in runs if r["success"]]
    coll = sum(1 for r in runs if r["crowd_collision"])
    times = [r["crowd_time_s"] for r in succ]
    steps = sum(r["crowd_steps"] for r in runs)
    danger = sum(r["discomfort_steps"] for r in runs)
    dsum = sum(r["discomfort_distance_sum_m"] for r in runs)
    return {
        "n": n, "success": wilson_interval(len(succ), n), "collision": wilson_interval(coll, n),
        "timeout": sum(1 for r in runs if r["crowd_timeout"]) / n,
        "time": bootstrap_mean(times) if times else None,
        "disc": danger / steps if steps else 0.0,
        "disc_dist": dsum / danger if danger else float("nan"),
        "min_sep": float(np.mean([r["min_separation_m"] for r in runs])),
        "reward": float(np.mean([r["crowdnav_reward"] for r in runs])),
        "wall": sum(r["wall_s"] for r in runs),
        "compute": float(np.median([r.get("compute_ms_per_cycle_mean", np.nan) for r in runs])),
    }


def paired(db: str, subject: str, baseline: str, campaign: str | None = None
           ) -> dict[str, dict[str, object]]:
    """Per source: ``subject - baseline`` on success and collision over the cases both ran.

    Returns ``{source: {"n", "success", "collision", "only_subject", "only_baseline"}}`` with
    the two differences as :class:`Interval` and the counts of cases only one of them solved;
    sources where either planner did not run are left out.
    """
    runs = _runs(db, campaign)
    out: dict[str, dict[str, object]] = {}
    for source in sorted({s for s, _, _ in runs}):
        mine = {k[2]: v[1] for k, v in runs.items() if k[:2] == (source, subject)}
        base = {k[2]: v[1] for k, v in runs.items() if k[:2] == (source, baseline)}
        seeds = sorted(set(mine) & set(base))
        if not seeds:
            continue
        out[source] = {
            "n": len(seeds), "success": _paired_rate(mine, base, seeds, "success"),
            "collision": _paired_rate(mine, base, seeds, "crowd_collision"),
            "only_subject": sum(1 for s in seeds if mine[s]["success"] and not base[s]["success"]),
            "only_baseline": sum(1 for s in seeds
                                 if base[s]["success"] and not mine[s]["success"]),
        }
    return out


def _iv(v: object) -> str:
    return f"{v.estimate:.3f} [{v.low:.2f}, {v.high:.2f}]"  # type: ignore[attr-defined]


def _paired_rate(mine: dict[int, dict[str, float]], base: dict[int, dict[str, float]],
                 seeds: list[int], key: str) -> Interval:
    """Mean paired difference of a 0/1 outcome over ``seeds``, with its bootstrap interval."""
    return bootstrap_paired_difference([float(bool(mine[s][key])) for s in seeds],
                                       [float(bool(base[s][key])) for s in seeds])


def _signed(v: Interval) -> str:
    return f"{v.estimate:+.3f} [{v.low:+.2f}, {v.high:+.2f}]"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("db")
    p.add_argument("--campaign", default=None)
    p.add_argument("--same-as", default=None, metavar="OTHER.sqlite")
    p.add_argument("--pair", action="append", default=[], metavar="SUBJECT,BASELINE")
    a = p.parse_args()
    pairs = [tuple(x.split(",")) for x in a.pair]
    if any(len(x) != 2 or not all(x) for x in pairs):
        p.error("--pair takes two planner labels separated by a comma, e.g. fuzzy-dwa,mppi")
    print("| source | planner | n | success [95%] | collision [95%] | timeout | time (s) [95%] "
          "| disc. freq | disc. dist (m) | min sep (m) | reward | wall (s) | compute (ms/cycle) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for (source, planner), runs in sorted(rows(a.db, a.campaign).items()):
        s = summary(runs)
        t = s["time"]
        ts = f"{t.estimate:.2f} [{t.low:.2f}, {t.high:.2f}]" if t is not None else "-"  # type: ignore[attr-defined]
        print(f"| {source} | {planner} | {s['n']} | {_iv(s['success'])} | {_iv(s['collision'])} "
              f"| {s['timeout']:.3f} | {ts} | {s['disc']:.3f} | {s['disc_dist']:.3f} "
              f"| {s['min_sep']:.3f} | {s['reward']:.3f} | {s['wall']:.1f} "
              f"| {s['compute']:.1f} |")
    for name, su, co, t in PUBLISHED:
        print(f"| invisible | {name} | 500 | {su:.2f} | {co:.2f} | | {t:.2f} | | | | | | |")
    for subject, baseline in pairs:
        for source, d in paired(a.db, subject, baseline, a.campaign).items():
            print(f"{source}: {subject} - {baseline} over {d['n']} cases: success "
                  f"{_signed(d['success'])}, collision {_signed(d['collision'])}; solved by "
                  f"{subject} only {d['only_subject']}, by {baseline} only {d['only_baseline']}")
    if a.same_as:
        for (source, planner), (same, n) in same_runs(a.db, a.same_as, a.campaign).items():
            print(f"{source} / {planner}: {same} of {n} runs equal to {a.same_as}'s (outcome and "
                  f"every measure but the compute time)")


if __name__ == "__main__":
    main()
