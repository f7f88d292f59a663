"""GIF animation of one episode, rendered headless with matplotlib (Agg) and written by Pillow.

The map, the moving obstacles' paths, the legend and the goal are drawn once and kept as a
background; each frame restores that background, moves the artists that change (the global
route the planner held at that moment with its key sub-goals and the one it headed for, from
``Episode.routes``; the trail, the robot's footprint and heading, the collisions so far as red
×, the moving obstacles and the clock) in place and redraws only them (blitting), then takes
the canvas buffer as a Pillow image. matplotlib's
``PillowWriter`` re-renders the whole figure on every ``grab_frame`` (measured on a loaded
2-core machine: about 0.4 s per frame with the constrained layout, 0.15 s with it frozen, so
about 19 s for a 90 s episode's 130 frames); blitting costs 15-30 ms per frame (about 3 s).
Frames share one palette (taken from the last, fullest frame) and are written as a looping GIF
by Pillow, the same way ``PillowWriter.finish`` does; no ffmpeg is needed. Frames are
subsampled so an episode of any length gives at most ``max_frames`` frames; the last recorded
instant is always shown.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.artist import Artist
from matplotlib.patches import Circle, Rectangle
from numpy.typing import NDArray
from PIL import Image

from fuzzydwa.sim.episode import Episode, outcome_label
from fuzzydwa.viz.plots import (
    COLLISION_COLOR,
    collision_indices,
    current_subgoal,
    draw_map,
    draw_moving_paths,
    fit_title,
    legend_below,
    map_legend_handles,
    new_figure,
    obstacle_patch,
    planner_color,
    route_legend_handles,
)
from fuzzydwa.world.world import World

__all__ = ["AnimationInfo", "frame_indices", "animate_episode"]


@dataclass(frozen=True)
class AnimationInfo:
    """What :func:`animate_episode` wrote.

    Attributes:
        path: the GIF.
        frames: number of frames.
        seconds: wall-clock seconds spent rendering and writing.
        sim_s_per_frame: simulated seconds between frames (about).
    """

    path: Path
    frames: int
    seconds: float
    sim_s_per_frame: float


def _xy(points: NDArray[np.float64] | None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``(x, y)`` of ``(n, 2)`` points, empty for None."""
    if points is None or not len(points):
        return np.zeros(0), np.zeros(0)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    return pts[:, 0], pts[:, 1]


def frame_indices(n_instants: int, max_frames: int) -> NDArray[np.int64]:
    """Evenly strided indices into ``n_instants`` recorded instants, the last one included."""
    if n_instants <= 0:
        return np.zeros(0, dtype=np.int64)
    step = max(1, math.ceil(n_instants / max(max_frames - 1, 1)))
    idx = np.arange(0, n_instants, step, dtype=np.int64)
    if idx[-1] != n_instants - 1:
        idx = np.append(idx, n_instants - 1)
    return idx


