"""Figures of episodes: trajectories over the map, attitude, velocities, weights, summaries.

Every function reads :class:`~fuzzydwa.sim.episode.Episode` records (and the scenario's
:class:`~fuzzydwa.world.world.World` for the map and the moving obstacles) and returns a
:class:`matplotlib.figure.Figure` drawn on an Agg canvas: nothing touches ``pyplot`` or a
display, so the figures render headless. :func:`save_png` writes one.

Colours: known static obstacles dark grey, new static obstacles (unknown at the start) orange,
moving obstacles yellow with dashed paths, collisions a red ×; a planner keeps one colour in
every figure of every report, the compare and the campaign reports alike (:func:`planner_color`,
:func:`planner_colors`: fixed for the paper's planners, from a stable hash of the name for the
others).
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal

import numpy as np
from matplotlib import colormaps, patheffects
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Rectangle
from matplotlib.text import Annotation
from numpy.typing import NDArray

from fuzzydwa.sim.episode import Episode, outcome_label
from fuzzydwa.world.obstacles import DynamicObstacle
from fuzzydwa.world.world import World

__all__ = [
    "PLANNER_COLORS",
    "KNOWN_COLOR",
    "NEW_COLOR",
    "MOVING_FACE",
    "MOVING_PATH",
    "COLLISION_COLOR",
    "planner_color",
    "planner_colors",
    "collision_indices",
    "new_figure",
    "save_png",
    "legend_below",
    "fit_title",
    "texts_outside",
    "map_image",
    "draw_map",
    "obstacle_patch",
    "moving_path",
    "draw_moving_paths",
    "index_at",
    "snapshot_times",
    "map_legend_handles",
    "route_legend_handles",
    "current_subgoal",
    "plot_trajectories",
    "plot_snapshots",
    "plot_attitude",
    "plot_velocities",
    "plot_weights",
    "SeedPanel",
    "plot_seed_grid",
    "plot_episode",
]

FloatArray = NDArray[np.float64]

PLANNER_COLORS: Mapping[str, str] = MappingProxyType({"dwa": "#1f77b4", "astar-dwa": "#2ca02c",
                                                    "fuzzy-dwa": "#d62728"})
"""Fixed colours of the paper's planners."""
_EXTRA_COLORS = ("#9467bd", "#8c564b", "#e377c2", "#17becf", "#7f7f7f", "#bcbd22",
                 "#393b79", "#ad494a", "#637939", "#843c39")
COLLISION_COLOR = "#ff0000"
"""Collision markers (a red ×, with a white halo)."""
KNOWN_COLOR = "#2b2b2b"
"""Known static obstacles."""
NEW_COLOR = "#ff7f0e"
"""New static obstacles (in the true map, not in the known one)."""
MOVING_FACE = "#ffd21f"
"""Moving obstacles (fill)."""
MOVING_EDGE = "#6b5200"
MOVING_PATH = "#b8860b"
"""Moving obstacles' paths."""
_PANEL_LETTERS = "abcdefghijklmnopqrstuvwxyz"


def planner_color(name: str, index: int | None = None) -> str:
    """The planner's colour: fixed for the paper's planners, else from a stable hash of the name.

    The same name gets the same colour in every figure and report (``index`` is accepted for
    older callers and ignored). Use :func:`planner_colors` for several planners at once: it
    keeps two other planners of one figure apart.
    """
    if name in PLANNER_COLORS:
        return PLANNER_COLORS[name]
    return _EXTRA_COLORS[zlib.crc32(name.encode("utf-8")) % len(_EXTRA_COLORS)]


def planner_colors(names: Sequence[str]) -> dict[str, str]:
    """One colour per planner: :func:`planner_color` of each name.

    When two planners of ``names`` would share a colour, the later one (in the order given)
    moves on to the next free colour of the palette.
    """
    out: dict[str, str] = {}
    used = {PLANNER_COLORS[n] for n in names if n in PLANNER_COLORS}
    for n in names:
        if n in out:
            continue
        c = planner_color(n)
        if n not in PLANNER_COLORS:
            start = _EXTRA_COLORS.index(c)
            for k in range(len(_EXTRA_COLORS)):
                cand = _EXTRA_COLORS[(start + k) % len(_EXTRA_COLORS)]
                if cand not in used:
                    c = cand
                    break
        used.add(c)
        out[n] = c
    return out


def _colors(episodes: Sequence[Episode]) -> list[str]:
    pal = planner_colors([e.planner for e in episodes])
    return [pal[e.planner] for e in episodes]


def collision_indices(episode: Episode) -> NDArray[np.int64]:
    """Indices of the recorded instants at which a collision began.

    The same events the simulator counts (``collisions``): the footprint clearance turns
    negative after a step (a start already in contact is not an event).
    """
    c = np.asarray(episode.series.get("clearance", np.zeros(0)), dtype=float)
    if len(c) < 2:
        return np.zeros(0, dtype=np.int64)
    touching = c < 0
    return (np.nonzero(touching[1:] & ~touching[:-1])[0] + 1).astype(np.int64)


