"""The exact tabular half: pegs on disks, HSA abstractions, exact Q*, verdicts, counts and learners.

Modules, in the order data flows: ``grid`` (cells, octants, foci), ``world`` (ground and augmented
MDP kernels), ``sensors`` (observations and encodings), ``envs`` (Gymnasium), ``solve`` (exact
Q*/V*), ``records`` and ``verify`` (abstraction verdicts), ``counts``, ``learners`` and ``tables``
(tabular Sarsa, Q-learning, Monte Carlo), ``draw`` (text pictures).
"""
from ._numba_cache import configure as _configure

_configure()
