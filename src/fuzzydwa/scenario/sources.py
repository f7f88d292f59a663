"""Scenario sources: where a campaign's worlds come from, and ``kind:PATH`` scenario references.

A *source* (built from one ``sources`` entry of a campaign, see :mod:`fuzzydwa.bench.spec`)
lists its worlds and builds a scenario per world. Every scenario it builds has the interface of
:class:`fuzzydwa.scenario.build.Scenario` (``name``, ``robot``, ``window``, ``setup(seed)``,
``planner(name, overrides)``) plus ``extra_metrics(metrics)`` (the BARN score, for example).

Kinds (the registry :data:`SOURCE_KINDS`; a duplicate name is refused):

============  =============================  ==================================================
kind          world                          what the seed changes
============  =============================  ==================================================
scenario      a bundled name or YAML path    the scenario's own randomisation
random        a world number (map layout)    start, goal and moving obstacles
barn          ``world_NNN``                  the added moving obstacles (if any)
ros           a ROS map YAML path            start, goal and moving obstacles
movingai      a Moving AI ``.map`` path      start, goal and moving obstacles
crowd         a CrowdNav scene               CrowdNav's test case (its people)
============  =============================  ==================================================

References: ``load_scenario`` hands a reference with a registered prefix to
:func:`load_reference`: ``barn:DIR/world_NNN.npy``, ``ros:MAP.yaml``, ``movingai:MAP.map`` or
``random:N`` (world number N), each optionally followed by ``?key=value&key=value`` with the
keys of that kind's campaign entry (a comma makes a list: ``size_m=10,10``).
"""

from __future__ import annotations

import copy
import dataclasses
import math
import typing
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from fuzzydwa.config import RobotConfig, SensorConfig, WindowConfig, preset_window
from fuzzydwa.errors import MapError, ScenarioError
from fuzzydwa.names import stable_hash
from fuzzydwa.planning.core.base import Planner
from fuzzydwa.planning.presets.factory import make_planner
from fuzzydwa.scenario import barn as barn_data
from fuzzydwa.scenario.build import (
    REFERENCES,
    ScenarioBase,
    ScenarioLike,
    ScenarioView,
    is_reference,
    make_config,
    make_robot,
    with_realism,
)
from fuzzydwa.scenario.generator import (
    crossing_obstacles,
    free_components,
    generate_static,
    sample_start_goal,
)
from fuzzydwa.scenario.kinds import (
    SOURCE_KINDS,
    BarnSourceSpec,
    DynamicFields,
    MapSourceSpec,
    RandomSourceSpec,
    ScenarioSourceSpec,
    parse_source,
    source_model,
)
from fuzzydwa.scenario.selection import expand_selection
from fuzzydwa.sim.simulator import SimSetup
from fuzzydwa.world.grid import OccupancyGrid, load_map
from fuzzydwa.world.obstacles import DynamicObstacle
from fuzzydwa.world.world import World

__all__ = [
    "ScenarioLike",
    "Source",
    "SourceScenario",
    "GridScenario",
    "BarnScenario",
    "SOURCE_KINDS",
    "reference_forms",
    "register_source",
    "build_source",
    "source_from_data",
    "is_reference",
    "load_reference",
    "DEFAULT_PLANNER",
]


class Source(Protocol):
    """One ``sources`` entry of a campaign, ready to list and build worlds."""

    kind: str
    label: str
    reference_forms: tuple[str, ...]
    """How a source of the kind is referenced (``barn:DIR/world_NNN.npy``, ...; empty: as
    ``KIND:TARGET``)."""

    def worlds(self) -> list[str]:
        """World identifiers, in order (files are checked here)."""

    def scenario(self, world: str) -> ScenarioLike:
        """The scenario of one world."""


DEFAULT_PLANNER = "fuzzy-dwa"
"""The planner a source scenario builds when none is named."""


