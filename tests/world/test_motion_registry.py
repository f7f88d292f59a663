"""A motion registered here, in the test only, works everywhere motions are used.

Scenario files, the random generator, campaign sources, the simulator and the figures take it
from :data:`fuzzydwa.world.obstacles.MOTIONS` without any other change to the package.
"""

from __future__ import annotations

import math
import textwrap

import numpy as np
import pytest
import yaml

from fuzzydwa.errors import ConfigError, ScenarioError
from fuzzydwa.scenario.build import Scenario
from fuzzydwa.scenario.generator import crossing_obstacles
from fuzzydwa.scenario.schema import parse_scenario
from fuzzydwa.scenario.sources import load_reference
from fuzzydwa.sim.simulator import Simulator
from fuzzydwa.viz.plots import moving_path
from fuzzydwa.world.obstacles import MOTIONS, Crossing, Motion


class Circle(Motion):
    """Round a circle counter-clockwise at constant speed."""

    def __init__(self, centre: tuple[float, float], radius_m: float, speed_mps: float,
                 phase_s: float = 0.0) -> None:
        if radius_m <= 0 or speed_mps < 0:
            raise ConfigError(f"needs radius_m > 0 and speed_mps >= 0, got {radius_m}, "
                              f"{speed_mps}", "circle")
        self.centre = (float(centre[0]), float(centre[1]))
        self.radius_m, self.speed_mps, self.phase_s = float(radius_m), float(speed_mps), phase_s

    def _angle(self, t):
        return (np.asarray(t, dtype=float) + self.phase_s) * self.speed_mps / self.radius_m

    def position(self, t):
        a = self._angle(t)
        return np.stack([self.centre[0] + self.radius_m * np.cos(a),
                         self.centre[1] + self.radius_m * np.sin(a)], axis=-1)

    def velocity_at(self, t):
        a = self._angle(t)
        return np.stack([-self.speed_mps * np.sin(a), self.speed_mps * np.cos(a)], axis=-1)

    def shifted(self, dt_s):
        return Circle(self.centre, self.radius_m, self.speed_mps, self.phase_s + dt_s)

    @classmethod
    def crossing(cls, rng: np.random.Generator, cross: Crossing) -> Circle:
        lap = 2 * math.pi * cross.half_span_m / max(cross.speed_mps, 1e-9)
        return cls(tuple(cross.centre), cross.half_span_m, cross.speed_mps,
                   float(rng.uniform(0, lap)))


class Parked(Motion):
    """Stands still: a motion without ``crossing``, so random sources cannot draw it."""

    def __init__(self, at: tuple[float, float]) -> None:
        self.at = (float(at[0]), float(at[1]))

    def position(self, t):
        return np.broadcast_to(np.asarray(self.at), np.shape(t) + (2,)).copy()

    def velocity_at(self, t):
        return np.zeros(np.shape(t) + (2,))


@pytest.fixture
def circle():
    MOTIONS.add("circle", Circle)
    MOTIONS.add("parked", Parked)
    yield
    MOTIONS.remove("circle")
    MOTIONS.remove("parked")


SCENARIO = """\
name: circling
map: {size_m: [10, 6], resolution_m: 0.1}
start: {x: 1.0, y: 1.0}
goal: {x: 9.0, y: 5.0}
obstacles:
  dynamic:
    - shape: disc
      size_m: 0.2
      motion: {type: circle, centre: [5.0, 3.0], radius_m: 1.5, speed_mps: 0.6}
    - motion: {type: parked, at: [8.0, 1.0]}
randomize: {phase_jitter_s: 4.0}
time_limit_s: 3
"""


def _scenario(text: str) -> Scenario:
    data = yaml.safe_load(text)
    return Scenario(parse_scenario(data, "circling.yaml", yaml.compose(text)), "circling.yaml",
                    None, yaml.compose(text))


def test_a_scenario_file_uses_the_new_motion(circle):
    sc = _scenario(SCENARIO)
    t = np.linspace(0.0, 20.0, 41)
    ring, parked = sc.world(seed=0).dynamic
    assert isinstance(ring.motion, Circle)
    # a motion without shifted() of its own is phased by the default wrapper
    assert isinstance(parked.motion, Motion) and np.allclose(parked.motion.position(t), (8, 1))
    assert np.allclose(np.hypot(*(ring.motion.position(t) - (5.0, 3.0)).T), 1.5)
    assert np.allclose(np.hypot(*ring.motion.velocity_at(t).T), 0.6)
    # the seed's phase jitter goes through the motion's own shifted()
    phases = {seed: sc.world(seed=seed).dynamic[0].motion.phase_s for seed in range(6)}
    assert all(0.0 <= p <= 4.0 for p in phases.values()) and len(set(phases.values())) > 1
    # a simulation runs with it, and the figures draw its path (sampled: no path() of its own)
    ep = Simulator(sc.setup(1), record_obstacles=True).run(sc.planner("dwa"))
    assert ep.series["t"][-1] > 0
    path = moving_path(sc.world(seed=1).dynamic[0], 30.0)
    assert path.shape[1] == 2 and np.allclose(np.hypot(*(path - (5.0, 3.0)).T), 1.5)


@pytest.mark.parametrize(("edit", "needle", "key"), [
    (("radius_m: 1.5", "radus_m: 1.5"), "did you mean 'radius_m'", "motion:"),
    (("type: circle", "type: circel"), "unknown motion 'circel'", "motion:"),
    (("radius_m: 1.5", "radius_m: -1"), "needs radius_m > 0", "motion:"),
    ((", speed_mps: 0.6", ""), "needs parameter 'speed_mps'", "motion:"),
])
def test_bad_motions_are_one_line_errors_with_the_line(circle, edit, needle, key):
    text = SCENARIO.replace(*edit)
    with pytest.raises(ScenarioError) as info:
        _scenario(text)
    line = 1 + next(i for i, ln in enumerate(text.splitlines()) if key in ln and "circ" in ln)
    assert needle in info.value.message and info.value.where == f"circling.yaml:{line}"
    if "circel" in text:
        assert "did you mean 'circle'" in info.value.message


def test_the_generator_and_a_random_source_draw_the_new_motion(circle):
    rng = np.random.default_rng(3)
    obs = crossing_obstacles(rng, (1.0, 1.0), (9.0, 7.0), 4, motions=("circle",),
                             speed_mps=(0.5, 0.8))
    for o in obs:
        m = o.motion
        assert isinstance(m, Circle)
        # centred on the start-goal line, inside the crossing fraction
        cx, cy = m.centre
        assert abs((cx - 1.0) * 6.0 - (cy - 1.0) * 8.0) < 1e-9 and 1.0 < cx < 9.0
        assert 0.5 <= m.speed_mps <= 0.8
    sc = load_reference("random:0?size_m=10,10&min_separation_m=3&dynamic=2"
                        "&dynamic_motions=circle")
    setup = sc.setup(4)
    assert [type(d.motion) for d in setup.world.dynamic] == [Circle, Circle]
    with pytest.raises(ScenarioError, match="'parked' cannot be drawn by the random generator"):
        load_reference("random:0?size_m=10,10&dynamic=1&dynamic_motions=parked")


def test_unregistered_the_motion_is_unknown_again():
    MOTIONS.add("circle", Circle)
    MOTIONS.remove("circle")
    with pytest.raises(ScenarioError, match="unknown motion 'circle'"):
        _scenario(textwrap.dedent(SCENARIO))
    assert "circle" not in MOTIONS
