"""``fuzzydwa irsim``: fuzzydwa's planners and IR-SIM's own behaviours on IR-SIM worlds."""

from __future__ import annotations

from pathlib import Path

import click

from fuzzydwa.commands.options import examples

__all__ = ["irsim_command"]


@click.command("irsim", short_help="Run behaviours in IR-SIM worlds; IR-SIM's outcomes.",
               epilog=examples("fuzzydwa irsim examples/irsim/static.yaml --seeds 5",
                               "fuzzydwa irsim examples/irsim/rvo.yaml --behaviours fuzzy_dwa,rvo",
                               "fuzzydwa irsim examples/irsim/rvo.yaml --simulator fuzzydwa "
                               "--behaviours fuzzy_dwa,dwa"))
@click.argument("worlds", nargs=-1, required=True,
                type=click.Path(dir_okay=False, path_type=Path))
@click.option("--seeds", type=click.IntRange(min=1), default=20, show_default=True,
              help="Seeds 0..N-1 per world and behaviour (IR-SIM's random placements).")
@click.option("--behaviours", default="fuzzy_dwa,astar_dwa,dwa,dash,rvo", show_default=True,
              help="Comma-separated: fuzzydwa's (fuzzy_dwa, astar_dwa, dwa) and IR-SIM's own.")
@click.option("--max-steps", type=click.IntRange(min=1), default=1000, show_default=True,
              help="Steps before an episode is a timeout.")
@click.option("--simulator", type=click.Choice(["irsim", "fuzzydwa"]), default="irsim",
              show_default=True,
              help="irsim: IR-SIM runs the world; fuzzydwa: fuzzydwa's simulator runs the same "
                   "layout (IR-SIM's placement for each seed, moving obstacles as ORCA people; "
                   "fuzzydwa's behaviours only), with IR-SIM's outcome rule.")
def irsim_command(worlds: tuple[Path, ...], seeds: int, behaviours: str,
                  max_steps: int, simulator: str) -> None:
    """Run behaviours through IR-SIM WORLDS and print IR-SIM's outcomes over seeds."""
    from rich.console import Console
    from rich.table import Table

    from fuzzydwa.irsim import run_ours, run_world

    run = run_world if simulator == "irsim" else run_ours
    names = [b.strip() for b in behaviours.split(",") if b.strip()]
    where = "IR-SIM" if simulator == "irsim" else "fuzzydwa's simulator on IR-SIM's layouts"
    table = Table(title=f"{where}: outcomes over {seeds} seeds")
    for col in ("world", "behaviour", "arrived", "collision", "timeout", "mean steps arrived"):
        table.add_column(col, justify="left" if col in ("world", "behaviour") else "right")
    for world in worlds:
        for name in names:
            counts = {"arrived": 0, "collision": 0, "timeout": 0}
            steps = []
            for seed in range(seeds):
                outcome, n = run(str(world), name, seed, max_steps)
                counts[outcome] += 1
                if outcome == "arrived":
                    steps.append(n)
            mean = f"{sum(steps) / len(steps):.1f}" if steps else "-"
            table.add_row(world.stem, name, str(counts["arrived"]), str(counts["collision"]),
                          str(counts["timeout"]), mean)
    Console().print(table)
