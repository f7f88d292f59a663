"""Scenario files: a pydantic schema for the YAML, parsed at the edge with clear errors.

A scenario file has fixed sections::

    name: corridor
    description: one line shown by `fuzzydwa scenarios`
    map: {size_m: [20, 10], resolution_m: 0.1, border: true}    # or {file: maps/x.yaml}
    robot: {radius_m: 0.3, v_max_mps: 1.0}                       # RobotConfig fields
    # or a preset: `robot: jackal`, or a preset with overrides:
    # robot: {preset: jackal, safety_margin_m: 0.05}             (see fuzzydwa.config)
    window: {horizon_s: 3.0}                                     # WindowConfig fields
    sensor: {range_m: 5.0}
    planner: fuzzy-dwa
    planner_params: {dwa: {weights: [0.8, 0.1, 0.1]}}            # per planner name
    start: {x: 1, y: 1, theta_deg: 0}
    goal: {x: 18, y: 8}
    obstacles:
      static: [{rect: [4, 0, 5, 6]}, {disc: [8, 5, 0.5]}]        # known from the start
      new: [{rect: [10, 4, 11, 6]}]                              # seen only by the sensor
      dynamic:
        - {shape: square, size_m: 0.25,
           motion: {type: back_and_forth, a: [12, 1], b: [12, 9], speed_mps: 1.0}}
    randomize: {start_jitter_m: 0.2, phase_jitter_s: 3.0}
    recovery: {enabled: false}                                   # RecoveryConfig fields
    time_limit_s: 120
    seed: 0

``recovery`` holds the settings of the recovery layer every planner of the scenario is
wrapped in (:class:`fuzzydwa.planning.wrappers.recovery.RecoveryConfig`; on by default, ``{enabled:
false}`` runs the bare algorithm); a planner's own ``planner_params`` entry ``recovery`` wins.

Unknown keys are errors with a "did you mean" suggestion (by meaning and spelling: ``max_speed``
finds ``v_max_mps``), a value of the wrong type is refused in the same one line (``robot:
radius_m must be a number (m), got 'big'``); every error names the file, the key path and,
where the YAML has one, the line. ``fuzzydwa new world`` writes a file with every section
commented; :mod:`fuzzydwa.schemas` publishes these models as JSON Schema and
``docs/scenarios.md``.
"""

from __future__ import annotations

import copy
import functools
import re
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, ValidationError, model_validator

from fuzzydwa.config import (
    ROBOT_PRESETS,
    RobotConfig,
    SensorConfig,
    WindowConfig,
    duplicate_key,
    robot_preset,
)
from fuzzydwa.errors import ConfigError, FuzzyDWAError, PlannerError, ScenarioError
from fuzzydwa.fields import (
    FieldValueError,
    config_schema,
    declared_types,
    doc_attributes,
    doc_summary,
    field_problem,
    json_type,
)
from fuzzydwa.names import unit_of
from fuzzydwa.registry import suggest

__all__ = [
    "ScenarioSpec",
    "MapSpec",
    "ShapeSpec",
    "DynamicSpec",
    "load_scenario_file",
    "read_scenario_file",
    "read_yaml",
    "parse_scenario",
    "line_of",
    "robot_section",
    "window_section",
    "sensor_section",
    "recovery_section",
    "motion_section",
    "RobotSection",
    "WindowSection",
    "SensorSection",
    "RecoverySection",
    "MotionSection",
    "RealismSection",
    "JsonSchemaOf",
]

Finite = Annotated[float, Field(allow_inf_nan=False)]
NonNeg = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
XY = tuple[Finite, Finite]


def _describe_properties(schema: dict[str, Any], cls: type[Any]) -> None:
    """JSON Schema of a model: each key's description from the ``Attributes:`` docstrings.

    Pydantic's generated per-key titles ("Radius M") are left out: the key is its name.
    """
    docs: dict[str, str] = {}
    for base in reversed(cls.__mro__):  # a key documented where it is declared, or overridden
        if issubclass(base, _Strict):
            docs.update(doc_attributes(base))
    schema["description"] = doc_summary(cls)
    for key, prop in schema.get("properties", {}).items():
        prop.pop("title", None)
        if key in docs:  # the key's own words, over those of the section it holds
            prop["description"] = docs[key]