def new_figure(width_in: float, height_in: float, *,
               layout: Literal["constrained", "compressed", "tight"] | None = "constrained"
               ) -> Figure:
    """A figure on its own Agg canvas (no pyplot, no global state)."""
    fig = Figure(figsize=(width_in, height_in), layout=layout)
    FigureCanvasAgg(fig)
    return fig


def _renderer(fig: Figure) -> Any:
    return fig.canvas.get_renderer()  # type: ignore[attr-defined]


def legend_below(fig: Any, handles: Sequence[Artist], ncols: int, *, fontsize: float = 9
                 ) -> Any:
    """A legend under the figure (or subfigure) ``fig``, in as many columns as fit.

    At most ``ncols``; fewer while the legend is wider than the figure (a wider one is cut at
    the figure's edges).
    """
    width = fig.bbox.width * 0.98
    n = max(1, min(ncols, len(handles)))
    while True:
        leg = fig.legend(handles=list(handles), loc="outside lower center", ncols=n,
                         fontsize=fontsize, frameon=False)
        if n == 1 or leg.get_window_extent(_renderer(fig.figure)).width <= width:
            return leg
        leg.remove()
        n -= 1


def fit_title(fig: Figure, title: str, **kw: Any) -> Any:
    """``fig.suptitle(title)``, each line wrapped at spaces where it is wider than the figure.

    Constrained layout then makes room for the lines.
    """
    import textwrap

    text = fig.suptitle(title, **kw)
    renderer = _renderer(fig)
    width = fig.bbox.width * 0.96
    lines: list[str] = []
    for line in title.split("\n"):
        text.set_text(line)
        w = text.get_window_extent(renderer).width
        if w <= width or len(line) < 8:
            lines.append(line)
            continue
        chars = max(8, int(len(line) * width / w))
        lines += textwrap.wrap(line, chars, break_on_hyphens=False) or [line]
    text.set_text("\n".join(lines))
    return text


def texts_outside(fig: Figure, tolerance_px: float = 1.0) -> list[str]:
    """The visible texts of ``fig`` that reach outside it once drawn (empty: all fit).

    Titles, labels, tick labels, legends, colour bars and annotations, each as
    ``"'text' (x0, y0, x1, y1)"`` in pixels.
    """
    from matplotlib.text import Text

    fig.canvas.draw()
    renderer = _renderer(fig)
    box = fig.bbox
    # tick labels of ticks outside an axis' view are not drawn (matplotlib keeps them)
    hidden: set[int] = set()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            lo, hi = sorted(axis.get_view_interval())
            pad = 1e-9 * max(abs(hi - lo), 1.0)
            for tick in (*axis.get_major_ticks(), *axis.get_minor_ticks()):
                if not lo - pad <= tick.get_loc() <= hi + pad:
                    hidden.update((id(tick.label1), id(tick.label2)))
    out = []
    for t in fig.findobj(Text):
        if (not t.get_visible() or not t.get_text().strip() or t.figure is None
                or id(t) in hidden or not (t.axes is None or t.axes.get_visible())):
            continue
        bb = t.get_window_extent(renderer)
        if (bb.x0 < box.x0 - tolerance_px or bb.y0 < box.y0 - tolerance_px
                or bb.x1 > box.x1 + tolerance_px or bb.y1 > box.y1 + tolerance_px):
            out.append(f"{t.get_text()!r} ({bb.x0:.0f}, {bb.y0:.0f}, {bb.x1:.0f}, {bb.y1:.0f})")
    return out


def save_png(fig: Figure, path: str | Path, *, dpi: int = 110) -> Path:
    """Write ``fig`` as PNG and return the path."""
    p = Path(path)
    p.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(p, format="png", dpi=dpi, facecolor="white")
    return p


def map_image(world: World) -> NDArray[np.float64]:
    """RGBA image ``(H, W, 4)`` (row 0 at the bottom): known obstacles dark, new ones orange."""
    from matplotlib.colors import to_rgba

    known = world.known.occupied
    new = world.true.occupied & ~known
    img = np.ones(known.shape + (4,), dtype=float)
    img[known] = to_rgba(KNOWN_COLOR)
    img[new] = to_rgba(NEW_COLOR)
    return img


def draw_map(ax: Axes, world: World) -> Any:
    """The static map on ``ax`` with equal aspect and axes in metres; returns the image."""
    xmin, xmax, ymin, ymax = world.true.extent
    im = ax.imshow(map_image(world), origin="lower", extent=(xmin, xmax, ymin, ymax),
                   interpolation="nearest", zorder=0)
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    return im


