"""``compare``'s report: the study layer's writer with the sections of the paper's comparison.

:func:`write_report` hands the comparison's summary and runs to
:func:`fuzzydwa.study.writer.write_report` (the writer ``fuzzydwa report`` uses for campaigns)
and adds what only a comparison has: the verdict on the paper's claims (with the paper's
numbers on its two experiments), the setup, the figures of one seed and of every figure seed,
the episode viewer and the animations, and the verdict rule in the method. ``report.html`` is
self-contained (PNG figures embedded; GIFs and the viewer beside it, linked); the verdict table
(``id="verdict-table"``) shows the computed verdict on each claim with its interval, n and
sign-test p-value beside the paper's numbers.

Sign convention (the same in the verdict JSON, the console and the campaign report): a change
is ``(subject - baseline) / baseline * 100`` and a difference ``subject - baseline``; negative
means the subject is faster / shorter. The paper's "reduces time by 25.6%" is shown as -25.6%.
"""

from __future__ import annotations

import datetime as _dt
import html
import math
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from fuzzydwa.compare.verdict import (
    MIN_PAIRS,
    N_BOOT,
    PAPER_CLAIMS,
    PAPER_ORDER,
    SUBJECT,
    ClaimVerdict,
    Verdict,
    VerdictStatus,
)
from fuzzydwa.fields import human
from fuzzydwa.scenario.build import Scenario
from fuzzydwa.study.records import metric_label
from fuzzydwa.study.writer import FigureFile, Section, format_number
from fuzzydwa.study.writer import write_report as write_study_report

if TYPE_CHECKING:
    from fuzzydwa.compare.outcome import CompareResult

__all__ = ["write_report", "paper_means", "FIGURE_CAPTIONS", "status_class", "report_title"]

