"""The verdict rule on made-up run records: holds, does not hold, cannot be checked."""

from __future__ import annotations

import math

import pytest

from fuzzydwa.experiments.verdict import (
    PAPER_CLAIMS,
    PairStats,
    VerdictStatus,
    change_sentence,
    claims_for,
    compute_verdict,
    judge,
    ordering_check,
    paired_stats,
    scenario_kind,
)

HOLDS = VerdictStatus.HOLDS
FAILS = VerdictStatus.DOES_NOT_HOLD
UNCHECKED = VerdictStatus.CANNOT_BE_CHECKED


def rec(planner: str, seed: int, time_s: float, length: float, success: bool = True,
        status: str = "ok") -> dict[str, object]:
    return {"planner": planner, "seed": seed, "status": status, "success": success,
            "time_s": time_s, "path_length_m": length}


def runs(planner: str, times: list[float], lengths: list[float],
         success: list[bool] | None = None) -> list[dict[str, object]]:
    success = success or [True] * len(times)
    return [rec(planner, i, t, ln, s) for i, (t, ln, s) in
            enumerate(zip(times, lengths, success, strict=True))]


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


def test_claim_holds_when_subject_faster_and_shorter_on_paired_seeds():
    records = runs("fuzzy-dwa", [40, 42, 44], [30, 31, 32]) + \
        runs("dwa", [50, 52, 54], [33, 34, 35])
    v = compute_verdict("paper-one-way", records, ["dwa", "fuzzy-dwa"])
    assert v.kind == "one-way"
    t = v.find("dwa", "time_s")
    assert t is not None and t.status is HOLDS
    assert t.paper is not None and t.paper.reduction_pct == 25.6
    assert t.stats.reduction_pct == pytest.approx((52 - 42) / 52 * 100)
    assert t.stats.wins == 3 and t.stats.n_pairs == 3
    assert "paper: 25.6%" in t.reason and "3/3" in t.reason
    length = v.find("dwa", "path_length_m")
    assert length is not None and length.status is HOLDS
    # astar-dwa was not run: its claims are listed and cannot be checked.
    a = v.find("astar-dwa", "time_s")
    assert a is not None and a.status is UNCHECKED and "not run" in a.reason
    assert v.orderings == ()
    assert v.sentences()[0].startswith("Against dwa, fuzzy-dwa reduces time by 19.2% and "
                                       "reduces length by")


def test_claim_does_not_hold_when_subject_slower():
    records = runs("fuzzy-dwa", [60, 61], [30, 30]) + runs("dwa", [50, 51], [33, 33])
    v = compute_verdict("paper-round-trip", records, ["dwa", "fuzzy-dwa"])
    t = v.find("dwa", "time_s")
    assert t is not None and t.status is FAILS
    assert t.stats.reduction_pct < 0
    assert "slower" in t.reason and "60.50 s" in t.reason and "50.50 s" in t.reason
    length = v.find("dwa", "path_length_m")
    assert length is not None and length.status is HOLDS
    assert "increases time by" in v.sentences()[0]


def test_tie_does_not_hold():
    st = paired_stats(runs("fuzzy-dwa", [15.7, 15.9], [1, 1]) + runs("dwa", [15.9, 15.7],
                                                                      [1, 1]),
                      "fuzzy-dwa", "dwa", "time_s")
    verdict = judge(st)
    assert verdict.status is FAILS and "equal" in verdict.reason


def test_only_seeds_where_both_succeeded_are_compared():
    # fuzzy fails seed 0 (where it would look fast); dwa fails seed 2.
    fuzzy = runs("fuzzy-dwa", [10, 45, 45], [5, 30, 30], [False, True, True])
    dwa = runs("dwa", [50, 50, 5], [34, 34, 2], [True, True, False])
    st = paired_stats(fuzzy + dwa, "fuzzy-dwa", "dwa", "time_s")
    assert st.seeds == (1,)
    assert st.subject_mean == 45 and st.baseline_mean == 50
    assert st.subject_successes == 2 and st.baseline_successes == 2
    assert judge(st).status is HOLDS


def test_error_records_count_as_runs_but_never_as_successes():
    records = runs("fuzzy-dwa", [40], [30]) + runs("dwa", [50], [33]) + [
        rec("fuzzy-dwa", 1, math.nan, math.nan, True, status="error")]
    st = paired_stats(records, "fuzzy-dwa", "dwa", "time_s")
    assert st.subject_runs == 2 and st.subject_successes == 1 and st.seeds == (0,)


