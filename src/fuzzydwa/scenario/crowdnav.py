"""CrowdNav's crowds as a source (``type: crowd``; ``crowd:circle_crossing?human_num=10``).

CrowdNav (vita-epfl/CrowdNav; Chen, Liu, Kreiss & Alahi, "Crowd-Robot Interaction", ICRA 2019)
draws each test case in ``crowd_sim/envs/crowd_sim.py``: ``reset`` puts the robot at
``(0, -circle_radius)`` with its goal at ``(0, circle_radius)``, seeds NumPy's global generator
with ``1000 + i`` for test case ``i`` (validation cases ``0 + i``, training ``2000 + i``) and
draws the people one after another:

* ``circle_crossing``: an angle ``U[0, 2π)``, then a jitter ``(U - 0.5) * v_pref`` on x and
  on y, a start on the circle of ``circle_radius`` plus the jitter, drawn again while it is
  closer than ``radius + other radius + discomfort_dist`` to the robot's or an earlier person's
  start or goal; the goal is the start's antipode ``(-px, -py)``;
* ``square_crossing``: a side (``U > 0.5``: left, else right), a start ``(U * w/2 * side,
  (U - 0.5) * w)`` redrawn while too close to a start, then a goal on the other side redrawn
  while too close to a goal (``w`` the square width).

With ``randomize_attributes`` each person first draws ``v_pref ~ U[0.5, 1.5)`` and ``radius ~
U[0.3, 0.5)``. Here the same draws come in the same order from ``RandomState(offset + i)`` (the
stream ``np.random.seed`` starts), so the campaign seed ``i`` is CrowdNav's case ``i``.

Time: CrowdNav steps everything every ``time_step`` (0.25 s) and ends an episode as a timeout
when the time before a step reaches ``time_limit - 1`` (``global_time >= time_limit - 1``), so
with its 25 s the last step starts at 23.75 s and a run lasts at most 24 s: a source's
``time_limit_s`` is CrowdNav's and the episodes get ``time_limit_s - 1``. The people decide every
``time_step_s`` whatever the robot's control period (the window's ``dt_s``: 0.1 s for our
planners, 0.25 s makes the robot step with them as CrowdNav's robot does). The robot reaches its
goal within its radius (the window's ``goal_tolerance_m`` defaults to it) and collides by
CrowdNav's swept test, which ends the episode (:class:`fuzzydwa.world.crowd.Crowd`).

``env_config`` reads the settings from a CrowdNav ``env.config``; keys the entry sets win.
"""

from __future__ import annotations

import configparser
import dataclasses
import math
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field

from fuzzydwa.config import SensorConfig
from fuzzydwa.errors import ScenarioError
from fuzzydwa.scenario.build import ScenarioLike
from fuzzydwa.scenario.kinds import _ConfigFields, parse_source
from fuzzydwa.scenario.schema import RobotSection
from fuzzydwa.scenario.sources import SourceScenario, _configs, _resolve, register_source
from fuzzydwa.sim.simulator import SimSetup
from fuzzydwa.world.crowd import CrowdSettings, OrcaMotion, SocialForceMotion
from fuzzydwa.world.grid import OccupancyGrid, from_array
from fuzzydwa.world.obstacles import DynamicObstacle
from fuzzydwa.world.world import World

__all__ = ["CrowdSourceSpec", "CrowdSource", "CrowdScenario", "crowdnav_case",
           "read_env_config", "PHASE_OFFSETS", "SCENES"]

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNeg = Annotated[float, Field(ge=0, allow_inf_nan=False)]

SCENES = ("circle_crossing", "square_crossing")
PHASE_OFFSETS: Mapping[str, int] = MappingProxyType({"val": 0, "test": 1000, "train": 2000})
"""CrowdNav's seed offsets: ``case_capacity`` val 1000 and test 1000 (``crowd_sim.py``)."""

_ARENA_M = 24.0
_ARENA_RES_M = 0.2