FIGURE_CAPTIONS: Mapping[str, str] = MappingProxyType({
    "trajectories.png": "Trajectories of every planner on one seed over the map: known obstacles "
                        "dark grey, new obstacles (unknown at the start, found by the sensor) "
                        "orange, moving obstacles yellow with their dashed paths and their "
                        "positions at the stamped times (one label per place; labels that "
                        "would overlap are moved or left out); dots mark each robot at those "
                        "times, a hollow circle its footprint where its run ended, a red × each "
                        "collision. A static image of the end: each planner's global route "
                        "(dotted, key sub-goals as diamonds) is the one it held at the end; "
                        "where a replan or detour replaced its first route, that one is "
                        "dashed.",
    "snapshots.png": "The scene at four moments, like the paper's (a)-(d) panels: trajectories "
                     "so far, each robot's footprint (hollow once its run has ended), the "
                     "collisions so far (red ×), the moving obstacles where they are then and "
                     "each planner's global route as it held it then (the key sub-goal it "
                     "headed for filled).",
    "attitude.png": "Attitude angle θ versus time in degrees, planners side by side (the "
                    "paper's Figures 9 and 13, left); the title gives the total heading change "
                    "Σ|Δθ| in degrees.",
    "velocities.png": "Linear velocity v and angular velocity ω versus time, planners side by "
                      "side (the paper's Figures 9 and 13).",
    "weights.png": "The evaluation weights α (heading), β (clearance), γ (velocity) the fuzzy "
                   "controller chose in each cycle, with its two inputs.",
    "seeds.png": "Every figure seed (by default the showcase seed and every seed on which some "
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

def _e(text: Any) -> str:
    return html.escape(str(text), quote=True)


def status_class(status: VerdictStatus) -> str:
    """The CSS class of a verdict status (``holds``, ``inconclusive``, ...)."""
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
    cells.append(f'<td class="l {status_class(c.status)}" title="{_e(c.reason)}">'
                 f'<span class="badge">{_e(c.label)}</span></td>')
    return f'<tr data-baseline="{_e(s.baseline)}" data-metric="{_e(s.metric)}" ' \
           f'data-status="{_e(c.status.value)}" data-n="{s.n}">' + "".join(cells) + "</tr>"


def _p_cell(p: float) -> str:
    if not math.isfinite(p):
        return "n/a"
    return "&lt; 0.0001" if p < 1e-4 else f"{p:.4f}" if p < 0.01 else f"{p:.3f}"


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
    shape = f"disc of radius {human('radius_m', rb.radius_m)}" if rb.footprint is None else \
        f"polygon of {len(rb.footprint)} vertices (circumradius {human('radius_m', rb.radius_m)})"
    robot = (f"robot: {shape}, v in [{rb.v_min_mps:g}, {rb.v_max_mps:g}] m/s, "
             f"|ω| ≤ {human('w_max_radps', rb.w_max_radps)}, accelerations "
             f"{human('a_v_mps2', rb.a_v_mps2)} and {human('a_w_radps2', rb.a_w_radps2)}")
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
            ci = s.success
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
            "the claims above pair runs by seed instead):</p>"
            '<div class="scroll"><table id="paper-means-table">' + "".join(rows)
            + "</table></div>")


def _verdict_section(result: CompareResult) -> str:
    """The verdict table first, then a few lines: the paper's words, the ordering, the setup."""
    v = result.verdict
    parts: list[str] = []
    counts = v.counts()
    if v.claims:
        parts.append(f"<p><b>{counts[VerdictStatus.HOLDS]} of {len(v.claims)} claims hold</b>, "
                     f"{counts[VerdictStatus.DOES_NOT_HOLD]} do not hold, "
                     f"{counts[VerdictStatus.INCONCLUSIVE]} are inconclusive, "
                     f"{counts[VerdictStatus.CANNOT_BE_CHECKED]} cannot be checked "
                     f"(negative: <code>{_e(v.subject)}</code> faster / shorter; a verdict's "
                     f"reason shows on hover and is in verdict.json).</p>")
        parts.append(_verdict_table(v))
        parts.append("<ul>" + "".join(f"<li>{_e(s)}</li>" for s in v.notes_after_table())
                     + "</ul>")
    else:
        parts.append("".join(f"<p><i>Note:</i> {_e(n)}</p>" for n in v.notes))
    if v.orderings:
        rows = ['<tr><th class="l">metric</th><th class="l">paper order</th>'
                '<th class="l">measured order (means)</th><th>common seeds</th>'
                '<th class="l">verdict</th></tr>']
        for o in v.orderings:
            rows.append(
                f'<tr><td class="l">{_e(metric_label(o.metric))}</td><td class="l">'
                f'{_e(" < ".join(o.paper_order))}</td><td class="l">'
                f'{_e(" < ".join(o.measured_order) or "n/a")}</td><td>{o.n}</td>'
                f'<td class="l {status_class(o.status)}" title="{_e(o.reason)}">'
                f'<span class="badge">{_e(o.label)}</span></td></tr>')
        parts.append('<div class="scroll"><table id="ordering-table">' + "".join(rows)
                     + "</table></div>")
    if v.kind is not None:
        sec = "4.2" if v.kind == "one-way" else "4.3"
        parts.append(f'<p class="caveat">The paper\'s <b>{_e(v.kind)}</b> experiment (Sun et '
                     f"al. 2023, section {sec}) in our reconstruction: the paper publishes "
                     f"neither its maps nor its obstacle trajectories, so compare orderings and "
                     f"percentage changes, not seconds and metres.</p>")
        parts.append(_paper_means_table(result))
    else:
        parts.append(f'<p class="caveat">Not one of the paper\'s experiments: the claims are '
                     f"that <code>{_e(v.subject)}</code> is faster and shorter than each other "
                     f"planner, without paper numbers.</p>")
    return "".join(parts)


_VERDICT_RULE = (
    "<b>Verdict rule</b>: time and length are compared over the seeds on which <i>both</i> "
    "planners of a pair succeeded, paired by seed; two seeds on which both planners drove "
    "identical runs (a deterministic replay) count once. The change is (subject mean − "
    "baseline mean) / baseline mean, the difference subject − baseline per pair; negative means "
    "the subject is faster / shorter. The mean difference gets a 95% percentile bootstrap "
    "interval ({n_boot} resamples, seeded, so the same runs give the same verdict) and the "
    "pairs an exact two-sided sign test (binomial, p = 1/2, ties dropped). With at least "
    "{min_pairs} distinct pairs a claim <i>holds</i> when the interval lies below zero, <i>does "
    "not hold</i> when it lies above zero, and is <i>inconclusive</i> when it contains zero; "
    "with fewer pairs it is inconclusive whatever the numbers (a percentile bootstrap of 5 "
    "values of one sign always excludes zero, and the sign test cannot reach 5% below 6 "
    "pairs). If a planner "
    "never succeeds, the two never succeed on the same seed, or a planner was not run, the "
    "claim cannot be checked.")

_METHOD: tuple[str, ...] = (
    "<b>Outcomes</b>: an outcome such as \"timeout, 1 collision\" is a run that did not reach "
    "the goal and collided once on the way. For a run that did not reach the goal the time is "
    "the elapsed time at the limit.",
    "<b>summary.json</b> holds the numbers of the results and means tables per planner; the "
    "paired differences of the results table are the verdict's (same pairs, same resamples).",
    _VERDICT_RULE.format(n_boot=N_BOOT, min_pairs=MIN_PAIRS),
    "<b>Compute time</b> per cycle is the planner's wall-clock time; before the timed runs "
    "every planner runs a few untimed cycles, so numba's compilation is not counted.",
    "The showcase figures show one typical seed: the median run by time of the subject "
    "planner over the seeds on which every planner finished (of an even number the faster "
    "middle one); the small multiples show that seed and every seed on which some planner "
    "failed.",
)
"""What the method of a comparison adds to the study layer's metric definitions."""


def _paper_note() -> list[str]:
    off = [c for c in PAPER_CLAIMS if abs(c.reduction_pct - c.derived_pct) > 0.15]
    if not off:
        return []
    items = "; ".join(f"{c.kind} {metric_label(c.metric)} vs {c.baseline}: "
                      f"{c.change_pct:+.1f}% stated, {-c.derived_pct:+.1f}% from "
                      f"{c.paper_baseline_mean:.2f} → {c.paper_subject_mean:.2f}" for c in off)
    return [f"<b>The paper's own numbers</b> are not all consistent: {len(off)} of its "
            f"stated reductions differ from those computed from its reported averages "
            f"({_e(items)}). Both are shown."]


def _verdict_markdown(v: Verdict) -> str:
    """The verdict table, then the few lines of :meth:`Verdict.notes_after_table`."""
    lines: list[str] = []
    if v.claims:
        columns, rows = v.table()
        lines += ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
        lines += ["| " + " | ".join(cell.replace("|", "\\|") for cell in row) + " |"
                  for row in rows]
        lines.append("")
    lines += [f"- {line}" for line in v.notes_after_table()]
    return "\n".join(lines)


def _beside(result: CompareResult) -> list[Section]:
    out = []
    pages = [(k, p) for k, p in result.files.items()
             if k.endswith(".html") and k != "report.html"]
    if pages:
        from fuzzydwa.viz.viewer import VIEWER_FILE, viewer_link_html

        out.append(Section("Beside this report", "".join(
            viewer_link_html(p.name) if k == VIEWER_FILE else
            f'<p><a href="{_e(p.name)}">{_e(p.name)}</a></p>' for k, p in pages)))
    gifs = [p for k, p in result.files.items() if k.endswith(".gif")]
    if gifs:
        out.append(Section("Animations", "<p>Beside this report:</p><ul>" + "".join(
            f'<li><a href="{_e(p.name)}">{_e(p.name)}</a></li>' for p in gifs) + "</ul>"))
    return out


def write_report(result: CompareResult, out_dir: str | Path,
                 figures: Mapping[str, Path] | None = None) -> tuple[Path, Path]:
    """Write ``report.html`` and ``report.md`` in ``out_dir``; return their paths.

    Args:
        result: the comparison.
        out_dir: the folder.
        figures: the figures drawn, by file name (embedded with their captions).
    """
    figures = dict(figures or {})
    sc = result.scenario
    title, wline = report_title(result)
    v = result.verdict
    show = result.showcase()
    note = ""
    if figures and show is not None:
        note = (f"The showcase figures show {_e(show.sentence())}; the small multiples seeds "
                f"{_e(', '.join(str(s) for s in result.figure_seeds)) or 'none'}.")
    if figures and "weights.png" not in figures and result.subject not in result.planners:
        note += f" No weights figure: {_e(result.subject)} was not run."
    errs = result.errors()
    lead = (f"{len(result.seeds)} seed(s) per planner. Generated "
            f"{_dt.datetime.now().isoformat(timespec='seconds')} by "
            f"<code>fuzzydwa compare</code>."
            + (f" {len(errs)} run(s) raised an error; they count as failures and have no "
               f"metrics." if errs else ""))
    verdict = Section("Verdict on the paper's claims" if v.kind is not None else "Verdict",
                      _verdict_section(result), _verdict_markdown(v))
    files = write_study_report(
        result.study, result.runs, out_dir, title=title, subtitle=wline, lead=lead,
        before=[verdict], after=[Section("Setup", _setup_section(result))],
        figures=[FigureFile(path, FIGURE_CAPTIONS.get(name, name))
                 for name, path in figures.items()],
        figures_note=note, figure_errors=result.figure_errors, end=_beside(result),
        method=[*_METHOD[:3], *_paper_note(), *_METHOD[3:]], charts=False, summary_json=False,
        page_title=f"fuzzydwa compare: {sc.name}" + (f" ({wline})" if wline else ""))
    md, page = files[0], files[1]
    return page, md
