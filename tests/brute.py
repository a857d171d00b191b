"""An independent, deliberately naive Q*: recursive search over explicit ground states.

It uses nothing of ``hsa_theory.solve`` or ``hsa_theory.decisions``; only the rules themselves
(``move_effect``).  Exponential in the time left, so for small grids only.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np

from hsa_theory.grid import HAND, Grid
from hsa_theory.world import move_effect


def brute_q_cells(grid: Grid, pegs, disks, t: int) -> np.ndarray:
    """Q* of the ground MDP for every cell, by exhaustive search with memoisation."""
    disks_a = np.array(sorted(int(d) for d in disks), np.int64)

    @lru_cache(maxsize=None)
    def v(key: tuple, t: int) -> int:
        return 0 if t == grid.tmax else max(q(key, c, t) for c in range(grid.n_cells))

    def q(key: tuple, c: int, t: int) -> int:
        p = np.array(key, np.int64)
        r = move_effect(p, disks_a, c)
        return r + v(tuple(sorted(p.tolist())), t + 1)

    key = tuple(sorted(int(p) for p in pegs))
    return np.array([q(key, c, t) for c in range(grid.n_cells)])


def brute_q_values(grid: Grid, pegs, disks, t: int, level: int, prefix: int) -> np.ndarray:
    """Q* of the augmented state for each octant, by exhaustive search."""
    q = brute_q_cells(grid, pegs, disks, t)
    per = 8 ** (grid.L - level)
    start = prefix * 8 * per
    return np.array([q[start + a * per:start + (a + 1) * per].max() for a in range(8)])


def random_reachable(grid: Grid, rng: np.random.Generator):
    """A reachable augmented state from a random initial state and a random policy."""
    from hsa_theory.world import hsa_step, sample_initial
    pegs = np.empty(grid.n, np.int64)
    disks = np.empty(grid.n, np.int64)
    sample_initial(rng, grid.n_cells, pegs, disks)
    t, level, prefix = 0, 1, 0
    steps = int(rng.integers(0, grid.tmax * grid.L))
    for _ in range(steps):
        objects = [c for c in list(pegs) + list(disks) if c != HAND]
        if rng.random() < 0.7 and objects:  # steer towards objects so grasps and places happen
            c = int(rng.choice(objects))
            shift = 3 * (grid.L - level)
            if (c >> (shift + 3)) == prefix:
                a = (c >> shift) & 7
            else:
                a = int(rng.integers(8))
        else:
            a = int(rng.integers(8))
        _, t, level, prefix = hsa_step(pegs, disks, t, level, prefix, a, grid.L)
    return pegs, disks, t, level, prefix
