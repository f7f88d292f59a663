"""bench_mppi.py times every phase and critic of a cycle; mppi_values.py compares dumps."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def _run(*args: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"))
    done = subprocess.run([sys.executable, *args], cwd=ROOT, env=env, capture_output=True,
                          text=True, check=True)
    return json.loads(done.stdout)


def test_bench_mppi_breaks_a_cycle_down_by_phase_and_critic():
    out = _run("benchmarks/bench_mppi.py", "--cycles", "3", "--batch", "40", "--steps", "30",
               "--path-left", "0.5")
    assert [m["model"] for m in out["models"]] == ["diff_drive", "omni", "ackermann"]
    assert out["path_left_m"] == 0.5
    for m in out["models"]:
        assert set(m["critic_ms"]) == {"mppi-constraint", "mppi-cost", "mppi-goal",
                                       "mppi-goal-angle", "mppi-path-align",
                                       "mppi-path-follow", "mppi-path-angle",
                                       "mppi-prefer-forward"}
        for key in ("ms_noise", "ms_rollout", "ms_critics", "ms_update", "ms_softmax",
                    "ms_smoothing"):
            assert m[key] > 0.0, key
        assert m["ms_p10"] <= m["ms_median"] <= m["ms_p90"]
    assert [p["model"] for p in out["planner_cycle"]] == ["diff_drive", "omni"]


def test_mppi_values_compare_counts_the_arrays_that_differ(tmp_path):
    a, b = tmp_path / "a.npz", tmp_path / "b.npz"
    np.savez(a, **{"m/0/x": np.zeros(3), "m/0/weights": np.ones(2), "m/1/x": np.zeros(3)})
    np.savez(b, **{"m/0/x": np.array([0.0, 1e-15, 0.0]), "m/0/weights": np.ones(2),
                   "m/1/x": np.array([-0.0, 0.0, 2e-15])})
    out = _run("benchmarks/mppi_values.py", "--compare", str(a), str(b))
    # -0.0 differs from 0.0 in a byte, though not in value
    assert out == {"arrays": 3, "differ": 2, "max_abs_difference": {"x": 2e-15}}