class CrowdSourceSpec(_ConfigFields):
    """CrowdNav scenes: one world per entry, the campaign seed is the test case number.

    Attributes:
        scene: ``circle_crossing`` or ``square_crossing``.
        env_config: a CrowdNav ``env.config`` to read the settings from (the entry's own keys
            win).
        human_num: number of people.
        human_policy: ``orca`` (CrowdNav's) or ``sfm`` (social forces).
        visible: whether the people see the robot (CrowdNav's robot ``visible``).
        human_radius_m, human_v_pref_mps: each person's radius and preferred speed.
        randomize_attributes: draw each person's speed and radius (CrowdNav's option).
        circle_radius_m, square_width_m: the scenes' sizes (m).
        time_step_s: the people's decision period (s).
        time_limit_s: CrowdNav's time limit (s), counted as CrowdNav counts it (episodes get
            ``time_limit_s - 1``, see the module notes).
        discomfort_dist_m: discomfort distance (m).
        success_reward, collision_penalty, discomfort_penalty_factor, gamma: CrowdNav's reward
            and its discount (``crowd_nav/test.py``: 0.9).
        phase: ``test`` (seed 1000 + i), ``val`` (0 + i) or ``train`` (2000 + i).
        radius_m: the robot's radius without a preset's (m).
    """

    type: Literal["crowd"]
    scene: Literal["circle_crossing", "square_crossing"] = "circle_crossing"
    env_config: str | None = None
    human_num: Annotated[int, Field(ge=0, le=200)] = 5
    human_policy: Literal["orca", "sfm"] = "orca"
    visible: bool = False
    human_radius_m: Positive = 0.3
    human_v_pref_mps: Positive = 1.0
    randomize_attributes: bool = False
    circle_radius_m: Positive = 4.0
    square_width_m: Positive = 10.0
    time_step_s: Positive = 0.25
    time_limit_s: Annotated[float, Field(gt=1, allow_inf_nan=False)] | None = 25.0
    discomfort_dist_m: NonNeg = 0.2
    success_reward: float = 1.0
    collision_penalty: float = -0.25
    discomfort_penalty_factor: float = 0.5
    gamma: Annotated[float, Field(gt=0, le=1)] = 0.9
    phase: Literal["test", "val", "train"] = "test"
    radius_m: Positive = 0.3
    robot: RobotSection = {"preset": "crowdnav"}


def read_env_config(path: Path, phase: str = "test") -> dict[str, Any]:
    """The entry keys a CrowdNav ``env.config`` sets.

    From its ``[env]``, ``[reward]``, ``[sim]``, ``[humans]`` and ``[robot]`` sections.

    Raises:
        ScenarioError: the file is missing or not a CrowdNav config.
    """
    if not path.is_file():
        raise ScenarioError("CrowdNav env.config not found", str(path))
    cp = configparser.RawConfigParser()
    try:
        cp.read(path)
        out: dict[str, Any] = {}
        get: dict[str, Any] = {"f": cp.getfloat, "i": cp.getint, "b": cp.getboolean,
                               "s": cp.get}
        table = [("env", "time_limit", "time_limit_s", "f"),
                 ("env", "time_step", "time_step_s", "f"),
                 ("env", "randomize_attributes", "randomize_attributes", "b"),
                 ("reward", "success_reward", "success_reward", "f"),
                 ("reward", "collision_penalty", "collision_penalty", "f"),
                 ("reward", "discomfort_dist", "discomfort_dist_m", "f"),
                 ("reward", "discomfort_penalty_factor", "discomfort_penalty_factor", "f"),
                 ("sim", "test_sim" if phase == "test" else "train_val_sim", "scene", "s"),
                 ("sim", "square_width", "square_width_m", "f"),
                 ("sim", "circle_radius", "circle_radius_m", "f"),
                 ("sim", "human_num", "human_num", "i"),
                 ("humans", "policy", "human_policy", "s"),
                 ("humans", "radius", "human_radius_m", "f"),
                 ("humans", "v_pref", "human_v_pref_mps", "f"),
                 ("robot", "visible", "visible", "b"), ("robot", "radius", "radius_m", "f")]
        for section, key, name, kind in table:
            if cp.has_option(section, key):
                out[name] = get[kind](section, key)
        if cp.has_option("robot", "v_pref"):
            out["_robot_v_pref"] = cp.getfloat("robot", "v_pref")
    except (configparser.Error, ValueError) as exc:
        raise ScenarioError(f"not a CrowdNav env.config: {str(exc).splitlines()[0]}",
                            str(path)) from None
    if not out:
        raise ScenarioError("not a CrowdNav env.config (no [env], [sim], [humans] or [robot] "
                            "settings)", str(path))
    return out


