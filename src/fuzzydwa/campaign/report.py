"""Campaign reports: per planner and source, rates with Wilson intervals and paired differences.

For every (source, planner) group of a results database:

* success, collision and timeout rates over the runs that finished (``status = 'ok'``), each
  with a 95% Wilson interval; runs that raised are counted apart (``errors``). A collision run
  has at least one collision event; a timeout run did not reach the goal;
* mean time to goal and mean path length over the successful runs, with bootstrap intervals;
* the paired difference of time and length against a baseline planner: the runs of the two
  planners are paired by (source, world, seed), only pairs where both succeeded count, and the
  mean difference (planner minus baseline; negative = faster / shorter) gets a seeded percentile
  bootstrap interval;
* the mean BARN score (failures score 0) with a bootstrap interval, for BARN sources.

A row ``ALL`` per planner pools every source (pairs still match within a source). The report is
written as ``report.md``, ``report.html``, ``summary.json`` and bar charts with intervals
(``success_rate.png``, ``time_diff.png``, ``length_diff.png``, ``barn_score.png``), drawn with
matplotlib's Agg canvas (no pyplot state).
"""

from __future__ import annotations

import difflib
import html
import json
import math
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fuzzydwa.campaign.db import ResultsDB
from fuzzydwa.campaign.spec import CampaignError
from fuzzydwa.campaign.stats import (
    Interval,
    bootstrap_mean,
    bootstrap_paired_difference,
    wilson_interval,
)

__all__ = ["GroupSummary", "Report", "summarise", "write_report", "report_from_db", "ALL"]

ALL = "ALL"
"""Source name of the pooled rows."""


@dataclass(frozen=True)
class GroupSummary:
    """Statistics of one planner on one source (or on all: ``source == ALL``).

    Attributes:
        source, planner: the group.
        runs: finished runs (status ok).
        errors: runs that raised.
        success, collision, timeout: rates with Wilson intervals.
        time_s, length_m: means over successful runs with bootstrap intervals.
        d_time_s, d_length_m: paired differences against the baseline (None for the baseline).
        barn_score: mean BARN score with a bootstrap interval (None where it does not apply).
    """

    source: str
    planner: str
    runs: int
    errors: int
    success: Interval
    collision: Interval
    timeout: Interval
    time_s: Interval
    length_m: Interval
    d_time_s: Interval | None
    d_length_m: Interval | None
    barn_score: Interval | None


@dataclass(frozen=True)
class Report:
    """A whole report.

    Attributes:
        campaign: campaign name.
        baseline: baseline planner label.
        planners, sources: in display order (sources without ``ALL``).
        groups: one per (source, planner) present, plus the ``ALL`` rows.
        confidence: interval coverage.
        n_boot, seed: bootstrap settings.
        total_runs: rows read.
    """

    campaign: str
    baseline: str
    planners: list[str]
    sources: list[str]
    groups: list[GroupSummary]
    confidence: float
    n_boot: int
    seed: int
    total_runs: int


def _display_names(rows: list[dict[str, Any]], name_col: str, hash_col: str) -> dict[
        tuple[str, str], str]:
    hashes: dict[str, list[str]] = defaultdict(list)
    for r in rows:
        if r[hash_col] not in hashes[r[name_col]]:
            hashes[r[name_col]].append(r[hash_col])
    out = {}
    for name, hs in hashes.items():
        for h in hs:
            out[(name, h)] = name if len(hs) == 1 else f"{name}#{h[:6]}"
    return out


def _order(present: Sequence[str], preferred: Sequence[str]) -> list[str]:
    seen = [p for p in preferred if p in present]
    return seen + sorted(p for p in present if p not in seen)


