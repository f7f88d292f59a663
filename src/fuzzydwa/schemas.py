"""The scenario and campaign files as JSON Schema, and their reference page.

Both schemas come from the pydantic models that read the files
(:class:`~fuzzydwa.scenario.schema.ScenarioSpec`, :class:`~fuzzydwa.bench.spec.CampaignSpec`
and the entry model of every registered source kind); the sections pydantic sees as mappings
(robot, window, sensor, recovery, realism, a moving obstacle's motion) from the config
dataclasses and registries behind them (:class:`~fuzzydwa.scenario.schema.JsonSchemaOf`).
Descriptions are the models' ``Attributes:`` docstrings, units the names' suffixes
(:data:`fuzzydwa.fields.UNITS`), ranges the models' constraints.

``fuzzydwa schema scenario`` prints one; ``fuzzydwa schema --docs docs`` writes
``docs/schema/{scenario,campaign}.schema.json`` and ``docs/scenarios.md`` (:func:`markdown`),
which a test keeps equal to what this module generates.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

from fuzzydwa.fields import human
from fuzzydwa.names import unit_of

__all__ = ["SCHEMA_DIALECT", "scenario_schema", "campaign_schema", "markdown", "doc_files",
           "write_docs"]

SCHEMA_DIALECT = "https://json-schema.org/draft/2020-12/schema"


def _finish(schema: dict[str, Any], title: str, description: str) -> dict[str, Any]:
    return {"$schema": SCHEMA_DIALECT, "title": title, "description": description,
            **{k: v for k, v in schema.items() if k not in ("title", "description")}}


def scenario_schema() -> dict[str, Any]:
    """The JSON Schema of a scenario file."""
    from fuzzydwa.scenario.schema import ScenarioSpec

    return _finish(ScenarioSpec.model_json_schema(), "fuzzydwa scenario",
                   "A fuzzydwa scenario file (`fuzzydwa run FILE.yaml`; start one with "
                   "`fuzzydwa new world FILE.yaml`).")


def campaign_schema() -> dict[str, Any]:
    """The JSON Schema of a campaign file: each source one of the registered kinds' entries."""
    from pydantic.json_schema import models_json_schema

    from fuzzydwa.bench.spec import CampaignSpec
    from fuzzydwa.scenario.kinds import SOURCE_KINDS

    models = list(dict.fromkeys(SOURCE_KINDS.get(k).spec_model for k in SOURCE_KINDS.names()))
    _, top = models_json_schema([(m, "validation") for m in (CampaignSpec, *models)],
                                ref_template="#/$defs/{model}")
    defs = top["$defs"]
    schema = defs.pop("CampaignSpec")
    defs.pop("_SourceBase", None)
    sources = schema["properties"]["sources"]
    sources["items"] = {"anyOf": [{"$ref": f"#/$defs/{m.__name__}"} for m in models]}
    planners = schema["properties"]["planners"]  # a bare name is short for {name: NAME}
    planners["items"] = {"anyOf": [{"type": "string", "description": "a registered planner "
                                    "name"}, planners["items"]]}
    schema["$defs"] = defs
    return _finish(schema, "fuzzydwa campaign",
                   "A fuzzydwa campaign file: planners x sources x seeds "
                   "(`fuzzydwa bench FILE.yaml --db RESULTS.sqlite`).")


# ---------------------------------------------------------------------------------------------
# The reference page
# ---------------------------------------------------------------------------------------------

def _key(s: dict[str, Any]) -> str:
    """An object schema's identity: the same keys generated twice are one section.

    The description is left out: a section under another key's words is the same section.
    """
    return json.dumps({k: v for k, v in s.items() if k != "description"}, sort_keys=True)


def _type_of(alt: dict[str, Any]) -> str | None:
    """The ``type`` an alternative of a union is chosen by (``barn``, ``ros, movingai``)."""
    t = alt.get("properties", {}).get("type", {})
    return t.get("const") or (", ".join(t["enum"]) if "enum" in t else None)


