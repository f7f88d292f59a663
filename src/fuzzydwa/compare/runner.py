"""The paper's comparison: every planner on every seed of one scenario, summarised and judged.

:func:`compare` is a study of one scenario (the study layer, :mod:`fuzzydwa.study`): it runs
every planner on every seed in this process (:func:`fuzzydwa.study.run.run_record`, the one
progress bar of :mod:`fuzzydwa.study.progress`), keeps the episodes for its figures, summarises
the records (:func:`fuzzydwa.study.summary.summarise`) and computes the verdict on the paper's
claims (:mod:`fuzzydwa.compare.verdict`). The scenario is anything the project accepts
(:class:`~fuzzydwa.scenario.build.ScenarioLike`): a bundled name, a YAML path, a reference of
any source kind ``bench`` takes (``scenario:``, ``random:``, ``barn:``, ``ros:``,
``movingai:``, with the options of that kind's campaign entry) or a loaded scenario. With
``out_dir`` it writes:

* ``metrics.csv`` and ``metrics.json``: one record per run with ``planner``, ``seed``,
  ``scenario``, ``outcome``, ``status`` (``"ok"`` or ``"error"``), ``error`` (the message, or
  empty) and the metric keys of ``run.json`` (:data:`~fuzzydwa.sim.episode.METRIC_KEYS`), then
  a source's own (``barn_score``). They are rewritten after every run, so an interrupted
  comparison keeps what finished.
* ``summary.json``: ``{planner: {metric: mean, ..., "success_rate": rate, "success_rate_low",
  "success_rate_high"}}``; ``summary_std.json``: the spreads, same layout, plus ``runs``,
  ``errors``, ``successes``, ``distinct_runs``, ``distinct_successes`` and ``n`` (runs per
  mean); ``verdict.json``: every claim's verdict with its interval, n and sign-test p-value.
* figures (PNG): the showcase seed (trajectories, snapshots, attitude, velocities, weights;
  a typical run: the subject's median run by time, :meth:`CompareResult.showcase`),
  ``seeds.png`` (small multiples of the figure seeds: by default the showcase seed and every
  seed on which a planner failed), ``summary.png`` (per-seed points) and ``differences.png`` (the
  paired differences behind the verdict); GIFs with ``animate=True``; ``viewer.html``;
  ``report.html`` and ``report.md`` (the study layer's writer with this comparison's sections,
  :mod:`.sections`).

The numbers follow the study layer's rules (:mod:`fuzzydwa.study.summary`): success over every
run (a run that raised is a failure) with a 95% Wilson interval; collisions over the runs that
finished; time, length and every other metric over the **successful runs only**, so a run that
timed out never makes a planner look faster or shorter; identical replays once. The verdict
pairs runs by seed (:mod:`fuzzydwa.compare.verdict`).

Compute time: before the timed runs every planner runs :data:`WARMUP_CYCLES` untimed cycles on
the first seed (its own planner object, thrown away), so numba's compilation or cache loading
is not part of ``compute_ms_per_cycle_mean`` of the first episode.

A run that raises is recorded (status ``"error"`` and its message) and the comparison goes on;
a figure that fails to render is reported in ``CompareResult.figure_errors`` and in the report.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from fuzzydwa.compare.outcome import CompareResult
from fuzzydwa.compare.verdict import N_BOOT, SUBJECT, compute_verdict, scenario_kind
from fuzzydwa.config import RobotConfig
from fuzzydwa.errors import ConfigError, PlannerError
from fuzzydwa.planning.core.base import innermost
from fuzzydwa.planning.parts.weighting import FixedWeights, FuzzyWeights
from fuzzydwa.planning.presets.local import SampledLocalPlanner
from fuzzydwa.scenario.build import (
    ScenarioLike,
    ScenarioView,
    is_reference,
    load_scenario,
    scenario_hooks,
    with_realism,
    with_robot,
)
from fuzzydwa.scenario.selection import Selection, parse_seeds
from fuzzydwa.sim.episode import Episode
from fuzzydwa.sim.simulator import SimSetup, Simulator, replay_crowd
from fuzzydwa.study.progress import Progress
from fuzzydwa.study.records import stable_hash, write_json, write_runs
from fuzzydwa.study.run import run_record
from fuzzydwa.study.summary import planner_means_json, planner_spreads_json, summarise

__all__ = [
    "CompareResult",
    "compare",
    "default_planners",
    "default_seed_count",
    "figure_seed_list",
    "weights_label",
    "PAPER_SEEDS",
    "OTHER_SEEDS",
    "WARMUP_CYCLES",
    "write_outputs",
]

_log = logging.getLogger(__name__)

PAPER_SEEDS = 20
"""Default number of seeds on the paper's scenarios (``paper-one-way``, ``paper-round-trip``)."""

