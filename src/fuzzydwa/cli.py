"""The ``fuzzydwa`` command line.

Every user-input problem (a malformed scenario, a start inside an obstacle, an unknown planner,
a missing map file, ...) is a :class:`~fuzzydwa.errors.FuzzyDWAError`; the group prints it as one
line ``error: WHERE: WHAT`` on stderr and exits with code 2, without a traceback.
"""

from __future__ import annotations

import json
import logging
import shlex
import sys
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

import click
from rich.console import Console
from rich.table import Table

from fuzzydwa.commands.options import REALISM_HELP, HelpCommand, examples, robot_help
from fuzzydwa.config import RobotConfig, robot_preset
from fuzzydwa.errors import FuzzyDWAError, PlannerError
from fuzzydwa.sim.episode import METRIC_KEYS

__all__ = ["main", "cli", "parse_weights", "robot_option", "recovery_option", "controller_option",
           "NO_RECOVERY"]

EXIT_USAGE = 2


EXIT_INTERRUPTED = 130
"""Exit status after Ctrl-C (128 + SIGINT, what a shell reports for a killed command)."""


class _Group(click.Group):
    """A click group that turns fuzzydwa errors into one line and exit code 2.

    Ctrl-C ends a command with one line and exit status 130; a command that can go on where it
    stopped (one with a ``--resume`` option) names the command line that does.
    """

    def parse_args(self, ctx: click.Context, args: list[str]) -> list[str]:
        """Keep the command line (for the ``--resume`` hint after Ctrl-C)."""
        ctx.meta["fuzzydwa.args"] = list(args)
        return super().parse_args(ctx, args)

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt:
            click.echo(f"\ninterrupted{self._resume_hint(ctx)}", err=True)
            ctx.exit(EXIT_INTERRUPTED)
        except FuzzyDWAError as exc:
            click.echo(f"error: {exc}", err=True)
            ctx.exit(EXIT_USAGE)
        except OSError as exc:
            where = f"{exc.filename}: " if getattr(exc, "filename", None) else ""
            click.echo(f"error: {where}{exc.strerror or exc}", err=True)
            ctx.exit(EXIT_USAGE)

    def _resume_hint(self, ctx: click.Context) -> str:
        """``"; to go on where it stopped: fuzzydwa bench ... --resume"``, or ``""``."""
        args = list(ctx.meta.get("fuzzydwa.args", []))
        name = ctx.invoked_subcommand
        cmd = self.get_command(ctx, name) if name else None
        if cmd is None or not any("--resume" in p.opts for p in cmd.params):
            return ""
        if "--resume" not in args:
            args.append("--resume")
        return f"; to go on where it stopped: {shlex.join(['fuzzydwa', *args])}"


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]},
             epilog=examples("fuzzydwa scenarios",
                             "fuzzydwa run trap-c --planner fuzzy-dwa --plot trap.png",
                             "fuzzydwa new world my_world.yaml --from trap-c",
                             "fuzzydwa compare paper-one-way --seeds 5 --out out/one-way",
                             "fuzzydwa COMMAND --help     # each command's options and examples"))
@click.version_option(package_name="fuzzydwa")
@click.option("-v", "--verbose", is_flag=True, help="Log diagnostics to stderr.")
def cli(verbose: bool) -> None:
    """Fuzzy Dynamic Window Approach local planning among moving obstacles."""
    logging.basicConfig(level=logging.INFO if verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")


def parse_weights(text: str | None) -> tuple[float, float, float] | None:
    """``"a,b,g"`` -> three floats (validated by the planner)."""
    if text is None:
        return None
    try:
        parts = tuple(float(p) for p in text.split(","))
    except ValueError:
        raise PlannerError(f"--weights must be three numbers like 0.8,0.1,0.1, got '{text}'",
                           "--weights") from None
    if len(parts) != 3:
        raise PlannerError(f"--weights needs three numbers (alpha,beta,gamma), got '{text}'",
                           "--weights")
    return (parts[0], parts[1], parts[2])


NO_RECOVERY: Mapping[str, Mapping[str, Any]] = MappingProxyType(
    {"recovery": MappingProxyType({"enabled": False})})
"""The planner override ``--no-recovery`` passes to every planner."""



def realism_option(value: str | None) -> str | dict[str, Any] | None:
    """The realism setting of ``--realism VALUE`` (None without it), validated.

    Raises:
        ConfigError: an unknown preset or key, a bad value or malformed YAML.
    """
    if value is None:
        return None
    from fuzzydwa.errors import ConfigError
    from fuzzydwa.sim.realism import realism_config

    text = value.strip()
    data: Any = text
    if text.startswith("{"):
        import yaml

        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            first = str(exc).splitlines()[0]
            raise ConfigError(f"invalid YAML mapping: {first}", "--realism") from None
    realism_config(data, "--realism")
    return data


def robot_option(name: str | None) -> RobotConfig | None:
    """The :class:`~fuzzydwa.config.RobotConfig` of ``--robot NAME`` (None without it).

    Raises:
        ConfigError: an unknown preset name, with a suggestion.
    """
    return None if name is None else robot_preset(name, "--robot")


def recovery_option(no_recovery: bool, no_compensation: bool = False) -> dict[str, Any]:
    """Planner overrides of ``--no-recovery`` and ``--no-compensation`` (empty without them)."""
    out: dict[str, Any] = {k: dict(v) for k, v in NO_RECOVERY.items()} if no_recovery else {}
    if no_compensation:
        out["compensation"] = False
    return out


def controller_option(path: Path | None) -> dict[str, Any]:
    """Planner overrides of ``--controller FILE`` (empty without it).

    Raises:
        ConfigError: the file is missing or not a valid controller (one line, naming it).
    """
    if path is None:
        return {}
    from fuzzydwa.planning.presets.fuzzy_dwa import load_controller

    load_controller(path)  # fail here, once, with the file's name rather than per run
    return {"controller": str(path)}


def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.3f}"
    return str(v)


