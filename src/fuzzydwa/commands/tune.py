"""``fuzzydwa tune``: learn fuzzy-dwa's rule base and constants, or mppi's critic weights."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import click

from fuzzydwa.bench.spec import CampaignError
from fuzzydwa.commands.options import examples

if TYPE_CHECKING:
    from fuzzydwa.tune.session import TuneResult

__all__ = ["tune_command", "OPTUNA_MISSING"]

OPTUNA_MISSING = "fuzzydwa tune needs Optuna: pip install 'fuzzydwa[tune]'"
"""The one-line error without Optuna."""


@click.command("tune", short_help="Tune fuzzy-dwa's controller or mppi's critics on a campaign.",
               epilog=examples(
                   "fuzzydwa tune examples/campaigns/tune-barn.yaml --trials 100 --study "
                   "tune-barn.db --workers 2 \\",
                   "    --holdout examples/campaigns/tune-barn-holdout.yaml --out out/tune-barn",
                   "fuzzydwa run barn:../shared/data/barn/world_002.npy --controller "
                   "out/tune-barn/best.yaml"))
@click.argument("campaign_file", metavar="CAMPAIGN.yaml",
                type=click.Path(dir_okay=False, path_type=Path))
@click.option("--planner", default="fuzzy-dwa", show_default=True,
              help="Planner to tune: fuzzy-dwa (its controller, gamma cap and term constants) or "
                   "mppi (its eight critics' weights and temperature, from nav2_bringup's).")
@click.option("--trials", type=int, default=100, show_default=True,
              help="Finished (complete or pruned) trials the study should hold.")
@click.option("--study", "study_path", type=click.Path(dir_okay=False, path_type=Path),
              default=Path("tune.db"), show_default=True,
              help="SQLite file of the Optuna study (one study per file).")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Local worker processes (default: the usable CPU cores).")
@click.option("--scheduler", default=None, metavar="tcp://HOST:PORT",
              help="Run the trials' episodes on a Dask cluster.")
@click.option("--resume", is_flag=True,
              help="Continue the study in --study (after a kill: the interrupted trial reruns) "
                   "with the settings it was made with: its --out, --holdout or --split, "
                   "--seed, --seeds, --realism and --min-clearance unless given again; the "
                   "holdout comparison reruns.")
@click.option("--holdout", type=click.Path(dir_okay=False, path_type=Path), default=None,
              metavar="CAMPAIGN.yaml",
              help="Campaign of held-out worlds: paper vs tuned on them after the study.")
@click.option("--split", type=float, default=None, metavar="F",
              help="Hold out a seeded share F of the campaign's worlds instead of --holdout.")
@click.option("--objective", type=click.Choice(["score", "success"]), default="score",
              show_default=True,
              help="Mean BARN-style score, or success minus a collision penalty.")
@click.option("--collision-penalty", type=float, default=1.0, show_default=True,
              help="What a run with a collision costs under --objective success.")
@click.option("--space", "space_file", type=click.Path(dir_okay=False, path_type=Path),
              default=None, help="Search-space file: search groups, fixed values, ranges.")
@click.option("--sampler", type=click.Choice(["tpe", "random"]), default="tpe",
              show_default=True, help="Optuna sampler.")
@click.option("--pruner", type=click.Choice(["median", "none"]), default="median",
              show_default=True, help="Stop hopeless trials early (median of earlier trials).")
@click.option("--seed", type=int, default=None,
              help="Seed of the sampler, the split and the bootstrap (default 0).")
@click.option("--seeds", "seeds", type=int, default=None, metavar="N",
              help="Seeds per world, averaged in the objective; a collision on any makes the "
                   "trial infeasible (default: the campaign's, and at least 2 on worlds the "
                   "seed changes: moving obstacles, realism other than ideal, seeded starts).")
@click.option("--min-clearance", "min_clearance", type=float, default=None, metavar="M",
              help="Safety margin of the constraint: a run closer than M metres to an obstacle "
                   "counts as a collision (default 0: collisions only).")
@click.option("--out", "out_dir", type=click.Path(file_okay=False, path_type=Path),
              default=None,
              help="Folder for best.yaml, report.md, figures and the holdout results "
                   "(default: out/STUDY, the --study file's name without its suffix; on "
                   "--resume, where the study's first run wrote).")
@click.option("--progress/--no-progress", default=True, show_default=True,
              help="One line per trial on stderr.")
@click.option("--realism", "realism", default=None, metavar="PRESET",
              help="Realism of every source of the campaign and the holdout: ideal, typical or "
                   "harsh, or a YAML mapping over a preset (docs/design.md, Realism).")
def tune_command(campaign_file: Path, planner: str, trials: int, study_path: Path,
                 workers: int | None, scheduler: str | None, resume: bool,
                 holdout: Path | None, split: float | None, objective: str,
                 collision_penalty: float, space_file: Path | None, sampler: str, pruner: str,
                 seed: int | None, out_dir: Path | None, progress: bool,
                 realism: str | None = None, seeds: int | None = None,
                 min_clearance: float | None = None) -> None:
    """Tune fuzzy-dwa's controller, gamma cap and term constants on CAMPAIGN.yaml's worlds.

    With --planner mppi: its eight critics' weights and temperature, from nav2_bringup's values.

    A trial with a collision on any training run (world and seed) is infeasible: it can never
    be the best, whatever it scores; the objective is the score among collision-free trials.
    """
    try:
        import optuna  # noqa: F401
    except ImportError:
        raise CampaignError(OPTUNA_MISSING) from None
    from fuzzydwa.cli import realism_option
    from fuzzydwa.tune.runner import TuneOptions, tune

    if workers is not None and scheduler is not None:
        raise click.UsageError("give --workers or --scheduler, not both")
    options = TuneOptions(
        trials=trials, study=study_path, planner=planner, workers=workers, scheduler=scheduler,
        resume=resume, holdout=holdout, split=split, objective=objective,
        collision_penalty=collision_penalty, seed=seed, sampler=sampler, pruner=pruner,
        space=space_file, out_dir=out_dir, realism=realism_option(realism), seeds=seeds,
        min_clearance=min_clearance)

    def echo(line: str) -> None:
        click.echo(line, err=True)

    result = tune(campaign_file, options, echo=echo if progress else None)
    s = result.session
    rate = f"{s.trials_per_min:.2f} trials/min" if s.trials else "no new trials"
    click.echo(f"{result.study.study_name}: {s.trials} trials in {s.wall_s / 60:.1f} min on "
               f"{s.slots} worker slots ({rate}); {len(result.study.trials)} in {study_path}")
    click.echo(_infeasible_line(result))
    paper = f" (paper: {result.paper_value:.4f})" if result.paper_value is not None else ""
    assert result.best_value is not None
    click.echo(f"best collision-free: trial #{result.best_trial}, {objective} "
               f"{result.best_value:.4f}{paper}")
    if result.holdout is not None:
        h = result.holdout
        click.echo(f"holdout: {h.verdict_line()}")
        if h.not_better:
            click.echo("holdout: best.yaml is written all the same, with this warning in its "
                       "header; on these worlds the paper's controller is the safer one")
        for r in h.rows:
            if r.metric == "collided runs" or r.metric.startswith(("objective", "success")):
                d = r.diff
                ci = f"[{d.low:+.4f}, {d.high:+.4f}]" if math.isfinite(d.low) else "[n/a]"
                click.echo(f"holdout {r.metric}: paper {r.paper.estimate:.4f}, tuned "
                           f"{r.tuned.estimate:.4f}, diff {d.estimate:+.4f} {ci} ({r.verdict})")
    click.echo(f"wrote {', '.join(str(f) for f in result.files)}")


def _infeasible_line(result: TuneResult) -> str:
    """How many finished trials broke the constraint, and the first few runs."""
    from fuzzydwa.tune.trials import finished_trials, infeasible_trials

    done = finished_trials(result.study)
    bad = infeasible_trials(result.study)
    key = result.plan.constraint.key
    if not bad:
        return f"infeasible: none of {len(done)} finished trials (constraint: no run with {key})"
    first = "; ".join(f"#{t.number}: {', '.join(map(str, t.user_attrs.get('violations', [])[:2]))}"
                      for t in bad[:3])
    return (f"infeasible: {len(bad)} of {len(done)} finished trials had a run with {key}, so "
            f"none of them can be best ({first}{'; ...' if len(bad) > 3 else ''}; see "
            f"report.md)")