class SourceScenario(ScenarioBase):
    """Base of the scenarios sources build: configs, planners and the extra-metrics hook.

    Args:
        name: scenario name for records.
        robot, window, sensor: configs.
        time_limit_s: simulated time limit (s).
    """

    def __init__(self, name: str, robot: RobotConfig, window: WindowConfig,
                 sensor: SensorConfig, time_limit_s: float) -> None:
        self._name = name
        self._robot = robot
        self._window = window
        self.sensor = sensor
        self.time_limit_s = float(time_limit_s)

    @property
    def name(self) -> str:
        """The scenario's name."""
        return self._name

    @property
    def robot(self) -> RobotConfig:
        """Robot config."""
        return self._robot

    @property
    def window(self) -> WindowConfig:
        """Window config."""
        return self._window

    def setup(self, seed: int | None = None) -> SimSetup:
        """A simulation setup for ``seed`` (0 when None)."""
        raise NotImplementedError

    def planner(self, name: str | None = None, overrides: dict[str, Any] | None = None
                ) -> Planner:
        """The planner ``name`` (default: :data:`DEFAULT_PLANNER`) with ``overrides``.

        The planner runs inside the recovery layer and the compensation layer with their
        default settings unless ``overrides`` has a ``recovery`` or ``compensation`` entry of
        its own (``{"enabled": False}`` or ``False``: without it; a campaign's ``recovery``
        key arrives this way).
        """
        params: dict[str, Any] = {"recovery": {}, "compensation": {}, **(overrides or {})}
        return make_planner(name or DEFAULT_PLANNER, self.robot, self.window, params)

    def with_robot(self, robot: RobotConfig) -> SourceScenario:
        """A copy of this scenario with ``robot`` (setups and planners alike)."""
        out = copy.copy(self)
        out._robot = robot
        extra = preset_window(robot)
        if extra:  # a preset brings its window along (config.PRESET_WINDOWS)
            out._window = dataclasses.replace(self._window, **extra)  # type: ignore[arg-type]
        out._forget_robot()
        return out

    def _forget_robot(self) -> None:
        """Drop what was cached for the old robot (subclasses that cache such things)."""

    def _dynamic(self, dyn: DynamicFields, rng: np.random.Generator, start: tuple[float, float],
                 goal: tuple[float, float], grid: OccupancyGrid | None = None, **kwargs: Any
                 ) -> tuple[DynamicObstacle, ...]:
        if dyn.dynamic == 0:
            return ()
        return crossing_obstacles(
            rng, start, goal, dyn.dynamic, speed_mps=dyn.dynamic_speed_mps,
            size_m=dyn.dynamic_size_m, shape=dyn.dynamic_shape, motions=dyn.dynamic_motions,
            robot_speed_mps=self.robot.v_max_mps,
            keep_clear_m=self.robot.radius_m + 0.5, grid=grid, **kwargs)


class GridScenario(SourceScenario):
    """A static map (built on first use) with a seeded start-goal pair and moving obstacles.

    Args:
        name: scenario name.
        build: returns ``(known, true)`` grids.
        robot, window, sensor, time_limit_s: as in :class:`SourceScenario`.
        dynamic: moving obstacles to add.
        min_separation_m, max_separation_m: start-goal distance bounds (m).
        salt: integers mixed into the seed so that two worlds with one seed differ.
    """

    def __init__(self, name: str, build: Callable[[], tuple[OccupancyGrid, OccupancyGrid]],
                 robot: RobotConfig, window: WindowConfig, sensor: SensorConfig,
                 time_limit_s: float, dynamic: DynamicFields, *, min_separation_m: float,
                 max_separation_m: float | None, salt: tuple[int, ...] = ()) -> None:
        super().__init__(name, robot, window, sensor, time_limit_s)
        self._build = build
        self._dyn = dynamic
        self.min_separation_m = min_separation_m
        self.max_separation_m = max_separation_m
        self._salt = salt
        self._grids: tuple[OccupancyGrid, OccupancyGrid] | None = None
        self._labels: NDArray[np.int32] | None = None

    def _forget_robot(self) -> None:
        self._labels = None  # the free components depend on the robot radius

    @property
    def grids(self) -> tuple[OccupancyGrid, OccupancyGrid]:
        """``(known, true)`` static maps."""
        if self._grids is None:
            self._grids = self._build()
        return self._grids

    def setup(self, seed: int | None = None) -> SimSetup:
        """Start, goal (facing it) and moving obstacles drawn from ``seed``.

        Raises:
            ScenarioError: no start-goal pair fits the map.
        """
        seed = 0 if seed is None else int(seed)
        known, true = self.grids
        if self._labels is None:
            self._labels, _ = free_components(true, self.robot.radius_m)
        rng = np.random.default_rng([*self._salt, seed])
        start, goal = sample_start_goal(true, self.robot.radius_m, rng,
                                        min_separation_m=self.min_separation_m,
                                        max_separation_m=self.max_separation_m,
                                        labels=self._labels)
        heading = math.atan2(goal[1] - start[1], goal[0] - start[0])
        dyn = self._dynamic(self._dyn, rng, start, goal, true)
        world = World(known, true, dyn)
        return SimSetup(world, self.robot, self.window, self.sensor, (*start, heading), goal,
                        self.time_limit_s, self.name, seed)


