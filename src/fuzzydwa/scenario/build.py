"""From a validated scenario spec to a runnable simulation setup and planner."""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Protocol, TypeVar

import numpy as np
import yaml

from fuzzydwa.config import RobotConfig, SensorConfig, WindowConfig, preset_window, robot_preset
from fuzzydwa.errors import ConfigError, FuzzyDWAError, MapError, ScenarioError
from fuzzydwa.fields import field_problem
from fuzzydwa.planning.core.base import Planner
from fuzzydwa.planning.presets.factory import make_planner
from fuzzydwa.registry import Registry, suggest
from fuzzydwa.scenario.schema import (
    DynamicSpec,
    ScenarioSpec,
    ShapeSpec,
    line_of,
    load_scenario_file,
    read_scenario_file,
)
from fuzzydwa.sim.realism import RealismConfig, realism_config
from fuzzydwa.sim.simulator import SimSetup
from fuzzydwa.world.grid import OccupancyGrid, check_map_cells, load_map
from fuzzydwa.world.obstacles import (
    MOTIONS,
    Disc,
    DynamicObstacle,
    Rect,
    StaticShape,
    rasterise,
)
from fuzzydwa.world.world import World

__all__ = ["Scenario", "ScenarioLike", "ScenarioBase", "scenario_hooks", "ScenarioView",
           "load_scenario", "bundled_scenarios", "make_config", "make_robot", "with_robot",
           "with_realism", "RealismView"]

_BUNDLED = "fuzzydwa.scenario.bundled"


def make_config(cls: type[Any], values: dict[str, Any], section: str,
                where: Callable[..., str] = lambda *loc: "scenario") -> Any:
    """Build a config dataclass from a scenario section.

    Every key and value is checked first (:func:`fuzzydwa.fields.field_problem`): an unknown
    key gets a suggestion, a value of another type than its field declares (``radius_m:
    big``, a list for a number, a number for a list) is refused in one line naming the key.

    Args:
        cls: the config dataclass.
        values: the section's mapping.
        section: the section's name (``robot``, ``window``, ...), for messages.
        where: maps a key path to a ``file:line`` location.
    """
    _check_fields(cls, values, section, where)
    try:
        return cls(**values)
    except ConfigError as exc:
        loc = (section, exc.field) if exc.field and exc.field in values else (section,)
        raise ScenarioError(f"{section}: {exc.message}", where(*loc)) from None
    except (TypeError, ValueError) as exc:
        raise ScenarioError(f"{section}: {exc}", where(section)) from None


def make_robot(values: Mapping[str, Any], section: str = "robot",
               where: Callable[..., str] = lambda *loc: "scenario", *,
               base: Mapping[str, Any] | None = None) -> RobotConfig:
    """Build the robot of a ``robot`` section: a preset, then ``base``, then the section's keys.

    Args:
        values: the section's mapping (see :func:`fuzzydwa.scenario.schema.robot_section`); its
            ``preset`` names a :data:`fuzzydwa.config.ROBOT_PRESETS` entry (default: the
            :class:`RobotConfig` defaults), its other keys override the preset's fields.
        section: the section's name, for messages.
        where: maps a key path to a ``file:line`` location.
        base: fields applied over the preset and under the section's keys (a campaign source's
            own ``radius_m``, for example).

    Raises:
        ScenarioError: an unknown preset or key (with a suggestion) or an invalid value.
    """
    _check_fields(RobotConfig, values, section, where, extra=("preset",))
    fields = {k: v for k, v in values.items() if k != "preset"}
    merged: dict[str, Any] = {}
    if "preset" in values:
        try:
            merged.update(dataclasses.asdict(robot_preset(values["preset"])))
        except ConfigError as exc:
            raise ScenarioError(f"{section}: {exc.message}", where(section, "preset")) from None
    merged.update(base or {})
    merged.update(fields)
    robot: RobotConfig = make_config(RobotConfig, merged, section, where)
    return robot


def _check_fields(cls: type[Any], values: Mapping[str, Any], section: str,
                  where: Callable[..., str], extra: tuple[str, ...] = ()) -> None:
    problem = field_problem(cls, values, extra=extra)
    if problem is not None:
        raise ScenarioError(f"{section}: {problem.message}", where(section, problem.key))


