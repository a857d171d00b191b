"""What the HSA agent sees: per-octant bits of the current focus, and the action encodings.

Every observation of an augmented state holds ``(l, t, h)`` plus 8-bit masks over the octants
of the focus (bit ``a`` is octant ``a``):

* ``full``    = (G_p, G_d, G_pd, G_e): unplaced peg, unoccupied disk, placed peg, a cell holding
  neither peg nor disk (the paper's theorem);
* ``reduced`` = (G_p, G_d): the grids the authors' experiments used;
* ``faulty``  = (any peg, any disk), blind to placed / occupied.

Lookahead HSA sees only ``(l, t, h)`` and encodes each octant action by its two reduced bits;
Deictic Image Mapping (one level) sees ``(t, h)`` and encodes each cell by (peg there, disk there).

>>> import numpy as np
>>> pegs = np.array([0, -1]); disks = np.array([0, 9])   # a placed peg at cell 0, one in hand
>>> full_masks(pegs, disks, 1, 0, 2)                       # level 1 of a 4^3 grid
(0, 2, 1, 255)
>>> reduced_masks(pegs, disks, 1, 0, 2), faulty_masks(pegs, disks, 1, 0, 2)
((0, 2), (1, 3))
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .grid import HAND

SENSORS = ("full", "reduced", "faulty")
"""Standard-HSA observation functions."""
ENCODINGS = ("lookahead", "deictic")
"""State-action encodings."""
CHANNELS = {"full": ("G_p", "G_d", "G_pd", "G_e"), "reduced": ("G_p", "G_d"), "faulty": ("peg", "disk")}


@njit(cache=True)
def full_masks(pegs: np.ndarray, disks: np.ndarray, level: int, prefix: int, L: int) -> tuple[int, int, int, int]:
    """``(G_p, G_d, G_pd, G_e)`` of the focus ``(level, prefix)``."""
    shift = 3 * (L - level)
    fshift = shift + 3
    cnt = np.zeros(8, np.int64)
    gp = 0
    gpd = 0
    gd = 0
    n = pegs.shape[0]
    for i in range(n):
        c = pegs[i]
        if c == HAND or (c >> fshift) != prefix:
            continue
        a = (c >> shift) & 7
        cnt[a] += 1
        on = False
        for k in range(n):
            if disks[k] == c:
                on = True
        if on:
            gpd |= 1 << a
        else:
            gp |= 1 << a
    for k in range(n):
        c = disks[k]
        if (c >> fshift) != prefix:
            continue
        a = (c >> shift) & 7
        occupied = False
        for i in range(n):
            if pegs[i] == c:
                occupied = True
        if not occupied:
            gd |= 1 << a
            cnt[a] += 1
    per = 1 << shift  # cells per octant, 8^(L - level)
    ge = 0
    for a in range(8):
        if cnt[a] < per:
            ge |= 1 << a
    return gp, gd, gpd, ge


@njit(cache=True)
def reduced_masks(pegs, disks, level, prefix, L):
    gp, gd, gpd, ge = full_masks(pegs, disks, level, prefix, L)
    return gp, gd


@njit(cache=True)
def faulty_masks(pegs, disks, level, prefix, L):
    gp, gd, gpd, ge = full_masks(pegs, disks, level, prefix, L)
    return gp | gpd, gd | gpd


@njit(cache=True)
def cell_code(pegs: np.ndarray, disks: np.ndarray, cell: int) -> int:
    """Deictic encoding of a cell: ``2*(peg there) + (disk there)``."""
    p = 0
    for i in range(pegs.shape[0]):
        if pegs[i] == cell:
            p = 1
    d = 0
    for k in range(disks.shape[0]):
        if disks[k] == cell:
            d = 1
    return 2 * p + d


def masks(sensor: str, pegs: np.ndarray, disks: np.ndarray, level: int, prefix: int, L: int) -> tuple[int, ...]:
    """The sensor's masks, by name (``full``, ``reduced`` or ``faulty``)."""
    if sensor == "full":
        return full_masks(pegs, disks, level, prefix, L)
    if sensor == "reduced":
        return reduced_masks(pegs, disks, level, prefix, L)
    if sensor == "faulty":
        return faulty_masks(pegs, disks, level, prefix, L)
    raise ValueError(f"unknown sensor {sensor!r}; choose one of {', '.join(SENSORS)}")
