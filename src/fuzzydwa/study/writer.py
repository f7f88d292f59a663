"""The one report writer of every study: ``report.html``, ``report.md``, ``summary.json``, charts.

``fuzzydwa report`` writes a campaign's; ``compare`` writes its comparison with the same writer
and adds its own sections (the verdict on the paper's claims, the setup, its figures and the
episode viewer). A page holds, in order: the title, what was run and how the numbers were
computed, the sections a study puts first, the results (a table of rates, intervals and paired
differences per source and planner, and a table of means; pooled rows when there are several
sources), the study's further sections, the figures (charts embedded as PNG), the runs and the
method with every metric's definition.

The results are :class:`~fuzzydwa.study.summary.Summary` numbers: every cell of the means
table (``id="summary-table"``) and the success cells of the results table (``id="results-table"``)
carry them in ``data-mean`` / ``data-std``. Charts are drawn with matplotlib's Agg canvas (no
pyplot state) in the planners' colours of every fuzzydwa figure
(:func:`fuzzydwa.viz.plots.planner_colors`). Sign convention, everywhere: a difference is
planner minus baseline; negative means the planner is faster / shorter.
"""

from __future__ import annotations

import base64
import html
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from fuzzydwa.study.records import RunRecord, write_json
from fuzzydwa.study.stats import Interval
from fuzzydwa.study.summary import ALL, GroupSummary, Summary

__all__ = ["Section", "FigureFile", "write_report", "render_html", "render_markdown",
           "world_labels", "heat_map_figure", "bar_chart_figure",
           "TABLE_COLUMNS", "RUN_COLUMNS", "METRIC_DEFINITIONS", "CHART_CAPTIONS",
           "REPORT_STYLE", "embed_png", "html_page", "format_number", "interval_text",
           "MAX_RUN_ROWS"]

TABLE_COLUMNS: tuple[tuple[str, str], ...] = (
    ("success_rate", "success rate [95% Wilson]"),
    ("collisions", "collisions per run"),
    ("time_s", "time (s)"),
    ("path_length_m", "path length (m)"),
    ("min_clearance_m", "min clearance (m)"),
    ("heading_change_rad", "heading change Σ|Δθ| (rad)"),
    ("v_variation", "Σ|Δv| (m/s)"),
    ("w_variation", "Σ|Δω| (rad/s)"),
    ("compute_ms_per_cycle_mean", "compute (ms/cycle)"),
)
"""Summary keys the tables show, with their headers: the success rate with its Wilson
interval (in the results table), collisions per finished run, the rest mean ± std over
successful runs (the means table)."""

RUN_COLUMNS: tuple[tuple[str, str], ...] = (
    ("time_s", "time (s)"),
    ("path_length_m", "length (m)"),
    ("min_clearance_m", "min clearance (m)"),
    ("heading_change_rad", "Σ|Δθ| (rad)"),
    ("v_variation", "Σ|Δv| (m/s)"),
    ("w_variation", "Σ|Δω| (rad/s)"),
    ("recoveries", "recoveries"),
    ("compute_ms_per_cycle_mean", "compute (ms/cycle)"),
)
"""Per-run columns of the Runs table (after the planner, seed and outcome)."""

MAX_RUN_ROWS = 2000
"""Runs the Runs table lists at most (every run is in ``metrics.csv`` or the database)."""

