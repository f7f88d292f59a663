"""The study report of ``fuzzydwa tune``: markdown, JSON and three figures.

* ``history.png``: each trial's objective (pruned trials at their last running mean; trials
  that broke the constraint, a collision, in red), the best collision-free so far, and the
  paper's trial.
* ``importance.png``: parameter importances (``optuna.importance``; fANOVA when scikit-learn is
  installed, else PED-ANOVA, which needs nothing more), the 20 largest.
* ``membership.png`` (fuzzy-dwa): the five variables' membership functions, paper dashed, tuned
  solid.
* ``report.md``: the study in numbers, then the infeasible trials (which runs collided), then
  the holdout comparison when there is one (also ``holdout.md``; collisions first), then every
  changed parameter against the paper's value and the rule table side by side (mppi: its
  critics' weights and temperature against nav2_bringup's).
* ``study.json``: the same numbers, machine-readable.
"""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path
from typing import Any

import optuna
from matplotlib.figure import Figure
from optuna.trial import TrialState

from fuzzydwa.fuzzy import OUTPUT_NAMES, FuzzyWeightController
from fuzzydwa.tune.session import HoldoutReport, TuneOptions, TuneResult
from fuzzydwa.tune.space import SET_NAMES, Value, paper_values
from fuzzydwa.tune.trials import best_feasible, infeasible_trials, violation

__all__ = ["write_report", "importances", "holdout_markdown"]


def importances(study: optuna.Study) -> tuple[dict[str, float], str]:
    """Parameter importances of the complete trials, and the evaluator's name (or why none)."""
    complete = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,))
    if len(complete) < 3:
        return {}, f"needs at least 3 complete trials (has {len(complete)})"
    try:
        import sklearn  # noqa: F401

        evaluator: Any = optuna.importance.FanovaImportanceEvaluator(seed=0)
        name = "fANOVA"
    except ImportError:
        evaluator = optuna.importance.PedAnovaImportanceEvaluator()
        name = "PED-ANOVA"
    try:
        out = optuna.importance.get_param_importances(study, evaluator=evaluator)
    except Exception as exc:  # too few distinct values, all trials equal, ...
        return {}, f"{name} failed: {type(exc).__name__}: {exc}"
    return {k: float(v) for k, v in out.items()}, name


def _history_png(path: Path, study: optuna.Study, paper_value: float | None) -> None:
    fig = Figure(figsize=(7, 3.6), layout="constrained")
    ax = fig.add_subplot()
    done = [t for t in study.trials if t.state == TrialState.COMPLETE]
    ok = [t for t in done if violation(t) == 0.0]
    bad = [t for t in done if violation(t) != 0.0]
    pruned = [t for t in study.trials if t.state == TrialState.PRUNED and t.intermediate_values]
    ax.scatter([t.number for t in ok], [float(t.value or 0.0) for t in ok], s=14,
               label="complete")
    if bad:
        ax.scatter([t.number for t in bad], [float(t.value or 0.0) for t in bad], s=22,
                   marker="x", color="red", label="infeasible (collided)")
    if pruned:
        ax.scatter([t.number for t in pruned],
                   [t.intermediate_values[max(t.intermediate_values)] for t in pruned],
                   s=14, marker="x", color="0.6", label="pruned (running mean)")
    best, xs, ys = -math.inf, [], []
    for t in sorted(ok, key=lambda t: t.number):
        best = max(best, float(t.value or -math.inf))
        xs.append(t.number)
        ys.append(best)
    if xs:
        ax.step(xs, ys, where="post", color="C2", label="best collision-free so far")
    if paper_value is not None:
        ax.axhline(paper_value, color="k", linestyle="--", linewidth=1, label="paper")
    ax.set_xlabel("trial")
    ax.set_ylabel("objective")
    ax.legend(fontsize=8)
    fig.savefig(path, dpi=110)


def _importance_png(path: Path, imp: dict[str, float], name: str) -> None:
    items = list(imp.items())[:20][::-1]
    fig = Figure(figsize=(7, 0.28 * max(len(items), 3) + 1.0), layout="constrained")
    ax = fig.add_subplot()
    if items:
        ax.barh([k for k, _ in items], [v for _, v in items])
        ax.set_xlabel(f"importance ({name})")
    else:
        ax.text(0.5, 0.5, f"no importances: {name}", ha="center", va="center")
        ax.set_axis_off()
    ax.tick_params(axis="y", labelsize=7)
    fig.savefig(path, dpi=110)