OTHER_SEEDS = 5
"""Default number of seeds on any other scenario (a quick look, not a verdict)."""

WARMUP_CYCLES = 3
"""Untimed cycles each planner runs on the first seed before the timed runs."""


def default_planners() -> list[str]:
    """The paper's three planners, in the paper's table order."""
    return ["dwa", "astar-dwa", SUBJECT]


def default_seed_count(scenario_name: str) -> int:
    """:data:`PAPER_SEEDS` for the paper's scenarios, :data:`OTHER_SEEDS` for the others."""
    return PAPER_SEEDS if scenario_kind(scenario_name) is not None else OTHER_SEEDS


def weights_label(planner: Any) -> str:
    """A planner's evaluation weights in words: ``"α, β, γ = 0.08, 0.2, 0.1"``, ``"fuzzy"``.

    Reads the planner that will run (through the recovery layer); empty for a planner without
    a weight policy.
    """
    inner = innermost(planner)
    w = inner.weighting if isinstance(inner, SampledLocalPlanner) else None
    if isinstance(w, FixedWeights) and w.by_name:
        if tuple(w.by_name) == ("heading", "clearance", "velocity"):
            return "α, β, γ = " + ", ".join(f"{v:g}" for v in w.by_name.values())
        return ", ".join(f"{k} {v:g}" for k, v in w.by_name.items())
    if isinstance(w, FuzzyWeights):
        return "fuzzy weights"
    return type(w).__name__ if w is not None else ""


def figure_seed_list(spec: Sequence[int] | str | None, seeds: Sequence[int],
                     failed: Sequence[int], showcase: int | None = None) -> tuple[int, ...]:
    """The seeds the small multiples show.

    Args:
        spec: ``"default"`` (or None): the showcase seed plus every seed on which a planner
            failed; ``"all"``; ``"none"``; or explicit seeds (each must be among ``seeds``).
        seeds: the seeds run, in order.
        failed: seeds on which some planner did not succeed.
        showcase: the showcase seed (:meth:`CompareResult.showcase_seed`; None: the first
            seed).

    Raises:
        ConfigError: an explicit seed that was not run, or an unknown word.
    """
    if spec is None or spec == "default":
        first = showcase if showcase is not None and showcase in seeds else \
            (seeds[0] if seeds else None)
        want = {first, *failed} if first is not None else set(failed)
        return tuple(s for s in seeds if s in want)
    if isinstance(spec, str):
        if spec == "all":
            return tuple(seeds)
        if spec == "none":
            return ()
        raise ConfigError(f"figure seeds must be 'default', 'all', 'none' or seeds, got "
                          f"'{spec}'", "figure_seeds")
    out = tuple(int(s) for s in spec)
    missing = [s for s in out if s not in seeds]
    if missing:
        raise ConfigError(f"figure seeds {missing} were not run (seeds: "
                          f"{', '.join(str(s) for s in seeds)})", "figure_seeds")
    return tuple(dict.fromkeys(out))


