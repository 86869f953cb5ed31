"""The package's import graph, read from the source (function-level imports included): no cycles, and the
layers point one way (measurement code depends on the library, never the reverse)."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


def _modules() -> dict[str, Path]:
    out = {}
    for path in (ROOT / "app").rglob("*.py"):
        parts = path.relative_to(ROOT).with_suffix("").parts
        out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def import_graph() -> dict[str, set[str]]:
    """module -> the app modules it imports anywhere in its file (`from pkg import name` counts as pkg.name
    where that is a module, else as pkg)."""
    modules = _modules()
    graph = {m: set() for m in modules}
    for module, path in modules.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                targets = [f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in modules else node.module
                           for a in node.names]
            else:
                continue
            for target in targets:
                while target and target not in modules:
                    target = target.rpartition(".")[0]
                if target and target != module:
                    graph[module].add(target)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on_stack, found = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def test_the_checker_finds_a_cycle():
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": set()}) == []


def test_no_import_cycle():
    assert cycles(import_graph()) == []


def _in(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


#: (importer package, imported package): edges that must not exist
FORBIDDEN = [
    *[(low, "app.measure") for low in ("app.model", "app.reference", "app.gpu", "app.output", "app.view")],
    *[(low, "app.cli") for low in ("app.model", "app.reference", "app.gpu", "app.output", "app.view",
                                   "app.measure", "app.flags")],
    *[("app.reference", high) for high in ("app.gpu", "app.output", "app.view")],
    ("app.model", "app.gpu"),
]


@pytest.mark.parametrize("importer,imported", FORBIDDEN)
def test_layers_point_one_way(importer, imported):
    edges = [(m, t) for m, targets in import_graph().items() if _in(m, importer) for t in targets if _in(t, imported)]
    assert edges == []