def obstacle_patch(obstacle: DynamicObstacle, xy: Sequence[float] | FloatArray,
                   **kwargs: Any) -> Rectangle | Circle:
    """A patch of a moving obstacle centred at ``xy``."""
    style: dict[str, Any] = {"facecolor": MOVING_FACE, "edgecolor": MOVING_EDGE, "linewidth": 1.0,
             "zorder": 4}
    style.update(kwargs)
    s = obstacle.size_m
    x, y = float(xy[0]), float(xy[1])
    if obstacle.is_square:
        return Rectangle((x - s, y - s), 2 * s, 2 * s, **style)
    return Circle((x, y), s, **style)


def moving_path(obstacle: DynamicObstacle, t_end_s: float) -> FloatArray:
    """The polyline a moving obstacle's centre follows ``(n, 2)``, each stretch drawn once.

    The motion's own :meth:`~fuzzydwa.world.obstacles.Motion.path`: a shuttle is its segment, a
    loop its closed polygon, anything else sampled over ``[0, t_end_s]``.
    """
    return np.asarray(obstacle.motion.path(t_end_s), dtype=float)


def draw_moving_paths(ax: Axes, world: World, t_end_s: float) -> None:
    """Each moving obstacle's path (up to ``t_end_s`` for one-way motion) as a dashed line."""
    for ob in world.dynamic:
        pts = moving_path(ob, t_end_s)
        ax.plot(pts[:, 0], pts[:, 1], ls="--", lw=1.1, color=MOVING_PATH, zorder=2)


def index_at(episode: Episode, t_s: float) -> int:
    """Index of the last recorded instant at or before ``t_s``."""
    t = episode.series["t"]
    return int(np.clip(np.searchsorted(t, t_s + 1e-9, side="right") - 1, 0, len(t) - 1))


def snapshot_times(episodes: Sequence[Episode], n: int = 4) -> list[float]:
    """``n`` evenly spaced moments (s, rounded to 0.1) ending when the last robot arrives.

    The span ends at the latest end among the episodes that reached the goal, so a run that
    sat still until the time limit does not push every snapshot past the interesting part;
    when none reached it, the span ends with the longest episode.
    """
    ends = [float(e.series["t"][-1]) for e in episodes]
    reached = [t for t, e in zip(ends, episodes, strict=True) if e.outcome.startswith("reached")]
    t_end = max(reached or ends or [0.0])
    return [round(t_end * (i + 1) / n, 1) for i in range(n)]


def map_legend_handles(world: World, *, planners: Sequence[tuple[str, str]] = (),
                       moving_positions: bool = True, end_circle: bool = False,
                       collisions: bool = False) -> list[Artist]:
    """Legend entries for the map layers present in ``world`` and for ``planners``.

    ``end_circle`` adds the hollow footprint drawn where each run ended, ``collisions`` the red
    × of a collision.
    """
    handles: list[Artist] = [Line2D([], [], color=c, lw=2.0, label=n) for n, c in planners]
    handles.append(Patch(facecolor=KNOWN_COLOR, label="known obstacle"))
    if np.any(world.true.occupied & ~world.known.occupied):
        handles.append(Patch(facecolor=NEW_COLOR, label="new obstacle (unknown at start)"))
    if world.dynamic:
        if moving_positions:
            handles.append(Patch(facecolor=MOVING_FACE, edgecolor=MOVING_EDGE,
                                 label="moving obstacle"))
        handles.append(Line2D([], [], color=MOVING_PATH, ls="--", label="moving obstacle path"))
    handles.append(Line2D([], [], ls="", marker="o", mfc="white", mec="black", ms=8,
                          label="start"))
    handles.append(Line2D([], [], ls="", marker="*", color="black", ms=12, label="goal"))
    if end_circle:
        handles.append(Line2D([], [], ls="", marker="o", mfc="none", mec="dimgrey", mew=1.2,
                              ms=11, label="robot footprint where its run ended"))
    if collisions:
        handles.append(Line2D([], [], ls="", marker="x", color=COLLISION_COLOR, ms=9, mew=2.2,
                              path_effects=_HALO, label="collision"))
    return handles


_HALO = (patheffects.withStroke(linewidth=4.0, foreground="white"),)


def _collision_points(episodes: Sequence[Episode]) -> list[tuple[float, float]]:
    out = []
    for e in episodes:
        for j in collision_indices(e):
            out.append((float(e.series["x"][j]), float(e.series["y"][j])))
    return out


def _draw_runs(ax: Axes, episodes: Sequence[Episode], colors: Sequence[str],
               robot_radius_m: float, *, lw: float = 2.0) -> bool:
    """Each run's trajectory, its end footprint (hollow circle) and its collisions (red ×).

    Returns whether any collision was drawn.
    """
    hit = False
    for e, c in zip(episodes, colors, strict=True):
        x, y = e.series["x"], e.series["y"]
        ax.plot(x, y, color=c, lw=lw, zorder=5)
        ax.add_patch(Circle((x[-1], y[-1]), robot_radius_m, fc="none", ec=c, lw=1.2, zorder=6))
        idx = collision_indices(e)
        if len(idx):
            hit = True
            ax.plot(x[idx], y[idx], ls="", marker="x", color=COLLISION_COLOR, ms=9, mew=2.2,
                    zorder=9, path_effects=_HALO)
    return hit


