"""``fuzzydwa compare``: every planner on every seed of a scenario, tables, figures and verdict."""

from __future__ import annotations

from pathlib import Path

import click
from rich.console import Console
from rich.table import Table

from fuzzydwa.commands.options import REALISM_HELP, HelpCommand, examples, robot_help
from fuzzydwa.errors import PlannerError

__all__ = ["compare_command", "parse_planner_weights", "parse_figure_seeds"]

_STATUS_STYLE = {"holds": "green", "does not hold": "red", "inconclusive": "yellow",
                 "cannot be checked": "dim"}


def parse_planner_weights(items: tuple[str, ...]) -> dict[str, dict[str, object]]:
    """``("dwa=0.05,0.2,0.1", ...)`` -> ``{"dwa": {"weights": (0.05, 0.2, 0.1)}}``.

    Raises:
        PlannerError: an item is not ``PLANNER=A,B,G``.
    """
    from fuzzydwa.cli import parse_weights

    out: dict[str, dict[str, object]] = {}
    for item in items:
        name, sep, values = item.partition("=")
        if not sep or not name.strip():
            raise PlannerError(f"--weights needs PLANNER=A,B,G, got '{item}'", "--weights")
        out[name.strip()] = {"weights": parse_weights(values)}
    return out


def parse_figure_seeds(text: str) -> str | list[int]:
    """``--figure-seeds``: ``default``, ``all``, ``none``, one seed, or seeds like ``0,3,7``.

    Seeds are written as ``--seeds`` writes them (``0-4``, ``0,3,7``,
    :mod:`fuzzydwa.scenario.selection`), except that one number is that seed, not a count: the
    figure seeds are picked among the seeds run.

    Raises:
        click.BadParameter: anything else.
    """
    from fuzzydwa.errors import ConfigError
    from fuzzydwa.scenario.selection import parse_seeds

    t = text.strip().lower()
    if t in ("default", "all", "none"):
        return t
    if t.isdigit():
        return [int(t)]
    try:
        return list(parse_seeds(t, "--figure-seeds"))
    except ConfigError:
        raise click.BadParameter(f"expected default, all, none or seeds like 0,3,7 or 0-4; got "
                                 f"'{text}'", param_hint="--figure-seeds") from None


def _cell(mean: float | None, std: float | None, *, share: bool = False) -> str:
    if mean is None:
        return "n/a"
    if share:
        return f"{mean:.0%}"
    return f"{mean:.3f} ± {std:.3f}" if std is not None else f"{mean:.3f}"


@click.command("compare", cls=HelpCommand,
               short_help="Compare planners over seeds: tables, figures, verdict, report.",
               epilog=examples(
                   "fuzzydwa compare paper-one-way --seeds 5 --out out/one-way --animate",
                   "fuzzydwa compare trap-c --planners dwa,fuzzy-dwa --seeds 0-9",
                   "fuzzydwa compare barn:../shared/data/barn/world_030.npy --robot jackal "
                   "--seeds 0,3,5",
                   "fuzzydwa compare \"random:0?size_m=8,8&dynamic=2\" --seeds 3"))
@click.argument("scenario")
@click.option("--planners", default=None, metavar="A,B,...",
              help="Comma-separated planner names (default: dwa,astar-dwa,fuzzy-dwa).")
@click.option("--seeds", default=None, metavar="N|A-B[:STEP]|A,B,...",
              help="Seeds: N runs seeds 0..N-1, or a range or list like 0-9, 0-98:2, 0,3,5 "
                   "as in campaign files (default: 20 on the paper's scenarios paper-one-way "
                   "and paper-round-trip, where the verdict needs them; 5 elsewhere; the "
                   "seeds a reference names with ?seeds=).")
@click.option("--figure-seeds", "figure_seeds", default="default", show_default=True,
              metavar="default|all|none|S,S,...",
              help="Seeds drawn as small multiples in seeds.png: 'default' is the showcase "
                   "seed (the median run by time) and every seed on which some planner "
                   "failed.")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path),
              default=None, help="Write metrics, summary, figures and report.html in DIR.")