class _Strict(BaseModel):
    """Base model: frozen; unknown keys rejected with a suggestion."""

    model_config = ConfigDict(frozen=True, extra="forbid",
                              json_schema_extra=_describe_properties)

    @model_validator(mode="before")
    @classmethod
    def _unknown_keys(cls, data: Any) -> Any:
        if isinstance(data, dict):
            known = set(cls.model_fields)
            for key in data:
                if key not in known:
                    hint = suggest(str(key), known, f" (allowed: {', '.join(sorted(known))})")
                    raise ValueError(f"unknown key '{key}'{hint}")
        return data


class MapSpec(_Strict):
    """The static map: a file, or an empty area of a given size (with an optional wall border).

    Attributes:
        file: path to a ROS YAML, Moving AI .map, .npy or image, relative to the scenario file.
        size_m: ``[width, height]`` of an empty map (m), when there is no file.
        resolution_m: cell size for empty maps, images and .npy (m).
        origin_xy_m: lower-left corner for empty maps, images and .npy.
        border: surround an empty map with one cell of wall.
    """

    file: str | None = None
    size_m: tuple[Positive, Positive] | None = None
    resolution_m: Positive = 0.1
    origin_xy_m: XY = (0.0, 0.0)
    border: bool = True

    @model_validator(mode="after")
    def _one_source(self) -> MapSpec:
        if (self.file is None) == (self.size_m is None):
            raise ValueError("give exactly one of 'file' or 'size_m'")
        return self


class ShapeSpec(_Strict):
    """A static obstacle: ``rect: [xmin, ymin, xmax, ymax]`` or ``disc: [x, y, radius]`` (m).

    Attributes:
        rect: an axis-aligned box ``[xmin, ymin, xmax, ymax]`` (m).
        disc: a disc ``[x, y, radius]`` (m).
    """

    rect: tuple[Finite, Finite, Finite, Finite] | None = None
    disc: tuple[Finite, Finite, Positive] | None = None

    @model_validator(mode="after")
    def _one_shape(self) -> ShapeSpec:
        if (self.rect is None) == (self.disc is None):
            raise ValueError("give exactly one of 'rect' or 'disc'")
        if self.rect is not None:
            x0, y0, x1, y1 = self.rect
            if x1 <= x0 or y1 <= y0:
                raise ValueError(f"rect needs xmax > xmin and ymax > ymin, got {list(self.rect)}")
        return self


class DynamicSpec(_Strict):
    """A moving obstacle: a disc (``size_m`` = radius) or a square (``size_m`` = half side).

    ``motion`` is ``{type: NAME, ...}``: a motion of :data:`fuzzydwa.world.obstacles.MOTIONS`
    and its parameters (see :func:`motion_section`).

    Attributes:
        shape: ``disc`` or ``square``.
        size_m: a disc's radius or a square's half side (m).
        motion: ``{type: NAME, ...}``: how it moves (one way, back and forth, a loop, ...).
        name: its label in figures (default ``dynamic-N``).
    """

    shape: Literal["disc", "square"] = "square"
    size_m: Positive = 0.25
    motion: MotionSection
    name: str | None = None


class ObstaclesSpec(_Strict):
    """Known static obstacles, new static obstacles and moving obstacles.

    Attributes:
        static: obstacles on the map the robot knows from the start.
        new: static obstacles the robot learns only when its sensor sees them.
        dynamic: moving obstacles.
    """

    static: list[ShapeSpec] = []
    new: list[ShapeSpec] = []
    dynamic: list[DynamicSpec] = []


class PoseSpec(_Strict):
    """A pose: position (m) and heading (degrees, counter-clockwise from +x).

    Attributes:
        x, y: position (m).
        theta_deg: heading, counter-clockwise from +x (°).
    """

    x: Finite
    y: Finite
    theta_deg: Finite = 0.0


class PointSpec(_Strict):
    """A position (m).

    Attributes:
        x, y: position (m).
    """

    x: Finite
    y: Finite


class RandomizeSpec(_Strict):
    """Per-seed variation.

    Attributes:
        start_jitter_m: the start moves by up to this distance (uniform in a disc).
        heading_jitter_deg: the start heading changes by up to this much.
        phase_jitter_s: every moving obstacle starts up to this far into its motion.
    """

    start_jitter_m: NonNeg = 0.0
    heading_jitter_deg: NonNeg = 0.0
    phase_jitter_s: NonNeg = 0.0


