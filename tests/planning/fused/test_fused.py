"""The fused cycle (fuzzydwa.planning.fused.cycle) decides exactly as the named parts do.

Every planner preset is run twice on the same random windows, once fused and once through the
parts (``fuse = False``), and every field of every decision must be equal: static and moving
obstacles, disc and polygon footprints, obstacles predicted or held, windows where braking
meets a moving obstacle (evasive continuations), where nothing is admissible (the fallback),
and robots with and without a safety margin. The shortcuts the fused cycle takes are checked
on their own: the continuation bounds bracket the exact kernel's values, NumPy's pairwise sum
and window sampling are reproduced bit for bit.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
import zlib

import numpy as np
import pytest

import fuzzydwa.planning.core.window as window_mod
import fuzzydwa.planning.fused.cycle as fused
from fuzzydwa.config import ROBOT_PRESETS, RobotConfig, WindowConfig
from fuzzydwa.planning.core.base import Decision, Observation, Problem
from fuzzydwa.planning.core.parts import CRITICS, Cycle
from fuzzydwa.planning.core.scoring import pairwise_sum
from fuzzydwa.planning.parts.critics import CriticBase, HeadingCritic
from fuzzydwa.planning.presets.factory import make_planner
from fuzzydwa.planning.presets.local import SampledLocalPlanner, sampled_planner
from fuzzydwa.robot import (
    ROBOT_MODELS,
    DiffDrive,
    _braking_disc_kernel,
    _omni_braking_disc_kernel,
    _omni_continuation_kernel,
    _rollout_kernel,
    robot_model,
)
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.obstacles import Disc, Rect, rasterise
from fuzzydwa.world.world import ObstacleState

ROBOTS = {
    "paper": RobotConfig(),
    "agile": RobotConfig(w_max_radps=math.radians(60), a_v_mps2=2.0,
                         a_w_radps2=math.radians(150)),
    "rectangle": RobotConfig(footprint=((-0.25, -0.2), (0.3, -0.2), (0.3, 0.2), (-0.25, 0.2))),
    "reversing, no margin": RobotConfig(safety_margin_m=0.0, v_min_mps=-0.3),
}


def _world(rng: np.random.Generator, n: int = 120, res: float = 0.1) -> OccupancyGrid:
    occ = np.zeros((n, n), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    base = OccupancyGrid(occ, res)
    side = n * res
    shapes: list[Rect | Disc] = []
    for _ in range(int(rng.integers(4, 14))):
        x, y = rng.uniform(1, side - 1, 2)
        w, h = rng.uniform(0.2, 2.0, 2)
        shapes.append(Rect(x, y, x + w, y + h))
    for _ in range(int(rng.integers(0, 8))):
        x, y = rng.uniform(1, side - 1, 2)
        shapes.append(Disc(x, y, rng.uniform(0.1, 0.6)))
    return base.with_occupied(occ | rasterise(base, shapes))


def _state(rng: np.random.Generator, grid: OccupancyGrid, robot: RobotConfig, k: int):
    side = grid.width_m
    while True:  # from well clear to touching (some starts overlap the map)
        x, y = rng.uniform(0.5, side - 0.5, 2)
        if float(grid.distance.lookup(np.array([x, y]))) > robot.radius_m * rng.uniform(0.3, 1.6):
            break
    vel: tuple[float, ...] = (float(rng.uniform(robot.v_min_mps, robot.v_max_mps)),
                              float(rng.uniform(-robot.w_max_radps, robot.w_max_radps)))
    if robot.model == "omni":  # (v, w, vy)
        vel += (float(rng.uniform(-robot.vy_max_mps, robot.vy_max_mps)),)
    ang = rng.uniform(-math.pi, math.pi, k)
    dist = rng.uniform(0.3, 4.0, k)
    pos = np.column_stack([x + dist * np.cos(ang), y + dist * np.sin(ang)])
    # moving obstacles, most of them heading for the robot
    aim = np.column_stack([x - pos[:, 0], y - pos[:, 1]]) / dist[:, None]
    vel_obs = aim * rng.uniform(0.0, 1.2, (k, 1)) + rng.uniform(-0.4, 0.4, (k, 2))
    obstacles = ObstacleState(position=pos, velocity=vel_obs, size=rng.uniform(0.1, 0.5, k),
                              is_square=rng.random(k) < 0.5, index=np.arange(k))
    goal = (float(rng.uniform(1, side - 1)), float(rng.uniform(1, side - 1)))
    return (float(x), float(y), float(rng.uniform(-7, 7))), vel, obstacles, goal


def _fields(d: Decision) -> tuple[object, ...]:
    return (d.command, d.status, d.target_xy, d.weights, d.terms, d.n_samples, d.n_admissible,
            dict(d.rejected), d.best_index, dict(d.info), d.mode, d.reverse_mps,
            d.weight_names)


class _Count:
    """Counts the generic path's evasive continuations and the fused path's hand-backs."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch, motion: str = "unicycle") -> None:
        self.evasions = 0
        self.handed_back = 0
        self.exact_reruns = 0
        self.band_factors = 0
        self.phases = 0
        evasion, run = window_mod.evasion_check, fused.FusedCycle.run
        phase, threaded = fused._PHASES[motion]
        band = fused._exact_band

        def count_evasion(*a, **k):
            self.evasions += 1
            return evasion(*a, **k)

        def count_run(cycle, *a, **k):
            d = run(cycle, *a, **k)
            self.handed_back += d is None
            return d

        def count_phase(*a):
            phase(*a)
            self.phases += 1
            self.exact_reruns += int(a[-2][fused._R_NEXACT])  # (..., out, threads)

        def count_band(*a):
            band(*a)
            self.band_factors += len(a[-2])

        monkeypatch.setattr(fused, "_exact_band", count_band)
        monkeypatch.setattr(window_mod, "evasion_check", count_evasion)
        monkeypatch.setattr(fused.FusedCycle, "run", count_run)
        monkeypatch.setitem(fused._PHASES, motion, (count_phase, threaded))


