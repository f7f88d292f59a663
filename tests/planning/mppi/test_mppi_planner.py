"""The planner mppi end to end, its critics inside ``planner: sampled``, the Ackermann robot model,
a further drive model registered in one class, and one-line errors for bad input."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from click.testing import CliRunner

from fuzzydwa.cli import cli
from fuzzydwa.config import RobotConfig, WindowConfig
from fuzzydwa.errors import ConfigError
from fuzzydwa.planning.core.base import Observation, PlanStatus, Problem
from fuzzydwa.planning.mppi.planner import PathHandler, local_costmap, resample_path
from fuzzydwa.planning.presets.factory import make_planner, planner_names
from fuzzydwa.robot import ROBOT_MODELS, Ackermann, DiffDrive, robot_model
from fuzzydwa.world.grid import OccupancyGrid
from fuzzydwa.world.world import ObstacleState

ROOM = """\
name: room
map: {size_m: [8, 5], resolution_m: 0.1, border: true}
start: {x: 1.0, y: 2.5}
goal: {x: 6.5, y: 2.5}
time_limit_s: 40
obstacles:
  static:
    - rect: [3.5, 1.9, 4.1, 3.1]
"""


def _grid() -> OccupancyGrid:
    occ = np.zeros((50, 80), dtype=bool)
    occ[[0, -1], :] = True
    occ[:, [0, -1]] = True
    occ[19:31, 35:41] = True
    return OccupancyGrid(occ, 0.1, (0.0, 0.0))


def _obs(grid: OccupancyGrid, pose=(1.0, 2.5, 0.0), velocity=(0.0, 0.0)) -> Observation:
    return Observation(0.0, pose, velocity, grid, 0, ObstacleState.empty(), (6.5, 2.5))


def test_mppi_is_registered():
    assert "mppi" in planner_names()


def test_mppi_plans_around_a_box():
    robot, window = RobotConfig(), WindowConfig()
    grid = _grid()
    planner = make_planner("mppi", robot, window, {"batch_size": 400})
    planner.reset(Problem((1.0, 2.5, 0.0), (6.5, 2.5), grid, robot, window))
    pose, vel = (1.0, 2.5, 0.0), (0.0, 0.0)
    from fuzzydwa.robot import robot_model as model_of
    model = model_of(robot)
    for _ in range(120):
        d = planner.plan(_obs(grid, pose, vel))
        assert d.status is PlanStatus.OK
        vel = model.clamp(d.command, vel, window.dt_s)
        pose = model.step(pose, vel, window.dt_s)
        assert float(grid.distance.at(pose[0], pose[1])) > robot.radius_m  # no contact
    assert pose[0] > 3.0  # progress along the route


def test_run_cli_reaches_the_goal_with_mppi(tmp_path):
    path = tmp_path / "room.yaml"
    path.write_text(ROOM)
    result = CliRunner().invoke(cli, ["run", str(path), "--planner", "mppi"])
    assert result.exit_code == 0, result.output
    assert "reached" in result.stdout


def test_mppi_critics_mix_into_a_sampled_planner():
    robot, window = RobotConfig(), WindowConfig()
    grid = _grid()
    planner = make_planner("sampled", robot, window, {
        "critics": ["heading", "mppi-cost", {"type": "mppi-path-follow",
                                             "threshold_to_consider": 0.0}],
        "weights": [0.2, 0.5, 0.3]})
    planner.reset(Problem((1.0, 2.5, 0.0), (6.5, 2.5), grid, robot, window))
    d = planner.plan(_obs(grid, velocity=(0.3, 0.0)))
    assert d.status is PlanStatus.OK
    assert d.weight_names == ("heading", "mppi-cost", "mppi-path-follow")
    # fuzzy weights work by critic name too
    fuzzy = make_planner("sampled", robot, window, {
        "critics": ["passable-heading", "mppi-cost", "mppi-goal"],
        "weighting": {"type": "fuzzy"}, "target": {"type": "route"}})
    fuzzy.reset(Problem((1.0, 2.5, 0.0), (6.5, 2.5), grid, robot, window))
    assert fuzzy.plan(_obs(grid, velocity=(0.3, 0.0))).status is PlanStatus.OK


def test_path_handler_prunes_behind_and_keeps_two_metres_ahead():
    path = resample_path(np.array([[0.0, 0.0], [10.0, 0.0]]), 0.05)
    h = PathHandler(2.0, 1.5)
    h.set_plan(path, np.zeros(len(path)))
    seg, _ = h.local_plan((1.0, 0.1))
    assert seg[0, 0] == pytest.approx(1.0)
    assert seg[-1, 0] == pytest.approx(3.0, abs=0.051)
    seg, _ = h.local_plan((0.2, 0.0))  # the path behind was dropped
    assert seg[0, 0] == pytest.approx(1.0)


def test_local_costmap_marks_moving_obstacles_and_inflates():
    grid = OccupancyGrid(np.zeros((50, 50), dtype=bool), 0.1, (0.0, 0.0))
    obstacles = ObstacleState(np.array([[2.5, 2.5]]), np.zeros((1, 2)), np.array([0.2]),
                              np.array([False]), np.array([0]))
    robot = RobotConfig(radius_m=0.3)
    cm = local_costmap(grid, (2.5, 2.5), 1.5, obstacles, robot, 0.78, 3.0)
    ix = int((2.5 - cm.origin_xy_m[0]) / 0.1)
    right = cm.costs[ix, ix:].astype(int)  # outward from the obstacle's centre
    assert right[0] == 254
    assert np.all(np.diff(right) <= 0)
    assert 253 in right and np.any((right > 0) & (right < 253))
    assert right[int(np.ceil((0.2 + 0.78) / 0.1)) + 1] == 0  # beyond the inflation radius
    far = local_costmap(grid, (2.5, 2.5), 10.0, None, robot, 0.78, 3.0)
    assert far.costs[0, 0] == 254  # outside the map: occupied


def test_ackermann_model_keeps_its_turning_radius():
    robot = RobotConfig(model="ackermann", min_turning_radius_m=2.0, a_w_radps2=10.0,
                        w_max_radps=1.0, a_v_mps2=1.0)
    model = robot_model(robot)
    assert isinstance(model, Ackermann) and model.mppi_motion_model == "ackermann"
    v, w = model.clamp((1.0, 1.0), (1.0, 0.0), 0.1)
    assert v == pytest.approx(1.0) and w == pytest.approx(0.5)
    assert model.clamp((0.0, 1.0), (0.0, 0.0), 0.1)[1] == 0.0  # cannot turn standing
    (v_lo, v_hi), (w_lo, w_hi) = model.reachable((0.5, 0.0), 0.1)
    assert w_hi <= v_hi / 2.0 + 1e-12
    with pytest.raises(ConfigError, match="min_turning_radius_m must be > 0"):
        robot_model(dataclasses.replace(robot, min_turning_radius_m=0.0))


def test_ackermann_window_holds_only_feasible_commands():
    from fuzzydwa.planning.core.window import sample_window
    robot = RobotConfig(model="ackermann", min_turning_radius_m=1.0, a_w_radps2=10.0,
                        w_max_radps=1.0)
    cmds = sample_window((0.3, 0.0), robot, WindowConfig())
    assert np.all(np.abs(cmds[:, 1]) <= np.abs(cmds[:, 0]) / 1.0 + 1e-12)
    assert len(np.unique(cmds, axis=0)) == len(cmds)


def test_ackermann_robot_runs_with_dwa_and_mppi(tmp_path):
    path = tmp_path / "car.yaml"
    path.write_text(ROOM + "robot: {model: ackermann, min_turning_radius_m: 0.6, "
                    "w_max_radps: 1.0, a_w_radps2: 2.0}\n")
    for planner in ("fuzzy-dwa", "mppi"):
        result = CliRunner().invoke(cli, ["run", str(path), "--planner", planner])
        assert result.exit_code == 0, result.output


class Creeper(DiffDrive):
    """A further drive model in one class: a diff drive whose speed is capped at 0.2 m/s."""

    def clamp(self, command, current, dt, *, reverse_mps=0.0):
        v, w = super().clamp(command, current, dt, reverse_mps=reverse_mps)
        return min(v, 0.2), w


def test_a_further_drive_model_registers_in_one_class(tmp_path):
    ROBOT_MODELS.add("creeper", Creeper)
    try:
        path = tmp_path / "creep.yaml"
        path.write_text(ROOM.replace("time_limit_s: 40", "time_limit_s: 6")
                        + "robot: {model: creeper}\n")
        out = tmp_path / "out"
        result = CliRunner().invoke(cli, ["run", str(path), "--planner", "dwa", "--out",
                                          str(out)])
        assert result.exit_code == 0, result.output
        import json
        run = json.loads((out / "run.json").read_text())
        series = run.get("series") or run.get("timeseries") or {}
        v = series.get("v") or series.get("v_mps")
        assert v is not None and max(v) <= 0.2 + 1e-12
    finally:
        ROBOT_MODELS.remove("creeper")


@pytest.mark.parametrize("extra,needle", [
    ("planner: mppi\nplanner_params: {mppi: {temperature: 0}}\n", "temperature must be > 0"),
    ("planner: mppi\nplanner_params: {mppi: {critics: [mppi-gaol]}}\n", "mppi-goal"),
    ("robot: {model: ackermann, min_turning_radius_m: 0}\n", "min_turning_radius_m"),
    ("robot: {model: ackermann, min_turning_radius_m: -1}\n", "min_turning_radius_m"),
])
def test_bad_mppi_input_is_one_line_and_exit_2(tmp_path, extra, needle):
    path = tmp_path / "bad.yaml"
    path.write_text(ROOM + extra)
    result = CliRunner().invoke(cli, ["run", str(path), "--planner", "mppi"])
    assert result.exit_code == 2, (result.output, result.exception)
    lines = [ln for ln in result.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and needle in lines[0], lines
    assert "Traceback" not in result.output
