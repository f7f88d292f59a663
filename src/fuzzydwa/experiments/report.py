"""``report.html``: the comparison written up for a person, self-contained in one file.

PNG figures are embedded as base64; GIFs (large) and other HTML pages beside the report (an
episode viewer) are linked. Tables are plain HTML: the summary table (``id="summary-table"``)
shows exactly the numbers of ``summary.json`` (each cell also carries them in ``data-mean`` /
``data-std``), the verdict table the computed verdict on each claim with its interval, n and
sign-test p-value beside the paper's numbers.

Sign convention (the same in the verdict JSON, the console and the campaign report): a change
is ``(subject - baseline) / baseline * 100`` and a difference ``subject - baseline``; negative
means the subject is faster / shorter. The paper's "reduces time by 25.6%" is shown as -25.6%.

:data:`REPORT_STYLE`, :func:`embed_png` and :func:`html_page` are shared with the campaign
report (:mod:`fuzzydwa.campaign.report`), so both look alike.
"""

from __future__ import annotations

import base64
import datetime as _dt
import html
import math
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from fuzzydwa.experiments.results import (
    RUN_COLUMNS,
    TABLE_COLUMNS,
    metric_label,
    outcome_label,
)
from fuzzydwa.experiments.verdict import (
    MIN_PAIRS,
    N_BOOT,
    PAPER_CLAIMS,
    PAPER_ORDER,
    SUBJECT,
    ClaimVerdict,
    Verdict,
    VerdictStatus,
)
from fuzzydwa.scenario.build import Scenario

if TYPE_CHECKING:
    from fuzzydwa.experiments.results import CompareResult

__all__ = ["render_report", "write_report", "format_number", "paper_means", "FIGURE_CAPTIONS",
           "REPORT_STYLE", "embed_png", "html_page", "status_class", "report_title"]

