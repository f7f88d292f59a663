import numpy as np

from fuzzydwa.perception.pipeline import LidarPerception, no_return_reach
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.lidar import LidarConfig
from fuzzydwa.world.obstacles import ConstantVelocity, DynamicObstacle
from fuzzydwa.world.world import World


def _world():
    occ = np.zeros((100, 100), dtype=bool)
    occ[:, :2] = occ[:, -2:] = occ[:2, :] = occ[-2:, :] = True  # a 10 m room
    known = OccupancyGrid(occ.copy(), 0.1)
    true = occ.copy()
    true[40:45, 60:65] = True  # a box the robot does not know
    mover = DynamicObstacle("disc", 0.3, ConstantVelocity((7.0, 2.0), (0.0, 0.5)), "p")
    return World(known, OccupancyGrid(true, 0.1), (mover,))


def test_the_pipeline_tracks_the_mover_and_maps_the_unknown_box():
    world = _world()
    pp = LidarPerception(world, LidarConfig(fov_deg=360, n_beams=720, max_range_m=12.0),
                         exact_within_m=3.3)
    pose = (2.0, 5.0, 0.0)
    for k in range(30):
        out = pp.step(0.1 * k, pose, pose, None)
    # the mover: one track, its velocity within 0.1 m/s and its position within 0.1 m
    assert len(out.obstacles) == 1
    truth = world.obstacles_at(2.9)
    assert np.linalg.norm(out.obstacles.velocity[0] - truth.velocity[0]) < 0.1
    assert np.linalg.norm(out.obstacles.position[0] - truth.position[0]) < 0.1
    assert out.covariance.shape == (1, 4, 4)
    grid = out.grid.occupied
    # the unknown box's face toward the robot is marked, the mover's trail is not
    assert grid[40:45, 60].any()
    trail = grid[20:45, 66:74]  # x 6.6-7.4 m, y 2.0-4.5 m: where the disc has been
    assert not trail.any()
    # nothing the true world does not hold, but for a cell round a corner: the default
    # mark_beyond_m takes each return's cell 3 cm beyond it along its beam, and a beam that
    # meets a face a few millimetres from its corner is carried round it
    extra = np.argwhere(grid & ~world.true.occupied)
    occ = world.true.occupied
    for iy, ix in extra:
        assert occ[max(iy - 1, 0):iy + 2, max(ix - 1, 0):ix + 2].any()
    assert len(extra) <= 4  # the box's corners, at most
    exact = LidarPerception(world, LidarConfig(fov_deg=360, n_beams=720, max_range_m=12.0),
                            exact_within_m=3.3, mark_beyond_m=0.0)
    for k in range(30):
        got = exact.step(0.1 * k, pose, pose, None)
    assert not (got.grid.occupied & ~world.true.occupied).any()  # marked where they fall


def test_the_pipeline_reads_returns_at_the_given_pose():
    world = _world()
    pp = LidarPerception(world, LidarConfig(fov_deg=360, n_beams=360, max_range_m=12.0),
                         exact_within_m=3.3)
    true_pose = (2.0, 5.0, 0.0)
    shifted = (2.2, 5.0, 0.0)  # an estimate 0.2 m off
    out = pp.step(0.0, true_pose, shifted, None)
    # every return is placed 0.2 m further in x than where it truly is
    near_wall = out.points[np.abs(out.points[:, 1] - 5.0) < 0.05]
    assert np.allclose(near_wall[near_wall[:, 0] > 5, 0], 9.8 + 0.2, atol=1e-6)


def test_the_trackers_map_is_the_full_transform_of_known_and_aged_marks():
    """The locally updated map equals the known map plus the marks held static_after_s, and its
    field the full transform's wherever the tracker reads it, as marks join and leave."""
    world = _world()
    pp = LidarPerception(world, LidarConfig(fov_deg=360, n_beams=360, max_range_m=12.0),
                         exact_within_m=3.3, persistence_s=0.5, static_after_s=0.3)
    first: dict[int, float] = {}
    joined = left = 0
    before = np.zeros(world.known.shape, dtype=bool)
    for k in range(60):  # circling the unknown box: its faces come into and leave view
        t = 0.1 * k
        a = 2 * np.pi * k / 60
        pose = (6.25 + 2.0 * np.cos(a), 4.25 + 2.0 * np.sin(a), 0.0)
        w = world.known.shape[1]
        marked = pp.costmap.marked_cells  # what the tracker reads at this scan: the last marks
        pp.step(t, pose, pose, None)
        flat = set((marked[:, 1] * w + marked[:, 0]).tolist())
        first = {f: first.get(f, t) for f in flat}
        aged = np.zeros(world.known.shape, dtype=bool)
        for f, t0 in first.items():
            if t - t0 >= 0.3:
                aged.flat[f] = True
        expect = world.known.occupied | aged
        got = pp.static_map
        assert np.array_equal(got.occupied, expect), k
        full = OccupancyGrid(expect, 0.1).distance.values
        near = np.abs(full) < pp._static_exact_m
        assert np.array_equal(got.distance.values[near], full[near]), k
        assert (got.distance.values[~near] >= pp._static_exact_m - 1e-12).all()
        joined += int((aged & ~before).sum())
        left += int((before & ~aged).sum())
        before = aged
    assert joined > 0 and left > 0  # both directions were exercised


def test_a_beam_without_a_return_between_returns_sees_only_short_of_them():
    inf = np.inf
    r = np.array([2.0, inf, 3.0, inf, inf, inf, -inf, 1.0])
    reach = no_return_reach(r, 8.0, 0.2, full_turn=False)
    # between returns at 2 m and 3 m: 0.2 m short of the nearer; beside one return: short of
    # it; with no return beside it: the full reach; too close to read: nothing
    assert reach.tolist() == [2.0, 1.8, 3.0, 2.8, 8.0, 8.0, 0.0, 1.0]
    # on a full turn the last beam is beside the first
    ring = no_return_reach(np.array([inf, 4.0, 5.0, 1.5]), 8.0, 0.5, full_turn=True)
    assert ring[0] == 1.0
    assert no_return_reach(np.array([inf, 4.0, 5.0, 1.5]), 8.0, 0.5, full_turn=False)[0] == 3.5


def test_dropouts_do_not_clear_holes_in_a_wall():
    """Returns lost at random (a lidar's dropouts read as 'no return'; 5 %, the harsh preset's
    rate) leave the wall whole."""
    occ = np.zeros((100, 100), dtype=bool)
    true = occ.copy()
    true[60:62, 10:90] = True  # a wall 1 m ahead of the robot, unknown
    world = World(OccupancyGrid(occ, 0.1), OccupancyGrid(true, 0.1), ())
    pp = LidarPerception(world, LidarConfig(fov_deg=180, n_beams=360, max_range_m=12.0,
                                            dropout=0.05), exact_within_m=3.3)
    rng = np.random.default_rng(0)
    pose = (5.0, 5.0, np.pi / 2)
    first = pp.step(0.0, pose, pose, rng)
    for k in range(1, 40):  # beyond the persistence and the tracker's static time
        out = pp.step(0.1 * k, pose, pose, rng)
        face = out.grid.occupied[60, 30:70]  # the part of the face straight ahead
        assert face.all(), k
        # nothing flickers: no cell behind the face cleared by a lost return and marked again
        assert out.version == first.version, k
    assert len(out.obstacles) == 0  # and no piece of it is taken for a moving obstacle
