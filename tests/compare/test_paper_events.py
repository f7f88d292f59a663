"""The events the paper's figure captions name, detected from episode records.

Section 4 of Sun et al. (2023) names, per planner, what happens in each experiment:

* one way (Figures 6-8): every planner avoids the known and the new static obstacles and the
  moving squares and reaches the goal; A* fusion DWA "deviates too much from the original
  global path at the beginning" (section 4.2);
* round trip (Figures 10-12): DWA meets, and in Figure 10b hits, a moving obstacle; A* fusion
  DWA and the fuzzy DWA avoid all static and moving obstacles and reach the goal.

The detectors below read an :class:`~fuzzydwa.sim.episode.Episode`; the thresholds are fixed
here, once, from the paper's Table 2, not from our results:

* **meets** a moving obstacle: the footprint comes within ``R1 - r`` (0.2 m) of its surface,
  the paper's obstacle conflict radius R1 = 0.5 m measured, as ``fuzzy-dwa``'s rollouts do, from
  the robot centre (``docs/design.md``); a hit (``collisions_moving``) is a meeting too;
* **deviates at the start**: within the first :data:`START_STRETCH_M` metres travelled the robot
  is more than R1 from the global path it was given at the start (the A* path on the map it
  knows then);
* **detects** a moving obstacle: its surface comes within the sensor range (5 m) of the robot's
  centre; a new static obstacle is **seen** once the sensor has revealed one of its cells.

:data:`ACCEPTANCE` lists, per layout and planner, the events that must happen on >= 80 % of the
seeds; :func:`episode_events` detects them and the rest of what the captions say.

The closing numbers of the layouts (``docs/design.md``, "How the paper's experiment layouts
follow the paper") come from the same functions over 20 seeds; the tests here run the real
scenarios on two seeds, and check the detectors on synthetic records.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pytest

from fuzzydwa.scenario.build import load_scenario
from fuzzydwa.sim.episode import Episode
from fuzzydwa.sim.simulator import Simulator
from fuzzydwa.world.obstacles import shape_distance

R1_M = 0.5
"""The paper's obstacle conflict radius (Table 2)."""
START_STRETCH_M = 6.0
"""How much of the trajectory counts as "the beginning" for the start deviation (m)."""
PLANNERS = ("dwa", "astar-dwa", "fuzzy-dwa")
TABLE2 = [0.08, 0.2, 0.1]


# --- detectors --------------------------------------------------------------------------------

def _centre_distances(episode: Episode, sizes: Sequence[float], is_square: Sequence[bool]
                      ) -> np.ndarray | None:
    """Distance ``(cycles, obstacles)`` from the robot's centre to each moving obstacle's
    surface over the episode; None without moving obstacles."""
    pos = np.asarray(episode.obstacle_positions, dtype=float)
    if pos.ndim != 3 or pos.shape[1] == 0:
        return None
    n = min(len(pos), len(episode.series["x"]))
    x = np.asarray(episode.series["x"][:n])[:, None]
    y = np.asarray(episode.series["y"][:n])[:, None]
    return shape_distance(x, y, pos[:n, :, 0], pos[:n, :, 1],
                          np.asarray(sizes, dtype=float)[None, :],
                          np.asarray(is_square, dtype=bool)[None, :])


def moving_clearance(episode: Episode, sizes: Sequence[float], is_square: Sequence[bool],
                     radius_m: float) -> float:
    """Smallest footprint clearance to any moving obstacle over the episode (m; inf: none)."""
    d = _centre_distances(episode, sizes, is_square)
    return math.inf if d is None else float(d.min()) - radius_m


def meets_moving(episode: Episode, sizes: Sequence[float], is_square: Sequence[bool],
                 radius_m: float) -> bool:
    """Whether the robot hit a moving obstacle or came within R1 - r of one."""
    if episode.metrics["collisions_moving"] > 0:
        return True
    return moving_clearance(episode, sizes, is_square, radius_m) < R1_M - radius_m


def moving_detected(episode: Episode, sizes: Sequence[float], is_square: Sequence[bool],
                    range_m: float) -> int:
    """How many moving obstacles came within sensor range of the robot's centre."""
    d = _centre_distances(episode, sizes, is_square)
    return 0 if d is None else int(np.sum(d.min(axis=0) <= range_m))