FIGURE_CAPTIONS: Mapping[str, str] = MappingProxyType({
    "trajectories.png": "Trajectories of every planner on one seed over the map: known obstacles "
                        "dark grey, new obstacles (unknown at the start, found by the sensor) "
                        "orange, moving obstacles yellow with their dashed paths and their "
                        "positions at the stamped times (one label per place; labels that "
                        "would overlap are moved or left out); dots mark each robot at those "
                        "times, a hollow circle its footprint where its run ended, a red × each "
                        "collision.",
    "snapshots.png": "The scene at four moments, like the paper's (a)-(d) panels: trajectories "
                     "so far, each robot's footprint (hollow once its run has ended), the "
                     "collisions so far (red ×) and the moving obstacles where they are then.",
    "attitude.png": "Attitude angle θ versus time in degrees, planners side by side (the "
                    "paper's Figures 9 and 13, left); the title gives the total heading change "
                    "Σ|Δθ| in degrees.",
    "velocities.png": "Linear velocity v and angular velocity ω versus time, planners side by "
                      "side (the paper's Figures 9 and 13).",
    "weights.png": "The evaluation weights α (heading), β (clearance), γ (velocity) the fuzzy "
                   "controller chose in each cycle, with its two inputs.",
    "seeds.png": "Every figure seed (by default the first seed and every seed on which some "
                 "planner failed): each planner's trajectory, the footprint where its run "
                 "ended, its collisions (red ×) and its outcome.",
    "summary.png": "Success rate with its 95% Wilson interval, and every run's time and path "
                   "length: filled points are successful runs, hollow grey points runs that "
                   "finished without success (not in the means); the black bar is the mean "
                   "over the successful runs.",
    "differences.png": "The paired differences behind each claim (subject − baseline, one point "
                       "per seed on which both succeeded; identical replays once): the black "
                       "line is the 95% bootstrap interval of their mean (the diamond). Left of "
                       "zero is the paper's direction.",
})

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
.holds{background:#dff3df}.does-not-hold{background:#f9dcdc}.not-shown{background:#fff7e0}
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


def status_class(status: VerdictStatus) -> str:
    """The CSS class of a verdict status (``holds``, ``not-shown``, ...)."""
    return status.value.replace(" ", "-")


def _ci(lo: float, hi: float, digits: int, sign: bool = False) -> str:
    if not (math.isfinite(lo) and math.isfinite(hi)):
        return ""
    f = f"+.{digits}f" if sign else f".{digits}f"
    return f" [{lo:{f}}, {hi:{f}}]"


def report_title(result: CompareResult) -> tuple[str, str]:
    """The report's title and its weights line (the weights tell two reports apart)."""
    title = f"Fuzzy DWA against its baselines on {result.scenario.name}"
    return title, result.weights_tag()


def _verdict_table(v: Verdict) -> str:
    paper = v.kind is not None
    head = (["claim"] + (["paper: change (stated; from its averages)"] if paper else [])
            + ["paired means: subject vs baseline", "change [95% CI]",
               "difference [95% CI]", "n (pairs)", "sign test p",
               "success subject / baseline [95% Wilson]", "verdict"])
    rows = ["<tr>" + "".join(f'<th class="l">{_e(h)}</th>' for h in head) + "</tr>"]
    for c in v.claims:
        rows.append(_verdict_row(c, paper))
    return '<div class="scroll"><table id="verdict-table">' + "".join(rows) + "</table></div>"


def _verdict_row(c: ClaimVerdict, paper: bool) -> str:
    s = c.stats
    unit = "s" if s.metric == "time_s" else "m"
    word = "planning time" if s.metric == "time_s" else metric_label(s.metric).split(" (")[0]
    cells = [f'<td class="l claim" title="{_e(c.claim)}">{_e(word)} of '
             f"<code>{_e(s.subject)}</code> lower than <code>{_e(s.baseline)}</code></td>"]
    if paper:
        if c.paper is not None:
            cells.append(f"<td>{c.paper.change_pct:+.1f}%; {-c.paper.derived_pct:+.1f}%<br>"
                         f"({c.paper.paper_baseline_mean:.2f} → {c.paper.paper_subject_mean:.2f}"
                         f" {unit})</td>")
        else:
            cells.append("<td>n/a</td>")
    if s.n:
        ch, d = s.change, s.difference
        cells.append(f"<td>{s.subject_mean:.2f} {unit}<br>vs {s.baseline_mean:.2f} {unit}</td>")
        cells.append(f'<td class="num" data-change="{ch.estimate!r}">{ch.estimate:+.1f}%<br>'
                     f"{_ci(ch.low, ch.high, 1, True)}</td>")
        cells.append(f'<td class="num">{d.estimate:+.2f} {unit}<br>'
                     f"{_ci(d.low, d.high, 2, True)}</td>")
    else:
        cells.append("<td>n/a</td><td>n/a</td><td>n/a</td>")
    n_txt = f"{s.n}" + (f" ({s.n_pairs})" if s.n_pairs != s.n else "")
    cells.append(f'<td class="num">{n_txt}</td>')
    p = s.sign.p_value
    cells.append(f'<td class="num">{_p_cell(p)}</td>')
    cells.append(f'<td class="l num">{_e(s.subject_counts.rate_text())}<br>'
                 f"{_e(s.baseline_counts.rate_text())}</td>")
    cells.append(f'<td class="l {status_class(c.status)}"><span class="badge">'
                 f'{_e(c.label)}</span><br><span class="reason">{_e(c.reason)}</span></td>')
    return f'<tr data-baseline="{_e(s.baseline)}" data-metric="{_e(s.metric)}" ' \
           f'data-status="{_e(c.status.value)}" data-n="{s.n}">' + "".join(cells) + "</tr>"


def _p_cell(p: float) -> str:
    if not math.isfinite(p):
        return "n/a"
    return "&lt; 0.0001" if p < 1e-4 else f"{p:.4f}" if p < 0.01 else f"{p:.3f}"


def _summary_cell(result: CompareResult, p: str, k: str) -> str:
    s = result.summary[p]
    mean, std = s.value(k), s.spread(k)
    if k == "success_rate":
        ci = s.success_ci
        text = format_number(mean) + ("<br>" + _ci(ci.low, ci.high, 2) if ci.defined else "")
    else:
        text = format_number(mean)
        if mean is not None:
            text += "<br>± " + format_number(std)
    return (f'<td class="num" data-planner="{_e(p)}" data-key="{_e(k)}" '
            f'data-mean="{_e(repr(mean) if mean is not None else "")}" '
            f'data-std="{_e(repr(std) if std is not None else "")}">{text}</td>')


def _summary_table(result: CompareResult) -> str:
    head = ('<tr><th class="l">planner</th><th>runs</th><th>errors</th>'
            "<th>successful runs (n of the means)</th>" + "".join(
                f'<th data-key="{_e(k)}">{_e(label)}</th>' for k, label in TABLE_COLUMNS)
            + "</tr>")
    rows = [head]
    for p in result.summary:
        s = result.summary[p]
        cells = [f'<td class="l">{_e(p)}</td><td>{s.runs}</td><td>{s.errors}</td>'
                 f"<td>{s.successes}</td>"]
        cells += [_summary_cell(result, p, k) for k, _ in TABLE_COLUMNS]
        rows.append(f'<tr data-planner="{_e(p)}">' + "".join(cells) + "</tr>")
    return '<div class="scroll"><table id="summary-table">' + "".join(rows) + "</table></div>"


def _runs_table(result: CompareResult) -> str:
    head = ('<tr><th class="l">planner</th><th>seed</th><th class="l">outcome</th>'
            + "".join(f'<th data-key="{_e(k)}">{_e(label)}</th>' for k, label in RUN_COLUMNS)
            + "</tr>")
    rows = [head]
    for r in result.runs:
        rec = r.record
        if r.status != "ok":
            rows.append(f'<tr class="failed"><td class="l">{_e(r.planner)}</td><td>{r.seed}</td>'
                        f'<td class="l" colspan="{len(RUN_COLUMNS) + 1}">error: {_e(r.error)}'
                        f"</td></tr>")
            continue
        cls = "" if rec.get("success") else ' class="failed"'
        rows.append(f'<tr{cls}><td class="l">{_e(r.planner)}</td><td>{r.seed}</td>'
                    f'<td class="l">{_e(outcome_label(rec.get("outcome"), rec.get("collisions")))}'
                    "</td>" + "".join(f"<td>{format_number(rec.get(k), 2)}</td>"
                                      for k, _ in RUN_COLUMNS) + "</tr>")
    return ('<div class="scroll"><table id="runs-table" class="compact">' + "".join(rows)
            + "</table></div>")


def _params_text(result: CompareResult, p: str) -> str:
    sc = result.scenario
    merged: dict[str, Any] = {}
    if isinstance(sc, Scenario):
        if sc.spec.recovery:
            merged["recovery"] = dict(sc.spec.recovery)
        merged.update(sc.spec.planner_params.get(p, {}))
    merged.update(result.planner_params.get(p, {}))
    return ", ".join(f"{k}={v}" for k, v in merged.items()) or "defaults"


def _setup_section(result: CompareResult) -> str:
    sc = result.scenario
    params = []
    for p in result.planners:
        w = result.weights.get(p)
        params.append(f"<li><code>{_e(p)}</code>{' (' + _e(w) + ')' if w else ''}: "
                      f"<code>{_e(_params_text(result, p))}</code></li>")
    rb = sc.robot
    robot = (f"robot: disc of radius {rb.radius_m:g} m, v in [{rb.v_min_mps:g}, {rb.v_max_mps:g}]"
             f" m/s, |ω| ≤ {rb.w_max_radps:g} rad/s, accelerations {rb.a_v_mps2:g} m/s² and "
             f"{rb.a_w_radps2:g} rad/s²")
    seeds = (f"<li>seeds: {_e(', '.join(str(s) for s in result.seeds))} "
             f"({len(result.seeds)} per planner); {len(result.runs)} runs in "
             f"{result.wall_s:.1f} s wall-clock, after {result.warmup_s:.1f} s of untimed "
             f"warm-up</li>")
    if isinstance(sc, Scenario):
        spec = sc.spec
        ob = spec.obstacles
        m = spec.map
        size = f"{m.size_m[0]:g} m × {m.size_m[1]:g} m" if m.size_m else f"file {m.file}"
        r = spec.randomize
        items = (
            f"<li>map {_e(size)} at {m.resolution_m:g} m/cell; start ({spec.start.x:g}, "
            f"{spec.start.y:g}), goal ({spec.goal.x:g}, {spec.goal.y:g}); time limit "
            f"{spec.time_limit_s:g} s</li><li>{_e(robot)}</li>"
            f"<li>{len(ob.static)} known static, {len(ob.new)} new static, {len(ob.dynamic)} "
            f"moving obstacle(s)</li>"
            f"<li>per seed: start moved by up to {r.start_jitter_m:g} m, heading by up to "
            f"{r.heading_jitter_deg:g}°, moving obstacles' phase by up to "
            f"{r.phase_jitter_s:g} s</li>")
        intro = (f"<p>Scenario <code>{_e(sc.name)}</code> ({_e(sc.source)}): "
                 f"{_e(spec.description)}</p>")
    else:
        setup = sc.setup(result.seeds[0])
        xmin, xmax, ymin, ymax = setup.world.true.extent
        sx, sy, _ = setup.start_pose
        gx, gy = setup.goal_xy
        items = (
            f"<li>map {xmax - xmin:g} m × {ymax - ymin:g} m at "
            f"{setup.world.true.resolution_m:g} m/cell; on seed {result.seeds[0]}: start "
            f"({sx:.2f}, {sy:.2f}), goal ({gx:.2f}, {gy:.2f}), "
            f"{len(setup.world.dynamic)} moving obstacle(s); time limit "
            f"{setup.time_limit_s:g} s</li><li>{_e(robot)}</li>"
            f"<li>per seed: what the source draws from the seed (start, goal, moving "
            f"obstacles)</li>")
        intro = (f"<p>Scenario <code>{_e(sc.name)}</code> (a "
                 f"<code>{_e(type(sc).__name__)}</code> source scenario).</p>")
    return (f"{intro}<ul>{items}{seeds}</ul>"
            f"<p>Planners and their parameters:</p><ul>{''.join(params)}</ul>")


def paper_means(kind: str) -> dict[str, dict[str, float]]:
    """The paper's averages for one experiment: ``{planner: {metric: mean}}``."""
    out: dict[str, dict[str, float]] = {}
    for c in PAPER_CLAIMS:
        if c.kind == kind:
            out.setdefault(c.baseline, {})[c.metric] = c.paper_baseline_mean
            out.setdefault(SUBJECT, {})[c.metric] = c.paper_subject_mean
    return out


def _paper_means_table(result: CompareResult) -> str:
    kind = result.verdict.kind
    if kind is None:
        return ""
    paper = paper_means(kind)
    planners = [p for p in PAPER_ORDER[::-1] if p in paper or p in result.summary]
    head = ('<tr><th class="l">planner</th><th>paper time (s)</th><th>our time, successful '
            "runs (s)</th><th>paper length (m)</th><th>our length, successful runs (m)</th>"
            "<th>our success rate [95% Wilson]</th></tr>")
    rows = [head]
    for p in planners:
        s = result.summary.get(p)
        if s is not None and s.runs:
            ci = s.success_ci
            rate = f"{s.successes}/{s.runs}" + _ci(ci.low, ci.high, 2)
        else:
            rate = "not run"
        rows.append(
            f'<tr><td class="l">{_e(p)}</td>'
            f"<td>{format_number(paper.get(p, {}).get('time_s'), 2)}</td>"
            f"<td>{format_number(s.value('time_s') if s else None, 2)}</td>"
            f"<td>{format_number(paper.get(p, {}).get('path_length_m'), 2)}</td>"
            f"<td>{format_number(s.value('path_length_m') if s else None, 2)}</td>"
            f"<td>{rate}</td></tr>")
    return ("<p>The paper's averages beside ours (over each planner's own successful runs; "
            "the claims below pair runs by seed instead):</p>"
            '<div class="scroll"><table id="paper-means-table">' + "".join(rows)
            + "</table></div>")


def _verdict_section(result: CompareResult) -> str:
    v = result.verdict
    parts: list[str] = []
    if v.kind is not None:
        sec = "4.2" if v.kind == "one-way" else "4.3"
        parts.append(f"<p>This scenario reconstructs the paper's <b>{_e(v.kind)}</b> experiment "
                     f"(Sun et al. 2023, section {sec}); the claims below are the paper's, with "
                     f"its numbers.</p>")
        parts.append(
            '<p class="caveat">Our scenarios are our own reconstruction of the paper\'s '
            "experiments: the paper publishes neither its maps nor its obstacle trajectories, "
            "so absolute times and lengths are not comparable with its numbers. Compare the "
            "orderings and the ratios (percentage changes), not the absolute values.</p>")
        parts.append(_paper_means_table(result))
    else:
        parts.append(f"<p>This scenario is not one of the paper's experiments: the claims "
                     f"checked are that <code>{_e(v.subject)}</code> is faster and shorter than "
                     f"each other planner, without paper numbers.</p>")
        parts.append(
            '<p class="caveat">The paper reports numbers only for its own two experiments; '
            "here the question is only whether the ordering it claims (the fuzzy DWA faster "
            "and shorter than each baseline) appears on this scenario.</p>")
    counts = v.counts()
    if v.claims:
        parts.append(f"<p><b>{counts[VerdictStatus.HOLDS]} of {len(v.claims)} claims hold</b>, "
                     f"{counts[VerdictStatus.DOES_NOT_HOLD]} do not hold, "
                     f"{counts[VerdictStatus.NOT_SHOWN]} are not shown, "
                     f"{counts[VerdictStatus.CANNOT_BE_CHECKED]} cannot be checked. Changes "
                     f"and differences are subject − baseline: negative means "
                     f"<code>{_e(v.subject)}</code> is faster / shorter (the paper's "
                     f"direction; its \"reduces by 25.6%\" reads −25.6%).</p>")
        parts.append(_verdict_table(v))
        parts.append("<p>In the paper's words:</p><ul>" + "".join(
            f"<li>{_e(s)}</li>" for s in v.sentences()) + "</ul>")
    if v.orderings:
        rows = ['<tr><th class="l">metric</th><th class="l">paper order</th>'
                '<th class="l">measured order (means)</th><th>common seeds</th>'
                '<th class="l">verdict</th></tr>']
        for o in v.orderings:
            rows.append(
                f'<tr><td class="l">{_e(metric_label(o.metric))}</td><td class="l">'
                f'{_e(" < ".join(o.paper_order))}</td><td class="l">'
                f'{_e(" < ".join(o.measured_order) or "n/a")}</td><td>{o.n}</td>'
                f'<td class="l {status_class(o.status)}"><span class="badge">'
                f'{_e(o.label)}</span><br><span class="reason">{_e(o.reason)}</span></td></tr>')
        parts.append("<p>The paper's ordering (best first, " + _e(" < ".join(PAPER_ORDER))
                     + ") on both metrics, each step judged like a claim:</p>"
                     '<div class="scroll"><table id="ordering-table">' + "".join(rows)
                     + "</table></div>")
    for note in v.notes:
        parts.append(f"<p><i>Note:</i> {_e(note)}</p>")
    return "".join(parts)


_METHOD = """
<ul>
<li><b>Success</b>: the robot reached the goal within the time limit without any collision.
An outcome such as "timeout, 1 collision" is a run that did not reach the goal and collided
once on the way.</li>
<li><b>Time</b> is simulated time to the goal (the paper's "planning time"); for a run that did
not reach the goal it is the elapsed time at the limit. <b>Length</b> is the distance
driven.</li>
<li><b>Results table and summary.json</b>: the success rate is over all runs (an error counts as
a failure) with its 95% Wilson score interval (Wilson 1927; Newcombe 1998, method 3); collisions
per run are averaged over every run that finished; time, length and every other metric are
mean ± sample standard deviation over the <i>successful</i> runs only, so a run that timed out
never makes a planner look faster or shorter.</li>
<li><b>Verdict rule</b>: time and length are compared over the seeds on which <i>both</i>
planners of a pair succeeded, paired by seed; two seeds on which both planners drove identical
runs (a deterministic replay) count once. The change is (subject mean − baseline mean) /
baseline mean, the difference subject − baseline per pair; negative means the subject is
faster / shorter. The mean difference gets a 95% percentile bootstrap interval ({n_boot}
resamples, seeded, so the same runs give the same verdict) and the pairs an exact two-sided
sign test (binomial, p = 1/2, ties dropped). With at least {min_pairs} distinct pairs a claim
<i>holds</i> when the interval lies below zero, <i>does not hold</i> when it lies above zero,
and is <i>not shown</i> when it contains zero; with fewer pairs it is not shown whatever the
numbers (a percentile bootstrap of 5 values of one sign always excludes zero, and the sign test
cannot reach 5% below 6 pairs). If a planner never succeeds, the two never succeed on the same
seed, or a planner was not run, the claim cannot be checked.</li>
{paper_note}
<li><b>Compute time</b> per cycle is the planner's wall-clock time; before the timed runs every
planner runs a few untimed cycles, so numba's compilation is not counted.</li>
<li>The showcase figures show one seed (the first on which every planner finished); the small
multiples show the first seed and every seed on which some planner failed.</li>
</ul>
"""


def _paper_note() -> str:
    off = [c for c in PAPER_CLAIMS if abs(c.reduction_pct - c.derived_pct) > 0.15]
    if not off:
        return ""
    items = "; ".join(f"{c.kind} {metric_label(c.metric)} vs {c.baseline}: "
                      f"{c.change_pct:+.1f}% stated, {-c.derived_pct:+.1f}% from "
                      f"{c.paper_baseline_mean:.2f} → {c.paper_subject_mean:.2f}" for c in off)
    return (f"<li><b>The paper's own numbers</b> are not all consistent: {len(off)} of its "
            f"stated reductions differ from those computed from its reported averages "
            f"({_e(items)}). Both are shown.</li>")


def render_report(result: CompareResult, figures: Mapping[str, Path] | None = None) -> str:
    """The report as one HTML string (PNG figures embedded, GIFs linked by file name)."""
    figures = dict(figures or {})
    sc = result.scenario
    seed = result.showcase_seed()
    title, wline = report_title(result)
    sub = f'<span class="sub">{_e(wline)}</span>' if wline else ""
    out: list[str] = [
        f"<h1>{_e(title)}{sub}</h1>",
        f"<p>Planners {_e(', '.join(result.planners))}; {len(result.seeds)} seed(s) each. "
        f"Generated {_dt.datetime.now().isoformat(timespec='seconds')} by "
        f"<code>fuzzydwa compare</code>.</p>",
        "<h2>Verdict on the paper's claims</h2>" if result.verdict.kind is not None
        else "<h2>Verdict</h2>", _verdict_section(result),
        "<h2>Results</h2>",
        "<p>Success rate over all runs with its 95% Wilson interval; collisions per finished "
        "run; every other metric mean ± sample standard deviation over the successful runs "
        "only (their number is the column of successful runs; see Method).</p>",
        _summary_table(result),
        "<h2>Setup</h2>", _setup_section(result),
    ]
    if figures or result.figure_errors:
        out.append("<h2>Figures</h2>")
        if seed is not None:
            out.append(f"<p>The showcase figures show seed {seed}; the small multiples seeds "
                       f"{_e(', '.join(str(s) for s in result.figure_seeds)) or 'none'}.</p>")
    for name, path in figures.items():
        cap = FIGURE_CAPTIONS.get(name, name)
        out.append(f"<figure>{embed_png(path)}<figcaption>{_e(cap)}</figcaption></figure>")
    pages = [(k, p) for k, p in result.files.items()
             if k.endswith(".html") and k != "report.html"]
    if pages:
        from fuzzydwa.viz.viewer import VIEWER_FILE, viewer_link_html

        out.append("<h3>Beside this report</h3>")
        out += [viewer_link_html(p.name) if k == VIEWER_FILE else
                f'<p><a href="{_e(p.name)}">{_e(p.name)}</a></p>' for k, p in pages]
    gifs = [(k, p) for k, p in result.files.items() if k.endswith(".gif")]
    if gifs:
        out.append("<h3>Animations</h3><p>Beside this report:</p><ul>" + "".join(
            f'<li><a href="{_e(p.name)}">{_e(p.name)}</a></li>' for _, p in gifs) + "</ul>")
    if figures and "weights.png" not in figures and result.subject not in result.planners:
        out.append(f"<p>No weights figure: {_e(result.subject)} was not run.</p>")
    for name, msg in result.figure_errors.items():
        out.append(f"<p><i>{_e(name)} could not be rendered:</i> {_e(msg)}</p>")
    out += ["<h2>Runs</h2>", "<p>Every run; rows of runs that did not succeed are tinted.</p>",
            _runs_table(result)]
    errs = result.errors()
    if errs:
        out.append(f"<p>{len(errs)} run(s) raised an error; their results are missing from the "
                   f"means and they count as failures.</p>")
    out += ["<h2>Method</h2>", _METHOD.format(paper_note=_paper_note(), n_boot=N_BOOT,
                                              min_pairs=MIN_PAIRS)]
    page_title = f"fuzzydwa compare: {sc.name}" + (f" ({wline})" if wline else "")
    return html_page(page_title, "\n".join(out))


def write_report(result: CompareResult, out_dir: str | Path,
                 figures: Mapping[str, Path] | None = None) -> Path:
    """Write ``report.html`` in ``out_dir`` and return its path."""
    p = Path(out_dir) / "report.html"
    p.write_text(render_report(result, figures), encoding="utf-8")
    return p