class ScenarioLike(Protocol):
    """What a runnable scenario offers (the interface of ``Scenario``).

    Required: ``name``, ``robot``, ``window``, :meth:`setup`, :meth:`planner`. The optional
    members (``default_seeds``, ``spec``, ``base_dir``, ``extra_metrics``, ``with_robot``) have
    their defaults in :class:`ScenarioBase`; callers reach them through :func:`scenario_hooks`.
    """

    @property
    def name(self) -> str:
        """Scenario name."""

    @property
    def robot(self) -> RobotConfig:
        """Robot config."""

    @property
    def window(self) -> WindowConfig:
        """Window config."""

    def setup(self, seed: int | None = None) -> SimSetup:
        """A simulation setup for ``seed``."""

    def planner(self, name: str | None = None, overrides: dict[str, Any] | None = None
                ) -> Planner:
        """A planner for this scenario."""


class ScenarioBase:
    """The optional members of a scenario (:class:`ScenarioLike`), with their defaults."""

    default_seeds: tuple[int, ...] | None = None
    """The seeds the scenario's reference names (``?seeds=0-9``), run when none are given
    (default: None, the caller's own count)."""

    spec: ScenarioSpec | None = None
    """The scenario file the scenario is built from (a :class:`Scenario`'s; default: None, a
    scenario a source builds from a world or a map, with no file)."""

    base_dir: Path | None = None
    """The directory the file's relative paths are resolved against (default: None)."""

    def extra_metrics(self, metrics: Mapping[str, Any]) -> dict[str, float | None]:
        """Source-specific metrics of a finished run, from its metrics (default: none)."""
        return {}

    def with_robot(self, robot: RobotConfig) -> ScenarioBase:
        """This scenario with another robot (default: refused, see :func:`with_robot`).

        Raises:
            ScenarioError: the scenario cannot change its robot.
        """
        raise ScenarioError(f"cannot change the robot of {type(self).__name__} (it does not "
                            f"implement with_robot)", str(getattr(self, "name", "?")))


_SCENARIO_DEFAULTS = ScenarioBase()


def scenario_hooks(scenario: object) -> ScenarioBase:
    """``scenario``'s optional members: the scenario itself, or :class:`ScenarioBase`'s defaults.

    The one place a scenario that does not derive from :class:`ScenarioBase` (a user's, with
    only the required members) gets the defaults.
    """
    return scenario if isinstance(scenario, ScenarioBase) else _SCENARIO_DEFAULTS


def _shape(s: ShapeSpec) -> StaticShape:
    if s.rect is not None:
        return Rect(*s.rect)
    assert s.disc is not None
    return Disc(*s.disc)


def _dynamic(d: DynamicSpec, i: int, phase_shift: float) -> DynamicObstacle:
    params = {k: v for k, v in d.motion.items() if k != "type"}
    motion = MOTIONS.build(d.motion["type"], params).shifted(phase_shift)
    return DynamicObstacle(d.shape, d.size_m, motion, d.name or f"dynamic-{i}")


_GRID_CACHE_CELLS = 4_000_000
"""Grids of at most this many cells are shared between setups (8 of them at most)."""


def _shared_grid(base: OccupancyGrid, occupied: np.ndarray) -> OccupancyGrid:
    """``base.with_occupied(occupied)``, the same object for the same cells every time.

    Every seed of a scenario has the same known and true maps; sharing the grid shares its
    distance field (an exact EDT of the whole map, the costliest part of a setup), which is
    immutable like the grid.
    """
    if occupied.size > _GRID_CACHE_CELLS:
        return base.with_occupied(occupied)
    occ = np.ascontiguousarray(occupied, dtype=bool)
    return _grid_of(base.source, base.resolution_m, tuple(base.origin_xy_m), occ.shape,
                    occ.tobytes())


@functools.lru_cache(maxsize=8)
def _grid_of(source: str, resolution_m: float, origin_xy_m: tuple[float, float],
             shape: tuple[int, ...], cells: bytes) -> OccupancyGrid:
    """The grid of these cells: a pure memo (the grid and its distance field are immutable)."""
    occupied = np.frombuffer(cells, dtype=bool).reshape(shape)
    return OccupancyGrid(occupied, resolution_m, (origin_xy_m[0], origin_xy_m[1]), source)