def path_distance(points: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Distance from each point ``(N, 2)`` to the polyline ``path`` ``(M, 2)``: ``(N,)``."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    a = np.asarray(path, dtype=float)[:-1]
    b = np.asarray(path, dtype=float)[1:]
    if len(a) == 0:
        return np.asarray(np.hypot(*(p - np.asarray(path)[0]).T))
    ab = b - a
    den = np.maximum(np.sum(ab * ab, axis=1), 1e-12)
    u = np.clip(np.einsum("nmk,mk->nm", p[:, None, :] - a[None], ab) / den, 0.0, 1.0)
    q = a[None] + u[..., None] * ab[None]
    return np.asarray(np.hypot(*(p[:, None, :] - q).transpose(2, 0, 1)).min(axis=1))


def start_deviation(episode: Episode, path: np.ndarray,
                    stretch_m: float = START_STRETCH_M) -> float:
    """Largest distance from ``path`` over the first ``stretch_m`` metres travelled (m)."""
    x, y = np.asarray(episode.series["x"]), np.asarray(episode.series["y"])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    keep = s <= stretch_m
    return float(path_distance(np.column_stack([x[keep], y[keep]]), path).max())


def deviates_at_start(episode: Episode, path: np.ndarray) -> bool:
    """Whether the robot left the start's global path by more than R1 at the beginning."""
    return start_deviation(episode, path) > R1_M


def initial_global_path(scenario: str, planner: str, seed: int) -> np.ndarray | None:
    """The global path ``planner`` is given at the start of ``scenario``'s episode ``seed``."""
    sc = load_scenario(scenario)
    plan = sc.planner(planner)
    run = Simulator(sc.setup(seed)).start()
    plan.reset(run.problem)
    path = plan.global_path
    return None if path is None else np.asarray(path, dtype=float)


def new_obstacles_seen(episode: Episode, rects: Sequence[Sequence[float]]) -> int:
    """How many of the new static obstacles (``[x0, y0, x1, y1]``) the sensor saw a cell of."""
    seen = np.asarray(episode.seen_cells_xy, dtype=float).reshape(-1, 2)
    count = 0
    for x0, y0, x1, y1 in rects:
        inside = ((seen[:, 0] >= x0) & (seen[:, 0] <= x1) & (seen[:, 1] >= y0)
                  & (seen[:, 1] <= y1))
        count += bool(inside.any())
    return count


ACCEPTANCE: dict[tuple[str, str], tuple[str, ...]] = {
    ("paper-one-way", "dwa"): ("reached", "avoided"),
    ("paper-one-way", "astar-dwa"): ("reached", "avoided", "deviates_at_start"),
    ("paper-one-way", "fuzzy-dwa"): ("reached", "avoided"),
    ("paper-round-trip", "dwa"): ("meets_moving",),
    ("paper-round-trip", "astar-dwa"): ("reached",),
    ("paper-round-trip", "fuzzy-dwa"): ("reached",),
}
"""The events each layout must produce on >= 80 % of seeds, per scenario and planner: what the
captions and section 4's text name (one way: all three planners avoid every obstacle and reach
the goal, A* fusion DWA leaves its global path at the start; round trip: DWA meets a moving
obstacle, A* fusion DWA and the fuzzy DWA reach the goal). :func:`episode_events` also detects
the rest of what the captions say (the round trip's "avoid all static and dynamic obstacles" for
A* fusion DWA and the fuzzy DWA, DWA's hit, the detections), which are reported, not required."""


def episode_events(scenario: str, planner: str, episode: Episode) -> dict[str, bool | int]:
    """Every event the detectors find in ``episode`` of ``scenario`` (a bundled paper layout).

    ``reached``: the goal within the time limit; ``avoided``: no collision of any kind;
    ``meets_moving`` / ``hits_moving``: :func:`meets_moving` / ``collisions_moving > 0``;
    ``deviates_at_start`` (planners with a global path); ``moving_detected`` and
    ``new_seen``: how many moving obstacles came within sensor range and how many new static
    obstacles the sensor saw, with ``moving_total`` and ``new_total``.
    """
    sc = load_scenario(scenario)
    setup = sc.setup(episode.seed)
    dyn = setup.world.dynamic
    sizes = [d.size_m for d in dyn]
    square = [d.is_square for d in dyn]
    r = setup.robot.radius_m
    m = episode.metrics
    out: dict[str, bool | int] = {
        "reached": bool(m["reached_goal"]),
        "avoided": int(m["collisions"]) == 0,
        "meets_moving": meets_moving(episode, sizes, square, r),
        "hits_moving": int(m["collisions_moving"]) > 0,
        "moving_detected": moving_detected(episode, sizes, square, setup.sensor.range_m),
        "moving_total": len(dyn),
        "new_seen": new_obstacles_seen(episode, [s.rect for s in sc.spec.obstacles.new
                                                 if s.rect is not None]),
        "new_total": len(sc.spec.obstacles.new),
    }
    path = initial_global_path(scenario, planner, episode.seed)
    if path is not None:
        out["deviates_at_start"] = deviates_at_start(episode, path)
    return out


def paper_events(scenario: str, planner: str, episode: Episode) -> dict[str, bool]:
    """The acceptance events (:data:`ACCEPTANCE`) of ``planner`` in ``scenario``, detected."""
    found = episode_events(scenario, planner, episode)
    return {name: bool(found[name]) for name in ACCEPTANCE[(scenario, planner)]}


# --- the detectors on synthetic records -------------------------------------------------------

def _episode(xy: np.ndarray, obstacles: np.ndarray | None = None, *,
             collisions_moving: int = 0) -> Episode:
    xy = np.asarray(xy, dtype=float)
    n = len(xy)
    series = {"t": np.arange(n) * 0.1, "x": xy[:, 0], "y": xy[:, 1]}
    return Episode("synthetic", "p", 0, "reached", {"collisions_moving": collisions_moving},
                   series, obstacle_positions=(np.zeros((0, 0, 2)) if obstacles is None
                                               else np.asarray(obstacles, dtype=float)))


def test_moving_clearance_is_footprint_to_square_surface() -> None:
    xy = np.column_stack([np.linspace(0, 4, 41), np.zeros(41)])
    obs = np.tile([[2.0, 1.0]], (41, 1))[:, None, :]          # square of half side 0.25 at (2, 1)
    ep = _episode(xy, obs)
    assert moving_clearance(ep, [0.25], [True], 0.3) == pytest.approx(1.0 - 0.25 - 0.3)
    assert not meets_moving(ep, [0.25], [True], 0.3)          # 0.45 m > R1 - r = 0.2 m
    near = _episode(xy, obs - [0.0, 0.4])                     # surface 0.35 m from the centre
    assert meets_moving(near, [0.25], [True], 0.3)
    assert meets_moving(_episode(xy, obs, collisions_moving=1), [0.25], [True], 0.3)
    assert moving_detected(ep, [0.25], [True], 5.0) == 1
    assert moving_detected(_episode(xy, obs + [0.0, 6.0]), [0.25], [True], 5.0) == 0
    assert moving_clearance(_episode(xy), [], [], 0.3) == math.inf


def test_start_deviation_looks_only_at_the_beginning() -> None:
    path = np.array([[0.0, 0.0], [20.0, 0.0]])
    s = np.linspace(0, 20, 201)
    late = np.column_stack([s, np.where(s > 10, 2.0, 0.0)])   # leaves the path after 10 m
    early = np.column_stack([s, np.where((s > 2) & (s < 5), 1.0, 0.0)])
    assert start_deviation(_episode(late), path) == pytest.approx(0.0)
    assert not deviates_at_start(_episode(late), path)
    assert deviates_at_start(_episode(early), path)
    assert path_distance(np.array([[5.0, -3.0], [-4.0, 3.0]]), path) == pytest.approx([3.0, 5.0])


def test_new_obstacles_seen_counts_squares_with_a_seen_cell() -> None:
    ep = _episode(np.zeros((3, 2)))
    ep.seen_cells_xy = np.array([[1.05, 1.05], [1.15, 1.05], [9.0, 9.0]])
    assert new_obstacles_seen(ep, [[1.0, 1.0, 2.0, 2.0], [5.0, 5.0, 6.0, 6.0]]) == 1


# --- the layouts ------------------------------------------------------------------------------

@pytest.mark.parametrize("scenario", ["paper-one-way", "paper-round-trip"])
def test_baselines_use_table2_weights(scenario: str) -> None:
    """The paper's experiments run the baselines with Table 2's initial weights."""
    spec = load_scenario(scenario).spec
    for planner in ("dwa", "astar-dwa"):
        assert list(spec.planner_params[planner]["weights"]) == TABLE2


@pytest.mark.parametrize("scenario", ["trap-c", "passage-narrow-wide", "goal-overshoot"])
def test_failure_mode_scenarios_keep_their_own_weights(scenario: str) -> None:
    """Figure 2's failure modes keep the fixed weights the paper gives them."""
    spec = load_scenario(scenario).spec
    assert list(spec.planner_params["dwa"]["weights"]) != TABLE2


@pytest.mark.parametrize("scenario", ["paper-one-way", "paper-round-trip"])
def test_layout_is_the_papers_kind_of_map(scenario: str) -> None:
    """30 m x 30 m, known and new static squares, small moving squares (section 4)."""
    spec = load_scenario(scenario).spec
    assert spec.map.size_m is not None and tuple(spec.map.size_m) == (30, 30)
    obs = spec.obstacles
    for shape in (*obs.static, *obs.new):
        assert shape.rect is not None
        x0, y0, x1, y1 = shape.rect
        assert x1 - x0 == pytest.approx(y1 - y0)              # black squares
    assert obs.new and obs.dynamic
    kind = "constant_velocity" if scenario == "paper-one-way" else "back_and_forth"
    for d in obs.dynamic:
        assert d.shape == "square" and d.motion["type"] == kind
    for d in obs.dynamic:                   # "a constant speed of 1 m/s", kept for the round trip
        speed = (math.hypot(*d.motion["velocity_mps"]) if d.motion["type"] == "constant_velocity"
                 else d.motion["speed_mps"])
        assert speed == pytest.approx(1.0)


@pytest.mark.slow
@pytest.mark.parametrize("scenario", ["paper-one-way", "paper-round-trip"])
@pytest.mark.parametrize("planner", PLANNERS)
def test_the_papers_events_happen(scenario: str, planner: str) -> None:
    """Three seeds of the real scenario: each required event happens on at least two.

    The acceptance over 20 seeds (>= 80 % per event and planner) is measured with the same
    detectors and recorded in docs/design.md; three seeds keep the test fast.
    """
    from fuzzydwa.study.run import run_episode

    runs = {seed: paper_events(scenario, planner, run_episode(scenario, planner, seed))
            for seed in (0, 1, 2)}
    for event in ACCEPTANCE[(scenario, planner)]:
        hits = [seed for seed, found in runs.items() if found[event]]
        assert len(hits) >= 2, (event, runs)
