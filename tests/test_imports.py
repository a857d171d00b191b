"""The first-party packages import one way: no cycle at import time, and no layer ever reaches up.

The graph is read from the source with :mod:`ast`.  Two readings:

* :func:`import_graph` with ``lazy=False``: the imports that run when a module is imported (module level, and
  inside module-level ``if``/``try``/``with`` blocks); the cycle test reads this one;
* with ``lazy=True`` (the layering tests): every ``import`` and ``from`` anywhere in the module, inside functions
  and classes too (an import kept lazy for start-up time is still an edge), except those under
  ``if TYPE_CHECKING:`` (they never run).

Layers, bottom to top (:func:`layer`), expressed by package prefixes:
``hsa_theory`` -> ``hsa_full.core`` -> ``hsa_full.objects`` -> the domains ``hsa_full.upright``,
``hsa_full.bottles``, ``hsa_full.sixdof`` -> ``hsa_full.agents`` -> ``analysis`` -> ``paper_figs`` ->
``investigations``.  A module may import its own layer or a lower one; a domain may import no other domain.
The package ``hsa_full`` itself (its ``__init__`` registers every domain's Gymnasium id) sits with the agents, above
the domains; any other module of ``hsa_full`` must live in one of its layer packages, or it is in no layer.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("hsa_theory", "hsa_full", "analysis", "paper_figs", "investigations")
"""Every top-level first-party package (:func:`test_every_package_is_covered` keeps this list whole)."""
NOT_PACKAGES = ("tests", "benchmarks", "docs")
"""Top-level folders that are not installed packages (tests and benchmarks may import anything)."""

LAYERS = (("hsa_theory", 0, None), ("hsa_full.core", 1, None), ("hsa_full.objects", 2, None),
          ("hsa_full.agents", 4, None), ("hsa_full.bottles", 3, "bottles"), ("hsa_full.sixdof", 3, "sixdof"),
          ("hsa_full.upright", 3, "upright"), ("hsa_full", 4, None), ("analysis", 5, None),
          ("paper_figs", 6, None), ("investigations", 7, None))
"""``(package prefix, rank, domain)``, the first matching prefix wins: the layer order of the module doc.
``hsa_full`` matches only the package itself (:func:`prefix_of`)."""


def prefix_of(module: str) -> str:
    """The entry of :data:`LAYERS` a first-party module belongs to (``KeyError`` if none)."""
    for prefix, _, _ in LAYERS:
        if module == prefix or (prefix != "hsa_full" and module.startswith(prefix + ".")):
            return prefix
    raise KeyError(f"{module} is in no layer")


def layer(module: str) -> tuple[int, str | None]:
    """``(rank, domain)`` of a first-party module by its package prefix."""
    _, rank, domain = next(e for e in LAYERS if e[0] == prefix_of(module))
    return rank, domain


def upward(low: str, high: str) -> bool:
    """Whether an import of ``high`` by ``low`` reaches up (a higher layer, or another domain)."""
    (r1, d1), (r2, d2) = layer(low), layer(high)
    return r2 > r1 or (r1 == r2 and d1 != d2)


def _modules(root: Path = ROOT) -> dict[str, Path]:
    """Dotted name -> source file of every first-party module (a package is its ``__init__``)."""
    out = {}
    for pkg in PACKAGES:
        for path in sorted((root / pkg).rglob("*.py")):
            parts = list(path.relative_to(root).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts.pop()
            out[".".join(parts)] = path
    return out


def _type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(tree: ast.Module, lazy: bool):
    """The import statements of a module: those run at import time (module level and inside module-level blocks),
    and with ``lazy`` also those inside functions and classes; never those under ``if TYPE_CHECKING``."""
    todo = list(tree.body)
    while todo:
        node = todo.pop(0)
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        elif isinstance(node, ast.If):
            todo.extend(node.orelse if _type_checking(node.test) else node.body + node.orelse)
        elif isinstance(node, ast.Try):
            todo.extend(node.body + node.orelse + node.finalbody + [s for h in node.handlers for s in h.body])
        elif isinstance(node, (ast.With, ast.For, ast.While)):
            todo.extend(node.body + getattr(node, "orelse", []))
        elif lazy and isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            todo.extend(node.body)


def import_graph(lazy: bool = False, root: Path = ROOT) -> dict[str, set[str]]:
    """Module -> first-party modules it imports (the most specific one named): at import time, or with ``lazy``
    anywhere in its source."""
    mods = _modules(root)
    graph: dict[str, set[str]] = {name: set() for name in mods}

    def target(name: str) -> str | None:
        while name and name not in mods:  # ``import a.b.thing`` of a non-module attribute -> a.b
            name = name.rpartition(".")[0]
        return name or None

    for name, path in mods.items():
        is_pkg = path.name == "__init__.py"
        tree = ast.parse(path.read_text(), str(path))
        for node in _imports(tree, lazy):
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


def upward_imports(graph: dict[str, set[str]]) -> list[str]:
    """Every ``module -> target`` edge of ``graph`` that reaches up (:func:`upward`)."""
    return sorted(f"{m} -> {t}" for m, ts in graph.items() for t in ts if upward(m, t))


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


def test_layer_rule():
    assert layer("hsa_full.core.world") == (1, None) and layer("hsa_full.objects.hand") == (2, None)
    assert layer("hsa_full.bottles.hand") == (3, "bottles") and layer("hsa_full.upright.world") == (3, "upright")
    assert layer("hsa_full") == (4, None)
    with pytest.raises(KeyError):
        layer("hsa_full.world")   # a module of hsa_full outside its layer packages
    assert layer("analysis.report.sources.upright") == (5, None) and layer("investigations.bottles_cross") == (7, None)
    assert upward("hsa_full.sixdof.world", "hsa_full.bottles.hand")        # a domain never imports another
    assert not upward("hsa_full.sixdof.world", "hsa_full.objects.hand")
    assert upward("hsa_full.core.env", "hsa_full.upright.world") and upward("hsa_full.upright.env", "hsa_full")
    assert not upward("hsa_full.bottles.world", "hsa_full.core.world")
    assert upward("hsa_full.agents.train", "analysis.results") and not upward("hsa_full.agents.train", "hsa_full.sixdof")
    assert upward("analysis.report.sources.upright", "paper_figs.upright_zd_table")
    assert upward("paper_figs.bottles_table", "investigations.bottles_cross")
    assert not upward("investigations.bottles_budget", "paper_figs.bottles_curves")
    assert not upward("paper_figs.extra.sixdof_curves", "paper_figs.bottles_curves")


def test_graph_is_read():
    g = import_graph()
    assert "hsa_theory.grid" in g["hsa_theory.solve"]
    assert {"hsa_theory.solve", "hsa_theory.decisions"} <= g["hsa_theory.verify"]
    assert "hsa_theory._numba_cache" in g["hsa_theory"]


def test_lazy_reading_finds_imports_inside_functions():
    # analysis.reproduce draws the tabular figures with an import inside reproduce_tabular
    assert "analysis.tabular_figures" not in import_graph()["analysis.reproduce"]
    assert "analysis.tabular_figures" in import_graph(lazy=True)["analysis.reproduce"]


def test_lazy_reading_of_a_module(tmp_path):
    """Function-level, class-level and nested imports are edges; ``if TYPE_CHECKING`` ones are not."""
    pkg = tmp_path / "analysis"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text(
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    from investigations import typed\n"
        "def f():\n    from paper_figs.fig import x\n    return x\n"
        "class C:\n    def g(self):\n        try:\n            import investigations.study\n        except ImportError:\n"
        "            pass\n")
    for name, body in (("paper_figs", {"fig": ""}), ("investigations", {"study": "", "typed": ""})):
        (tmp_path / name).mkdir()
        (tmp_path / name / "__init__.py").write_text("")
        for mod, text in body.items():
            (tmp_path / name / f"{mod}.py").write_text(text)
    for name in ("hsa_theory", "hsa_full"):
        (tmp_path / name).mkdir()
    assert import_graph(root=tmp_path)["analysis.a"] == set()
    g = import_graph(lazy=True, root=tmp_path)
    assert g["analysis.a"] == {"paper_figs.fig", "investigations.study"}
    assert upward_imports(g) == ["analysis.a -> investigations.study", "analysis.a -> paper_figs.fig"]


def test_every_package_is_covered():
    found = {p.parent.name for p in ROOT.glob("*/__init__.py")} - set(NOT_PACKAGES)
    assert found == set(PACKAGES), f"top-level packages not in PACKAGES: {sorted(found - set(PACKAGES))}"
    for m in _modules():
        layer(m)   # every module has a layer


def test_no_import_cycle():
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


def test_find_cycle_reports_modules():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


@pytest.mark.parametrize("low", [p for p, _, _ in LAYERS])
def test_layering(low):
    """No module of the layer ``low`` imports a higher layer or another domain, not even inside a function."""
    graph = import_graph(lazy=True)
    own = {m: ts for m, ts in graph.items() if prefix_of(m) == low}
    bad = upward_imports(own)
    assert not bad, f"{low} imports upward: " + ", ".join(bad)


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
