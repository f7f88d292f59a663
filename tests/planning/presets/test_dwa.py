"""Classic DWA against a plain per-sample reference implementation (the oracle)."""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "core"))
from braking_oracle import (  # noqa: E402
    admissible_mask,
    continuation_clearance,
    continuation_steps,
    evasive_clearance,
    evasive_steps,
    judged,
    margin_factor,
)

from fuzzydwa.config import RobotConfig, WindowConfig  # noqa: E402
from fuzzydwa.errors import PlannerError  # noqa: E402
from fuzzydwa.planning.core.base import Observation, PlanStatus, Problem  # noqa: E402
from fuzzydwa.planning.presets.dwa import dwa_planner, validate_weights  # noqa: E402
from fuzzydwa.planning.presets.factory import make_planner  # noqa: E402
from fuzzydwa.planning.presets.local import SampledLocalPlanner  # noqa: E402
from fuzzydwa.world.grid import OccupancyGrid, from_array  # noqa: E402
from fuzzydwa.world.world import ObstacleState  # noqa: E402

# ---------------------------------------------------------------------------------------------
# The oracle: classic DWA written plainly, one sample and one step at a time.
# ---------------------------------------------------------------------------------------------


def _axis(lo: float, hi: float, res: float) -> list[float]:
    """Resolution grid from ``lo``, with ``hi`` appended when the grid stops short of it."""
    vals = []
    k = 0
    while lo + k * res <= hi + 1e-9:
        vals.append(lo + k * res)
        k += 1
    if hi - vals[-1] > 1e-9:
        vals.append(hi)
    return vals


def _static_clearance(values: list[list[float]], grid: OccupancyGrid, x: float, y: float
                      ) -> float:
    """Bilinear interpolation of cell-centre clearances; outside the grid is -resolution."""
    h, w = grid.shape
    res = grid.resolution_m
    gx = (x - grid.origin_xy_m[0]) / res - 0.5
    gy = (y - grid.origin_xy_m[1]) / res - 0.5
    if gx < -0.5 or gy < -0.5 or gx > w - 0.5 or gy > h - 0.5:
        return -res
    gx = min(max(gx, 0.0), w - 1.0)
    gy = min(max(gy, 0.0), h - 1.0)
    i0 = min(int(math.floor(gx)), w - 2)
    j0 = min(int(math.floor(gy)), h - 2)
    fx = gx - i0
    fy = gy - j0
    bottom = values[j0][i0] * (1 - fx) + values[j0][i0 + 1] * fx
    top = values[j0 + 1][i0] * (1 - fx) + values[j0 + 1][i0 + 1] * fx
    return bottom * (1 - fy) + top * fy


def _obstacle_distance(x: float, y: float, cx: float, cy: float, size: float,
                       square: bool) -> float:
    if not square:
        return math.hypot(x - cx, y - cy) - size
    qx = abs(x - cx) - size
    qy = abs(y - cy) - size
    if qx <= 0 and qy <= 0:
        return max(qx, qy)
    return math.hypot(max(qx, 0.0), max(qy, 0.0))


@dataclass
class OracleResult:
    commands: list[tuple[float, float]]
    admissible: list[bool]
    scores: list[float]
    raw: list[tuple[float, float, float]]
    best: int
    factors: list[float]

    @property
    def command(self) -> tuple[float, float] | None:
        return self.commands[self.best] if self.best >= 0 else None


