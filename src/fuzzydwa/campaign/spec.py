"""Campaign files: planners x scenario sources x seeds, validated like scenario files.

A campaign file looks like this (every key is checked; unknown keys are errors with a "did you
mean" suggestion, and every error names the file and the line)::

    name: smoke                       # [A-Za-z0-9_.-]+, the `campaign` column of the database
    description: three planners, BARN and random worlds
    seeds: [0, 1]                     # a list, a count (3 -> 0, 1, 2), "A-B[:STEP]" or "A,B,C"
    time_limit_s: 30                  # optional: for sources that set none (s)
    chunk_target_s: 1.0               # wall seconds of work per task sent to a worker
    recovery: {enabled: false}        # optional: recovery settings for every planner
    planners:
      - fuzzy-dwa                                         # a registered planner name
      - {name: dwa, label: dwa-matlab, params: {weights: [0.05, 0.2, 0.1]}}
      - {name: dwa, label: dwa-w, grid: {weights: [[0.8, 0.1, 0.1], [0.2, 0.2, 0.1]]}}
    sources:
      - {type: scenario, refs: [open-field, ../scenarios/mine.yaml]}
      - {type: barn, dir: ../../../shared/data/barn, worlds: "0-10:2", robot: jackal}
      - {type: random, worlds: 3, size_m: [10, 10], density: 0.1, dynamic: 2}
      - {type: ros, maps: [../../../shared/data/ros_maps/turtlebot3_world/map.yaml]}
      - {type: movingai, maps: [arena.map], max_separation_m: 15}

A source's ``robot`` may name a robot preset (``robot: jackal``, see
:class:`_ConfigFields`). Every planner runs inside the recovery layer
(:mod:`fuzzydwa.planning.recovery`) unless the campaign's ``recovery`` or a planner entry's
``params: {recovery: ...}`` says ``enabled: false``.

Relative paths are resolved against the campaign file's directory. A ``fuzzy-dwa`` entry's
``params: {controller: FILE}`` (a fuzzy controller YAML, e.g. what ``fuzzydwa tune`` writes) is
read when the campaign is loaded and stored inline, so the controller's content is part of the
variant's parameters and hash. A source's own
``time_limit_s`` wins over the campaign's, which wins over the kind's default (BARN 100 s, random
and map sources 120 s, a scenario file its own). Each source kind's keys are documented on its
model below (:class:`ScenarioSourceSpec`, :class:`RandomSourceSpec`,
:class:`BarnSourceSpec`, :class:`MapSourceSpec`).
"""

from __future__ import annotations

import dataclasses
import itertools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import Field, SerializeAsAny, ValidationError, field_validator, model_validator

from fuzzydwa.errors import FuzzyDWAError, MapError, PlannerError, ScenarioError
from fuzzydwa.registry import Registry, suggest
from fuzzydwa.scenario.schema import (
    RealismSection,
    RecoverySection,
    RobotSection,
    SensorSection,
    WindowSection,
    _format_error,
    _Strict,
    read_yaml,
)
from fuzzydwa.scenario.schema import line_of as _line_of
from fuzzydwa.study.records import stable_hash
from fuzzydwa.study.selection import Selection, expand_selection

__all__ = [
    "CampaignError",
    "DynamicFields",
    "ScenarioSourceSpec",
    "RandomSourceSpec",
    "BarnSourceSpec",
    "MapSourceSpec",
    "SOURCE_KINDS",
    "source_model",
    "parse_source",
    "PlannerEntry",
    "PlannerVariant",
    "CampaignSpec",
    "Campaign",
    "parse_campaign",
    "load_campaign_file",
    "stable_hash",
]

Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNeg = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Fraction = Annotated[float, Field(ge=0, lt=1, allow_inf_nan=False)]