def _membership_png(path: Path, paper: FuzzyWeightController,
                    tuned: FuzzyWeightController) -> None:
    import numpy as np

    fig = Figure(figsize=(10, 5.2), layout="constrained")
    axes = fig.subplots(2, 3).ravel()
    for ax, (pv, tv) in zip(axes, zip((*paper.inputs, *paper.outputs),
                                       (*tuned.inputs, *tuned.outputs), strict=True),
                            strict=False):
        xs = np.linspace(*tv.domain, 400)
        for k, (pm, tm) in enumerate(zip(pv.sets, tv.sets, strict=True)):
            ax.plot(xs, pm(xs), color=f"C{k}", linestyle="--", linewidth=1, alpha=0.6)
            ax.plot(xs, tm(xs), color=f"C{k}", linewidth=1.8, label=tm.name)
        ax.set_title(tv.name, fontsize=10)
        ax.set_ylim(-0.02, 1.05)
        ax.legend(fontsize=7)
    axes[-1].set_axis_off()
    axes[-1].text(0.05, 0.5, "dashed: paper\nsolid: tuned", fontsize=10)
    fig.savefig(path, dpi=110)


def _fmt(v: Value | None) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    return "" if v is None else str(v)


def _ci(est: float, low: float, high: float, pct: bool = False) -> str:
    if not math.isfinite(est):
        return "n/a"
    if pct:
        return f"{est:+.1%} [{low:+.1%}, {high:+.1%}]"
    return f"{est:+.4f} [{low:+.4f}, {high:+.4f}]"


def holdout_markdown(h: HoldoutReport) -> list[str]:
    """The holdout comparison as markdown lines: the verdict and the collisions, then the table."""
    def runs(names: tuple[str, ...]) -> str:
        return ", ".join(names) if names else "none"

    verdict = h.verdict_line()
    lines = [f"**{verdict[0].upper() + verdict[1:]}.**", "",
             f"Held-out runs that broke the constraint (no run with {h.constraint}): "
             f"paper {len(h.paper_violations)} of {h.runs} ({runs(h.paper_violations)}), "
             f"tuned {len(h.tuned_violations)} of {h.runs} ({runs(h.tuned_violations)}).", ""]
    if h.not_better:
        lines += ["`best.yaml` is written all the same (its header says this): use it knowing "
                  "that it is less safe than the paper's controller on these worlds.", ""]
    lines += [f"Held out: {h.label}; {h.worlds} worlds, {h.runs} runs per controller. "
              f"Intervals: {h.confidence:.0%} percentile bootstrap (paired over runs for the "
              "difference).", "",
              "| metric | paper | tuned | tuned − paper [95 % CI] | verdict |",
              "|---|---|---|---|---|"]
    for r in h.rows:
        pct = r.metric in ("success", "collided runs") or r.metric.startswith("runs closer")

        def one(i: Any, pct: bool = pct) -> str:
            if not math.isfinite(i.estimate):
                return "n/a"
            return f"{i.estimate:.1%}" if pct else f"{i.estimate:.4f}"

        lines.append(f"| {r.metric} | {one(r.paper)} | {one(r.tuned)} | "
                     f"{_ci(r.diff.estimate, r.diff.low, r.diff.high, pct)} | {r.verdict} |")
    return lines