def crowdnav_case(case: int, spec: CrowdSourceSpec, robot_radius_m: float
                  ) -> list[tuple[tuple[float, float], tuple[float, float], float, float]]:
    """The people of CrowdNav's case ``case``: ``(start, goal, radius, v_pref)`` each.

    CrowdNav's draws, in its order (see the module notes).
    """
    rs = np.random.RandomState(PHASE_OFFSETS[spec.phase] + int(case))
    rr = spec.circle_radius_m
    disc = spec.discomfort_dist_m
    # (px, py, gx, gy, radius): the robot first, then each person placed
    agents: list[tuple[float, float, float, float, float]] = [
        (0.0, -rr, 0.0, rr, robot_radius_m)]
    people = []
    for _ in range(spec.human_num):
        v_pref, radius = spec.human_v_pref_mps, spec.human_radius_m
        if spec.randomize_attributes:
            v_pref = float(rs.uniform(0.5, 1.5))
            radius = float(rs.uniform(0.3, 0.5))
        if spec.scene == "circle_crossing":
            while True:
                angle = rs.random_sample() * np.pi * 2
                px_noise = (rs.random_sample() - 0.5) * v_pref
                py_noise = (rs.random_sample() - 0.5) * v_pref
                px = rr * np.cos(angle) + px_noise
                py = rr * np.sin(angle) + py_noise
                if not any(np.linalg.norm((px - a[0], py - a[1])) < radius + a[4] + disc or
                           np.linalg.norm((px - a[2], py - a[3])) < radius + a[4] + disc
                           for a in agents):
                    break
            gx, gy = -px, -py
        else:
            w = spec.square_width_m
            sign = -1 if rs.random_sample() > 0.5 else 1
            while True:
                px = rs.random_sample() * w * 0.5 * sign
                py = (rs.random_sample() - 0.5) * w
                if not any(np.linalg.norm((px - a[0], py - a[1])) < radius + a[4] + disc
                           for a in agents):
                    break
            while True:
                gx = rs.random_sample() * w * 0.5 * -sign
                gy = (rs.random_sample() - 0.5) * w
                if not any(np.linalg.norm((gx - a[2], gy - a[3])) < radius + a[4] + disc
                           for a in agents):
                    break
        agents.append((float(px), float(py), float(gx), float(gy), radius))
        people.append(((float(px), float(py)), (float(gx), float(gy)), radius, v_pref))
    return people


