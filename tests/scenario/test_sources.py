import dataclasses
import sys
from collections import deque
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
from campaign_testkit import BARN_DIR, MOVINGAI_DIR, ROS_DIR, need  # noqa: E402

from fuzzydwa.errors import MapError, ScenarioError  # noqa: E402
from fuzzydwa.planning.core.base import innermost
from fuzzydwa.scenario import barn  # noqa: E402
from fuzzydwa.scenario.build import load_scenario  # noqa: E402
from fuzzydwa.scenario.generator import (  # noqa: E402
    connected,
    free_components,
    generate_static,
    sample_start_goal,
)
from fuzzydwa.scenario.sources import is_reference, load_reference


def bfs_connected(grid, radius, a, b):
    """Independent check: 4-connected BFS over cells the disc can occupy."""
    free = grid.distance.cell_centre_distance_m >= radius
    (ax, ay), (bx, by) = grid.world_to_cell(np.array([a, b]))
    seen = np.zeros_like(free)
    todo = deque([(ay, ax)])
    seen[ay, ax] = True
    h, w = free.shape
    while todo:
        y, x = todo.popleft()
        if (y, x) == (by, bx):
            return True
        for dy, dx in ((1, 0), (-1, 0), (0, 1), (0, -1)):
            ny, nx = y + dy, x + dx
            if 0 <= ny < h and 0 <= nx < w and free[ny, nx] and not seen[ny, nx]:
                seen[ny, nx] = True
                todo.append((ny, nx))
    return False


# -- BARN --------------------------------------------------------------------------------------

def test_barn_cells_land_where_the_readme_says():
    need(BARN_DIR)
    world = barn.load_barn_world(BARN_DIR, 0)
    grid = world.grid()
    r, c = np.meshgrid(np.arange(30), np.arange(30), indexing="ij")
    centres = np.column_stack([-4.425 + 0.15 * r.ravel(), 5.175 + 0.15 * c.ravel()])
    assert np.array_equal(grid.is_occupied_at(centres), world.field.ravel())
    xmin, xmax, ymin, ymax = grid.extent
    assert (xmin, xmax) == pytest.approx((-4.5, 0.0))
    assert ymin <= 3.0 - 1.0 and ymax >= 13.0 + 1.0
    # Outside the field: open space inside a one-cell wall.
    outside = (grid.cell_to_world(np.array([15, 5])), grid.cell_to_world(np.array([15, 80])))
    assert not grid.is_occupied_at(np.array(outside)).any()
    assert grid.occupied[0].all() and grid.occupied[-1].all() and grid.occupied[:, 0].all()


def test_barn_reference_paths_fit_the_jackal_disc_in_every_world():
    need(BARN_DIR)
    numbers = barn.barn_numbers(BARN_DIR)
    assert len(numbers) >= 100
    for n in numbers:
        w = barn.load_barn_world(BARN_DIR, n)
        poly = barn.reference_polyline(w.path_cells)
        clearance = w.grid().distance.lookup(poly)
        assert clearance.min() >= barn.JACKAL_RADIUS_M, n


def test_barn_t_opt_and_score():
    need(BARN_DIR)
    w = barn.load_barn_world(BARN_DIR, 0)
    cells = np.load(BARN_DIR / "paths" / "path_000.npy")
    pts = [(-2.25, 3.0)] + [(-4.425 + 0.15 * r, 5.175 + 0.15 * c) for r, c in cells] + \
        [(-2.25, 13.0)]
    length = sum(np.hypot(x1 - x0, y1 - y0) for (x0, y0), (x1, y1) in
                 zip(pts[:-1], pts[1:], strict=True))
    assert w.t_opt_s == pytest.approx(length / 2.0)
    t = w.t_opt_s
    assert barn.barn_score(True, 0.5 * t, t) == pytest.approx(0.5)     # clipped at 2 t_opt
    assert barn.barn_score(True, 4 * t, t) == pytest.approx(0.25)
    assert barn.barn_score(True, 100 * t, t) == pytest.approx(0.125)   # clipped at 8 t_opt
    assert barn.barn_score(False, 3 * t, t) == 0.0