@click.option("--animate", is_flag=True, help="Also write a GIF per planner (needs --out).")
@click.option("--weights", "weights", multiple=True, metavar="PLANNER=A,B,G",
              help="Fixed weights for one planner, e.g. dwa=0.05,0.2,0.1 (repeatable).")
@click.option("--robot", "robot_name", default=None, metavar="NAME",
              help=robot_help("the scenario's whole robot: nothing of the file's robot section "
                              "is kept"))
@click.option("--realism", "realism", default=None, metavar="PRESET", help=REALISM_HELP)
@click.option("--no-recovery", is_flag=True,
              help="Run every planner bare, without the stuck-detection and recovery layer.")
@click.option("--no-compensation", is_flag=True,
              help="Every planner without the compensation layer (docs/design.md, Realism).")
@click.option("--controller", "controller", default=None, metavar="FILE",
              type=click.Path(dir_okay=False, path_type=Path),
              help="Fuzzy controller YAML for fuzzy-dwa (e.g. the best.yaml of `fuzzydwa tune`).")
@click.option("--figures/--no-figures", default=True, show_default=True,
              help="Render figures into DIR (tables and report.html are always written).")
@click.option("--progress/--no-progress", default=True, show_default=True,
              help="Show a progress bar on stderr.")
@click.option("--mcap", "mcap_target", default=None, metavar="DIR_OR_PREFIX",
              help="Write every run as MCAP for Foxglove (needs the [mcap] extra): "
                   "DIR/SCENARIO_PLANNER_seedN.mcap for an existing directory or one ending "
                   "in '/', else PREFIX_PLANNER_seedN.mcap.")
@click.option("--subject", "subject", default=None, metavar="PLANNER",
              help="The planner the paper's claims are judged for (default: fuzzy-dwa, or "
                   "fuzzy-dwa-paper when --planners has it and not fuzzy-dwa).")
@click.option("--record-rollouts", is_flag=True,
              help="Keep every evaluated rollout of the window for the episode viewer "
                   "(viewer.html shows them coloured by score; more memory, same results).")