class CampaignError(FuzzyDWAError):
    """A campaign file, a results database or a cluster address is unusable."""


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
    """Randomly generated worlds (seeded; see :mod:`fuzzydwa.campaign.generator`).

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
        from fuzzydwa.campaign.generator import grid_cells  # lazy: keeps parsing light
        from fuzzydwa.world.grid import check_map_cells

        try:
            check_map_cells(*grid_cells(self.size_m, self.resolution_m), "size_m")
        except MapError as exc:
            raise ValueError(f"size_m {list(self.size_m)} at resolution_m "
                             f"{self.resolution_m:g}: {exc.message}") from None
        return self


class BarnSourceSpec(_ConfigFields, DynamicFields):
    """BARN worlds (see :mod:`fuzzydwa.campaign.barn` for the conventions).

    Attributes:
        dir: folder with ``world_NNN.npy`` and ``paths/path_NNN.npy``.
        worlds: world numbers, or ``all`` (every world file in the folder).
        radius_m: robot disc radius (m); 0.25 m stands for the Jackal (0.508 x 0.430 m).
        goal_tolerance_m: success radius around the goal (m); BARN: 1 m.
        map_known: the robot knows the field from the start (False: it sees the obstacles with
            its range sensor only).
        mirror: each world reflected across its start-goal line
            (:meth:`fuzzydwa.campaign.barn.BarnWorld.mirror`): the same problems' mirror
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
                                       builtin=("fuzzydwa.campaign.sources",
                                                "fuzzydwa.campaign.crowdnav"))
"""Source ``type`` -> its source class (:data:`fuzzydwa.registry.Registry`: a duplicate kind is
refused, an unknown one suggested). A source class has ``spec_model`` (the pydantic model of
its campaign entry, one of those above for the built-in kinds), is built as ``cls(spec,
base_dir, default_time_limit_s)`` and gives the entry of a ``kind:TARGET`` reference with
``cls.reference(target, text, base_dir)``; the built-in ones are in
:mod:`fuzzydwa.campaign.sources` (``register_source``) and :mod:`fuzzydwa.campaign.crowdnav`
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


class PlannerEntry(_Strict):
    """One planner of a campaign (a bare name in the file is short for ``{name: NAME}``).

    Attributes:
        name: registered planner name.
        label: name in the database and reports (default: ``name``); unique in the campaign.
        params: planner parameters.
        grid: parameter name -> list of values; one variant per combination, labelled
            ``label[key=value,...]``.
    """

    name: str
    label: str | None = None
    params: dict[str, Any] = {}
    grid: dict[str, list[Any]] = {}

    @model_validator(mode="after")
    def _grid(self) -> PlannerEntry:
        for key, values in self.grid.items():
            if not values:
                raise ValueError(f"grid.{key} is an empty list")
            if key in self.params:
                raise ValueError(f"'{key}' is in both params and grid")
        return self


@dataclass(frozen=True)
class PlannerVariant:
    """A planner with concrete parameters.

    Attributes:
        label: name in the database.
        name: registered planner name.
        params: parameters (JSON-ready).
        param_hash: :func:`stable_hash` of ``{name, params}``.
        entry: index of the campaign's planner entry it comes from.
    """

    label: str
    name: str
    params: dict[str, Any]
    param_hash: str
    entry: int = 0


def _compact(v: Any) -> str:
    return json.dumps(v, separators=(",", ":")).strip("[]\"")


class CampaignSpec(_Strict):
    """A whole campaign file (see the module docstring).

    ``realism`` (a preset or a mapping over one, :mod:`fuzzydwa.sim.realism`) applies to every
    source without a ``realism`` of its own.

    ``recovery`` (RecoveryConfig fields, e.g. ``{enabled: false}``) applies to every planner
    whose entry's ``params`` (or ``grid``) has no ``recovery`` of its own; it becomes part of
    each such variant's parameters, so of its ``param_hash``. Empty (the default), every planner
    runs with the recovery layer's defaults (on).

    Attributes:
        name: the campaign's name (letters, digits, ``_ . -``), the ``campaign`` column of the
            database.
        description: one line for reports.
        seeds: the seeds of every source without its own: a list, a count (``3`` is 0, 1, 2),
            ``"A-B[:STEP]"`` or ``"A,B,C"``.
        time_limit_s: simulated time limit of every source that sets none (s).
        chunk_target_s: wall seconds of work per task sent to a worker (s).
        max_chunk: most runs in one task.
        recovery: recovery settings for every planner whose entry has none.
        realism: realism of every source without its own (a preset or a mapping over one).
        planners: the planners: registered names or entries with a label, params and grid.
        sources: the worlds: entries of the registered source kinds (``type``).
    """

    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_.\-]+$")]
    description: str = ""
    seeds: Selection = Field(default_factory=lambda: [0])
    time_limit_s: Positive | None = None
    chunk_target_s: Positive = 1.0
    max_chunk: Annotated[int, Field(ge=1, le=10_000)] = 64
    recovery: RecoverySection = {}
    realism: RealismSection = None
    planners: list[PlannerEntry] = Field(min_length=1)
    sources: list[SerializeAsAny[_SourceBase]] = Field(min_length=1)

    @model_validator(mode="before")
    @classmethod
    def _shorthands(cls, data: Any) -> Any:
        if isinstance(data, dict) and isinstance(data.get("planners"), list):
            data = dict(data)
            data["planners"] = [{"name": p} if isinstance(p, str) else p
                                for p in data["planners"]]
        return data

    @field_validator("seeds")
    @classmethod
    def _seeds(cls, v: Selection) -> Selection:
        return _check_selection(v, "seeds")

    @field_validator("sources", mode="before")
    @classmethod
    def _source_models(cls, v: Any) -> Any:
        """Entries as the models of their kinds (:data:`SOURCE_KINDS`)."""
        if not isinstance(v, list):
            return v
        try:
            return [source_model(str(s.get("type"))).model_validate(s) if isinstance(s, dict)
                    else s for s in v]
        except FuzzyDWAError as exc:
            raise ValueError(exc.message) from None

    def seed_list(self) -> list[int]:
        """The campaign's seeds."""
        out = expand_selection(self.seeds, "seeds")
        assert out is not None
        return out

    def variants(self) -> list[PlannerVariant]:
        """Every planner variant (parameter grids expanded), in file order.

        Raises:
            ValueError: two variants share a label.
        """
        out: list[PlannerVariant] = []
        for index, entry in enumerate(self.planners):
            base = entry.label or entry.name
            keys = list(entry.grid)
            for combo in itertools.product(*(entry.grid[k] for k in keys)):
                params = {**entry.params, **dict(zip(keys, combo, strict=True))}
                if self.recovery and "recovery" not in params:
                    params["recovery"] = dict(self.recovery)
                label = base if not keys else base + "[" + ",".join(
                    f"{k}={_compact(v)}" for k, v in zip(keys, combo, strict=True)) + "]"
                out.append(PlannerVariant(label, entry.name, params,
                                          stable_hash({"name": entry.name, "params": params}),
                                          index))
        labels = [v.label for v in out]
        dup = sorted({x for x in labels if labels.count(x) > 1})
        if dup:
            raise ValueError(f"planner labels must be unique, '{dup[0]}' repeats (give each a "
                             f"'label')")
        return out