def _merge_stamps(obstacle: DynamicObstacle, stamps: Sequence[float]
                  ) -> list[tuple[FloatArray, list[float]]]:
    """Stamps at which ``obstacle`` stands (about) at the same place share one label."""
    groups: list[tuple[FloatArray, list[float]]] = []
    near = max(obstacle.size_m, 0.3)
    for ts in stamps:
        xy = np.asarray(obstacle.motion.position(np.array([ts]))[0], dtype=float)
        for gxy, times in groups:
            if float(np.hypot(*(gxy - xy))) <= near:
                times.append(ts)
                break
        else:
            groups.append((xy, [ts]))
    return groups


_LABEL_OFFSETS = ((6, 6), (6, -15), (-8, 6), (-8, -15), (14, -4), (-16, -4))
"""Offsets (points) tried, in order, for a moving obstacle's time label."""


def _place_labels(fig: Figure, ax: Axes, labels: Sequence[Annotation],
                  avoid_xy: Sequence[Sequence[float]] = ()) -> int:
    """Place time labels so that none overlaps another; return how many were dropped.

    Each label moves to the first offset where it overlaps no label kept before it nor a
    marker at ``avoid_xy`` (data coordinates: collisions, ...) and stays inside the axes; it
    is dropped when none fits.
    """
    from matplotlib.transforms import Bbox

    fig.canvas.draw()  # final layout (labels are kept out of it) and a renderer
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    box = ax.get_window_extent(renderer)
    pad = 6.0 * fig.dpi / 72.0  # half a marker
    kept: list[Any] = []
    for xy in avoid_xy:
        px, py = ax.transData.transform((float(xy[0]), float(xy[1])))
        kept.append(Bbox.from_extents(px - pad, py - pad, px + pad, py + pad))
    dropped = 0
    for ann in labels:
        placed = False
        for dx, dy in _LABEL_OFFSETS:
            ann.set_position((dx, dy))
            ann.set_horizontalalignment("left" if dx >= 0 else "right")
            bb = ann.get_window_extent(renderer).expanded(1.05, 1.1)
            inside = (bb.x0 >= box.x0 and bb.x1 <= box.x1 and bb.y0 >= box.y0
                      and bb.y1 <= box.y1)
            if inside and not any(bb.overlaps(k) for k in kept):
                kept.append(bb)
                placed = True
                break
        if not placed:
            ann.remove()
            dropped += 1
    return dropped


def _moving_stamps(ax: Axes, world: World, stamps: Sequence[float]) -> list[Annotation]:
    """Moving obstacles at each stamp (more opaque later), with one time label per place."""
    n = max(len(stamps), 1)
    labels: list[Annotation] = []
    for ob in world.dynamic:
        for k, ts in enumerate(stamps):
            xy = ob.motion.position(np.array([ts]))[0]
            ax.add_patch(obstacle_patch(ob, xy, alpha=0.35 + 0.65 * (k + 1) / n))
        for xy, times in _merge_stamps(ob, stamps):
            text = ", ".join(f"{t:g}" for t in times) + " s"
            ann = ax.annotate(text, (float(xy[0]), float(xy[1])), xytext=_LABEL_OFFSETS[0],
                              textcoords="offset points", fontsize=8, color=MOVING_EDGE, zorder=7,
                              bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none",
                                    "alpha": 0.75})
            ann.set_in_layout(False)
            labels.append(ann)
    return labels


def _start_goal(ax: Axes, episodes: Sequence[Episode], goal_xy: tuple[float, float]) -> None:
    if episodes:
        e = episodes[0]
        ax.plot(e.series["x"][0], e.series["y"][0], ls="", marker="o", mfc="white",
                mec="black", ms=8, zorder=6)
    ax.plot(goal_xy[0], goal_xy[1], ls="", marker="*", color="black", ms=13, zorder=6)


def current_subgoal(episode: Episode, i: int) -> FloatArray | None:
    """``(1, 2)``: the key sub-goal the planner headed for at recorded instant ``i``.

    None when not recorded; at the last instant (no cycle ran from it), the last cycle's.
    """
    log = episode.routes
    if log is None or not len(log.current):
        return None
    xy = log.current_subgoal(min(int(i), len(log.current) - 1))
    return None if xy is None else np.asarray([xy], dtype=float)


def route_legend_handles(color: str = "grey", *, current: bool = False, end: bool = False,
                         first: bool = False) -> list[Artist]:
    """Legend entries of the global route as :func:`_global_paths` draws it.

    ``end``: the route drawn is the one held at the end of the run (a static image of the
    whole run), else the one held at the moment shown; ``current``: the sub-goal it headed
    for is filled; ``first``: the first route, replaced during the run, is drawn dashed.
    """
    when = "held at the end" if end else "held at that moment"
    out: list[Artist] = [Line2D([], [], ls=":", color=color, marker="D", ms=4, mfc="white",
                                mec=color, label=f"global route {when} / its key sub-goals")]
    if current:
        out.append(Line2D([], [], ls="", marker="D", ms=7, mfc=color, mec="black",
                          label="key sub-goal headed for"))
    if first:
        out.append(Line2D([], [], ls="--", color=color, alpha=0.45,
                          label="first global route (replaced during the run)"))
    return out


