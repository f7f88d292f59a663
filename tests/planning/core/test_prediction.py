"""Predictors of moving obstacles: constant velocity, and repeated motion from tracks."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzydwa.errors import FuzzyDWAError
from fuzzydwa.planning.core.prediction import (
    PREDICTORS,
    ConstantVelocityPredictor,
    HistoryPredictor,
    build_predictor,
)
from fuzzydwa.planning.presets.factory import make_planner
from fuzzydwa.world.obstacles import BackAndForth, ConstantVelocity, DynamicObstacle, WaypointLoop
from fuzzydwa.world.world import ObstacleState

DT = 0.1
TIMES = DT * np.arange(1, 61)


def _state(motions, t: float, visible=None) -> ObstacleState:
    obs = tuple(DynamicObstacle("disc", 0.25, m, f"o{i}") for i, m in enumerate(motions))
    pos = np.array([np.asarray(m.position(np.array(t))).reshape(2) for m in motions])
    vel = np.array([np.asarray(m.velocity_at(np.array(t))).reshape(2) for m in motions])
    state = ObstacleState(pos, vel, np.array([o.size_m for o in obs]),
                          np.array([o.is_square for o in obs]), np.arange(len(obs)))
    return state if visible is None else state.subset(np.asarray(visible))


def _truth(motion, t: float) -> np.ndarray:
    return np.asarray(motion.position(t + TIMES)).reshape(len(TIMES), 2)


def _watch(pred, motions, t_end: float, visible=None) -> None:
    for k in range(int(round(t_end / DT)) + 1):
        t = k * DT
        pred.observe(t, _state(motions, t, None if visible is None else visible(t)))


def test_constant_velocity_is_the_sensed_velocity_held() -> None:
    m = BackAndForth((0.0, 0.0), (4.0, 0.0), 0.5)
    state = _state([m], 1.0)
    got = ConstantVelocityPredictor().predict(state, TIMES)
    np.testing.assert_allclose(got[0], state.position[0] + TIMES[:, None] * [0.5, 0.0])


def test_history_foresees_a_shuttle_reversing_where_it_reversed_before() -> None:
    m = BackAndForth((0.0, 0.0), (4.0, 0.0), 0.5)  # period 16 s, at b at t = 8 s
    pred = HistoryPredictor()
    # Half a period seen: going back to a, nothing repeats yet -> constant velocity.
    _watch(pred, [m], 14.0)
    state = _state([m], 14.0)
    np.testing.assert_allclose(pred.predict(state, TIMES),
                               ConstantVelocityPredictor().predict(state, TIMES))
    # A full period and more seen: at t = 21 s it heads for b again and is predicted to turn
    # there at t = 24 s, as it did at t = 8 s.
    _watch(pred, [m], 21.0)
    state = _state([m], 21.0)
    got = pred.predict(state, TIMES)[0]
    np.testing.assert_allclose(got, _truth(m, 21.0), atol=1e-9)
    cv = ConstantVelocityPredictor().predict(state, TIMES)[0]
    assert np.abs(cv - _truth(m, 21.0)).max() > 1.0  # what constant velocity gets wrong


def test_history_follows_a_patrol_round_its_corners() -> None:
    m = WaypointLoop([(0.0, 0.0), (3.0, 0.0), (3.0, 2.0), (0.0, 2.0)], 0.8)  # 12.5 s a lap
    pred = HistoryPredictor()
    _watch(pred, [m], 20.0)
    np.testing.assert_allclose(pred.predict(_state([m], 20.0), TIMES)[0], _truth(m, 20.0),
                               atol=1e-9)


def test_one_way_obstacle_never_repeats_so_stays_constant_velocity() -> None:
    m = ConstantVelocity((0.0, 0.0), (0.3, 0.1))
    pred = HistoryPredictor()
    _watch(pred, [m], 30.0)
    state = _state([m], 30.0)
    np.testing.assert_allclose(pred.predict(state, TIMES), state.predict(TIMES))


def test_history_stops_at_a_gap_in_the_track_and_goes_on_at_constant_velocity() -> None:
    m = BackAndForth((0.0, 0.0), (4.0, 0.0), 0.5)
    pred = HistoryPredictor()
    # Unseen from 6.5 s to 9 s of the first lap (round the turn at b); seen from then on.
    _watch(pred, [m], 37.0, visible=lambda t: [not (6.5 <= t < 9.0)])
    state = _state([m], 21.0 + 16.0)  # at t = 37 s, like t = 21 s: heading for b
    got = pred.predict(state, TIMES)[0]
    # It matches the latest lap (t = 21 s), which was seen throughout.
    np.testing.assert_allclose(got, _truth(m, 37.0), atol=1e-9)
    pred2 = HistoryPredictor()
    _watch(pred2, [m], 21.0, visible=lambda t: [not (6.5 <= t < 9.0)])
    got2 = pred2.predict(_state([m], 21.0), TIMES)[0]
    # Only the first lap matches, and it was unseen from 6.5 s (1.5 s after the match at
    # 5 s): repeated up to there, constant velocity beyond.
    np.testing.assert_allclose(got2[:15], _truth(m, 21.0)[:15], atol=1e-9)
    last = got2[14]
    np.testing.assert_allclose(got2[15:], last + (TIMES[15:, None] - TIMES[14]) * [0.5, 0.0],
                               atol=1e-9)


def test_history_takes_an_earlier_lap_when_the_latest_is_cut_short_by_a_gap() -> None:
    m = BackAndForth((0.0, 0.0), (4.0, 0.0), 0.5)  # period 16 s
    # Seen throughout the first two laps; unseen from 38.5 s to 41 s of the third, just after
    # it passed where it is at 53 s (heading for b, as at 5, 21 and 37 s).
    pred = HistoryPredictor()
    _watch(pred, [m], 53.0, visible=lambda t: [not (38.5 <= t < 41.0)])
    got = pred.predict(_state([m], 53.0), TIMES)[0]
    # The latest visit (37 s) is followed for 1.5 s only; the one before (21 s) covers the
    # whole 6 s asked for, turn at b included.
    np.testing.assert_allclose(got, _truth(m, 53.0), atol=1e-9)
    # With cover_s above what any lap gives, the visit covering the longest is still one of
    # the fully seen laps: the same prediction.
    wide = HistoryPredictor(cover_s=100.0)
    _watch(wide, [m], 53.0, visible=lambda t: [not (38.5 <= t < 41.0)])
    np.testing.assert_allclose(wide.predict(_state([m], 53.0), TIMES)[0], got, atol=1e-9)
    # Taking the latest visit alone (the rule before) is what the gap breaks.
    short = HistoryPredictor(cover_s=1.0)
    _watch(short, [m], 53.0, visible=lambda t: [not (38.5 <= t < 41.0)])
    assert np.abs(short.predict(_state([m], 53.0), TIMES)[0] - _truth(m, 53.0)).max() > 1.0


def test_history_keeps_one_track_per_obstacle() -> None:
    a = BackAndForth((0.0, 0.0), (4.0, 0.0), 0.5)
    b = BackAndForth((0.0, 3.0), (4.0, 3.0), 0.5)  # the same motion 3 m above
    pred = HistoryPredictor()
    _watch(pred, [a], 21.0)  # only a watched
    state = _state([a, b], 21.0)
    got = pred.predict(state, TIMES)
    np.testing.assert_allclose(got[0], _truth(a, 21.0), atol=1e-9)
    np.testing.assert_allclose(got[1], state.predict(TIMES)[1])  # b: nothing seen of it
    pred.reset()
    np.testing.assert_allclose(pred.predict(state, TIMES), state.predict(TIMES))


def test_predictors_are_registered_and_bad_specs_are_one_line_errors() -> None:
    assert {"constant-velocity", "history"} <= set(PREDICTORS.names())
    assert isinstance(build_predictor("history", "here"), HistoryPredictor)
    built = build_predictor({"type": "history", "min_lag_s": 4.0}, "here")
    assert built.min_lag_s == 4.0
    with pytest.raises(FuzzyDWAError, match="histroy.*did you mean 'history'"):
        build_predictor("histroy", "here")
    with pytest.raises(FuzzyDWAError, match="min_lag") as info:
        build_predictor({"type": "history", "min_lag_s": -1.0}, "here")
    assert info.value.where == "here: history"  # the place once, then the predictor
    with pytest.raises(FuzzyDWAError, match=r"cover_s must be > 0"):
        build_predictor({"type": "history", "cover_s": 0.0}, "here")
    with pytest.raises(FuzzyDWAError, match="lag_s"):
        build_predictor({"type": "history", "lag_s": 1.0}, "here")


def test_planners_take_a_prediction_and_fuzzy_dwa_defaults_to_history() -> None:
    from fuzzydwa.config import RobotConfig, WindowConfig
    robot, window = RobotConfig(), WindowConfig()
    assert isinstance(make_planner("fuzzy-dwa", robot, window).predictor, HistoryPredictor)
    cv = make_planner("fuzzy-dwa", robot, window, {"prediction": "constant-velocity"})
    assert cv.prediction is True  # the paper's prediction, the window's own path
    sampled = make_planner("sampled", robot, window, {"predict_obstacles": True,
                                                       "prediction": {"type": "history"}})
    assert isinstance(sampled.prediction, HistoryPredictor)
    assert make_planner("dwa", robot, window).prediction is False


def test_history_searches_each_track_once_per_cycle_and_state(monkeypatch) -> None:
    m = BackAndForth((0.0, 0.0), (4.0, 0.0), 0.5)
    pred = HistoryPredictor()
    _watch(pred, [m], 21.0)
    state = _state([m], 21.0)
    searches = []
    match = pred._match
    monkeypatch.setattr(pred, "_match", lambda *a: searches.append(1) or match(*a))
    long_times = DT * np.arange(1, 121)
    both = pred.predict(state, long_times)
    part = pred.predict(state, TIMES)  # another check of the same cycle: no new search
    assert len(searches) == 1
    np.testing.assert_array_equal(part, both[:, :len(TIMES)])
    np.testing.assert_allclose(part[0], _truth(m, 21.0), atol=1e-6)  # the repeat, reversing
    moved = _state([m], 21.05)  # another state in the same cycle: searched again
    pred.predict(moved, TIMES)
    assert len(searches) == 2
    pred.observe(21.1, _state([m], 21.1))  # a new cycle forgets the matches
    pred.predict(_state([m], 21.1), TIMES)
    assert len(searches) == 3
    assert pred.tracked_s(0) == pytest.approx(21.1) and pred.tracked_s(7) is None


def _renamed(state: ObstacleState, index: int) -> ObstacleState:
    return ObstacleState(state.position, state.velocity, state.size, state.is_square,
                         np.full(len(state), index, dtype=np.int64))


def test_shared_history_finds_an_earlier_piece_of_a_broken_track() -> None:
    # A tracker lost the shuttle at 12 s and took it up again under another id: the first
    # piece (id 0, a whole lap with the turn at b) is found by where and how it moved.
    m = BackAndForth((0.0, 0.0), (4.0, 0.0), 0.5)
    shared, own = HistoryPredictor(), HistoryPredictor(shared=False)
    for k in range(int(round(21.0 / DT)) + 1):
        t = k * DT
        if 12.0 <= t < 13.0:
            continue  # hidden: the track dies
        s = _renamed(_state([m], t), 0 if t < 12.0 else 7)
        shared.observe(t, s)
        own.observe(t, s)
    state = _renamed(_state([m], 21.0), 7)
    np.testing.assert_allclose(shared.predict(state, TIMES)[0], _truth(m, 21.0), atol=1e-9)
    # the obstacle's own history (id 7, from 13 s) holds no turn at b yet: constant velocity
    np.testing.assert_allclose(own.predict(state, TIMES), state.predict(TIMES))


def test_match_tolerances_widen_with_the_estimate_covariance() -> None:
    # Velocities reported 0.1 m/s off, one way then and the other now: 0.2 m/s apart, outside
    # the 0.05 m/s tolerance, unless the observation says how uncertain they are.
    m = BackAndForth((0.0, 0.0), (4.0, 0.0), 0.5)
    cov = np.diag([0.03 ** 2, 0.03 ** 2, 0.08 ** 2, 0.08 ** 2])[None]
    told, blind = HistoryPredictor(), HistoryPredictor()
    for k in range(int(round(21.0 / DT)) + 1):
        t = k * DT
        s = _state([m], t)
        noisy = ObstacleState(s.position, s.velocity + [0.0, -0.1], s.size, s.is_square,
                              s.index)
        told.observe(t, noisy, cov)
        blind.observe(t, noisy)
    s = _state([m], 21.0)
    noisy = ObstacleState(s.position, s.velocity + [0.0, 0.1], s.size, s.is_square, s.index)
    got = told.predict(noisy, TIMES)[0]
    # the turn at b (t = 24 s, 3 s ahead) foreseen, within the noise of the history's velocity
    assert np.abs(got - _truth(m, 21.0)).max() < 0.35
    assert np.abs(blind.predict(noisy, TIMES)[0] - _truth(m, 21.0)).max() > 1.0


def test_history_rejects_a_bad_shared_flag() -> None:
    with pytest.raises(FuzzyDWAError, match="shared"):
        HistoryPredictor(shared="yes")  # type: ignore[arg-type]


def _person(x: float, y: float, vx: float, vy: float) -> ObstacleState:
    return ObstacleState(np.array([[x, y]]), np.array([[vx, vy]]), np.array([0.3]),
                         np.array([False]), np.array([0]))


def test_anticipation_ranks_ways_on_by_when_they_meet_a_predicted_person() -> None:
    from fuzzydwa.planning.core.prediction import Anticipation

    ant = Anticipation(horizon_s=3.0, penalty=1.0, growth_mps=0.0, margin_m=0.0)
    # A person 2 m ahead walking toward the robot's line from the left at 1 m/s: it crosses
    # x = 2 at t = 2 s. Ways on from (0, 0) facing +x, rollout of 1 s already walked.
    person = _person(2.0, 2.0, 0.0, -1.0)
    end = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 0.0, np.pi], [1.0, 0.0, 0.0]])
    speed = np.array([1.0, 0.5, 1.0, 0.0])
    f = ant.factor(end, speed, 1.0, person, ConstantVelocityPredictor(), 0.3)
    assert f is not None
    # at 1 m/s straight on the robot is at x = 2 when the person is (contact from t = 1.6 s,
    # when the gap first falls under 0.6 m): a large penalty; going back (heading pi) never
    # meets it, nor does standing at x = 1 (the person passes 1 m ahead, beyond the 0.6 m)
    assert f[2] == 1.0 and f[3] == 1.0
    assert 0.0 < f[0] < 0.8
    # half speed reaches x = 2 only at t = 3 s, after the person has passed x = 2 (y < 0)
    assert f[1] > f[0]
    # contacts right after the rollout take the whole penalty; none past the horizon
    close = _person(1.4, 0.0, 0.0, 0.0)
    g = ant.factor(end[:1], speed[:1], 1.0, close, ConstantVelocityPredictor(), 0.3)
    assert g is not None and g[0] == pytest.approx(0.0)
    assert ant.factor(end, speed, 1.0, ObstacleState.empty(), ConstantVelocityPredictor(),
                      0.3) is None


def test_anticipation_grows_the_predicted_discs_with_time() -> None:
    from fuzzydwa.planning.core.prediction import Anticipation

    # a person standing 1.0 m beside the way on: clear (0.6 m reach) unless its disc grows
    person = _person(2.0, 1.0, 0.0, 0.0)
    end, speed = np.array([[1.0, 0.0, 0.0]]), np.array([1.0])
    still = Anticipation(horizon_s=3.0, growth_mps=0.0, margin_m=0.0)
    grown = Anticipation(horizon_s=3.0, growth_mps=0.25, margin_m=0.0)
    assert still.factor(end, speed, 1.0, person, ConstantVelocityPredictor(), 0.3)[0] == 1.0
    assert grown.factor(end, speed, 1.0, person, ConstantVelocityPredictor(), 0.3)[0] < 1.0


@pytest.mark.parametrize("bad", [{"anticipation_s": -1.0}, {"anticipation_s": 3.0,
                                                             "anticipation_penalty": 1.5},
                                 {"anticipation_s": 3.0, "anticipation_growth_mps": -0.1}])
def test_bad_anticipation_settings_are_one_line_errors(bad) -> None:
    from fuzzydwa.config import RobotConfig, WindowConfig

    with pytest.raises(FuzzyDWAError, match="anticipation"):
        make_planner("fuzzy-dwa", RobotConfig(), WindowConfig(), bad)


def test_the_fused_cycle_and_the_parts_decide_alike_with_anticipation() -> None:
    from fuzzydwa.config import RobotConfig, WindowConfig
    from fuzzydwa.planning.core.base import Observation, Problem
    from fuzzydwa.world.grid import OccupancyGrid

    grid = OccupancyGrid(np.zeros((100, 110), dtype=bool), 0.1)
    robot, window = RobotConfig(v_max_mps=1.0, w_max_radps=3.0, a_v_mps2=10, a_w_radps2=30), \
        WindowConfig(horizon_s=0.7, max_samples_v=11, max_samples_w=11)
    pose, vel, goal = (2.0, 5.0, 0.0), (0.8, 0.0), (9.0, 5.0)
    person = ObstacleState(np.array([[5.0, 7.5]]), np.array([[0.0, -1.0]]), np.array([0.3]),
                           np.array([False]), np.array([0]))
    out = {}
    for ant in (0.0, 4.0):
        for fuse in (True, False):
            p = make_planner("fuzzy-dwa", robot, window, {"recovery": {"enabled": False},
                                                          "anticipation_s": ant})
            p.fuse = fuse
            p.reset(Problem(pose, goal, grid, robot, window))
            d = p.plan(Observation(0.0, pose, vel, grid, 0, person, goal))
            out[ant, fuse] = (d.command, d.best_index)
    assert out[4.0, True] == out[4.0, False]
    assert out[0.0, True] == out[0.0, False]
    assert out[4.0, True] != out[0.0, True]  # the person about to cross changes the choice


def test_a_predictor_whose_observe_takes_no_covariance_is_refused_in_one_line() -> None:
    class Old:
        name = "old"

        def reset(self) -> None:
            pass

        def observe(self, t, obstacles) -> None:  # the contract before the covariance
            pass

        def predict(self, obstacles, times):
            return obstacles.predict(times)

    with pytest.raises(FuzzyDWAError, match="observe must take") as err:
        build_predictor(Old(), "fuzzy-dwa")
    assert "\n" not in str(err.value)
    assert build_predictor(HistoryPredictor(), "fuzzy-dwa") is not None


def _first_contact_factors(end, speed, s, t, centres, reach2, horizon_s, span, penalty):
    """The anticipation factor as its docstring defines it: every step, every obstacle."""
    out = np.empty(len(end))
    for b in range(len(end)):
        ux, uy = speed[b] * math.cos(end[b, 2]), speed[b] * math.sin(end[b, 2])
        first = math.inf
        for j in range(len(s)):
            rx, ry = end[b, 0] + ux * s[j], end[b, 1] + uy * s[j]
            dx, dy = rx - centres[:, j, 0], ry - centres[:, j, 1]
            if (dx * dx + dy * dy < reach2[:, j]).any():
                first = t[j]
                break
        late = min(max((horizon_s - first) / span, 0.0), 1.0) if first < math.inf else 0.0
        out[b] = 1.0 - penalty * late
    return out


@pytest.mark.parametrize("seed", range(4))
def test_the_anticipation_kernel_skips_only_what_cannot_be_touched(seed) -> None:
    # the kernel bounds chunks of steps before looking at each: its factors must be those of
    # the plain loop to the bit, grazing contacts (a way on that ends exactly at a disc's
    # edge) included
    from fuzzydwa.planning.core.prediction import _anticipation_kernel

    rng = np.random.default_rng(seed)
    b, k = 300, 6
    s = np.minimum(0.1 * np.arange(0, 74), 7.3)
    t = 0.7 + s
    end = np.column_stack([rng.uniform(-3, 3, b), rng.uniform(-3, 3, b),
                           rng.uniform(-np.pi, np.pi, b)])
    speed = rng.choice([0.0, 0.3, 1.0], b)
    start = rng.uniform(-5, 5, (k, 1, 2))
    vel = rng.uniform(-1, 1, (k, 1, 2))
    centres = np.ascontiguousarray(start + vel * t[None, :, None])
    reach = 0.35 + 0.2 * t[None, :] + np.zeros((k, 1))
    reach2 = np.ascontiguousarray(reach * reach)
    # grazing: sample 0's way on touches obstacle 0 exactly at the edge at step 20
    j = 20
    ux, uy = speed[0] * math.cos(end[0, 2]), speed[0] * math.sin(end[0, 2])
    rx, ry = end[0, 0] + ux * s[j], end[0, 1] + uy * s[j]
    dx, dy = rx - centres[0, j, 0], ry - centres[0, j, 1]
    reach2[0, j] = np.nextafter(dx * dx + dy * dy, np.inf)  # just inside
    got = np.empty(b)
    _anticipation_kernel(end, speed, s, t, centres, reach2, 8.0, 7.3, 0.9, got)
    want = _first_contact_factors(end, speed, s, t, centres, reach2, 8.0, 7.3, 0.9)
    assert np.array_equal(got, want)
    assert 0 < (got < 1).sum() < b  # some ways on meet someone, some do not