class BarnScenario(SourceScenario):
    """A BARN world: fixed start and goal, BARN success rule, optional moving obstacles.

    Args:
        world: the loaded BARN world.
        robot, window, sensor, time_limit_s: as in :class:`SourceScenario`.
        dynamic: moving obstacles added per seed (crossing the field along x).
        map_known: whether the robot knows the field at the start.
    """

    def __init__(self, world: barn_data.BarnWorld, robot: RobotConfig, window: WindowConfig,
                 sensor: SensorConfig, time_limit_s: float, dynamic: DynamicFields, *,
                 map_known: bool = True) -> None:
        name = f"barn-{world.number:03d}" + ("-mirrored" if world.mirrored else "")
        super().__init__(name, robot, window, sensor, time_limit_s)
        self.barn = world
        self._dyn = dynamic
        self.map_known = map_known
        self._grid: OccupancyGrid | None = None

    @property
    def grid(self) -> OccupancyGrid:
        """The embedded field."""
        if self._grid is None:
            self._grid = self.barn.grid()
        return self._grid

    def setup(self, seed: int | None = None) -> SimSetup:
        """The BARN start and goal; moving obstacles (if any) drawn from ``seed``."""
        seed = 0 if seed is None else int(seed)
        true = self.grid
        if self.map_known:
            known = true
        else:
            occ = np.zeros(true.shape, dtype=bool)
            occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
            known = true.with_occupied(occ)
        rng = np.random.default_rng([self.barn.number, seed])
        start = barn_data.BARN_START_POSE
        goal = barn_data.BARN_GOAL_XY
        ox, oy = barn_data.BARN_FIELD_ORIGIN_XY
        rows, cols = self.barn.field.shape
        y0, y1 = oy, oy + cols * barn_data.BARN_CELL_M
        span = goal[1] - start[1]
        half_width = rows * barn_data.BARN_CELL_M / 2 - 2 * barn_data.BARN_CELL_M
        dyn = self._dynamic(self._dyn, rng, (start[0], start[1]), goal,
                            fraction=((y0 - start[1]) / span, (y1 - start[1]) / span),
                            half_span_m=(0.5 * half_width, half_width), axis_xy=(1.0, 0.0),
                            angle_jitter_deg=0.0, grid=true)
        return SimSetup(World(known, true, dyn), self.robot, self.window, self.sensor, start,
                        goal, self.time_limit_s, self.name, seed)

    def extra_metrics(self, metrics: Mapping[str, Any]) -> dict[str, float | None]:
        """``barn_score`` and ``barn_t_opt_s`` of a finished run."""
        t_opt = self.barn.t_opt_s
        score = barn_data.barn_score(bool(metrics.get("success")),
                                     float(metrics.get("time_s", math.nan)), t_opt)
        return {"barn_score": score, "barn_t_opt_s": t_opt}


class _TimeLimited(ScenarioView):
    """A scenario whose setups get another time limit (planners: the inner scenario's).

    The inner scenario (a file or a bundled one) adds its ``recovery`` settings (on by default)
    under a planner's overrides.
    """

    def __init__(self, inner: ScenarioLike, time_limit_s: float) -> None:
        super().__init__(inner)
        self.time_limit_s = time_limit_s

    def setup(self, seed: int | None = None) -> SimSetup:
        """The inner setup with this time limit."""
        return dataclasses.replace(self.inner.setup(seed), time_limit_s=self.time_limit_s)


# ---------------------------------------------------------------------------------------------
# Sources
# ---------------------------------------------------------------------------------------------

SourceBuilder = Callable[[Any, Path, float | None], Source]


def register_source(*kinds: str) -> Callable[[type[Any]], type[Any]]:
    """Register a source class under ``kinds`` (:data:`SOURCE_KINDS`); duplicates are refused.

    Each kind is also a reference prefix (``kind:TARGET``,
    :data:`fuzzydwa.scenario.build.REFERENCES`).
    """

    def deco(cls: type[Any]) -> type[Any]:
        for kind in kinds:
            SOURCE_KINDS.add(kind, cls)
            REFERENCES.add(kind, _reference)
        return cls

    return deco


