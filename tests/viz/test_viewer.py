"""The episode viewer (viewer.html): its data, rollout recording, and the page in a real browser.

The browser test runs Debian's headless Chromium on a generated viewer opened with
``#selftest``: the page moves its own slider, switches layout and seed and presses play, then
writes what it drew (hashes of the canvas pixels, draw counters, script errors) as JSON into
``<pre id="selftest">``, which ``--dump-dom`` prints once the virtual time budget has run out.
Without Chromium the test skips, saying why; with ``FUZZYDWA_REQUIRE_CHROMIUM=1`` (set by
``.ci/run``) that skip is a failure.
"""

from __future__ import annotations

import base64
import dataclasses
import html
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from fuzzydwa.compare.runner import compare
from fuzzydwa.planning.presets.local import ROLLOUT_RECORD_POINTS, record_rollouts
from fuzzydwa.scenario.build import Scenario, load_scenario
from fuzzydwa.sim.simulator import Simulator
from fuzzydwa.viz.viewer import (
    VIEWER_FILE,
    decode_seed,
    encode_seed,
    seen_steps,
    viewer_link_html,
    write_viewer,
)

SCENARIO = "corridor-crossing"  # known, new and moving obstacles on a 20 m x 10 m map
LIMIT_S = 16.0  # long enough to see the new box, short enough for a fast test
# A small random world with two moving obstacles, run with the typical realism (lidar, tracks,
# pose noise).
REALISM_REF = ("random:3?size_m=10,10&density=0.04&dynamic=2&min_separation_m=6"
               "&time_limit_s=20")


def _short(name: str = SCENARIO, limit: float = LIMIT_S) -> Scenario:
    sc = load_scenario(name)
    return dataclasses.replace(sc, spec=sc.spec.model_copy(update={"time_limit_s": limit}))