def _pair(planner_name: str, robot: RobotConfig, params: dict, rng: np.random.Generator,
          win_a: WindowConfig, win_b: WindowConfig, *, fuse_b: bool, worlds: int, states: int,
          world=_world) -> tuple[int, int]:
    """Two planners on the same random states, every decision field equal; returns the
    decisions compared and how many of them had more samples than one thread's block."""
    checked = split = 0
    for _ in range(worlds):
        grid = world(rng)
        a = make_planner(planner_name, robot, win_a, dict(params, recovery={"enabled": False}))
        b = make_planner(planner_name, robot, win_b, dict(params, recovery={"enabled": False}))
        assert isinstance(b, SampledLocalPlanner)
        b.fuse = fuse_b
        for _ in range(states):
            pose, vel, obstacles, goal = _state(rng, grid, robot, int(rng.integers(0, 6)))
            try:
                a.reset(Problem(pose, goal, grid, robot, win_a))
            except Exception:  # noqa: BLE001 - a goal inside an obstacle: another state
                continue
            b.reset(Problem(pose, goal, grid, robot, win_b))
            for c in range(3):  # the fuzzy weights' first cycle, then the controller's
                obs = Observation(0.1 * c, pose, vel, grid, 0, obstacles, goal)
                da, db = a.plan(obs), b.plan(obs)
                assert _fields(da) == _fields(db), (planner_name, pose, vel, c)
                checked += 1
                split += da.n_samples > fused._DEAL
                vel = db.command
    return checked, split


def _compare(planner_name: str, robot: RobotConfig, params: dict, seed: int, worlds: int = 2,
             states: int = 10) -> int:
    """Fused against the parts (``fuse = False``)."""
    win = WindowConfig()
    return _pair(planner_name, robot, params, np.random.default_rng(seed), win, win,
                 fuse_b=False, worlds=worlds, states=states)[0]


@pytest.mark.parametrize("robot", sorted(ROBOTS))
@pytest.mark.parametrize("planner,params", [
    ("dwa", {}), ("dwa", {"predict_obstacles": True}), ("astar-dwa", {}),
    ("fuzzy-dwa", {}), ("fuzzy-dwa", {"predict_obstacles": False})])
def test_fused_cycle_decides_as_the_parts_do(robot, planner, params, monkeypatch) -> None:
    count = _Count(monkeypatch)
    seed = zlib.crc32(f"{robot}/{planner}/{sorted(params)}".encode()) % 1000
    assert _compare(planner, ROBOTS[robot], params, seed) > 20
    # the comparison met evasive continuations
    assert count.evasions > 0


