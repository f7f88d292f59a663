"""``fuzzydwa plan``: run the global A* planner on a map.

Two modes:

* ``fuzzydwa plan MAP --scen FILE [--limit N] [--json]`` checks A* against a Moving AI ``.scen``
  file (optimal lengths in cells) and reports found versus optimal length per query, the largest
  error and the query rate. Exits with code 1 when a query is unsolved or off by more than
  ``--tol``.
* ``fuzzydwa plan MAP --start X,Y --goal X,Y [--inflate M] [--plot FILE] [--json]`` plans one
  path in world coordinates (metres, y up) on any supported map and prints its status, length and
  key sub-goals; ``--plot`` draws it.

Input problems raise :class:`~fuzzydwa.errors.FuzzyDWAError` subclasses, which the CLI group
prints as one line with exit code 2.
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path
from typing import Any

import click
import numpy as np
from numpy.typing import NDArray
from rich.console import Console
from rich.table import Table

from fuzzydwa.commands.options import examples
from fuzzydwa.errors import ConfigError, ScenarioError
from fuzzydwa.planning.route.astar import (
    PathStatus,
    SearchWorkspace,
    WorldPath,
    astar_cells,
    plan_path,
)
from fuzzydwa.planning.route.subgoals import key_subgoals
from fuzzydwa.world.grid import (
    MovingAIQuery,
    OccupancyGrid,
    load_map,
    load_movingai_scen,
    load_ros_yaml,
)

__all__ = ["plan_command", "parse_xy", "run_scenarios", "plot_plan"]


def parse_xy(text: str, option: str) -> tuple[float, float]:
    """Parse ``"X,Y"`` into two finite floats.

    Raises:
        ScenarioError: when ``text`` is not two comma-separated finite numbers.
    """
    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        x, y = float(parts[0]), float(parts[1])
    except ValueError:
        raise ScenarioError(f"expected two numbers like 1.5,2.0, got '{text}'", option) from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ScenarioError(f"coordinates must be finite, got '{text}'", option)
    return (x, y)


def _blocked(map_path: Path, grid: OccupancyGrid, xy: tuple[float, float], inflate_m: float
             ) -> str:
    """Why A* refused ``xy``: an obstacle, unknown space of a ROS map, or the inflation."""
    if bool(grid.is_occupied_at(xy)):
        if map_path.suffix.lower() in (".yaml", ".yml") and \
                not bool(load_ros_yaml(map_path, unknown_is_occupied=False).is_occupied_at(xy)):
            return ("is in unknown space (the map's cells that are neither free nor occupied, "
                    "which count as obstacles)")
        return "is in an obstacle"
    return f"is within {inflate_m:g} m of an obstacle or unknown space (--inflate)"


def _warm_up() -> None:
    """Compile (or load from cache) the A* kernel so timings exclude it."""
    astar_cells(np.zeros((1, 2), dtype=bool), (0, 0), (1, 0))


def run_scenarios(grid: OccupancyGrid, queries: list[MovingAIQuery], *,
                  tol: float = 1e-3) -> dict[str, Any]:
    """Run Moving AI queries on ``grid`` and compare with their optimal lengths.

    Query coordinates are the file's ``(x, y)`` with y down; cell ``(x, H - 1 - y)`` of the grid.

    Returns:
        A JSON-ready summary: ``queries``, ``solved``, ``failed``, ``mismatches``,
        ``max_abs_error`` (over solved queries; ``None`` if none), ``tol``, ``total_s``,
        ``queries_per_s`` and ``results`` (per query: ``index``, ``bucket``, ``start``, ``goal``,
        ``optimal``, ``found`` (``None`` if unsolved), ``error``, ``status``, ``expanded``).
    """
    _warm_up()
    h = grid.shape[0]
    occ = grid.occupied
    workspace = SearchWorkspace()  # one set of work arrays for every query of the map
    results: list[dict[str, Any]] = []
    total = 0.0
    for i, q in enumerate(queries):
        s = (q.start[0], h - 1 - q.start[1])
        g = (q.goal[0], h - 1 - q.goal[1])
        t0 = time.perf_counter()
        res = astar_cells(occ, s, g, workspace=workspace)
        total += time.perf_counter() - t0
        found = res.length_cells if res.found else None
        err = abs(res.length_cells - q.optimal_length) if res.found else None
        results.append({
            "index": i, "bucket": q.bucket, "start": list(q.start), "goal": list(q.goal),
            "optimal": q.optimal_length, "found": found, "error": err,
            "status": res.status.value, "expanded": res.expanded,
        })
    errors = [r["error"] for r in results if r["error"] is not None]
    failed = sum(1 for r in results if r["found"] is None)
    mismatches = failed + sum(1 for e in errors if e > tol)
    return {
        "map": grid.source,
        "queries": len(results),
        "solved": len(results) - failed,
        "failed": failed,
        "mismatches": mismatches,
        "max_abs_error": max(errors) if errors else None,
        "tol": tol,
        "total_s": total,
        "queries_per_s": len(results) / total if total > 0 else None,
        "results": results,
    }


def _check_scen(map_path: Path, grid: OccupancyGrid, scen_path: Path,
                queries: list[MovingAIQuery]) -> None:
    if not queries:
        raise ScenarioError("scenario file has no queries", str(scen_path))
    names = {Path(q.map_name.replace("\\", "/")).name for q in queries}
    if names != {map_path.name}:
        other = ", ".join(sorted(names - {map_path.name})) or "?"
        raise ScenarioError(f"scenario is for map '{other}', not '{map_path.name}'",
                            str(scen_path))
    h, w = grid.shape
    sizes = {(q.width, q.height) for q in queries}
    if sizes != {(w, h)}:
        raise ScenarioError(f"scenario map size {sorted(sizes)} does not match the map's "
                            f"{w}x{h}", str(scen_path))


def _console() -> Console:
    """A console that prints text as is (no markup, so ``[m]`` or paths with brackets survive)."""
    return Console(markup=False, highlight=False)


def _fmt(v: float | None, digits: int = 6) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def _print_scen(console: Console, summary: dict[str, Any]) -> None:
    table = Table(title=f"A* on {summary['map']}")
    for col in ("#", "bucket", "start", "goal", "optimal", "found", "error", "status"):
        table.add_column(col, justify="left" if col == "status" else "right")
    for r in summary["results"]:
        table.add_row(str(r["index"]), str(r["bucket"]), f"{r['start'][0]},{r['start'][1]}",
                      f"{r['goal'][0]},{r['goal'][1]}", _fmt(r["optimal"]), _fmt(r["found"]),
                      "-" if r["error"] is None else f"{r['error']:.1e}", r["status"])
    console.print(table)
    qps = summary["queries_per_s"]
    console.print(
        f"queries: {summary['queries']}  solved: {summary['solved']}  "
        f"failed: {summary['failed']}  mismatches (> {summary['tol']:g}): "
        f"{summary['mismatches']}  max |error|: "
        f"{'-' if summary['max_abs_error'] is None else format(summary['max_abs_error'], '.2e')}"
        f"  queries/s: {'-' if qps is None else format(qps, '.1f')}"
        f"  total: {summary['total_s'] * 1e3:.1f} ms")


def plot_plan(grid: OccupancyGrid, path: WorldPath, subgoals: NDArray[np.float64],
              out: Path, *, inflate_m: float = 0.0) -> None:
    """Draw the map, the inflation band, the path and its key sub-goals to an image file.

    Uses the Agg canvas directly (no pyplot state, no backend switch). Axes are in metres with
    equal aspect.

    Raises:
        ConfigError: when the file cannot be written.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch

    fig = Figure(figsize=(8.5, 7.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    ax.imshow(grid.occupied, origin="lower", extent=grid.extent, cmap="Greys", vmin=0, vmax=1.4,
              interpolation="nearest")
    handles: list[Any] = [Patch(facecolor="0.3", label="obstacle")]
    band = grid.inflated(inflate_m).occupied & ~grid.occupied if inflate_m > 0 else None
    if band is not None and band.any():
        ax.imshow(np.ma.masked_where(~band, band.astype(float)), origin="lower",
                  extent=grid.extent, cmap="Oranges", vmin=0, vmax=2.5, alpha=0.6,
                  interpolation="nearest")
        handles.append(Patch(facecolor="#fdae6b", label=f"inflation {inflate_m:g} m"))
    pts = path.points
    (line,) = ax.plot(pts[:, 0], pts[:, 1], "-", color="tab:blue", lw=1.5,
                      label=f"A* path ({path.length_m:.2f} m)")
    keys = ax.scatter(subgoals[:, 0], subgoals[:, 1], s=36, marker="o", facecolor="none",
                      edgecolor="tab:red", lw=1.5, zorder=3,
                      label=f"key sub-goals ({len(subgoals)})")
    (st,) = ax.plot(*pts[0], "s", color="tab:green", ms=9, label="start", zorder=4)
    (gl,) = ax.plot(*pts[-1], "*", color="tab:purple", ms=13, label="goal", zorder=4)
    handles += [line, keys, st, gl]
    ax.set_aspect("equal")
    xmin, xmax, ymin, ymax = grid.extent
    ax.set_xlim(xmin, xmax)
    ax.set_ylim(ymin, ymax)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(Path(grid.source).name)
    # outside the axes, so it never hides the start, the goal or the path
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize="small",
              borderaxespad=0.0)
    try:
        fig.savefig(out, dpi=120, bbox_inches="tight")
    except (OSError, ValueError) as exc:
        raise ConfigError(f"cannot write plot: {exc}", str(out)) from exc


@click.command("plan", short_help="Global A* on a map: one path, or a Moving AI .scen check.",
               epilog=examples(
                   "fuzzydwa plan ../shared/data/ros_maps/turtlebot3_world/map.yaml "
                   "--start -2,-0.5 --goal 1.8,0.5 --plot path.png",
                   "fuzzydwa plan ../shared/data/movingai/maps/arena.map "
                   "--scen ../shared/data/movingai/scen/arena.map.scen --limit 100"))
@click.argument("map_path", metavar="MAP")
@click.option("--scen", "scen_path", default=None, metavar="FILE",
              help="Moving AI .scen file: check A* against its optimal lengths.")
@click.option("--limit", type=int, default=None, metavar="N",
              help="With --scen: run only the first N queries.")
@click.option("--tol", type=float, default=1e-3, show_default=True,
              help="With --scen: largest accepted |found - optimal|.")
@click.option("--start", "start_text", default=None, metavar="X,Y",
              help="Start position in metres (world frame, y up).")
@click.option("--goal", "goal_text", default=None, metavar="X,Y",
              help="Goal position in metres (world frame, y up).")
@click.option("--inflate", "inflate_m", type=float, default=0.0, show_default=True,
              metavar="M", help="Inflate obstacles by this radius (m) before planning.")
@click.option("--plot", "plot_path", default=None, metavar="FILE",
              help="Draw map, path and key sub-goals to this image file.")
@click.option("--resolution", "resolution_m", type=float, default=1.0, show_default=True,
              help="Cell size (m) for maps that carry none (.npy, images).")
@click.option("--origin", "origin_text", default="0,0", show_default=True, metavar="X,Y",
              help="Lower-left corner (m) for maps that carry none (.npy, images).")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object on stdout.")
def plan_command(map_path: str, scen_path: str | None, limit: int | None, tol: float,
                 start_text: str | None, goal_text: str | None, inflate_m: float,
                 plot_path: str | None, resolution_m: float, origin_text: str,
                 as_json: bool) -> None:
    """Plan global A* paths on MAP (.map, ROS .yaml, .npy or image).

    With --scen, check A* against Moving AI optimal lengths (exit 1 on a mismatch). With --start
    and --goal, plan one path in metres and show its key sub-goals.
    """
    if scen_path is not None and (start_text is not None or goal_text is not None):
        raise ScenarioError("use either --scen or --start/--goal, not both", "plan")
    if not (math.isfinite(resolution_m) and resolution_m > 0):
        raise ConfigError(f"must be a positive number, got {resolution_m}", "--resolution")
    origin = parse_xy(origin_text, "--origin")
    mpath = Path(map_path)
    if scen_path is not None:
        if plot_path is not None or inflate_m != 0.0:
            raise ScenarioError("--plot and --inflate apply to --start/--goal planning only",
                                "plan")
        if limit is not None and limit < 1:
            raise ScenarioError(f"must be at least 1, got {limit}", "--limit")
        if not (math.isfinite(tol) and tol >= 0):
            raise ConfigError(f"must be a number >= 0, got {tol}", "--tol")
        grid = load_map(mpath, resolution_m=resolution_m, origin_xy_m=origin)
        spath = Path(scen_path)
        queries = load_movingai_scen(spath)
        _check_scen(mpath, grid, spath, queries)
        if limit is not None:
            queries = queries[:limit]
        summary = run_scenarios(grid, queries, tol=tol)
        if as_json:
            click.echo(json.dumps(summary))
        else:
            _print_scen(_console(), summary)
        if summary["mismatches"]:
            raise click.exceptions.Exit(1)
        return

    if start_text is None or goal_text is None:
        raise ScenarioError("give --scen FILE, or both --start X,Y and --goal X,Y", "plan")
    if limit is not None:
        raise ScenarioError("--limit applies to --scen only", "plan")
    start = parse_xy(start_text, "--start")
    goal = parse_xy(goal_text, "--goal")
    if not (math.isfinite(inflate_m) and inflate_m >= 0):
        raise ConfigError(f"must be a number >= 0, got {inflate_m}", "--inflate")
    grid = load_map(mpath, resolution_m=resolution_m, origin_xy_m=origin)
    _warm_up()
    t0 = time.perf_counter()
    path = plan_path(grid, start, goal, inflate_m=inflate_m)
    plan_ms = (time.perf_counter() - t0) * 1e3
    if not path.found:
        what = {
            PathStatus.START_BLOCKED: f"start {start} {_blocked(mpath, grid, start, inflate_m)}",
            PathStatus.GOAL_BLOCKED: f"goal {goal} {_blocked(mpath, grid, goal, inflate_m)}",
            PathStatus.OUT_OF_BOUNDS: f"start {start} or goal {goal} is outside the map "
                                      f"(x {grid.extent[0]:g}..{grid.extent[1]:g}, "
                                      f"y {grid.extent[2]:g}..{grid.extent[3]:g})",
            PathStatus.NO_PATH: f"no path from {start} to {goal}"
                                + (f" with inflation {inflate_m:g} m" if inflate_m else ""),
        }[path.status]
        raise ScenarioError(what, str(mpath))
    subgoals = key_subgoals(path.points, grid, inflate_m=inflate_m)
    if plot_path is not None:
        plot_plan(grid, path, subgoals, Path(plot_path), inflate_m=inflate_m)
    if as_json:
        click.echo(json.dumps({
            "map": grid.source, "status": path.status.value, "start": list(start),
            "goal": list(goal), "inflate_m": inflate_m, "length_m": path.length_m,
            "cells": len(path.cells), "expanded": path.expanded, "plan_ms": plan_ms,
            "subgoals": subgoals.tolist(), "path": path.points.tolist(),
        }))
        return
    console = _console()
    console.print(f"map: {grid.source} ({grid.shape[1]}x{grid.shape[0]} cells, "
                  f"{grid.resolution_m:g} m)")
    console.print(f"status: {path.status.value}  length: {path.length_m:.3f} m  "
                  f"cells: {len(path.cells)}  expanded: {path.expanded}  "
                  f"time: {plan_ms:.2f} ms")
    table = Table(title=f"key sub-goals ({len(subgoals)})")
    table.add_column("#", justify="right")
    table.add_column("x [m]", justify="right")
    table.add_column("y [m]", justify="right")
    for i, (x, y) in enumerate(subgoals):
        table.add_row(str(i), f"{x:.3f}", f"{y:.3f}")
    console.print(table)
    if plot_path is not None:
        console.print(f"plot: {plot_path}")
