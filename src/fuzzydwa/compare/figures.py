"""The comparison's own figures: the summary of its runs, and the differences behind its verdict.

Drawn with the helpers of :mod:`fuzzydwa.viz.plots` (colours, titles, legends); they live here,
beside the summary and the verdict they draw, so the figure layer never imports a study.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from fuzzydwa.compare.verdict import Verdict
from fuzzydwa.study.summary import GroupSummary
from fuzzydwa.viz.plots import fit_title, legend_below, new_figure, planner_colors

__all__ = ["plot_summary", "plot_differences"]


def plot_summary(summary: Mapping[str, GroupSummary], *,
                 records: Sequence[Mapping[str, Any]] | None = None,
                 title: str | None = None) -> Figure:
    """Success rate (with its 95% Wilson interval) and time and path length per planner.

    With ``records`` (one mapping per run: ``planner``, ``seed``, ``status``, ``success`` and
    the metrics) every run is a point: filled for successful runs, hollow grey for runs that
    finished without success (not in the means); the black bar is the mean over the successful
    runs. Without records, bars of the means ± one standard deviation.
    """
    names = list(summary)
    pal = planner_colors(names)
    colors = [pal[n] for n in names]
    fig = new_figure(max(9.0, 1.2 * len(names) * 3), 3.8)
    axes = fig.subplots(1, 3, squeeze=False)[0]
    x = np.arange(len(names))
    ax = axes[0]
    rates = [summary[n].value("success_rate") for n in names]
    cis = [summary[n].success for n in names]
    heights = [float(v) if v is not None else 0.0 for v in rates]
    lo = [max(0.0, h - ci.low) if ci.defined else 0.0 for h, ci in zip(heights, cis, strict=True)]
    hi = [max(0.0, ci.high - h) if ci.defined else 0.0 for h, ci in zip(heights, cis,
                                                                         strict=True)]
    ax.bar(x, heights, color=colors, yerr=[lo, hi], capsize=4, edgecolor="black", lw=0.6)
    for xi, n in zip(x, names, strict=True):
        s = summary[n]
        ax.annotate(f"{s.successes}/{s.runs}", (xi, min(1.0, heights[xi] + hi[xi])),
                    xytext=(0, 3), textcoords="offset points", ha="center", fontsize=8)
    ax.set_ylim(0, 1.15)
    ax.set_ylabel("success rate (-), 95% Wilson")
    specs = (("time_s", "time (s)"), ("path_length_m", "path length (m)"))
    rng = np.random.default_rng(0)  # jitter only; fixed so the figure is reproducible
    shown_fail = False
    for ax, (key, label) in zip(axes[1:], specs, strict=True):
        for xi, n in zip(x, names, strict=True):
            mean = summary[n].value(key)
            if records is not None:
                mine = [r for r in records if r.get("planner") == n
                        and r.get("status", "ok") == "ok" and r.get(key) is not None]
                good = [float(r[key]) for r in mine if r.get("success")]
                bad = [float(r[key]) for r in mine if not r.get("success")]
                if bad:
                    shown_fail = True
                    ax.plot(xi + rng.uniform(-0.18, 0.18, len(bad)), bad, ls="", marker="o",
                            mfc="none", mec="grey", ms=5, zorder=3)
                if good:
                    ax.plot(xi + rng.uniform(-0.18, 0.18, len(good)), good, ls="",
                            marker="o", color=colors[xi], mec="black", mew=0.4, ms=5,
                            alpha=0.85, zorder=4)
                if mean is not None:
                    ax.plot([xi - 0.3, xi + 0.3], [mean, mean], color="black", lw=2.2,
                            zorder=5)
            else:
                err = summary[n].spread(key)
                ax.bar(xi, mean or 0.0, color=colors[xi], yerr=err or 0.0, capsize=4,
                       edgecolor="black", lw=0.6)
            ax.annotate("n/a" if mean is None else f"{mean:.1f}", (xi, 1.0),
                        xycoords=("data", "axes fraction"), xytext=(0, -12),
                        textcoords="offset points", ha="center", fontsize=8)
        ax.margins(y=0.15)
        ax.set_ylabel(label)
    for ax in axes:
        ax.set_xticks(x, names, rotation=15)
        ax.set_xlim(-0.6, len(names) - 0.4)
        ax.grid(alpha=0.3, axis="y")
    if records is not None:
        handles: list[Artist] = [
            Line2D([], [], ls="", marker="o", color="grey", mec="black", mew=0.4,
                   label="successful run"),
            Line2D([], [], color="black", lw=2.2, label="mean over successful runs")]
        if shown_fail:
            handles.insert(1, Line2D([], [], ls="", marker="o", mfc="none", mec="grey",
                                     label="failed run (not in the mean)"))
        legend_below(fig, handles, 3)
    if title:
        fit_title(fig, title)
    return fig


def plot_differences(verdict: Verdict, *, title: str | None = None) -> Figure:
    """The paired differences behind each claim: one row per baseline, one panel per metric.

    Points are the per-seed differences ``subject - baseline`` over the distinct seeds on which
    both succeeded; the thick line is the 95% bootstrap interval of their mean (the marker),
    the vertical line zero. Left of zero is the paper's direction (the subject lower). Each row
    is labelled with its verdict.
    """
    metrics = [m for m in ("time_s", "path_length_m")
               if any(c.stats.metric == m for c in verdict.claims)]
    baselines = verdict.baselines()
    pal = planner_colors([verdict.subject, *baselines])
    fig = new_figure(5.2 * max(len(metrics), 1), 1.0 + 0.9 * max(len(baselines), 1))
    axes = fig.subplots(1, max(len(metrics), 1), squeeze=False)[0]
    units = {"time_s": ("time", "s"), "path_length_m": ("path length", "m")}
    rng = np.random.default_rng(0)
    for ax, m in zip(axes, metrics, strict=False):
        word, unit = units[m]
        for row, b in enumerate(baselines):
            c = verdict.find(b, m)
            y = len(baselines) - 1 - row
            if c is None:
                continue
            st = c.stats
            if st.n:
                d = np.asarray(st.subject_values) - np.asarray(st.baseline_values)
                ax.plot(d, y + rng.uniform(-0.15, 0.15, len(d)), ls="", marker="o", ms=4,
                        color=pal[b], alpha=0.7, zorder=3)
                iv = st.difference
                ax.plot([iv.low, iv.high], [y + 0.28, y + 0.28], color="black", lw=3,
                        solid_capstyle="butt", zorder=4)
                ax.plot(iv.estimate, y + 0.28, ls="", marker="D", color="black", ms=5,
                        zorder=5)
            ax.annotate(c.label, (1.0, y), xycoords=("axes fraction", "data"),
                        xytext=(4, 0), textcoords="offset points", va="center", fontsize=8)
        ax.axvline(0.0, color="grey", lw=1.0)
        ax.set_yticks(range(len(baselines)), [f"vs {b}" for b in baselines[::-1]])
        ax.set_ylim(-0.6, len(baselines) - 0.3)
        ax.set_xlabel(f"{word}: {verdict.subject} − baseline ({unit}); < 0: "
                      f"{verdict.subject} {'faster' if m == 'time_s' else 'shorter'}")
        ax.grid(alpha=0.3, axis="x")
    if title:
        fit_title(fig, title)
    return fig