class _Page:
    """Sections of a schema, one per object with keys, in the order a reader meets them."""

    def __init__(self, schema: dict[str, Any], prefix: str, before: _Page | None = None) -> None:
        self.defs: dict[str, Any] = schema.get("$defs", {})
        self.prefix = prefix
        self.before = before  # a page whose sections this one links to instead of repeating
        self.objects: dict[str, dict[str, Any]] = {}
        self.paths: dict[str, list[str]] = {}
        self._visit(schema, prefix)

    def resolve(self, s: dict[str, Any]) -> dict[str, Any]:
        ref = s.get("$ref")
        return self.defs[ref.rsplit("/", 1)[1]] if ref else s

    def anchor(self, s: dict[str, Any]) -> str:
        if self.before is not None and _key(s) in self.before.objects:
            return self.before.anchor(s)
        return re.sub(r"[^a-z0-9_]+", "-", self.paths[_key(s)][0].lower()).strip("-")

    def known(self, s: dict[str, Any]) -> bool:
        key = _key(s)
        return key in self.objects or (self.before is not None and self.before.known(s))

    def _visit(self, s: dict[str, Any], path: str) -> None:
        s = self.resolve(s)
        if "properties" in s:
            key = _key(s)
            if self.before is not None and self.before.known(s):
                return
            if key in self.objects:
                if path not in self.paths[key]:
                    self.paths[key].append(path)
                return
            self.objects[key] = s
            self.paths[key] = [path]
            for name, prop in s["properties"].items():
                self._visit(prop, f"{path}.{name}" if path else name)
            return
        for alt in s.get("anyOf", []):
            alt = self.resolve(alt)
            kind = _type_of(alt)
            self._visit(alt, f"{path} (type: {kind})" if kind else path)
        if "items" in s:
            self._visit(s["items"], f"{path}[]")
        for item in s.get("prefixItems", []):
            self._visit(item, f"{path}[]")

    def type_text(self, s: dict[str, Any]) -> str:
        s = self.resolve(s) if "$ref" in s else s
        if self.known(s):
            kind = _type_of(s)
            return f"[{f'type {kind}' if kind else 'mapping'}](#{self.anchor(s)})"
        if "const" in s:
            return f"`{s['const']}`"
        if "enum" in s:
            return "one of " + ", ".join(f"`{v}`" for v in s["enum"])
        if "anyOf" in s:
            alts = [a for a in s["anyOf"] if a.get("type") != "null"]
            text = " or ".join(dict.fromkeys(self.type_text(a) for a in alts))
            return text + (" or null" if len(alts) < len(s["anyOf"]) else "")
        kind = s.get("type")
        if kind == "array" and "prefixItems" in s:
            return "[" + ", ".join(self.type_text(i) for i in s["prefixItems"]) + "]"
        if kind == "array":
            return f"list of {self.type_text(s['items'])}" if "items" in s else "list"
        if kind == "object":
            return "mapping"
        return {"number": "number", "integer": "integer", "string": "string",
                "boolean": "true/false", "null": "null"}.get(str(kind), "any")


def _range(s: dict[str, Any]) -> str:
    """``> 0``, ``≥ 0``, ``[0, 1)``, ... from the constraints of ``s`` (or of its numbers)."""
    for alt in [s, *s.get("anyOf", []), *s.get("prefixItems", []), s.get("items", {})]:
        lo = ("≥", alt["minimum"]) if "minimum" in alt else \
            (">", alt["exclusiveMinimum"]) if "exclusiveMinimum" in alt else None
        hi = ("≤", alt["maximum"]) if "maximum" in alt else \
            ("<", alt["exclusiveMaximum"]) if "exclusiveMaximum" in alt else None
        if lo and hi:
            left, right = "[" if lo[0] == "≥" else "(", "]" if hi[0] == "≤" else ")"
            return f"{left}{lo[1]:g}, {hi[1]:g}{right}"
        if lo or hi:
            op, v = lo or hi  # type: ignore[misc]
            return f"{op} {v:g}"
    return ""