@pytest.mark.parametrize("planner", ["dwa", "fuzzy-dwa"])
@pytest.mark.parametrize("footprint", ["disc", "rectangle"])
def test_threads_decide_bit_for_bit_as_one(planner, footprint) -> None:
    """``window.threads`` deals blocks of samples to threads: the same decisions, every field."""
    rng = np.random.default_rng(zlib.crc32(f"threads/{planner}/{footprint}".encode()) % 1000)
    # the agile robot: wide windows (well over one block of samples per thread)
    rob = ROBOTS["agile"] if footprint == "disc" else dataclasses.replace(
        ROBOTS["agile"], footprint=ROBOTS["rectangle"].footprint)
    # up to 15 x 25 samples: several blocks, and the polygon's exact continuations stay quick
    caps = {"max_samples_v": 15, "max_samples_w": 25}
    one, two = WindowConfig(threads=1, **caps), WindowConfig(threads=2, **caps)
    checked, split = _pair(planner, rob, {}, rng, one, two, fuse_b=True, worlds=2, states=8)
    assert checked > 20 and split > 10


def test_the_cases_the_shortcuts_cannot_decide_were_met(monkeypatch) -> None:
    """Exact re-runs of continuations, exact margin factors of samples that may win, and
    hand-backs (the fallback)."""
    count = _Count(monkeypatch)
    for seed in range(3):
        _compare("fuzzy-dwa", ROBOTS["paper"], {}, 100 + seed, worlds=2, states=12)
        _compare("dwa", ROBOTS["reversing, no margin"], {}, 200 + seed, worlds=2, states=12)
    assert count.exact_reruns > 0
    assert count.band_factors > 0
    assert count.handed_back > 0


def test_continuation_bounds_bracket_the_exact_kernel() -> None:
    rng = np.random.default_rng(7)
    grid = _world(rng)
    field = grid.distance
    robot = RobotConfig()
    dt, a_v, a_w = 0.1, robot.a_v_mps2, robot.a_w_radps2
    k = 4
    idx = np.arange(k, dtype=np.int64)
    for trial in range(40):
        x, y = rng.uniform(1.0, grid.width_m - 1.0, 2)
        th0 = float(rng.uniform(-20, 20))
        cmds = np.column_stack([rng.uniform(0, 1.0, 30), rng.uniform(-0.4, 0.4, 30)])
        n = int(rng.integers(20, 60))
        pos = np.column_stack([x + rng.uniform(-3, 3, k), y + rng.uniform(-3, 3, k)])
        times = dt * np.arange(1, n + 1)
        obs_xy = (pos[:, None, :] + rng.uniform(-1, 1, (k, 1, 2)) * times[None, :, None]
                  if trial % 2 else pos[:, None, :])
        obs_xy = np.ascontiguousarray(obs_xy)
        size = rng.uniform(0.1, 0.4, k)
        square = rng.random(k) < 0.5
        eps = fused._continuation_error(x, y, th0, 1.0, robot.w_max_radps, dt, n)
        ms, md, _ = _braking_disc_kernel(x, y, th0, cmds, dt, n, a_v, a_w, field.values,
                                         field.origin_xy_m[0], field.origin_xy_m[1],
                                         field.resolution_m, obs_xy, size, square, 0.0, 0.0,
                                         -1.0, -1.0)
        track_step = np.zeros(k)
        if obs_xy.shape[1] > 1:
            track_step = np.hypot(*np.diff(obs_xy, axis=1).transpose(2, 0, 1)).max(axis=1) \
                * (1 + 1e-9)
        scratch = np.empty((2, k))
        clamp = 1.3
        lip = math.sqrt(2) * field.clamped_step(clamp) / field.resolution_m * (1 + 1e-9)
        cut_s, cut_d = 0.4, 0.5
        for i in range(len(cmds)):
            args = (x, y, th0, cmds[i, 0], cmds[i, 1], dt, n, a_v, a_w, field.values,
                    field.origin_xy_m[0], field.origin_xy_m[1], field.resolution_m, obs_xy,
                    size, square, idx, k, track_step, eps, 2 * eps + 1e-12)
            # every step looked up: the bounds bracket the exact values
            lo_s, hi_s, lo_d, hi_d = fused._continuation_bounds(
                *args, math.inf, clamp, cut_s, math.inf, 1e-12, scratch[0], scratch[1])
            assert lo_s <= ms[i] <= hi_s
            assert lo_d <= md[i] <= hi_d
            assert hi_s - lo_s < 1e-9 or not math.isfinite(hi_s - lo_s)
            # steps certainly above the cuts skipped: the bounds bracket them below the cuts
            lo_s, hi_s, lo_d, hi_d = fused._continuation_bounds(
                *args, lip, clamp, cut_s, cut_d, 1e-12, scratch[0], scratch[1])
            assert min(lo_s, cut_s) <= ms[i] <= hi_s
            assert min(lo_d, cut_d) <= md[i] <= hi_d


