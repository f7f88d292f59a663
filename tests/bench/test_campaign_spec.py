import textwrap

import pytest
from campaign_testkit import REPO, SHARED_DATA

from fuzzydwa.bench.runner import plan_runs
from fuzzydwa.bench.spec import CampaignError, load_campaign_file
from fuzzydwa.errors import FuzzyDWAError, MapError, PlannerError
from fuzzydwa.scenario.selection import expand_selection


def write(tmp_path, text, name="c.yaml"):
    p = tmp_path / name
    p.write_text(textwrap.dedent(text))
    return p


GOOD = """\
name: t
seeds: "0-2"
planners:
  - dwa
  - {name: dwa, label: w, grid: {weights: [[0.8, 0.1, 0.1], [0.05, 0.2, 0.1]]}}
sources:
  - {type: random, worlds: 2, size_m: [6, 6], min_separation_m: 2}
  - {type: scenario, refs: [open-field]}
"""


def test_selection_forms():
    assert expand_selection([3, 1, 3]) == [3, 1]
    assert expand_selection(3) == [0, 1, 2]
    assert expand_selection("0-10:4") == [0, 4, 8]
    assert expand_selection("2,5, 7-8") == [2, 5, 7, 8]
    assert expand_selection("all", allow_all=True) is None
    for bad in ("all", "5-2", "x", 0, [-1], "1:2"):
        with pytest.raises(ValueError):
            expand_selection(bad)


def test_good_campaign_expands(tmp_path):
    c = load_campaign_file(write(tmp_path, GOOD))
    labels = [v.label for v in c.spec.variants()]
    assert labels == ["dwa", "w[weights=0.8,0.1,0.1]", "w[weights=0.05,0.2,0.1]"]
    assert len({v.param_hash for v in c.spec.variants()}) == 3
    assert c.spec.seed_list() == [0, 1, 2]
    runs = plan_runs(c)
    assert len(runs) == (2 + 1) * 3 * 3
    assert len({r.key for r in runs}) == len(runs)
    assert {r.world for r in runs} == {"random-000", "random-001", "open-field"}


@pytest.mark.parametrize(("text", "line", "needle"), [
    (GOOD.replace("seeds:", "seedz:"), 2, "did you mean 'seeds'"),
    (GOOD.replace("min_separation_m", "min_seperation_m"), 7, "did you mean 'min_separation_m'"),
    (GOOD.replace("type: random", "type: randm"), 7, "did you mean 'random'"),
    (GOOD.replace("size_m: [6, 6]", "size_m: [6, -6]"), 7, "sources.0.size_m"),
    (GOOD.replace('"0-2"', '"2-0"'), 2, "seeds"),
    (GOOD.replace("  - {type: scenario", "  - {type: random}\n  - {type: scenario"), 8,
     "sources.1: source names must be unique"),
    (GOOD.replace("label: w,", "label: dwa,").replace(", grid: {weights: [[0.8, 0.1, 0.1], "
                                                       "[0.05, 0.2, 0.1]]}", ""), 3, "unique"),
])
def test_errors_name_file_line_and_suggest(tmp_path, text, line, needle):
    p = write(tmp_path, text)
    with pytest.raises(CampaignError) as info:
        load_campaign_file(p)
    assert info.value.where == f"{p}:{line}", str(info.value)
    assert needle in info.value.message


def test_unknown_planner_and_parameter_point_at_the_entry(tmp_path):
    p = write(tmp_path, GOOD.replace("  - dwa\n", "  - dwaa\n"))
    with pytest.raises(PlannerError) as info:
        load_campaign_file(p)
    assert info.value.where == f"{p}:4" and "did you mean 'dwa'" in info.value.message
    p = write(tmp_path, GOOD.replace("grid: {weights", "grid: {weigths"))
    with pytest.raises(PlannerError) as info:
        load_campaign_file(p)
    assert info.value.where == f"{p}:5" and "weights" in info.value.message


def test_missing_files_fail_before_any_run(tmp_path):
    with pytest.raises(CampaignError, match="not found"):
        load_campaign_file(tmp_path / "nope.yaml")
    bad_yaml = write(tmp_path, "name: [unclosed\n")
    with pytest.raises(CampaignError, match="malformed YAML"):
        load_campaign_file(bad_yaml)
    twice = write(tmp_path, GOOD.replace("seeds: \"0-2\"", "seeds: \"0-2\"\nplanners: [dwa]"))
    with pytest.raises(CampaignError, match="duplicate key 'planners'") as info:
        load_campaign_file(twice)
    assert info.value.where == f"{twice}:4"
    barn = write(tmp_path, GOOD.replace("type: scenario, refs: [open-field]",
                                        "type: barn, dir: no/such/dir, worlds: [0]"))
    with pytest.raises(MapError, match="BARN folder not found"):
        plan_runs(load_campaign_file(barn))
    ros = write(tmp_path, GOOD.replace("type: scenario, refs: [open-field]",
                                       "type: ros, maps: [missing.yaml]"))
    with pytest.raises(MapError, match="map file not found"):
        plan_runs(load_campaign_file(ros))
    ref = write(tmp_path, GOOD.replace("refs: [open-field]", "refs: [no-such-scenario]"))
    with pytest.raises(FuzzyDWAError, match="no-such-scenario"):
        plan_runs(load_campaign_file(ref))