def _plot_route(ax: Axes, path: FloatArray | None, sub: FloatArray | None, color: str,
                **line: Any) -> bool:
    drawn = False
    if path is not None and len(path):
        gp = np.asarray(path)
        ax.plot(gp[:, 0], gp[:, 1], color=color, zorder=3, **line)
        drawn = True
    if sub is not None and len(sub):
        sg = np.asarray(sub)
        ax.plot(sg[:, 0], sg[:, 1], ls="", marker="D", ms=4, mfc="white", mec=color, zorder=3)
        drawn = True
    return drawn


def _global_paths(ax: Axes, episodes: Sequence[Episode], colors: Sequence[str],
                  at_s: float | None = None) -> tuple[bool, bool]:
    """Each run's global route: ``(any drawn, any first route drawn)``.

    ``at_s``: the route each planner held at that moment (``Episode.routes``) with the
    sub-goal it headed for filled. None: a static image of the end: the route held at the
    end, and, dashed and faint, the first route where the run replaced it.
    """
    drawn = first = False
    for e, c in zip(episodes, colors, strict=True):
        if at_s is not None:
            i = index_at(e, at_s)
            gp, sg = e.route_at(i)
            drawn |= _plot_route(ax, gp, sg, c, ls=":", lw=1.2, alpha=0.8)
            cur = current_subgoal(e, i)
            if cur is not None:
                ax.plot(cur[:, 0], cur[:, 1], ls="", marker="D", ms=7, mfc=c, mec="black",
                        zorder=4)
            continue
        drawn |= _plot_route(ax, e.global_path, e.subgoals, c, ls=":", lw=1.2, alpha=0.8)
        log = e.routes
        if log is not None and len(log) > 1:
            first |= _plot_route(ax, log.path(0), None, c, ls="--", lw=1.0, alpha=0.45)
    return drawn, first


def _map_size(world: World, width_in: float) -> tuple[float, float]:
    xmin, xmax, ymin, ymax = world.true.extent
    return width_in, width_in * (ymax - ymin) / max(xmax - xmin, 1e-9)


def _legend_below(fig: Figure, handles: list[Artist], ncols: int) -> None:
    legend_below(fig, handles, ncols)


def _planner_label(e: Episode) -> str:
    return f"{e.planner} ({outcome_label(e.outcome, e.metrics.get('collisions', 0))})"


def plot_trajectories(episodes: Sequence[Episode], world: World, goal_xy: tuple[float, float],
                      *, stamps_s: Sequence[float] | None = None, robot_radius_m: float = 0.3,
                      title: str | None = None, width_in: float = 8.0) -> Figure:
    """All planners' trajectories on one map, with time-stamped moving-obstacle positions.

    Moving obstacles are drawn with their dashed paths and at each of ``stamps_s`` (default:
    four moments up to the longest episode's end), labelled with the time; each robot is marked
    at the same moments (small dots) so one can see where it was when an obstacle was there.

    A static image of the whole run: each planner's global route is the one it held at the
    end (dotted, with its key sub-goals), as the legend says, and where the run replaced its
    first route (a replan or a detour) that first route is drawn too, dashed and faint, so the
    route the planner started with is not mistaken for the one it ended with (the snapshots,
    the GIF and the viewer draw the route held at each moment).

    Args:
        episodes: the runs to draw (one seed, so they share the world).
        world: the world of that seed.
        goal_xy: goal position (m).
        stamps_s: the moments to mark (s).
        robot_radius_m: footprint radius, drawn at each robot's final position (m).
        title: figure title.
        width_in: figure width (inches).
    """
    stamps = list(stamps_s) if stamps_s is not None else snapshot_times(episodes)
    colors = _colors(episodes)
    w, h = _map_size(world, width_in)
    fig = new_figure(w, h + 1.8)
    ax = fig.add_subplot()
    draw_map(ax, world)
    t_end = max([float(e.series["t"][-1]) for e in episodes] + [max(stamps, default=0.0)])
    draw_moving_paths(ax, world, t_end)
    labels = _moving_stamps(ax, world, stamps)
    has_global, has_first = _global_paths(ax, episodes, colors)
    hit = _draw_runs(ax, episodes, colors, robot_radius_m)
    for e, c in zip(episodes, colors, strict=True):
        x, y = e.series["x"], e.series["y"]
        idx = [index_at(e, ts) for ts in stamps if ts <= float(e.series["t"][-1]) + 1e-9]
        ax.plot(x[idx], y[idx], ls="", marker="o", ms=4.5, color=c, mec="white", mew=0.6,
                zorder=6)
    _start_goal(ax, episodes, goal_xy)
    handles = map_legend_handles(world, planners=[(_planner_label(e), c) for e, c in
                                                  zip(episodes, colors, strict=True)],
                                 end_circle=True, collisions=hit)
    handles.append(Line2D([], [], ls="", marker="o", ms=4.5, color="grey",
                          label="robot at the stamped times"))
    if has_global:
        handles += route_legend_handles(end=True, first=has_first)
    _legend_below(fig, handles, ncols=3)
    if title:
        fit_title(fig, title)
    _place_labels(fig, ax, labels, _collision_points(episodes))
    return fig


