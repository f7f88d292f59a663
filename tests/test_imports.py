"""The package's import graph has no cycle and keeps the layer order of docs/design.md.

Every ``import`` of a fuzzydwa module counts, at module level, inside functions (lazy imports)
and under ``TYPE_CHECKING`` alike. :data:`LAYERS` declares the layer of every module, bottom up
(by package, ``pkg.*``, or by exact name); a module imports only from its own layer or below,
and a module no entry declares fails, so a new module must be given its place.

A registry that names the modules of its built-in parts as strings (fuzzydwa.registry) is how a
contract refers to its implementations without importing them; those names are checked too:
each must be a module, in the registry's own package or at or below its layer.
"""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"


def _modules() -> dict[str, Path]:
    out = {}
    for p in SRC.joinpath("fuzzydwa").rglob("*.py"):
        parts = p.relative_to(SRC).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = p
    return out


def _targets(module: str, path: Path, node: ast.Import | ast.ImportFrom,
             mods: dict[str, Path]) -> list[str]:
    if isinstance(node, ast.Import):
        names = [a.name for a in node.names]
    else:
        base = node.module or ""
        if node.level:
            pkg = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
            pkg = pkg[:len(pkg) - node.level + 1]
            base = ".".join([*pkg, base] if base else pkg)
        # ``from pkg import sub`` imports the submodule when there is one
        names = [f"{base}.{a.name}" if f"{base}.{a.name}" in mods else base for a in node.names]
    out = []
    for n in names:
        while n and n not in mods:
            n = n.rpartition(".")[0]
        if n and n != module:
            out.append(n)
    return out


def import_graph() -> dict[str, set[str]]:
    """``{module: modules it imports}`` over the fuzzydwa package."""
    mods = _modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for m, p in mods.items():
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import | ast.ImportFrom):
                graph[m].update(_targets(m, p, node, mods))
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


LAYERS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("base", ("fuzzydwa", "fuzzydwa.errors", "fuzzydwa.names", "fuzzydwa.fields",
              "fuzzydwa.registry", "fuzzydwa.config", "fuzzydwa.compiled")),
    ("world", ("fuzzydwa.world.*",)),
    ("perception", ("fuzzydwa.perception.*",)),
    ("robot", ("fuzzydwa.robot",)),
    ("planning core", ("fuzzydwa.planning.core.*",)),
    ("route", ("fuzzydwa.planning.route.*",)),
    ("planning parts", ("fuzzydwa.planning.parts.*", "fuzzydwa.fuzzy")),
    ("compiled cycle", ("fuzzydwa.planning.fused.*",)),
    ("planner wrappers", ("fuzzydwa.planning.wrappers.*",)),
    ("planners", ("fuzzydwa.planning", "fuzzydwa.planning.presets.*",
                  "fuzzydwa.planning.mppi.*")),
    ("simulation", ("fuzzydwa.sim.*",)),
    ("scenarios", ("fuzzydwa.scenario.*",)),
    ("outputs", ("fuzzydwa.viz.*", "fuzzydwa.export.*", "fuzzydwa.gym.*", "fuzzydwa.ros2.*",
                 "fuzzydwa.irsim")),
    ("study layer", ("fuzzydwa.study.*",)),
    ("studies", ("fuzzydwa.compare.*", "fuzzydwa.bench.*")),
    ("tuning", ("fuzzydwa.tune.*",)),
    ("interface", ("fuzzydwa.schemas", "fuzzydwa.commands.*", "fuzzydwa.cli")),
)
"""Layers, bottom up, as docs/design.md's module map lists them: ``pkg.*`` is the package and
every module in it (the longest matching entry wins), a plain name that module alone."""


def layer_of(module: str, layers: tuple[tuple[str, tuple[str, ...]], ...] = LAYERS
             ) -> int | None:
    """Index of ``module``'s layer in ``layers``; None when no entry declares it."""
    best: tuple[int, int] | None = None  # (length of the entry, layer index)
    for i, (_, entries) in enumerate(layers):
        for e in entries:
            pkg = e.removesuffix(".*")
            hit = module == pkg or (e.endswith(".*") and module.startswith(pkg + "."))
            if hit and (best is None or len(pkg) > best[0]):
                best = (len(pkg), i)
    return None if best is None else best[1]


