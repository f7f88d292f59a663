"""The local distance-field update agrees with a full transform where it promises to."""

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
