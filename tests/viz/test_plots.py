"""Figures and GIFs from episode records: valid files, labelled axes, equal-aspect maps."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from matplotlib.text import Annotation
from PIL import Image

from fuzzydwa.compare.figures import plot_differences, plot_summary
from fuzzydwa.compare.verdict import compute_verdict
from fuzzydwa.scenario.build import load_scenario
from fuzzydwa.sim.episode import RouteLog
from fuzzydwa.study.records import RunRecord
from fuzzydwa.study.run import run_episode
from fuzzydwa.study.summary import summarise
from fuzzydwa.viz import (
    animate_episode,
    frame_indices,
    planner_color,
    plot_attitude,
    plot_snapshots,
    plot_trajectories,
    plot_velocities,
    plot_weights,
    plots,
    save_png,
)
from fuzzydwa.viz.plots import (
    SeedPanel,
    collision_indices,
    planner_colors,
    plot_episode,
    plot_seed_grid,
)
from fuzzydwa.world.obstacles import BackAndForth, DynamicObstacle
from fuzzydwa.world.world import World

GOAL = (8.5, 4.0)


@pytest.fixture(scope="module")
def scene(tiny_room):
    sc = load_scenario(tiny_room("tiny-viz"))
    episodes = [run_episode(sc, n, 0) for n in ("dwa", "astar-dwa", "fuzzy-dwa")]
    return sc, sc.world(0), episodes


def with_collisions(ep, at):
    """A copy of ``ep`` whose clearance turns negative at the indices ``at`` (one step each)."""
    e = copy.deepcopy(ep)
    c = np.abs(e.series["clearance"]) + 0.05
    for i in at:
        c[i] = -0.01
    e.series["clearance"] = c
    e.metrics["collisions"] = len(collision_indices(e))
    return e


def _texts(fig):
    return [t.get_text() for leg in fig.legends for t in leg.get_texts()]


def _png_ok(path, min_w=300, min_h=200):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    with Image.open(path) as im:
        im.verify()
    with Image.open(path) as im:
        assert im.format == "PNG"
        assert im.size[0] >= min_w and im.size[1] >= min_h
        colors = im.convert("RGB").getcolors(maxcolors=1 << 24)
        assert colors is not None and len(colors) > 10  # not blank


def test_trajectory_figure_is_a_valid_png_with_map_axes(scene, tmp_path):
    _, world, eps = scene
    fig = plot_trajectories(eps, world, GOAL, title="t")
    ax = fig.axes[0]
    assert ax.get_xlabel() == "x (m)" and ax.get_ylabel() == "y (m)"
    assert ax.get_aspect() == 1.0
    labels = [t.get_text() for leg in fig.legends for t in leg.get_texts()]
    assert any(lab.startswith(eps[0].planner) for lab in labels)
    assert "new obstacle (unknown at start)" in labels and "moving obstacle path" in labels
    # time stamps next to the moving obstacles
    assert any(t.get_text().endswith(" s") for t in ax.texts)
    _png_ok(save_png(fig, tmp_path / "traj.png", dpi=60))


def test_collisions_are_red_crosses_and_the_end_circle_is_in_the_legend(scene):
    _, world, eps = scene
    n = len(eps[0].series["x"])
    hit = with_collisions(eps[0], [n // 3, n // 3 + 1, n // 2])  # two contacts: 2 onsets
    assert collision_indices(hit).tolist() == [n // 3, n // 2]
    fig = plot_trajectories([hit, *eps[1:]], world, GOAL)
    ax = fig.axes[0]
    crosses = [ln for ln in ax.lines if ln.get_marker() == "x"]
    assert len(crosses) == 1
    xs, ys = crosses[0].get_data()
    assert np.allclose(xs, hit.series["x"][[n // 3, n // 2]])
    assert np.allclose(ys, hit.series["y"][[n // 3, n // 2]])
    labels = _texts(fig)
    assert "collision" in labels and "robot footprint where its run ended" in labels
    # the outcome in the legend names the collisions
    assert any(lab.startswith(f"{hit.planner} (") and "2 collisions" in lab for lab in labels)
    clean = plot_trajectories(eps, world, GOAL)
    if not any(e.metrics["collisions"] for e in eps):
        assert "collision" not in _texts(clean)


def test_moving_obstacle_time_labels_do_not_overlap(scene):
    sc, world, eps = scene
    # a fast shuttle on a short segment: many stamps, many of them at the same places
    shuttle = DynamicObstacle("square", 0.2, BackAndForth((5.0, 3.0), (6.0, 3.0), 0.5, 0.0), "s")
    busy = World(world.known, world.true, (*world.dynamic, shuttle))
    stamps = [float(t) for t in np.arange(1.0, 17.0, 1.0)]
    fig = plot_trajectories(eps, busy, GOAL, stamps_s=stamps)
    ax = fig.axes[0]
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    anns = [t for t in ax.texts if isinstance(t, Annotation) and t.get_text().endswith(" s")]
    boxes = [a.get_window_extent(r) for a in anns]
    for i, b in enumerate(boxes):
        assert all(not b.overlaps(o) for o in boxes[i + 1:]), anns[i].get_text()
        assert ax.get_window_extent(r).contains(b.x0, b.y0)
    # the shuttle stands at three places (period 4 s): stamps there share one label each
    # ("2, 6, 10, 14 s"), so every stamp of it is shown once, in three labels
    mine = [a for a in anns if a.xy[1] == pytest.approx(3.0)]
    shown = [float(t) for a in mine for t in a.get_text()[:-2].split(", ")]
    assert len(mine) == 3 and sorted(shown) == stamps


def test_snapshots_have_lettered_panels(scene, tmp_path):
    _, world, eps = scene
    fig = plot_snapshots(eps, world, GOAL, times_s=[2.0, 5.0, 9.0, 12.0])
    titles = [a.get_title() for a in fig.axes if a.get_visible()]
    assert titles == ["(a) t = 2 s", "(b) t = 5 s", "(c) t = 9 s", "(d) t = 12 s"]
    _png_ok(save_png(fig, tmp_path / "snap.png", dpi=60))


def test_time_series_figures_are_side_by_side_with_units(scene):
    _, _, eps = scene
    att = plot_attitude(eps)
    assert len(att.axes) == len(eps)
    assert att.axes[0].get_ylabel() == "attitude angle θ (deg)"
    # one unit: the total heading change in the titles is in degrees too
    for a, e in zip(att.axes, eps, strict=True):
        assert "rad" not in a.get_title()
        assert a.get_title().endswith(f"{math.degrees(e.metrics['heading_change_rad']):.0f}°")
    assert all(a.get_xlabel() == "time (s)" for a in att.axes)
    vel = plot_velocities(eps)
    assert len(vel.axes) == 2 * len(eps)
    ylabels = {a.get_ylabel() for a in vel.axes} - {""}
    assert ylabels == {"v (m/s)", "ω (rad/s)"}
    w = plot_weights(eps[-1])
    assert w.axes[0].get_ylabel() == "weight (-)"
    # one line per recorded weight, named by its critic, whatever the planner's critics are
    assert eps[-1].weight_names
    assert [t.get_text() for t in w.axes[0].get_legend().get_texts()] == \
        list(eps[-1].weight_names)


def test_summary_figure_shows_every_run(scene, tmp_path):
    _, _, eps = scene
    failed = with_collisions(eps[0], [5])
    failed.metrics["success"] = False
    runs = [RunRecord("scene", "scene", "scenario", "h", "scene", e.planner, e.planner, {}, "p",
                      s, "ok", e.outcome, dict(e.metrics), None, None, 0.0, "test", "0", None,
                      "scene", e) for s, e in enumerate([failed, *eps])]
    records = [r.row() for r in runs]
    summary = summarise(runs, planners=list(dict.fromkeys(e.planner for e in eps))).by_planner()
    fig = plot_summary(summary, records=records)
    assert [a.get_ylabel() for a in fig.axes] == ["success rate (-), 95% Wilson", "time (s)",
                                                  "path length (m)"]
    time_ax = fig.axes[1]
    filled = [ln for ln in time_ax.lines if ln.get_marker() == "o" and ln.get_mfc() != "none"]
    hollow = [ln for ln in time_ax.lines if ln.get_marker() == "o" and ln.get_mfc() == "none"]
    assert sum(len(ln.get_ydata()) for ln in filled) == sum(bool(r["success"]) for r in records)
    assert [list(ln.get_ydata()) for ln in hollow] == [[failed.metrics["time_s"]]]
    # the mean bar of each planner is over its successful runs only
    bars = [ln for ln in time_ax.lines if ln.get_marker() in ("None", "", None)]
    means = sorted(round(float(ln.get_ydata()[0]), 6) for ln in bars)
    want = sorted(round(float(v), 6) for v in (s.value("time_s") for s in summary.values())
                  if v is not None)
    assert means == want
    assert "failed run (not in the mean)" in _texts(fig)
    _png_ok(save_png(fig, tmp_path / "summary.png", dpi=60))


def test_differences_figure_has_one_point_per_pair(scene):
    _, _, eps = scene
    n = 7
    records = []
    for s in range(n):
        records.append({"planner": "fuzzy-dwa", "seed": s, "success": True, "time_s": 40.0 + s,
                        "path_length_m": 30.0 + 0.1 * s})
        records.append({"planner": "dwa", "seed": s, "success": True, "time_s": 45.0 + s,
                        "path_length_m": 31.0 + 0.05 * s})
    v = compute_verdict("open-field", records, ["dwa", "fuzzy-dwa"])
    fig = plot_differences(v)
    ax = fig.axes[0]
    pts = [ln for ln in ax.lines if ln.get_marker() == "o"]
    assert len(pts) == 1 and np.allclose(pts[0].get_xdata(), -5.0)
    assert any(t.get_text() == "holds" for t in ax.texts)


def test_seed_grid_small_multiples(scene, tmp_path):
    sc, world, eps = scene
    hit = with_collisions(eps[0], [10])
    panels = [SeedPanel(0, world, GOAL, eps), SeedPanel(3, world, GOAL, [hit, eps[2]],
                                                        {"astar-dwa": "RuntimeError: boom"})]
    fig = plot_seed_grid(panels, robot_radius_m=sc.robot.radius_m)
    axes = [a for a in fig.axes if a.get_visible()]
    assert [a.get_title() for a in axes] == ["seed 0", "seed 3"]
    lines = [t.get_text() for t in axes[1].texts]
    assert f"{hit.planner}: {plots.outcome_label(hit.outcome, 1)}" in lines
    assert "astar-dwa: error" in lines
    assert "collision" in _texts(fig)
    _png_ok(save_png(fig, tmp_path / "seeds.png", dpi=60))


def test_episode_figure(scene, tmp_path):
    sc, world, eps = scene
    fig = plot_episode(eps[2], world, GOAL, robot_radius_m=sc.robot.radius_m)
    labels = [a.get_ylabel() for a in fig.axes]
    assert labels == ["y (m)", "v (m/s)", "ω (rad/s)", "attitude θ (deg)"]
    _png_ok(save_png(fig, tmp_path / "episode.png", dpi=60))


def test_gif_has_several_frames(scene, tmp_path):
    sc, world, eps = scene
    info = animate_episode(eps[0], world, GOAL, tmp_path / "a.gif", max_frames=12,
                           robot_radius_m=sc.robot.radius_m)
    assert 2 < info.frames <= 12
    with Image.open(info.path) as im:
        assert im.format == "GIF"
        assert im.n_frames == info.frames
        assert im.is_animated
        im.seek(0)
        first = np.asarray(im.convert("RGB")).copy()
        im.seek(im.n_frames - 1)
        last = np.asarray(im.convert("RGB"))
    assert not np.array_equal(first, last)  # the robot moved


def test_frame_indices():
    idx = frame_indices(601, 120)
    assert idx[0] == 0 and idx[-1] == 600 and len(idx) <= 120
    assert np.all(np.diff(idx) > 0)
    assert frame_indices(5, 120).tolist() == [0, 1, 2, 3, 4]
    assert frame_indices(0, 10).tolist() == []


def test_one_colour_per_planner_in_every_report():
    assert planner_color("dwa") != planner_color("fuzzy-dwa") != planner_color("astar-dwa")
    # any other planner keeps its colour whatever its position (compare and campaign reports)
    assert planner_color("fuzzy-dwa-tuned") == planner_color("fuzzy-dwa-tuned", 5)
    names = ["dwa", "a", "b", "c", "d", "e", "f", "astar-dwa", "fuzzy-dwa"]
    pal = planner_colors(names)
    assert len(set(pal.values())) == len(names)  # distinct within one figure
    assert pal["dwa"] == planner_color("dwa") and pal["a"] == planner_color("a")


# ------------------------------------------------------------------ the route held when shown

@pytest.fixture(scope="module")
def replanned():
    """fuzzy-dwa on corridor-crossing (16 s): it replans when it sees the new box."""
    import dataclasses

    from fuzzydwa.sim.simulator import Simulator

    sc = load_scenario("corridor-crossing")
    setup = dataclasses.replace(sc.setup(0), time_limit_s=16.0)
    ep = Simulator(setup).run(sc.planner("fuzzy-dwa"))
    assert ep.routes is not None and len(ep.routes) >= 3
    return sc, setup, ep


def _dotted(ax):
    return [np.column_stack(ln.get_data()) for ln in ax.lines if ln.get_linestyle() == ":"]


def test_snapshots_draw_the_route_held_at_each_moment(replanned):
    _, setup, ep = replanned
    log = ep.routes
    early, late = 0.5 * float(log.times[1]), float(log.times[-1]) + 1.0
    fig = plot_snapshots([ep], setup.world, setup.goal_xy, times_s=[early, late])
    axes = [a for a in fig.axes if a.get_visible()]
    for ax, t, r in zip(axes, (early, late), (0, len(log) - 1), strict=True):
        (route,) = _dotted(ax)
        np.testing.assert_allclose(route, log.path(r), err_msg=f"t = {t}")
        # the key sub-goal headed for, filled
        i = plots.index_at(ep, t)
        cur = [ln for ln in ax.lines if ln.get_marker() == "D" and ln.get_markersize() == 7]
        assert len(cur) == 1
        np.testing.assert_allclose(np.column_stack(cur[0].get_data())[0],
                                   log.current_subgoal(i))
    assert not np.array_equal(log.path(0), log.path(len(log) - 1))
    assert "global route held at that moment / its key sub-goals" in _texts(fig)


def test_trajectories_say_their_route_is_the_last_and_draw_the_first(replanned):
    _, setup, ep = replanned
    fig = plot_trajectories([ep], setup.world, setup.goal_xy)
    ax = fig.axes[0]
    (route,) = _dotted(ax)
    np.testing.assert_allclose(route, ep.global_path)
    dashed = [np.column_stack(ln.get_data()) for ln in ax.lines if ln.get_linestyle() == "--"
              and ln.get_color() == planner_color("fuzzy-dwa")]
    assert len(dashed) == 1
    np.testing.assert_allclose(dashed[0], ep.routes.path(0))
    labels = _texts(fig)
    assert "global route held at the end / its key sub-goals" in labels
    assert "first global route (replaced during the run)" in labels


def test_gif_draws_the_route_held_at_each_frame(replanned, tmp_path):
    import dataclasses

    sc, setup, ep = replanned
    # the same episode as if it had held its last route from the start: the first frames
    # differ (the first route against the last), the last ones are the same
    log = ep.routes
    r = len(log) - 1
    path, subgoals = log.path(r), log.subgoals(r)
    one = RouteLog(np.zeros(1, dtype=np.int64), np.zeros(1), path,
                   np.array([0, len(path)]), subgoals, np.array([0, len(subgoals)]),
                   log.current)
    last_only = dataclasses.replace(ep, routes=one)
    frames = []
    for name, e in (("held", ep), ("last", last_only)):
        info = animate_episode(e, setup.world, setup.goal_xy, tmp_path / f"{name}.gif",
                               max_frames=8, robot_radius_m=sc.robot.radius_m)
        with Image.open(info.path) as im:
            im.seek(0)
            first = np.asarray(im.convert("RGB")).copy()
            im.seek(im.n_frames - 1)
            frames.append((first, np.asarray(im.convert("RGB")).copy()))
    (held0, held_end), (last0, last_end) = frames
    assert not np.array_equal(held0, last0)
    np.testing.assert_array_equal(held_end, last_end)


# ------------------------------------------------------------------ text inside the figure

WEIGHTS_LINE = ("dwa: α, β, γ = 0.08, 0.2, 0.1; astar-dwa: α, β, γ = 0.08, 0.2, 0.1; "
                "fuzzy-dwa: fuzzy weights")


def test_the_text_check_finds_a_cut_title():
    fig = plots.new_figure(3.0, 2.0)
    fig.add_subplot()
    fig.suptitle("a title much wider than a figure three inches wide, cut at both edges")
    assert len(plots.texts_outside(fig)) == 1
    plots.fit_title(fig, "a title much wider than a figure three inches wide, now wrapped")
    assert plots.texts_outside(fig) == []


def test_a_one_seed_grid_keeps_its_title_and_legend_inside(scene):
    sc, world, eps = scene
    title = f"Every figure seed (tiny-viz)\n{WEIGHTS_LINE}"
    fig = plot_seed_grid([SeedPanel(0, world, GOAL, eps)], robot_radius_m=sc.robot.radius_m,
                         title=title)
    assert plots.texts_outside(fig) == []
    # every word of the title is still there (wrapped, not dropped)
    assert fig.get_suptitle().split() == title.split()
    assert {e.planner for e in eps} <= set(_texts(fig))


def test_map_figures_keep_their_texts_inside(replanned):
    sc, setup, ep = replanned
    world, goal = setup.world, setup.goal_xy
    eps = [ep, run_episode(sc, "dwa", 0)]
    long = "Trajectories (corridor-crossing, seed 0: the median of 20 fuzzy-dwa runs by time)"
    for fig in (plot_trajectories(eps, world, goal, title=f"{long}\n{WEIGHTS_LINE}"),
                plot_snapshots(eps, world, goal, title=f"Snapshots\n{WEIGHTS_LINE}"),
                plot_episode(ep, world, goal)):
        assert plots.texts_outside(fig) == []
