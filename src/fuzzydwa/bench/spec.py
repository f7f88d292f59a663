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
(:mod:`fuzzydwa.planning.wrappers.recovery`) unless the campaign's ``recovery`` or a planner entry's
``params: {recovery: ...}`` says ``enabled: false``.

Relative paths are resolved against the campaign file's directory. A ``fuzzy-dwa`` entry's
``params: {controller: FILE}`` (a fuzzy controller YAML, e.g. what ``fuzzydwa tune`` writes) is
read when the campaign is loaded and stored inline, so the controller's content is part of the
variant's parameters and hash. A source's own
``time_limit_s`` wins over the campaign's, which wins over the kind's default (BARN 100 s, random
and map sources 120 s, a scenario file its own). Each source kind's keys are documented on its
model in :mod:`fuzzydwa.scenario.kinds` (:class:`~fuzzydwa.scenario.kinds.ScenarioSourceSpec`,
``RandomSourceSpec``, ``BarnSourceSpec``, ``MapSourceSpec``).
"""

from __future__ import annotations

import dataclasses
import itertools
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import yaml
from pydantic import Field, SerializeAsAny, ValidationError, field_validator, model_validator

from fuzzydwa.errors import FuzzyDWAError, PlannerError
from fuzzydwa.names import stable_hash
from fuzzydwa.registry import suggest
from fuzzydwa.scenario.kinds import (
    SOURCE_KINDS,
    Positive,
    _check_selection,
    _SourceBase,
    source_model,
)
from fuzzydwa.scenario.schema import (
    RealismSection,
    RecoverySection,
    _format_error,
    _Strict,
    read_yaml,
)
from fuzzydwa.scenario.schema import line_of as _line_of
from fuzzydwa.scenario.selection import Selection, expand_selection

__all__ = [
    "CampaignError",
    "PlannerEntry",
    "PlannerVariant",
    "CampaignSpec",
    "Campaign",
    "parse_campaign",
    "load_campaign_file",
]


class CampaignError(FuzzyDWAError):
    """A campaign file, a results database or a cluster address is unusable."""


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
            from fuzzydwa.planning.presets.fuzzy_dwa import load_controller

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
    from fuzzydwa.planning.presets.factory import make_planner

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