class CrowdScenario(SourceScenario):
    """One CrowdNav scene; ``setup(i)`` is its case ``i``."""

    def __init__(self, name: str, spec: CrowdSourceSpec, robot: Any, window: Any, sensor: Any
                 ) -> None:
        assert spec.time_limit_s is not None
        super().__init__(name, robot, window, sensor, spec.time_limit_s - 1.0)
        self.scene = spec
        """The source entry's settings of the scene (the scenario has no file: ``spec`` is
        None)."""
        self._grid: OccupancyGrid | None = None

    @property
    def grid(self) -> OccupancyGrid:
        """The open arena (no static obstacles)."""
        if self._grid is None:
            n = int(round(_ARENA_M / _ARENA_RES_M))
            self._grid = from_array(np.zeros((n, n), dtype=bool), _ARENA_RES_M,
                                    (-_ARENA_M / 2, -_ARENA_M / 2), source=self.name)
        return self._grid

    def setup(self, seed: int | None = None) -> SimSetup:
        """CrowdNav's case ``seed`` (0 when None)."""
        case = 0 if seed is None else int(seed)
        s = self.scene
        motion = OrcaMotion if s.human_policy == "orca" else SocialForceMotion
        people = tuple(
            DynamicObstacle("disc", radius, motion(start, goal, v_pref), f"human-{k}")
            for k, (start, goal, radius, v_pref) in enumerate(
                crowdnav_case(case, s, self.robot.radius_m)))
        settings = CrowdSettings(time_step_s=s.time_step_s, visible=s.visible,
                                 end_on_collision=True, discomfort_m=s.discomfort_dist_m,
                                 reward=(s.success_reward, s.collision_penalty,
                                         s.discomfort_penalty_factor, s.gamma))
        world = World(self.grid, self.grid, people, settings)
        rr = s.circle_radius_m
        return SimSetup(world, self.robot, self.window, self.sensor, (0.0, -rr, math.pi / 2),
                        (0.0, rr), self.time_limit_s, self.name, case)


@register_source("crowd")
class CrowdSource:
    """CrowdNav's scenes (``type: crowd``; ``crowd:SCENE``); the world id is the scene's name."""

    kind = "crowd"
    spec_model = CrowdSourceSpec
    reference_forms: tuple[str, ...] = ()  # (named as crowd:TARGET)

    @classmethod
    def reference(cls, target: str, text: str, base_dir: Path) -> dict[str, Any]:
        """The entry of ``crowd:SCENE`` (``circle_crossing`` when empty)."""
        if target and target not in SCENES:
            raise ScenarioError(f"unknown crowd scene '{target}' (known: {', '.join(SCENES)})",
                                text)
        return {"scene": target} if target else {}

    def __init__(self, spec: CrowdSourceSpec, base_dir: Path,
                 default_time_limit_s: float | None = None) -> None:
        if spec.env_config is not None:
            spec = _with_env_config(spec, _resolve(base_dir, spec.env_config))
        self.spec = spec
        self.label = spec.name or spec.type

    def worlds(self) -> list[str]:
        """The one scene: ``SCENE-N`` with N people (``-visible`` when they see the robot)."""
        s = self.spec
        return [f"{s.scene}-{s.human_num}" + ("-visible" if s.visible else "")]

    def scenario(self, world: str) -> ScenarioLike:
        """The scene (its setups are CrowdNav's cases)."""
        s = self.spec
        robot, window, sensor = _configs(s, self.label)
        if "goal_tolerance_m" not in s.window:  # CrowdNav: the goal within the robot's radius
            window = dataclasses.replace(window, goal_tolerance_m=robot.radius_m)
        if "range_m" not in s.sensor:  # CrowdNav's robot knows every person's coordinates
            sensor = SensorConfig(range_m=_ARENA_M * 2)
        return CrowdScenario(world, s, robot, window, sensor)


def _with_env_config(spec: CrowdSourceSpec, path: Path) -> CrowdSourceSpec:
    """``spec`` over the settings of a CrowdNav ``env.config`` (the entry's keys win)."""
    values = read_env_config(path, spec.phase)
    v_pref = values.pop("_robot_v_pref", None)
    data = {k: v for k, v in values.items() if k not in spec.model_fields_set}
    data.update(spec.model_dump(include=spec.model_fields_set))
    if v_pref is not None and "v_max_mps" not in data.get("robot", {}):
        data["robot"] = {**data.get("robot", {"preset": "crowdnav"}), "v_max_mps": v_pref}
    data["env_config"] = None
    out = parse_source(data, str(path))
    assert isinstance(out, CrowdSourceSpec)
    return out