METRIC_DEFINITIONS: tuple[tuple[str, str], ...] = (
    ("runs", "every run of the group, those that raised included (counted as errors)."),
    ("distinct", "the observations among them: identical replays of a deterministic run (same "
                 "world, planner and every deterministic metric) count once, each run that "
                 "raised once."),
    ("success", "reached the goal within the time limit without any collision; the share of "
                "the distinct runs (a run that raised counts as a failure) with its 95% Wilson "
                "score interval (Wilson 1927; Newcombe 1998, method 3)."),
    ("collision", "at least one collision event (the footprint starts to overlap an obstacle), "
                  "whether or not the goal was reached; share of the distinct finished runs."),
    ("timeout", "did not reach the goal within the time limit; share of the distinct finished "
                "runs."),
    ("time", "simulated seconds to the goal (the paper's planning time); mean over the "
             "distinct successful runs with a 95% percentile bootstrap interval."),
    ("length", "metres driven; mean over the distinct successful runs, 95% bootstrap."),
    ("min clearance", "the smallest clearance between the robot's footprint and any true "
                      "obstacle during the run (m). Negative means the footprint overlapped "
                      "an obstacle: the value is then minus the penetration depth, how far "
                      "the footprint reached into the obstacle at the deepest contact (-0.28: "
                      "28 cm inside; obstacles on the map to the precision of its distance "
                      "field, about half a cell). Such a run collided, so it is no success: "
                      "negative values show in the Runs table, never in the means over "
                      "successful runs."),
    ("Δ time, Δ length", "planner minus baseline, paired by (source, world, seed) over the "
                         "pairs where both succeeded (a pair of replays once); negative: the "
                         "planner is faster / shorter. n is the number of pairs."),
    ("means", "collisions per run over the distinct finished runs; every other mean ± sample "
              "standard deviation over the distinct successful runs only, so a run that timed "
              "out never makes a planner look faster or shorter."),
    ("BARN score", "success × reference time / clip(time, 2, 8 reference times) per run, 0 for "
                   "a failure or an error; mean with a 95% bootstrap (BARN worlds only)."),
)
"""What each number of the report means (shown in the report)."""

CHART_CAPTIONS: Mapping[str, str] = MappingProxyType({
    "outcomes.png": "Outcome of every planner on every world: the share of its seeds that "
                    "succeeded (colour, k/n when the map is small); a red × marks a world "
                    "where some run collided, a black dot one where some run raised.",
    "success_rate.png": "Success rate per source and planner with its Wilson interval.",
    "time_diff.png": "Mean paired difference of the time to goal against the baseline, with its "
                     "bootstrap interval (negative: faster). A column marked \"no paired "
                     "successes\" has no (world, seed) on which both the planner and the "
                     "baseline succeeded, so no difference to show.",
    "length_diff.png": "Mean paired difference of the path length against the baseline, with "
                       "its bootstrap interval (negative: shorter); \"no paired successes\": "
                       "as above.",
    "barn_score.png": "Mean BARN score with its bootstrap interval.",
})
"""The caption of each chart."""


@dataclass(frozen=True)
class Section:
    """A part of the page a study adds (``compare``'s verdict, setup, viewer link).

    Attributes:
        title: its heading.
        html: its body (HTML).
        markdown: its body in ``report.md`` (left out when empty).
    """

    title: str
    html: str
    markdown: str = ""


@dataclass(frozen=True)
class FigureFile:
    """A figure a study drew, embedded with its caption."""

    path: Path
    caption: str