def summarise(rows: list[dict[str, Any]], *, baseline: str | None = None,
              campaign: str = "", preferred_planners: Sequence[str] = (),
              preferred_sources: Sequence[str] = (), confidence: float = 0.95,
              n_boot: int = 2000, seed: int = 0) -> Report:
    """Statistics of runs (rows of the ``runs`` table as dicts).

    Args:
        rows: the runs.
        baseline: planner label to pair against (default: ``dwa`` if present, else the first
            planner in display order).
        campaign: name for the title.
        preferred_planners: planner display order (the campaign file's).
        preferred_sources: source display order (the campaign file's).
        confidence: interval coverage.
        n_boot: bootstrap resamples.
        seed: bootstrap seed (the same data and seed give the same report).

    Raises:
        CampaignError: no runs, or an unknown baseline (with a suggestion).
    """
    if not rows:
        raise CampaignError("the database holds no runs", campaign or "report")
    pname = _display_names(rows, "planner", "param_hash")
    sname = _display_names(rows, "source", "source_hash")
    runs = [dict(r, _p=pname[(r["planner"], r["param_hash"])],
                 _s=sname[(r["source"], r["source_hash"])]) for r in rows]
    planners = _order(sorted({r["_p"] for r in runs}), preferred_planners)
    sources = _order(sorted({r["_s"] for r in runs}), preferred_sources)
    if baseline is None:
        baseline = "dwa" if "dwa" in planners else planners[0]
    elif baseline not in planners:
        close = difflib.get_close_matches(baseline, planners, n=1)
        hint = f"; did you mean '{close[0]}'?" if close else \
            f" (planners: {', '.join(planners)})"
        raise CampaignError(f"unknown baseline planner '{baseline}'{hint}", "--baseline")

    by_group: dict[tuple[str, str], list[dict[str, Any]]] = defaultdict(list)
    for r in runs:
        by_group[(r["_s"], r["_p"])].append(r)
        by_group[(ALL, r["_p"])].append(r)

    def pair_map(group: list[dict[str, Any]]) -> dict[tuple[str, str, int], dict[str, Any]]:
        return {(r["_s"], r["world"], r["seed"]): r for r in group
                if r["status"] == "ok" and r["success"]}

    groups: list[GroupSummary] = []
    for src in [*sources, ALL]:
        base_pairs = pair_map(by_group.get((src, baseline), []))
        for p in planners:
            group = by_group.get((src, p))
            if not group:
                continue
            ok = [r for r in group if r["status"] == "ok"]
            n = len(ok)
            succ = [r for r in ok if r["success"]]
            coll = sum(1 for r in ok if (r["collisions"] or 0) > 0)
            tout = sum(1 for r in ok if not r["reached_goal"])
            d_time = d_len = None
            if p != baseline:
                mine = pair_map(group)
                keys = sorted(set(mine) & set(base_pairs))
                d_time = bootstrap_paired_difference(
                    [mine[k]["time_s"] for k in keys], [base_pairs[k]["time_s"] for k in keys],
                    n_boot=n_boot, confidence=confidence, seed=seed)
                d_len = bootstrap_paired_difference(
                    [mine[k]["path_length_m"] for k in keys],
                    [base_pairs[k]["path_length_m"] for k in keys],
                    n_boot=n_boot, confidence=confidence, seed=seed)
            barn_rows = [r for r in ok if r["source_kind"] == "barn"]
            barn = bootstrap_mean([r["barn_score"] or 0.0 for r in barn_rows], n_boot=n_boot,
                                  confidence=confidence, seed=seed) if barn_rows else None
            groups.append(GroupSummary(
                src, p, n, len(group) - n,
                wilson_interval(len(succ), n, confidence),
                wilson_interval(coll, n, confidence),
                wilson_interval(tout, n, confidence),
                bootstrap_mean([r["time_s"] for r in succ], n_boot=n_boot,
                               confidence=confidence, seed=seed),
                bootstrap_mean([r["path_length_m"] for r in succ], n_boot=n_boot,
                               confidence=confidence, seed=seed),
                d_time, d_len, barn))
    return Report(campaign, baseline, planners, sources, groups, confidence, n_boot, seed,
                  len(rows))


# ---------------------------------------------------------------------------------------------
# Writing
# ---------------------------------------------------------------------------------------------

def _fmt(iv: Interval | None, digits: int = 2, *, pairs: bool = False) -> str:
    if iv is None:
        return ""
    if not iv.defined:
        return "n/a"
    text = f"{iv.estimate:.{digits}f} [{iv.low:.{digits}f}, {iv.high:.{digits}f}]"
    return f"{text} (n={iv.n})" if pairs else text