def compare_command(scenario: str, planners: str | None, seeds: str | None,
                    out_dir: Path | None,
                    animate: bool, weights: tuple[str, ...], robot_name: str | None,
                    no_recovery: bool, figures: bool, progress: bool,
                    controller: Path | None = None, mcap_target: str | None = None,
                    record_rollouts: bool = False, figure_seeds: str = "default",
                    realism: str | None = None, no_compensation: bool = False,
                    subject: str | None = None) -> None:
    """Compare planners on SCENARIO over several seeds.

    SCENARIO is a bundled name, a YAML path or a reference of any source kind `bench` takes
    (REFERENCE_KINDS), with the keys of that kind's campaign entry as options
    (random:0?size_m=8,8&dynamic=2).
    """
    from fuzzydwa.cli import controller_option, realism_option, recovery_option, robot_option
    from fuzzydwa.compare.runner import compare
    from fuzzydwa.scenario.selection import parse_seeds
    from fuzzydwa.study.writer import TABLE_COLUMNS

    if animate and out_dir is None:
        raise click.UsageError("--animate needs --out DIR")
    if record_rollouts and out_dir is None:
        raise click.UsageError("--record-rollouts needs --out DIR (it is for viewer.html)")
    if animate and not figures:
        raise click.UsageError("--animate cannot be combined with --no-figures")
    if mcap_target is not None:
        from fuzzydwa.export.mcap import require_mcap

        require_mcap()  # before the runs, not after them
    robot = robot_option(robot_name)
    real = realism_option(realism)
    planner_params = parse_planner_weights(weights)
    if controller is not None:
        if planners is not None and "fuzzy-dwa" not in [p.strip() for p in planners.split(",")]:
            raise click.UsageError("--controller is for fuzzy-dwa, which --planners leaves out")
        planner_params.setdefault("fuzzy-dwa", {}).update(controller_option(controller))
    seed_list = None if seeds is None else parse_seeds(seeds, "--seeds")
    names = None if planners is None else [p.strip() for p in planners.split(",")]
    if subject is None:
        subject = ("fuzzy-dwa-paper" if names is not None and "fuzzy-dwa" not in names
                   and "fuzzy-dwa-paper" in names else "fuzzy-dwa")
    elif names is not None and subject not in names:
        raise click.UsageError(f"--subject {subject} is not among --planners {planners}")
    result = compare(scenario, planners, seed_list, out_dir=out_dir, animate=animate,
                     subject=subject,
                     progress=progress, planner_params=planner_params,
                     common_params=recovery_option(no_recovery, no_compensation), robot=robot,
                     realism=real,
                     figures=figures, record_rollouts=record_rollouts,
                     figure_seeds=parse_figure_seeds(figure_seeds))
    console = Console()
    table = Table(title=f"{result.scenario.name}: {len(result.seeds)} seed(s); success rate "
                        f"over all runs, other means ± std over successful runs")
    table.add_column("metric")
    for p in result.summary:
        table.add_column(p, justify="right")
    for k, label in TABLE_COLUMNS:
        table.add_row(label, *(_cell(s.value(k), s.spread(k), share=k == "success_rate")
                               for s in result.summary.values()))
    if any(s.barn_score is not None for s in result.summary.values()):
        table.add_row("BARN score [95% bootstrap]", *(
            "n/a" if s.barn_score is None or not s.barn_score.defined else
            f"{s.barn_score.estimate:.3f} [{s.barn_score.low:.3f}, {s.barn_score.high:.3f}]"
            for s in result.summary.values()))
    table.add_row("success [95% Wilson]", *(
        f"{s.successes}/{s.runs} [{s.success.low:.2f}, {s.success.high:.2f}]"
        if s.runs else "n/a" for s in result.summary.values()))
    table.add_row("runs (errors)", *(f"{s.runs} ({s.errors})" for s in result.summary.values()))
    console.print(table)
    v = result.verdict
    if v.claims:
        columns, rows = v.table(compact=True)
        verdict = Table(title=f"Verdict: {v.subject} vs each baseline, paired over the seeds "
                              f"where both succeeded (change = subject - baseline; negative: "
                              f"{v.subject} faster / shorter)")
        for i, col in enumerate(columns):
            verdict.add_column(col, justify="left" if i in (0, len(columns) - 1) else "right")
        for c, row in zip(v.claims, rows, strict=True):
            style = _STATUS_STYLE.get(c.status.value, "white")
            verdict.add_row(*row[:-1], f"[{style}]{row[-1]}[/{style}]")
        console.print(verdict)
    for line in v.notes_after_table():
        console.print(f"  {line}", highlight=False)
    if v.claims and out_dir is not None:
        console.print(f"  Each claim's numbers and reason: {out_dir / 'verdict.json'}",
                      highlight=False)
    errors = result.errors()
    for r in errors:
        click.echo(f"warning: {r.planner} seed {r.seed}: {r.error}", err=True)
    for name, msg in result.figure_errors.items():
        click.echo(f"warning: {name} not rendered: {msg}", err=True)
    if mcap_target is not None:
        from fuzzydwa.export.mcap import compare_mcap_path, write_scenario_episode

        written = []
        for r in result.runs:
            if r.episode is not None:
                written.append(write_scenario_episode(
                    compare_mcap_path(mcap_target, result.scenario.name, r.planner, r.seed),
                    result.scenario, r.episode))
        if len(written) == 1:
            click.echo(f"wrote {written[0]}")
        elif written:
            click.echo(f"wrote {len(written)} MCAP files: {written[0]} ... {written[-1]}")
    if out_dir is not None:
        click.echo(f"wrote {len(result.files)} files in {out_dir} "
                   f"(report: {out_dir / 'report.html'})")
