"""The verdict rule on made-up run records: holds, does not hold, inconclusive, unchecked."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzydwa.compare.verdict import (
    MIN_PAIRS,
    PAPER_CLAIMS,
    VerdictStatus,
    change_sentence,
    claims_for,
    compute_verdict,
    judge,
    ordering_check,
    pair_values,
    paired_stats,
    scenario_kind,
    status_label,
)

HOLDS = VerdictStatus.HOLDS
FAILS = VerdictStatus.DOES_NOT_HOLD
UNCHECKED = VerdictStatus.CANNOT_BE_CHECKED
INCONCLUSIVE = VerdictStatus.INCONCLUSIVE


def rec(planner: str, seed: int, time_s: float, length: float, success: bool = True,
        status: str = "ok", collisions: int = 0, reached: bool | None = None
        ) -> dict[str, object]:
    return {"planner": planner, "seed": seed, "status": status, "success": success,
            "reached_goal": success if reached is None else reached, "collisions": collisions,
            "time_s": time_s, "path_length_m": length}


def runs(planner: str, times: list[float], lengths: list[float],
         success: list[bool] | None = None, collisions: list[int] | None = None
         ) -> list[dict[str, object]]:
    success = success or [True] * len(times)
    collisions = collisions or [0] * len(times)
    return [rec(planner, i, t, ln, s, collisions=c) for i, (t, ln, s, c) in
            enumerate(zip(times, lengths, success, collisions, strict=True))]


def spread(centre: float, n: int, step: float = 0.7) -> list[float]:
    """``n`` distinct values around ``centre`` (seeds differ, as jittered runs do)."""
    return [centre + step * (i - n / 2) / n for i in range(n)]


def test_paper_claims_table_is_cited_data():
    assert len(PAPER_CLAIMS) == 8
    one_way = {(c.baseline, c.metric): c.reduction_pct for c in claims_for("one-way")}
    assert one_way == {("dwa", "time_s"): 25.6, ("astar-dwa", "time_s"): 13.8,
                       ("dwa", "path_length_m"): 10.2, ("astar-dwa", "path_length_m"): 3.7}
    round_trip = {(c.baseline, c.metric): c.reduction_pct for c in claims_for("round-trip")}
    assert round_trip == {("dwa", "time_s"): 22.6, ("astar-dwa", "time_s"): 4.5,
                          ("dwa", "path_length_m"): 3.3, ("astar-dwa", "path_length_m"): 2.2}
    means = {(c.kind, c.baseline, c.metric): (c.paper_baseline_mean, c.paper_subject_mean)
             for c in PAPER_CLAIMS}
    assert means[("one-way", "dwa", "time_s")] == (64.58, 48.84)
    assert means[("one-way", "astar-dwa", "path_length_m")] == (32.22, 31.02)
    assert means[("round-trip", "dwa", "path_length_m")] == (38.73, 36.63)
    assert means[("round-trip", "astar-dwa", "time_s")] == (51.88, 49.57)
    # The paper's A*-DWA reductions agree with its averages (to its rounding); three of the
    # DWA ones do not (one-way time, round-trip time and length).
    for c in PAPER_CLAIMS:
        if c.baseline == "astar-dwa":
            assert c.derived_pct == pytest.approx(c.reduction_pct, abs=0.1)
    off = {(c.kind, c.metric) for c in PAPER_CLAIMS if abs(c.derived_pct - c.reduction_pct) > 0.15}
    assert off == {("one-way", "time_s"), ("round-trip", "time_s"),
                   ("round-trip", "path_length_m")}
    assert claims_for(None) == ()


@pytest.mark.parametrize(("name", "kind"), [
    ("paper-one-way", "one-way"), ("paper-one-way-dense", "one-way"),
    ("paper-round-trip", "round-trip"), ("paper-round-trip-2", "round-trip"),
    ("open-field", None), ("one-way", None), ("corridor-crossing", None)])
def test_scenario_kind_from_name(name, kind):
    assert scenario_kind(name) == kind


def test_claim_holds_on_a_clear_difference_with_enough_seeds():
    n = 8
    records = runs("fuzzy-dwa", spread(40, n), spread(30, n)) + \
        runs("dwa", [t + 10 for t in spread(40, n)][::-1], spread(33, n))
    v = compute_verdict("paper-one-way", records, ["dwa", "fuzzy-dwa"])
    assert v.kind == "one-way"
    t = v.find("dwa", "time_s")
    assert t is not None and t.status is HOLDS and t.label == "holds"
    st = t.stats
    assert st.n == n and st.n_pairs == n and st.wins == n
    assert st.difference.high < 0 and st.difference.estimate == pytest.approx(-10.0)
    assert st.change_pct == pytest.approx(-10 / 50 * 100, abs=0.1)
    assert st.sign.p_value == pytest.approx(2 / 2 ** n)  # exact binomial, all 8 agree
    assert t.paper is not None and t.paper.change_pct == -25.6
    assert "paper: -25.6%" in t.reason and "8/8" in t.reason
    d = t.to_dict()
    assert d["status"] == "holds" and d["n"] == n
    assert d["p_value"] == pytest.approx(2 / 2 ** n)
    assert d["difference"]["high"] < 0
    assert d["change_pct"]["estimate"] == pytest.approx(-20.0, abs=0.1)
    assert d["subject_success_ci"]["low"] == pytest.approx(0.6756, abs=1e-3)  # Wilson 8/8
    # astar-dwa was not run: its claims are listed and cannot be checked.
    a = v.find("astar-dwa", "time_s")
    assert a is not None and a.status is UNCHECKED and "not run" in a.reason
    assert v.orderings == ()
    assert v.sentences()[0].startswith("Against dwa, fuzzy-dwa reduces time by 20.0% (95% CI ")
    assert v.to_dict()["sign_convention"].startswith("change = (subject - baseline)")


def test_three_seeds_are_never_enough():
    # mixed signs: inconclusive, with its n
    mixed = runs("fuzzy-dwa", [40, 52, 44], [30, 31, 32]) + runs("dwa", [50, 50, 50],
                                                                 [33, 30, 35])
    for metric in ("time_s", "path_length_m"):
        c = judge(paired_stats(mixed, "fuzzy-dwa", "dwa", metric))
        assert c.status is INCONCLUSIVE and c.label == "inconclusive (n = 3, fewer than 6 pairs)"
    # even three seeds that all agree by a wide margin do not make a verdict
    clear = runs("fuzzy-dwa", [40, 41, 42], [30, 31, 32]) + runs("dwa", [60, 61, 62],
                                                                 [40, 41, 42])
    c = judge(paired_stats(clear, "fuzzy-dwa", "dwa", "time_s"))
    assert c.stats.difference.high < 0  # the bootstrap interval alone would say "holds"
    assert c.status is INCONCLUSIVE and f"fewer than {MIN_PAIRS}" in c.reason
    assert "too few pairs to tell" in change_sentence("fuzzy-dwa", "dwa", c.stats, None)


def test_claim_does_not_hold_when_subject_clearly_slower():
    n = 7
    records = runs("fuzzy-dwa", spread(60, n), spread(30, n)) + \
        runs("dwa", spread(50, n), spread(33, n))
    v = compute_verdict("paper-round-trip", records, ["dwa", "fuzzy-dwa"])
    t = v.find("dwa", "time_s")
    assert t is not None and t.status is FAILS
    assert t.stats.difference.low > 0 and t.stats.change_pct > 0
    assert "slower" in t.reason
    length = v.find("dwa", "path_length_m")
    assert length is not None and length.status is HOLDS
    assert "increases time by 20.0%" in v.sentences()[0]


def test_noise_around_zero_is_inconclusive():
    rng = np.random.default_rng(5)
    base = rng.uniform(40, 60, 20)
    noise = np.array([(1 + i % 3) * (1 if i % 2 else -1) for i in range(20)], dtype=float)
    records = runs("fuzzy-dwa", list(base + noise), [30.0] * 20) + \
        runs("dwa", list(base), [30.0] * 20)
    c = judge(paired_stats(records, "fuzzy-dwa", "dwa", "time_s"))
    assert c.stats.n == 20 and c.stats.difference.low < 0 < c.stats.difference.high
    assert c.status is INCONCLUSIVE and c.label == "inconclusive (n = 20, interval includes 0)"
    assert "contains zero" in c.reason
    # equal on every pair: no difference, not a "does not hold"
    tie = judge(paired_stats(runs("fuzzy-dwa", spread(40, 8), [1] * 8)
                             + runs("dwa", spread(40, 8), [1] * 8), "fuzzy-dwa", "dwa",
                             "time_s"))
    assert tie.status is INCONCLUSIVE and tie.stats.sign.ties == 8


def test_identical_replays_count_once():
    # ten seeds that change nothing (a deterministic scenario): one observation, not ten
    records = runs("fuzzy-dwa", [40] * 10, [30] * 10) + runs("dwa", [50] * 10, [33] * 10)
    st = paired_stats(records, "fuzzy-dwa", "dwa", "time_s")
    assert st.n_pairs == 10 and st.n == 1 and st.distinct_seeds == (0,)
    c = judge(st)
    assert c.status is INCONCLUSIVE and "9 identical replays counted once" in c.reason
    assert st.subject_counts.distinct == 1
    assert st.subject_counts.success_ci.low < 0.25  # Wilson of 1/1, not of 10/10


def test_only_seeds_where_both_succeeded_are_compared():
    # fuzzy fails seed 0 (where it would look fast); dwa fails seed 2.
    fuzzy = runs("fuzzy-dwa", [10, 45, 45.5], [5, 30, 30], [False, True, True])
    dwa = runs("dwa", [50, 50, 5], [34, 34, 2], [True, True, False])
    st = paired_stats(fuzzy + dwa, "fuzzy-dwa", "dwa", "time_s")
    assert st.seeds == (1,)
    assert st.subject_mean == 45 and st.baseline_mean == 50
    assert st.subject_successes == 2 and st.baseline_successes == 2
    assert judge(st).status is INCONCLUSIVE


def test_error_records_count_as_runs_but_never_as_successes():
    records = runs("fuzzy-dwa", [40], [30]) + runs("dwa", [50], [33]) + [
        rec("fuzzy-dwa", 1, math.nan, math.nan, True, status="error")]
    st = paired_stats(records, "fuzzy-dwa", "dwa", "time_s")
    assert st.subject_runs == 2 and st.subject_successes == 1 and st.seeds == (0,)
    assert st.subject_counts.errors == 1 and st.subject_counts.distinct == 2


@pytest.mark.parametrize(("fuzzy_ok", "dwa_ok", "words"), [
    ([False, False], [True, True], "fuzzy-dwa never succeeded (2 timeouts) while dwa did"),
    ([False, False], [False, False], "neither planner ever succeeded"),
    ([True, True], [False, False], "dwa never succeeded (2 timeouts) while fuzzy-dwa did"),
    ([True, False], [False, True], "never succeeded on the same seed"),
])
def test_when_a_planner_never_succeeds(fuzzy_ok, dwa_ok, words):
    records = runs("fuzzy-dwa", [40, 40.5], [30, 30], fuzzy_ok) + \
        runs("dwa", [50, 50.5], [33, 33], dwa_ok)
    v = compute_verdict("paper-one-way", records, ["dwa", "astar-dwa", "fuzzy-dwa"])
    c = v.find("dwa", "time_s")
    assert c is not None and c.status is UNCHECKED
    assert words in c.reason
    # a planner that never collided is not said to have failed "without a collision"
    assert "collision" not in c.reason
    assert f"fuzzy-dwa {sum(fuzzy_ok)}/2" in c.reason and f"dwa {sum(dwa_ok)}/2" in c.reason
    assert v.sentences()[0] == ("Against dwa, fuzzy-dwa's time and length cannot be compared "
                                "(no seed on which both succeeded).")


def test_failure_wording_names_collisions_only_when_there_were_some():
    dwa = [rec("dwa", 0, 150, 20, False, collisions=1, reached=False),
           rec("dwa", 1, 60, 35, False, collisions=2, reached=True),
           rec("dwa", 2, 150, 10, False)]
    fuzzy = runs("fuzzy-dwa", [40, 41, 42], [30, 30, 30])
    c = judge(paired_stats(dwa + fuzzy, "fuzzy-dwa", "dwa", "time_s"))
    assert ("dwa never succeeded (2 timeouts, 1 of them with a collision; 1 reached the goal "
            "after a collision)") in c.reason


def test_lower_success_rate_is_noted_even_when_the_claim_holds():
    n = 8
    ok = [True, False] * 4
    records = runs("fuzzy-dwa", spread(40, n), [30] * n, ok) + \
        runs("dwa", [t + 10 for t in spread(40, n)], [33] * n)
    c = judge(paired_stats(records, "fuzzy-dwa", "dwa", "time_s"))
    assert c.stats.n == 4 and c.status is INCONCLUSIVE  # 4 pairs: too few
    records = runs("fuzzy-dwa", spread(40, 16), [30] * 16, ok * 2) + \
        runs("dwa", [t + 10 for t in spread(40, 16)], [33] * 16)
    c = judge(paired_stats(records, "fuzzy-dwa", "dwa", "time_s"))
    assert c.status is HOLDS and "succeeded less often" in c.reason


def test_pair_values_and_paper_claim():
    sub = [31.0, 30.5, 31.2, 30.8, 31.1, 30.9]
    base = [32.0, 31.9, 32.3, 31.7, 32.2, 32.1]
    st = pair_values("fuzzy-dwa", "astar-dwa", "path_length_m", range(6), sub, base)
    c = judge(st, claims_for("one-way")[3])
    assert c.status is HOLDS
    assert c.stats.change_pct == pytest.approx((sum(sub) - sum(base)) / sum(base) * 100)
    assert "shorter" in c.reason and "paper: -3.7%" in c.reason
    assert c.to_dict()["paper_reduction_pct"] == 3.7
    assert c.to_dict()["paper_change_pct"] == -3.7
    with pytest.raises(ValueError):
        pair_values("a", "b", "time_s", [0, 1], [1.0], [2.0])


def test_ordering_check():
    n = 8
    records = runs("fuzzy-dwa", spread(40, n), spread(30, n)) + \
        runs("astar-dwa", spread(45, n), spread(31, n)) + \
        runs("dwa", spread(50, n), [31 + (0.5 if i % 2 else -0.5) for i in range(n)])
    t = ordering_check(records, "time_s")
    assert t.status is HOLDS and t.measured_order == ("fuzzy-dwa", "astar-dwa", "dwa")
    assert t.n == n and [(a, b) for a, b, _ in t.steps] == [("fuzzy-dwa", "astar-dwa"),
                                                            ("astar-dwa", "dwa")]
    length = ordering_check(records, "path_length_m")
    assert length.status is INCONCLUSIVE  # dwa's length straddles astar-dwa's
    v = compute_verdict("paper-one-way", records, ["dwa", "astar-dwa", "fuzzy-dwa"])
    assert [o.status for o in v.orderings] == [HOLDS, INCONCLUSIVE]
    assert len(v.claims) == 4 and all(c.paper is not None for c in v.claims)
    few = ordering_check(records[:2] + records[n:n + 2] + records[2 * n:2 * n + 2], "time_s")
    assert few.status is INCONCLUSIVE and few.label == "inconclusive (n = 2, fewer than 6 pairs)"


def test_other_scenarios_get_a_verdict_without_paper_numbers():
    n = 6
    records = runs("fuzzy-dwa", spread(40, n), spread(30, n)) + \
        runs("dwa", spread(50, n), spread(33, n)) + \
        runs("astar-dwa", spread(30, n), spread(35, n))
    v = compute_verdict("open-field", records, ["dwa", "astar-dwa", "fuzzy-dwa"])
    assert v.kind is None and v.orderings == ()
    assert [(c.stats.baseline, c.stats.metric) for c in v.claims] == [
        ("dwa", "time_s"), ("dwa", "path_length_m"), ("astar-dwa", "time_s"),
        ("astar-dwa", "path_length_m")]
    assert all(c.paper is None for c in v.claims)
    assert v.find("astar-dwa", "time_s").status is FAILS  # type: ignore[union-attr]
    assert v.find("astar-dwa", "path_length_m").status is HOLDS  # type: ignore[union-attr]
    d = v.to_dict()
    assert d["claims"][0]["paper_reduction_pct"] is None and d["min_pairs"] == MIN_PAIRS


def test_no_subject_means_no_claims():
    v = compute_verdict("open-field", runs("dwa", [50], [33]), ["dwa"])
    assert v.claims == () and "fuzzy-dwa was not run" in v.notes[0]


def test_verdicts_are_deterministic():
    rng = np.random.default_rng(9)
    base = rng.uniform(40, 60, 12)
    records = runs("fuzzy-dwa", list(base - 1 + rng.normal(0, 1, 12)), [30.0] * 12) + \
        runs("dwa", list(base), [31.0] * 12)
    a = compute_verdict("paper-one-way", records, ["dwa", "fuzzy-dwa"]).to_dict()
    b = compute_verdict("paper-one-way", list(reversed(records)), ["dwa", "fuzzy-dwa"]).to_dict()
    assert a == b


def test_change_sentence_phrasing():
    n = 8
    t = pair_values("fuzzy-dwa", "dwa", "time_s", range(n), spread(45, n),
                    [v + 15 for v in spread(45, n)])
    ln = pair_values("fuzzy-dwa", "dwa", "path_length_m", range(n), [33.0] * n, [30.0] * n)
    s = change_sentence("fuzzy-dwa", "dwa", t, ln)
    assert s.startswith("Against dwa, fuzzy-dwa reduces time by 25.0% (95% CI ")
    assert "and increases length by 10.0% (95% CI 10.0 to 10.0%)" in s
    assert s.endswith("(over 8 seeds where both succeeded).")


def test_the_verdict_table_comes_with_a_few_lines_not_a_page():
    n = 8
    records = runs("fuzzy-dwa", spread(40, n), spread(30, n)) + \
        runs("astar-dwa", spread(45, n), spread(31, n)) + \
        runs("dwa", spread(50, n), [31 + (0.5 if i % 2 else -0.5) for i in range(n)])
    v = compute_verdict("paper-one-way", records, ["dwa", "astar-dwa", "fuzzy-dwa"])
    columns, rows = v.table()
    assert columns[:2] == ("claim", "paper") and columns[-1] == "verdict"
    assert [r[0] for r in rows] == ["time vs dwa", "time vs astar-dwa", "length vs dwa",
                                    "length vs astar-dwa"]
    by_claim = {r[0]: dict(zip(columns, r, strict=True)) for r in rows}
    c = v.find("dwa", "time_s")
    assert c is not None and by_claim["time vs dwa"]["verdict"] == c.label == "holds"
    assert by_claim["time vs dwa"]["paper"] == "-25.6% (64.58 -> 48.84 s)"
    assert by_claim["time vs dwa"]["n"] == str(n)
    lo, hi = c.stats.change.low, c.stats.change.high
    assert by_claim["time vs dwa"]["change [95% CI]"].endswith(f"[{lo:+.1f}, {hi:+.1f}]")
    compact_columns, compact_rows = v.table(compact=True)
    assert "difference [95% CI]" not in compact_columns and len(compact_rows) == 4
    notes = v.notes_after_table()
    # two sentences (one per baseline) and the two orderings: the reasons stay in verdict.json
    assert len(notes) == 4 and notes[:2] == v.sentences()
    assert notes[2].startswith("The paper's order of planning time") and "holds" in notes[2]


def test_status_labels_say_why_a_claim_is_inconclusive():
    assert status_label(INCONCLUSIVE, 5) == f"inconclusive (n = 5, fewer than {MIN_PAIRS} pairs)"
    assert status_label(INCONCLUSIVE, 18) == "inconclusive (n = 18, interval includes 0)"
    assert status_label(HOLDS, 18) == "holds"
    assert status_label(VerdictStatus.CANNOT_BE_CHECKED, 0) == "cannot be checked"