def _table(report: Report) -> tuple[list[str], list[list[str]]]:
    pct = int(round(report.confidence * 100))
    has_barn = any(g.barn_score is not None for g in report.groups)
    head = ["source", "planner", "runs", "errors", f"success [{pct}% CI]", "collision",
            "timeout", "time s (successes)", f"Δtime vs {report.baseline}", "length m",
            f"Δlength vs {report.baseline}"]
    if has_barn:
        head.append("BARN score")
    body = []
    for g in report.groups:
        row = [g.source, g.planner, str(g.runs), str(g.errors), _fmt(g.success),
               _fmt(g.collision), _fmt(g.timeout), _fmt(g.time_s, 1),
               "baseline" if g.planner == report.baseline else _fmt(g.d_time_s, 1, pairs=True),
               _fmt(g.length_m, 1),
               "baseline" if g.planner == report.baseline else _fmt(g.d_length_m, 2,
                                                                      pairs=True)]
        if has_barn:
            row.append(_fmt(g.barn_score, 3))
        body.append(row)
    return head, body


def _intro(report: Report) -> list[str]:
    pct = int(round(report.confidence * 100))
    return [
        f"{report.total_runs} runs; {pct}% intervals: Wilson for rates, seeded percentile "
        f"bootstrap ({report.n_boot} resamples, seed {report.seed}) for means and paired "
        f"differences.",
        f"Δ = planner minus {report.baseline} over runs paired by (source, world, seed) where "
        f"both succeeded (negative: faster or shorter); time and length are means over "
        f"successful runs; rates are over runs that finished (errors apart).",
    ]