def _planner_list(planners: Sequence[str] | str | None) -> tuple[str, ...]:
    if planners is None:
        return tuple(default_planners())
    items = [p.strip() for p in planners.split(",")] if isinstance(planners, str) \
        else [str(p).strip() for p in planners]
    items = [p for p in items if p]
    if not items:
        raise PlannerError("no planners given", "planners")
    if len(set(items)) != len(items):
        raise PlannerError(f"planners repeat: {', '.join(items)}", "planners")
    return tuple(items)


def _baseline(names: Sequence[str], subject: str) -> str:
    """The results table's baseline: ``dwa``, else the first planner that is not the subject."""
    if "dwa" in names:
        return "dwa"
    return next((n for n in names if n != subject), names[0])


def compare(scenario: str | Path | ScenarioLike,
            planners: Sequence[str] | str | None = None,
            seeds: Selection | Sequence[int] | None = None, *,
            out_dir: str | Path | None = None,
            animate: bool = False, progress: bool = True,
            planner_params: Mapping[str, Mapping[str, Any]] | None = None,
            common_params: Mapping[str, Any] | None = None, robot: RobotConfig | None = None,
            realism: Any = None,
            subject: str = SUBJECT, figures: bool = True,
            figure_seeds: Sequence[int] | str | None = "default",
            warmup: bool = True, record_rollouts: bool = False) -> CompareResult:
    """Run every planner on every seed of ``scenario`` and judge the paper's claims.

    Args:
        scenario: a bundled name, a YAML path, a source reference (``random:0``,
            ``barn:DIR/world_000.npy``, ...) or a loaded scenario (:class:`ScenarioLike`).
        planners: planner names (a list or ``"a,b,c"``); default: the paper's three planners
            that are registered, else every registered planner.
        seeds: a count N (seeds 0..N-1), a selection like ``"0-9"`` or ``"0,3,5"``
            (:mod:`fuzzydwa.scenario.selection`) or explicit seeds; default: the seeds the
            reference names (``random:0?seeds=0-9``), else :func:`default_seed_count` (20 on
            the paper's scenarios, 5 elsewhere).
        out_dir: write tables, figures and ``report.html`` here (nothing is written when None).
        animate: also write one GIF per planner (needs ``out_dir``).
        progress: show a progress bar on stderr.
        planner_params: per-planner parameter overrides, e.g. ``{"dwa": {"weights": (0.05,
            0.2, 0.1)}}``, on top of the scenario's ``planner_params``.
        common_params: parameter overrides for every planner, under ``planner_params``
            (``{"recovery": {"enabled": False}}`` runs every planner without the recovery
            layer).
        robot: replaces the scenario's whole robot (e.g. a preset of
            :data:`fuzzydwa.config.ROBOT_PRESETS`).
        realism: replaces the scenario's realism (a preset name or a mapping over one,
            :mod:`fuzzydwa.sim.realism`).
        subject: the planner the claims are about (the paper's ``fuzzy-dwa``).
        figures: render figures (and GIFs) when writing; tables, summaries and the report are
            always written.
        figure_seeds: the seeds of the small multiples (``seeds.png``): ``"default"`` (the
            showcase seed and every seed on which a planner failed), ``"all"``, ``"none"`` or
            explicit seeds.
        warmup: run :data:`WARMUP_CYCLES` untimed cycles of each planner before the timed runs
            (so compile time is not in the first episode's compute time).
        record_rollouts: keep every evaluated rollout of every cycle on the episodes
            (``Episode.rollouts``) for the episode viewer (``viewer.html``); results are the
            same either way.

    Returns:
        The records, summaries and verdict; ``files`` names what was written.

    Raises:
        PlannerError: an unknown planner or invalid parameters (checked before any run).
        ScenarioError: the scenario cannot be loaded.
        ConfigError: invalid seeds or figure seeds, seeds given both in the reference and
            here, or ``animate`` without ``out_dir``.
    """
    sc: ScenarioLike = load_scenario(scenario) if isinstance(scenario, str | Path) else scenario
    sc = with_realism(with_robot(sc, robot), realism)
    names = _planner_list(planners)
    own = scenario_hooks(sc).default_seeds
    if seeds is not None and own:
        raise ConfigError("the reference names its own seeds (?seeds=...): give them there or "
                          "with --seeds, not both", "seeds")
    seed_list = tuple(own) if own and seeds is None else parse_seeds(
        default_seed_count(sc.name) if seeds is None else seeds)
    if not isinstance(figure_seeds, str) and figure_seeds is not None:
        figure_seed_list(figure_seeds, seed_list, ())  # unknown seeds fail before any run
    params = {k: dict(v) for k, v in (planner_params or {}).items()}
    for k in params:
        if k not in names:
            raise PlannerError(f"parameters given for '{k}', which is not among the planners "
                               f"({', '.join(names)})", "planner_params")
    if common_params:
        params = {n: {**common_params, **params.get(n, {})} for n in names}
    if animate and out_dir is None:
        raise ConfigError("animate needs an output directory", "animate")
    weights = {}
    for name in names:  # fail fast on unknown names and invalid parameters
        weights[name] = weights_label(sc.planner(name, params.get(name)))
    sc.setup(seed_list[0])  # and on a scenario that cannot run at all (goal unreachable, ...)
    out = Path(out_dir) if out_dir is not None else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)

    warmup_s = _warm_up(sc, names, params, seed_list[0]) if warmup else 0.0
    runs = []
    text = str(scenario) if isinstance(scenario, str | Path) else sc.name
    where = {"campaign": sc.name, "source": sc.name, "world": sc.name,
             "source_kind": text.partition(":")[0] if is_reference(text) else "scenario",
             "source_hash": stable_hash(text)}
    run_sc: ScenarioLike = _RecordingScenario(sc) if record_rollouts else sc
    t_start = time.perf_counter()
    jobs = [(s, p) for s in seed_list for p in names]
    with Progress(progress, sc.name, len(jobs)) as bar:
        for seed, name in jobs:
            bar.running(f"{name} seed {seed}")
            rec = run_record(lambda: run_sc, name, seed, params.get(name), keep_episode=True,
                             record_obstacles=True, **where)
            if not rec.ok:  # recorded; the comparison goes on
                _log.warning("%s on seed %d failed: %s", name, seed, rec.error)
                _log.debug("%s", rec.traceback)
            runs.append(rec)
            bar.finished(rec)
            if out is not None:
                write_runs(out, runs)
    wall = time.perf_counter() - t_start
    study = summarise(runs, name=sc.name, planners=names, sources=[sc.name], n_boot=N_BOOT,
                      baseline=_baseline(names, subject))
    verdict = compute_verdict(sc.name, [r.row() for r in runs], names, subject=subject)
    result = CompareResult(sc, names, seed_list, runs, study, verdict, subject, params,
                           wall_s=wall, weights=weights, warmup_s=warmup_s)
    result.figure_seeds = figure_seed_list(figure_seeds, seed_list, result.failed_seeds(),
                                           result.showcase_seed())
    if out is not None:
        write_outputs(result, out, animate=animate, figures=figures)
    return result