@dataclass(frozen=True)
class Scenario(ScenarioBase):
    """A validated scenario, ready to build setups (one per seed) and planners.

    Attributes:
        spec: the parsed file.
        source: file path or bundled name, for messages.
        base_dir: directory that relative map paths (and fuzzy-dwa ``controller`` files in
            ``planner_params``) are resolved against.
    """

    spec: ScenarioSpec = field()  # (a field without default: ScenarioBase's None is no default)
    source: str
    base_dir: Path | None = None
    root: yaml.Node | None = field(default=None, repr=False, compare=False)

    def where(self, *loc: str | int) -> str:
        """``source:line`` of the YAML key at ``loc`` (``source`` when unknown)."""
        line = line_of(self.root, loc) if self.root is not None else None
        return f"{self.source}:{line}" if line else self.source

    @property
    def name(self) -> str:
        """The scenario's name."""
        return self.spec.name

    @property
    def robot(self) -> RobotConfig:
        """Robot config."""
        return make_robot(self.spec.robot, "robot", self.where)

    @property
    def window(self) -> WindowConfig:
        """Window config (a robot preset's window settings under the file's own)."""
        preset = self.spec.robot.get("preset")
        base = preset_window(preset) if preset is not None else preset_window(self.robot)
        return make_config(WindowConfig, {**base, **self.spec.window}, "window", self.where)

    @property
    def sensor(self) -> SensorConfig:
        """Sensor config."""
        return make_config(SensorConfig, self.spec.sensor, "sensor", self.where)

    def base_grid(self) -> OccupancyGrid:
        """The map before scenario obstacles are drawn in."""
        m = self.spec.map
        if m.file is not None:
            p = Path(m.file)
            if not p.is_absolute() and self.base_dir is not None:
                p = self.base_dir / p
            try:
                return load_map(p, resolution_m=m.resolution_m, origin_xy_m=m.origin_xy_m)
            except FuzzyDWAError as exc:
                detail = f" ({exc.where})" if exc.where else ""
                raise ScenarioError(f"map: {exc.message}{detail}",
                                    self.where("map", "file")) from None
        assert m.size_m is not None
        w = int(round(m.size_m[0] / m.resolution_m))
        h = int(round(m.size_m[1] / m.resolution_m))
        try:
            check_map_cells(w, h, self.source)
        except MapError as exc:
            raise ScenarioError(f"map: size_m {list(m.size_m)} at resolution_m "
                                f"{m.resolution_m:g}: {exc.message}",
                                self.where("map", "size_m")) from None
        occ = np.zeros((h, w), dtype=bool)
        if m.border:
            occ[0, :] = occ[-1, :] = occ[:, 0] = occ[:, -1] = True
        return OccupancyGrid(occ, m.resolution_m, m.origin_xy_m, f"{self.source}: map")

    def world(self, seed: int | None = None) -> World:
        """Known and true maps with the scenario's obstacles; moving obstacles phased by seed."""
        rng = np.random.default_rng(self.spec.seed if seed is None else seed)
        base = self.base_grid()
        obs = self.spec.obstacles
        known = base.occupied | rasterise(base, [_shape(s) for s in obs.static])
        true = known | rasterise(base, [_shape(s) for s in obs.new])
        jitter = self.spec.randomize.phase_jitter_s
        dyn = tuple(_dynamic(d, i, float(rng.uniform(0.0, jitter)) if jitter else 0.0)
                    for i, d in enumerate(obs.dynamic))
        return World(_shared_grid(base, known), _shared_grid(base, true), dyn)

    def setup(self, seed: int | None = None) -> SimSetup:
        """A simulation setup for ``seed`` (the file's seed when None).

        The seed moves the start by up to ``randomize.start_jitter_m`` (drawn again until the
        footprint is clear, at most 100 draws) and shifts each moving obstacle's phase.

        Raises:
            ScenarioError: start or goal inside an obstacle or outside the map, or the goal
                unreachable on the known map (:meth:`SimSetup.check_reachable`).
        """
        s = self.spec
        seed = s.seed if seed is None else int(seed)
        robot, window, sensor = self.robot, self.window, self.sensor
        world = self.world(seed)
        rng = np.random.default_rng([seed, 1])
        x, y, th = s.start.x, s.start.y, math.radians(s.start.theta_deg)
        for name, px, py in (("start", x, y), ("goal", s.goal.x, s.goal.y)):
            xmin, xmax, ymin, ymax = world.true.extent
            if not (xmin <= px <= xmax and ymin <= py <= ymax):
                raise ScenarioError(f"{name} ({px}, {py}) is outside the map "
                                    f"[{xmin:g}, {xmax:g}] x [{ymin:g}, {ymax:g}]",
                                    self.where(name))
        r = s.randomize
        if r.start_jitter_m > 0 or r.heading_jitter_deg > 0:
            clear0 = float(world.true.distance.lookup(np.array([[x, y]]))[0])
            if clear0 >= robot.radius_m:
                for _ in range(100):
                    rad = r.start_jitter_m * math.sqrt(rng.uniform())
                    ang = rng.uniform(0, 2 * math.pi)
                    cx, cy = x + rad * math.cos(ang), y + rad * math.sin(ang)
                    if float(world.true.distance.lookup(np.array([[cx, cy]]))[0]) >= \
                            robot.radius_m:
                        x, y = cx, cy
                        break
                th += math.radians(rng.uniform(-r.heading_jitter_deg, r.heading_jitter_deg))
        try:
            realism = realism_config(s.realism, self.where("realism"))
        except ConfigError as exc:
            raise ScenarioError(exc.message, exc.where) from None
        try:
            setup = SimSetup(world, robot, window, sensor, (x, y, th), (s.goal.x, s.goal.y),
                             s.time_limit_s, s.name, seed, realism)
            setup.check_reachable()
            return setup
        except ScenarioError as exc:
            key = "goal" if exc.message.startswith("goal") else "start"
            raise ScenarioError(exc.message, self.where(key)) from None

    def planner(self, name: str | None = None, overrides: dict[str, Any] | None = None
                ) -> Planner:
        """The scenario's planner (or ``name``) with the file's parameters for it.

        The planner is wrapped in the recovery layer with the file's ``recovery`` settings
        (on by default) and in the compensation layer with its defaults
        (:mod:`fuzzydwa.planning.wrappers.compensation`; ``planner_params: {NAME: {compensation:
        false}}`` or an override leaves it out); the file's ``planner_params`` for ``name``
        and then ``overrides`` may replace them with their own ``recovery`` entry
        (``{"enabled": False}``: the bare planner).
        """
        name = name or self.spec.planner
        params: dict[str, Any] = {"recovery": dict(self.spec.recovery), "compensation": {}}
        own = dict(self.spec.planner_params.get(name, {}))
        ctrl = own.get("controller")  # a fuzzy controller file, relative to this file
        if isinstance(ctrl, str) and self.base_dir is not None and not Path(ctrl).is_absolute():
            own["controller"] = str(self.base_dir / ctrl)
        params.update(own)
        params.update(overrides or {})
        return make_planner(name, self.robot, self.window, params)

    def with_robot(self, robot: RobotConfig) -> Scenario:
        """This scenario with ``robot`` instead of the file's ``robot`` section (all of it)."""
        spec = self.spec.model_copy(update={"robot": dataclasses.asdict(robot)})
        return dataclasses.replace(self, spec=spec)