def _markdown(report: Report, charts: list[str]) -> str:
    head, body = _table(report)
    lines = [f"# Campaign report: {report.campaign}", "", *_intro(report), "",
             "| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    lines += ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in body]
    lines.append("")
    lines += [f"![{Path(c).stem}]({c})" for c in charts]
    return "\n".join(lines) + "\n"


def _html(report: Report, charts: list[str]) -> str:
    head, body = _table(report)
    esc = html.escape
    rows = "\n".join("<tr>" + "".join(f"<td>{esc(c)}</td>" for c in row) + "</tr>"
                     for row in body)
    imgs = "\n".join(f'<p><img src="{esc(c)}" alt="{esc(Path(c).stem)}"></p>' for c in charts)
    intro = "".join(f"<p>{esc(t)}</p>" for t in _intro(report))
    return ("<!doctype html>\n<html><head><meta charset='utf-8'>"
            f"<title>Campaign report: {esc(report.campaign)}</title>"
            "<style>body{font-family:sans-serif}table{border-collapse:collapse}"
            "td,th{border:1px solid #ccc;padding:3px 6px;text-align:right}"
            "td:nth-child(-n+2){text-align:left}</style></head><body>"
            f"<h1>Campaign report: {esc(report.campaign)}</h1>{intro}"
            "<table><tr>" + "".join(f"<th>{esc(h)}</th>" for h in head) + "</tr>\n"
            f"{rows}</table>\n{imgs}\n</body></html>\n")


def _bar_chart(report: Report, attr: str, title: str, ylabel: str, path: Path, *,
               skip_baseline: bool = False, only_barn: bool = False) -> bool:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    sources = [*report.sources, ALL] if len(report.sources) > 1 else list(report.sources)
    planners = [p for p in report.planners if not (skip_baseline and p == report.baseline)]
    cells = {(g.source, g.planner): getattr(g, attr) for g in report.groups}
    if only_barn:
        sources = [s for s in sources if any(cells.get((s, p)) is not None for p in planners)]
    if not sources or not planners:
        return False
    fig = Figure(figsize=(max(5.0, 1.2 * len(sources) * max(1, len(planners)) ** 0.5 + 2), 3.6))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    width = 0.8 / len(planners)
    x = np.arange(len(sources))
    for i, p in enumerate(planners):
        est, lo, hi = [], [], []
        for s in sources:
            iv = cells.get((s, p))
            ok = iv is not None and iv.defined
            est.append(iv.estimate if ok and iv is not None else math.nan)
            lo.append(max(0.0, iv.estimate - iv.low) if ok and iv is not None else 0.0)
            hi.append(max(0.0, iv.high - iv.estimate) if ok and iv is not None else 0.0)
        ax.bar(x + (i - (len(planners) - 1) / 2) * width, est, width, yerr=[lo, hi],
               capsize=3, label=p)
    ax.set_xticks(x, sources)
    ax.set_title(title)
    ax.set_ylabel(ylabel)
    if skip_baseline:
        ax.axhline(0.0, color="black", linewidth=0.8)
    ax.legend(fontsize="small")
    fig.tight_layout()
    fig.savefig(str(path), dpi=110)
    return True


def write_report(report: Report, out_dir: str | Path) -> list[Path]:
    """Write ``report.md``, ``report.html``, ``summary.json`` and the charts into ``out_dir``.

    Returns:
        The files written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    pct = int(round(report.confidence * 100))
    charts: list[str] = []
    specs = [
        ("success", f"success rate ({pct}% Wilson)", "success rate", "success_rate.png", {}),
        ("d_time_s", f"time to goal minus {report.baseline} ({pct}% bootstrap)", "Δ time (s)",
         "time_diff.png", {"skip_baseline": True}),
        ("d_length_m", f"path length minus {report.baseline} ({pct}% bootstrap)",
         "Δ length (m)", "length_diff.png", {"skip_baseline": True}),
        ("barn_score", f"BARN score ({pct}% bootstrap)", "score", "barn_score.png",
         {"only_barn": True}),
    ]
    for attr, title, ylabel, fname, kw in specs:
        if _bar_chart(report, attr, title, ylabel, out / fname, **kw):
            charts.append(fname)
    (out / "report.md").write_text(_markdown(report, charts))
    (out / "report.html").write_text(_html(report, charts))

    def clean(v: Any) -> Any:
        if isinstance(v, float):
            return v if math.isfinite(v) else None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, list):
            return [clean(x) for x in v]
        return v

    (out / "summary.json").write_text(json.dumps(clean(asdict(report)), indent=1,
                                                 allow_nan=False))
    return [out / "report.md", out / "report.html", out / "summary.json",
            *(out / c for c in charts)]


def report_from_db(db_path: str | Path, out_dir: str | Path, *, baseline: str | None = None,
                   campaign: str | None = None, n_boot: int = 2000, seed: int = 0,
                   confidence: float = 0.95) -> tuple[Report, list[Path]]:
    """Read a results database, summarise one campaign and write the report.

    Args:
        db_path: the SQLite file.
        out_dir: output folder (created).
        baseline: baseline planner label.
        campaign: which campaign (needed when the database holds several).
        n_boot: bootstrap resamples.
        seed: bootstrap seed.
        confidence: interval coverage.

    Raises:
        CampaignError: a missing database, an unknown campaign or baseline, or no runs.
    """
    with ResultsDB(db_path, create=False) as db:
        names = db.campaigns()
        if campaign is None:
            if len(names) > 1:
                raise CampaignError(f"the database holds several campaigns "
                                    f"({', '.join(names)}): choose one with --campaign",
                                    str(db_path))
            if not names:
                raise CampaignError("the database holds no runs", str(db_path))
            campaign = names[0]
        elif campaign not in names:
            close = difflib.get_close_matches(campaign, names, n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise CampaignError(f"no campaign '{campaign}' in the database{hint}", str(db_path))
        rows = db.rows(campaign)
        spec = db.campaign_spec(campaign) or {}
    preferred_p = _spec_planner_labels(spec)
    preferred_s = [s.get("name") or s.get("type") for s in spec.get("sources", [])]
    report = summarise(rows, baseline=baseline, campaign=campaign,
                       preferred_planners=preferred_p, preferred_sources=preferred_s,
                       confidence=confidence, n_boot=n_boot, seed=seed)
    return report, write_report(report, out_dir)


def _spec_planner_labels(spec: dict[str, Any]) -> list[str]:
    if not spec:
        return []
    from fuzzydwa.campaign.spec import CampaignSpec

    try:
        return [v.label for v in CampaignSpec.model_validate(spec).variants()]
    except Exception:  # an older or foreign spec: fall back to sorted order
        return []