def robot_section(value: Any) -> Any:
    """A ``robot`` section as a mapping: a preset name ``jackal`` becomes ``{preset: jackal}``.

    A mapping's ``preset`` (if any) must name a preset of :data:`fuzzydwa.config.ROBOT_PRESETS`;
    its other keys are :class:`~fuzzydwa.config.RobotConfig` fields (they override the
    preset's), each of its field's type (:func:`fuzzydwa.fields.field_problem`); their ranges
    are checked when the robot is built.

    Raises:
        ValueError: not a name or a mapping, an unknown preset or key (with a suggestion), or a
            value of the wrong type (a :class:`~fuzzydwa.fields.FieldValueError` naming it).
    """
    if isinstance(value, str):
        value = {"preset": value}
    if value is None:  # `robot:` with every key commented out: the defaults
        return {}
    if not isinstance(value, dict):
        raise ValueError(f"robot must be a preset name ({', '.join(sorted(ROBOT_PRESETS))}) or "
                         f"a mapping of robot settings, got {value!r}")
    if "preset" in value:
        try:
            robot_preset(value["preset"])
        except ConfigError as exc:
            raise ValueError(exc.message) from None
    return _fields_section(RobotConfig, value, "robot", extra=("preset",))


def _fields_section(cls: type[Any], value: Any, section: str, extra: tuple[str, ...] = ()
                    ) -> Any:
    """Check a mapping of ``cls``'s fields: known keys, each value of its field's type.

    An empty section (``window:`` with every key commented out) is the defaults.
    """
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ValueError(f"{section} must be a mapping of {section} settings, got {value!r}")
    problem = field_problem(cls, value, extra=extra)
    if problem is not None:
        raise FieldValueError(problem)
    return value


def window_section(value: Any) -> Any:
    """Check a ``window`` section: :class:`~fuzzydwa.config.WindowConfig` fields and types.

    Raises:
        ValueError: not a mapping, an unknown key (with a suggestion) or a value of the wrong
            type.
    """
    return _fields_section(WindowConfig, value, "window")


def sensor_section(value: Any) -> Any:
    """Check a ``sensor`` section: :class:`~fuzzydwa.config.SensorConfig` fields and types.

    Raises:
        ValueError: not a mapping, an unknown key (with a suggestion) or a value of the wrong
            type.
    """
    return _fields_section(SensorConfig, value, "sensor")


def recovery_section(value: Any) -> Any:
    """Check a ``recovery`` section (fields of the planners' ``RecoveryConfig``).

    Raises:
        ValueError: not a mapping, an unknown key (with a suggestion) or an invalid value.
    """
    if value is None:  # `recovery:` with every key commented out: the defaults
        return {}
    if not isinstance(value, dict):
        raise ValueError(f"recovery must be a mapping of recovery settings (e.g. "
                         f"{{enabled: false}}), got {value!r}")
    if not value:
        return value
    from fuzzydwa.planning.wrappers.recovery import recovery_config  # lazy: heavy

    try:
        recovery_config(value)  # unknown keys (with a suggestion), types and ranges
    except PlannerError as exc:
        raise ValueError(exc.message) from None
    return value


def motion_section(value: Any) -> Any:
    """Check a ``motion`` mapping: ``type`` names a registered motion, the rest its parameters.

    The motion is built once here (:data:`fuzzydwa.world.obstacles.MOTIONS` validates the keys
    and the motion its values), so a bad value fails when the file is read.

    Raises:
        ValueError: not a mapping, no or an unknown ``type`` (with a suggestion), an unknown or
            missing parameter, or a value the motion refuses.
    """
    from fuzzydwa.world.obstacles import MOTIONS  # lazy: keeps parsing light

    if not isinstance(value, dict):
        raise ValueError(f"motion must be a mapping with a 'type' ({', '.join(MOTIONS)}), "
                         f"got {value!r}")
    kind = value.get("type")
    if kind is None:
        raise ValueError(f"motion needs a 'type' (one of: {', '.join(MOTIONS)})")
    params = {k: v for k, v in value.items() if k != "type"}
    try:
        MOTIONS.build(str(kind), params)
    except FuzzyDWAError as exc:
        raise ValueError(exc.message) from None
    return value


@dataclass(frozen=True)
class JsonSchemaOf:
    """``Annotated`` marker: the JSON Schema of a key pydantic validates as a plain mapping.

    ``build`` makes it from the config dataclass or registry behind the key, only when a
    schema is asked for (``fuzzydwa schema``), so parsing never imports what it needs.
    """

    build: Callable[[], dict[str, Any]]

    def __get_pydantic_json_schema__(self, core_schema: Any, handler: Any) -> dict[str, Any]:
        """The schema ``build`` gives (pydantic's hook)."""
        return self.build()