def test_barn_reference_builds_the_barn_setup():
    need(BARN_DIR)
    ref = f"barn:{BARN_DIR}/world_004.npy"
    assert is_reference(ref)
    sc = load_scenario(ref)
    setup = sc.setup(0)
    assert setup.start_pose == (-2.25, 3.0, 1.57)
    assert setup.goal_xy == (-2.25, 13.0)
    assert setup.time_limit_s == 100.0
    assert setup.window.goal_tolerance_m == 1.0
    assert setup.robot.radius_m == 0.25
    assert setup.world.dynamic == ()
    extra = sc.extra_metrics({"success": True, "time_s": 30.0})
    assert extra["barn_score"] == pytest.approx(
        barn.barn_score(True, 30.0, extra["barn_t_opt_s"]))
    moving = load_scenario(ref + "?dynamic=2&dynamic_speed_mps=0.4")
    a, b, c = moving.setup(0), moving.setup(0), moving.setup(1)
    assert len(a.world.dynamic) == 2
    pa = a.world.obstacles_at(5.0).position
    assert np.array_equal(pa, b.world.obstacles_at(5.0).position)
    assert not np.array_equal(pa, c.world.obstacles_at(5.0).position)
    assert np.all(np.hypot(*a.world.obstacles_at(0.0).velocity.T) == pytest.approx(0.4))


@pytest.mark.parametrize(("ref", "error", "needle"), [
    ("barn:/no/such/dir/world_000.npy", MapError, "not found"),
    ("barn:/tmp/foo.npy", ScenarioError, "world_NNN"),
    ("random:abc", ScenarioError, "world number"),
    ("random:0?densty=0.1", ScenarioError, "did you mean 'density'"),
    ("random:0?density", ScenarioError, "key=value"),
    ("movingai:/no/such.map", MapError, "not found"),
    ("ros:/no/such.pgm", ScenarioError, ".yaml"),
])
def test_bad_references_are_one_line_errors(ref, error, needle):
    with pytest.raises(error) as info:
        load_scenario(ref)
    assert needle in str(info.value) and "\n" not in str(info.value)


# -- generator ---------------------------------------------------------------------------------

def test_generator_is_seeded_and_guarantees_a_free_path():
    for world in range(3):
        sc = load_reference(f"random:{world}?size_m=12,12&density=0.2&resolution_m=0.1"
                            f"&min_separation_m=6&dynamic=3")
        for seed in range(4):
            s = sc.setup(seed)
            again = load_reference(f"random:{world}?size_m=12,12&density=0.2&resolution_m=0.1"
                                   f"&min_separation_m=6&dynamic=3").setup(seed)
            assert s.start_pose == again.start_pose and s.goal_xy == again.goal_xy
            assert np.array_equal(s.world.true.occupied, again.world.true.occupied)
            assert bfs_connected(s.world.true, s.robot.radius_m, s.start_pose[:2], s.goal_xy)
            assert connected(s.world.known, s.robot.radius_m, s.start_pose[:2],
                             s.goal_xy)
            assert np.hypot(s.goal_xy[0] - s.start_pose[0], s.goal_xy[1] - s.start_pose[1]) >= 6
            assert len(s.world.dynamic) == 3
    a = load_reference("random:0?size_m=12,12").setup(0)
    b = load_reference("random:1?size_m=12,12").setup(0)
    assert not np.array_equal(a.world.true.occupied, b.world.true.occupied)


def test_generator_density_and_unknown_obstacles():
    layout = generate_static(np.random.default_rng(5), size_m=(20, 20), resolution_m=0.1,
                             density=0.15, unknown_fraction=0.5, border=False)
    assert 0.14 <= layout.true.occupied.mean() <= 0.2
    assert not np.any(layout.known.occupied & ~layout.true.occupied)
    assert 0 < layout.n_unknown < layout.n_obstacles
    assert layout.known.occupied.sum() < layout.true.occupied.sum()


def test_sampling_says_when_no_pair_exists():
    layout = generate_static(np.random.default_rng(0), size_m=(4, 4), resolution_m=0.2,
                             density=0.0)
    with pytest.raises(ScenarioError, match="no start-goal pair"):
        sample_start_goal(layout.true, 0.3, np.random.default_rng(0), min_separation_m=50)
    # A wall splits the map: pairs are only drawn inside one component.
    occ = np.zeros((40, 40), dtype=bool)
    occ[:, 20] = True
    grid = layout.true.with_occupied(occ)
    labels, count = free_components(grid, 0.2)
    assert count == 2
    for seed in range(10):
        a, b = sample_start_goal(grid, 0.2, np.random.default_rng(seed), min_separation_m=1.0)
        assert (a[0] < 4.0) == (b[0] < 4.0)


# -- map files ---------------------------------------------------------------------------------

