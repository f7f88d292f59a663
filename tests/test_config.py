"""Validated configuration records: the paper's defaults and rejection of bad values."""

from __future__ import annotations

import dataclasses
import math

import pytest

from fuzzydwa.config import (
    JACKAL_RADIUS_M,
    ROBOT_PRESETS,
    RobotConfig,
    SensorConfig,
    WindowConfig,
    preset_window,
    read_yaml,
    robot_preset,
)
from fuzzydwa.errors import ConfigError


def test_defaults_are_the_papers_table_2():
    r = RobotConfig()
    assert (r.v_min_mps, r.v_max_mps) == (0.0, 1.0)
    assert r.w_max_radps == pytest.approx(math.radians(20.0))
    assert r.a_v_mps2 == 0.2
    assert r.a_w_radps2 == pytest.approx(math.radians(50.0))
    w = WindowConfig()
    assert (w.dt_s, w.horizon_s) == (0.1, 3.0)
    assert w.v_resolution_mps == 0.01
    assert w.w_resolution_radps == pytest.approx(math.radians(1.0))
    assert w.clearance_cap_m == 2.0
    assert (w.goal_tolerance_m, w.subgoal_radius_m, w.conflict_radius_m) == (0.5, 1.5, 0.5)
    assert w.steps == 30
    assert SensorConfig().range_m == 5.0


@pytest.mark.parametrize("field", ["v_max_mps", "w_max_radps", "a_v_mps2", "a_w_radps2",
                                   "radius_m"])
@pytest.mark.parametrize("value", [0.0, -1.0, float("nan"), float("inf")])
def test_robot_rejects_non_positive_or_non_finite(field, value):
    with pytest.raises(ConfigError) as info:
        RobotConfig(**{field: value})
    assert field in str(info.value) and "robot" in str(info.value)


def test_robot_v_min_above_v_max():
    with pytest.raises(ConfigError, match="v_min_mps"):
        RobotConfig(v_min_mps=0.5, v_max_mps=0.4)
    assert RobotConfig(v_min_mps=-0.2).v_min_mps == -0.2
    with pytest.raises(ConfigError):
        RobotConfig(v_min_mps=float("nan"))


@pytest.mark.parametrize("field", ["dt_s", "horizon_s", "v_resolution_mps",
                                   "w_resolution_radps", "clearance_cap_m", "goal_tolerance_m",
                                   "subgoal_radius_m", "max_samples_v", "max_samples_w",
                                   "threads"])
def test_window_rejects_non_positive(field):
    with pytest.raises(ConfigError, match=field):
        WindowConfig(**{field: 0})
    with pytest.raises(ConfigError, match=field):
        WindowConfig(**{field: float("nan")})


def test_window_conflict_radius_may_be_zero_not_negative():
    assert WindowConfig(conflict_radius_m=0.0).conflict_radius_m == 0.0
    with pytest.raises(ConfigError):
        WindowConfig(conflict_radius_m=-0.1)


@pytest.mark.parametrize(("dt", "horizon", "steps"), [(0.1, 3.0, 30), (0.05, 1.0, 20),
                                                      (0.2, 0.2, 1), (0.1, 2.96, 30)])
def test_window_steps(dt, horizon, steps):
    assert WindowConfig(dt_s=dt, horizon_s=horizon).steps == steps


def test_configs_are_frozen():
    r = RobotConfig()
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.v_max_mps = 2.0  # type: ignore[misc]


def test_robot_presets_paper_and_jackal():
    assert robot_preset("paper") == RobotConfig()
    j = robot_preset("jackal")
    assert j is ROBOT_PRESETS["jackal"]
    assert (j.v_min_mps, j.v_max_mps) == (0.0, 2.0)
    assert (j.a_v_mps2, j.a_w_radps2, j.w_max_radps) == (10.0, 20.0, 1.57)
    assert j.radius_m == JACKAL_RADIUS_M == 0.25
    # Fields the brief does not set are RobotConfig's defaults.
    assert (j.safety_margin_m, j.margin_speed_mps) == (RobotConfig().safety_margin_m,
                                                       RobotConfig().margin_speed_mps)
    from fuzzydwa.scenario import barn

    assert barn.JACKAL_RADIUS_M == JACKAL_RADIUS_M


