"""Benchmark the fuzzy weight controller against scikit-fuzzy's ``skfuzzy.control``.

Usage::

    .venv/bin/python benchmarks/bench_fuzzy.py [--seed 0] [--single-repeats 20000]

Prints one JSON object: microseconds per single evaluation (median), milliseconds per
10,000-input batch (median), evaluations per second, scikit-fuzzy milliseconds per evaluation
(median of ``--sk-repeats`` computes through one reused ControlSystemSimulation, universe step
0.0005 as in tests/test_fuzzy.py) and the speed-up ratios.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
import warnings

import numba
import numpy as np
import skfuzzy as fuzz
from skfuzzy import control as skctrl

from fuzzydwa.fuzzy import OUTPUT_NAMES, FuzzyVariable, FuzzyWeightController

STEP = 0.0005


def _universe(var: FuzzyVariable) -> np.ndarray:
    lo, hi = var.domain
    return np.linspace(lo, hi, int(round((hi - lo) / STEP)) + 1)


def _sk_simulation(c: FuzzyWeightController) -> skctrl.ControlSystemSimulation:
    def fill(v, var: FuzzyVariable):
        for mf in var.sets:
            f = fuzz.trapmf if mf.kind == "trapezoid" else fuzz.trimf
            v[mf.name] = f(v.universe, list(mf.points))
        return v

    ants = [fill(skctrl.Antecedent(_universe(v), v.name), v) for v in c.inputs]
    cons = [fill(skctrl.Consequent(_universe(v), v.name, defuzzify_method="centroid"), v)
            for v in c.outputs]
    rules = [skctrl.Rule(ants[0][r.antecedent[0]] & ants[1][r.antecedent[1]],
                         [cons[i][r.consequent[i]] for i in range(3)]) for r in c.rules]
    return skctrl.ControlSystemSimulation(skctrl.ControlSystem(rules), cache=False)


def _median_s(fn, repeats: int) -> float:
    times = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter()
        fn()
        times[i] = time.perf_counter() - t0
    return float(np.median(times))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--single-repeats", type=int, default=20000)
    parser.add_argument("--batch-repeats", type=int, default=50)
    parser.add_argument("--batch-size", type=int, default=10000)
    parser.add_argument("--sk-repeats", type=int, default=20)
    args = parser.parse_args()

    rng = np.random.default_rng(args.seed)
    c = FuzzyWeightController.paper()
    t0 = time.perf_counter()
    c(1.0, 1.0)  # compiles the kernel, or loads it from numba's on-disk cache
    first_call_s = time.perf_counter() - t0

    g, o = float(rng.uniform(0, 4)), float(rng.uniform(0, 2))
    single_s = _median_s(lambda: c(g, o), args.single_repeats)
    g1, o1 = np.array([g]), np.array([o])
    single_arr_s = _median_s(lambda: c(g1, o1), args.single_repeats)

    dg = rng.uniform(0, 4, args.batch_size)
    do = rng.uniform(0, 2, args.batch_size)
    batch_s = _median_s(lambda: c(dg, do), args.batch_repeats)

    sim = _sk_simulation(c)
    pts = np.column_stack([rng.uniform(0, 4, args.sk_repeats), rng.uniform(0, 2, args.sk_repeats)])
    sk_times = np.empty(len(pts))
    max_diff = 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)  # skfuzzy's np.maximum(a, b, out)
        for i, (pg, po) in enumerate(pts):
            t0 = time.perf_counter()
            sim.input["dist_goal"] = float(pg)
            sim.input["dist_obstacle"] = float(po)
            sim.compute()
            sk_times[i] = time.perf_counter() - t0
            ref = np.array([sim.output[n] for n in OUTPUT_NAMES])
            max_diff = max(max_diff, float(np.max(np.abs(c(pg, po)[0] - ref))))
    sk_s = float(np.median(sk_times))

    print(json.dumps({
        "single_eval_us": round(single_s * 1e6, 2),
        "single_eval_1elem_array_us": round(single_arr_s * 1e6, 2),
        "batch_size": args.batch_size,
        "batch_ms": round(batch_s * 1e3, 3),
        "single_evals_per_s": round(1.0 / single_s),
        "batch_evals_per_s": round(args.batch_size / batch_s),
        "skfuzzy_control_ms_per_eval": round(sk_s * 1e3, 2),
        "skfuzzy_universe_step": STEP,
        "speedup_single_vs_skfuzzy": round(sk_s / single_s, 1),
        "speedup_batch_per_eval_vs_skfuzzy": round(sk_s / (batch_s / args.batch_size), 1),
        "max_abs_diff_vs_skfuzzy": max_diff,
        "first_call_s": round(first_call_s, 3),
        "repeats": {"single": args.single_repeats, "batch": args.batch_repeats,
                    "skfuzzy": args.sk_repeats},
        "machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                    "numpy": np.__version__, "numba": numba.__version__},
    }, indent=2))


if __name__ == "__main__":
    main()
