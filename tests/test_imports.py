"""The package's import graph has no cycle: every ``import`` of a fuzzydwa module counts, at
module level, inside functions (lazy imports) and under ``TYPE_CHECKING`` alike.

A registry that names the modules of its built-in parts as strings (fuzzydwa.registry) is how a
contract refers to its implementations without importing them.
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


def test_the_checker_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_the_graph_sees_lazy_and_relative_imports():
    g = import_graph()
    assert "fuzzydwa.planning.parts" in g["fuzzydwa.planning.local"]  # module level
    # compare draws its figures with an import inside a function
    assert "fuzzydwa.viz.plots" in g["fuzzydwa.experiments.compare"]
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