def reference_forms() -> list[str]:
    """How each registered source kind is referenced (``barn:DIR/world_NNN.npy``, ...).

    From each source class's ``reference_forms`` (a kind without any is named as
    ``KIND:TARGET``), for help texts.
    """
    out: list[str] = []
    for kind in SOURCE_KINDS.names():
        forms = SOURCE_KINDS.get(kind).reference_forms
        out += [f for f in forms if f.startswith(f"{kind}:")] or [f"{kind}:TARGET"]
    return out


def _reference(text: str) -> ScenarioLike:
    """The loader of every registered prefix (:func:`load_reference`, defined below)."""
    return load_reference(text)


def _resolve(base_dir: Path, text: str) -> Path:
    p = Path(text).expanduser()
    return p if p.is_absolute() else base_dir / p


def _configs(spec: Any, where: str, **window_defaults: Any
             ) -> tuple[RobotConfig, WindowConfig, SensorConfig]:
    # The entry's own radius_m (default or set) applies to a robot without preset; with a
    # preset only when the entry sets it; robot.radius_m wins over both.
    base = {"radius_m": spec.radius_m} \
        if "preset" not in spec.robot or "radius_m" in spec.model_fields_set else {}
    robot = make_robot(spec.robot, f"{where}: robot", base=base)
    # A preset's window (config.PRESET_WINDOWS) sits under the entry's own window keys.
    window_defaults.update(preset_window(spec.robot.get("preset")))
    window = make_config(WindowConfig, {**window_defaults, **spec.window}, f"{where}: window")
    sensor = make_config(SensorConfig, dict(spec.sensor), f"{where}: sensor")
    return robot, window, sensor


@register_source("scenario")
class ScenarioFileSource:
    """Bundled scenarios and scenario files (``type: scenario``; ``scenario:NAME_OR_PATH``)."""

    kind = "scenario"
    spec_model = ScenarioSourceSpec
    reference_forms = ("scenario:NAME_OR_FILE",)

    @classmethod
    def reference(cls, target: str, text: str, base_dir: Path) -> dict[str, Any]:
        """The entry of ``scenario:NAME_OR_PATH``."""
        if not target:
            raise ScenarioError("expected scenario:NAME or scenario:FILE.yaml", text)
        return {"refs": [target]}

    def __init__(self, spec: ScenarioSourceSpec, base_dir: Path,
                 default_time_limit_s: float | None = None) -> None:
        self.spec = spec
        self.label = spec.name or spec.type
        self.base_dir = base_dir
        self.time_limit_s = spec.time_limit_s or default_time_limit_s

    def _ref(self, world: str) -> str:
        p = _resolve(self.base_dir, world)
        return str(p) if (p.suffix.lower() in (".yaml", ".yml") or p.exists()) else world

    def worlds(self) -> list[str]:
        """The references; each is loaded once here so a missing one fails early."""
        from fuzzydwa.scenario.build import load_scenario

        for ref in self.spec.refs:
            load_scenario(self._ref(ref))
        return list(dict.fromkeys(self.spec.refs))

    def scenario(self, world: str) -> ScenarioLike:
        """The scenario named or stored at ``world``."""
        from fuzzydwa.scenario.build import load_scenario

        sc = load_scenario(self._ref(world))
        return _TimeLimited(sc, self.time_limit_s) if self.time_limit_s else sc


@register_source("random")
class RandomSource:
    """Generated worlds (``type: random``; ``random:N``); world ids are ``random-NNN``."""

    kind = "random"
    spec_model = RandomSourceSpec
    reference_forms = ("random:N",)

    @classmethod
    def reference(cls, target: str, text: str, base_dir: Path) -> dict[str, Any]:
        """The entry of ``random:N`` (world number N, 0 when empty)."""
        try:
            return {"worlds": [int(target or 0)]}
        except ValueError:
            raise ScenarioError("expected random:N (a world number)", text) from None

    def __init__(self, spec: RandomSourceSpec, base_dir: Path,
                 default_time_limit_s: float | None = None) -> None:
        self.spec = spec
        self.label = spec.name or spec.type
        self.time_limit_s = spec.time_limit_s or default_time_limit_s or 120.0

    def worlds(self) -> list[str]:
        """``random-NNN`` for each selected world number."""
        numbers = expand_selection(self.spec.worlds, "worlds")
        assert numbers is not None
        return [f"random-{n:03d}" for n in numbers]

    def scenario(self, world: str) -> ScenarioLike:
        """The generated world ``random-NNN``."""
        try:
            number = int(world.rsplit("-", 1)[-1])
        except ValueError:
            raise ScenarioError(f"not a random world id: '{world}'", self.label) from None
        s = self.spec
        robot, window, sensor = _configs(s, self.label)

        def build() -> tuple[OccupancyGrid, OccupancyGrid]:
            rng = np.random.default_rng([s.seed, number])
            layout = generate_static(rng, size_m=s.size_m, resolution_m=s.resolution_m,
                                     density=s.density, obstacle_size_m=s.obstacle_size_m,
                                     unknown_fraction=s.unknown_fraction, source=world)
            return layout.known, layout.true

        return GridScenario(world, build, robot, window, sensor, self.time_limit_s, s,
                            min_separation_m=s.min_separation_m,
                            max_separation_m=s.max_separation_m, salt=(s.seed, number))


