"""Static shapes, their rasterisation, motion models and the shape distance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzydwa.errors import ConfigError
from fuzzydwa.world.grid import from_array
from fuzzydwa.world.obstacles import (
    BackAndForth,
    ConstantVelocity,
    Disc,
    DynamicObstacle,
    Rect,
    WaypointLoop,
    rasterise,
    shape_distance,
)


def _centres(grid):
    h, w = grid.shape
    res = grid.resolution_m
    ox, oy = grid.origin_xy_m
    return [((iy, ix), (ox + (ix + 0.5) * res, oy + (iy + 0.5) * res))
            for iy in range(h) for ix in range(w)]


# ---------------------------------------------------------------------------------------------
# Rasterisation
# ---------------------------------------------------------------------------------------------

def test_rasterise_rect_and_disc_by_cell_centres():
    grid = from_array(np.zeros((20, 30)), 0.1, (-1.0, 0.5))
    rect = Rect(-0.62, 0.9, 0.33, 1.27)
    disc = Disc(1.2, 1.8, 0.35)
    mask = rasterise(grid, [rect, disc])
    expected = np.zeros(grid.shape, dtype=bool)
    for (iy, ix), (x, y) in _centres(grid):
        in_rect = rect.xmin <= x <= rect.xmax and rect.ymin <= y <= rect.ymax
        in_disc = math.hypot(x - disc.x, y - disc.y) <= disc.radius
        expected[iy, ix] = in_rect or in_disc
    np.testing.assert_array_equal(mask, expected)
    assert expected.sum() > 20
    # Each shape alone gives its part, and the union is their OR.
    np.testing.assert_array_equal(rasterise(grid, [rect]) | rasterise(grid, [disc]), mask)


def test_rasterise_keeps_shapes_smaller_than_a_cell():
    grid = from_array(np.zeros((5, 5)), 1.0)
    # Neither shape contains a cell centre, but each marks the cell holding its centre.
    mask = rasterise(grid, [Disc(1.1, 3.2, 0.2), Rect(3.05, 0.1, 3.3, 0.3)])
    expected = np.zeros((5, 5), dtype=bool)
    expected[3, 1] = True
    expected[0, 3] = True
    np.testing.assert_array_equal(mask, expected)


def test_rasterise_shape_outside_grid_marks_nothing():
    grid = from_array(np.zeros((4, 4)), 1.0)
    assert not rasterise(grid, [Disc(10.0, 10.0, 0.5), Rect(-5, -5, -4, -4)]).any()
    assert not rasterise(grid, []).any()


# ---------------------------------------------------------------------------------------------
# Motion models
# ---------------------------------------------------------------------------------------------

def test_constant_velocity():
    m = ConstantVelocity((1.0, -2.0), (0.5, 0.25))
    t = np.array([0.0, 1.0, 4.0, 10.5])
    np.testing.assert_allclose(m.position(t), np.stack([1 + 0.5 * t, -2 + 0.25 * t], axis=1))
    v = m.velocity_at(t)
    assert v.shape == (4, 2)
    np.testing.assert_allclose(v, np.tile([0.5, 0.25], (4, 1)))
    assert m.position(np.array(2.0)).shape == (2,)


@pytest.mark.parametrize(("a", "b", "speed"), [((0.0, 0.0), (4.0, 0.0), 1.0),
                                               ((1.0, 2.0), (-2.0, 6.0), 0.8)])
def test_back_and_forth_shuttles_with_period_2L_over_speed(a, b, speed):
    a_, b_ = np.array(a), np.array(b)
    length = float(np.hypot(*(b_ - a_)))
    period = 2 * length / speed
    m = BackAndForth(a, b, speed)
    np.testing.assert_allclose(m.position(np.array(0.0)), a_, atol=1e-12)
    np.testing.assert_allclose(m.position(np.array(period / 2)), b_, atol=1e-12)
    np.testing.assert_allclose(m.position(np.array(period)), a_, atol=1e-12)
    np.testing.assert_allclose(m.position(np.array(period / 4)), (a_ + b_) / 2, atol=1e-12)
    np.testing.assert_allclose(m.position(np.array(3 * period / 4)), (a_ + b_) / 2, atol=1e-12)

    unit = (b_ - a_) / length
    np.testing.assert_allclose(m.velocity_at(np.array(period / 4)), speed * unit, atol=1e-12)
    np.testing.assert_allclose(m.velocity_at(np.array(3 * period / 4)), -speed * unit,
                               atol=1e-12)

    t = np.linspace(0.0, 3 * period, 301)
    pos = m.position(t)
    # Always on the segment, never beyond its ends.
    s = (pos - a_) @ unit
    assert np.all(s >= -1e-9) and np.all(s <= length + 1e-9)
    np.testing.assert_allclose(pos - a_, np.outer(s, unit), atol=1e-9)
    # Periodic.
    np.testing.assert_allclose(m.position(t + period), pos, atol=1e-9)
    # Velocity matches the finite difference of position away from the turning points.
    h = 1e-6
    fd = (m.position(t + h) - m.position(t - h)) / (2 * h)
    phase = np.mod(t, period / 2)
    away = (phase > 1e-3) & (phase < period / 2 - 1e-3)
    np.testing.assert_allclose(m.velocity_at(t)[away], fd[away], atol=1e-5)
    # Speed is constant.
    np.testing.assert_allclose(np.hypot(*m.velocity_at(t).T), speed)


def test_back_and_forth_phase_shifts_time():
    base = BackAndForth((0.0, 0.0), (3.0, 4.0), 1.25)
    shifted = BackAndForth((0.0, 0.0), (3.0, 4.0), 1.25, phase_s=1.7)
    t = np.linspace(0.0, 20.0, 97)
    np.testing.assert_allclose(shifted.position(t), base.position(t + 1.7), atol=1e-12)
    np.testing.assert_allclose(shifted.velocity_at(t[1:-1]), base.velocity_at(t[1:-1] + 1.7),
                               atol=1e-12)
    # Half a period of phase starts at the far end, moving back.
    half = BackAndForth((0.0, 0.0), (3.0, 4.0), 1.25, phase_s=5.0 / 1.25)
    np.testing.assert_allclose(half.position(np.array(0.0)), (3.0, 4.0), atol=1e-12)
    np.testing.assert_allclose(half.velocity_at(np.array(0.1)), (-0.75, -1.0), atol=1e-12)


def test_waypoint_loop_closes():
    pts = [(0.0, 0.0), (2.0, 0.0), (2.0, 1.0), (0.0, 1.0)]
    speed = 0.5
    m = WaypointLoop(pts, speed)
    perimeter = 6.0
    lap = perimeter / speed
    # Each waypoint is reached after the cumulative length of the sides before it.
    for p, s in zip(pts, (0.0, 2.0, 3.0, 5.0), strict=True):
        np.testing.assert_allclose(m.position(np.array(s / speed)), p, atol=1e-12)
    np.testing.assert_allclose(m.position(np.array(lap)), pts[0], atol=1e-12)
    # The closing side (0, 1) -> (0, 0) is travelled downwards.
    np.testing.assert_allclose(m.position(np.array(5.5 / speed)), (0.0, 0.5), atol=1e-12)
    np.testing.assert_allclose(m.velocity_at(np.array(5.5 / speed)), (0.0, -speed), atol=1e-12)
    np.testing.assert_allclose(m.velocity_at(np.array(1.0 / speed)), (speed, 0.0), atol=1e-12)
    t = np.linspace(0, 3 * lap, 211)
    np.testing.assert_allclose(m.position(t + lap), m.position(t), atol=1e-9)
    shifted = WaypointLoop(pts, speed, phase_s=2.0)
    np.testing.assert_allclose(shifted.position(t), m.position(t + 2.0), atol=1e-12)


# ---------------------------------------------------------------------------------------------
# Shape distance
# ---------------------------------------------------------------------------------------------

def test_shape_distance_disc_is_exact():
    rng = np.random.default_rng(1)
    p = rng.uniform(-3, 3, size=(200, 2))
    c = np.array([0.4, -0.2])
    r = 0.7
    d = shape_distance(p[:, 0], p[:, 1], c[0], c[1], r, False)
    np.testing.assert_allclose(d, np.hypot(p[:, 0] - c[0], p[:, 1] - c[1]) - r, atol=1e-12)


def _square_boundary(cx: float, cy: float, half: float, n: int) -> np.ndarray:
    s = np.linspace(-half, half, n)
    ones = np.full(n, half)
    xs = np.concatenate([s, s, ones, -ones]) + cx
    ys = np.concatenate([ones, -ones, s, s]) + cy
    return np.stack([xs, ys], axis=1)


def test_shape_distance_square_matches_sampled_boundary():
    rng = np.random.default_rng(2)
    cx, cy, half = 1.0, -0.5, 0.6
    boundary = _square_boundary(cx, cy, half, 4001)
    spacing = 2 * half / 4000
    p = rng.uniform(-2.5, 2.5, size=(400, 2)) + np.array([cx, cy])
    d = shape_distance(p[:, 0], p[:, 1], cx, cy, half, True)
    brute = np.min(np.hypot(p[:, None, 0] - boundary[None, :, 0],
                            p[:, None, 1] - boundary[None, :, 1]), axis=1)
    inside = (np.abs(p[:, 0] - cx) < half) & (np.abs(p[:, 1] - cy) < half)
    assert inside.sum() > 5 and (~inside).sum() > 100
    signed = np.where(inside, -brute, brute)
    np.testing.assert_allclose(d, signed, atol=spacing)
    # Exactly known values: beside a face, diagonally off a corner, at the centre.
    assert float(shape_distance(cx + half + 0.3, cy, cx, cy, half, True)) == pytest.approx(0.3)
    assert float(shape_distance(cx + half + 0.3, cy + half + 0.4, cx, cy, half, True)) == \
        pytest.approx(0.5)
    assert float(shape_distance(cx, cy, cx, cy, half, True)) == pytest.approx(-half)


def test_shape_distance_broadcasts_over_mixed_obstacles():
    px = np.array([[0.0], [5.0]])
    py = np.array([[0.0], [0.0]])
    cx = np.array([[2.0, 2.0]])
    cy = np.array([[0.0, 0.0]])
    size = np.array([[0.5, 0.5]])
    sq = np.array([[False, True]])
    d = shape_distance(px, py, cx, cy, size, sq)
    assert d.shape == (2, 2)
    np.testing.assert_allclose(d, [[1.5, 1.5], [2.5, 2.5]])
    d2 = shape_distance(np.array([[3.0]]), np.array([[1.0]]), cx, cy, size, sq)
    np.testing.assert_allclose(d2, [[math.sqrt(2) - 0.5, math.hypot(0.5, 0.5)]])


# ---------------------------------------------------------------------------------------------
# Validation
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("make", [
    lambda: Rect(1.0, 0.0, 1.0, 2.0),
    lambda: Rect(0.0, 2.0, 1.0, 1.0),
    lambda: Rect(0.0, 0.0, float("nan"), 1.0),
    lambda: Rect(0.0, 0.0, float("inf"), 1.0),
    lambda: Disc(0.0, 0.0, 0.0),
    lambda: Disc(0.0, 0.0, -1.0),
    lambda: Disc(float("nan"), 0.0, 1.0),
    lambda: ConstantVelocity((0.0, 0.0, 0.0), (1.0, 0.0)),
    lambda: ConstantVelocity((0.0, 0.0), (float("nan"), 0.0)),
    lambda: BackAndForth((0.0, 0.0), (0.0, 0.0), 1.0),
    lambda: BackAndForth((0.0, 0.0), (1.0, 0.0), -0.5),
    lambda: BackAndForth((0.0, 0.0), (1.0, 0.0), float("nan")),
    lambda: BackAndForth((0.0, float("inf")), (1.0, 0.0), 1.0),
    lambda: WaypointLoop([(0.0, 0.0)], 1.0),
    lambda: WaypointLoop([(1.0, 1.0), (1.0, 1.0), (1.0, 1.0)], 1.0),
    lambda: DynamicObstacle("triangle", 0.3, ConstantVelocity((0, 0), (1, 0))),  # type: ignore
    lambda: DynamicObstacle("disc", 0.0, ConstantVelocity((0, 0), (1, 0))),
    lambda: DynamicObstacle("square", float("nan"), ConstantVelocity((0, 0), (1, 0))),
])
def test_invalid_obstacles_raise_config_error(make):
    with pytest.raises(ConfigError):
        make()


def test_valid_dynamic_obstacle():
    d = DynamicObstacle("square", 0.25, BackAndForth((0, 0), (1, 0), 0.5), name="box")
    assert d.is_square and d.size_m == 0.25 and d.name == "box"
    assert not DynamicObstacle("disc", 0.3, ConstantVelocity((0, 0), (0, 0))).is_square


def test_rasterise_tests_each_shape_on_its_box_as_on_the_whole_grid() -> None:
    """Only the cells near a shape are tested: the same mask as every cell's centre tested."""
    from fuzzydwa.world.grid import OccupancyGrid

    rng = np.random.default_rng(3)
    for _ in range(300):
        res = float(rng.choice([0.05, 0.1, 0.137, 0.5, 1.0]))
        h, w = (int(v) for v in rng.integers(3, 80, 2))
        ox, oy = (float(v) for v in rng.normal(0.0, 5.0, 2))
        grid = OccupancyGrid(np.zeros((h, w), bool), res, (ox, oy))
        shapes: list[Rect | Disc] = []
        for _ in range(int(rng.integers(1, 6))):
            x0 = ox + rng.uniform(-2, w * res + 2)
            y0 = oy + rng.uniform(-2, h * res + 2)
            if rng.random() < 0.3:  # an edge exactly on a column of cell centres
                x0 = ox + (int(rng.integers(0, w)) + 0.5) * res
            if rng.random() < 0.5:
                shapes.append(Rect(x0, y0, x0 + rng.uniform(1e-3, 3), y0 + rng.uniform(1e-3, 3)))
            else:
                shapes.append(Disc(x0, y0, rng.uniform(1e-3, 3)))
        gx, gy = np.meshgrid(ox + (np.arange(w) + 0.5) * res, oy + (np.arange(h) + 0.5) * res)
        want = np.zeros((h, w), dtype=bool)
        for s in shapes:
            want |= s.contains(gx, gy)
            cx, cy = ((s.xmin + s.xmax) / 2, (s.ymin + s.ymax) / 2) if isinstance(s, Rect) \
                else (s.x, s.y)
            ix, iy = math.floor((cx - ox) / res), math.floor((cy - oy) / res)
            if 0 <= ix < w and 0 <= iy < h:
                want[iy, ix] = True
        np.testing.assert_array_equal(rasterise(grid, shapes), want)
