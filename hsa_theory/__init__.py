"""The exact tabular half: pegs on disks, HSA abstractions, exact Q*, verdicts, counts and learners.

Modules, in the order data flows: ``grid`` (cells, octants, foci), ``world`` (ground and augmented
MDP kernels), ``sensors`` (observations and encodings), ``actions`` (the action check of every
Gymnasium env), ``envs`` (Gymnasium), ``solve`` (exact
Q*/V*), ``decisions`` (the decision records of reachable
augmented states), ``views`` (what a user's abstraction reads), ``mdp`` (the MDP as matrices),
``hierarchy`` (model- and Q^pi-irrelevance on the explicit MDP) and ``verify`` (abstraction verdicts),
``horizon`` (verdicts over a sweep of grids and horizons),
``counts``, ``learners`` and ``hash_index`` (tabular Sarsa, Q-learning, Monte Carlo; the state index),
``memory`` (the memory budget), ``draw`` (text pictures), ``testing`` (a brute-force oracle and
hypothesis strategies) and ``pytest_plugin`` (fixtures and a hypothesis profile, docs/testing.md).

The library's front door is importable from here (loaded on first use, so ``import hsa_theory``
stays cheap):

>>> import hsa_theory
>>> sorted(hsa_theory.__all__)
['Abstraction', 'DecisionView', 'Grid', 'GroundView', 'StateView', 'export_mdp', 'verify', 'verify_abstraction']
"""
from ._numba_cache import configure as _configure

_configure()

_EXPORTS = {"Grid": "grid", "verify_abstraction": "verify", "export_mdp": "mdp",
            "Abstraction": "views", "DecisionView": "views", "GroundView": "views",
            "StateView": "views"}
"""Name -> the submodule that defines it.  ``verify`` is the submodule itself, which is callable
(``hsa_theory.verify(m, n, sensor)`` is :func:`hsa_theory.verify.verify`), so that the name means
one thing whether or not the submodule was imported first."""
__all__ = ["Grid", "verify", *[k for k in _EXPORTS if k != "Grid"]]


def __getattr__(name: str):
    import importlib
    if name == "verify":
        return importlib.import_module(".verify", __name__)
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(list(globals()) + __all__)