@register_source("barn")
class BarnSource:
    """BARN worlds (``type: barn``; ``barn:DIR/world_NNN.npy``); world ids are ``world_NNN``."""

    kind = "barn"
    spec_model = BarnSourceSpec
    reference_forms = ("barn:DIR/world_NNN.npy",)

    @classmethod
    def reference(cls, target: str, text: str, base_dir: Path) -> dict[str, Any]:
        """The entry of ``barn:DIR/world_NNN.npy``.

        Raises:
            ScenarioError: not a BARN world file name.
            MapError: the file is missing.
        """
        p = Path(target)
        try:
            number = int(p.name.removeprefix("world_").removesuffix(".npy"))
        except ValueError:
            raise ScenarioError("expected barn:DIR/world_NNN.npy", text) from None
        if not p.name.startswith("world_") or p.suffix != ".npy":
            raise ScenarioError("expected barn:DIR/world_NNN.npy", text)
        if not _resolve(base_dir, target).is_file():
            raise MapError("BARN world file not found", target)
        return {"dir": str(p.parent), "worlds": [number]}

    def __init__(self, spec: BarnSourceSpec, base_dir: Path,
                 default_time_limit_s: float | None = None) -> None:
        self.spec = spec
        self.label = spec.name or spec.type
        self.dir = _resolve(base_dir, spec.dir)
        self.time_limit_s = spec.time_limit_s or default_time_limit_s or \
            barn_data.BARN_TIME_LIMIT_S

    def worlds(self) -> list[str]:
        """``world_NNN`` of each selected world; every world and path file is checked.

        Raises:
            MapError: the folder, a world file or a path file is missing.
        """
        numbers = expand_selection(self.spec.worlds, "worlds", allow_all=True)
        if numbers is None:
            numbers = barn_data.barn_numbers(self.dir)
        elif not self.dir.is_dir():
            raise MapError("BARN folder not found", str(self.dir))
        for n in numbers:
            for f in barn_data.barn_files(self.dir, n):
                if not f.is_file():
                    raise MapError(f"BARN world {n}: file not found", str(f))
        return [f"world_{n:03d}" for n in numbers]

    def scenario(self, world: str) -> ScenarioLike:
        """The BARN world ``world_NNN``."""
        try:
            number = int(world.removeprefix("world_"))
        except ValueError:
            raise ScenarioError(f"not a BARN world id: '{world}'", self.label) from None
        s = self.spec
        robot, window, sensor = _configs(s, self.label, goal_tolerance_m=s.goal_tolerance_m)
        barn_world = barn_data.load_barn_world(self.dir, number)
        if s.mirror:
            barn_world = barn_world.mirror()
        return BarnScenario(barn_world, robot, window, sensor, self.time_limit_s, s,
                            map_known=s.map_known)


