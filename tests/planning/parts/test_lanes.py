"""Lane memory (planning.parts.lanes): where moving obstacles have been ranks samples lower."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.errors import ConfigError, PlannerError
from fuzzydwa.planning.core.base import Observation, PlanStatus, Problem
from fuzzydwa.planning.parts.lanes import LaneMemory
from fuzzydwa.planning.presets.factory import make_planner
from fuzzydwa.planning.presets.local import SampledLocalPlanner
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.world import ObstacleState


def _one(x: float, y: float, size: float = 0.25, index: int = 0) -> ObstacleState:
    return ObstacleState(np.array([[x, y]]), np.array([[0.5, 0.0]]), np.array([size]),
                         np.array([False]), np.array([index]))


def test_a_point_is_kept_per_obstacle_every_spacing_and_forgotten_after_the_memory():
    lanes = LaneMemory(spacing_s=0.5, memory_s=2.0)
    for c in range(11):  # 0.0 .. 1.0 s, one cycle every 0.1 s
        lanes.observe(0.1 * c, _one(0.05 * c, 0.0))
    np.testing.assert_allclose(lanes.points, [[0.0, 0.0, 0.25], [0.25, 0.0, 0.25],
                                              [0.5, 0.0, 0.25]])
    lanes.observe(1.0, _one(9.0, 9.0, 0.4, index=1))  # another obstacle keeps its own trail
    assert lanes.points.shape == (4, 3) and tuple(lanes.points[-1]) == (9.0, 9.0, 0.4)
    lanes.observe(2.6, _one(1.0, 0.0))  # t - 2 s: the points of 0.0 and 0.5 s go
    np.testing.assert_allclose(lanes.points[:, 0], [0.5, 9.0, 1.0])
    lanes.reset()
    assert lanes.points.shape == (0, 3)


def test_the_factor_falls_linearly_from_the_gap_to_contact():
    lanes = LaneMemory(penalty=0.5, gap_m=0.5)
    lanes.observe(0.0, _one(0.0, 0.0, size=0.2))
    r = 0.3
    # end points at disc clearance 0 (touching), 0.25 (half the gap), 0.5 (the gap) and beyond
    ex = np.array([0.5, 0.75, 1.0, 3.0, 0.0])
    ey = np.zeros(5)
    np.testing.assert_allclose(lanes.factor(ex, ey, r), [0.5, 0.75, 1.0, 1.0, 0.5])
    assert lanes.factor(np.array([1.0, 3.0]), np.zeros(2), r) is None  # nothing within the gap


def test_no_penalty_keeps_nothing_and_bad_settings_are_config_errors():
    off = LaneMemory(penalty=0.0)
    off.observe(0.0, _one(0.0, 0.0))
    assert off.points.shape == (0, 3) and off.factor(np.zeros(1), np.zeros(1), 0.3) is None
    for bad in ({"penalty": 1.5}, {"penalty": -0.1}, {"gap_m": 0.0}, {"penalty": math.nan},
                {"spacing_s": -1.0}, {"penalty": "0.5"}, {"gap_m": None}):
        with pytest.raises(ConfigError):
            LaneMemory(**bad)
    for bad in ({"lane_penalty": 2.0}, {"lane_penalty": math.nan}, {"lane_gap_m": -1.0}):
        with pytest.raises(PlannerError, match=f"^fuzzy-dwa: {next(iter(bad))} must be"):
            make_planner("fuzzy-dwa", RobotConfig(), WindowConfig(), bad)


def _planner(penalty: float, fuse: bool, detour: float = 0.0) -> SampledLocalPlanner:
    p = make_planner("fuzzy-dwa", RobotConfig(), WindowConfig(),
                     {"lane_penalty": penalty, "recovery": {"enabled": False},
                      "lane_detour_ratio": detour})
    assert isinstance(p, SampledLocalPlanner)
    p.fuse = fuse
    return p


def _ahead_of(p: SampledLocalPlanner, grid: OccupancyGrid, trail: bool) -> tuple:
    """One cycle in an open field, driving at 0.5 m/s toward the goal straight ahead; with
    ``trail`` an obstacle has passed along the left of the way ahead (sensed then, gone now)."""
    pose, vel, goal = (2.0, 5.0, 0.0), (0.5, 0.0), (9.0, 5.0)
    p.reset(Problem(pose, goal, grid, p.robot, p.window))
    if trail:  # it went along y = 5.45 m, from x = 2.5 to x = 5.5, a few seconds ago
        for c in range(13):
            obs = Observation(0.5 * c, pose, vel, grid, 0, _one(2.5 + 0.25 * c, 5.45, 0.0),
                              goal)
            p.lanes.observe(obs.time_s, obs.obstacles)  # type: ignore[union-attr]
    return p.plan(Observation(7.0, pose, vel, grid, 0, ObstacleState.empty(), goal))


def test_a_lane_across_the_way_ahead_changes_the_choice_and_both_paths_agree():
    grid = OccupancyGrid(np.zeros((100, 110), dtype=bool), 0.1)
    plain = _ahead_of(_planner(0.5, True), grid, trail=False)
    with_lane = {f: _ahead_of(_planner(0.5, f), grid, trail=True) for f in (True, False)}
    fused, parts = with_lane[True], with_lane[False]
    assert plain.status == fused.status == PlanStatus.OK
    # the fused cycle and the named parts decide alike with the lane factor
    assert (fused.command, fused.best_index, fused.terms) == \
        (parts.command, parts.best_index, parts.terms)
    # straight on ends 3 s later 0.45 m right of the trail, inside its gap; the planner now
    # turns right, away from it
    assert abs(plain.command[1]) < 1e-9 and fused.command[1] < 0
    zero = _ahead_of(_planner(0.0, True), grid, trail=True)
    assert zero.command == plain.command  # without the penalty the trail changes nothing


def test_the_compiled_factor_is_the_formula_over_every_kept_point():
    rng = np.random.default_rng(1)
    for _ in range(100):
        b, n = int(rng.integers(1, 60)), int(rng.integers(1, 300))
        ex, ey = rng.uniform(0, 5, b), rng.uniform(0, 5, b)
        lanes = LaneMemory(penalty=0.5, gap_m=0.5)
        lanes._xys = np.column_stack([rng.uniform(-3, 8, n), rng.uniform(-3, 8, n),
                                      rng.uniform(0, 0.5, n)])
        d = np.hypot(ex[:, None] - lanes.points[None, :, 0],
                     ey[:, None] - lanes.points[None, :, 1]) - lanes.points[None, :, 2] - 0.3
        want = 1 - 0.5 * np.clip((0.5 - d.min(axis=1)) / 0.5, 0, 1)
        got = lanes.factor(ex, ey, 0.3)
        if (want == 1).all():
            assert got is None
        else:
            np.testing.assert_allclose(got, want, atol=1e-12)


def _empty() -> ObstacleState:
    return ObstacleState.empty()


def test_the_patience_fades_the_penalty_after_waiting_and_restores_it_on_way_made():
    lanes = LaneMemory(penalty=0.5, gap_m=0.5, patience_s=5.0)
    lanes.observe(0.0, _one(0.0, 0.0, size=0.2), (5.0, 0.0))  # the obstacle passes, far off
    end = (np.array([0.5]), np.zeros(1))  # an end point touching the remembered surface
    for t, scale in ((0.1, 1.0), (5.0, 1.0), (7.5, 0.5), (10.0, 0.0), (12.0, 0.0)):
        # standing still; an obstacle in sight does not hold the patience back
        lanes.observe(t, _one(5.5, 0.0, size=0.2, index=1) if t == 7.5 else _empty(),
                      (5.0, 0.0))
        assert lanes.scale == pytest.approx(scale)
        got = lanes.factor(*end, 0.3)
        if scale == 0.0:
            assert got is None
        else:
            np.testing.assert_allclose(got, [1 - 0.5 * scale])
    lanes.observe(12.1, _empty(), (5.0, 0.29))  # under PROGRESS_M: still waiting
    assert lanes.scale == 0.0
    lanes.observe(12.2, _empty(), (5.0, 0.31))  # moved on: the penalty is back in full
    assert lanes.scale == 1.0
    np.testing.assert_allclose(lanes.factor(*end, 0.3), [0.5])
    # turning on the spot or edging to and fro within PROGRESS_M does not start it afresh
    for c in range(1, 101):
        lanes.observe(12.2 + 0.1 * c, _empty(), (5.0 + (0.2 if c % 2 else -0.05), 0.31))
    assert lanes.scale == 0.0
    never = LaneMemory(penalty=0.5)  # the default: no patience, the memory as before
    for c in range(300):
        never.observe(0.1 * c, _empty() if c else _one(1.0, 0.0), (0.0, 0.0))
    assert never.scale == 1.0 and never.factor(np.array([1.0]), np.zeros(1), 0.3) is not None


def test_bad_patience_settings_are_one_line_errors():
    for bad in ({"patience_s": 0.0}, {"patience_s": -1.0}, {"patience_s": math.nan},
                {"patience_s": "soon"}):
        with pytest.raises(ConfigError):
            LaneMemory(**bad)
    for bad in ({"lane_patience_s": 0}, {"lane_patience_s": math.nan},
                {"lane_patience_s": "soon"}, {"lane_patience_s": None}):
        with pytest.raises(PlannerError, match=f"^fuzzy-dwa: {next(iter(bad))} must be"):
            make_planner("fuzzy-dwa", RobotConfig(), WindowConfig(), bad)


def test_a_planner_held_by_a_lane_decides_as_without_it_once_its_patience_is_spent():
    grid = OccupancyGrid(np.zeros((100, 110), dtype=bool), 0.1)
    plain = _ahead_of(_planner(0.0, True), grid, trail=True)
    for fuse in (True, False):
        p = _planner(0.5, fuse)
        held = _ahead_of(p, grid, trail=True)
        assert held.command != plain.command  # the lane turns it (see above)
        pose, vel, goal = (2.0, 5.0, 0.0), (0.5, 0.0), (9.0, 5.0)
        # ... and it is still where it was 10 s later, with no moving obstacle in sight
        obs = Observation(17.1, pose, vel, grid, 0, ObstacleState.empty(), goal)
        assert p.lanes is not None and p.lanes.scale == 1.0
        assert p.plan(obs).command == plain.command
        assert p.lanes.scale == 0.0


def _trail(lanes: LaneMemory, xs: np.ndarray, y: float, size: float = 0.2) -> None:
    """An obstacle seen along y = ``y`` at the x values ``xs``, one kept point each."""
    for c, x in enumerate(xs):
        lanes.observe(0.5 * c, _one(float(x), y, size))


def test_blocked_cells_are_the_kept_discs_less_the_free_ones():
    grid = OccupancyGrid(np.zeros((60, 80), dtype=bool), 0.1)  # 8 m x 6 m
    lanes = LaneMemory(gap_m=0.75)
    _trail(lanes, np.array([2.0, 4.0]), 3.0, size=0.2)
    mask = lanes.blocked_cells(grid, 0.3)
    centres = grid.cell_to_world(np.stack(np.meshgrid(np.arange(80), np.arange(60)), -1))
    d = np.minimum(np.hypot(centres[..., 0] - 2.0, centres[..., 1] - 3.0),
                   np.hypot(centres[..., 0] - 4.0, centres[..., 1] - 3.0))
    np.testing.assert_array_equal(mask, d < 0.5)  # size 0.2 + clearance 0.3
    freed = lanes.blocked_cells(grid, 0.3, ((4.0, 3.0, 0.35),))
    np.testing.assert_array_equal(freed, (d < 0.5) & (np.hypot(centres[..., 0] - 4.0,
                                                               centres[..., 1] - 3.0) >= 0.35))
    assert not LaneMemory().blocked_cells(grid, 0.3).any()  # nothing seen, nothing blocked


def test_blocked_cells_hold_a_sensed_obstacles_way_ahead():
    grid = OccupancyGrid(np.zeros((60, 80), dtype=bool), 0.1)
    lanes = LaneMemory()
    moving = ObstacleState(np.array([[1.0, 3.0]]), np.array([[0.5, 0.0]]), np.array([0.1]),
                           np.array([False]), np.array([0]))
    lanes.observe(0.0, moving)
    near = lanes.blocked_cells(grid, 0.2)
    ahead = lanes.blocked_cells(grid, 0.2, sensed=moving, ahead_s=4.0)
    row = grid.world_to_cell(np.array([[x, 3.0] for x in (1.0, 2.0, 3.0, 4.4)]))
    assert near[row[0, 1], row[0, 0]] and not near[row[1, 1], row[1, 0]]
    # 0.5 m/s for 4 s: blocked up to x = 3.0 (+ 0.3 m), not at 4.4
    assert all(ahead[r[1], r[0]] for r in row[:3]) and not ahead[row[3, 1], row[3, 0]]


def test_a_detour_is_due_once_per_place_the_robot_has_waited_at():
    lanes = LaneMemory(patience_s=5.0)
    seen = _one(9.0, 9.0)
    due = []
    for c in range(120):  # 12 s at one place, then on, then 6 s at another place
        t = 0.1 * c
        xy = (0.0, 0.0) if t < 7.0 else (1.0, 0.0)
        lanes.observe(t, seen, xy)
        if lanes.detour_due(2.0):
            assert lanes.detour_due(2.0)  # a query: asking again changes nothing
            due.append(round(t, 1))
            lanes.mark_detour_tried()
    assert due == [2.0, 9.0]
    assert not LaneMemory(penalty=0.0).detour_due(0.0)


def _crosses(grid: OccupancyGrid, p: SampledLocalPlanner, route: np.ndarray) -> bool:
    """Whether ``route`` (sampled every few cm) enters the cells where the footprint (0.3 m)
    comes within the lanes' gap (0.75 m) of the trail, the surroundings of the robot (2, 5)
    and the goal (9, 5) left open: the cells a detour keeps out of."""
    assert p.lanes is not None
    blocked = p.lanes.blocked_cells(grid, 0.3 + 0.75, ((2.0, 5.0, 0.75), (9.0, 5.0, 0.75)))
    pts = np.concatenate([np.linspace(a, b, 50)
                          for a, b in zip(route[:-1], route[1:], strict=True)])
    cells = grid.world_to_cell(pts)
    return bool(blocked[cells[:, 1], cells[:, 0]].any())


def test_a_planner_whose_route_crosses_a_lane_takes_a_route_round_it():
    grid = OccupancyGrid(np.zeros((100, 110), dtype=bool), 0.1)
    still = _planner(0.5, True, detour=0.0)
    _ahead_of(still, grid, trail=True)
    straight = still.global_path
    p = _planner(0.5, True, detour=2.0)
    _ahead_of(p, grid, trail=True)  # its cycle at 7 s is the first route check (every 2 s)
    assert still.detours == 0 and p.detours == 1
    assert _crosses(grid, p, straight) and not _crosses(grid, p, p.global_path)
    # a tight limit on the detour's length keeps the straight route
    short = _planner(0.5, True, detour=0.5)
    _ahead_of(short, grid, trail=True)
    assert short.detours == 0 and np.array_equal(short.global_path, straight)


def test_the_recovery_layers_replan_goes_round_the_lanes_first():
    grid = OccupancyGrid(np.zeros((100, 110), dtype=bool), 0.1)
    p = _planner(0.5, True, detour=0.0)
    _ahead_of(p, grid, trail=True)
    straight = p.global_path.copy()
    pose, vel, goal = (2.0, 5.0, 0.0), (0.0, 0.0), (9.0, 5.0)
    obs = Observation(7.1, pose, vel, grid, 0, ObstacleState.empty(), goal)
    assert p.replan_route(obs, 0.3) and p.detours == 0  # without detours: the inflation's replan
    p.lane_detour_ratio = 2.0
    assert p.replan_route(obs, 0.3) and p.detours == 1
    assert _crosses(grid, p, straight) and not _crosses(grid, p, p.global_path)


def test_bad_detour_settings_are_one_line_errors():
    for bad in ({"lane_detour_ratio": -1.0}, {"lane_detour_every_s": 0.0},
                {"lane_detour_ahead_s": math.nan}):
        with pytest.raises(PlannerError, match=f"^fuzzy-dwa: {next(iter(bad))} must be"):
            make_planner("fuzzy-dwa", RobotConfig(), WindowConfig(), bad)