# -- recovery, robot presets and the map budget ---------------------------------------------------

def test_campaign_recovery_reaches_the_planners_and_their_hash(tmp_path):
    from fuzzydwa.planning.presets.local import SampledLocalPlanner
    from fuzzydwa.planning.wrappers.compensation import CompensatingPlanner
    from fuzzydwa.planning.wrappers.recovery import RecoveringPlanner
    from fuzzydwa.scenario.sources import build_source

    on = load_campaign_file(write(tmp_path, GOOD, "on.yaml"))
    off = load_campaign_file(write(tmp_path, "recovery: {enabled: false}\n" + GOOD, "off.yaml"))
    v_on, v_off = on.spec.variants(), off.spec.variants()
    assert [v.label for v in v_on] == [v.label for v in v_off]
    assert all("recovery" not in v.params for v in v_on)
    assert all(v.params["recovery"] == {"enabled": False} for v in v_off)
    # The stored parameters differ, so the runs are stored apart.
    assert not {v.param_hash for v in v_on} & {v.param_hash for v in v_off}
    assert {r.param_hash for r in plan_runs(off)} == {v.param_hash for v in v_off}
    # What a worker builds for such a task is the bare planner; without the key, the wrapped one.
    src = build_source(off.spec.sources[0], tmp_path)
    sc = src.scenario(src.worlds()[0])
    # (both inside the compensation layer, which every source's planner has by default)
    bare = sc.planner(v_off[0].name, dict(v_off[0].params))
    assert isinstance(bare, CompensatingPlanner)
    assert isinstance(bare.inner, SampledLocalPlanner) and bare.name == "dwa"
    planner = sc.planner(v_on[0].name, dict(v_on[0].params)).inner
    assert isinstance(planner, RecoveringPlanner) and isinstance(planner.inner, SampledLocalPlanner)


def test_a_planner_entrys_own_recovery_wins(tmp_path):
    text = "recovery: {enabled: false}\n" + GOOD.replace(
        "  - dwa\n", "  - {name: dwa, params: {recovery: {stuck_time_s: 3.0}}}\n")
    variants = load_campaign_file(write(tmp_path, text)).spec.variants()
    assert variants[0].params["recovery"] == {"stuck_time_s": 3.0}
    assert variants[1].params["recovery"] == {"enabled": False}


@pytest.mark.parametrize(("text", "line", "needle"), [
    ("recovery: {enabeld: false}\n" + GOOD, 1, "did you mean 'enabled'"),
    ("recovery:\n  stuck_time_s: 0\n" + GOOD, 1, "stuck_time_s"),
    (GOOD.replace("min_separation_m: 2}", "min_separation_m: 2, robot: jackall}"), 7,
     "did you mean 'jackal'"),
    (GOOD.replace("size_m: [6, 6]", "size_m: [1000000, 1000000], resolution_m: 0.01"), 7,
     "map budget"),
])
def test_recovery_preset_and_budget_errors_name_file_and_line(tmp_path, text, line, needle):
    p = write(tmp_path, text)
    with pytest.raises(CampaignError) as info:
        load_campaign_file(p)
    assert info.value.where == f"{p}:{line}", str(info.value)
    assert needle in info.value.message


def test_a_source_may_have_its_own_seeds(tmp_path):
    text = GOOD.replace("  - {type: scenario, refs: [open-field]}\n",
                        "  - {type: scenario, refs: [open-field], seeds: 5}\n")
    runs = plan_runs(load_campaign_file(write(tmp_path, text)))
    seeds = {src: sorted({t.seed for t in runs if t.source == src})
             for src in ("random", "scenario")}
    assert seeds == {"random": [0, 1, 2], "scenario": [0, 1, 2, 3, 4]}
    # The seeds are stored per run: they do not change what the source's worlds are.
    base = {t.source: t.source_hash for t in plan_runs(load_campaign_file(write(tmp_path, GOOD,
                                                                             "b.yaml")))}
    assert {t.source: t.source_hash for t in runs} == base
    with pytest.raises(CampaignError, match="seeds"):
        load_campaign_file(write(tmp_path, GOOD.replace("open-field]}", "open-field], seeds: "
                                                        "'5-2'}"), "bad.yaml"))


@pytest.mark.parametrize("path", sorted((REPO / "examples" / "campaigns").glob("*.yaml")),
                         ids=lambda p: p.name)
def test_every_bundled_campaign_file_is_valid(path):
    # The files the docs tell users to run: each validates; where the external data it reads
    # is beside the checkout, each also lists its runs (every map and world file checked).
    campaign = load_campaign_file(path)
    assert campaign.spec.planners and campaign.spec.sources
    if SHARED_DATA.is_dir():
        runs = plan_runs(campaign)
        named = tuple(p.label or p.name for p in campaign.spec.planners)
        assert runs and all(r.planner.startswith(named) for r in runs)
        assert {r.source for r in runs} == {s.name or s.type for s in campaign.spec.sources}