@register_source("ros", "movingai")
class MapFileSource:
    """ROS map_server maps and Moving AI maps as worlds (``type: ros`` / ``movingai``).

    References: ``ros:MAP.yaml``, ``movingai:MAP.map``.
    """

    spec_model = MapSourceSpec
    reference_forms = ("ros:MAP.yaml", "movingai:MAP.map")

    @classmethod
    def reference(cls, target: str, text: str, base_dir: Path) -> dict[str, Any]:
        """The entry of ``ros:MAP.yaml`` or ``movingai:MAP.map``."""
        if not target:
            raise ScenarioError(f"expected {text.partition(':')[0]}:PATH", text)
        return {"maps": [target]}

    def __init__(self, spec: MapSourceSpec, base_dir: Path,
                 default_time_limit_s: float | None = None) -> None:
        self.spec = spec
        self.kind: str = spec.type
        self.label = spec.name or spec.type
        self.base_dir = base_dir
        self.time_limit_s = spec.time_limit_s or default_time_limit_s or 120.0

    def worlds(self) -> list[str]:
        """The map paths as written; each must exist.

        Raises:
            MapError: a map file is missing.
        """
        for m in self.spec.maps:
            if not _resolve(self.base_dir, m).is_file():
                raise MapError("map file not found", str(_resolve(self.base_dir, m)))
        return list(dict.fromkeys(self.spec.maps))

    def scenario(self, world: str) -> ScenarioLike:
        """The map ``world`` with seeded start-goal pairs."""
        s = self.spec
        path = _resolve(self.base_dir, world)
        robot, window, sensor = _configs(s, self.label)

        def build() -> tuple[OccupancyGrid, OccupancyGrid]:
            grid = load_map(path)
            return grid, grid

        return GridScenario(Path(world).stem, build, robot, window, sensor, self.time_limit_s,
                            s, min_separation_m=s.min_separation_m,
                            max_separation_m=s.max_separation_m,
                            salt=(int(stable_hash(world), 16),))


def build_source(spec: Any, base_dir: Path, default_time_limit_s: float | None = None
                 ) -> Source:
    """The source for a validated ``sources`` entry.

    Args:
        spec: one of the source models of :mod:`fuzzydwa.bench.spec`.
        base_dir: directory relative paths are resolved against.
        default_time_limit_s: the campaign's time limit, used where the entry sets none.
    """
    source: Source = SOURCE_KINDS.get(spec.type, "sources")(spec, base_dir,
                                                            default_time_limit_s)
    return source


def source_from_data(data: Mapping[str, Any], base_dir: Path,
                     default_time_limit_s: float | None = None) -> Source:
    """The source of an entry given as plain data (a task's ``source_spec``)."""
    return build_source(parse_source(dict(data), "sources"), base_dir, default_time_limit_s)


# ---------------------------------------------------------------------------------------------
# References
# ---------------------------------------------------------------------------------------------

def _options(query: str, where: str, model: type[Any]) -> dict[str, Any]:
    """``key=value&...`` as entry data: a comma makes a list, as does a list key's one value."""
    out: dict[str, Any] = {}
    for part in filter(None, query.split("&")):
        key, sep, value = part.partition("=")
        if not sep or not key:
            raise ScenarioError(f"expected key=value, got '{part}'", where)
        field = model.model_fields.get(key)
        is_list = field is not None and typing.get_origin(field.annotation) is list
        out[key] = value.split(",") if "," in value or is_list else value
    return out


def load_reference(text: str, base_dir: Path | None = None) -> ScenarioLike:
    """The scenario of a reference ``kind:TARGET[?key=value&...]``, for every source kind.

    Args:
        text: ``barn:DIR/world_NNN.npy``, ``ros:MAP.yaml``, ``movingai:MAP.map``,
            ``random:N`` or ``scenario:NAME_OR_PATH`` (any kind of :data:`SOURCE_KINDS`), with
            options: the keys of that kind's campaign entry (a comma makes a list). The
            entry's ``seeds`` become the scenario's ``default_seeds`` (what ``compare`` runs
            when it is given no seeds).
        base_dir: directory relative paths are resolved against (the current one when None).

    Raises:
        ScenarioError: an unknown kind, a malformed reference or bad options.
        MapError: a missing world or map file.
    """
    kind, sep, rest = str(text).partition(":")
    if not sep or kind not in SOURCE_KINDS:
        raise ScenarioError(f"not a source reference (use one of: "
                            f"{', '.join(k + ':' for k in SOURCE_KINDS.names())})", text)
    base = base_dir or Path.cwd()
    cls = SOURCE_KINDS.get(kind)
    target, _, query = rest.partition("?")
    data: dict[str, Any] = {"type": kind, **_options(query, text, source_model(kind)),
                            **cls.reference(target, text, base)}
    spec = parse_source(data, text)
    source = build_source(spec, base)
    sc = source.scenario(source.worlds()[0])
    if spec.realism is not None:
        sc = with_realism(sc, spec.realism)
    if spec.seeds is not None:
        seeds = expand_selection(spec.seeds, "seeds")
        sc = _WithSeeds(sc, tuple(seeds or ()))
    return sc


class _WithSeeds(ScenarioView):
    """A scenario with the seeds its reference names (``?seeds=0-9``) as ``default_seeds``."""

    def __init__(self, inner: ScenarioLike, seeds: tuple[int, ...]) -> None:
        super().__init__(inner)
        self.default_seeds = seeds
