"""The two nodes as two processes over DDS on this host, on an isolated domain.

``fuzzydwa ros2 sim`` (lock-step) and ``fuzzydwa ros2 controller`` (``cycle_on: odom``, sim
time) reach the goal, and on the same seed the episode is ``fuzzydwa run``'s under the same
realism; the watchdog stops the robot when the scan publisher dies; bad input is one logged
line each and the node keeps running. Every process is stopped when a test ends, whatever
happens.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rostestkit import REPO, fresh_domain, fuzzydwa_cmd, processes, require_rclpy

pytestmark = pytest.mark.slow

BARN_DIR = REPO.parent / "shared" / "data" / "barn"
SIM_WAIT_S = 600  # a cold checkout compiles the planners' kernels in the controller first
STEP_WAIT_S = 30  # the longest wall-time wait for one cycle's command (the default is 2 s)


def ros_episode(tmp: Path, scenario: str, seed: int, sim_args: tuple[str, ...] = (),
                ctrl_args: tuple[str, ...] = ()) -> tuple[dict, dict, str, str]:
    """run.json, ros2.json and both logs of a two-process episode."""
    require_rclpy()
    d = str(fresh_domain())
    out = tmp / "out"
    ctrl = fuzzydwa_cmd("ros2", "controller", "--scenario", scenario, "--use-sim-time",
                        "-p", "cycle_on=odom", "--domain-id", d, *ctrl_args)
    sim = fuzzydwa_cmd("ros2", "sim", scenario, "--seed", str(seed), "--domain-id", d,
                       "--out", str(out), "--wait", str(SIM_WAIT_S),
                       # lock-step: a loaded machine may take seconds for a cycle; a missed
                       # command would be the machine's, not the nodes'
                       "--step-timeout", str(STEP_WAIT_S), *sim_args)
    with processes(ctrl, sim, logs=tmp / "logs") as (c, s):
        deadline = time.monotonic() + SIM_WAIT_S + 120
        while s.poll() is None and c.poll() is None and time.monotonic() < deadline:
            time.sleep(0.2)
        assert c.poll() is None, ("the controller stopped before the simulator: "
                                  + (tmp / "logs" / "0.log").read_text()[-3000:])
        assert s.returncode == 0, (tmp / "logs" / "1.log").read_text()[-3000:]
    logs = [(tmp / "logs" / f"{i}.log").read_text() for i in (0, 1)]
    return (json.loads((out / "run.json").read_text()),
            json.loads((out / "ros2.json").read_text()), logs[0], logs[1])


def in_process(scenario: str, seed: int) -> Any:
    from fuzzydwa.scenario.build import load_scenario, with_realism
    from fuzzydwa.study.run import simulate

    sc = with_realism(load_scenario(scenario), {"preset": "ideal", "perception": "lidar"})
    return simulate(sc, None, seed)[0]


def _compare(tmp: Path, scenario: str, seed: int) -> tuple[dict, dict]:
    """The two-process episode against run's; its run.json and ros2.json."""
    run, ros, ctrl_log, _ = ros_episode(tmp, scenario, seed)
    ref = in_process(scenario, seed)
    assert "Traceback" not in ctrl_log
    assert ros["missed_commands"] == 0
    assert run["outcome"] == ref.outcome
    # lock-step: DDS adds wall time, not simulated time; the decisions are run's
    assert run["time_s"] == ref.metrics["time_s"]
    assert run["path_length_m"] == pytest.approx(ref.metrics["path_length_m"], abs=1e-9)
    assert run["collisions"] == ref.metrics["collisions"]
    rt = np.asarray([v for v in ros["round_trip_ms"][1:] if v is not None])
    own = np.asarray(ref.series["compute_ms"][2:])
    print(f"\n{scenario} seed {seed}: {run['outcome']} in {run['time_s']:.1f} s; round trip "
          f"median {np.median(rt):.2f} ms (p95 {np.percentile(rt, 95):.2f}), the planner in "
          f"process {np.median(own):.2f} ms: DDS and the nodes add "
          f"{np.median(rt) - np.median(own):.2f} ms a cycle")
    return run, ros


