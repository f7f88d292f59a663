"""``fuzzydwa irsim`` on the command line: a world file in, IR-SIM's outcome out."""

from __future__ import annotations

import os
import time
from pathlib import Path

from click.testing import CliRunner

from fuzzydwa.cli import cli

os.environ.setdefault("MPLBACKEND", "Agg")

STATIC = Path(__file__).resolve().parents[2] / "examples" / "irsim" / "static.yaml"


def test_irsim_command_prints_that_fuzzy_dwa_arrived() -> None:
    # 600 steps bound the episode (fuzzy_dwa arrives in about 285 on this world)
    start = time.monotonic()
    res = CliRunner().invoke(cli, ["irsim", str(STATIC), "--seeds", "1",
                                   "--behaviours", "fuzzy_dwa", "--max-steps", "600"])
    assert res.exit_code == 0, res.output
    assert time.monotonic() - start < 120
    assert "IR-SIM: outcomes over 1 seeds" in res.output
    rows = [line.replace("│", " ").split() for line in res.output.splitlines()
            if "fuzzy_dwa" in line]
    assert len(rows) == 1, res.output
    world, behaviour, arrived, collision, timeout, mean = rows[0]
    assert (world, behaviour) == ("static", "fuzzy_dwa")
    assert (arrived, collision, timeout) == ("1", "0", "0"), res.output
    assert 0 < float(mean) < 600


def test_irsim_command_runs_the_layout_in_fuzzydwas_simulator() -> None:
    res = CliRunner().invoke(cli, ["irsim", str(STATIC), "--seeds", "1", "--simulator",
                                   "fuzzydwa", "--behaviours", "fuzzy_dwa", "--max-steps", "600"])
    assert res.exit_code == 0, res.output
    assert "fuzzydwa's simulator on IR-SIM's layouts: outcomes over 1 seeds" in res.output
    rows = [line.replace("│", " ").split() for line in res.output.splitlines()
            if "fuzzy_dwa" in line]
    assert len(rows) == 1 and rows[0][2:5] == ["1", "0", "0"], res.output


def test_irsims_own_behaviour_in_fuzzydwas_simulator_is_one_line() -> None:
    res = CliRunner().invoke(cli, ["irsim", str(STATIC), "--seeds", "1", "--simulator",
                                   "fuzzydwa", "--behaviours", "rvo"])
    assert res.exit_code == 2
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and "behaviour 'rvo' is IR-SIM's own" in lines[0], res.output
    assert "Traceback" not in res.output