def test_rollout_lanes_are_the_rollout_kernels_positions() -> None:
    # the rollouts advanced side by side, their headings from the table shared by the rows of
    # the window, keep each sample's own arithmetic: the same bits
    rng = np.random.default_rng(11)
    for _ in range(30):
        x0, y0 = rng.uniform(-50, 50, 2)
        th0 = float(rng.uniform(-20, 20))
        dt = float(rng.choice([0.05, 0.1, 0.25]))
        steps = int(rng.integers(1, 60))
        nv = int(rng.integers(1, 4))
        nw = int(rng.integers(1, 3 * fused._LANES))
        axis_v = rng.uniform(-1.0, 2.0, nv)
        axis_w = rng.uniform(-2.0, 2.0, nw)
        rot = np.empty((2, steps, nw))
        fused._heading_table(axis_w, nw, math.cos(th0), math.sin(th0), dt, steps, rot)
        px = np.empty(steps * fused._LANES)  # flat rows of _LANES
        py = np.empty(steps * fused._LANES)
        for v in axis_v:
            want = _rollout_kernel(x0, y0, th0, np.column_stack([np.full(nw, v), axis_w]),
                                   dt, steps)
            for c0 in range(0, nw, fused._LANES):
                nl = min(fused._LANES, nw - c0)
                fused._roll_lanes(float(v), c0, nl, x0, y0, dt, steps, rot, px, py)
                rows_x = px.reshape(steps, fused._LANES)
                rows_y = py.reshape(steps, fused._LANES)
                assert np.array_equal(rows_x[:, :nl].T, want[c0:c0 + nl, :, 0])
                assert np.array_equal(rows_y[:, :nl].T, want[c0:c0 + nl, :, 1])


def test_pairwise_sum_and_window_axes_are_numpys() -> None:
    rng = np.random.default_rng(3)
    for n in [*range(1, 1001), 5003]:  # (every split written out, up to 912, and beyond)
        a = rng.normal(size=n) * 10.0 ** rng.uniform(-3, 3, n)
        assert 0.0 + pairwise_sum(a, 0, n) == np.sum(a)
    out = np.empty(101)
    for _ in range(300):
        lo = float(rng.uniform(-1, 1))
        hi = lo + float(rng.choice([0.0, 1e-3, 0.02, 0.3, 2.0]))
        res = float(rng.choice([0.01, 0.013, math.radians(1.0), 0.5]))
        cap = int(rng.integers(1, 102))
        m = window_mod.axis_samples_into(lo, hi, res, cap, out)
        assert np.array_equal(out[:m], window_mod._axis_samples(lo, hi, res, cap))
        # the rule in NumPy: the resolution grid with hi appended, or linspace when too many
        top = max(hi, lo)
        want = lo + res * np.arange(int(math.floor((top - lo) / res + 1e-9)) + 1)
        if top - want[-1] > 1e-9:
            want = np.append(want, top)
        if len(want) > cap:
            want = np.linspace(lo, top, cap)
        assert np.array_equal(out[:m], want)


# -- what fuses and what does not ---------------------------------------------------------

class _Quiet(CriticBase):
    """A user's critic without a kernel."""

    default_name = "quiet"

    def score(self, cycle: Cycle) -> np.ndarray:
        return np.asarray(cycle.batch.commands[:, 0] * 0.0 + 1.0)


class _Flipped(HeadingCritic):
    """A user's variant of a built-in critic: its score overrides the kernel's."""

    def score(self, cycle: Cycle) -> np.ndarray:
        return 180.0 - super().score(cycle)