REPORT_STYLE = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1100px;
margin:2em auto;padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.5em;line-height:1.25}h1 .sub{display:block;font-size:.62em;font-weight:normal;
color:#444;margin-top:.3em}
h2{border-bottom:1px solid #ddd;padding-bottom:.2em;margin-top:1.6em}
.scroll{max-width:100%;overflow-x:auto}
table{border-collapse:collapse;margin:.8em 0;font-size:.88em;max-width:100%}
th,td{border:1px solid #ccc;padding:.25em .45em;text-align:right;vertical-align:top}
th{background:#f3f3f3;font-weight:600;white-space:normal}td.l,th.l{text-align:left}
td{overflow-wrap:break-word}
table.compact{font-size:.8em}table.compact td{white-space:nowrap}td.num{white-space:nowrap}
td.claim{min-width:8em}
table.compact td.l{white-space:normal}
tr.failed td{background:#fff1f0}
.holds{background:#dff3df}.does-not-hold{background:#f9dcdc}.inconclusive{background:#fff7e0}
.cannot-be-checked{background:#f1f1f1}
.badge{font-weight:600;white-space:nowrap}.reason{font-size:.88em;color:#333}
.caveat{background:#fff7e0;border-left:4px solid #e0b000;padding:.6em .9em}
.chip{display:inline-block;width:.8em;height:.8em;border-radius:2px;margin-right:.3em;
vertical-align:baseline}
figure{margin:1.2em 0}figure img{max-width:100%;border:1px solid #eee}
figcaption{font-size:.9em;color:#555}code{background:#f4f4f4;padding:0 .2em}
dl.defs dt{font-weight:600;margin-top:.4em}dl.defs dd{margin-left:1.2em}
"""
"""The stylesheet of every fuzzydwa HTML report (compare and campaign)."""


def format_number(v: Any, digits: int = 3) -> str:
    """A table cell: ``n/a`` for None/NaN, yes/no for bools, else ``digits`` decimals."""
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    f = float(v)
    if not math.isfinite(f):
        return "n/a"
    return f"{f:.{digits}f}"


def _e(text: Any) -> str:
    return html.escape(str(text), quote=True)


def embed_png(path: Path, alt: str | None = None) -> str:
    """An ``<img>`` with the PNG inlined as base64 (the report stays one file)."""
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return f'<img alt="{_e(alt or Path(path).name)}" src="data:image/png;base64,{data}">'


def html_page(title: str, body: str) -> str:
    """A whole HTML page with :data:`REPORT_STYLE`."""
    return ("<!DOCTYPE html><html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<meta name=\"viewport\" content=\"width=device-width\"><title>{_e(title)}</title>"
            f"<style>{REPORT_STYLE}</style></head><body>\n{body}\n</body></html>\n")


def interval_text(iv: Interval | None, digits: int = 2, *, pairs: bool = False,
                  sign: bool = False) -> str:
    """``"0.80 [0.49, 0.94]"`` (``"(n=8)"`` after it with ``pairs``), ``"n/a"`` without data."""
    if iv is None:
        return ""
    if not iv.defined:
        return "n/a"
    f = f"+.{digits}f" if sign else f".{digits}f"
    text = f"{iv.estimate:{f}} [{iv.low:{f}}, {iv.high:{f}}]"
    return f"{text} (n={iv.n})" if pairs else text


def _has_barn(summary: Summary) -> bool:
    return any(g.barn_score is not None for g in summary.groups)


def _runs_text(g: GroupSummary) -> str:
    return f"{g.runs}" + (f" ({g.distinct})" if g.distinct != g.runs else "")


def _results_rows(summary: Summary) -> tuple[list[str], list[tuple[GroupSummary, list[str]]]]:
    pct = int(round(summary.confidence * 100))
    base = summary.baseline
    head = ["source", "planner", "runs (distinct)", "errors", f"success [{pct}% Wilson]",
            "collision", "timeout", "time (s), successful runs", f"Δ time vs {base}",
            "length (m)", f"Δ length vs {base}"]
    if _has_barn(summary):
        head.append("BARN score")
    body = []
    for g in summary.groups:
        row = [g.source, g.planner, _runs_text(g), str(g.errors), interval_text(g.success),
               interval_text(g.collision), interval_text(g.timeout), interval_text(g.time_s, 1),
               "baseline" if g.planner == base else
               interval_text(g.d_time_s, 1, pairs=True, sign=True),
               interval_text(g.length_m, 1),
               "baseline" if g.planner == base else
               interval_text(g.d_length_m, 2, pairs=True, sign=True)]
        if _has_barn(summary):
            row.append(interval_text(g.barn_score, 3))
        body.append((g, row))
    return head, body


def _means_columns() -> tuple[tuple[str, str], ...]:
    return tuple(c for c in TABLE_COLUMNS if c[0] != "success_rate")


def _mean_text(g: GroupSummary, key: str) -> str:
    mean, std = g.value(key), g.spread(key)
    text = format_number(mean)
    return text + (f" ± {format_number(std)}" if mean is not None and std is not None else "")


def _successful_text(g: GroupSummary) -> str:
    return f"{g.successes}" + (f" ({g.distinct_successes} distinct)"
                               if g.distinct_successes != g.successes else "")


def _data(g: GroupSummary, key: str) -> str:
    mean, std = g.value(key), g.spread(key)
    return (f'data-source="{_e(g.source)}" data-planner="{_e(g.planner)}" data-key="{_e(key)}" '
            f'data-mean="{_e(repr(mean) if mean is not None else "")}" '
            f'data-std="{_e(repr(std) if std is not None else "")}"')


def _table_html(table_id: str, head: Sequence[str], rows: Sequence[str]) -> str:
    th = "".join(f'<th class="{"l" if i < 2 else ""}">{_e(h)}</th>' for i, h in enumerate(head))
    return (f'<div class="scroll"><table id="{table_id}"><tr>{th}</tr>\n'
            + "\n".join(rows) + "</table></div>")


def _results_html(summary: Summary) -> str:
    head, body = _results_rows(summary)
    rows = []
    for g, cells in body:
        tds = []
        for i, c in enumerate(cells):
            attrs = f' {_data(g, "success_rate")}' if i == 4 else ""
            text = _e(c).replace(" [", "<br>[").replace(" (n=", "<br>(n=")  # narrow columns
            tds.append(f'<td class="{"l" if i < 2 else ""}"{attrs}>{text}</td>')
        cls = ' class="pooled"' if g.source == ALL else ""
        rows.append(f'<tr{cls} data-planner="{_e(g.planner)}">' + "".join(tds) + "</tr>")
    return _table_html("results-table", head, rows)


def _means_html(summary: Summary) -> str:
    cols = _means_columns()
    head = ["source", "planner", "successful runs (n of the means)", *(h for _, h in cols)]
    rows = []
    for g in summary.groups:
        tds = [f'<td class="l">{_e(g.source)}</td><td class="l">{_e(g.planner)}</td>'
               f'<td class="num">{_e(_successful_text(g))}</td>']
        for k, _ in cols:
            mean, std = g.value(k), g.spread(k)
            text = format_number(mean) + ("<br>± " + format_number(std)
                                          if mean is not None and std is not None else "")
            tds.append(f'<td class="num" {_data(g, k)}>{text}</td>')
        cls = ' class="pooled"' if g.source == ALL else ""
        rows.append(f'<tr{cls} data-planner="{_e(g.planner)}">' + "".join(tds) + "</tr>")
    return _table_html("summary-table", head, rows)


def _runs_html(summary: Summary, records: Sequence[RunRecord]) -> str:
    from fuzzydwa.study.records import outcome_label

    multi_source = len(summary.sources) > 1
    multi_world = summary.worlds > 1
    lead = (["source"] if multi_source else []) + (["world"] if multi_world else [])
    head = ('<tr>' + "".join(f'<th class="l">{h}</th>' for h in lead)
            + '<th class="l">planner</th><th>seed</th><th class="l">outcome</th>'
            + "".join(f'<th data-key="{_e(k)}">{_e(label)}</th>' for k, label in RUN_COLUMNS)
            + "</tr>")
    rows = [head]
    for r in records[:MAX_RUN_ROWS]:
        where = ((f'<td class="l">{_e(r.source)}</td>' if multi_source else "")
                 + (f'<td class="l">{_e(r.world)}</td>' if multi_world else ""))
        if not r.ok:
            rows.append(f'<tr class="failed">{where}<td class="l">{_e(r.planner)}</td>'
                        f'<td>{r.seed}</td><td class="l" colspan="{len(RUN_COLUMNS) + 1}">'
                        f"error: {_e(r.error)}</td></tr>")
            continue
        m = r.metrics
        cls = "" if r.succeeded else ' class="failed"'
        rows.append(f'<tr{cls}>{where}<td class="l">{_e(r.planner)}</td><td>{r.seed}</td>'
                    f'<td class="l">{_e(outcome_label(r.outcome, m.get("collisions")))}</td>'
                    + "".join(f"<td>{format_number(m.get(k), 2)}</td>" for k, _ in RUN_COLUMNS)
                    + "</tr>")
    note = (f"<p>The first {MAX_RUN_ROWS} of {len(records)} runs; every run is in the "
            f"study's data.</p>" if len(records) > MAX_RUN_ROWS else "")
    return ('<div class="scroll"><table id="runs-table" class="compact">' + "".join(rows)
            + "</table></div>" + note)


def _definitions(summary: Summary) -> list[tuple[str, str]]:
    """The definitions of the numbers this report shows (the BARN score only with BARN runs)."""
    return [(k, v) for k, v in METRIC_DEFINITIONS if k != "BARN score" or _has_barn(summary)]


def _intro(summary: Summary) -> list[str]:
    pct = int(round(summary.confidence * 100))
    replays = (f" {summary.replays} run(s) were identical replays of another run of the same "
               f"planner on the same world and count once." if summary.replays else
               " No run was an identical replay of another.")
    return [
        f"{summary.total_runs} runs of {len(summary.planners)} planner(s) on "
        f"{summary.worlds} world(s) of {len(summary.sources)} source(s); {pct}% intervals: "
        f"Wilson for rates, seeded percentile bootstrap ({summary.n_boot} resamples, seed "
        f"{summary.seed}) for means and paired differences." + replays,
        f"Success is over every run (a run that raised is a failure); collision and timeout "
        f"over the runs that finished; time, length and the other means over the successful "
        f"runs only. Δ = planner minus {summary.baseline} over runs paired by (source, world, "
        f"seed) where both succeeded (negative: faster or shorter).",
    ]


def render_html(summary: Summary, records: Sequence[RunRecord], *, title: str,
                subtitle: str = "", lead: str = "", before: Sequence[Section] = (),
                after: Sequence[Section] = (), figures: Sequence[FigureFile] = (),
                figures_note: str = "", figure_errors: Mapping[str, str] | None = None,
                end: Sequence[Section] = (), method: Sequence[str] = (),
                page_title: str | None = None) -> str:
    """The report as one HTML page (PNG figures embedded); see :func:`write_report`."""
    from fuzzydwa.viz.plots import planner_colors

    pal = planner_colors(summary.planners)
    chips = ", ".join(f'<span class="chip" style="background:{pal[p]}"></span>{_e(p)}'
                      for p in summary.planners)
    sub = f'<span class="sub">{_e(subtitle)}</span>' if subtitle else ""
    out = [f"<h1>{_e(title)}{sub}</h1>"]
    if lead:
        out.append(f"<p>{lead}</p>")
    out.append(f"<p>Planners: {chips}.</p>")
    out += [f"<p>{_e(t)}</p>" for t in _intro(summary)]
    out += [f"<h2>{_e(s.title)}</h2>{s.html}" for s in before]
    out += ["<h2>Results</h2>",
            "<p>Rates with their intervals and the paired differences against the baseline, "
            "per source and planner" + (" (ALL: every source pooled)"
                                        if len(summary.sources) > 1 else "") + ":</p>",
            _results_html(summary),
            "<p>Means ± sample standard deviation: collisions per finished run, every other "
            "metric over the successful runs only (their number is the third column):</p>",
            _means_html(summary)]
    out += [f"<h2>{_e(s.title)}</h2>{s.html}" for s in after]
    errors = dict(figure_errors or {})
    if figures or errors:
        out.append("<h2>Figures</h2>")
        if figures_note:
            out.append(f"<p>{figures_note}</p>")
        out += [f"<figure>{embed_png(f.path)}<figcaption>{_e(f.caption)}</figcaption></figure>"
                for f in figures]
        out += [f"<p><i>{_e(name)} could not be rendered:</i> {_e(msg)}</p>"
                for name, msg in errors.items()]
        if any(f.path.name == "outcomes.png" for f in figures):
            out.append(_worlds_html(summary))
    out += [f"<h2>{_e(s.title)}</h2>{s.html}" for s in end]
    out += ["<h2>Runs</h2>", "<p>Every run; rows of runs that did not succeed are tinted.</p>",
            _runs_html(summary, records)]
    defs = "".join(f"<dt>{_e(k)}</dt><dd>{_e(v)}</dd>" for k, v in _definitions(summary))
    out += ["<h2>Method</h2>", "<h3>Metric definitions</h3>", f'<dl class="defs">{defs}</dl>']
    if method:
        out.append("<ul>" + "".join(f"<li>{m}</li>" for m in method) + "</ul>")
    return html_page(page_title or title, "\n".join(out))


def _md_table(head: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    return (["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
            + ["| " + " | ".join(c.replace("|", "\\|") for c in row) + " |" for row in rows])


def render_markdown(summary: Summary, charts: Sequence[str], *, title: str,
                    subtitle: str = "", before: Sequence[Section] = (),
                    after: Sequence[Section] = ()) -> str:
    """``report.md``: the results and the study's sections in Markdown, charts beside it."""
    head, body = _results_rows(summary)
    cols = _means_columns()
    lines = [f"# {title}", ""] + ([subtitle, ""] if subtitle else []) + [*_intro(summary), ""]
    for s in before:
        if s.markdown:
            lines += [f"## {s.title}", "", s.markdown, ""]
    lines += ["## Results", "", *_md_table(head, [row for _, row in body]), ""]
    lines += _md_table(["source", "planner", "successful runs", *(h for _, h in cols)],
                       [[g.source, g.planner, _successful_text(g),
                         *(_mean_text(g, k) for k, _ in cols)] for g in summary.groups])
    lines.append("")
    for s in after:
        if s.markdown:
            lines += [f"## {s.title}", "", s.markdown, ""]
    lines += [f"![{Path(c).stem}]({c})" for c in charts]
    labels = world_labels(summary) if "outcomes.png" in charts else {}
    if _worlds_html(summary) and labels:
        lines += ["", *_md_table(["label", "source", "world"],
                                 [[lab, s, w] for (s, w), lab in labels.items()])]
    lines += ["", "## Metric definitions", ""]
    lines += [f"- **{k}**: {v}" for k, v in _definitions(summary)]
    return "\n".join(lines) + "\n"


def _charts(summary: Summary, out: Path) -> list[str]:
    pct = int(round(summary.confidence * 100))
    charts: list[str] = []
    if _heat_map(summary, out / "outcomes.png"):
        charts.append("outcomes.png")
    specs = [
        ("success", f"success rate ({pct}% Wilson)", "success rate", "success_rate.png", {}),
        ("d_time_s", f"time to goal minus {summary.baseline} ({pct}% bootstrap)", "Δ time (s)",
         "time_diff.png", {"skip_baseline": True, "missing": "no paired successes"}),
        ("d_length_m", f"path length minus {summary.baseline} ({pct}% bootstrap)",
         "Δ length (m)", "length_diff.png",
         {"skip_baseline": True, "missing": "no paired successes"}),
        ("barn_score", f"BARN score ({pct}% bootstrap)", "score", "barn_score.png",
         {"only_barn": True, "missing": "no BARN runs"}),
    ]
    for attr, title, ylabel, fname, kw in specs:
        if _bar_chart(summary, attr, title, ylabel, out / fname, **kw):
            charts.append(fname)
    return charts


def write_report(summary: Summary, records: Sequence[RunRecord], out_dir: str | Path, *,
                 title: str, subtitle: str = "", lead: str = "",
                 before: Sequence[Section] = (), after: Sequence[Section] = (),
                 figures: Sequence[FigureFile] = (), figures_note: str = "",
                 figure_errors: Mapping[str, str] | None = None,
                 end: Sequence[Section] = (), method: Sequence[str] = (),
                 charts: bool = True, summary_json: bool = True,
                 page_title: str | None = None) -> list[Path]:
    """Write a study's report (``report.html``, ``report.md``, charts, ``summary.json``).

    Args:
        summary: the study's numbers.
        records: its runs (the Runs table).
        out_dir: the folder (created).
        title: the page's heading.
        subtitle: a line under it (``compare``: the weights).
        lead: a first paragraph (HTML).
        before: sections before the results (``compare``: its verdict).
        after: sections after the results (``compare``: its setup).
        figures: figures the study drew, shown before the charts.
        figures_note: a paragraph opening the figures (HTML).
        figure_errors: figures that could not be drawn, with the message.
        end: sections after the figures (``compare``: the viewer, the animations).
        method: items (HTML) added to the method.
        charts: draw the charts (outcome heat map, success rate, paired differences, BARN
            score; ``compare`` draws figures of its own instead).
        summary_json: write ``summary.json`` (:meth:`Summary.to_dict`; ``compare`` writes its
            own per-planner one).
        page_title: the HTML ``<title>`` (``title`` when None).

    Returns:
        The files written.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    chart_names = _charts(summary, out) if charts else []
    figs = [*figures, *(FigureFile(out / c, CHART_CAPTIONS.get(c, "")) for c in chart_names)]
    md = out / "report.md"
    md.write_text(render_markdown(summary, chart_names, title=title, subtitle=subtitle,
                                  before=before, after=after), encoding="utf-8")
    page = out / "report.html"
    page.write_text(render_html(summary, records, title=title, subtitle=subtitle, lead=lead,
                                before=before, after=after, figures=figs,
                                figures_note=figures_note, figure_errors=figure_errors,
                                end=end, method=method, page_title=page_title),
                    encoding="utf-8")
    files = [md, page]
    if summary_json:
        files.append(write_json(out / "summary.json", summary.to_dict()))
    return files + [out / c for c in chart_names]


def _bar_chart(summary: Summary, attr: str, title: str, ylabel: str, path: Path,
               **kw: Any) -> bool:
    from fuzzydwa.viz.plots import save_png

    fig = bar_chart_figure(summary, attr, title, ylabel, **kw)
    if fig is None:
        return False
    save_png(fig, path)
    return True


def bar_chart_figure(summary: Summary, attr: str, title: str, ylabel: str, *,
                     skip_baseline: bool = False, only_barn: bool = False,
                     missing: str = "no runs") -> Any:
    """A bar per source and planner of the groups' ``attr`` with its interval (None: none).

    ``missing`` is written upright in the place of a bar without a value (``"no paired
    successes"``), so an empty column says why.
    """
    from fuzzydwa.viz.plots import new_figure, planner_colors

    sources = [*summary.sources, ALL] if len(summary.sources) > 1 else list(summary.sources)
    planners = [p for p in summary.planners if not (skip_baseline and p == summary.baseline)]
    cells = {(g.source, g.planner): getattr(g, attr) for g in summary.groups}
    if only_barn:
        sources = [s for s in sources if any(cells.get((s, p)) is not None for p in planners)]
    if not sources or not planners:
        return None
    pal = planner_colors(summary.planners)
    fig = new_figure(max(5.0, 1.2 * len(sources) * max(1, len(planners)) ** 0.5 + 2), 3.6)
    ax = fig.add_subplot(1, 1, 1)
    width = 0.8 / len(planners)
    x = np.arange(len(sources))
    empty: list[float] = []
    for i, p in enumerate(planners):
        est, lo, hi = [], [], []
        for s in sources:
            iv = cells.get((s, p))
            ok = iv is not None and iv.defined
            est.append(iv.estimate if ok and iv is not None else math.nan)
            lo.append(max(0.0, iv.estimate - iv.low) if ok and iv is not None else 0.0)
            hi.append(max(0.0, iv.high - iv.estimate) if ok and iv is not None else 0.0)
        at = x + (i - (len(planners) - 1) / 2) * width
        ax.bar(at, est, width, yerr=[lo, hi], capsize=3, label=p, color=pal[p],
               edgecolor="black", linewidth=0.5)
        empty += [float(a) for a, e in zip(at, est, strict=True) if math.isnan(e)]
    # where a bar is missing, say why, upright in its place (mid-height of the axes)
    for a in empty:
        ax.text(a, 0.5, missing, transform=ax.get_xaxis_transform(), rotation=90,
                ha="center", va="center", fontsize=8, color="#555")
    ax.set_xticks(x, sources)
    ax.set_xlim(-0.5, len(sources) - 0.5)  # every source's column, with a bar or not
    ax.set_title(title)
    ax.set_ylabel(ylabel)
    if skip_baseline:
        ax.axhline(0.0, color="black", linewidth=0.8)
    ax.legend(fontsize="small")
    ax.grid(alpha=0.3, axis="y")
    return fig


_HEAT_CHUNK = 50
"""Worlds per row of panels in the outcome heat map."""


def _heat_map(summary: Summary, path: Path) -> bool:
    from fuzzydwa.viz.plots import save_png

    fig = heat_map_figure(summary)
    if fig is None:
        return False
    save_png(fig, path)
    return True


def heat_map_figure(summary: Summary) -> Any:
    """World × planner outcome heat map: success share per cell, collisions and errors marked.

    None without cells. Worlds are labelled by :func:`world_labels`.
    """
    from matplotlib import colormaps

    from fuzzydwa.viz.plots import COLLISION_COLOR, fit_title, new_figure, planner_colors

    if not summary.cells:
        return None
    worlds = list(dict.fromkeys((c.source, c.world) for c in summary.cells))
    planners = summary.planners
    cell = {(c.source, c.world, c.planner): c for c in summary.cells}
    names = world_labels(summary)
    label = [names[w] for w in worlds]
    chunks = [worlds[i:i + _HEAT_CHUNK] for i in range(0, len(worlds), _HEAT_CHUNK)]
    width = min(_HEAT_CHUNK, len(worlds))
    text = len(worlds) <= 30
    # room under each row of panels for its labels, slanted at 60 degrees (7 pt: about
    # 0.05 in of height per character)
    below = 0.35 + 0.05 * max((len(s) for s in label), default=0)
    fig = new_figure(max(6.0, 0.28 * width + 2.5),
                     len(chunks) * (0.45 * len(planners) + 0.4 + below) + 0.9)
    axes = fig.subplots(len(chunks), 1, squeeze=False)[:, 0]
    cmap = colormaps["RdYlGn"].with_extremes(bad="#dddddd")
    pal = planner_colors(planners)
    im = None
    start = 0
    for ax, chunk in zip(axes, chunks, strict=True):
        grid = np.full((len(planners), len(chunk)), np.nan)
        for j, (s, w) in enumerate(chunk):
            for i, p in enumerate(planners):
                c = cell.get((s, w, p))
                if c is None:
                    continue
                grid[i, j] = c.successes / c.runs if c.runs else np.nan
                if text:
                    ax.text(j, i, f"{c.successes}/{c.runs}", ha="center", va="center",
                            fontsize=7)
                if c.collided:
                    ax.plot(j + 0.3, i - 0.28, ls="", marker="x", color=COLLISION_COLOR, ms=5,
                            mew=1.5)
                if c.errors:
                    ax.plot(j - 0.3, i - 0.28, ls="", marker="o", color="black", ms=3)
        im = ax.imshow(np.ma.masked_invalid(grid), cmap=cmap, vmin=0, vmax=1, aspect="auto",
                       interpolation="nearest")
        ax.set_yticks(range(len(planners)), planners)
        for tick, p in zip(ax.get_yticklabels(), planners, strict=True):
            tick.set_color(pal[p])
        step = max(1, len(chunk) // 25)
        ticks = list(range(0, len(chunk), step))
        ax.set_xticks(ticks, [label[start + t] for t in ticks], rotation=60, ha="right",
                      fontsize=7)
        start += len(chunk)
    if im is not None:
        fig.colorbar(im, ax=list(axes), label="success share over seeds", shrink=0.9)
    fit_title(fig, f"Outcome per world and planner ({summary.name})")
    return fig


def _world_stem(world: str) -> str:
    """A world id as a label: a map file's stem (``arena`` for ``../maps/arena.map``)."""
    if "/" in world or "\\" in world or Path(world).suffix.lower() in _MAP_SUFFIXES:
        return Path(world.replace("\\", "/")).stem or world
    return world


_MAP_SUFFIXES = (".map", ".yaml", ".yml", ".npy", ".pgm", ".png")


def world_labels(summary: Summary) -> dict[tuple[str, str], str]:
    """A short label for each ``(source, world)`` of the summary's cells, for the charts.

    A world given as a file (a map source's ``../../shared/data/movingai/maps/arena.map``) is
    its file stem (``arena``), with as many parent folders as it takes to tell it from another
    world of the same stem; ``source:`` before it when there are several sources. The Worlds
    table of the report pairs each label with the full reference (:func:`_worlds_html`).
    """
    worlds = list(dict.fromkeys((c.source, c.world) for c in summary.cells))
    multi = len(summary.sources) > 1

    def name(source: str, world: str, depth: int) -> str:
        short = _world_stem(world)
        if depth and short != world:
            parts = Path(world.replace("\\", "/")).parent.parts[-depth:]
            short = "/".join([*parts, short])
        return f"{source}:{short}" if multi else short

    depth = dict.fromkeys(worlds, 0)
    for _ in range(8):
        out = {w: name(*w, depth[w]) for w in worlds}
        groups: dict[str, list[tuple[str, str]]] = {}
        for w, lab in out.items():
            groups.setdefault(lab, []).append(w)
        clash = [w for ws in groups.values() if len(ws) > 1 for w in ws]
        if not clash:
            return out
        for w in clash:
            depth[w] += 1
    return {w: f"{w[0]}:{w[1]}" if multi else w[1] for w in worlds}


def _worlds_html(summary: Summary) -> str:
    """The Worlds table: each chart label beside the world's full reference.

    Empty when every label is its world's reference.
    """
    labels = world_labels(summary)
    if all(lab == w or lab == f"{s}:{w}" for (s, w), lab in labels.items()):
        return ""
    rows = "".join(f'<tr><td class="l">{_e(lab)}</td><td class="l">{_e(s)}</td>'
                   f'<td class="l"><code>{_e(w)}</code></td></tr>'
                   for (s, w), lab in labels.items())
    return ("<p>Worlds: the charts label each world by the short name on the left.</p>"
            '<div class="scroll"><table id="worlds-table"><tr><th class="l">label</th>'
            '<th class="l">source</th><th class="l">world (as the source names it)</th></tr>'
            + rows + "</table></div>")
