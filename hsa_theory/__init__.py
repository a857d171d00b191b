"""The exact tabular half: pegs on disks, HSA abstractions, exact Q*, verdicts, counts and learners.

Modules, in the order data flows: ``grid`` (cells, octants, foci), ``world`` (ground and augmented
MDP kernels), ``sensors`` (observations and encodings), ``actions`` (the action check of every
Gymnasium env), ``envs`` (Gymnasium), ``solve`` (exact
Q*/V*), ``decisions`` (the decision records of reachable
augmented states) and ``verify`` (abstraction verdicts), ``counts``, ``learners`` and ``hash_index``
(tabular Sarsa, Q-learning, Monte Carlo; the state index), ``memory`` (the memory budget), ``draw`` (text
pictures).
"""
from ._numba_cache import configure as _configure

_configure()