def test_critics_without_a_kernel_run_the_parts() -> None:
    robot, win = RobotConfig(), WindowConfig()
    base = sampled_planner(robot=robot, window=win)
    assert fused.fused_terms(base.critics) is not None
    assert base._fused_cycle() is not None
    CRITICS.add("test-quiet", _Quiet)
    try:
        mixed = sampled_planner(robot=robot, window=win,
                                critics=["heading", "clearance", "test-quiet"],
                                weights=[0.5, 0.3, 0.2])
    finally:
        CRITICS.remove("test-quiet")
    assert fused.fused_terms(mixed.critics) is None and mixed._fused_cycle() is None
    flipped = SampledLocalPlanner(name="f", robot=robot, window=win,
                                  critics=[_Flipped(robot=robot, window=win),
                                           *base.critics[1:]],
                                  weighting=base.weighting, targeting=base.targeting)
    assert flipped._fused_cycle() is None
    # both still plan
    grid = _world(np.random.default_rng(1))
    pose, goal = (2.0, 2.0, 0.3), (9.0, 9.0)
    for planner in (mixed, flipped):
        planner.reset(Problem(pose, goal, grid, robot, win))
        d = planner.plan(Observation(0.0, pose, (0.3, 0.0), grid, 0, ObstacleState.empty(),
                                     goal))
        assert d.n_samples > 0


# PythonRobotics-like setting: a wide robot, low accelerations (long braking), fine turn
# resolution (long rows of samples of one speed: the rollouts' bounds carried along a row), no
# margin (every continuation decided by floors or bounds) and with one.
_FINE_ROBOT = RobotConfig(v_min_mps=-0.5, v_max_mps=1.0, w_max_radps=math.radians(40.0),
                          a_v_mps2=0.2, a_w_radps2=math.radians(40.0), radius_m=1.0,
                          safety_margin_m=0.0)
_FINE_WINDOW = WindowConfig(dt_s=0.1, horizon_s=3.0, v_resolution_mps=0.01,
                            w_resolution_radps=math.radians(0.1))


def _point_world(rng: np.random.Generator) -> OccupancyGrid:
    # point obstacles (one cell each) and a few boxes on a 0.05 m grid, 20 m wide
    res, n = 0.05, 400
    base = OccupancyGrid(np.zeros((n, n), dtype=bool), res)
    shapes: list[Rect | Disc] = [Disc(float(x), float(y), 1e-3)
                                 for x, y in rng.uniform(0.5, 19.5, (int(rng.integers(5, 30)), 2))]
    for _ in range(int(rng.integers(0, 4))):
        x, y = rng.uniform(1, 18, 2)
        w, h = rng.uniform(0.2, 1.5, 2)
        shapes.append(Rect(x, y, x + w, y + h))
    return base.with_occupied(rasterise(base, shapes))


def _capture_phase(monkeypatch: pytest.MonkeyPatch) -> list[tuple]:
    calls: list[tuple] = []
    phase, threaded = fused._PHASES["unicycle"]

    def capture(*a):
        phase(*a)
        calls.append(a)

    monkeypatch.setitem(fused._PHASES, "unicycle", (capture, threaded))
    return calls