def plot_snapshots(episodes: Sequence[Episode], world: World, goal_xy: tuple[float, float],
                   *, times_s: Sequence[float] | None = None, robot_radius_m: float = 0.3,
                   title: str | None = None, ncols: int = 2, panel_width_in: float = 5.0
                   ) -> Figure:
    """The paper's (a)-(d) panels: the scene at a few moments, all planners together.

    Each panel shows the trajectories driven so far, each robot's footprint at that moment
    (hollow once its episode has ended), every moving obstacle where it is then, and each
    planner's global route as it held it then (``Episode.routes``) with the key sub-goal it
    headed for filled.
    """
    times = list(times_s) if times_s is not None else snapshot_times(episodes)
    colors = _colors(episodes)
    nrows = max(1, math.ceil(len(times) / ncols))
    ncols = min(ncols, max(len(times), 1))
    w, h = _map_size(world, panel_width_in)
    fig = new_figure(w * ncols, h * nrows + 1.3)
    axes = fig.subplots(nrows, ncols, squeeze=False, sharex=True, sharey=True)
    t_end = max([float(e.series["t"][-1]) for e in episodes] + [max(times, default=0.0)])
    any_hit = any_route = False
    for k, ax in enumerate(axes.flat):
        if k >= len(times):
            ax.set_visible(False)
            continue
        ts = times[k]
        draw_map(ax, world)
        draw_moving_paths(ax, world, t_end)
        for ob in world.dynamic:
            ax.add_patch(obstacle_patch(ob, ob.motion.position(np.array([ts]))[0]))
        routes, _ = _global_paths(ax, episodes, colors, at_s=ts)
        any_route |= routes
        for e, c in zip(episodes, colors, strict=True):
            i = index_at(e, ts)
            x, y, th = e.series["x"][: i + 1], e.series["y"][: i + 1], e.series["theta"][i]
            ended = ts > float(e.series["t"][-1]) + 1e-9
            ax.plot(x, y, color=c, lw=1.8, zorder=5)
            ax.add_patch(Circle((x[-1], y[-1]), robot_radius_m, fc="none" if ended else c,
                                ec=c, lw=1.2, alpha=1.0 if ended else 0.55, zorder=6))
            ax.plot([x[-1], x[-1] + 1.6 * robot_radius_m * math.cos(th)],
                    [y[-1], y[-1] + 1.6 * robot_radius_m * math.sin(th)], color=c, lw=1.2,
                    zorder=6)
            hits = [j for j in collision_indices(e) if j <= i]
            if hits:
                any_hit = True
                ax.plot(e.series["x"][hits], e.series["y"][hits], ls="", marker="x",
                        color=COLLISION_COLOR, ms=8, mew=2.0, zorder=9, path_effects=_HALO)
        _start_goal(ax, episodes, goal_xy)
        ax.set_title(f"({_PANEL_LETTERS[k % 26]}) t = {ts:g} s", fontsize=10)
        if k % ncols:
            ax.set_ylabel("")
        if k // ncols < nrows - 1:
            ax.set_xlabel("")
    handles = map_legend_handles(world, planners=[(_planner_label(e), c) for e, c in
                                                  zip(episodes, colors, strict=True)],
                                 collisions=any_hit)
    handles.append(Line2D([], [], ls="", marker="o", mfc="grey", mec="grey", alpha=0.55, ms=10,
                          label="robot footprint (hollow once its run has ended)"))
    if any_route:
        handles += route_legend_handles(
            current=any(e.routes is not None for e in episodes))
    _legend_below(fig, handles, ncols=min(4, len(handles)))
    if title:
        fit_title(fig, title)
    return fig


def _side_by_side(n: int, rows: int, *, panel_w: float = 4.0, panel_h: float = 2.8,
                  ) -> tuple[Figure, Any]:
    fig = new_figure(panel_w * max(n, 1), panel_h * rows + 0.6)
    axes = fig.subplots(rows, max(n, 1), squeeze=False, sharex=True, sharey="row")
    return fig, axes