def _cell(text: Any) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _default(name: str, s: dict[str, Any], required: bool) -> str:
    if required:
        return "**required**"
    if "default" not in s:
        return ""
    value = s["default"]
    if isinstance(value, float) and unit_of(name) in ("rad", "rad/s", "rad/s²"):
        return f"`{value:.6g}` ({human(name, value).split(' (')[1]}"  # degrees beside radians
    if isinstance(value, float):
        return f"`{value:.6g}`"
    return f"`{json.dumps(value, ensure_ascii=False)}`"


def _sections(page: _Page) -> list[str]:
    prefix = page.prefix
    out: list[str] = []
    for key, s in page.objects.items():
        paths = page.paths[key]
        heading = f"`{paths[0]}`" if paths[0] != prefix else f"The {prefix} file"
        out.append(f'<a id="{page.anchor(s)}"></a>\n\n### {heading}\n')
        if len(paths) > 1:
            out.append("Also: " + ", ".join(f"`{p}`" for p in paths[1:]) + ".\n")
        if s.get("description"):
            out.append(f"{s['description']}\n")
        out.append("| key | type | unit | default | range | description |")
        out.append("|---|---|---|---|---|---|")
        required = set(s.get("required", []))
        for name, prop in s["properties"].items():
            out.append("| " + " | ".join(_cell(c) for c in (
                f"`{name}`", page.type_text(prop), unit_of(name) or "",
                _default(name, prop, name in required), _range(prop),
                prop.get("description", page.resolve(prop).get("description", "")))) + " |")
        out.append("")
    return out


def markdown() -> str:
    """``docs/scenarios.md``: every key of scenario and campaign files, with units and ranges."""
    scenario = _Page(scenario_schema(), "scenario")
    lines = [
        "# Scenario and campaign files",
        "",
        "<!-- Generated by `fuzzydwa schema --docs docs` from the models that read the files "
        "(src/fuzzydwa/schemas.py); a test fails when it is out of date. Do not edit. -->",
        "",
        "Both kinds of file are YAML. Every key is checked when a file is read: an unknown key "
        "is refused with the closest known one, a value of the wrong type or out of its range "
        "with the key and its line. Units are in the names (`_m` metres, `_s` seconds, `_mps` "
        "m/s, `_radps` rad/s, `_mps2` m/s², `_radps2` rad/s², `_deg` degrees).",
        "",
        "Start a scenario with `fuzzydwa new world NAME.yaml` (a commented file with every "
        "section; `--from trap-c` copies a bundled one, `--map FILE.yaml` puts it on a map). "
        "The JSON Schemas `docs/schema/scenario.schema.json` and "
        "`docs/schema/campaign.schema.json` (also `fuzzydwa schema scenario|campaign`) let an "
        "editor check and complete these files, e.g. with the YAML language server's first "
        "line `# yaml-language-server: $schema=PATH/scenario.schema.json`.",
        "",
        "## Scenario files",
        "",
        *_sections(scenario),
        "## Campaign files",
        "",
        "Relative paths in a campaign (maps, BARN folders, scenario files, controllers) are "
        "resolved against the campaign file's folder.",
        "",
        *_sections(_Page(campaign_schema(), "campaign", before=scenario)),
    ]
    return "\n".join(lines).rstrip() + "\n"


def doc_files() -> dict[str, str]:
    """The generated documentation files, by path relative to the docs folder."""
    return {
        "schema/scenario.schema.json": json.dumps(scenario_schema(), indent=2,
                                                  ensure_ascii=False) + "\n",
        "schema/campaign.schema.json": json.dumps(campaign_schema(), indent=2,
                                                  ensure_ascii=False) + "\n",
        "scenarios.md": markdown(),
    }


def write_docs(docs_dir: str | Path) -> list[Path]:
    """Write :func:`doc_files` under ``docs_dir``; return the paths written."""
    out = []
    for rel, text in doc_files().items():
        path = Path(docs_dir) / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
        out.append(path)
    return out