@pytest.mark.parametrize("margin,predict", [(0.0, False), (0.2, False), (0.0, True)])
def test_rollout_clearances_and_continuation_floors_on_long_rows(margin, predict,
                                                                 monkeypatch) -> None:
    """Every sample's clipped rollout clearance is the reference kernels' float (the bounds
    carried along a row skip only lookups that cannot lower it), and every floor a rollout
    gives its braking continuation is at most the exact continuation's values."""
    rng = np.random.default_rng(int(margin * 10) + 2 * predict)
    robot = dataclasses.replace(_FINE_ROBOT, safety_margin_m=margin)
    calls = _capture_phase(monkeypatch)
    floors = chained_rows = 0
    for _ in range(3):
        grid = _point_world(rng)
        planner = make_planner("dwa", robot, _FINE_WINDOW,
                               {"predict_obstacles": predict, "recovery": {"enabled": False}})
        for _ in range(6):
            # some starts beside the grid's edge (where no certificate reaches across)
            x, y = rng.uniform(0.3, 19.7, 2) if rng.random() < 0.3 else rng.uniform(2, 18, 2)
            if float(grid.distance.lookup(np.array([x, y]))) < robot.radius_m * 1.05:
                continue
            k = int(rng.integers(0, 6))
            pos = np.column_stack([x + rng.uniform(-4, 4, k), y + rng.uniform(-4, 4, k)])
            obstacles = ObstacleState(position=pos, velocity=rng.uniform(-0.5, 0.5, (k, 2)),
                                      size=rng.uniform(0.0, 0.3, k),
                                      is_square=rng.random(k) < 0.3, index=np.arange(k))
            pose = (float(x), float(y), float(rng.uniform(-4, 4)))
            vel = (float(rng.uniform(-0.3, 1.0)), float(rng.uniform(-0.6, 0.6)))
            goal = (float(rng.uniform(1, 19)), float(rng.uniform(1, 19)))
            calls.clear()
            try:
                planner.reset(Problem(pose, goal, grid, robot, _FINE_WINDOW))
                planner.plan(Observation(0.0, pose, vel, grid, 0, obstacles, goal))
            except Exception:  # noqa: BLE001 - a goal inside an obstacle: another state
                continue
            for a in calls:
                (x0, y0, th0, _, _, _, p, steps, _, _, field, ox, oy, res, obs_xy, size,
                 square) = a[:17]
                ws, out = a[-4], a[-2]
                wk = fused._views.py_func(ws)  # the workspace's named rows
                b = int(out[fused._R_B])
                if b <= 0:
                    continue
                cmds = np.column_stack([wk.v[:b], wk.w[:b]])
                roll = _rollout_kernel(x0, y0, th0, cmds, p[fused._P_DT], steps)
                r_s, r_d, _ = window_mod._clearance_kernel(
                    roll[..., 0], roll[..., 1], roll[..., 2], field, ox, oy, res,
                    fused._prefix(obs_xy, steps), size, square, p[fused._P_RADIUS],
                    p[fused._P_DYN], 0, 0.0, np.zeros((0, 3)), np.zeros((0, 3)),
                    np.zeros((0, 2)), np.inf, np.inf)
                cap = p[fused._P_CAP]
                assert np.array_equal(np.clip(wk.mc[:b], 0.0, cap),
                                      np.clip(np.minimum(r_s, r_d), 0.0, cap))
                chained_rows += int(np.sum(np.diff(wk.v[:b]) == 0.0))
                n = int(out[fused._R_N])
                e_s, e_d, _ = _braking_disc_kernel(
                    x0, y0, th0, cmds, p[fused._P_DT], n, p[fused._P_AV], p[fused._P_AW],
                    field, ox, oy, res, fused._prefix(obs_xy, n), size, square,
                    p[fused._P_RADIUS], p[fused._P_DYN], -np.inf, -np.inf)
                low_s, low_d = wk.rls[:b], wk.rld[:b]
                assert np.all(low_s <= e_s) and np.all(low_d <= e_d)
                floors += int(np.sum(np.isfinite(low_s)))
    assert chained_rows > 1000 and floors > 1000


@pytest.mark.parametrize("margin", [0.0, 0.2])
@pytest.mark.parametrize("predict", [False, True])
def test_fused_cycle_decides_as_the_parts_do_on_long_rows(margin, predict) -> None:
    robot = dataclasses.replace(_FINE_ROBOT, safety_margin_m=margin)
    rng = np.random.default_rng(zlib.crc32(f"long/{margin}/{predict}".encode()) % 1000)
    checked, _ = _pair("dwa", robot, {"predict_obstacles": predict}, rng, _FINE_WINDOW,
                       _FINE_WINDOW, fuse_b=False, worlds=2, states=5, world=_point_world)
    assert checked > 15


OMNI_ROBOTS = {
    # a disc that slides sideways about as fast as it drives
    "omni disc": (RobotConfig(model="omni", w_max_radps=math.radians(60), a_v_mps2=2.0,
                              a_w_radps2=math.radians(150), vy_max_mps=0.6, a_vy_mps2=2.0),
                  WindowConfig(max_samples_v=7, max_samples_w=9, max_samples_vy=5)),
    # the Ridgeback preset (a polygon footprint) with its preset window's caps, fewer samples
    "ridgeback": (ROBOT_PRESETS["ridgeback"],
                  WindowConfig(max_samples_v=5, max_samples_w=7, max_samples_vy=5)),
}


@pytest.mark.parametrize("robot", sorted(OMNI_ROBOTS))
@pytest.mark.parametrize("planner,params", [
    ("dwa", {"predict_obstacles": True}), ("fuzzy-dwa", {}),
    ("fuzzy-dwa", {"predict_obstacles": False})])
