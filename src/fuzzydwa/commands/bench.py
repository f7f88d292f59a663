"""``fuzzydwa bench`` (run a campaign into a results database) and ``fuzzydwa report``."""

from __future__ import annotations

from pathlib import Path

import click

from fuzzydwa.commands.options import REALISM_HELP, examples

__all__ = ["bench_command", "report_command"]


@click.command("bench", short_help="Run a campaign (planners x sources x seeds) into SQLite.",
               epilog=examples(
                   "fuzzydwa bench examples/campaigns/smoke.yaml --db results.sqlite --workers 2",
                   "fuzzydwa bench examples/campaigns/smoke.yaml --db results.sqlite --resume",
                   "fuzzydwa bench examples/campaigns/dynamic.yaml --realism harsh --db h.sqlite",
                   "fuzzydwa bench examples/campaigns/smoke.yaml --db r.sqlite "
                   "--scheduler tcp://HOST:8786"))
@click.argument("campaign_file", metavar="CAMPAIGN.yaml",
                type=click.Path(dir_okay=False, path_type=Path))
@click.option("--db", "db_path", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="SQLite results database (created when missing).")
@click.option("--workers", type=click.IntRange(min=1), default=None,
              help="Local worker processes (default: the usable CPU cores).")
@click.option("--scheduler", default=None, metavar="tcp://HOST:PORT",
              help="Run on a Dask cluster (started with `dask scheduler` / `dask worker`).")
@click.option("--resume", is_flag=True,
              help="Run only the runs the database lacks (also after a crash or a kill).")
@click.option("--progress/--no-progress", default=True, show_default=True,
              help="Progress bar with counts and ETA on stderr.")
@click.option("--realism", "realism", default=None, metavar="PRESET",
              help="Realism of every source, over the file's. " + REALISM_HELP)
def bench_command(campaign_file: Path, db_path: Path, workers: int | None,
                  scheduler: str | None, resume: bool, progress: bool,
                  realism: str | None = None) -> None:
    """Run the campaign CAMPAIGN.yaml (planners x sources x seeds) into --db."""
    from fuzzydwa.bench.db import ResultsDB
    from fuzzydwa.bench.runner import run_campaign
    from fuzzydwa.bench.spec import load_campaign_file

    if workers is not None and scheduler is not None:
        raise click.UsageError("give --workers or --scheduler, not both")
    from fuzzydwa.cli import realism_option

    campaign = load_campaign_file(campaign_file).with_realism(realism_option(realism))
    with ResultsDB(db_path) as db:
        summary = run_campaign(campaign, db, workers=workers, scheduler=scheduler,
                               resume=resume, progress=progress)
    rate = f", {summary.runs_per_min:.1f} runs/min" if summary.done else ""
    click.echo(f"{summary.campaign}: {summary.total} runs, {summary.skipped} already stored, "
               f"{summary.ok} ok, {summary.errors} errors in {summary.wall_s:.1f} s{rate} "
               f"-> {db_path}")
    if summary.lost:
        click.echo(f"error: {summary.lost} runs were not run ({summary.lost_reason}); "
                   f"rerun with --resume", err=True)
        raise SystemExit(1)


@click.command("report", short_help="Statistics, charts and a report of a results database.",
               epilog=examples(
                   "fuzzydwa report results.sqlite --out out/report --baseline dwa",
                   "fuzzydwa report results.sqlite --out out/report --campaign smoke"))
@click.argument("db_path", metavar="RESULTS.sqlite",
                type=click.Path(dir_okay=False, path_type=Path))
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False, path_type=Path),
              help="Folder for report.md, report.html, summary.json and charts.")
@click.option("--baseline", default=None,
              help="Planner label to pair against (default: dwa, else the first planner).")
@click.option("--campaign", default=None, help="Campaign name (when the database has several).")
@click.option("--bootstrap", "n_boot", type=click.IntRange(min=100), default=2000,
              show_default=True, help="Bootstrap resamples.")
@click.option("--seed", type=int, default=0, show_default=True, help="Bootstrap seed.")
def report_command(db_path: Path, out_dir: Path, baseline: str | None, campaign: str | None,
                   n_boot: int, seed: int) -> None:
    """Summarise RESULTS.sqlite: rates with Wilson intervals, paired differences, charts."""
    from fuzzydwa.bench.readout import report_from_db

    report, files = report_from_db(db_path, out_dir, baseline=baseline, campaign=campaign,
                                   n_boot=n_boot, seed=seed)
    click.echo(f"{report.name}: {report.total_runs} runs, baseline {report.baseline}; "
               f"wrote {', '.join(str(f) for f in files)}")
