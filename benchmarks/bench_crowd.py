"""Time one planner on CrowdNav's test cases in one process, and where the time goes.

Usage::

    .venv/bin/python benchmarks/bench_crowd.py [--planner fuzzy-dwa-crowd] [--source invisible]
        [--cases 40] [--first 0] [--breakdown] [--campaign examples/campaigns/crowdnav.yaml]

Runs ``--planner`` (a label of ``--campaign``, by default ``examples/campaigns/crowdnav.yaml``;
``examples/campaigns/peers-crowd.yaml`` has ``mppi``) on that campaign's source
``--source``, test cases ``first .. first + cases - 1``, each as ``fuzzydwa bench`` runs it
(:func:`fuzzydwa.bench.runner.run_task`), after one untimed run of the first case (numba's
kernels loaded from their cache, imports done). Prints one JSON object: the CPU seconds of this
process (``time.process_time``: on a shared machine the number to compare; the wall seconds
beside it), the control cycles, the CPU milliseconds per cycle and per run, and the 500 cases
projected on 2 workers from the CPU per run (the 2 cores free; a campaign adds its workers'
start, about a second each). ``--breakdown`` adds the share of the CPU time of each part of a
cycle, from a statistical profile (``SIGPROF`` every 0.5 ms of CPU, Linux; each sample counted
for the innermost part on its stack; the compiled kernels are timed as the Python line that
calls them): the fused window's compiled phase, its other work, the anticipation's kernel and
its other work, the prediction (the history predictor, for the window and the anticipation),
the compensation layer's filters, the rest of the planner, the people (ORCA, one RVO2 simulator
per person), the simulator's recording and the rest. ``benchmarks/interleave.py`` runs it under
two source trees.
"""

from __future__ import annotations

import argparse
import collections
import json
import signal
import time
from pathlib import Path
from types import FrameType
from typing import Any

from fuzzydwa.bench.runner import plan_runs, run_task
from fuzzydwa.bench.spec import load_campaign_file

REPO = Path(__file__).resolve().parents[1]
CAMPAIGN = REPO / "examples" / "campaigns" / "crowdnav.yaml"

# (file suffix, function) -> part; the innermost frame on a sample's stack that is listed
# names its part (a line of its own for the compiled kernels' calls)
PARTS = {
    ("planning/fused/cycle.py", "run"): "window: other",
    ("planning/core/prediction.py", "factor"): "anticipation: other",
    ("planning/core/prediction.py", "predict"): "prediction (history)",
    ("planning/core/prediction.py", "observe"): "prediction (history)",
    ("planning/wrappers/compensation.py", "compensate"): "compensation layer",
    ("planning/presets/local.py", "plan"): "planner: other",
    ("planning/wrappers/recovery.py", "plan"): "planner: other",
    ("planning/wrappers/compensation.py", "plan"): "planner: other",
    ("sim/simulator.py", "_people_step"): "people (ORCA)",
    ("sim/simulator.py", "_record"): "simulator: recording",
    ("sim/simulator.py", "run"): "simulator: other",
}
KERNELS = {("planning/fused/cycle.py", "phase("): "window: compiled phase",
           ("planning/core/prediction.py", "_anticipation_kernel("): "anticipation: kernel"}


def _kernel_lines() -> dict[tuple[str, int], str]:
    """The source lines that call the compiled kernels, by (file suffix, line number)."""
    import fuzzydwa

    out = {}

    src = Path(fuzzydwa.__file__).resolve().parent
    for (suffix, needle), part in KERNELS.items():
        for i, line in enumerate((src / suffix).read_text().splitlines(), start=1):
            if line.lstrip().startswith(needle):
                out[(suffix, i)] = part
    return out


class Sampler:
    """Counts of SIGPROF samples by part (see the module docstring)."""

    def __init__(self) -> None:
        self.counts: collections.Counter[str] = collections.Counter()
        self.lines = _kernel_lines()

    def _part(self, frame: FrameType | None) -> str:
        while frame is not None:
            name = frame.f_code.co_filename.replace("\\", "/")
            for (suffix, func), part in PARTS.items():
                if name.endswith(suffix) and frame.f_code.co_name == func:
                    kernel = self.lines.get((suffix, frame.f_lineno))
                    return kernel or part
            frame = frame.f_back
        return "outside the runs"

    def __enter__(self) -> Sampler:
        signal.signal(signal.SIGPROF, lambda _s, f: self.counts.update([self._part(f)]))
        signal.setitimer(signal.ITIMER_PROF, 0.0005, 0.0005)
        return self

    def __exit__(self, *exc: object) -> None:
        signal.setitimer(signal.ITIMER_PROF, 0, 0)
        signal.signal(signal.SIGPROF, signal.SIG_DFL)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--planner", default="fuzzy-dwa-crowd")
    ap.add_argument("--source", default="invisible")
    ap.add_argument("--first", type=int, default=0)
    ap.add_argument("--cases", type=int, default=40)
    ap.add_argument("--breakdown", action="store_true")
    ap.add_argument("--campaign", type=Path, default=CAMPAIGN)
    a = ap.parse_args()
    camp = load_campaign_file(a.campaign)
    tasks = [t for t in plan_runs(camp) if t.planner == a.planner and t.source == a.source
             and a.first <= t.seed < a.first + a.cases]
    if not tasks:
        raise SystemExit(f"no runs of {a.planner} on {a.source} in {a.campaign.name}")
    run_task(tasks[0])  # untimed: kernels loaded, imports done
    sampler = Sampler() if a.breakdown else None
    cycles = 0
    outcomes: collections.Counter[str] = collections.Counter()
    w0, c0 = time.perf_counter(), time.process_time()
    if sampler is not None:
        sampler.__enter__()
    try:
        for t in tasks:
            rec = run_task(t)
            if rec.status != "ok":
                raise SystemExit(f"case {t.seed}: {rec.error}")
            cycles += int(rec.metrics["cycles"])
            outcomes[str(rec.outcome)] += 1
    finally:
        if sampler is not None:
            sampler.__exit__()
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    out: dict[str, Any] = {
        "planner": a.planner, "source": a.source, "cases": len(tasks), "first": a.first,
        "cpu_s": round(cpu, 3), "wall_s": round(wall, 3), "cycles": cycles,
        "cpu_ms_per_cycle": round(1000 * cpu / cycles, 4),
        "cpu_s_per_run": round(cpu / len(tasks), 4),
        "projected_500_on_2_workers_s": round(500 * cpu / len(tasks) / 2, 1),
        "outcomes": dict(outcomes)}
    if sampler is not None:
        n = sum(sampler.counts.values())
        out["breakdown_share"] = {k: round(v / n, 3) for k, v in sampler.counts.most_common()}
        out["breakdown_ms_per_cycle"] = {k: round(1000 * cpu * v / n / cycles, 4)
                                         for k, v in sampler.counts.most_common()}
        out["samples"] = n
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