def _infeasible_markdown(study: optuna.Study, constraint: str) -> list[str]:
    """The section on the trials that cannot be best, before anything else of the study."""
    bad = infeasible_trials(study)
    done = study.get_trials(deepcopy=False, states=(TrialState.COMPLETE, TrialState.PRUNED))
    lines = ["## Infeasible trials (constraint: no run with " + constraint + ")", ""]
    if not bad:
        return lines + [f"None: no training run of the {len(done)} finished trials broke the "
                        "constraint.", ""]
    lines += [f"**{len(bad)} of {len(done)} finished trials were infeasible** and could not be "
              "the best, whatever they scored: a collision is not a cheaper failure than a "
              "timeout (both score 0, so the score alone would have ranked them). Pruned "
              "trials count the runs they did before they were stopped.", "",
              "| trial | state | objective | violating runs | which (world, seed) |",
              "|---|---|---|---|---|"]
    for t in bad:
        n = violation(t)
        value = f"{t.value:.4f}" if t.value is not None else "(pruned)"
        listed = [str(v) for v in t.user_attrs.get("violations", [])]
        runs = "; ".join(listed)
        if n is not None and n > len(listed):
            runs += ("; " if runs else "") + (
                f"{int(n) - len(listed)} more" if listed
                else "not recorded (a study made before collisions were a constraint)")
        tag = " (paper)" if t.user_attrs.get("paper") else ""
        lines.append(f"| {t.number}{tag} | {t.state.name.lower()} | {value} | "
                     f"{'unknown' if n is None else int(n)} | {runs or 'n/a'} |")
    return lines + [""]


def _controller_markdown(out: Path, lines: list[str], result: TuneResult) -> Path:
    """Append fuzzy-dwa's rules and membership breakpoints (paper → tuned) to ``lines``.

    Draws ``membership.png`` and returns its path.
    """
    mem = out / "membership.png"
    paper_all = paper_values()
    tuned_ctrl = result.plan.space.controller(result.best_values)
    paper_ctrl = FuzzyWeightController.paper()
    _membership_png(mem, paper_ctrl, tuned_ctrl)
    lines += ["## Rules (alpha, beta, gamma): paper → tuned", "",
              "| dist_goal | dist_obstacle | paper | tuned |", "|---|---|---|---|"]
    for dg, do in itertools.product(SET_NAMES, SET_NAMES):
        pa = "/".join(str(paper_all[f"rule.{dg}.{do}.{o}"]) for o in OUTPUT_NAMES)
        tu = "/".join(str(result.best_values[f"rule.{dg}.{do}.{o}"]) for o in OUTPUT_NAMES)
        lines.append(f"| {dg} | {do} | {pa} | {'**' + tu + '**' if tu != pa else tu} |")
    lines += ["", "## Membership functions (breakpoints t1, t2, t3)", "",
              "| variable | domain | paper | tuned |", "|---|---|---|---|"]
    for pv, tv in zip((*paper_ctrl.inputs, *paper_ctrl.outputs),
                      (*tuned_ctrl.inputs, *tuned_ctrl.outputs), strict=True):
        def bp(v: Any) -> str:
            return ", ".join(f"{x:.3f}" for x in v.sets[1].points)
        lines.append(f"| {tv.name} | [{tv.domain[0]:g}, {tv.domain[1]:g}] | {bp(pv)} | "
                     f"{bp(tv)} |")
    lines += ["", "![membership functions](membership.png)", ""]
    return mem