@dataclass(frozen=True)
class Campaign:
    """A validated campaign file.

    Attributes:
        spec: the parsed file.
        source: file path, for messages.
        base_dir: directory that relative paths are resolved against.
        spec_json: the file's content as canonical JSON (stored in the database).
    """

    spec: CampaignSpec
    source: str
    base_dir: Path
    spec_json: str

    @property
    def name(self) -> str:
        """The campaign's name."""
        return self.spec.name

    def with_realism(self, realism: str | dict[str, Any] | None) -> Campaign:
        """This campaign with ``realism`` for every source (``--realism``; None: as it is)."""
        if realism is None:
            return self
        sources = [s.model_copy(update={"realism": None}) for s in self.spec.sources]
        spec = self.spec.model_copy(update={"realism": realism, "sources": sources})
        return dataclasses.replace(self, spec=spec)


def _parse_sources(data: dict[str, Any], source: str, root: yaml.Node | None
                   ) -> dict[str, Any]:
    """``data`` with each ``sources`` entry validated as the model of its kind.

    Each error names the entry (``sources.2.size_m: ...``) and its line.
    """
    sources = data.get("sources")
    if not isinstance(sources, list):
        return data
    out: list[Any] = []
    for i, s in enumerate(sources):
        if not isinstance(s, dict):
            out.append(s)
            continue
        kind = s.get("type")
        line = _line_of(root, ("sources", i, "type"))
        where = f"{source}:{line}" if line else source
        kinds = ", ".join(SOURCE_KINDS.names())
        if kind is None:
            raise CampaignError(f"sources.{i}: missing key 'type' (one of: {kinds})", where)
        if kind not in SOURCE_KINDS:
            hint = suggest(str(kind), SOURCE_KINDS.names(), f" (one of: {kinds})")
            raise CampaignError(f"sources.{i}.type: unknown source type '{kind}'{hint}", where)
        try:
            out.append(source_model(str(kind)).model_validate(s))
        except ValidationError as sub:
            e = _format_error(sub, source, _sub_node(root, ("sources", i)))
            nested = bool(sub.errors()[0]["loc"])
            raise CampaignError(f"sources.{i}{'.' if nested else ': '}{e.message}",
                                e.where) from None
    return {**data, "sources": out}