_S = TypeVar("_S")


def with_realism(scenario: ScenarioLike, realism: RealismConfig | str | Mapping[str, Any] | None
                 ) -> ScenarioLike:
    """``scenario`` whose setups have ``realism`` (``scenario`` itself when it is None).

    Raises:
        ConfigError: an unknown preset or key, an invalid value.
    """
    if realism is None:
        return scenario
    return RealismView(scenario, realism_config(realism))


def with_robot(scenario: _S, robot: RobotConfig | None) -> _S:
    """``scenario`` with another robot (``scenario`` itself when ``robot`` is None).

    The robot replaces the scenario's whole robot (nothing of a file's ``robot`` section or a
    source's ``radius_m`` is kept) everywhere the scenario uses one: in its setups (start
    jitter and start-goal sampling check the new footprint, moving obstacles are timed for its
    speed) and in its planners. Every scenario fuzzydwa builds (files, bundled scenarios and
    ``barn:``/``random:``/``ros:``/``movingai:`` references) supports it through its
    ``with_robot`` method.

    Raises:
        ScenarioError: the scenario cannot change its robot (it does not derive from
            :class:`ScenarioBase` or does not implement ``with_robot``).
    """
    if robot is None:
        return scenario
    if not isinstance(scenario, ScenarioBase):
        raise ScenarioError(f"cannot change the robot of {type(scenario).__name__} (it does "
                            f"not implement with_robot)", type(scenario).__name__)
    out: _S = scenario.with_robot(robot)  # type: ignore[assignment]
    return out


