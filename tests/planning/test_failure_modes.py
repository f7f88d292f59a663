"""The paper's Figure 2 failure modes, from real simulation runs of the bundled scenarios."""

import numpy as np
import pytest

from fuzzydwa.study.run import run_episode

SEEDS = (0, 1)
# The bare paper algorithms: the recovery layer (on by default) is what rescues classic DWA from
# these traps, so the failure modes are asserted without it.
BARE = {"recovery": {"enabled": False}}


@pytest.mark.parametrize("seed", SEEDS)
def test_trap_c_catches_classic_dwa_but_not_fuzzy_dwa(seed: int) -> None:
    dwa = run_episode("trap-c", "dwa", seed, record_obstacles=False, params=BARE)
    fuzzy = run_episode("trap-c", "fuzzy-dwa", seed, record_obstacles=False, params=BARE)
    assert dwa.planner == "dwa" and not dwa.metrics["reached_goal"]
    # Caught inside the C: it never gets past the back wall at x = 11.
    assert dwa.series["x"].max() < 11.0
    assert fuzzy.metrics["success"] and fuzzy.metrics["collisions"] == 0


@pytest.mark.parametrize("seed", SEEDS)
def test_clearance_heavy_dwa_takes_the_wide_gap_fuzzy_the_narrow(seed: int) -> None:
    dwa = run_episode("passage-narrow-wide", "dwa", seed, record_obstacles=False, params=BARE)
    fuzzy = run_episode("passage-narrow-wide", "fuzzy-dwa", seed, record_obstacles=False,
                        params=BARE)

    def gap_used(ep):  # y where the robot crosses the wall at x = 10
        i = int(np.argmax(ep.series["x"] >= 10.0))
        return ep.series["y"][i]

    assert dwa.metrics["reached_goal"] and fuzzy.metrics["success"]
    assert gap_used(dwa) > 6.8          # wide gap: y 6.8 - 10.5
    assert 4.45 < gap_used(fuzzy) < 5.55  # narrow gap: y 4.45 - 5.55
    assert fuzzy.metrics["collisions"] == 0
    assert fuzzy.metrics["path_length_m"] < dwa.metrics["path_length_m"]


@pytest.mark.parametrize("seed", SEEDS)
def test_speed_heavy_dwa_overshoots_fuzzy_dwa_stops_at_the_goal(seed: int) -> None:
    dwa = run_episode("goal-overshoot", "dwa", seed, record_obstacles=False, params=BARE)
    fuzzy = run_episode("goal-overshoot", "fuzzy-dwa", seed, record_obstacles=False, params=BARE)
    assert not dwa.metrics["reached_goal"]
    # It came near the goal at speed and went on circling (travelled far more than the 12 m).
    d = np.hypot(dwa.series["x"] - 15.0, dwa.series["y"] - 10.0)
    assert d.min() < 3.0 and dwa.metrics["path_length_m"] > 40.0
    assert fuzzy.metrics["success"] and fuzzy.metrics["collisions"] == 0
    assert fuzzy.series["v"][-1] < 0.6  # it slowed down to arrive