def write_report(out: Path, result: TuneResult, options: TuneOptions) -> list[Path]:
    """Write report.md, study.json and the figures into ``out``; return the paths."""
    study, plan, space = result.study, result.plan, result.plan.space
    trials = study.trials
    states = {s.name.lower(): sum(t.state == s for t in trials) for s in TrialState}
    files: list[Path] = []
    hist = out / "history.png"
    _history_png(hist, study, result.paper_value)
    files.append(hist)
    best = best_feasible(study)
    lo, hi = plan.seeds_per_world
    seeds = f"{lo}" if lo == hi else f"{lo} to {hi}"
    lines = [
        f"# fuzzydwa tune: study '{study.study_name}'", "",
        f"- training campaign: `{plan.campaign.source}`, {plan.n_worlds} worlds x {seeds} "
        f"seed{'s' if hi > 1 else ''}, {len(plan.train)} runs per trial; planner "
        f"`{plan.planner}`",
        f"- constraint: no training run with {plan.constraint.key}; a trial with one is "
        "infeasible and never the best, whatever it scores",
        f"- objective: **{plan.objective.name}**"
        + (f" (collision penalty {plan.objective.collision_penalty:g})"
           if plan.objective.name == "success" else "")
        + f"; sampler {options.sampler} (seed {options.seed}); pruner {options.pruner}",
        f"- search space: {len(space.searched)} parameters searched, {len(space.fixed)} fixed",
        f"- trials: {len(trials)} ({states['complete']} complete, {states['pruned']} pruned, "
        f"{states['fail']} failed, {states['running']} running, {states['waiting']} waiting)",
        f"- this invocation: {result.session.trials} trials in {result.session.wall_s / 60:.1f} "
        f"min on {result.session.slots} worker slots"
        + (f" = {result.session.trials_per_min:.2f} trials/min"
           if result.session.trials else ""),
        (f"- best collision-free: trial #{best.number}, objective {best.value:.4f}"
         + (f"; {space.tunable.baseline} (trial 0): {result.paper_value:.4f}"
            if result.paper_value is not None else "")
         if best is not None else "- best: **none**: no complete trial is free of "
         f"{plan.constraint.key}; no `best.yaml` written"),
    ]
    if best is not None and plan.planner == "fuzzy-dwa":
        lines.append(f"- best controller: `best.yaml` (use `--controller {out / 'best.yaml'}` or "
                     "`controller: best.yaml`)")
    elif best is not None:
        lines.append(f"- best parameters: `best.yaml` (the `params:` of a `{plan.planner}` "
                     "planner entry in a campaign)")
    lines += [""] + _infeasible_markdown(study, plan.constraint.key) + [
        "![history](history.png)", ""]
    if result.holdout is not None:
        lines += ["## Holdout", ""] + holdout_markdown(result.holdout) + [""]
    md = out / "report.md"
    if best is None:
        md.write_text("\n".join(lines), encoding="utf-8")
        return [*files, md]
    imp, imp_name = importances(study)
    imp_png = out / "importance.png"
    _importance_png(imp_png, imp, imp_name)
    files.append(imp_png)
    if plan.planner == "fuzzy-dwa":
        files.append(_controller_markdown(out, lines, result))
    lines += ["## Other parameters" if plan.planner == "fuzzy-dwa" else "## Parameters", "",
              f"| parameter | {'paper' if plan.planner == 'fuzzy-dwa' else 'nav2_bringup'} | "
              "tuned | searched in |", "|---|---|---|---|"]
    searched = {p.name: p for p in space.searched}
    for p in space.tunable.parameters:
        if p.group in ("rules", "membership"):
            continue
        rng = searched.get(p.name)
        where = f"[{rng.low:g}, {rng.high:g}]" + (" log" if rng.log else "") if rng else "fixed"
        lines.append(f"| {p.name} | {_fmt(p.paper)} | {_fmt(result.best_values[p.name])} | "
                     f"{where} |")
    lines += ["", f"## Parameter importances ({imp_name})", ""]
    if imp:
        lines += ["| parameter | importance |", "|---|---|"]
        lines += [f"| {k} | {v:.3f} |" for k, v in list(imp.items())[:20]]
        lines += ["", "![importances](importance.png)"]
    else:
        lines.append(f"None: {imp_name}.")
    lines.append("")
    md.write_text("\n".join(lines), encoding="utf-8")
    files.append(md)
    if result.holdout is not None:
        hmd = out / "holdout.md"
        hmd.write_text("\n".join(["# Holdout: paper vs tuned (collisions first)", ""]
                                 + holdout_markdown(result.holdout) + [""]), encoding="utf-8")
        files.append(hmd)
    summary = {
        "study": study.study_name, "file": str(options.study), "campaign": plan.campaign.name,
        "planner": plan.planner, "objective": plan.objective.name, "trials": states,
        "constraint": plan.constraint.key,
        "infeasible": [{"trial": t.number, "state": t.state.name.lower(), "value": t.value,
                        "violating_runs": violation(t),
                        "runs": list(t.user_attrs.get("violations", []))}
                       for t in infeasible_trials(study)],
        "session": {"trials": result.session.trials, "wall_s": round(result.session.wall_s, 3),
                    "slots": result.session.slots,
                    "trials_per_min": (round(result.session.trials_per_min, 3)
                                       if result.session.trials else None)},
        "best": {"trial": best.number, "value": best.value,
                 "params": {k: result.best_values[k] for k in sorted(result.best_values)}},
        "paper_value": result.paper_value,
        "importances": imp, "importance_evaluator": imp_name,
        "holdout": result.holdout.to_dict() if result.holdout is not None else None,
    }
    sj = out / "study.json"
    sj.write_text(json.dumps(summary, indent=2, allow_nan=False), encoding="utf-8")
    files.append(sj)
    return files

