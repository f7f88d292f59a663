import math

import numpy as np
import pytest

from fuzzydwa.study.stats import (
    bootstrap_mean,
    bootstrap_paired_difference,
    bootstrap_relative_change,
    distinct,
    replay_signature,
    sign_test,
    wilson_interval,
)


@pytest.mark.parametrize(("k", "n", "low", "high"), [
    (0, 10, 0.0, 0.2775),      # published Wilson 95% intervals (e.g. Newcombe 1998, method 3)
    (5, 10, 0.2366, 0.7634),
    (8, 10, 0.4902, 0.9433),
    (10, 10, 0.7225, 1.0),
    (1, 29, 0.0061, 0.1718),
    (81, 263, 0.2553, 0.3662),
])
def test_wilson_matches_known_values(k, n, low, high):
    iv = wilson_interval(k, n)
    assert iv.estimate == pytest.approx(k / n)
    assert iv.low == pytest.approx(low, abs=1e-3)
    assert iv.high == pytest.approx(high, abs=1e-3)
    assert iv.n == n


def test_wilson_edges_and_errors():
    assert math.isnan(wilson_interval(0, 0).estimate)
    assert not wilson_interval(0, 0).defined
    wide = wilson_interval(5, 10, confidence=0.99)
    narrow = wilson_interval(5, 10, confidence=0.90)
    assert wide.low < narrow.low and wide.high > narrow.high
    with pytest.raises(ValueError):
        wilson_interval(11, 10)
    with pytest.raises(ValueError):
        wilson_interval(1, 10, confidence=1.0)


def test_bootstrap_constant_difference_is_exact():
    base = np.array([10.0, 12.0, 9.0, 15.0, 11.0])
    iv = bootstrap_paired_difference(base - 2.0, base)
    assert iv.estimate == pytest.approx(-2.0)
    assert iv.low == pytest.approx(-2.0) and iv.high == pytest.approx(-2.0)
    assert iv.n == 5


def test_bootstrap_recovers_a_known_shift_and_is_seeded():
    rng = np.random.default_rng(42)
    base = rng.uniform(20, 60, size=200)          # large variation between worlds ...
    mine = base + 1.0 + rng.normal(0, 0.1, 200)   # ... a small, consistent paired effect
    iv = bootstrap_paired_difference(mine, base, n_boot=4000, seed=3)
    assert iv.low < 1.0 < iv.high
    assert 0.015 < iv.high - iv.low < 0.05        # ~ 2 * 1.96 * 0.1 / sqrt(200) = 0.028
    again = bootstrap_paired_difference(mine, base, n_boot=4000, seed=3)
    assert (again.low, again.high) == (iv.low, iv.high)
    other = bootstrap_paired_difference(mine, base, n_boot=4000, seed=4)
    assert (other.low, other.high) != (iv.low, iv.high)


def test_bootstrap_mean_and_nan_handling():
    iv = bootstrap_mean([1.0, 2.0, 3.0, 4.0, float("nan")])
    assert iv.estimate == pytest.approx(2.5) and iv.n == 4
    assert 1.0 <= iv.low <= 2.5 <= iv.high <= 4.0
    one = bootstrap_mean([7.0])
    assert (one.estimate, one.low, one.high) == (7.0, 7.0, 7.0)
    assert not bootstrap_mean([]).defined
    pair = bootstrap_paired_difference([1.0, float("nan"), 3.0], [0.0, 1.0, 1.0])
    assert pair.n == 2 and pair.estimate == pytest.approx(1.5)
    with pytest.raises(ValueError):
        bootstrap_paired_difference([1.0, 2.0], [1.0])


@pytest.mark.parametrize(("k", "n", "low", "high"), [
    (0, 20, 0.0, 0.1611),      # Wilson 95%: 0/20 -> [0, 0.161], 20/20 -> [0.839, 1]
    (20, 20, 0.8389, 1.0),
    (10, 20, 0.2993, 0.7007),
    (3, 3, 0.4385, 1.0),       # 3 of 3 is still compatible with a 44% success rate
])
def test_wilson_on_the_compare_seed_counts(k, n, low, high):
    iv = wilson_interval(k, n)
    assert (iv.low, iv.high) == pytest.approx((low, high), abs=1e-3)


def test_sign_test_exact_binomial():
    # 6 of 6 below: 2 / 2**6; 9 of 10 below: 2 * (1 + 10) / 2**10 (binomial tails)
    assert sign_test([1.0] * 6, [2.0] * 6).p_value == pytest.approx(2 / 64)
    st = sign_test([1.0] * 9 + [3.0], [2.0] * 10)
    assert (st.below, st.above) == (9, 1)
    assert st.p_value == pytest.approx(2 * 11 / 1024)
    # fewer than 6 untied pairs can never reach 5 %, even when they all agree
    assert sign_test([1.0] * 5, [2.0] * 5).p_value > 0.05
    tied = sign_test([1.0, 2.0, 3.0], [1.0, 2.0, 4.0])
    assert tied.ties == 2 and tied.below == 1 and tied.p_value == pytest.approx(1.0)
    assert math.isnan(sign_test([1.0], [1.0]).p_value)


def test_relative_change_interval():
    base = np.array([10.0, 20.0, 30.0, 40.0])
    iv = bootstrap_relative_change(0.9 * base, base)  # 10 % less on every pair
    assert iv.estimate == pytest.approx(-10.0)
    assert (iv.low, iv.high) == pytest.approx((-10.0, -10.0))
    rng = np.random.default_rng(1)
    b = rng.uniform(40, 60, 50)
    a = b * (1 + rng.normal(0.05, 0.02, 50))
    iv = bootstrap_relative_change(a, b, seed=2)
    assert 0 < iv.low < 5.0 < iv.high < 7.0
    assert bootstrap_relative_change(a, b, seed=2) == iv
    assert not bootstrap_relative_change([], []).defined


def test_replay_signature_and_distinct():
    run = {"success": True, "reached_goal": True, "collisions": 0, "time_s": 51.3,
           "path_length_m": 34.2, "min_clearance_m": 0.12, "compute_ms_per_cycle_mean": 1.0}
    # wall-clock metrics and float round trips (CSV) do not tell replays apart
    again = dict(run, compute_ms_per_cycle_mean=9.0, time_s=51.300000000001)
    other = dict(run, time_s=51.4)
    assert replay_signature(run) == replay_signature(again) != replay_signature(other)
    assert distinct([run, again, other], replay_signature) == [run, other]