def test_the_limo_preset_is_its_datasheet_in_ackermann_mode():
    from fuzzydwa.robot import robot_model
    r = robot_preset("limo-ackermann")
    assert (r.model, r.min_turning_radius_m, r.v_min_mps, r.v_max_mps) == (
        "ackermann", 0.4, 0.0, 1.0)
    xs, ys = zip(*r.footprint, strict=True)
    assert (max(xs) - min(xs), max(ys) - min(ys)) == pytest.approx((0.322, 0.220))
    assert r.radius_m == pytest.approx(math.hypot(0.161, 0.110))
    # full speed on the tightest circle is the fastest turn
    assert r.w_max_radps == pytest.approx(r.v_max_mps / r.min_turning_radius_m)
    car = robot_model(r)
    assert car.clamp((0.4, 2.5), (0.4, 1.0), 0.1) == pytest.approx((0.4, 1.0))  # |w| <= v / R
    # what the datasheet does not give is RobotConfig's
    d = RobotConfig()
    assert (r.a_v_mps2, r.a_w_radps2, r.safety_margin_m) == (d.a_v_mps2, d.a_w_radps2,
                                                             d.safety_margin_m)


def test_the_ridgeback_preset_is_its_datasheet_and_controller_limits():
    from fuzzydwa.robot import Omni, robot_model
    r = robot_preset("ridgeback")
    assert isinstance(robot_model(r), Omni)
    xs, ys = zip(*r.footprint, strict=True)
    assert (max(xs) - min(xs), max(ys) - min(ys)) == pytest.approx((0.960, 0.793))
    # ridgeback_control/config/control.yaml: x, y 1.1 m/s at 2.5 m/s^2; yaw 2.0 at 1.0
    assert (r.v_min_mps, r.v_max_mps, r.vy_max_mps, r.a_v_mps2, r.a_vy_mps2) == (
        -1.1, 1.1, 1.1, 2.5, 2.5)
    assert (r.w_max_radps, r.a_w_radps2) == (2.0, 1.0)
    # its window is capped for compute (config.PRESET_WINDOWS)
    assert preset_window("ridgeback") == {"max_samples_v": 11, "max_samples_w": 11,
                                          "max_samples_vy": 7}


def test_unknown_robot_preset_suggests_and_names_the_place():
    with pytest.raises(ConfigError) as info:
        robot_preset("jackall", "--robot")
    err = info.value
    assert err.where == "--robot"
    assert "unknown robot preset 'jackall'" in err.message
    assert "did you mean 'jackal'" in err.message and "paper" in err.message
    with pytest.raises(ConfigError, match="known: crowdnav, crowdnav-holonomic, crowdnav-paper, "
                       "jackal, jackal-rect, limo-ackermann, paper, ridgeback"):
        robot_preset("zzz")


def test_read_yaml_refuses_a_repeated_key_and_names_it(tmp_path):
    p = tmp_path / "controller.yaml"
    p.write_text("rules:\n  - a\nterms: {x: 1}\nrules: []\n")
    with pytest.raises(ConfigError, match=r"duplicate key 'rules' \(line 4\)") as info:
        read_yaml(p)
    assert info.value.where == str(p)
    p.write_text("a: {x: 1}\nb: {x: 2}\nbase: &b {k: 1}\nc:\n  <<: *b\n  k: 2\n")
    assert read_yaml(p) == {"a": {"x": 1}, "b": {"x": 2}, "base": {"k": 1}, "c": {"k": 2}}
    p.write_text('1: int\n"1": str\nloop: &l [a, *l]\n')  # two keys; a recursive alias
    data = read_yaml(p)
    assert data[1] == "int" and data["1"] == "str" and data["loop"][1] is data["loop"]