def _preset_or_fields(presets: Iterable[str], fields: dict[str, Any], what: str
                      ) -> dict[str, Any]:
    """A preset name, or a mapping of settings over an optional ``preset``."""
    names = list(presets)
    over = dict(fields)
    over["properties"] = {"preset": {"enum": names, "description": f"the {what} preset the "
                                     f"other keys override"}, **fields["properties"]}
    return {"anyOf": [{"enum": names, "description": f"a {what} preset"}, over]}


def _or_empty(schema: dict[str, Any]) -> dict[str, Any]:
    """``schema`` or nothing (a section whose keys are all commented out: the defaults)."""
    alts = schema["anyOf"] if set(schema) == {"anyOf"} else [schema]
    return {"anyOf": [*alts, {"type": "null"}]}


def _robot_schema() -> dict[str, Any]:
    return _or_empty(_preset_or_fields(ROBOT_PRESETS, config_schema(RobotConfig), "robot"))


def _recovery_schema() -> dict[str, Any]:
    from fuzzydwa.planning.wrappers.recovery import RecoveryConfig

    return _or_empty(config_schema(RecoveryConfig))


def _realism_schema() -> dict[str, Any]:
    from fuzzydwa.sim.realism import REALISM_PRESETS, RealismConfig

    schema = _preset_or_fields(REALISM_PRESETS, config_schema(RealismConfig, skip=("name",)),
                               "realism")
    return {"anyOf": [*schema["anyOf"], {"type": "null"}]}


def _motion_schema() -> dict[str, Any]:
    """One alternative per registered motion: ``type`` and the motion's parameters."""
    import inspect

    from fuzzydwa.world.obstacles import MOTIONS

    alternatives = []
    for name in MOTIONS.names():
        factory = MOTIONS.get(name)
        hints = declared_types(factory)
        sig = inspect.signature(factory)
        props: dict[str, Any] = {"type": {"const": name}}
        for key in MOTIONS.parameters(name):
            prop = dict(json_type(hints.get(key, Any)))
            default = sig.parameters[key].default
            if default is not inspect.Parameter.empty:
                prop["default"] = default
            props[key] = prop
        alternatives.append({"title": f"motion {name}", "type": "object",
                             "description": doc_summary(factory), "additionalProperties": False,
                             "required": ["type", *MOTIONS.required(name)],
                             "properties": props})
    return {"anyOf": alternatives}


RobotSection = Annotated[dict[str, Any], BeforeValidator(robot_section),
                         JsonSchemaOf(_robot_schema)]
"""A ``robot`` key: a preset name or a mapping of robot settings (see :func:`robot_section`)."""
WindowSection = Annotated[dict[str, Any], BeforeValidator(window_section),
                          JsonSchemaOf(lambda: _or_empty(config_schema(WindowConfig)))]
"""A ``window`` key: a mapping of window settings (see :func:`window_section`)."""
SensorSection = Annotated[dict[str, Any], BeforeValidator(sensor_section),
                          JsonSchemaOf(lambda: _or_empty(config_schema(SensorConfig)))]
"""A ``sensor`` key: a mapping of sensor settings (see :func:`sensor_section`)."""
RecoverySection = Annotated[dict[str, Any], BeforeValidator(recovery_section),
                            JsonSchemaOf(_recovery_schema)]
"""A ``recovery`` key: a mapping of recovery settings (see :func:`recovery_section`)."""
MotionSection = Annotated[dict[str, Any], BeforeValidator(motion_section),
                          JsonSchemaOf(_motion_schema)]
"""A moving obstacle's ``motion``: ``{type: NAME, ...}`` (see :func:`motion_section`)."""
RealismSection = Annotated[str | dict[str, Any] | None, JsonSchemaOf(_realism_schema)]
"""A ``realism`` key: a preset name or a mapping over one (checked by
:func:`fuzzydwa.sim.realism.realism_config` where it is used)."""