class ScenarioView(ScenarioBase):
    """A scenario seen through one change: all else is the inner scenario's.

    Subclasses override what they change (the time limit of a campaign source's setups, the
    planners of ``compare --record-rollouts``, ...); ``with_robot`` changes the inner scenario's
    robot and keeps the change; the scenario contract's other members (``extra_metrics``,
    ``default_seeds``, ``spec``, ``base_dir``) are the inner scenario's. A view has no other
    attribute: what the inner scenario has beyond the contract is read from ``inner``.
    """

    def __init__(self, inner: ScenarioLike) -> None:
        self.inner = inner
        self.default_seeds = scenario_hooks(inner).default_seeds

    def extra_metrics(self, metrics: Mapping[str, Any]) -> dict[str, float | None]:
        """The inner scenario's extra metrics."""
        return scenario_hooks(self.inner).extra_metrics(metrics)

    @property
    def name(self) -> str:
        """The inner scenario's name."""
        return self.inner.name

    @property
    def robot(self) -> RobotConfig:
        """The inner scenario's robot."""
        return self.inner.robot

    @property
    def window(self) -> WindowConfig:
        """The inner scenario's window."""
        return self.inner.window

    @property
    def spec(self) -> ScenarioSpec | None:  # type: ignore[override]  # (read-only)
        """The inner scenario's file (None: it has none)."""
        return scenario_hooks(self.inner).spec

    @property
    def base_dir(self) -> Path | None:  # type: ignore[override]  # (read-only)
        """The inner scenario's base directory."""
        return scenario_hooks(self.inner).base_dir

    def setup(self, seed: int | None = None) -> SimSetup:
        """The inner scenario's setup."""
        return self.inner.setup(seed)

    def planner(self, name: str | None = None, overrides: dict[str, Any] | None = None
                ) -> Planner:
        """The inner scenario's planner."""
        return self.inner.planner(name, overrides)

    def with_robot(self, robot: RobotConfig) -> ScenarioView:
        """This view of the inner scenario with ``robot`` (see :func:`with_robot`)."""
        out = copy.copy(self)
        out.inner = with_robot(self.inner, robot)
        return out


def bundled_scenarios() -> list[tuple[str, str]]:
    """``(name, description)`` of every bundled scenario, sorted by name."""
    out = []
    for entry in resources.files(_BUNDLED).iterdir():
        if entry.name.endswith(".yaml"):
            with resources.as_file(entry) as p:
                spec = load_scenario_file(p)
            out.append((entry.name.removesuffix(".yaml"), spec.description))
    return sorted(out)


REFERENCES: Registry[Any] = Registry("scenario reference", error=ScenarioError,
                                     builtin=("fuzzydwa.scenario.sources",
                                              "fuzzydwa.scenario.crowdnav"))
"""Loaders of source references by prefix (``barn`` for ``barn:DIR/world_000.npy``): each
``(text) -> ScenarioLike``. The sources of this package (:mod:`fuzzydwa.scenario.sources`, which
imports this module) register theirs; importing this module does not import them."""


def is_reference(text: str) -> bool:
    """Whether ``text`` starts with a registered reference prefix (``barn:``, ``ros:``, ...)."""
    kind, sep, _ = str(text).partition(":")
    return bool(sep) and kind in REFERENCES


def load_scenario(name_or_path: str | Path) -> Scenario:
    """A bundled scenario by name, or a scenario file by path.

    A reference with a source prefix (``barn:``, ``ros:``, ``movingai:``, ``random:``) is built
    by the loader registered for its prefix in :data:`REFERENCES` (the scenario sources',
    :func:`fuzzydwa.scenario.sources.load_reference`; same interface as :class:`Scenario`).

    Raises:
        ScenarioError: neither a bundled name nor an existing file (with a suggestion), or an
            invalid file.
    """
    text = str(name_or_path)
    if is_reference(text):
        return REFERENCES.get(text.partition(":")[0])(text)
    p = Path(text)
    if p.suffix.lower() in (".yaml", ".yml") or p.exists():
        spec, root = read_scenario_file(p)
        return Scenario(spec, str(p), p.parent, root)
    entry = resources.files(_BUNDLED).joinpath(f"{text}.yaml")
    if entry.is_file():
        with resources.as_file(entry) as bp:
            spec, root = read_scenario_file(bp)
        return Scenario(spec, text, None, root)
    names = [n for n, _ in bundled_scenarios()]
    hint = suggest(text, names, f" (bundled: {', '.join(names)})")
    raise ScenarioError(f"no bundled scenario or file named '{text}'{hint}", "scenario")


class RealismView(ScenarioView):
    """A scenario whose setups have another :class:`~fuzzydwa.sim.realism.RealismConfig`."""

    def __init__(self, inner: ScenarioLike, realism: RealismConfig) -> None:
        super().__init__(inner)
        self.realism = realism

    def setup(self, seed: int | None = None) -> SimSetup:
        """The inner scenario's setup with this view's realism."""
        setup = self.inner.setup(seed)
        try:
            return dataclasses.replace(setup, realism=self.realism)
        except ConfigError as exc:
            raise ScenarioError(exc.message, f"{setup.name}: realism") from None