def _sub_node(root: yaml.Node | None, loc: tuple[int | str, ...]) -> yaml.Node | None:
    node = root
    for part in loc:
        if isinstance(node, yaml.MappingNode):
            node = next((v for k, v in node.value if k.value == str(part)), None)
        elif isinstance(node, yaml.SequenceNode) and isinstance(part, int) \
                and part < len(node.value):
            node = node.value[part]
        else:
            return None
    return node


def parse_campaign(data: Any, source: str = "<campaign>", root: yaml.Node | None = None,
                   base_dir: Path | None = None, *, check_planners: bool = True) -> Campaign:
    """Validate a parsed campaign document.

    Args:
        data: the YAML document.
        source: file name for messages.
        root: the composed YAML node tree (for line numbers).
        base_dir: directory for relative paths (the current directory when None).
        check_planners: build every planner variant once, so an unknown planner or parameter
            fails here rather than in every run.

    Raises:
        CampaignError: the first problem, with its key path and line.
        PlannerError: an unknown planner or parameter, with the line of the entry.
    """
    if not isinstance(data, dict):
        raise CampaignError("a campaign must be a YAML mapping", source)
    data = _parse_sources(data, source, root)
    data = _inline_controllers(data, base_dir if base_dir is not None else Path.cwd(), source,
                               root)
    try:
        spec = CampaignSpec.model_validate(data)
    except ValidationError as exc:
        e = _format_error(exc, source, root)
        raise CampaignError(e.message, e.where) from None
    labels: list[str] = []
    for i, src in enumerate(spec.sources):
        label = src.name or src.type
        if label in labels:
            line = _line_of(root, ("sources", i))
            raise CampaignError(f"sources.{i}: source names must be unique, '{label}' repeats "
                                f"(give each a 'name')", f"{source}:{line}" if line else source)
        labels.append(label)
    try:
        variants = spec.variants()
    except ValueError as exc:
        line = _line_of(root, ("planners",))
        raise CampaignError(str(exc), f"{source}:{line}" if line else source) from None
    if check_planners:
        _check_planners(spec, variants, source, root)
    spec_json = json.dumps(spec.model_dump(mode="json"), sort_keys=True)
    return Campaign(spec, source, base_dir if base_dir is not None else Path.cwd(), spec_json)


def _inline_controllers(data: dict[str, Any], base_dir: Path, source: str,
                        root: yaml.Node | None) -> dict[str, Any]:
    """Replace each planner's ``params: {controller: FILE}`` by the file's content.

    The path is relative to the campaign file. Inlined, the controller is part of the variant's
    ``param_hash`` (editing the file makes its runs new ones) and workers on other machines do
    not need the file.
    """
    planners = data.get("planners")
    if not isinstance(planners, list):
        return data
    out: list[Any] = []
    for i, entry in enumerate(planners):
        params = entry.get("params") if isinstance(entry, dict) else None
        value = params.get("controller") if isinstance(params, dict) else None
        if isinstance(params, dict) and isinstance(value, str):
            from fuzzydwa.errors import ConfigError
            from fuzzydwa.planning.fuzzy_dwa import load_controller

            path = Path(value) if Path(value).is_absolute() else base_dir / value
            try:
                controller, settings = load_controller(path)
            except ConfigError as exc:
                line = _line_of(root, ("planners", i, "params", "controller"))
                raise CampaignError(f"planners.{i}.params.controller: {exc}",
                                    f"{source}:{line}" if line else source) from None
            inline = controller.to_dict()
            if settings:
                inline["planner"] = settings
            entry = {**entry, "params": {**params, "controller": inline}}
        out.append(entry)
    return {**data, "planners": out}


def _check_planners(spec: CampaignSpec, variants: list[PlannerVariant], source: str,
                    root: yaml.Node | None) -> None:
    from fuzzydwa.config import RobotConfig, WindowConfig
    from fuzzydwa.planning.factory import make_planner

    for v in variants:
        try:
            make_planner(v.name, RobotConfig(), WindowConfig(), v.params)
        except PlannerError as exc:
            line = _line_of(root, ("planners", v.entry))
            raise PlannerError(f"planners.{v.entry}: {exc.message}",
                               f"{source}:{line}" if line else source) from None


def load_campaign_file(path: str | Path, *, check_planners: bool = True) -> Campaign:
    """Read and validate a campaign YAML file.

    Raises:
        CampaignError: missing file, malformed YAML or an invalid campaign.
        PlannerError: an unknown planner or parameter.
    """
    p = Path(path)
    data, root = read_yaml(p, CampaignError, "campaign")
    return parse_campaign(data, str(p), root, p.resolve().parent, check_planners=check_planners)

