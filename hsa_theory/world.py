"""Tabular pegs on disks: the ground MDP and the augmented (level, focus) MDP as numba kernels.

A ground state is three things: ``pegs`` (int64[n], a Morton cell index or :data:`HAND`),
``disks`` (int64[n], cell indices; disks never move) and the overt time ``t`` in
``0..tmax`` (``t = tmax`` is terminal).  Pegs (resp. disks) occupy distinct cells; one peg and
one disk may share a cell, and then the peg is *placed* and the disk *occupied*.

``move_effect`` is the paper's transition: with nothing in hand, choosing a cell holding a peg
grasps it (reward -1 if that peg was placed, else 0); holding a peg, choosing a cell without a
peg places it there (reward +1 if the cell holds a disk, else 0); anything else changes nothing.

The augmented MDP of the paper's theorem adds the level ``l`` (1..L) and the focus prefix (see
:mod:`hsa_theory.grid`): at levels below ``L`` an octant moves the focus with reward 0; at level
``L`` it names one cell, ``move_effect`` is applied there, ``t`` advances and the focus resets.

All randomness comes from a ``numpy.random.Generator`` passed in, so the same seed gives the same
episodes whether the kernels are driven from Python, a Gymnasium wrapper or a numba loop.

>>> import numpy as np
>>> pegs, disks = np.empty(2, np.int64), np.empty(2, np.int64)
>>> sample_initial(np.random.default_rng(0), 64, pegs, disks)
>>> bool(set(pegs.tolist()) & set(disks.tolist()))
False
>>> int(move_effect(pegs, disks, pegs[0]))    # grasp an unplaced peg
0
>>> int(move_effect(pegs, disks, disks[0]))   # place it on an unoccupied disk
1
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .grid import HAND


@njit(cache=True)
def sample_initial(rng, n_cells: int, pegs: np.ndarray, disks: np.ndarray) -> None:
    """Fill ``disks`` then ``pegs`` with uniformly drawn distinct cells; pegs avoid disks."""
    n = pegs.shape[0]
    for i in range(n):
        while True:
            c = rng.integers(0, n_cells)
            ok = True
            for k in range(i):
                if disks[k] == c:
                    ok = False
            if ok:
                break
        disks[i] = c
    for i in range(n):
        while True:
            c = rng.integers(0, n_cells)
            ok = True
            for k in range(n):
                if disks[k] == c:
                    ok = False
            for k in range(i):
                if pegs[k] == c:
                    ok = False
            if ok:
                break
        pegs[i] = c


@njit(cache=True)
def held_peg(pegs: np.ndarray) -> int:
    """Index of the peg in hand, or -1."""
    for i in range(pegs.shape[0]):
        if pegs[i] == HAND:
            return i
    return -1


@njit(cache=True)
def has_disk(disks: np.ndarray, cell: int) -> bool:
    for k in range(disks.shape[0]):
        if disks[k] == cell:
            return True
    return False


@njit(cache=True)
def move_effect(pegs: np.ndarray, disks: np.ndarray, cell: int) -> int:
    """Apply ``move-effect(cell)`` in place and return the reward (time is advanced by the caller)."""
    held = -1
    here = -1
    for i in range(pegs.shape[0]):
        if pegs[i] == HAND:
            held = i
        elif pegs[i] == cell:
            here = i
    if held < 0:
        if here >= 0:
            pegs[here] = HAND
            return -1 if has_disk(disks, cell) else 0
        return 0
    if here < 0:
        pegs[held] = cell
        return 1 if has_disk(disks, cell) else 0
    return 0


@njit(cache=True)
def hsa_step(pegs: np.ndarray, disks: np.ndarray, t: int, level: int, prefix: int,
             octant: int, L: int) -> tuple[int, int, int, int]:
    """One step of the augmented MDP; returns ``(reward, t, level, prefix)`` after it."""
    if level < L:
        return 0, t, level + 1, prefix * 8 + octant
    r = move_effect(pegs, disks, prefix * 8 + octant)
    return r, t + 1, 1, 0


@njit(cache=True)
def placed_count(pegs: np.ndarray, disks: np.ndarray) -> int:
    """Number of pegs standing on a disk."""
    j = 0
    for i in range(pegs.shape[0]):
        if pegs[i] != HAND and has_disk(disks, pegs[i]):
            j += 1
    return j


def batch_reset(rng: np.random.Generator, n_envs: int, n_cells: int, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Initial ``(pegs, disks)`` arrays of shape ``(n_envs, n)``, drawn in env order from ``rng``."""
    pegs = np.empty((n_envs, n), np.int64)
    disks = np.empty((n_envs, n), np.int64)
    _batch_reset(rng, n_cells, pegs, disks)
    return pegs, disks


@njit(cache=True)
def _batch_reset(rng, n_cells, pegs, disks):
    for b in range(pegs.shape[0]):
        sample_initial(rng, n_cells, pegs[b], disks[b])


@njit(cache=True)
def batch_move_effect(pegs: np.ndarray, disks: np.ndarray, t: np.ndarray, cells: np.ndarray) -> np.ndarray:
    """``move_effect`` on every row; advances ``t`` in place and returns the rewards."""
    out = np.empty(pegs.shape[0], np.int64)
    for b in range(pegs.shape[0]):
        out[b] = move_effect(pegs[b], disks[b], cells[b])
        t[b] += 1
    return out