@pytest.mark.parametrize(("ref", "lo", "hi"), [
    ("movingai:{MOVINGAI}/arena.map?min_separation_m=8&max_separation_m=15", 8, 15),
    ("ros:{ROS}/turtlebot3_world/map.yaml?min_separation_m=2", 2, np.inf),
])
def test_map_sources_draw_connected_pairs(ref, lo, hi):
    need(MOVINGAI_DIR)
    need(ROS_DIR)
    sc = load_scenario(ref.format(MOVINGAI=MOVINGAI_DIR, ROS=ROS_DIR))
    starts = set()
    for seed in range(5):
        s = sc.setup(seed)
        d = np.hypot(s.goal_xy[0] - s.start_pose[0], s.goal_xy[1] - s.start_pose[1])
        assert lo <= d <= hi
        assert bfs_connected(s.world.true, s.robot.radius_m, s.start_pose[:2], s.goal_xy)
        assert sc.setup(seed).start_pose == s.start_pose
        starts.add(s.start_pose)
    assert len(starts) > 1


def test_run_command_takes_a_barn_reference():
    need(BARN_DIR)
    from click.testing import CliRunner

    from fuzzydwa.cli import cli

    result = CliRunner().invoke(cli, ["run", f"barn:{BARN_DIR}/world_010.npy", "--planner",
                                      "dwa", "--weights", "0.05,0.2,0.1"])
    assert result.exit_code == 0, result.output
    assert "barn-010" in result.output
    bad = CliRunner().invoke(cli, ["run", "barn:/no/such/world_000.npy", "--planner", "dwa"])
    assert bad.exit_code == 2
    assert bad.stderr.strip().startswith("error:") and len(bad.stderr.strip().splitlines()) == 1



# -- robot presets -----------------------------------------------------------------------------

def _barn_robot(**entry):
    from fuzzydwa.scenario.kinds import BarnSourceSpec
    from fuzzydwa.scenario.sources import build_source

    spec = BarnSourceSpec.model_validate({"type": "barn", "dir": str(BARN_DIR), "worlds": [0],
                                          **entry})
    src = build_source(spec, BARN_DIR)
    return src.scenario(src.worlds()[0]).setup(0).robot


def test_barn_source_with_a_preset_gets_the_presets_robot():
    need(BARN_DIR)
    from fuzzydwa.config import ROBOT_PRESETS, RobotConfig

    jackal = ROBOT_PRESETS["jackal"]
    # The plain BARN robot: the paper's limits with the source's 0.25 m radius.
    assert _barn_robot() == RobotConfig(radius_m=0.25)
    # A preset: its limits and its radius (the source's default radius_m does not override it).
    for form in ("jackal", {"preset": "jackal"}):
        robot = _barn_robot(robot=form)
        assert robot == jackal and robot.radius_m == 0.25 and robot.v_max_mps == 2.0
    paper = _barn_robot(robot="paper")
    assert paper.radius_m == 0.3   # the paper preset's radius, not BARN's default 0.25
    # An explicit radius_m of the entry wins over the preset, robot.radius_m over both.
    assert _barn_robot(robot="jackal", radius_m=0.2).radius_m == 0.2
    assert _barn_robot(robot={"preset": "jackal", "radius_m": 0.22},
                       radius_m=0.2).radius_m == 0.22
    assert _barn_robot(robot={"preset": "jackal", "safety_margin_m": 0.05}).safety_margin_m == \
        0.05


def test_random_source_and_reference_take_a_preset():
    sc = load_reference("random:0?size_m=8,8&min_separation_m=3&robot=jackal")
    assert sc.setup(0).robot.radius_m == 0.25 and sc.robot.v_max_mps == 2.0
    plain = load_reference("random:0?size_m=8,8&min_separation_m=3")
    assert plain.robot.radius_m == 0.3
    with pytest.raises(ScenarioError, match="did you mean 'jackal'"):
        load_reference("random:0?robot=jackl")


def test_with_robot_rebuilds_setups_and_planners_of_source_scenarios():
    from fuzzydwa.config import ROBOT_PRESETS
    from fuzzydwa.scenario.build import with_robot

    jackal = ROBOT_PRESETS["jackal"]
    sc = load_reference("random:0?size_m=8,8&min_separation_m=3&dynamic=1")
    before = sc.setup(0)                       # caches the free components of the 0.3 m disc
    other = with_robot(sc, jackal)
    after = other.setup(0)
    assert after.robot == jackal and sc.setup(0).robot == before.robot   # the original stays
    assert innermost(other.planner("dwa")).robot == jackal
    # The moving obstacle is timed for the new robot's speed, as in a source with robot: jackal.
    direct = load_reference("random:0?size_m=8,8&min_separation_m=3&dynamic=1&robot=jackal")
    assert after.start_pose == direct.setup(0).start_pose
    assert np.array_equal(after.world.obstacles_at(1.0).position,
                          direct.setup(0).world.obstacles_at(1.0).position)