class ScenarioSpec(_Strict):
    """A whole scenario file (see the module docstring for the layout).

    Attributes:
        name: the scenario's name, in tables and file names.
        description: one line shown by ``fuzzydwa scenarios`` and in reports.
        map: the static map: an empty area of ``size_m`` or a map ``file``.
        robot: a robot preset (``paper``, ``jackal``, ``jackal-rect``, ``limo-ackermann``,
            ``ridgeback``) or a mapping of robot settings, over ``preset`` when it names one.
        window: how the dynamic window is sampled and rolled out.
        sensor: the range sensor that finds the ``new`` obstacles.
        planner: the planner run when none is named (``fuzzydwa planners``).
        planner_params: parameters per planner name, e.g. ``{dwa: {weights: [0.8, 0.1,
            0.1]}}``.
        start: the robot's start pose.
        goal: the goal position.
        obstacles: known static obstacles, new ones seen only by the sensor, moving ones.
        randomize: how each seed varies the start and the moving obstacles.
        recovery: the recovery layer's settings (``{enabled: false}``: the bare planner).
        realism: what the robot knows and how its base moves: ``ideal``, ``typical``,
            ``harsh``, or a mapping over a preset such as ``{preset: typical, latency_s:
            0.15}``.
        time_limit_s: simulated time before a run counts as a timeout (s).
        seed: the seed a run uses when none is given.
    """

    name: str
    description: str = ""
    map: MapSpec
    robot: RobotSection = {}
    window: WindowSection = {}
    sensor: SensorSection = {}
    planner: str = "fuzzy-dwa"
    planner_params: dict[str, dict[str, Any]] = {}
    start: PoseSpec
    goal: PointSpec
    obstacles: ObstaclesSpec = ObstaclesSpec()
    randomize: RandomizeSpec = RandomizeSpec()
    recovery: RecoverySection = {}
    realism: RealismSection = None
    time_limit_s: Positive = 120.0
    seed: int = 0


# ---------------------------------------------------------------------------------------------
# Parsing with locations
# ---------------------------------------------------------------------------------------------

def line_of(node: yaml.Node | None, loc: tuple[int | str, ...]) -> int | None:
    """1-based line of the YAML node at ``loc`` (or of its deepest existing parent)."""
    line = node.start_mark.line + 1 if node is not None else None
    for part in loc:
        if isinstance(node, yaml.MappingNode):
            nxt = None
            for k, v in node.value:
                if k.value == str(part):
                    nxt = v
                    line = k.start_mark.line + 1
                    break
            if nxt is None:
                break
            node = nxt
        elif isinstance(node, yaml.SequenceNode) and isinstance(part, int) \
                and part < len(node.value):
            node = node.value[part]
            line = node.start_mark.line + 1
        else:
            break
    return line


def _unknown_key(msg: str) -> str | None:
    """The key an "unknown key 'x'" or a registry's "has no parameter 'x'" message names."""
    if msg.startswith("unknown key '"):
        return msg.split("'")[1]
    if " has no parameter '" in msg:
        return msg.split(" has no parameter '", 1)[1].split("'", 1)[0]
    return None


_TYPE_WORDS: dict[str, str] = {
    "float_parsing": "a number", "float_type": "a number", "finite_number": "a finite number",
    "int_parsing": "an integer", "int_type": "an integer", "int_from_float": "an integer",
    "bool_parsing": "true or false", "bool_type": "true or false", "string_type": "a string",
    "list_type": "a list", "tuple_type": "a list", "dict_type": "a mapping",
    "model_type": "a mapping", "model_attributes_type": "a mapping", "none_required": "null",
}
"""Pydantic's type errors in the words of :func:`fuzzydwa.fields.describe_type`."""

_UNION_TAG = re.compile(r"^(?:constrained-|function-|lax-|json-|[a-z]+\[)|^(?:float|int|str|bool|"
                        r"none|list|tuple|dict)$")
"""A pydantic location part naming a member of a union (``constrained-float``), not a key."""


def _type_message(errors: list[Any], loc: tuple[Any, ...]) -> str | None:
    """``must be a number or a list (m/s), got 'fast'``: pydantic's type errors in our words.

    The errors at ``loc`` are one per member of a union; None when they are not all type
    errors.
    """
    words: list[str] = []
    for e in errors:
        if tuple(p for p in e["loc"] if not _UNION_TAG.match(str(p))) != loc:
            continue
        kind = e["type"]
        if kind in _TYPE_WORDS:
            words.append(_TYPE_WORDS[kind])
        elif kind in ("too_short", "too_long") and "expected" not in (e.get("ctx") or {}):
            words.append("a list of another length")
        elif kind in ("too_short", "too_long"):
            words.append(f"a list of {e['ctx']['expected']} items")
        else:
            return None
    if not words:
        return None
    unit = unit_of(str(loc[-1])) if loc else None
    value = errors[0].get("input")
    text = repr(value) if len(repr(value)) <= 60 else repr(value)[:57] + "..."
    return (f"must be {' or '.join(dict.fromkeys(words))}{f' ({unit})' if unit else ''}, "
            f"got {text}")