@pytest.fixture(scope="module")
def comparison(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("viewer")
    result = compare(_short(), "dwa,fuzzy-dwa", 2, out_dir=out, figures=False, progress=False,
                     record_rollouts=True)
    return result, out


@pytest.fixture(scope="module")
def realism_comparison(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("viewer-realism")
    result = compare(REALISM_REF, "dwa,fuzzy-dwa", 1, out_dir=out, figures=False,
                     progress=False, record_rollouts=True, realism="typical")
    return result, out


def _page(path: Path) -> tuple[str, dict]:
    text = path.read_text(encoding="utf-8")
    manifest = json.loads(html.unescape(
        re.search(r'id="fdwa-manifest">(.*?)</script>', text).group(1)))
    return text, manifest


def _embedded(text: str, seed: int) -> dict:
    m = re.search(rf'id="fdwa-seed-{seed}">(.*?)</script>', text, re.S)
    return decode_seed(base64.b64decode(m.group(1)))


# ------------------------------------------------------------------ recording rollouts

def test_rollouts_are_off_by_default_and_change_nothing() -> None:
    sc = _short(limit=6.0)
    plain = Simulator(sc.setup(0)).run(sc.planner("fuzzy-dwa"))
    planner = sc.planner("fuzzy-dwa")
    assert record_rollouts(planner) == 1  # through the recovery layer
    recorded = Simulator(sc.setup(0)).run(planner)
    assert plain.rollouts is None
    assert recorded.rollouts is not None
    for k, v in plain.series.items():
        if k != "compute_ms":
            np.testing.assert_array_equal(v, recorded.series[k], err_msg=k)
    log = recorded.rollouts
    cycles = len(recorded.series["t"]) - 1
    assert log.cycles == cycles
    assert log.paths.shape[1:] == (ROLLOUT_RECORD_POINTS, 2)
    assert log.paths.dtype == np.float32 and len(log.scores) == len(log.paths)
    paths, scores = log.cycle(0)
    assert len(paths) > 0 and np.isfinite(scores).any()
    # The last point of each thinned path is the rollout's end point: within one horizon's
    # reach of the start.
    x0, y0 = recorded.series["x"][0], recorded.series["y"][0]
    reach = sc.robot.v_max_mps * sc.window.horizon_s + 1e-3
    assert np.all(np.hypot(paths[:, -1, 0] - x0, paths[:, -1, 1] - y0) <= reach)


def test_record_rollouts_on_a_planner_without_samples_is_a_no_op() -> None:
    assert record_rollouts(object()) == 0


# ------------------------------------------------------------------ the data

def test_seed_data_round_trips(comparison) -> None:
    result, _ = comparison
    setup = result.scenario.setup(0)
    eps = [result.episode(p, 0) for p in result.planners]
    data = decode_seed(encode_seed(setup, eps))
    assert [p["name"] for p in data["planners"]] == ["dwa", "fuzzy-dwa"]
    for p, ep in zip(data["planners"], eps, strict=True):
        np.testing.assert_allclose(p["x"], ep.series["x"].astype(np.float32))
        np.testing.assert_allclose(p["v"], ep.series["v"].astype(np.float32))
        assert p["n"] == len(ep.series["t"])
        for n in ep.weight_names:  # each weight in its term's row
            np.testing.assert_array_equal(p["series"][f"weight_{p['weight_terms'][n]}"],
                                          ep.series[f"weight_{n}"].astype(np.float32))
        r = p["rollouts"]
        assert r is not None and len(r["off"]) == len(ep.series["t"])
        assert "est" not in p and "perception" not in p  # an ideal run: no realism keys
        assert r["xy"].dtype == np.int16 and r["score"].max() == 255
    # One strip row per critic term across planners: dwa's clearance critic and fuzzy-dwa's
    # dist critic fill the same term (β), so they share the row "dist".
    assert eps[0].weight_names == ("heading", "clearance", "velocity")
    assert eps[1].weight_names == ("heading", "dist", "velocity")
    assert data["weight_names"] == ["heading", "dist", "velocity"]
    assert data["weight_labels"]["dist"] == "dist / clearance"
    assert data["planners"][0]["weight_terms"]["clearance"] == "dist"
    m = data["map"]
    cells = m["cells"].reshape(m["h"], m["w"])
    assert (cells == 1).sum() == setup.world.known.occupied.sum()
    assert (cells == 2).sum() == setup.world.new_mask.sum() > 0
    k = data["obstacles"]["k"]
    assert k == len(setup.world.dynamic) == 2
    assert data["obstacles"]["xy"].shape == (data["obstacles"]["n"] * k * 2,)
    # Without people who react every planner shares the one table: no goals, no own tracks.
    ts = np.arange(data["obstacles"]["n"]) * data["dt"]
    want = np.stack([d.motion.position(ts) for d in setup.world.dynamic], axis=1)
    np.testing.assert_array_equal(data["obstacles"]["xy"], want.astype(np.float32).ravel())
    assert "goal" not in data["obstacles"]
    assert not any("obstacles_xy" in p for p in data["planners"])


PEOPLE = """name: people-viewer
map: {size_m: [8, 5], resolution_m: 0.1, border: true}
start: {x: 1.0, y: 2.5, theta_deg: 0}
goal: {x: 7.0, y: 2.5}
obstacles:
  dynamic:
    - {shape: disc, size_m: 0.3, motion: {type: orca, start: [5, 2.3], goal: [1, 2.3]}}
    - {shape: disc, size_m: 0.3, motion: {type: sfm, start: [5, 3.3], goal: [1, 3.0]}}
    - {shape: disc, size_m: 0.2,
       motion: {type: back_and_forth, a: [4, 0.8], b: [4, 4.2], speed_mps: 0.5}}
time_limit_s: 3
"""


@pytest.fixture(scope="module")
def people(tmp_path_factory: pytest.TempPathFactory):
    """Two planners on a scene with people who see the robot (ORCA, SFM) and a shuttle."""
    from fuzzydwa.study.run import simulate

    out = tmp_path_factory.mktemp("viewer-people")
    (out / "people.yaml").write_text(PEOPLE)
    sc = load_scenario(out / "people.yaml")
    eps = [simulate(sc, p, 0)[0] for p in ("dwa", "fuzzy-dwa")]  # obstacles recorded
    return sc, eps, out


def test_each_planner_has_its_own_people(people) -> None:
    # People react to the robot, so each planner's run has its own; the viewer walks them
    # again along each episode's path and gives every planner the positions its run recorded.
    sc, eps, _ = people
    setup = sc.setup(0)
    data = decode_seed(encode_seed(setup, eps))
    o = data["obstacles"]
    assert o["k"] == 3 and o["xy"] is None
    assert o["goal"] == [[1.0, 2.3], [1.0, 3.0], None]  # the shuttle is no person
    tracks = []
    for p, ep in zip(data["planners"], eps, strict=True):
        xy = p["obstacles_xy"].reshape(p["n"], 3, 2)
        np.testing.assert_array_equal(xy, ep.obstacle_positions.astype(np.float32))
        tracks.append(xy)
    n = min(len(t) for t in tracks)
    moved = np.abs(tracks[0][:n] - tracks[1][:n]).max(axis=(0, 2))
    assert moved[0] > 0.01  # the ORCA person walked differently around each robot
    assert moved[2] == 0.0  # the scripted shuttle is the same for both
    # the setup is left as it was given: the people at their starts
    assert all(m.now[0].tolist() == list(m.start) for m in setup.world.crowd.motions)


def test_people_viewer_in_headless_chromium(people, tmp_path: Path) -> None:
    exe = _need_chromium()
    sc, eps, out = people
    write_viewer(out / VIEWER_FILE, sc, {0: eps})
    r = _selftest(exe, out / VIEWER_FILE, tmp_path)
    assert r["errors"] == [], r["errors"]
    assert r["ok"] is True and r["planners"] == 2
    c = r["at0"]["counters"]
    assert c["obstacles"] == 6 and c["people_goals"] == 4  # side by side: 3 and 2 per panel
    assert r["overlay"]["counters"]["people_goals"] == 2


def test_sensor_replay_finds_what_the_simulator_saw(comparison) -> None:
    result, _ = comparison
    for p in result.planners:
        ep = result.episode(p, 0)
        cells, steps = seen_steps(result.scenario.setup(0), ep)
        assert len(cells) == len(ep.seen_cells_xy) > 0
        grid = result.scenario.setup(0).world.true
        np.testing.assert_allclose(grid.cell_to_world(cells), ep.seen_cells_xy)
        assert np.all(np.diff(steps) >= 0) and steps.max() < len(ep.series["t"]) - 1


def test_viewer_file_is_self_contained_and_light(comparison) -> None:
    result, out = comparison
    path = out / VIEWER_FILE
    assert result.files[VIEWER_FILE] == path
    text = path.read_text(encoding="utf-8")
    assert "<script src" not in text and "<link" not in text
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", text)
    assert "fetch(" not in text and "XMLHttpRequest" not in text
    assert 'id="fdwa-seed-0"' in text and 'id="fdwa-seed-1"' in text
    manifest = json.loads(html.unescape(
        re.search(r'id="fdwa-manifest">(.*?)</script>', text).group(1)))
    assert [m["seed"] for m in manifest["seeds"]] == [0, 1]
    assert all(m["rollouts"] for m in manifest["seeds"])
    assert all("perception" not in m and "scan" not in m for m in manifest["seeds"])
    assert 'id="show-perception"' not in text and 'id="perception-legend"' not in text
    assert path.stat().st_size < 2_000_000


def test_size_caps_drop_rollouts_then_seeds(comparison, tmp_path: Path) -> None:
    result, _ = comparison
    eps = {s: [result.episode(p, s) for p in result.planners] for s in result.seeds}
    info = write_viewer(tmp_path / "v.html", result.scenario, eps, rollout_bytes=1)
    assert info.seeds == (0, 1) and info.with_rollouts == ()
    one = write_viewer(tmp_path / "w.html", result.scenario, eps, max_bytes=1)
    assert one.seeds == (0,) and one.omitted == (1,)  # the first seed is always kept
    text = (tmp_path / "w.html").read_text(encoding="utf-8")
    manifest = json.loads(re.search(r'id="fdwa-manifest">(.*?)</script>', text).group(1))
    assert manifest["omitted"] == [1] and 'id="fdwa-seed-1"' not in text


def test_realism_data_in_the_page(realism_comparison) -> None:
    result, out = realism_comparison
    text, manifest = _page(out / VIEWER_FILE)
    assert manifest["seeds"][0]["perception"] is True
    assert manifest["seeds"][0]["scan"] is True and manifest["seeds"][0]["rollouts"] is True
    assert 'id="show-perception"' in text and 'id="perception-legend"' in text
    data = _embedded(text, 0)
    assert [p["name"] for p in data["planners"]] == ["dwa", "fuzzy-dwa"]
    busy = 0
    for p in data["planners"]:
        ep = result.episode(p["name"], 0)
        log, s = ep.perception, ep.series
        n, cycles = len(s["t"]), log.cycles
        assert cycles == n - 1
        # The pose estimate, per state (NaN at the last).
        for k in ("x", "y", "theta"):
            assert len(p["est"][k]) == n
            np.testing.assert_array_equal(p["est"][k], s[f"est_{k}"].astype(np.float32))
        assert np.isnan(p["est"]["x"][-1]) and np.isfinite(p["est"]["x"][:-1]).all()
        # The tracks, per cycle.
        per = p["perception"]
        np.testing.assert_array_equal(per["t_off"], log.track_offsets)
        tracks = int(log.track_offsets[-1])
        assert len(per["t_xy"]) == len(per["t_v"]) == 2 * tracks
        assert len(per["t_size"]) == len(per["t_id"]) == tracks
        assert len(per["t_ell"]) == 3 * tracks
        np.testing.assert_array_equal(per["t_xy"].reshape(-1, 2), log.track_xy)
        np.testing.assert_array_equal(per["t_id"], log.track_id)
        ell = per["t_ell"].reshape(-1, 3)
        for k in np.flatnonzero(np.any(log.track_cov != 0, axis=(1, 2)))[:20]:
            lam = np.linalg.eigvalsh(log.track_cov[k].astype(float))
            assert ell[k, 0] == pytest.approx(2 * np.sqrt(lam[1]), rel=1e-4)
        busy = max(busy, int(np.diff(log.track_offsets).max()))
        # The lidar returns: centimetres relative to the robot at the cycle.
        sc = per["scan"]
        np.testing.assert_array_equal(sc["off"], log.point_offsets)
        assert sc["xy"].dtype == np.int16 and len(sc["xy"]) == 2 * len(log.points_xy)
        c = cycles // 2
        a, b = int(log.point_offsets[c]), int(log.point_offsets[c + 1])
        back = sc["xy"][2 * a:2 * b].reshape(-1, 2) / 100.0 + [s["x"][c], s["y"][c]]
        np.testing.assert_allclose(back, log.points(c), atol=0.0051)
    assert busy > 0  # the lidar tracked the moving obstacles in some cycle


def test_realism_scan_cap_keeps_the_tracks(realism_comparison, tmp_path: Path) -> None:
    result, _ = realism_comparison
    eps = {0: [result.episode(p, 0) for p in result.planners]}
    full = write_viewer(tmp_path / "full.html", result.scenario, eps)
    info = write_viewer(tmp_path / "v.html", result.scenario, eps, scan_bytes=1)
    assert full.with_scan == (0,) and info.with_scan == ()
    assert info.bytes < full.bytes
    text, manifest = _page(tmp_path / "v.html")
    assert manifest["seeds"][0]["scan"] is False and manifest["seeds"][0]["scan_recorded"]
    for p in _embedded(text, 0)["planners"]:
        assert p["perception"]["scan"] is None
        assert len(p["perception"]["t_off"]) == len(p["est"]["x"])


def test_report_link_snippet() -> None:
    snippet = viewer_link_html()
    assert f'href="{VIEWER_FILE}"' in snippet


# ------------------------------------------------------------------ the page in Chromium

def _chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable"):
        found = shutil.which(name)
        if found:
            return found
    return "/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None


def _need_chromium() -> str:
    exe = _chromium()
    if exe is None:
        reason = ("Chromium not found (install Debian's: apt-get install chromium); the viewer's "
                  "browser test needs it")
        if os.environ.get("FUZZYDWA_REQUIRE_CHROMIUM") == "1":
            pytest.fail(f"FUZZYDWA_REQUIRE_CHROMIUM=1 but {reason}")
        pytest.skip(reason)
    return exe


def _selftest(exe: str, page: Path, tmp: Path, budget_ms: int = 20000) -> dict:
    cmd = [exe, "--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
           "--disable-extensions", "--disable-dev-shm-usage", "--hide-scrollbars",
           f"--user-data-dir={tmp / 'profile'}", "--window-size=1280,1400",
           f"--virtual-time-budget={budget_ms}", "--dump-dom",
           page.resolve().as_uri() + "#selftest"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=180, check=False)
    dom = proc.stdout
    m = re.search(r'<pre id="selftest"[^>]*>(.*?)</pre>', dom, re.S)
    assert m is not None, f"no self-test block (rc {proc.returncode}): {proc.stderr[-2000:]}"
    text = html.unescape(m.group(1)).strip()
    assert text, f"the page wrote no self-test result; errors: {_errors(dom)}"
    return dict(json.loads(text))


def _errors(dom: str) -> str:
    m = re.search(r'<pre id="errors"[^>]*>(.*?)</pre>', dom, re.S)
    return html.unescape(m.group(1)) if m else "(no errors block)"


def test_viewer_in_headless_chromium(comparison, tmp_path: Path) -> None:
    exe = _need_chromium()
    _, out = comparison
    r = _selftest(exe, out / VIEWER_FILE, tmp_path)
    assert r["errors"] == [], r["errors"]
    assert r["ok"] is True
    assert r["seeds"] == 2 and r["planners"] == 2
    # Moving the slider changes what is drawn, on the map and on the strip chart.
    assert r["slider_changes_map"] and r["slider_changes_strip"]
    assert r["moved"]["i"] == r["states"] // 2
    assert r["at0"]["counters"]["robots"] == 2 and r["at0"]["counters"]["obstacles"] == 4
    assert r["at0"]["counters"]["rollouts"] > 0 and r["at0"]["counters"]["chosen"] == 2
    assert r["at0"]["counters"]["estimated"] == r["moved"]["counters"]["scan_points"] == 0
    assert "perception_at" not in r  # no perception checkbox without realism
    assert r["layout_changes_map"] and r["overlay"]["counters"]["panels"] == 1
    assert r["play_advanced"]
    assert r["seed_shown"] == 1 and r["seed_changes_map"]
    assert r["load_ms"] < 2000


def test_realism_viewer_in_headless_chromium(realism_comparison, tmp_path: Path) -> None:
    exe = _need_chromium()
    result, out = realism_comparison
    r = _selftest(exe, out / VIEWER_FILE, tmp_path)
    assert r["errors"] == [], r["errors"]
    assert r["ok"] is True and r["planners"] == 2
    # Each panel draws its planner's pose estimate and what it was told.
    assert r["at0"]["counters"]["estimated"] == 2
    eps = [result.episode(p, 0) for p in result.planners]
    i = r["perception_at"]["i"]
    want_tracks = want_points = 0
    for ep in eps:
        j = min(i, len(ep.series["t"]) - 1)
        if j < ep.perception.cycles:
            want_tracks += len(ep.perception.tracks(j)[0])
            want_points += len(ep.perception.points(j))
    got = r["perception_at"]["counters"]
    assert got["tracks"] == want_tracks > 0
    assert got["scan_points"] == want_points > 0
    # The checkbox hides them.
    assert r["perception_toggle_changes_map"]
    hidden = r["perception_hidden"]["counters"]
    assert hidden["tracks"] == hidden["scan_points"] == hidden["estimated"] == 0


def _screenshot(exe: str, page: Path, tmp: Path, fragment: str) -> np.ndarray:
    """The page opened at ``#fragment`` as headless Chromium renders it: ``(H, W, 3)`` int."""
    from PIL import Image

    png = tmp / f"shot-{abs(hash(fragment))}.png"
    cmd = [exe, "--headless=new", "--no-sandbox", "--disable-gpu", "--no-first-run",
           "--disable-extensions", "--disable-dev-shm-usage", "--hide-scrollbars",
           f"--user-data-dir={tmp / 'profile'}", "--window-size=1280,900",
           "--virtual-time-budget=10000", f"--screenshot={png}",
           page.resolve().as_uri() + "#" + fragment]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=180, check=False)
    assert png.exists(), f"no screenshot (rc {proc.returncode}): {proc.stderr[-2000:]}"
    with Image.open(png) as im:
        return np.asarray(im.convert("RGB"), dtype=np.int64)


def _route_pixels(exe: str, page: Path, tmp: Path, t: float) -> np.ndarray:
    """Where the global route is drawn at time ``t``: the pixels that change when only the
    route layer is hidden (trail, sensor range and rollouts hidden in both screenshots)."""
    shown = _screenshot(exe, page, tmp, f"t={t:g}&hide=trail,sensor,rollouts")
    hidden = _screenshot(exe, page, tmp, f"t={t:g}&hide=trail,sensor,rollouts,path")
    return np.abs(shown - hidden).sum(axis=2) > 30


def _overlap(a: np.ndarray, b: np.ndarray) -> float:
    return float((a & b).sum() / max((a | b).sum(), 1))


def test_viewer_draws_the_route_held_at_the_shown_time(comparison, tmp_path: Path) -> None:
    # fuzzy-dwa on corridor-crossing replans when it sees the new box: screenshots at two
    # moments of its first route draw (nearly) the same route pixels, one after the last
    # replan draws another route. A viewer drawing the final route at every moment fails.
    exe = _need_chromium()
    result, out = comparison
    ep = result.episode("fuzzy-dwa", 0)
    routes = ep.routes
    assert routes is not None and len(routes) >= 2
    first_end = float(routes.times[1])
    t_end = float(ep.series["t"][-1])
    early, early2 = round(0.25 * first_end, 1), round(0.75 * first_end, 1)
    late = round(0.5 * (float(routes.times[-1]) + t_end), 1)
    assert routes.at_state(round(late / result.scenario.window.dt_s)) == len(routes) - 1
    page = out / VIEWER_FILE
    a, b, c = (_route_pixels(exe, page, tmp_path, t) for t in (early, early2, late))
    assert min(a.sum(), b.sum(), c.sum()) > 200  # a route is drawn each time
    same, changed = _overlap(a, b), _overlap(a, c)
    assert same > 0.6, f"the first route drawn differently at {early} s and {early2} s"
    assert changed < 0.45 and changed < same - 0.3, (
        f"the route at {late} s overlaps the first one {changed:.2f} (control {same:.2f})")


def test_cli_record_rollouts(tmp_path: Path) -> None:
    from click.testing import CliRunner

    from fuzzydwa.cli import cli

    runner = CliRunner()
    bad = runner.invoke(cli, ["compare", SCENARIO, "--record-rollouts", "--no-progress"])
    assert bad.exit_code != 0 and "--record-rollouts needs --out" in bad.output
    out = tmp_path / "cmp"
    ok = runner.invoke(cli, ["compare", SCENARIO, "--planners", "fuzzy-dwa", "--seeds", "1",
                              "--out", str(out), "--record-rollouts", "--no-figures",
                              "--no-progress"])
    assert ok.exit_code == 0, ok.output
    text = (out / VIEWER_FILE).read_text(encoding="utf-8")
    manifest = json.loads(re.search(r'id="fdwa-manifest">(.*?)</script>', text).group(1))
    assert manifest["seeds"][0]["rollouts"] is True
