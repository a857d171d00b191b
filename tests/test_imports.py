"""The first-party packages import one way: no cycle, and the layers never reach up.

The graph is read from the source with :mod:`ast` (module-level ``import`` and ``from`` statements,
those inside ``if``/``try`` blocks at module level included; imports inside functions and classes,
kept lazy on purpose for optional dependencies, are not edges).  Layering, bottom to top:
``hsa_theory`` -> ``hsa_full`` -> ``analysis`` / ``paper_figs``.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("hsa_theory", "hsa_full", "analysis", "paper_figs")
FORBIDDEN = {"hsa_theory": ("hsa_full", "analysis", "paper_figs"), "hsa_full": ("analysis", "paper_figs")}


def _modules() -> dict[str, Path]:
    """Dotted name -> source file of every first-party module (a package is its ``__init__``)."""
    out = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            parts = list(path.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def _top_level_imports(tree: ast.Module):
    """Import statements run when the module is imported: top level and inside module-level blocks."""
    todo = list(tree.body)
    while todo:
        node = todo.pop(0)
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        elif isinstance(node, ast.If):
            test = node.test
            if (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
                    isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"):
                todo.extend(node.orelse)  # type-only imports never run
            else:
                todo.extend(node.body + node.orelse)
        elif isinstance(node, ast.Try):
            todo.extend(node.body + node.orelse + node.finalbody + [s for h in node.handlers for s in h.body])
        elif isinstance(node, (ast.With, ast.For, ast.While)):
            todo.extend(node.body)


def import_graph() -> dict[str, set[str]]:
    """Module -> first-party modules its import executes (the most specific one named)."""
    mods = _modules()
    graph: dict[str, set[str]] = {name: set() for name in mods}

    def target(name: str) -> str | None:
        while name and name not in mods:  # ``import a.b.thing`` of a non-module attribute -> a.b
            name = name.rpartition(".")[0]
        return name or None

    for name, path in mods.items():
        is_pkg = path.name == "__init__.py"
        tree = ast.parse(path.read_text(), str(path))
        for node in _top_level_imports(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                if node.level:
                    base = name.split(".") if is_pkg else name.split(".")[:-1]
                    base = base[:len(base) - (node.level - 1)]
                    stem = ".".join(base + ([node.module] if node.module else []))
                else:
                    stem = node.module
                names = [f"{stem}.{a.name}" if f"{stem}.{a.name}" in mods else stem for a in node.names]
            for n in names:
                t = target(n)
                if t is not None and t != name:
                    graph[name].add(t)
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle as ``[a, b, ..., a]``, or ``None``."""
    state: dict[str, int] = {}  # 1 on the stack, 2 done
    stack: list[str] = []

    def visit(u: str) -> list[str] | None:
        state[u] = 1
        stack.append(u)
        for v in sorted(graph[u]):
            if state.get(v) == 1:
                return stack[stack.index(v):] + [v]
            if v not in state:
                found = visit(v)
                if found:
                    return found
        stack.pop()
        state[u] = 2
        return None

    for u in sorted(graph):
        if u not in state:
            found = visit(u)
            if found:
                return found
    return None


def test_graph_is_read():
    g = import_graph()
    assert "hsa_theory.grid" in g["hsa_theory.solve"]
    assert {"hsa_theory.solve", "hsa_theory.decisions"} <= g["hsa_theory.verify"]
    assert "hsa_theory._numba_cache" in g["hsa_theory"]


def test_no_import_cycle():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_find_cycle_reports_modules():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


@pytest.mark.parametrize("low", sorted(FORBIDDEN))
def test_layering(low):
    bad = sorted(f"{m} -> {t}" for m, ts in import_graph().items() if m.split(".")[0] == low
                 for t in ts if t.split(".")[0] in FORBIDDEN[low])
    assert not bad, f"{low} imports a higher layer: " + ", ".join(bad)


def test_hsa_theory_imports_at_top():
    """Inside ``hsa_theory`` no function imports a sibling module (the old way round a cycle)."""
    bad = []
    for path in sorted((ROOT / "hsa_theory").glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                for inner in ast.walk(node):
                    if isinstance(inner, ast.ImportFrom) and (inner.level or (inner.module or "").startswith("hsa_")):
                        bad.append(f"{path.name}:{inner.lineno} {node.name}")
    assert not bad, "function-level first-party imports: " + ", ".join(bad)