def registry_builtins() -> dict[str, set[str]]:
    """``{module: module names its registries import by string}`` (``Registry(builtin=...)``)."""
    out: dict[str, set[str]] = {}
    for m, p in _modules().items():
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "Registry":
                for kw in node.keywords:
                    if kw.arg == "builtin":
                        out.setdefault(m, set()).update(
                            c.value for c in ast.walk(kw.value)
                            if isinstance(c, ast.Constant) and isinstance(c.value, str))
    return out


def upward(graph: dict[str, set[str]], layer: dict[str, int]) -> list[str]:
    """Every edge from a module to one of a higher layer, as ``"a -> b"``."""
    return sorted(f"{a} -> {b}" for a, targets in graph.items() for b in targets
                  if layer[b] > layer[a])


def test_the_layer_checker_finds_an_upward_edge():
    layers = (("low", ("p.low.*",)), ("high", ("p.high.*", "p.top")))
    assert [layer_of(m, layers) for m in ("p.low", "p.low.a", "p.high.b", "p.top", "p.x")] \
        == [0, 0, 1, 1, None]
    assert upward({"p.low.a": {"p.high.b"}, "p.high.b": {"p.low.a"}},
                  {"p.low.a": 0, "p.high.b": 1}) == ["p.low.a -> p.high.b"]


def test_every_module_has_a_layer():
    assert [m for m in sorted(_modules()) if layer_of(m) is None] == []


def _layers() -> dict[str, int]:
    out = {m: layer_of(m) for m in _modules()}
    assert [m for m, i in out.items() if i is None] == []
    return {m: i for m, i in out.items() if i is not None}


def test_no_module_imports_a_higher_layer():
    assert upward(import_graph(), _layers()) == []


def test_registries_name_modules_of_their_own_package_or_below():
    layer = _layers()
    found = registry_builtins()
    assert "fuzzydwa.scenario.sources" in found["fuzzydwa.scenario.build"]  # REFERENCES
    bad = []
    for m, names in found.items():
        for b in sorted(names):
            own = m.split(".")[:2] == b.split(".")[:2]
            if b not in layer or not (own or layer[b] <= layer[m]):
                bad.append(f"{m} -> {b}")
    assert bad == []


def test_the_module_map_lists_the_layers_in_order():
    text = (SRC.parent / "docs" / "design.md").read_text(encoding="utf-8")
    section = text.split("## Module map and contracts", 1)[1].split("\n## ", 1)[0]
    rows = [ln.split("|")[1].strip() for ln in section.splitlines()
            if ln.startswith("| ") and not ln.startswith("| layer ")]
    assert rows == [name for name, _ in LAYERS]


def test_the_checker_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_the_graph_sees_lazy_and_relative_imports():
    g = import_graph()
    assert "fuzzydwa.planning.core.parts" in g["fuzzydwa.planning.presets.local"]  # module level
    # compare draws its figures with an import inside a function
    assert "fuzzydwa.viz.plots" in g["fuzzydwa.compare.runner"]
    assert len(g) > 50


def test_the_package_has_no_import_cycle():
    assert cycles(import_graph()) == []


def _reach(graph: dict[str, set[str]], start: str) -> set[str]:
    seen, todo = set(), [start]
    while todo:
        for w in graph[todo.pop()]:
            if w not in seen:
                seen.add(w)
                todo.append(w)
    return seen


def test_the_simulator_does_not_import_the_recovery_layer():
    # The simulator records Decision.mode through the Decision contract's MODE_CODES; the
    # recovery layer is a planner's, above it. (Found by name: the planning package's layout
    # may nest it.)
    g = import_graph()
    sim = next(m for m in g if m.endswith("sim.simulator"))
    recovery = [m for m in g if m.startswith("fuzzydwa.planning") and m.endswith(".recovery")]
    assert recovery
    assert not _reach(g, sim) & set(recovery)
    assert _reach({"a": {"b"}, "b": {"c"}, "c": set()}, "a") == {"b", "c"}
