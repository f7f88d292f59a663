"""The local distance-field update agrees with a full transform where it promises to."""

import math

import numpy as np
import pytest

from fuzzydwa.world.grid import OccupancyGrid


@pytest.mark.parametrize("seed", range(10))
def test_local_update_matches_full_transform_below_the_exact_radius(seed: int) -> None:
    rng = np.random.default_rng(seed)
    occ = rng.random((80, 90)) < 0.02
    grid = OccupancyGrid(occ, 0.1, (1.0, -2.0))
    free = np.argwhere(~occ)
    cells = free[rng.choice(len(free), 15, replace=False)][:, ::-1]  # (ix, iy)
    updated = grid.with_cells_occupied(cells, exact_within_m=2.0)
    full = grid.with_occupied(updated.occupied).distance.values
    got = updated.distance.values
    assert updated.occupied[cells[:, 1], cells[:, 0]].all()
    near = (full < 2.0) & ~updated.occupied
    np.testing.assert_allclose(got[near], full[near])
    free_now = ~updated.occupied
    assert np.all(got[free_now] >= full[free_now] - 1e-12)  # never an underestimate
    assert np.all(got[cells[:, 1], cells[:, 0]] < 0)


def test_no_new_cells_keeps_the_field() -> None:
    grid = OccupancyGrid(np.eye(10, dtype=bool), 0.5)
    same = grid.with_cells_occupied(np.zeros((0, 2), dtype=np.int64), exact_within_m=1.0)
    np.testing.assert_array_equal(same.distance.values, grid.distance.values)


@pytest.mark.parametrize("seed", range(20))
def test_few_new_cells_give_the_windows_transform_bit_for_bit(seed: int) -> None:
    """Up to _FEW_CELLS new cells are measured directly: the same bits as the window's EDT."""
    from scipy import ndimage

    from fuzzydwa.world.grid import _FEW_CELLS, _lower_near_cells

    rng = np.random.default_rng(seed)
    for _ in range(50):
        h, w = (int(v) for v in rng.integers(5, 60, size=2))
        res = float(rng.choice([0.025, 0.05, 0.1, 0.137, 0.2]))
        values = rng.normal(size=(h, w)) * float(rng.choice([0.1, 1.0, 5.0]))
        n = int(rng.integers(1, _FEW_CELLS + 1))
        cells = np.stack([rng.integers(0, w, n), rng.integers(0, h, n)], axis=1)
        k = int(rng.integers(0, 30))
        x0, x1 = max(int(cells[:, 0].min()) - k, 0), min(int(cells[:, 0].max()) + k + 1, w)
        y0, y1 = max(int(cells[:, 1].min()) - k, 0), min(int(cells[:, 1].max()) + k + 1, h)
        want = values.copy()
        mask = np.ones((y1 - y0, x1 - x0), dtype=bool)
        mask[cells[:, 1] - y0, cells[:, 0] - x0] = False
        local = ndimage.distance_transform_edt(mask) * res - 0.5 * res
        local[~mask] = -0.5 * res
        want[y0:y1, x0:x1] = np.minimum(want[y0:y1, x0:x1], local)
        got = values.copy()
        changed = np.empty((y1 - y0) * (x1 - x0), dtype=np.int64)
        n = _lower_near_cells(got, cells.astype(np.int64), y0, y1, x0, x1, res, changed)
        np.testing.assert_array_equal(got.view(np.int64), want.view(np.int64))
        assert sorted(changed[:n]) == np.flatnonzero(got != values).tolist()


@pytest.mark.parametrize("seed", range(6))
def test_certificates_of_a_few_new_cells_are_the_windows(seed: int) -> None:
    """Updated from the cells a few new ones lowered: the certificates of the whole window's."""
    from fuzzydwa.world.grid import _clamped_step

    rng = np.random.default_rng(seed)
    occ = rng.random((70, 90)) < 0.03
    grid = OccupancyGrid(occ, 0.1, (0.5, -1.0))
    field = grid.distance
    caps = (0.4, 1.4, 3.3, math.inf)
    for cap in caps:
        field.certificate(cap)
    for _ in range(8):
        free = np.argwhere(~grid.occupied)
        cells = free[rng.choice(len(free), int(rng.integers(1, 10)), replace=False)][:, ::-1]
        new = grid.with_cells_occupied(cells, exact_within_m=2.0)
        h, w = field.values.shape
        k = int(math.ceil(2.0 / 0.1)) + 1
        x0, x1 = max(int(cells[:, 0].min()) - k, 0), min(int(cells[:, 0].max()) + k + 1, w)
        y0, y1 = max(int(cells[:, 1].min()) - k, 0), min(int(cells[:, 1].max()) + k + 1, h)
        for cap in caps:
            step, mag = field.certificate(cap)
            s2, m2 = _clamped_step(new.distance.values, cap, max(y0 - 1, 0), min(y1 + 1, h),
                                   max(x0 - 1, 0), min(x1 + 1, w))
            assert new.distance.certificate(cap) == (max(step, s2), max(mag, m2))
        grid, field = new, new.distance