def oracle_dwa(pose, velocity, grid: OccupancyGrid, obstacles: ObstacleState,
               robot: RobotConfig, window: WindowConfig, weights, goal, *,
               predict: bool = False) -> OracleResult:
    dt = window.dt_s
    steps = int(round(window.horizon_s / dt))
    v_c, w_c = velocity
    vs = _axis(max(robot.v_min_mps, v_c - robot.a_v_mps2 * dt),
               min(robot.v_max_mps, v_c + robot.a_v_mps2 * dt), window.v_resolution_mps)
    ws = _axis(max(-robot.w_max_radps, w_c - robot.a_w_radps2 * dt),
               min(robot.w_max_radps, w_c + robot.a_w_radps2 * dt), window.w_resolution_radps)
    values = grid.distance.values.tolist()
    r = robot.radius_m

    def dyn(x: float, y: float, t: float, *, held: bool = False) -> float:
        c = math.inf
        for q in range(len(obstacles)):
            cx, cy = obstacles.position[q]
            if predict and not held:
                cx += obstacles.velocity[q, 0] * t
                cy += obstacles.velocity[q, 1] * t
            c = min(c, _obstacle_distance(x, y, cx, cy, obstacles.size[q],
                                          bool(obstacles.is_square[q])) - r)
        return c

    def stat(x: float, y: float) -> float:
        return _static_clearance(values, grid, x, y) - r

    commands, raw, conts = [], [], []
    for v in vs:
        for w in ws:
            x, y, th = pose
            min_clear = math.inf
            for k in range(steps):
                x += v * math.cos(th) * dt
                y += v * math.sin(th) * dt
                th += w * dt
                t = (k + 1) * dt
                min_clear = min(min_clear, stat(x, y), dyn(x, y, t))
            # Heading: 180 - |angle from the end heading to the target, seen from the end point|.
            bearing = math.atan2(goal[1] - y, goal[0] - x)
            diff = math.atan2(math.sin(bearing - th), math.cos(bearing - th))
            heading = 180.0 - math.degrees(abs(diff))
            clearance = min(max(min_clear, 0.0), window.clearance_cap_m)
            commands.append((v, w))
            raw.append((heading, clearance, v))
    # Braking admissibility along the motion the robot really follows when it brakes: the
    # sample for one step, then both speeds scaled down together (the arc is kept).
    t_b = max(abs(v_c) / robot.a_v_mps2, abs(w_c) / robot.a_w_radps2)
    brake = (0.0, 0.0) if t_b <= dt else (v_c * (1 - dt / t_b), w_c * (1 - dt / t_b))
    n = continuation_steps([*commands, brake], robot.a_v_mps2, robot.a_w_radps2, dt, steps)
    now = (stat(pose[0], pose[1]), dyn(pose[0], pose[1], 0.0, held=True))
    n_e = evasive_steps(robot.v_max_mps, robot.v_min_mps, robot.w_max_radps, robot.a_v_mps2,
                        robot.a_w_radps2, dt, steps)
    for v, w in commands:
        braking = continuation_clearance(pose, v, w, a_v=robot.a_v_mps2, a_w=robot.a_w_radps2,
                                         dt=dt, n=n, static=stat, dynamic=dyn)
        evading = evasive_clearance(
            pose, v, w, velocity, a_v=robot.a_v_mps2, a_w=robot.a_w_radps2, dt=dt, hold=steps,
            n=n_e, v_lo=robot.v_min_mps, v_hi=robot.v_max_mps, w_hi=robot.w_max_radps,
            static=stat, dynamic=dyn) if len(obstacles) else None
        conts.append(judged(braking, evading, now))
    admissible = admissible_mask(conts, [abs(c[0]) for c in commands], now,
                                 robot.safety_margin_m, robot.margin_speed_mps)
    sums = [sum(raw[i][j] for i in range(len(raw)) if admissible[i]) for j in range(3)]
    scores = []
    best = -1
    for i in range(len(raw)):
        if not admissible[i]:
            scores.append(-math.inf)
            continue
        g = sum(weights[j] * (raw[i][j] / sums[j] if sums[j] > 0 else 0.0) for j in range(3))
        g *= margin_factor(conts[i], robot.safety_margin_m)
        scores.append(g)
        if best < 0 or g > scores[best]:
            best = i
    factors = [margin_factor(c, robot.safety_margin_m) for c in conts]
    return OracleResult(commands, admissible, scores, raw, best, factors)


# ---------------------------------------------------------------------------------------------
# Random worlds
# ---------------------------------------------------------------------------------------------