@pytest.mark.parametrize(("fuzzy_ok", "dwa_ok", "status", "words"), [
    ([False, False], [True, True], FAILS, "fuzzy-dwa never reached the goal"),
    ([False, False], [False, False], UNCHECKED, "neither planner"),
    ([True, True], [False, False], UNCHECKED, "dwa never reached the goal"),
    ([True, False], [False, True], UNCHECKED, "never succeeded on the same seed"),
])
def test_when_a_planner_never_succeeds(fuzzy_ok, dwa_ok, status, words):
    records = runs("fuzzy-dwa", [40, 40], [30, 30], fuzzy_ok) + \
        runs("dwa", [50, 50], [33, 33], dwa_ok)
    v = compute_verdict("paper-one-way", records, ["dwa", "astar-dwa", "fuzzy-dwa"])
    c = v.find("dwa", "time_s")
    assert c is not None and c.status is status
    assert words in c.reason
    assert f"fuzzy-dwa {sum(fuzzy_ok)}/2" in c.reason and f"dwa {sum(dwa_ok)}/2" in c.reason
    assert v.sentences()[0] == ("Against dwa, fuzzy-dwa's time and length cannot be compared "
                                "(no seed on which both succeeded).")


def test_lower_success_rate_is_noted_even_when_the_claim_holds():
    records = runs("fuzzy-dwa", [40, 40, 40], [30, 30, 30], [True, False, False]) + \
        runs("dwa", [50, 50, 50], [33, 33, 33])
    c = judge(paired_stats(records, "fuzzy-dwa", "dwa", "time_s"))
    assert c.status is HOLDS and "succeeded less often" in c.reason


def test_judge_on_a_made_up_summary():
    st = PairStats("fuzzy-dwa", "astar-dwa", "path_length_m", 5, 5, 5, 4, (0, 1, 2, 3),
                   31.0, 32.0, 3)
    c = judge(st, claims_for("one-way")[3])
    assert c.status is HOLDS
    assert c.stats.reduction_pct == pytest.approx(3.125)
    assert "3.1% shorter" in c.reason and "paper: 3.7%" in c.reason
    assert c.to_dict()["paper_reduction_pct"] == 3.7


def test_ordering_check():
    records = runs("fuzzy-dwa", [40, 41], [30, 30]) + runs("astar-dwa", [45, 46], [31, 31]) \
        + runs("dwa", [50, 51], [32, 29])
    t = ordering_check(records, "time_s")
    assert t.status is HOLDS and t.measured_order == ("fuzzy-dwa", "astar-dwa", "dwa")
    length = ordering_check(records, "path_length_m")
    assert length.status is FAILS  # dwa 30.5 is shorter than astar-dwa 31
    v = compute_verdict("paper-one-way", records, ["dwa", "astar-dwa", "fuzzy-dwa"])
    assert [o.status for o in v.orderings] == [HOLDS, FAILS]
    assert len(v.claims) == 4 and all(c.paper is not None for c in v.claims)


def test_other_scenarios_get_a_verdict_without_paper_numbers():
    records = runs("fuzzy-dwa", [40], [30]) + runs("dwa", [50], [33]) + \
        runs("astar-dwa", [30], [35])
    v = compute_verdict("open-field", records, ["dwa", "astar-dwa", "fuzzy-dwa"])
    assert v.kind is None and v.orderings == ()
    assert [(c.stats.baseline, c.stats.metric) for c in v.claims] == [
        ("dwa", "time_s"), ("dwa", "path_length_m"), ("astar-dwa", "time_s"),
        ("astar-dwa", "path_length_m")]
    assert all(c.paper is None for c in v.claims)
    assert v.find("astar-dwa", "time_s").status is FAILS  # type: ignore[union-attr]
    assert v.find("astar-dwa", "path_length_m").status is HOLDS  # type: ignore[union-attr]
    d = v.to_dict()
    assert d["claims"][0]["paper_reduction_pct"] is None


def test_no_subject_means_no_claims():
    v = compute_verdict("open-field", runs("dwa", [50], [33]), ["dwa"])
    assert v.claims == () and "fuzzy-dwa was not run" in v.notes[0]


def test_change_sentence_phrasing():
    t = PairStats("fuzzy-dwa", "dwa", "time_s", 2, 2, 2, 2, (0, 1), 45.0, 60.0, 2)
    ln = PairStats("fuzzy-dwa", "dwa", "path_length_m", 2, 2, 2, 2, (0, 1), 33.0, 30.0, 0)
    s = change_sentence("fuzzy-dwa", "dwa", t, ln)
    assert s == ("Against dwa, fuzzy-dwa reduces time by 25.0% and increases length by 10.0% "
                 "(over 2 seeds where both succeeded).")