def test_omni_fused_cycle_decides_as_its_parts_do(robot, planner, params, monkeypatch) -> None:
    """The omni model's fused cycle (its window's third axis, its kernels): every decision
    field of the parts', static and moving obstacles, predicted or held."""
    count = _Count(monkeypatch, "omni")
    rob, win = OMNI_ROBOTS[robot]
    assert fused.fused_motion(robot_model(rob)) == "omni"
    rng = np.random.default_rng(zlib.crc32(f"omni/{robot}/{planner}/{sorted(params)}".encode())
                                % 1000)
    checked, _ = _pair(planner, rob, params, rng, win, win, fuse_b=False, worlds=2, states=6)
    assert checked > 20
    # the fused cycle decided (three axes: (v, w, vy) commands), and met evasive continuations
    assert count.phases >= checked
    assert count.handed_back < checked
    assert count.evasions > 0


def test_omni_braking_continuations_are_the_kernels_where_a_test_can_tell() -> None:
    """The omni disc's braking continuations with lookups skipped: the exact kernel's float
    wherever it is below the cut the cycle's tests compare with, at least the cut elsewhere."""
    rng = np.random.default_rng(5)
    robot, win = OMNI_ROBOTS["omni disc"]
    cyc = fused.FusedCycle(robot, win, fused.fused_terms(
        make_planner("dwa", robot, win).critics), predict=True, dynamic_margin_m=0.05)
    p = cyc._p.copy()
    radius, dyn, margin = p[fused._P_RADIUS], p[fused._P_DYN], p[fused._P_MARGIN]
    below = {"static": 0, "moving": 0}
    for trial in range(12):
        field = _world(rng).distance
        clamp = cyc._clamp
        step, mag = field.certificate(clamp)
        lip = max(math.sqrt(2.0) * step / field.resolution_m * (1.0 + 1e-9), 1e-300)
        p[fused._P_FIELD_ROUND] = 32.0 * 2.0 ** -53 * (mag + 1.0)
        x0, y0 = rng.uniform(1.0, 11.0, 2)
        th0 = float(rng.uniform(-7, 7))
        nc, n, k = 60, int(rng.integers(20, 50)), int(rng.integers(0, 6))
        cmds = np.column_stack([rng.uniform(-0.2, robot.v_max_mps, nc),
                                rng.uniform(-robot.w_max_radps, robot.w_max_radps, nc),
                                rng.uniform(-robot.vy_max_mps, robot.vy_max_mps, nc)])
        pos = np.column_stack([x0 + rng.uniform(-3, 3, k), y0 + rng.uniform(-3, 3, k)])
        hold = win.steps  # (the evasive continuations': n + hold steps in all)
        times = p[fused._P_DT] * np.arange(1, n + hold + 1)
        obs_xy = np.ascontiguousarray(
            pos[:, None, :] + rng.uniform(-1, 1, (k, 1, 2)) * times[None, :, None]
            if trial % 2 else pos[:, None, :])
        size, square = rng.uniform(0.1, 0.4, k), rng.random(k) < 0.5
        thr_s, thr_d = rng.uniform(-0.1, 0.1, 2)
        track_step = fused._track_reach(obs_xy, size, square, x0, y0, radius + dyn, win.steps,
                                        n + hold)[3]
        ws = np.zeros((fused._ROWS, nc))
        wk = fused._views.py_func(ws)
        wk.v[:], wk.w[:], wk.vy[:] = cmds.T
        ox, oy = field.origin_xy_m
        fused._omni_braking_disc(nc, x0, y0, th0, p, n, field.values, ox, oy,
                                 field.resolution_m, obs_xy, size, square, track_step, lip,
                                 clamp, thr_s, thr_d, ws)
        none2, none3 = np.empty((0, 2)), np.empty((0, 3))
        e_s, e_d, _ = _omni_braking_disc_kernel(
            x0, y0, th0, cmds, none3, 1, 0.0, 0.0, 0.0, p[fused._P_DT], n, p[fused._P_AV],
            p[fused._P_AW], field.values, ox, oy, field.resolution_m, fused._prefix(obs_xy, n),
            size, square, radius, dyn, thr_s, thr_d, 0, radius, none3, none3, none2, np.inf,
            np.inf, robot.vy_max_mps, robot.a_vy_mps2)
        # the evasive continuations: the command changed by accel for ``hold`` steps, then braking
        accel = rng.uniform(-0.05, 0.05, (nc, 3))
        ev_s, ev_d = np.empty(nc), np.empty(nc)
        fused._omni_disc_continuations(x0, y0, th0, cmds, accel, hold, p, n + hold,
                                       field.values, ox, oy, field.resolution_m, obs_xy, size,
                                       square, track_step, lip, clamp, thr_s, thr_d, ev_s, ev_d)
        ex_s, ex_d, _ = _omni_continuation_kernel(
            x0, y0, th0, cmds, accel, hold, robot.v_min_mps, robot.v_max_mps, robot.w_max_radps,
            p[fused._P_DT], n + hold, p[fused._P_AV], p[fused._P_AW], field.values, ox, oy,
            field.resolution_m, obs_xy, size, square, radius, dyn, thr_s, thr_d, 0, radius,
            none3, none3, none2, np.inf, np.inf, robot.vy_max_mps, robot.a_vy_mps2)
        for kind, got, exact, cut in (("static", wk.cms, e_s, max(margin, thr_s)),
                                      ("moving", wk.cmd, e_d, max(margin, thr_d)),
                                      ("static", ev_s, ex_s, max(margin, thr_s)),
                                      ("moving", ev_d, ex_d, max(margin, thr_d))):
            low = exact < cut
            assert np.array_equal(got[low], exact[low]), kind
            assert np.all(got[~low] >= cut), kind
            below[kind] += int(low.sum())
    assert below["static"] > 20 and below["moving"] > 20