def animate_episode(episode: Episode, world: World, goal_xy: tuple[float, float],
                    path: str | Path, *, robot_radius_m: float = 0.3, max_frames: int = 150,
                    fps: int = 10, dpi: int = 90, width_in: float = 7.0) -> AnimationInfo:
    """Write a GIF of ``episode`` over its world.

    Args:
        episode: the run.
        world: the world of the run's seed (map and moving obstacles).
        goal_xy: goal position (m).
        path: output ``.gif``.
        robot_radius_m: footprint radius (m).
        max_frames: at most this many frames (the episode is subsampled evenly).
        fps: frames per second of the GIF.
        dpi: resolution (dots per inch).
        width_in: figure width (inches).

    Raises:
        ValueError: ``max_frames`` < 2 or ``fps`` < 1.
    """
    if max_frames < 2 or fps < 1:
        raise ValueError(f"need max_frames >= 2 and fps >= 1, got {max_frames}, {fps}")
    t0 = time.perf_counter()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    s = episode.series
    t, x, y, th = s["t"], s["x"], s["y"], s["theta"]
    idx = frame_indices(len(t), max_frames)
    color = planner_color(episode.planner)

    xmin, xmax, ymin, ymax = world.true.extent
    height = width_in * (ymax - ymin) / max(xmax - xmin, 1e-9)
    fig = new_figure(width_in, height + 1.2)
    fig.set_dpi(dpi)
    ax = fig.add_subplot()
    draw_map(ax, world)
    draw_moving_paths(ax, world, float(t[-1]))
    ax.plot(x[0], y[0], ls="", marker="o", mfc="white", mec="black", ms=8, zorder=6)
    ax.plot(goal_xy[0], goal_xy[1], ls="", marker="*", color="black", ms=13, zorder=6)
    has_route = episode.global_path is not None or episode.routes is not None
    handles = map_legend_handles(world, planners=[(episode.planner, color)])
    if has_route:
        handles += route_legend_handles(color, current=episode.routes is not None)
    legend_below(fig, handles, 4, fontsize=8)
    fit_title(fig, f"{episode.scenario} / {episode.planner} / seed {episode.seed}: "
                   f"{outcome_label(episode.outcome, episode.metrics.get('collisions', 0))}",
              fontsize=10)

    # Artists that change, updated in place and redrawn over the background each frame.
    (route,) = ax.plot([], [], ls=":", lw=1.2, color=color, alpha=0.8, zorder=3)
    (keys,) = ax.plot([], [], ls="", marker="D", ms=4, mfc="white", mec=color, zorder=3)
    (current,) = ax.plot([], [], ls="", marker="D", ms=7, mfc=color, mec="black", zorder=4)
    (trail,) = ax.plot([], [], color=color, lw=2.0, zorder=5)
    body = Circle((x[0], y[0]), robot_radius_m, fc=color, ec="black", lw=0.8, alpha=0.8,
                  zorder=6)
    ax.add_patch(body)
    (heading,) = ax.plot([], [], color="black", lw=1.2, zorder=7)
    hits = collision_indices(episode)  # a red × appears where each collision began
    (crosses,) = ax.plot([], [], ls="", marker="x", color=COLLISION_COLOR, ms=9, mew=2.2,
                         zorder=8)
    obstacles = [(ob, obstacle_patch(ob, ob.motion.position(np.array([t[0]]))[0]))
                 for ob in world.dynamic]
    for _, patch in obstacles:
        ax.add_patch(patch)
    clock = ax.text(0.01, 0.99, "", transform=ax.transAxes, ha="left", va="top", fontsize=9,
                    zorder=8, bbox={"boxstyle": "round,pad=0.2", "fc": "white", "alpha": 0.8})
    moving: list[Artist] = [route, keys, current, trail, *(p for _, p in obstacles), body,
                            heading, crosses, clock]
    for a in moving:
        a.set_animated(True)
    times = t[idx]
    ob_xy = [ob.motion.position(times) for ob, _ in obstacles]

    canvas = fig.canvas
    canvas.draw()  # lays the figure out once and renders the background
    fig.set_layout_engine("none")  # freeze the layout: frames only blit
    background = canvas.copy_from_bbox(fig.bbox)  # type: ignore[attr-defined]
    size = canvas.get_width_height()
    frames: list[Image.Image] = []
    r = 1.6 * robot_radius_m
    for f, i in enumerate(idx):
        gp, sg = episode.route_at(int(i))  # the route held at this moment
        route.set_data(*_xy(gp))
        keys.set_data(*_xy(sg))
        current.set_data(*_xy(current_subgoal(episode, int(i))))
        trail.set_data(x[: i + 1], y[: i + 1])
        body.set_center((float(x[i]), float(y[i])))
        heading.set_data([x[i], x[i] + r * math.cos(th[i])], [y[i], y[i] + r * math.sin(th[i])])
        seen = hits[hits <= i]
        crosses.set_data(x[seen], y[seen])
        for (ob, patch), xy in zip(obstacles, ob_xy, strict=True):
            cx, cy = float(xy[f, 0]), float(xy[f, 1])
            if isinstance(patch, Rectangle):
                patch.set_xy((cx - ob.size_m, cy - ob.size_m))
            else:
                patch.set_center((cx, cy))
        w = round(float(s["w"][i]), 2) + 0.0  # no "-0.00"
        clock.set_text(f"t = {t[i]:5.1f} s   v = {s['v'][i]:.2f} m/s   ω = {w:+.2f} rad/s")
        canvas.restore_region(background)  # type: ignore[attr-defined]
        for a in moving:
            ax.draw_artist(a)
        rgba = np.asarray(canvas.buffer_rgba())  # type: ignore[attr-defined]
        frames.append(Image.fromarray(rgba[..., :3].copy(), "RGB"))
    if frames and frames[0].size != size:
        raise RuntimeError(f"frame size {frames[0].size} differs from the canvas {size}")
    palette = frames[-1].quantize(colors=255, method=Image.Quantize.MEDIANCUT)
    gif = [im.quantize(palette=palette, dither=Image.Dither.NONE) for im in frames]
    gif[0].save(out, save_all=True, append_images=gif[1:], duration=int(round(1000 / fps)),
                loop=0)
    step = float(np.mean(np.diff(times))) if len(times) > 1 else 0.0
    return AnimationInfo(out, len(idx), time.perf_counter() - t0, step)
