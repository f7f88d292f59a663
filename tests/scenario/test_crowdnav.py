"""CrowdNav's scenes as a source (fuzzydwa.scenario.crowdnav): its cases, rules and settings."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from fuzzydwa.errors import ScenarioError
from fuzzydwa.scenario.crowdnav import CrowdSourceSpec, crowdnav_case, read_env_config
from fuzzydwa.scenario.sources import load_reference, source_from_data
from fuzzydwa.study.run import simulate

pytest.importorskip("pyrvo")

ENV_CONFIG = Path(__file__).resolve().parents[3] / "shared" / "data" / "crowdnav" / "env.config"


def _spec(**kw: object) -> CrowdSourceSpec:
    return CrowdSourceSpec.model_validate({"type": "crowd", **kw})


def test_case_i_first_person_follows_crowdnavs_circle_rule() -> None:
    # crowd_sim.py: np.random.seed(1000 + i); angle = U * 2 pi; px_noise = (U - 0.5) * v_pref;
    # py_noise = (U - 0.5) * v_pref; start = 4 (cos, sin) + noise, kept when it is at least
    # 0.3 + 0.3 + 0.2 m from the robot's start (0, -4) and goal (0, 4); goal = -start.
    checked = 0
    for case in (0, 1, 7, 499):
        rs = np.random.RandomState(1000 + case)
        angle = rs.random_sample() * np.pi * 2
        nx, ny = rs.random_sample() - 0.5, rs.random_sample() - 0.5
        px, py = 4 * np.cos(angle) + nx, 4 * np.sin(angle) + ny
        if min(math.hypot(px, py + 4), math.hypot(px, py - 4)) < 0.8:
            continue  # redrawn: the rule's later draws, checked by the next test
        start, goal, radius, v_pref = crowdnav_case(case, _spec(), 0.3)[0]
        assert start == pytest.approx((px, py), abs=1e-12)
        assert goal == pytest.approx((-px, -py), abs=1e-12)
        assert (radius, v_pref) == (0.3, 1.0)
        checked += 1
    assert checked >= 3


# Starts of CrowdNav's own code (crowd_sim.py at vita-epfl/CrowdNav 20d6780, env.config as in
# shared/data/crowdnav, reset('test', i)), printed by running it: test cases 0 and 1, circle
# crossing, and case 0 of square crossing (start, goal).
CROWDNAV_STARTS = {
    ("circle_crossing", 0): [(-2.6625559084662678, -2.837985290326649),
                             (-3.6025107218593906, 0.15897818498977118),
                             (3.7670532713727254, 0.7451563030179347),
                             (1.887199241037489, -3.1111986546762234),
                             (-3.4340226851763447, 2.7512881890275414)],
    ("circle_crossing", 1): [(-1.6189844599022485, 3.4489804011123173),
                             (-4.101755541185293, 1.3870311744563686),
                             (-2.684570229123627, 3.3076477417756927),
                             (-3.1461099805263375, -2.395943618624726),
                             (-3.568137288645946, -0.09396271135001999)],
}
CROWDNAV_SQUARE_0 = [
    ((-0.5750347156220287, 4.502828643490245), (2.410957007139991, 3.7247453518203533)),
    ((0.20354812384544563, -1.028055386542942), (-1.1656609867418999, 3.417407242530616)),
    ((3.7123476679120433, -1.078458721911587), (-0.9112825997619217, 2.4353941459214)),
    ((4.426686021903754, 4.526443992215418), (-4.655717173387554, -0.8456904695509215)),
    ((4.910137422990989, -1.6036231636471143), (-3.533435969444019, -1.3812293239243822))]


def test_cases_equal_crowdnavs_own_draws() -> None:
    for (scene, case), starts in CROWDNAV_STARTS.items():
        people = crowdnav_case(case, _spec(scene=scene), 0.3)
        assert np.allclose([p[0] for p in people], starts, rtol=0, atol=1e-12)
        assert np.allclose([p[1] for p in people], [(-x, -y) for x, y in starts], rtol=0,
                           atol=1e-12)
    people = crowdnav_case(0, _spec(scene="square_crossing"), 0.3)
    assert np.allclose([(p[0], p[1]) for p in people], CROWDNAV_SQUARE_0, rtol=0, atol=1e-12)


# Outcomes of CrowdNav's ORCA robot (crowd_nav/test.py --policy orca, invisible) on test cases
# 0-11, from its own code: R reach goal, C collision, with the episode's time (s).
CROWDNAV_ORCA = [("C", 6.0), ("C", 3.25), ("C", 4.5), ("R", 8.5), ("R", 10.75), ("C", 3.75),
                 ("R", 10.5), ("R", 8.5), ("C", 6.25), ("R", 11.5), ("C", 5.5), ("C", 8.0)]


def test_robot_orca_on_the_holonomic_robot_repeats_crowdnavs_orca_baseline() -> None:
    src = source_from_data({"type": "crowd", "robot": "crowdnav-holonomic",
                            "window": {"dt_s": 0.25, "horizon_s": 0.25}}, Path("."))
    sc = src.scenario(src.worlds()[0])
    got = []
    for case in range(len(CROWDNAV_ORCA)):
        ep, _ = simulate(sc, "orca", case, {"recovery": {"enabled": False},
                                             "compensation": False}, record_obstacles=False)
        m = ep.metrics
        got.append(("R" if m["success"] else "C" if m["crowd_collision"] else "T",
                    m["crowd_time_s"]))
        assert m["crowd_steps"] == round(m["crowd_time_s"] / 0.25)
        assert 0 <= m["discomfort_frequency"] <= 1
    assert got == CROWDNAV_ORCA


def test_a_timeout_is_counted_as_crowdnav_counts_it() -> None:
    # 25 s limit: the last step starts at 23.75 s, so a robot that never moves stops at 24 s
    sc = load_reference("crowd:circle_crossing?human_num=0")
    assert sc.setup(0).time_limit_s == 24.0
    assert sc.window.goal_tolerance_m == sc.robot.radius_m == 0.3  # CrowdNav's goal rule


@pytest.mark.parametrize(("data", "needle"), [
    ({"human_num": -1}, "human_num"),
    ({"human_radius_m": 0}, "human_radius_m"),
    ({"scene": "triangle_crossing"}, "scene"),
    ({"time_step_s": -0.25}, "time_step_s"),
])
def test_bad_settings_give_one_line(data: dict[str, object], needle: str) -> None:
    with pytest.raises(ScenarioError) as info:
        source_from_data({"type": "crowd", **data}, Path("."))
    text = str(info.value)
    assert needle in text and "\n" not in text


def test_an_unknown_scene_reference_gives_one_line() -> None:
    with pytest.raises(ScenarioError) as info:
        load_reference("crowd:triangle")
    assert "unknown crowd scene 'triangle'" in str(info.value) and "\n" not in str(info.value)


@pytest.mark.skipif(not ENV_CONFIG.is_file(), reason="shared/data/crowdnav/env.config absent")
def test_env_config_settings_are_read_and_the_entry_wins() -> None:
    values = read_env_config(ENV_CONFIG)
    assert values["human_num"] == 5 and values["time_step_s"] == 0.25
    assert values["scene"] == "circle_crossing" and values["visible"] is False
    src = source_from_data({"type": "crowd", "env_config": str(ENV_CONFIG), "human_num": 3},
                           Path("."))
    assert src.spec.human_num == 3 and src.spec.circle_radius_m == 4.0  # type: ignore[attr-defined]


def test_a_bad_env_config_gives_one_line(tmp_path: Path) -> None:
    bad = tmp_path / "env.config"
    bad.write_text("[sim]\nhuman_num = many\n")
    with pytest.raises(ScenarioError) as info:
        source_from_data({"type": "crowd", "env_config": str(bad)}, Path("."))
    assert "env.config" in str(info.value) and "\n" not in str(info.value)