class _Renamed(DiffDrive):
    """The unicycle under another name: the same motion, so the same fused cycle."""


class _Slipping(DiffDrive):
    """A drive that turns at half the commanded rate: another motion than the one declared."""

    def rollout(self, pose, commands, dt, steps):  # type: ignore[no-untyped-def]
        c = np.asarray(commands, dtype=float).copy()
        c[:, 1] *= 0.5
        return super().rollout(pose, c, dt, steps)


class _Undeclared(DiffDrive):
    """A model that declares no compiled motion."""

    fused_motion = None


def test_the_robot_models_declared_motion_decides_the_fast_path() -> None:
    win = WindowConfig()
    seen = {}
    for name, cls in (("test-renamed", _Renamed), ("test-slipping", _Slipping),
                      ("test-undeclared", _Undeclared)):
        ROBOT_MODELS.add(name, cls)
        try:
            robot = RobotConfig(model=name)
            seen[name] = fused.fused_motion(robot_model(robot))
            planner = sampled_planner(robot=robot, window=win)
            assert planner._fused_cycle() is not None
            assert planner._fused_cycle().supported == (seen[name] is not None)
        finally:
            ROBOT_MODELS.remove(name)
    assert seen == {"test-renamed": "unicycle", "test-slipping": None, "test-undeclared": None}
    assert fused.fused_motion(robot_model(RobotConfig())) == "unicycle"


def test_a_critic_without_a_kernel_makes_its_planner_warn_once() -> None:
    robot, win = RobotConfig(), WindowConfig()
    CRITICS.add("test-quiet", _Quiet)
    try:
        mixed = sampled_planner(robot=robot, window=win, name="mixed",
                                critics=["heading", "clearance", "test-quiet"],
                                weights=[0.5, 0.3, 0.2])
    finally:
        CRITICS.remove("test-quiet")
    grid = _world(np.random.default_rng(1))
    pose, goal = (2.0, 2.0, 0.3), (9.0, 9.0)
    mixed.reset(Problem(pose, goal, grid, robot, win))
    obs = Observation(0.0, pose, (0.3, 0.0), grid, 0, ObstacleState.empty(), goal)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        for _ in range(3):
            mixed.plan(obs)
    said = [str(w.message) for w in seen if issubclass(w.category, RuntimeWarning)]
    assert len(said) == 1 and "'mixed'" in said[0] and "quiet" in said[0]
    assert "heading" not in said[0]  # only the critic without a kernel is named
    quiet = sampled_planner(robot=robot, window=win)  # every critic fused: no word
    quiet.reset(Problem(pose, goal, grid, robot, win))
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        quiet.plan(obs)
    assert not [w for w in seen if issubclass(w.category, RuntimeWarning)]