def test_open_field_two_processes_reach_the_goal_as_run_does(tmp_path: Path) -> None:
    _compare(tmp_path, "open-field", 0)


def test_barn_world_as_run_does(tmp_path: Path) -> None:
    if not BARN_DIR.is_dir():
        pytest.skip(f"shared test data not found at {BARN_DIR}")
    _compare(tmp_path, f"barn:{BARN_DIR}/world_000.npy", 0)


def test_moving_obstacles_as_run_does(tmp_path: Path) -> None:
    _compare(tmp_path, "corridor-crossing", 1)


def test_watchdog_zero_velocity_after_the_scan_publisher_dies(tmp_path: Path) -> None:
    drop, limit, dt = 3.0, 0.5, 0.1
    run, ros, ctrl_log, sim_log = ros_episode(
        tmp_path, "open-field", 0, ("--drop-scan-after", str(drop), "--time-limit", "8"),
        ("-p", f"watchdog_s={limit}"))
    assert "scan publisher stopped at t = 3.00 s" in sim_log
    t = np.asarray(ros["t"])
    v, w = np.asarray(ros["cmd_v"]), np.asarray(ros["cmd_w"])
    last_scan = drop - dt
    before = t <= last_scan + 1e-9
    assert v[before].max() > 0.1  # it was driving
    after = t >= last_scan + limit + dt - 1e-9  # the stated limit: watchdog_s + one period
    assert after.sum() > 30
    assert np.all(v[after] == 0.0) and np.all(w[after] == 0.0)
    assert run["outcome"] == "timeout"
    assert abs(run["series"]["v"][-1]) < 1e-9  # the base has braked to a stop
    assert "Traceback" not in ctrl_log


def _rclpy_node(domain: int, monkeypatch: pytest.MonkeyPatch) -> Any:
    from fuzzydwa.ros2 import isolate

    env: dict[str, str] = {}
    for k, v in isolate(domain, env=env).items():
        monkeypatch.setenv(k, v)
    monkeypatch.delenv("ROS_LOCALHOST_ONLY", raising=False)
    import rclpy

    rclpy.init(domain_id=domain)
    return rclpy.create_node("fuzzydwa_test_probe")