@cli.command("run", cls=HelpCommand,
             short_help="Simulate one episode: a bundled scenario, a file or a reference.",
             epilog=examples(
                 "fuzzydwa run trap-c --planner fuzzy-dwa --out out/trap",
                 "fuzzydwa run trap-c --planner dwa --plot trap.png   # map, trajectory, v, ω",
                 "fuzzydwa run my_world.yaml --seed 3                 # fuzzydwa new world ...",
                 "fuzzydwa run barn:../shared/data/barn/world_000.npy --robot jackal",
                 "fuzzydwa run 'random:3?size_m=8,8&dynamic=2' --realism typical"))
@click.argument("scenario")
@click.option("--planner", "planner_name", default=None,
              help="Planner name (default: the scenario's). See `fuzzydwa planners`.")
@click.option("--seed", type=int, default=None, help="Seed (default: the scenario's).")
@click.option("--weights", default=None, metavar="A,B,G",
              help="Fixed weights alpha,beta,gamma for dwa and astar-dwa.")
@click.option("--robot", "robot_name", default=None, metavar="NAME", help=robot_help())
@click.option("--realism", "realism", default=None, metavar="PRESET", help=REALISM_HELP)
@click.option("--no-recovery", is_flag=True,
              help="Run the bare planner, without the stuck-detection and recovery layer.")
@click.option("--no-compensation", is_flag=True,
              help="Without the compensation layer (pose and obstacle filters, latency "
                   "compensation, watchdog): the planner reads the observation as it is.")
@click.option("--controller", "controller", default=None, metavar="FILE",
              type=click.Path(dir_okay=False, path_type=Path),
              help="Fuzzy controller YAML for fuzzy-dwa (e.g. the best.yaml of `fuzzydwa tune`).")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path),
              default=None, help="Write DIR/run.json (metrics and time series).")
@click.option("--mcap", "mcap_path", type=click.Path(dir_okay=False, path_type=Path),
              default=None, metavar="FILE",
              help="Write the episode as MCAP for Foxglove (needs the [mcap] extra).")
@click.option("--plot", "plot_path", type=click.Path(dir_okay=False, path_type=Path),
              default=None, metavar="FILE.png",
              help="Write the episode figure (map with the trajectory, collisions and moving "
                   "obstacles; v, ω and θ over time) as PNG.")