def test_source_kinds_are_a_registry_that_refuses_duplicates_and_suggests():
    from fuzzydwa.errors import ScenarioError
    from fuzzydwa.scenario.sources import SOURCE_KINDS

    assert {"barn", "random", "ros", "movingai", "scenario"} <= set(SOURCE_KINDS.names())
    with pytest.raises(ScenarioError, match="'barn' is already registered"):
        SOURCE_KINDS.add("barn", SOURCE_KINDS.get("barn"))
    with pytest.raises(ScenarioError, match="did you mean 'random'"):
        SOURCE_KINDS.get("randon")


def _tiny_barn(folder):
    """A BARN folder of one lopsided world (walls at rows 0 and 29, a block left of centre)."""
    (folder / "paths").mkdir(parents=True)
    field = np.zeros((30, 30), dtype=np.uint8)
    field[0, :] = field[29, :] = 1
    field[3:12, 8:14] = 1      # rows 3-11: x < -2.25, the start-goal line's left
    field[20:23, 20:22] = 1
    np.save(folder / "world_007.npy", field)
    path = np.column_stack([np.full(30, 15), np.arange(30)]).astype(np.int64)
    path[10:20, 0] = 16
    np.save(folder / "paths" / "path_007.npy", path)
    return field


def test_barn_mirror_reflects_the_world_across_the_start_goal_line(tmp_path):
    from fuzzydwa.scenario.kinds import BarnSourceSpec
    from fuzzydwa.scenario.sources import build_source

    _tiny_barn(tmp_path)
    made = {}
    for mirror in (False, True):
        spec = BarnSourceSpec.model_validate({"type": "barn", "dir": str(tmp_path),
                                              "mirror": mirror})
        src = build_source(spec, tmp_path)
        assert src.worlds() == ["world_007"]
        sc = src.scenario("world_007")
        made[mirror] = (sc, sc.setup(0))
    (plain, a), (mirrored, b) = made[False], made[True]
    assert (plain.name, mirrored.name) == ("barn-007", "barn-007-mirrored")
    # the same start, goal and reference length: the line x = -2.25 m is the field's axis
    assert a.start_pose == b.start_pose and a.goal_xy == b.goal_xy
    assert mirrored.barn.t_opt_s == pytest.approx(plain.barn.t_opt_s)
    # every point's clearance equals its reflection's in the other world
    rng = np.random.default_rng(3)
    pts = np.column_stack([rng.uniform(-4.4, -0.1, 400), rng.uniform(5.2, 9.5, 400)])
    mirror_pts = np.column_stack([-4.5 - pts[:, 0], pts[:, 1]])
    da = a.world.true.distance.lookup(pts)
    db = b.world.true.distance.lookup(mirror_pts)
    np.testing.assert_allclose(db, da, atol=0.02)
    assert not np.allclose(a.world.true.distance.lookup(mirror_pts), da, atol=0.02)
    # the block lies left of the line in the file and right of it in the mirror
    assert bool(a.world.true.is_occupied_at((-3.0, 6.5))) and \
        not bool(a.world.true.is_occupied_at((-1.5, 6.5)))
    assert bool(b.world.true.is_occupied_at((-1.5, 6.5))) and \
        not bool(b.world.true.is_occupied_at((-3.0, 6.5)))
    # the reference path is reflected with it, and twice is the file's world again
    assert (mirrored.barn.path_cells[:, 0] == 29 - plain.barn.path_cells[:, 0]).all()
    again = mirrored.barn.mirror()
    assert not again.mirrored and (again.field == plain.barn.field).all()


def test_a_scenario_view_has_its_declared_members_and_no_others():
    sc = load_reference("scenario:open-field?seeds=0-2&time_limit_s=5")
    bundled = load_scenario("open-field")
    assert sc.default_seeds == (0, 1, 2) and sc.setup(0).time_limit_s == 5.0
    assert sc.spec == bundled.spec and sc.base_dir == bundled.base_dir
    wide = dataclasses.replace(sc.robot, radius_m=0.3)
    moved = sc.with_robot(wide)  # the view kept, around the inner scenario with the robot
    assert moved.robot == wide and moved.default_seeds == (0, 1, 2)
    assert moved.spec is not None and moved.spec.name == "open-field"
    # what the inner scenario has beyond the contract is not forwarded, and a typo is an error
    assert bundled.sensor is not None and not hasattr(sc, "sensor")
    with pytest.raises(AttributeError, match="sepc"):
        sc.sepc  # noqa: B018
    # a source's scenario has no file: the declared default
    assert load_reference("random:0?size_m=8,8&seeds=0-1").spec is None
