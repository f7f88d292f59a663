"""The Gymnasium environment: API check, seeds, episode ends, clipping, rewards, planner parity."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

gymnasium = pytest.importorskip("gymnasium")

import fuzzydwa.gym  # noqa: E402,F401  (registers the environment)
from fuzzydwa.errors import ConfigError, MapError, PlannerError, ScenarioError  # noqa: E402
from fuzzydwa.gym import ENV_ID, NavigationEnv, PlannerPolicy, RewardWeights  # noqa: E402
from fuzzydwa.gym.ranges import range_readings  # noqa: E402
from fuzzydwa.scenario import load_scenario  # noqa: E402
from fuzzydwa.sim import METRIC_KEYS  # noqa: E402
from fuzzydwa.study.run import run_episode  # noqa: E402

# A 6 m x 3 m room: the robot starts facing +x; a wall across most of the room at x = 2.5 m
# (a gap above it) and the goal behind it.
WALLED = """\
name: walled
map: {size_m: [6, 3], resolution_m: 0.1, border: true}
start: {x: 1.0, y: 1.0, theta_deg: 0}
goal: {x: 5.0, y: 1.0}
obstacles:
  static:
    - rect: [2.5, 0.0, 3.0, 2.0]
time_limit_s: 30
"""

# An empty room with the goal straight ahead.
STRAIGHT = """\
name: straight
map: {size_m: [6, 3], resolution_m: 0.1, border: true}
start: {x: 1.0, y: 1.5, theta_deg: 0}
goal: {x: 3.0, y: 1.5}
time_limit_s: 30
"""


@pytest.fixture
def walled(tmp_path):
    p = tmp_path / "walled.yaml"
    p.write_text(WALLED)
    return str(p)


@pytest.fixture
def straight(tmp_path):
    p = tmp_path / "straight.yaml"
    p.write_text(STRAIGHT)
    return str(p)


def _rollout(env, actions):
    out = []
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        out.append((obs, r, term, trunc, info))
        if term or trunc:
            break
    return out


def test_check_env_passes(tiny_room):
    from gymnasium.utils.env_checker import check_env

    # Made through the registry (so it has a spec); checked unwrapped, as check_env asks.
    env = gymnasium.make(ENV_ID, scenario=str(tiny_room()), time_limit_s=5.0).unwrapped
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        # Physical units on purpose: (v, w) in m/s and rad/s, not [-1, 1].
        warnings.filterwarnings("ignore", message=".*symmetric and normalized.*")
        check_env(env)


def test_make_by_id_and_by_module_prefix():
    env = gymnasium.make(ENV_ID, scenario="open-field", seed=3, time_limit_s=2.0)
    obs, info = env.reset()
    assert obs in env.observation_space
    assert info["time_s"] == 0.0
    assert isinstance(env.unwrapped, NavigationEnv)
    # The first reset without a seed is the constructor's world: the start of `run --seed 3`.
    assert env.unwrapped.sim.pose == load_scenario("open-field").setup(3).start_pose
    env2 = gymnasium.make("fuzzydwa.gym:fuzzydwa/Navigation-v0", scenario="open-field",
                          seed=3, time_limit_s=2.0)
    obs2, _ = env2.reset()
    for k in obs:
        np.testing.assert_array_equal(obs[k], obs2[k])


def test_spaces_are_documented_shapes(tiny_room):
    env = NavigationEnv(str(tiny_room()), n_beams=24)
    sc = load_scenario(tiny_room())
    r = sc.robot
    assert set(env.observation_space.spaces) == {"ranges", "goal", "velocity"}
    assert env.observation_space["ranges"].shape == (24,)
    assert float(env.observation_space["ranges"].high[0]) == pytest.approx(sc.sensor.range_m)
    np.testing.assert_allclose(env.action_space.low, [r.v_min_mps, -r.w_max_radps], rtol=1e-6)
    np.testing.assert_allclose(env.action_space.high, [r.v_max_mps, r.w_max_radps], rtol=1e-6)


def test_deterministic_under_a_seed(tiny_room):
    path = str(tiny_room())
    rng = np.random.default_rng(7)
    actions = [rng.uniform([0.0, -0.3], [1.0, 0.3]).astype(np.float32) for _ in range(40)]
    runs = []
    for _ in range(2):
        env = NavigationEnv(path, time_limit_s=20.0)
        env.reset(seed=5)
        runs.append(_rollout(env, actions))
    assert len(runs[0]) == len(runs[1])
    for (o1, r1, t1, u1, i1), (o2, r2, t2, u2, i2) in zip(*runs, strict=True):
        for k in o1:
            np.testing.assert_array_equal(o1[k], o2[k])
        assert (r1, t1, u1, i1) == (r2, t2, u2, i2)
    # A chain of unseeded resets is reproducible from the first seed ...
    a, b = NavigationEnv(path), NavigationEnv(path)
    a.reset(seed=11)
    b.reset(seed=11)
    for _ in range(3):
        a.reset()
        b.reset()
        assert a.sim.setup.seed == b.sim.setup.seed
        assert a.sim.pose == b.sim.pose
    # ... and another seed is another world (start jitter).
    a.reset(seed=1)
    b.reset(seed=2)
    assert a.sim.pose != b.sim.pose


def test_terminated_on_goal_with_metrics_in_info(straight):
    env = NavigationEnv(straight)
    obs, info = env.reset(seed=0)
    d0 = info["distance_to_goal_m"]
    v_max = float(env.action_space.high[0])
    steps = _rollout(env, [np.array([v_max, 0.0], dtype=np.float32)] * 400)
    obs, r, term, trunc, info = steps[-1]
    assert term and not trunc
    assert info["reached_goal"] and info["success"] and info["is_success"]
    assert info["outcome"] == "reached"
    assert set(METRIC_KEYS) <= set(info)
    assert info["cycles"] == len(steps)
    w = RewardWeights()
    total = sum(s[1] for s in steps)
    expect = (w.progress * (d0 - info["distance_to_goal_m"]) - w.time * info["time_s"]
              + w.goal)
    assert total == pytest.approx(expect, abs=1e-9)
    assert all("reached_goal" not in s[4] for s in steps[:-1])  # metrics only at the end
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2, dtype=np.float32))


def test_terminated_on_collision(walled):
    env = NavigationEnv(walled, reward_weights={"collision": 5.0})
    env.reset(seed=0)
    v_max = float(env.action_space.high[0])
    steps = _rollout(env, [np.array([v_max, 0.0], dtype=np.float32)] * 400)
    obs, r, term, trunc, info = steps[-1]
    assert term and not trunc
    assert info["collisions"] == 1 and not info["reached_goal"] and not info["is_success"]
    assert r < -4.0  # the collision penalty of 5 dominates the step
    assert info["min_clearance_m"] < 0
    # The wall is right ahead, closer to the robot's centre than its footprint's radius.
    assert float(obs["ranges"][0]) <= env.sim.setup.robot.radius_m


def test_collision_does_not_end_the_episode_when_asked(walled):
    env = NavigationEnv(walled, terminate_on_collision=False, time_limit_s=5.0)
    env.reset(seed=0)
    v_max = float(env.action_space.high[0])
    steps = _rollout(env, [np.array([v_max, 0.0], dtype=np.float32)] * 400)
    assert steps[-1][3] and not steps[-1][2]  # truncated at the limit, not terminated
    assert steps[-1][4]["collisions"] >= 1


def test_truncated_at_the_time_limit():
    env = NavigationEnv("open-field", time_limit_s=1.0)
    env.reset(seed=0)
    steps = _rollout(env, [np.zeros(2, dtype=np.float32)] * 100)
    dt = env.sim.dt
    assert len(steps) == math.ceil(1.0 / dt - 1e-9)
    assert all(not s[2] and not s[3] for s in steps[:-1])
    obs, r, term, trunc, info = steps[-1]
    assert trunc and not term
    assert info["outcome"] == "timeout" and info["time_s"] == pytest.approx(1.0)
    assert info["cycles"] == len(steps)


def test_actions_are_clipped_to_the_dynamic_window():
    env = NavigationEnv("open-field")
    env.reset(seed=0)
    robot, dt = env.sim.setup.robot, env.sim.dt
    # From rest, one step of acceleration bounds the command, whatever is asked.
    obs, *_ = env.step(np.array([5.0, -5.0], dtype=np.float32))
    np.testing.assert_allclose(obs["velocity"], [robot.a_v_mps2 * dt, -robot.a_w_radps2 * dt],
                               rtol=1e-6)
    assert env.sim.velocity == pytest.approx((robot.a_v_mps2 * dt, -robot.a_w_radps2 * dt))
    # Below the speed range (v_min = 0 here) the robot does not reverse.
    for _ in range(5):
        obs, *_ = env.step(np.array([-1.0, 0.0], dtype=np.float32))
    assert env.sim.velocity[0] == 0.0
    # A non-finite command counts as (0, 0): braking within the window.
    env.step(np.array([0.5, 0.0], dtype=np.float32))
    v = env.sim.velocity[0]
    env.step(np.array([np.nan, 0.0], dtype=np.float32))
    assert env.sim.velocity[0] == pytest.approx(max(0.0, v - robot.a_v_mps2 * dt))


def test_range_readings_see_walls_and_moving_obstacles(walled, tiny_room):
    env = NavigationEnv(walled, n_beams=4)
    obs, _ = env.reset(seed=0)
    step = 0.5 * env.sim.setup.world.true.resolution_m
    # Beams: ahead (+x), left (+y), behind (-x), right (-y); walls at x=2.5, y=2.9, x=0.1, y=0.1
    expect = [1.5, 1.9, 0.9, 0.9]
    np.testing.assert_allclose(obs["ranges"], expect, atol=step + 1e-6)
    # A moving obstacle is hit too: put the robot next to one of the tiny room's shuttles.
    setup = load_scenario(tiny_room()).setup(0)
    moving = setup.world.obstacles_at(0.0)
    ox, oy = moving.position[0]
    size = float(moving.size[0])
    ranges = range_readings(setup.world, (float(ox) - 1.0, float(oy), 0.0), 0.0, 8, 5.0)
    assert ranges[0] == pytest.approx(1.0 - size, abs=0.06)


@pytest.mark.parametrize(("scenario", "planner", "seed", "params"), [
    ("open-field", "fuzzy-dwa", 1, None),
    ("tiny", "dwa", 0, None),  # moving obstacles and an unseen box
    # Nav2's MPPI (random sampling, seeded per episode), a fifth of its batch to keep it short
    ("tiny", "mppi", 1, {"batch_size": 400}),
    # fuzzy-dwa's crowd preset among CrowdNav's people (ORCA, a fresh RVO2 simulator per step)
    ("crowd:circle_crossing?human_num=3&time_limit_s=4", "fuzzy-dwa-crowd", 2, None),
])
def test_planner_policy_gives_the_metrics_of_run(tiny_room, scenario, planner, seed, params):
    if scenario.startswith("crowd:"):
        pytest.importorskip("pyrvo")
    ref = str(tiny_room()) if scenario == "tiny" else scenario
    env = gymnasium.make(ENV_ID, scenario=ref, terminate_on_collision=False)
    policy = PlannerPolicy(env, planner, params)
    obs, info = env.reset(seed=seed)
    while True:
        obs, reward, term, trunc, info = env.step(policy(obs))
        if term or trunc:
            break
    if params:  # the policy's parameters reached the planner
        assert policy.decision is not None and policy.decision.n_samples == params["batch_size"]
    expected = run_episode(ref, planner, seed, params=params)
    mine = env.unwrapped.episode()
    assert mine.planner == expected.planner == planner
    assert mine.outcome == expected.outcome == info["outcome"]
    for k in expected.metrics:
        if k != "compute_ms_per_cycle_mean":  # wall clock
            assert info[k] == expected.metrics[k], k
            assert mine.metrics[k] == expected.metrics[k], k
    assert mine.weight_names == expected.weight_names and mine.weight_names
    weights = [f"weight_{n}" for n in expected.weight_names]
    for k in ("x", "y", "theta", "v", "w", "mode", *weights):
        np.testing.assert_array_equal(mine.series[k], expected.series[k], err_msg=k)
    np.testing.assert_array_equal(mine.global_path if mine.global_path is not None else [],
                                  expected.global_path if expected.global_path is not None
                                  else [])
    # the routes it held, as run records them
    assert (mine.routes is None) == (expected.routes is None) == (planner == "dwa")
    if expected.routes is not None:
        np.testing.assert_array_equal(mine.routes.cycles, expected.routes.cycles)
        np.testing.assert_array_equal(mine.routes.path_xy, expected.routes.path_xy)
        np.testing.assert_array_equal(mine.routes.current, expected.routes.current)
    assert mine.critic_terms == expected.critic_terms


def test_planner_policy_resets_per_episode_and_takes_params():
    env = NavigationEnv("open-field", time_limit_s=0.5)
    policy = PlannerPolicy(env, "dwa", {"weights": (0.05, 0.2, 0.1)})
    for seed in (0, 1):
        obs, _ = env.reset(seed=seed)
        done = False
        while not done:
            obs, _, term, trunc, _ = env.step(policy(obs))
            done = term or trunc
        assert policy.decision is not None
        assert policy.decision.weights == (0.05, 0.2, 0.1)
        assert env.episode().planner == "dwa"


def test_an_agent_action_drops_a_stale_proposal():
    env = NavigationEnv("open-field", time_limit_s=0.5)
    policy = PlannerPolicy(env, "dwa")
    obs, _ = env.reset(seed=0)
    policy(obs)  # proposes the planner's command ...
    env.step(np.array([0.0, 0.0], dtype=np.float32))  # ... the agent sends another one
    ep = env.episode()
    assert ep.planner == "agent"
    assert not ep.weight_names  # the agent's step carries no planner weights
    assert env.sim.velocity == (0.0, 0.0)


def test_campaign_source_references():
    env = NavigationEnv("random:2", time_limit_s=1.0)
    policy = PlannerPolicy(env, "fuzzy-dwa")
    obs, _ = env.reset(seed=0)
    assert obs in env.observation_space
    obs, *_ = env.step(policy(obs))
    assert obs in env.observation_space


def test_bad_input_gives_one_line_errors(tmp_path):
    with pytest.raises(ScenarioError, match="no bundled scenario or file named 'open-feld'.*"
                                            "did you mean 'open-field'"):
        NavigationEnv("open-feld")
    with pytest.raises(ScenarioError):
        NavigationEnv(str(tmp_path / "missing.yaml"))
    with pytest.raises(MapError, match="not found"):
        NavigationEnv(f"barn:{tmp_path}/world_001.npy")
    with pytest.raises(ScenarioError, match="not a scenario"):
        NavigationEnv(42)  # type: ignore[arg-type]
    env = NavigationEnv("open-field")
    with pytest.raises(PlannerError, match="unknown planner 'fuzzy-dw'.*did you mean"):
        PlannerPolicy(env, "fuzzy-dw")
    with pytest.raises(PlannerError, match="has no parameter"):
        PlannerPolicy(env, "dwa", {"weight": (1, 1, 1)})
    with pytest.raises(ConfigError, match="unknown reward weight 'colision'.*'collision'"):
        NavigationEnv("open-field", reward_weights={"colision": 1.0})
    with pytest.raises(ConfigError, match="finite"):
        RewardWeights(time=math.nan)
    with pytest.raises(ConfigError, match="n_beams"):
        NavigationEnv("open-field", n_beams=0)
    with pytest.raises(ConfigError, match="render_mode"):
        NavigationEnv("open-field", render_mode="human")
    with pytest.raises(ConfigError):
        NavigationEnv("open-field", robot="jackle")
    for exc in (ScenarioError, PlannerError, ConfigError):
        assert "\n" not in str(exc("x", "y"))
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2, dtype=np.float32))


def test_realism_reaches_the_planner_not_the_agent():
    import gymnasium

    # with the tracker stand-in the planner reads the localiser's estimate (with the lidar it
    # reads the odometry-frame pose its costmap is in, equal to the truth until drift builds)
    env = gymnasium.make("fuzzydwa/Navigation-v0", scenario="open-field",
                         realism={"preset": "typical", "perception": "tracked"}).unwrapped
    env.reset(seed=0)
    true_pose = env.sim.pose
    est = env.planner_observation.pose
    assert est != true_pose  # the planner gets the localiser's estimate
    assert env.planner_observation.pose_covariance is not None


def test_an_omni_robot_acts_in_v_w_vy(tmp_path):
    p = tmp_path / "omni.yaml"
    p.write_text(STRAIGHT + "robot: {model: omni, vy_max_mps: 0.5, a_vy_mps2: 1.0}\n")
    env = NavigationEnv(str(p))
    obs, _ = env.reset(seed=0)
    r = env.sim.setup.robot
    assert env.action_space.shape == (3,) and obs["velocity"].shape == (3,)
    np.testing.assert_allclose(env.action_space.high, [r.v_max_mps, r.w_max_radps, 0.5],
                               rtol=1e-6)
    for _ in range(5):  # straight to the left, within one step of a_vy each
        obs, *_ = env.step(np.array([0.0, 0.0, 0.5], dtype=np.float32))
    assert obs["velocity"][2] == pytest.approx(0.5) and env.sim.pose[1] > 1.5 + 0.1
    assert env.sim.pose[2] == 0.0 and env.episode().series["vy"][-1] == pytest.approx(0.5)
    with pytest.raises(ValueError, match=r"\(v, w, vy\)"):
        env.step(np.array([0.1, 0.0], dtype=np.float32))
    # its planner's decisions pass whole, as run records them
    env2 = gymnasium.make(ENV_ID, scenario=str(p))
    policy = PlannerPolicy(env2, "fuzzy-dwa")
    obs, info = env2.reset(seed=0)
    while True:
        obs, _, term, trunc, info = env2.step(policy(obs))
        if term or trunc:
            break
    expected = run_episode(str(p), "fuzzy-dwa", 0)
    assert info["success"] == expected.metrics["success"] is True
    np.testing.assert_array_equal(env2.unwrapped.episode().series["vy"], expected.series["vy"])
