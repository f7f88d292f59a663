"""Source kinds: the entry model of each kind of scenario source, and their registry.

A *source* lists worlds and builds a scenario per world (:mod:`fuzzydwa.scenario.sources`); its
entry (one ``sources`` item of a campaign file, or the options of a ``kind:TARGET`` reference) is
validated by the model of its kind, registered in :data:`SOURCE_KINDS`. Each kind's keys are
documented on its model below (:class:`ScenarioSourceSpec`, :class:`RandomSourceSpec`,
:class:`BarnSourceSpec`, :class:`MapSourceSpec`); a campaign file (:mod:`fuzzydwa.bench.spec`)
holds a list of them.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

import yaml
from pydantic import Field, ValidationError, field_validator, model_validator

from fuzzydwa.errors import FuzzyDWAError, MapError, ScenarioError
from fuzzydwa.registry import Registry
from fuzzydwa.scenario.schema import (
    RealismSection,
    RobotSection,
    SensorSection,
    WindowSection,
    _format_error,
    _Strict,
)
from fuzzydwa.scenario.selection import Selection, expand_selection

__all__ = [
    "DynamicFields",
    "ScenarioSourceSpec",
    "RandomSourceSpec",
    "BarnSourceSpec",
    "MapSourceSpec",
    "SOURCE_KINDS",
    "source_model",
    "parse_source",
]

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNeg = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Fraction = Annotated[float, Field(ge=0, lt=1, allow_inf_nan=False)]


def _default_motions() -> tuple[str, ...]:
    from fuzzydwa.world.obstacles import DEFAULT_CROSSING_MOTIONS

    return DEFAULT_CROSSING_MOTIONS


def _check_selection(value: Selection, what: str, allow_all: bool = False) -> Selection:
    expand_selection(value, what, allow_all=allow_all)
    return value


class DynamicFields(_Strict):
    """Moving obstacles added per seed (shared by the random, BARN and map sources).

    Each one crosses the straight start-goal line at a random point (a back-and-forth shuttle
    across it, a one-way pass, or a loop around it). They do not respect the static map.

    Attributes:
        dynamic: how many (0: none).
        dynamic_speed_mps: speed, or ``[low, high]`` drawn uniformly per obstacle (m/s).
        dynamic_size_m: radius of a disc or half side of a square (m).
        dynamic_shape: ``square``, ``disc`` or ``mixed`` (drawn per obstacle).
        dynamic_motions: motion models drawn from (uniformly): names of
            :data:`fuzzydwa.world.obstacles.MOTIONS` that can cross a line (default: the
            built-in ones, :data:`~fuzzydwa.world.obstacles.DEFAULT_CROSSING_MOTIONS`);
            ``orca`` and ``sfm`` are people who steer round each other, the robot and the
            walls (:mod:`fuzzydwa.world.crowd`).
    """

    dynamic: Annotated[int, Field(ge=0, le=100)] = 0
    dynamic_speed_mps: NonNeg | tuple[NonNeg, NonNeg] = (0.5, 1.0)
    dynamic_size_m: Positive = 0.25
    dynamic_shape: Literal["square", "disc", "mixed"] = "square"
    dynamic_motions: list[str] = Field(default_factory=lambda: list(_default_motions()),
                                       min_length=1)

    @field_validator("dynamic_motions")
    @classmethod
    def _motions(cls, v: list[str]) -> list[str]:
        from fuzzydwa.world.obstacles import can_cross  # lazy: keeps parsing light

        for name in v:
            try:
                ok = can_cross(name)
            except FuzzyDWAError as exc:
                raise ValueError(exc.message) from None
            if not ok:
                raise ValueError(f"motion '{name}' cannot be drawn by the random generator (it "
                                 f"has no crossing())")
        return v

    @field_validator("dynamic_speed_mps")
    @classmethod
    def _ordered(cls, v: float | tuple[float, float]) -> float | tuple[float, float]:
        if isinstance(v, tuple) and v[1] < v[0]:
            raise ValueError(f"dynamic_speed_mps needs low <= high, got {list(v)}")
        return v


class _SourceBase(_Strict):
    """Keys every source has.

    Attributes:
        type: the source kind (a name of :data:`SOURCE_KINDS`).
        name: label of the source in the database and reports (default: its type; must be unique
            within the campaign).
        time_limit_s: simulated time limit (s); the campaign's ``time_limit_s`` overrides it.
        seeds: this source's seeds (a selection like the campaign's ``seeds``), e.g. more seeds
            for a scenario whose seed matters than for static worlds; the campaign's when
            unset.
        realism: what the robot knows and how its base moves in this source's runs: a preset
            (``ideal``, ``typical``, ``harsh``) or a mapping over one (``{preset: typical,
            latency_s: 0.15}``; :mod:`fuzzydwa.sim.realism`); the campaign's when unset.
    """

    type: str
    name: str | None = None
    time_limit_s: Positive | None = None
    seeds: Selection | None = None
    realism: RealismSection = None

    @field_validator("realism")
    @classmethod
    def _realism(cls, v: str | dict[str, Any] | None) -> str | dict[str, Any] | None:
        if v is not None:
            from fuzzydwa.sim.realism import realism_config

            try:
                realism_config(v)
            except FuzzyDWAError as exc:
                raise ValueError(exc.message) from None
        return v

    @field_validator("seeds")
    @classmethod
    def _source_seeds(cls, v: Selection | None) -> Selection | None:
        return None if v is None else _check_selection(v, "seeds")

    def seed_list(self, default: list[int]) -> list[int]:
        """This source's seeds, or ``default``."""
        if self.seeds is None:
            return default
        out = expand_selection(self.seeds, "seeds")
        assert out is not None
        return out