def _random_case(rng: np.random.Generator):
    res = 0.1
    h, w = 80, 80
    occ = np.zeros((h, w), dtype=bool)
    occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
    for _ in range(int(rng.integers(3, 9))):
        x0, y0 = rng.integers(1, w - 5), rng.integers(1, h - 5)
        occ[y0:y0 + rng.integers(2, 12), x0:x0 + rng.integers(2, 12)] = True
    grid = from_array(occ, res, (float(rng.uniform(-3, 3)), float(rng.uniform(-3, 3))))
    # The paper's robot, or a more agile one whose window spans more distinct rollouts.
    agile = bool(rng.random() < 0.5)
    robot = RobotConfig(radius_m=float(rng.uniform(0.15, 0.4)),
                        w_max_radps=math.radians(45.0 if agile else 20.0),
                        a_v_mps2=float(rng.choice([0.2, 0.4])),
                        a_w_radps2=math.radians(200.0 if agile else 50.0))
    window = WindowConfig(w_resolution_radps=math.radians(2.0 if agile else 1.0))
    ox, oy = grid.origin_xy_m
    for _ in range(1000):
        x, y = ox + rng.uniform(0.5, 7.5), oy + rng.uniform(0.5, 7.5)
        if float(grid.distance.lookup(np.array([x, y]))) > robot.radius_m + 0.02:
            break
    else:  # pragma: no cover - the random map always has room
        raise AssertionError("no free start")
    pose = (float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
    velocity = (float(rng.uniform(0.2, robot.v_max_mps)),
                float(rng.uniform(-robot.w_max_radps, robot.w_max_radps)))
    k = int(rng.integers(0, 5))
    # Moving obstacles around the robot; most of them ahead and close enough to matter.
    ahead = rng.random(k) < 0.7
    ang = np.where(ahead, pose[2] + rng.uniform(-0.4, 0.4, k), rng.uniform(-math.pi, math.pi, k))
    size = rng.uniform(0.1, 0.4, k)
    dist = robot.radius_m + size + np.where(ahead, rng.uniform(0.3, 2.5, k),
                                            rng.uniform(0.2, 3.0, k))
    obstacles = ObstacleState(
        position=np.column_stack([x + dist * np.cos(ang), y + dist * np.sin(ang)]),
        velocity=rng.uniform(-1.0, 1.0, (k, 2)),
        size=size,
        is_square=rng.random(k) < 0.5,
        index=np.arange(k),
    )
    goal = (float(ox + rng.uniform(0, 8)), float(oy + rng.uniform(0, 8)))
    weights = (0.8, 0.1, 0.1) if rng.random() < 0.4 else tuple(
        float(v) for v in rng.dirichlet([1.0, 1.0, 1.0]))
    predict = bool(rng.random() < 0.3)
    return grid, robot, window, pose, velocity, obstacles, goal, weights, predict


def _plan(planner, grid, pose, velocity, obstacles, goal):
    planner.reset(Problem(pose, goal, grid, planner.robot, planner.window))
    return planner.plan(Observation(0.0, pose, velocity, grid, 0, obstacles, goal))


def test_oracle_bilinear_agrees_with_distance_field_lookup():
    rng = np.random.default_rng(99)
    grid = _random_case(rng)[0]
    values = grid.distance.values.tolist()
    xmin, xmax, ymin, ymax = grid.extent
    pts = np.column_stack([rng.uniform(xmin - 0.3, xmax + 0.3, 300),
                           rng.uniform(ymin - 0.3, ymax + 0.3, 300)])
    ref = [_static_clearance(values, grid, float(px), float(py)) for px, py in pts]
    np.testing.assert_allclose(grid.distance.lookup(pts), ref, atol=1e-12)


N_CASES = 60


def test_dwa_plan_matches_oracle_on_random_worlds():
    rng = np.random.default_rng(20230919)
    partial = none = 0
    for case in range(N_CASES):
        grid, robot, window, pose, velocity, obstacles, goal, weights, predict = \
            _random_case(rng)
        planner = dwa_planner(robot=robot, window=window, weights=weights,
                             predict_obstacles=predict)
        decision = _plan(planner, grid, pose, velocity, obstacles, goal)
        ref = oracle_dwa(pose, velocity, grid, obstacles, robot, window, weights, goal,
                         predict=predict)
        n_adm = sum(ref.admissible)
        assert decision.n_samples == len(ref.commands), case
        assert decision.n_admissible == n_adm, case
        if n_adm == 0:
            assert decision.status is PlanStatus.NO_ADMISSIBLE, case
            none += 1
            continue
        partial += n_adm < len(ref.commands)
        assert decision.status is PlanStatus.OK, case
        if decision.best_index != ref.best:
            # Only an exact tie (up to rounding) may resolve differently.
            gap = ref.scores[ref.best] - ref.scores[decision.best_index]
            assert gap < 1e-12, (case, decision.best_index, ref.best, gap)
        else:
            assert decision.command == pytest.approx(ref.command, abs=1e-12), case
            by_name = {t.name: t for t in decision.terms}
            h, c, v = ref.raw[ref.best]
            assert by_name["heading"].raw == pytest.approx(h, abs=1e-9)
            assert by_name["clearance"].raw == pytest.approx(c, abs=1e-9)
            assert by_name["velocity"].raw == pytest.approx(v, abs=1e-12)
            total = sum(t.weighted for t in decision.terms)
            assert total == pytest.approx(ref.scores[ref.best] / ref.factors[ref.best],
                                          abs=1e-12)
        assert decision.weights == pytest.approx(weights)
        assert decision.target_xy == goal
    # The random cases must exercise the admissibility check, not only open space.
    assert partial >= 8 and none >= 2


def test_dwa_velocity_only_weights_pick_fastest_sample_lowest_index():
    grid = from_array(np.zeros((60, 60)), 0.1)
    grid = grid.with_occupied(np.pad(np.zeros((58, 58), bool), 1, constant_values=True))
    robot, window = RobotConfig(), WindowConfig()
    planner = dwa_planner(robot=robot, window=window, weights=(0.0, 0.0, 1.0))
    d = _plan(planner, grid, (3.0, 3.0, 0.0), (0.5, 0.0), ObstacleState.empty(), (5.0, 3.0))
    # All samples tie on v = 0.52 along the w axis: the lowest index has the lowest w.
    assert d.command == pytest.approx((0.52, -math.radians(5.0)))
    assert d.best_index == 44


def test_no_admissible_sample_brakes():
    # Wall cells from x = 3.0 m: the surface is the cell edge at x = 3.0.
    occ = np.zeros((50, 50), dtype=bool)
    occ[:, 30:] = True
    grid = from_array(occ, 0.1)
    robot, window = RobotConfig(radius_m=0.3), WindowConfig()
    # 0.32 m from the wall at 0.5 m/s facing it: every sample (v >= 0.48) touches it on its
    # first step, so none can brake in time.
    pose = (3.0 - 0.32, 2.5, 0.0)
    assert float(grid.distance.lookup(np.array(pose[:2]))) == pytest.approx(0.32)
    planner = dwa_planner(robot=robot, window=window)
    d = _plan(planner, grid, pose, (0.5, 0.05), ObstacleState.empty(), (4.5, 2.5))
    assert d.status is PlanStatus.NO_ADMISSIBLE
    assert d.n_admissible == 0 and d.best_index == -1 and d.terms == ()
    assert d.n_samples == 55
    assert d.rejected == {"collision": 55}
    # Not the blind straight brake (0.48, 0.0) of old: the candidate whose braking continuation
    # touches latest, which here is the slowest one turning hardest away from the wall.
    from fuzzydwa.planning.core.window import continuation_check, sample_window

    cands = np.vstack([sample_window((0.5, 0.05), robot, window), [[0.5 * 0.96, 0.05 * 0.96]]])
    check = continuation_check(pose, cands, grid.distance, ObstacleState.empty(), robot,
                               window, predict=False)
    chosen = check.first_contact[np.flatnonzero(np.all(np.isclose(cands, d.command), 1))[0]]
    assert chosen == check.first_contact.max()
    assert d.command[0] == pytest.approx(0.48) and abs(d.command[1]) > 0.1
    ref = oracle_dwa(pose, (0.5, 0.05), grid, ObstacleState.empty(), robot, window,
                     (0.8, 0.1, 0.1), (4.5, 2.5))
    assert not any(ref.admissible)


def test_moving_obstacle_ahead_is_avoided_when_predicted():
    # An obstacle coming head-on at 2 m/s: held still (classic) it stays 2.4 m beyond the
    # footprint and never touches a rollout; predicted, it meets every rollout after about 1 s,
    # sooner than the robot (0.5 m/s, 0.2 m/s^2) can stop.
    grid = from_array(np.pad(np.zeros((98, 98), bool), 1, constant_values=True), 0.1)
    obstacles = ObstacleState(np.array([[6.0, 5.0]]), np.array([[-2.0, 0.0]]), np.array([0.3]),
                              np.array([False]), np.array([0]))
    robot, window = RobotConfig(), WindowConfig()
    pose, vel, goal = (3.0, 5.0, 0.0), (0.5, 0.0), (9.0, 5.0)
    classic = _plan(dwa_planner(robot=robot, window=window), grid, pose, vel, obstacles, goal)
    assert classic.n_admissible == classic.n_samples
    predicted = _plan(dwa_planner(robot=robot, window=window, predict_obstacles=True), grid,
                      pose, vel, obstacles, goal)
    assert predicted.n_admissible == 0
    assert predicted.status is PlanStatus.NO_ADMISSIBLE
    ref = oracle_dwa(pose, vel, grid, obstacles, robot, window, (0.8, 0.1, 0.1), goal,
                     predict=True)
    assert not any(ref.admissible)


# ---------------------------------------------------------------------------------------------
# Parameters and contract
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("weights", [
    (1.0, 2.0), (0.1, 0.2, 0.3, 0.4), (-0.1, 0.5, 0.5), (float("nan"), 0.1, 0.1),
    (float("inf"), 0.1, 0.1), (0.0, 0.0, 0.0), ("a", 0.1, 0.1), None,
])
def test_bad_weights_are_planner_errors(weights):
    with pytest.raises(PlannerError):
        validate_weights(weights, "test")
    with pytest.raises(PlannerError):
        dwa_planner(robot=RobotConfig(), window=WindowConfig(), weights=weights)
    with pytest.raises(PlannerError):
        make_planner("dwa", RobotConfig(), WindowConfig(), {"weights": weights})


def test_good_weights_and_registry():
    assert validate_weights([0, 1, "0.5"], "t") == (0.0, 1.0, 0.5)
    p = make_planner("dwa", RobotConfig(), WindowConfig(), {"weights": (0.2, 0.3, 0.5)})
    assert isinstance(p, SampledLocalPlanner) and p.weighting.values == (0.2, 0.3, 0.5)
    with pytest.raises(PlannerError, match="weights"):
        make_planner("dwa", RobotConfig(), WindowConfig(), {"weight": (0.2, 0.3, 0.5)})
    with pytest.raises(PlannerError, match="dwa"):
        make_planner("dwaa", RobotConfig(), WindowConfig())
    with pytest.raises(PlannerError):
        dwa_planner(robot=RobotConfig(), window=None)  # type: ignore[arg-type]


def test_plan_before_reset_is_an_error_and_plan_is_deterministic():
    grid = from_array(np.pad(np.zeros((30, 30), bool), 1, constant_values=True), 0.1)
    planner = dwa_planner(robot=RobotConfig(), window=WindowConfig())
    obs = Observation(0.0, (1.0, 1.0, 0.3), (0.2, 0.0), grid, 0, ObstacleState.empty(),
                      (2.5, 2.5))
    with pytest.raises(PlannerError):
        planner.plan(obs)
    planner.reset(Problem((1.0, 1.0, 0.3), (2.5, 2.5), grid, planner.robot, planner.window))
    a, b = planner.plan(obs), planner.plan(obs)
    assert a == b
    assert planner.global_path is None and planner.subgoals is None