def _format_error(exc: ValidationError, source: str, root: yaml.Node | None) -> ScenarioError:
    errors = exc.errors()
    err = errors[0]
    loc = tuple(p for p in err["loc"] if not _UNION_TAG.match(str(p)))
    path = ".".join(str(p) for p in loc)
    msg = str(err["msg"]).removeprefix("Value error, ")
    # An error about one key of a section points at the mapping that holds the key: name the
    # key's line.
    cause = (err.get("ctx") or {}).get("error")
    key = cause.key if isinstance(cause, FieldValueError) else _unknown_key(msg)
    typed = _type_message(list(errors), loc) if key is None else None
    if typed is not None:
        msg = typed
    if key is not None:
        loc = (*loc, key)
    line = line_of(root, loc)
    where = f"{source}:{line}" if line else source
    if err["type"] == "missing":
        msg = "missing required key"
    return ScenarioError(f"{path}: {msg}" if path else msg, where)


def parse_scenario(data: Any, source: str = "<scenario>", root: yaml.Node | None = None
                   ) -> ScenarioSpec:
    """Validate a parsed YAML document.

    Raises:
        ScenarioError: the first problem, with its key path and line.
    """
    if not isinstance(data, dict):
        raise ScenarioError("a scenario must be a YAML mapping", source)
    try:
        return ScenarioSpec.model_validate(data)
    except ValidationError as exc:
        raise _format_error(exc, source, root) from None


def load_scenario_file(path: str | Path) -> ScenarioSpec:
    """Read and validate a scenario YAML file.

    Raises:
        ScenarioError: missing file, malformed YAML or an invalid scenario.
    """
    return read_scenario_file(path)[0]


def read_yaml(path: str | Path, error: type[FuzzyDWAError], what: str
              ) -> tuple[Any, yaml.Node | None]:
    """Parse a YAML file into data and its node tree (for line numbers).

    Raises:
        error: the file is missing (``"<what> file not found"``) or malformed, with its line.
    """
    p = Path(path)
    if not p.is_file():
        raise error(f"{what} file not found", str(p))
    st = p.stat()
    text = _parse_yaml(str(p.resolve()), st.st_mtime_ns, st.st_size)
    if isinstance(text, _YamlProblem):
        where = f"{p}:{text.line}" if text.line is not None else str(p)
        raise error(f"malformed YAML: {text.message}", where)
    data, root = text
    return copy.deepcopy(data), root  # the memo's data stays as parsed; callers may change theirs


@dataclass(frozen=True)
class _YamlProblem:
    """Why a file did not parse (memoised like a parse: the same file gives the same error)."""

    message: str
    line: int | None


@functools.lru_cache(maxsize=64)
def _parse_yaml(resolved: str, mtime_ns: int, size: int
                ) -> tuple[Any, yaml.Node | None] | _YamlProblem:
    """The data and node tree of the file at ``resolved``, as it is at (``mtime_ns``, ``size``).

    A pure memo: a campaign or a comparison reads the same scenario file once per run, and the
    key changes whenever the file does. :func:`read_yaml` hands out copies of the data.
    """
    del mtime_ns, size  # the key only: a changed file is another entry
    text = Path(resolved).read_text()
    try:
        if _FAST_LOADER is not None:
            try:  # libyaml's parser; the same nodes and data as PyYAML's own
                root = yaml.compose(text, Loader=_FAST_LOADER)
                data = yaml.load(text, Loader=_FAST_LOADER)  # noqa: S506 - a safe loader
            except yaml.YAMLError:  # malformed: PyYAML's own parser words the error
                root = yaml.compose(text)
                data = yaml.safe_load(text)
        else:
            root = yaml.compose(text)
            data = yaml.safe_load(text)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        return _YamlProblem(str(exc.problem), mark.line + 1 if mark is not None else None)
    except yaml.YAMLError as exc:
        return _YamlProblem(str(exc), None)
    dup = duplicate_key(root)
    if dup is not None:
        return _YamlProblem(f"duplicate key {dup[0]!r}", dup[1])
    return data, root


_FAST_LOADER: Any = getattr(yaml, "CSafeLoader", None)


def read_scenario_file(path: str | Path) -> tuple[ScenarioSpec, yaml.Node | None]:
    """Like :func:`load_scenario_file`, also returning the YAML node tree (for line numbers)."""
    data, root = read_yaml(path, ScenarioError, "scenario")
    return parse_scenario(data, str(path), root), root


_line_of = line_of  # former private name, kept for callers inside the package
