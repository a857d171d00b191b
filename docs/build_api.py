"""Build the API reference of ``hsa_theory`` from its docstrings, with pdoc (the ``test`` extra installs it).

    python docs/build_api.py [OUT]          # default docs/api/ (not committed: built on demand)

One page for the package's front door (every name of ``hsa_theory.__all__``) and one per public module
(every module of ``hsa_theory`` whose name does not start with ``_``).  Exits 1, naming them, if pdoc warns
(a name of ``__all__`` that does not resolve, a module that does not import); ``tests/test_api_docs.py``
builds it the same way and checks that every public name has its page.
"""
from __future__ import annotations

import importlib
import pkgutil
import sys
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "docs" / "api"


def public_modules() -> list[str]:
    """``hsa_theory`` and its public modules, in name order."""
    import hsa_theory
    return ["hsa_theory"] + sorted(m.name for m in pkgutil.iter_modules(hsa_theory.__path__, "hsa_theory.")
                                   if not m.name.rsplit(".", 1)[1].startswith("_"))


def _resolve_named_tuples(module) -> None:
    """Give each NamedTuple of ``module`` constructor annotations already resolved: the generated ``__new__``
    lives in the collections module's namespace, where pdoc cannot evaluate ``np.ndarray`` or ``Contents``
    (postponed annotations).  In this process only."""
    import typing
    for obj in vars(module).values():
        if isinstance(obj, type) and obj.__module__ == module.__name__ and hasattr(obj, "_fields"):
            new = obj.__new__
            if getattr(new, "__globals__", None) is not vars(module):
                new.__annotations__ = {**typing.get_type_hints(obj), "return": obj}


def build(out: Path = DEFAULT_OUT) -> tuple[list[str], list[str]]:
    """Write the reference into ``out``; returns the modules documented and pdoc's warnings."""
    import pdoc
    import pdoc.render

    import hsa_theory
    # the front door loads its names on first use (``import hsa_theory`` stays cheap); pdoc reads a module's
    # __dict__, so load them here, in this process only
    for name in hsa_theory.__all__:
        setattr(hsa_theory, name, getattr(hsa_theory, name))
    modules = public_modules()
    for m in modules:
        _resolve_named_tuples(importlib.import_module(m))
    # the package's page documents the submodules named in its __all__ (verify) on their own pages already
    given = ["hsa_theory"] + [m for m in modules[1:] if m.rsplit(".", 1)[1] not in hsa_theory.__all__]
    pdoc.render.configure(docformat="restructuredtext", footer_text="hsa-toolkit: hsa_theory", show_source=False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pdoc.pdoc(*given, output_directory=Path(out))
    return modules, [str(w.message).splitlines()[0] for w in caught]


def main(argv: list[str]) -> int:
    out = Path(argv[0]) if argv else DEFAULT_OUT
    modules, warned = build(out)
    for w in warned:
        print(f"build_api: warning: {w}", file=sys.stderr)
    print(f"{len(modules)} modules documented in {out}/ (open {out / 'index.html'})")
    return 1 if warned else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