def test_bad_input_one_line_each_and_the_node_keeps_running(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    require_rclpy()
    import rclpy
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter
    from sensor_msgs.msg import LaserScan

    domain = fresh_domain()
    ctrl = fuzzydwa_cmd("ros2", "controller", "--domain-id", str(domain))
    with processes(ctrl, logs=tmp_path / "logs") as (c,):
        node = _rclpy_node(domain, monkeypatch)
        try:
            pub = node.create_publisher(LaserScan, "scan", 10)
            client = node.create_client(SetParameters, "/fuzzydwa_controller/set_parameters")
            deadline = time.monotonic() + 120
            while not client.service_is_ready() or pub.get_subscription_count() == 0:
                assert time.monotonic() < deadline, "the controller did not come up"
                assert c.poll() is None
                rclpy.spin_once(node, timeout_sec=0.1)
            bad = LaserScan()
            bad.angle_min, bad.angle_increment = -math.pi, 2 * math.pi / 800
            bad.angle_max = bad.angle_min + 799 * bad.angle_increment
            bad.range_min, bad.range_max = 0.15, 12.0
            bad.ranges = [5.0] * 500
            for _ in range(5):
                pub.publish(bad)
                rclpy.spin_once(node, timeout_sec=0.05)

            def set_param(p: Parameter) -> Any:
                req = SetParameters.Request(parameters=[p.to_parameter_msg()])
                fut = client.call_async(req)
                rclpy.spin_until_future_complete(node, fut, timeout_sec=30)
                return fut.result().results[0]

            r1 = set_param(Parameter("window.dt_s", Parameter.Type.DOUBLE, 5.0))
            r2 = set_param(Parameter("planner", Parameter.Type.STRING, "fuzy-dwa"))
            r3 = set_param(Parameter("watchdog_s", Parameter.Type.DOUBLE, 0.4))
            r4 = set_param(Parameter("cycle_on", Parameter.Type.STRING, "odom"))
            time.sleep(1.0)
            assert c.poll() is None, "the controller stopped"
        finally:
            node.destroy_node()
            rclpy.shutdown()
    assert not r1.successful and not r2.successful and not r4.successful
    assert r3.successful
    assert "did you mean 'fuzzy-dwa'" in r2.reason
    log = (tmp_path / "logs" / "0.log").read_text()
    assert "Traceback" not in log
    lines = log.splitlines()
    scan = [ln for ln in lines if "scan ignored" in ln]
    assert scan == ["[ERROR] [fuzzydwa_controller]: scan ignored: /scan: 500 ranges do not match "
                    "the angles: angle_min -3.14159, angle_max 3.13374, angle_increment "
                    "0.00785398 make 800 beams"]
    rejected = [ln for ln in lines if "parameter change rejected" in ln]
    assert rejected == [
        "[ERROR] [fuzzydwa_controller]: parameter change rejected: fuzzydwa_controller: "
        "window.dt_s must be in [0.01, 1], got 5",
        "[ERROR] [fuzzydwa_controller]: parameter change rejected: fuzzydwa_controller: "
        "unknown planner 'fuzy-dwa'; did you mean 'fuzzy-dwa'?",
        "[ERROR] [fuzzydwa_controller]: parameter change rejected: fuzzydwa_controller: "
        "cycle_on is read-only at run time"]
    assert any("parameters changed (watchdog_s): planner rebuilt" in ln for ln in lines)


# --- an omni robot: vy as cmd_vel's linear.y, and back in the odometry's twist -------------

SIDEWAYS = """\
name: sideways
map: {size_m: [8, 8], resolution_m: 0.1, border: true}
robot: ridgeback
planner: fuzzy-dwa
start: {x: 4.0, y: 2.0, theta_deg: 0}
goal: {x: 4.0, y: 5.0}
time_limit_s: 10
seed: 0
"""
"""A Ridgeback (``model: omni``) facing +x, its goal 3 m straight to its left (+y)."""


def test_an_omni_robot_two_processes_as_run_does(tmp_path: Path) -> None:
    # vy goes out as cmd_vel's linear.y and back as the odometry's: run's decisions
    scenario = tmp_path / "sideways.yaml"
    scenario.write_text(SIDEWAYS)
    run, ros = _compare(tmp_path, str(scenario), 0)
    assert run["outcome"] == "reached"
    assert max(ros["cmd_vy"]) > 0.5 and run["series"]["vy"] != [0.0] * len(run["series"]["vy"])


def test_omni_controller_publishes_linear_y_towards_a_goal_to_the_side(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    require_rclpy()
    import rclpy
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import LaserScan

    from fuzzydwa.ros2 import messages as M

    domain = fresh_domain()
    # forward only (v_min 0): with the Ridgeback's reverse the velocity term's normalisation
    # divides by a sum of samples symmetric about 0 (a planner matter, not this test's)
    ctrl = fuzzydwa_cmd("ros2", "controller", "--domain-id", str(domain),
                        "-p", "robot.preset=ridgeback", "-p", "robot.v_min_mps=0.0",
                        "-p", "planner=fuzzy-dwa", "-p", "cycle_on=odom")
    got: list[Any] = []
    with processes(ctrl, logs=tmp_path / "logs") as (c,):
        node = _rclpy_node(domain, monkeypatch)
        try:
            scan_pub = node.create_publisher(LaserScan, "scan", 10)
            odom_pub = node.create_publisher(Odometry, "odom", 20)
            goal_pub = node.create_publisher(M.PoseStamped, "goal_pose", 10)
            node.create_subscription(Twist, "cmd_vel", got.append, 10)
            deadline = time.monotonic() + 300  # a cold checkout compiles the omni kernels
            t = 0.0
            while not got:
                assert time.monotonic() < deadline, "no cmd_vel from the controller"
                assert c.poll() is None, "the controller stopped"
                if scan_pub.get_subscription_count() and odom_pub.get_subscription_count():
                    t += 0.1
                    scan = LaserScan()
                    scan.header.stamp = M.stamp(t)
                    scan.angle_min, scan.angle_increment = -math.pi, 2 * math.pi / 720
                    scan.angle_max = scan.angle_min + 719 * scan.angle_increment
                    scan.range_min, scan.range_max = 0.15, 12.0
                    scan.ranges = [math.inf] * 720  # nothing in range (REP 117)
                    goal_pub.publish(M.pose_msg(t, (0.0, 3.0), "odom"))
                    scan_pub.publish(scan)
                    odom_pub.publish(M.odom_msg(t, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), None,
                                                "odom", "base_link"))
                rclpy.spin_once(node, timeout_sec=0.2)
            idle = time.monotonic() + 2.0  # no more data: the controller's cycles end
            while time.monotonic() < idle:  # before SIGINT (not inside a compiled kernel)
                rclpy.spin_once(node, timeout_sec=0.1)
        finally:
            node.destroy_node()
            rclpy.shutdown()
    log = (tmp_path / "logs" / "0.log").read_text()
    assert "Traceback" not in log
    cmd = got[0]
    # the goal is to the robot's left: the first step of the window is sideways, +y
    assert cmd.linear.y > 0.1, (cmd.linear.x, cmd.linear.y, cmd.angular.z)


def test_omni_sim_moves_the_robot_sideways_for_linear_y(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    require_rclpy()
    import rclpy
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from sensor_msgs.msg import LaserScan

    from fuzzydwa.planning.core.base import Decision, PlanStatus
    from fuzzydwa.ros2 import messages as M
    from fuzzydwa.ros2.simsetup import lidar_setup
    from fuzzydwa.sim.simulator import Simulator

    scenario = tmp_path / "sideways.yaml"
    scenario.write_text(SIDEWAYS)
    domain = fresh_domain()
    out = tmp_path / "out"
    sim = fuzzydwa_cmd("ros2", "sim", str(scenario), "--domain-id", str(domain),
                       "--time-limit", "1", "--wait", "120", "--out", str(out))
    odoms: list[Any] = []
    cmd = Twist()
    cmd.linear.y = 0.5  # sideways only, to the left

    def on_odom(m: Any) -> None:
        odoms.append(M.odom_data(m))
        pub.publish(cmd)  # lock-step: the command of this cycle

    with processes(sim, logs=tmp_path / "logs") as (s,):
        node = _rclpy_node(domain, monkeypatch)
        try:
            pub = node.create_publisher(Twist, "cmd_vel", 10)
            node.create_subscription(LaserScan, "scan", lambda m: None, 10)
            node.create_subscription(Odometry, "odom", on_odom, 20)
            deadline = time.monotonic() + 180
            while s.poll() is None:
                assert time.monotonic() < deadline, "the simulator did not finish"
                rclpy.spin_once(node, timeout_sec=0.1)
        finally:
            node.destroy_node()
            rclpy.shutdown()
    assert s.returncode == 0, (tmp_path / "logs" / "0.log").read_text()[-3000:]
    run = json.loads((out / "run.json").read_text())
    ros = json.loads((out / "ros2.json").read_text())
    assert ros["missed_commands"] == 0 and ros["cmd_vy"] == [0.5] * 10
    # fuzzydwa's own simulator, the same commands: the same states, bit for bit
    setup = dataclasses.replace(lidar_setup(str(scenario), None, None, None)[0],
                                time_limit_s=1.0)
    ref = Simulator(setup).start()
    while not ref.done:
        ref.advance(Decision((0.0, 0.0, 0.5), PlanStatus.OK, setup.goal_xy, ()))
    ep = ref.episode("ref")
    for k in ("x", "y", "theta", "vy"):
        assert run["series"][k] == pytest.approx(ep.series[k].tolist(), abs=1e-12), k
    x, y = np.asarray(run["series"]["x"]), np.asarray(run["series"]["y"])
    assert np.all(x == 4.0) and np.all(np.asarray(run["series"]["theta"]) == 0.0)
    assert y[-1] - y[0] > 0.3  # 1 s at up to 0.5 m/s, from rest at 2.5 m/s^2
    # the odometry's twist carries vy (linear.y) back
    assert odoms[-1].velocity[2] == pytest.approx(0.5)
    assert odoms[-1].pose[1] > odoms[0].pose[1] + 0.25