class ScenarioSourceSpec(_SourceBase):
    """Bundled scenarios (by name) and scenario YAML files (by path).

    Each reference is a world; the seed is the scenario's own (start jitter, obstacle phases).

    Attributes:
        refs: bundled names or YAML paths.
    """

    type: Literal["scenario"]
    refs: list[str] = Field(min_length=1)


class _ConfigFields(_SourceBase):
    """Robot, window and sensor overrides (RobotConfig, WindowConfig, SensorConfig fields).

    ``robot`` is a mapping of RobotConfig fields, a preset name (``robot: jackal``, see
    :data:`fuzzydwa.config.ROBOT_PRESETS`) or a preset with overrides (``robot: {preset:
    jackal, safety_margin_m: 0.05}``). The robot's radius is, in order of precedence: the
    entry's ``robot.radius_m``; the entry's own ``radius_m`` when the file sets it; the preset's;
    the ``radius_m`` default of the source kind.
    """

    robot: RobotSection = {}
    window: WindowSection = {}
    sensor: SensorSection = {}


class RandomSourceSpec(_ConfigFields, DynamicFields):
    """Randomly generated worlds (seeded; see :mod:`fuzzydwa.scenario.generator`).

    The world number (with ``seed``) draws the static map; the campaign seed draws the start,
    the goal and the moving obstacles. Start and goal always have a free path between them on
    the map inflated by the robot radius.

    Attributes:
        worlds: world numbers (a count ``n`` means 0 .. n-1).
        seed: family seed: the same seed and world number give the same map.
        size_m: ``[width, height]`` (m).
        resolution_m: cell size (m).
        density: fraction of the map covered by static obstacles (before the border).
        obstacle_size_m: ``[low, high]`` side of boxes and diameter of discs (m).
        unknown_fraction: share of the static obstacles the robot does not know at the start
            (seen only by its sensor).
        radius_m: robot disc radius (m), also the inflation of the connectivity check.
        min_separation_m: smallest start-goal distance (m).
        max_separation_m: largest start-goal distance (m), none when null.
    """

    type: Literal["random"]
    worlds: Selection = 1
    seed: int = 0
    size_m: tuple[Positive, Positive] = (20.0, 20.0)
    resolution_m: Positive = 0.1
    density: Fraction = 0.1
    obstacle_size_m: tuple[Positive, Positive] = (0.3, 1.2)
    unknown_fraction: Annotated[float, Field(ge=0, le=1)] = 0.0
    radius_m: Positive = 0.3
    min_separation_m: NonNeg = 5.0
    max_separation_m: Positive | None = None

    @field_validator("worlds")
    @classmethod
    def _worlds(cls, v: Selection) -> Selection:
        return _check_selection(v, "worlds")

    @model_validator(mode="after")
    def _consistent(self) -> RandomSourceSpec:
        lo, hi = self.obstacle_size_m
        if hi < lo:
            raise ValueError(f"obstacle_size_m needs low <= high, got {[lo, hi]}")
        if self.max_separation_m is not None and self.max_separation_m < self.min_separation_m:
            raise ValueError("max_separation_m is smaller than min_separation_m")
        if min(self.size_m) < 4 * self.resolution_m:
            raise ValueError(f"size_m {list(self.size_m)} is too small for resolution "
                             f"{self.resolution_m}")
        from fuzzydwa.scenario.generator import grid_cells  # lazy: keeps parsing light
        from fuzzydwa.world.grid import check_map_cells

        try:
            check_map_cells(*grid_cells(self.size_m, self.resolution_m), "size_m")
        except MapError as exc:
            raise ValueError(f"size_m {list(self.size_m)} at resolution_m "
                             f"{self.resolution_m:g}: {exc.message}") from None
        return self