def plot_attitude(episodes: Sequence[Episode], *, title: str | None = None) -> Figure:
    """Attitude (heading) angle versus time, one panel per planner (the paper's Figs. 9, 13).

    Everything is in degrees (the curve and the total heading change in the title). The
    heading is unwrapped, so a full turn reads as 360° rather than a jump.
    """
    colors = _colors(episodes)
    fig, axes = _side_by_side(len(episodes), 1)
    for j, (e, c) in enumerate(zip(episodes, colors, strict=True)):
        ax = axes[0, j]
        t = e.series["t"]
        deg = np.degrees(np.unwrap(e.series["theta"]))
        ax.plot(t, deg, color=c, lw=1.6)
        total = math.degrees(float(e.metrics.get("heading_change_rad", float("nan"))))
        ax.set_title(f"{e.planner}\nΣ|Δθ| = {total:.0f}°", fontsize=10)
        ax.set_xlabel("time (s)")
        ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("attitude angle θ (deg)")
    if title:
        fit_title(fig, title)
    return fig


def plot_velocities(episodes: Sequence[Episode], *, title: str | None = None) -> Figure:
    """Linear velocity v and angular velocity ω versus time, one column per planner."""
    colors = _colors(episodes)
    fig, axes = _side_by_side(len(episodes), 2, panel_h=2.4)
    for j, (e, c) in enumerate(zip(episodes, colors, strict=True)):
        t = e.series["t"]
        av, aw = axes[0, j], axes[1, j]
        av.plot(t, e.series["v"], color=c, lw=1.5)
        aw.plot(t, e.series["w"], color=c, lw=1.5)
        av.set_title(f"{e.planner}\nΣ|Δv| = {e.metrics.get('v_variation', math.nan):.2f} m/s, "
                     f"Σ|Δω| = {e.metrics.get('w_variation', math.nan):.2f} rad/s",
                     fontsize=10)
        aw.axhline(0.0, color="grey", lw=0.6)
        aw.set_xlabel("time (s)")
        for ax in (av, aw):
            ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("v (m/s)")
    axes[1, 0].set_ylabel("ω (rad/s)")
    if title:
        fit_title(fig, title)
    return fig


def plot_weights(episode: Episode, *, title: str | None = None) -> Figure:
    """Every recorded weight versus time (one line per critic), and the planner's inputs.

    The inputs (e.g. the fuzzy controller's distances) get a second panel when recorded.
    """
    s = episode.series
    t = s["t"]
    inputs = [k for k in episode.input_names
              if f"input_{k}" in s and np.any(np.isfinite(s[f"input_{k}"]))]
    rows = 2 if inputs else 1
    fig = new_figure(8.0, 2.8 * rows + 0.6)
    axes = fig.subplots(rows, 1, squeeze=False, sharex=True)
    ax = axes[0, 0]
    palette = colormaps["tab10"]
    for i, name in enumerate(episode.weight_names):
        ax.plot(t, s[f"weight_{name}"], color=palette(i % 10), lw=1.6, label=name)
    ax.set_ylabel("weight (-)")
    ax.set_ylim(-0.02, 1.02)
    if episode.weight_names:
        ax.legend(loc="upper right", fontsize=9, ncols=min(len(episode.weight_names), 4))
    ax.grid(alpha=0.3)
    if inputs:
        ax2 = axes[1, 0]
        for i, k in enumerate(inputs):
            ax2.plot(t, s[f"input_{k}"], color=palette((i + 4) % 10), lw=1.4,
                     label=f"{k} input")
        ax2.set_ylabel("input")
        ax2.legend(loc="upper right", fontsize=9, ncols=2)
        ax2.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("time (s)")
    fit_title(fig, title or f"Weights of {episode.planner} (seed {episode.seed})")
    return fig


@dataclass
class SeedPanel:
    """One panel of :func:`plot_seed_grid`: the runs of every planner on one seed.

    Attributes:
        seed: the seed.
        world: that seed's world.
        goal_xy: the goal.
        episodes: the runs that finished.
        errors: planners whose run raised, with the message.
    """

    seed: int
    world: World
    goal_xy: tuple[float, float]
    episodes: Sequence[Episode]
    errors: Mapping[str, str] = field(default_factory=dict)