def run_command(scenario: str, planner_name: str | None, seed: int | None,
                weights: str | None, robot_name: str | None, no_recovery: bool,
                controller: Path | None, out_dir: Path | None,
                mcap_path: Path | None = None, plot_path: Path | None = None,
                realism: str | None = None, no_compensation: bool = False) -> None:
    """Simulate one episode of SCENARIO and print its metrics.

    SCENARIO is a bundled name (`fuzzydwa scenarios`), a scenario YAML file (`fuzzydwa new
    world` writes one) or a reference of any source kind: REFERENCE_KINDS, with the keys of
    that kind's campaign entry as options after '?' (random:0?size_m=8,8&dynamic=2).
    """
    from fuzzydwa.study.run import run_episode

    if mcap_path is not None:
        from fuzzydwa.export.mcap import require_mcap

        require_mcap()  # before the run, not after it

    w = parse_weights(weights)
    robot = robot_option(robot_name)
    real = realism_option(realism)
    params = recovery_option(no_recovery, no_compensation)
    params.update(controller_option(controller))
    source: Any = scenario
    if plot_path is not None or real is not None:  # load once: the figure needs the world
        from fuzzydwa.scenario.build import load_scenario, with_realism, with_robot

        source = with_realism(with_robot(load_scenario(scenario), robot), real)
        robot = None
    episode = run_episode(source, planner_name, seed, weights=w, params=params, robot=robot)
    table = Table(title=f"{episode.scenario} / {episode.planner} / seed {episode.seed}")
    table.add_column("metric")
    table.add_column("value", justify="right")
    table.add_row("outcome", episode.outcome)
    for k in METRIC_KEYS:
        table.add_row(k, _fmt(episode.metrics[k]))
    for k, v in episode.metrics.items():  # source-specific extras (e.g. the BARN score)
        if k not in METRIC_KEYS:
            table.add_row(k, _fmt(v))
    Console().print(table)
    if out_dir is not None:
        out_dir.mkdir(parents=True, exist_ok=True)
        path = out_dir / "run.json"
        path.write_text(json.dumps(episode.to_dict(), allow_nan=False))
        click.echo(f"wrote {path}")
    if mcap_path is not None:
        from fuzzydwa.export.mcap import write_scenario_episode

        write_scenario_episode(mcap_path, source, episode, robot=robot)
        click.echo(f"wrote {mcap_path}")
    if plot_path is not None:
        from fuzzydwa.sim.simulator import replay_crowd
        from fuzzydwa.viz.plots import plot_episode, save_png

        setup = source.setup(episode.seed)
        replay_crowd(setup, episode)  # people who react walk as they did in the run
        save_png(plot_episode(episode, setup.world, setup.goal_xy,
                              robot_radius_m=setup.robot.radius_m), plot_path)
        click.echo(f"wrote {plot_path}")


@cli.command("scenarios", epilog=examples("fuzzydwa scenarios",
                                          "fuzzydwa new world my_world.yaml --from trap-c"))
def scenarios_command() -> None:
    """List the bundled scenarios."""
    from fuzzydwa.scenario import bundled_scenarios

    table = Table(title="bundled scenarios")
    table.add_column("name")
    table.add_column("description")
    for name, desc in bundled_scenarios():
        table.add_row(name, desc)
    Console().print(table)


@cli.command("planners", short_help="List the planners, or one planner's settings.",
             epilog=examples("fuzzydwa planners",
                              "fuzzydwa planners --params fuzzy-dwa",
                              "fuzzydwa run trap-c --planner astar-dwa"))
@click.option("--params", "params_of", default=None, metavar="PLANNER",
              help="List PLANNER's keys: default, unit, range, provenance (paper, reading or "
                   "addition) and the paper preset's value, with their sources.")
def planners_command(params_of: str | None) -> None:
    """List the registered planners, or one planner's settings with --params."""
    from fuzzydwa.planning import planner_names

    if params_of is None:
        for name in planner_names():
            click.echo(name)
        return
    from fuzzydwa.planning.presets.factory import planner_rows
    from fuzzydwa.planning.presets.settings import PRESETS

    rows = planner_rows(params_of)  # an unknown name: the group's one-line error
    console = Console()
    table = Table(title=f"{params_of}: settings (docs/design.md, Settings)")
    for col in ("key", "default", "unit", "range", "provenance", "paper preset"):
        table.add_column(col, overflow="fold")
    for r in rows:
        table.add_row(r["key"], r["default"], r["unit"], r["range"], r["provenance"],
                      r["paper"])
    console.print(table)
    for r in rows:  # the sources, too long for a column
        console.print(f"[bold]{r['key']}[/bold] ({r['provenance']}): {r['source']}",
                      highlight=False)
    if params_of in PRESETS:
        console.print(f"[bold]{params_of}[/bold]: {PRESETS[params_of].source}", highlight=False)


def _register_optional() -> None:
    """Attach commands that live in their own modules."""
    import importlib

    for module, attr in (("fuzzydwa.commands.plan", "plan_command"),
                         ("fuzzydwa.commands.compare", "compare_command"),
                         ("fuzzydwa.commands.bench", "bench_command"),
                         ("fuzzydwa.commands.bench", "report_command"),
                         ("fuzzydwa.commands.tune", "tune_command"),
                         ("fuzzydwa.commands.new", "new_group"),
                         ("fuzzydwa.commands.schema", "schema_command"),
                         ("fuzzydwa.commands.ros2", "ros2_group"),
                         ("fuzzydwa.commands.irsim", "irsim_command")):
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as exc:
            if exc.name == module:
                continue
            raise
        cli.add_command(getattr(mod, attr))


_register_optional()


def main(argv: list[str] | None = None) -> None:
    """Console-script entry point."""
    cli.main(args=argv if argv is not None else sys.argv[1:], prog_name="fuzzydwa")