class BarnSourceSpec(_ConfigFields, DynamicFields):
    """BARN worlds (see :mod:`fuzzydwa.scenario.barn` for the conventions).

    Attributes:
        dir: folder with ``world_NNN.npy`` and ``paths/path_NNN.npy``.
        worlds: world numbers, or ``all`` (every world file in the folder).
        radius_m: robot disc radius (m); 0.25 m stands for the Jackal (0.508 x 0.430 m).
        goal_tolerance_m: success radius around the goal (m); BARN: 1 m.
        map_known: the robot knows the field from the start (False: it sees the obstacles with
            its range sensor only).
        mirror: each world reflected across its start-goal line
            (:meth:`fuzzydwa.scenario.barn.BarnWorld.mirror`): the same problems' mirror
            images, a held-out set for results chosen on the worlds themselves.
    """

    type: Literal["barn"]
    dir: str
    worlds: Selection = "all"
    radius_m: Positive = 0.25
    goal_tolerance_m: Positive = 1.0
    map_known: bool = True
    mirror: bool = False

    @field_validator("worlds")
    @classmethod
    def _worlds(cls, v: Selection) -> Selection:
        return _check_selection(v, "worlds", allow_all=True)


class MapSourceSpec(_ConfigFields, DynamicFields):
    """Map files as worlds: ROS ``map_server`` YAML (``type: ros``) or Moving AI ``.map``.

    ``type: movingai`` takes ``.map`` files. The seed draws a start-goal pair in free space with
    a free path between them on the map inflated by the robot radius.

    Attributes:
        maps: map files.
        radius_m: robot disc radius (m).
        min_separation_m: smallest start-goal distance (m).
        max_separation_m: largest start-goal distance (m), none when null.
    """

    type: Literal["ros", "movingai"]
    maps: list[str] = Field(min_length=1)
    radius_m: Positive = 0.3
    min_separation_m: NonNeg = 5.0
    max_separation_m: Positive | None = None

    @model_validator(mode="after")
    def _suffixes(self) -> MapSourceSpec:
        want = (".yaml", ".yml") if self.type == "ros" else (".map",)
        for m in self.maps:
            if not m.lower().endswith(want):
                raise ValueError(f"a {self.type} map must end with {' or '.join(want)}: {m!r}")
        if self.max_separation_m is not None and self.max_separation_m < self.min_separation_m:
            raise ValueError("max_separation_m is smaller than min_separation_m")
        return self


SOURCE_KINDS: Registry[Any] = Registry("source kind", error=ScenarioError,
                                       builtin=("fuzzydwa.scenario.sources",
                                                "fuzzydwa.scenario.crowdnav"))
"""Source ``type`` -> its source class (:data:`fuzzydwa.registry.Registry`: a duplicate kind is
refused, an unknown one suggested). A source class has ``spec_model`` (the pydantic model of
its campaign entry, one of those above for the built-in kinds), is built as ``cls(spec,
base_dir, default_time_limit_s)`` and gives the entry of a ``kind:TARGET`` reference with
``cls.reference(target, text, base_dir)``; the built-in ones are in
:mod:`fuzzydwa.scenario.sources` (``register_source``) and :mod:`fuzzydwa.scenario.crowdnav`
(``crowd``)."""


def source_model(kind: str, where: str = "sources") -> type[_SourceBase]:
    """The entry model of the source kind ``kind``.

    Raises:
        ScenarioError: an unknown kind (with the closest known one).
    """
    model: type[_SourceBase] = SOURCE_KINDS.get(kind, where).spec_model
    return model


def parse_source(data: Any, where: str = "sources", root: yaml.Node | None = None
                 ) -> _SourceBase:
    """Validate one ``sources`` entry (a mapping with a registered ``type``).

    Args:
        data: the entry.
        where: its place, for messages (a file name, a reference).
        root: the entry's YAML node (for line numbers).

    Raises:
        ScenarioError: an unknown type or an invalid entry (the first problem, with its key
            and, with ``root``, its line).
    """
    if not isinstance(data, dict):
        raise ScenarioError(f"a source must be a mapping with a 'type', got {data!r}", where)
    try:
        return source_model(str(data.get("type")), where).model_validate(data)
    except ValidationError as exc:
        raise _format_error(exc, where, root) from None