def plot_seed_grid(panels: Sequence[SeedPanel], *, robot_radius_m: float = 0.3,
                   title: str | None = None, ncols: int | None = None,
                   panel_width_in: float = 3.4) -> Figure:
    """Small multiples: every planner's trajectory on each seed, with its outcome.

    Each panel shows one seed's map, moving obstacles' paths, each run's trajectory, its end
    footprint and its collisions (red ×), and a line per planner with its outcome
    (``"timeout, 1 collision"``) in the planner's colour.
    """
    names: list[str] = []
    for pn in panels:
        for e in pn.episodes:
            if e.planner not in names:
                names.append(e.planner)
        names.extend(p for p in pn.errors if p not in names)
    pal = planner_colors(names)
    n = max(len(panels), 1)
    ncols = ncols or min(4, n)
    nrows = math.ceil(n / ncols)
    world0 = panels[0].world if panels else None
    aspect = 1.0
    if world0 is not None:
        xmin, xmax, ymin, ymax = world0.true.extent
        aspect = (ymax - ymin) / max(xmax - xmin, 1e-9)
    # at least 6.5 in wide, so one or two panels leave room for the title and the legend
    panel_width_in = max(panel_width_in, 6.5 / ncols)
    fig = new_figure(panel_width_in * ncols, panel_width_in * aspect * nrows
                     + 0.35 * nrows + 1.2)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    any_hit = False
    for k, ax in enumerate(axes.flat):
        if k >= len(panels):
            ax.set_visible(False)
            continue
        pn = panels[k]
        draw_map(ax, pn.world)
        t_end = max([float(e.series["t"][-1]) for e in pn.episodes] + [1.0])
        draw_moving_paths(ax, pn.world, t_end)
        colors = [pal[e.planner] for e in pn.episodes]
        any_hit |= _draw_runs(ax, pn.episodes, colors, robot_radius_m, lw=1.4)
        _start_goal(ax, pn.episodes, pn.goal_xy)
        lines = [(e.planner, outcome_label(e.outcome, e.metrics.get("collisions", 0)))
                 for e in pn.episodes] + [(p, "error") for p in pn.errors]
        for j, (p, text) in enumerate(lines):
            ax.annotate(f"{p}: {text}", (0.02, 0.98), xycoords="axes fraction",
                        xytext=(0, -10 * j), textcoords="offset points", va="top",
                        fontsize=7, color=pal.get(p, "black"), zorder=10,
                        bbox={"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none",
                              "alpha": 0.8})
        ax.set_title(f"seed {pn.seed}", fontsize=9)
        ax.tick_params(labelsize=7)
        if k % ncols:
            ax.set_ylabel("")
        if k // ncols < nrows - 1:
            ax.set_xlabel("")
    handles: list[Artist] = [Line2D([], [], color=pal[p], lw=2.0, label=p) for p in names]
    handles.append(Line2D([], [], ls="", marker="o", mfc="none", mec="dimgrey", mew=1.2, ms=9,
                          label="footprint where the run ended"))
    if any_hit:
        handles.append(Line2D([], [], ls="", marker="x", color=COLLISION_COLOR, ms=8, mew=2.0,
                              path_effects=_HALO, label="collision"))
    _legend_below(fig, handles, ncols=min(5, len(handles)))
    if title:
        fit_title(fig, title)
    return fig


def plot_episode(episode: Episode, world: World, goal_xy: tuple[float, float], *,
                 robot_radius_m: float = 0.3, title: str | None = None) -> Figure:
    """One run on one figure: the map with the trajectory, and v, ω, θ versus time.

    The map shows the moving obstacles at four moments (labelled), the global route held at
    the end and its key sub-goals when the planner has them (and, dashed, its first route when
    it replaced it), the end footprint and the collisions (red ×); the
    right column the linear velocity, angular velocity and attitude (degrees).
    """
    color = planner_color(episode.planner)
    xmin, xmax, ymin, ymax = world.true.extent
    aspect = (ymax - ymin) / max(xmax - xmin, 1e-9)
    fig = new_figure(12.0, max(5.5, 6.0 * aspect + 1.6))
    left, right = fig.subfigures(1, 2, width_ratios=[1.25, 1.0], squeeze=False)[0]
    ax = left.add_subplot()
    draw_map(ax, world)
    t = episode.series["t"]
    stamps = snapshot_times([episode])
    draw_moving_paths(ax, world, float(t[-1]))
    labels = _moving_stamps(ax, world, stamps)
    has_global, has_first = _global_paths(ax, [episode], [color])
    hit = _draw_runs(ax, [episode], [color], robot_radius_m)
    _start_goal(ax, [episode], goal_xy)
    handles = map_legend_handles(world, planners=[(_planner_label(episode), color)],
                                 end_circle=True, collisions=hit)
    if has_global:
        handles += route_legend_handles(color, end=True, first=has_first)
    legend_below(left, handles, 2, fontsize=8)
    axes = right.subplots(3, 1, sharex=True)
    s = episode.series
    axes[0].plot(t, s["v"], color=color, lw=1.5)
    axes[0].set_ylabel("v (m/s)")
    axes[1].plot(t, s["w"], color=color, lw=1.5)
    axes[1].axhline(0.0, color="grey", lw=0.6)
    axes[1].set_ylabel("ω (rad/s)")
    axes[2].plot(t, np.degrees(np.unwrap(s["theta"])), color=color, lw=1.5)
    axes[2].set_ylabel("attitude θ (deg)")
    axes[2].set_xlabel("time (s)")
    for a in axes:
        a.grid(alpha=0.3)
        for j in collision_indices(episode):
            a.axvline(float(t[j]), color=COLLISION_COLOR, lw=0.8, alpha=0.6)
    fit_title(fig, title or f"{episode.scenario} / {episode.planner} / seed {episode.seed}: "
                 f"{outcome_label(episode.outcome, episode.metrics.get('collisions', 0))}")
    _place_labels(fig, ax, labels, _collision_points([episode]))
    return fig