def _warm_up(sc: ScenarioLike, names: Sequence[str], params: Mapping[str, Mapping[str, Any]],
             seed: int) -> float:
    """Run a few untimed cycles of every planner (compiles or loads the numba kernels)."""
    t0 = time.perf_counter()
    for name in names:
        try:
            run = Simulator(sc.setup(seed), record_obstacles=False).start()
            planner = sc.planner(name, dict(params.get(name, {})))
            planner.reset(run.problem)
            for _ in range(WARMUP_CYCLES):
                if run.done:
                    break
                run.advance(planner.plan(run.observe()))
        except Exception:  # the timed run reports the error
            _log.debug("warm-up of %s failed", name, exc_info=True)
    return time.perf_counter() - t0


def write_outputs(result: CompareResult, out_dir: str | Path, *, animate: bool = False,
                  figures: bool = True) -> dict[str, Path]:
    """Write tables, summaries, the verdict, figures, GIFs and ``report.html`` to ``out_dir``.

    With ``figures=False`` no figure or GIF is rendered (the report is written without them).

    Tables and summaries are written first; each figure is rendered on its own, so one that
    fails (recorded in ``result.figure_errors``) does not stop the others or the report.

    Returns:
        ``result.files``: every file written, by name.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = result.files
    files["metrics.csv"], files["metrics.json"] = write_runs(out, result.runs)
    for name, data in (("summary.json", planner_means_json(result.summary)),
                       ("summary_std.json", planner_spreads_json(result.summary)),
                       ("verdict.json", result.verdict.to_dict())):
        files[name] = write_json(out / name, data)
    figs: dict[str, Path] = {}
    if figures:
        figs = _render_figures(result, out)
        if animate:
            _render_gifs(result, out)
    _write_viewer(result, out)  # before the report, which links it
    from fuzzydwa.compare.sections import write_report

    files["report.html"], files["report.md"] = write_report(result, out, figs)
    return files


def _showcase(result: CompareResult) -> tuple[int | None, list[Episode]]:
    seed = result.showcase_seed()
    if seed is None:
        return None, []
    eps = [result.episode(p, seed) for p in result.planners]
    return seed, [e for e in eps if e is not None]


def _typical(result: CompareResult) -> str:
    """What the showcase seed is, for a figure title (``": the median of 20 ... by time"``)."""
    show = result.showcase()
    if show is None or show.n == 1:
        return ""
    return f": the median of {show.n} {show.planner} runs by time"


def _setup(result: CompareResult, seed: int, episode: Episode | None = None) -> SimSetup:
    """The setup of ``seed`` (its world, start and goal), from any kind of scenario.

    With ``episode``, its people who react (a crowd) walk as they did in that run
    (:func:`~fuzzydwa.sim.simulator.replay_crowd`); rebuilt from the seed they would stand at
    their starts.
    """
    setup = result.scenario.setup(seed)
    if episode is not None:
        replay_crowd(setup, episode)
    return setup


def _drawn(result: CompareResult, eps: list[Episode]) -> Episode | None:
    """The episode whose people a figure of several planners draws.

    The subject's, else the first: people react to one robot (the GIFs and the viewer show
    each planner's own).
    """
    return next((e for e in eps if e.planner == result.subject), eps[0] if eps else None)


def _render_figures(result: CompareResult, out: Path) -> dict[str, Path]:
    from fuzzydwa.compare import figures
    from fuzzydwa.viz import plots

    seed, eps = _showcase(result)
    sc = result.scenario
    figs: dict[str, Path] = {}
    jobs: list[tuple[str, Any]] = []
    wtag = result.weights_tag()
    wline = f"\n{wtag}" if wtag else ""
    if seed is not None and eps:
        setup = _setup(result, seed, _drawn(result, eps))
        world, goal, radius = setup.world, setup.goal_xy, setup.robot.radius_m
        tag = f"{sc.name}, seed {seed}{_typical(result)}"
        jobs += [
            ("trajectories.png", lambda: plots.plot_trajectories(
                eps, world, goal, robot_radius_m=radius, title=f"Trajectories ({tag}){wline}")),
            ("snapshots.png", lambda: plots.plot_snapshots(
                eps, world, goal, robot_radius_m=radius, title=f"Snapshots ({tag}){wline}")),
            ("attitude.png", lambda: plots.plot_attitude(
                eps, title=f"Attitude angle ({tag}){wline}")),
            ("velocities.png", lambda: plots.plot_velocities(
                eps, title=f"Linear and angular velocity ({tag}){wline}")),
        ]
        sub = result.episode(result.subject, seed)
        if sub is not None:
            jobs.append(("weights.png", lambda: plots.plot_weights(
                sub, title=f"Weights of {result.subject} ({tag})")))
    if result.figure_seeds:
        jobs.append(("seeds.png", lambda: _seed_grid(result, plots, wline)))
    if any(s.runs > s.errors for s in result.summary.values()):
        jobs.append(("summary.png", lambda: figures.plot_summary(
            result.summary, records=result.records(),
            title=f"Success rate and means over successful runs ({sc.name}, "
                  f"{len(result.seeds)} seeds){wline}")))
    if any(c.stats.n for c in result.verdict.claims):
        jobs.append(("differences.png", lambda: figures.plot_differences(
            result.verdict, title=f"Paired differences behind the verdict ({sc.name}){wline}")))
    for name, make in jobs:
        try:
            fig = make()
            figs[name] = plots.save_png(fig, out / name)
            result.files[name] = figs[name]
        except Exception as exc:  # one broken figure must not lose the rest
            _log.warning("figure %s failed", name, exc_info=True)
            result.figure_errors[name] = f"{type(exc).__name__}: {exc}"
    return figs


def _seed_grid(result: CompareResult, plots: Any, wline: str) -> Any:
    panels = []
    for s in result.figure_seeds:
        eps = [e for e in (result.episode(p, s) for p in result.planners) if e is not None]
        setup = _setup(result, s, _drawn(result, eps))
        errors = {r.planner: r.error or "error" for r in result.runs
                  if r.seed == s and not r.ok}
        panels.append(plots.SeedPanel(s, setup.world, setup.goal_xy, eps, errors))
    return plots.plot_seed_grid(panels, robot_radius_m=result.scenario.robot.radius_m,
                                title=f"Every figure seed ({result.scenario.name}){wline}")


def _render_gifs(result: CompareResult, out: Path) -> None:
    from fuzzydwa.viz.animate import animate_episode

    seed, _ = _showcase(result)
    if seed is None:
        return
    setup = _setup(result, seed)
    for p in result.planners:
        ep = result.episode(p, seed)
        if ep is None:
            continue
        name = f"anim_{p}.gif"
        replay_crowd(setup, ep)  # this planner's people
        try:
            info = animate_episode(ep, setup.world, setup.goal_xy, out / name,
                                   robot_radius_m=setup.robot.radius_m)
            result.files[name] = info.path
        except Exception as exc:  # keep the other GIFs and the report
            _log.warning("animation %s failed", name, exc_info=True)
            result.figure_errors[name] = f"{type(exc).__name__}: {exc}"


# --- Episode viewer (fuzzydwa.viz.viewer): viewer.html beside report.html -------------------

class _RecordingScenario(ScenarioView):
    """``scenario`` whose planners record their evaluated rollouts (``--record-rollouts``)."""

    def planner(self, name: str | None = None, overrides: dict[str, Any] | None = None
                ) -> Any:
        from fuzzydwa.planning.presets.local import record_rollouts

        planner = self.inner.planner(name, overrides)
        record_rollouts(planner)
        return planner


def viewer_seed_order(result: CompareResult) -> list[int]:
    """The seeds in the order the viewer embeds them (its size cap drops the last ones).

    The showcase seed, the figure seeds, the seeds on which a planner failed, then the rest.
    """
    first = [result.showcase_seed(), *getattr(result, "figure_seeds", ())]
    failed = getattr(result, "failed_seeds", None)
    first += list(failed()) if callable(failed) else []
    ordered = [s for s in first if s is not None and s in result.seeds]
    return list(dict.fromkeys([*ordered, *result.seeds]))


def _write_viewer(result: CompareResult, out: Path) -> None:
    """Write ``viewer.html`` (recorded in ``result.files``; a failure goes to figure_errors)."""
    from fuzzydwa.viz.viewer import VIEWER_FILE, write_viewer

    episodes = {s: [e for e in (result.episode(p, s) for p in result.planners) if e is not None]
                for s in viewer_seed_order(result)}
    try:
        info = write_viewer(out / VIEWER_FILE, result.scenario, episodes,
                            title=f"Episode viewer: {result.scenario.name}")
        result.files[VIEWER_FILE] = info.path
    except Exception as exc:  # the report and the rest must still be written
        _log.warning("%s failed", VIEWER_FILE, exc_info=True)
        result.figure_errors[VIEWER_FILE] = f"{type(exc).__name__}: {exc}"
