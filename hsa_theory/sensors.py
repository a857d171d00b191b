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
from .world import has_disk as has_object  # any of these cells (pegs or disks) is ``cell``

SENSORS = ("full", "reduced", "faulty")
"""Standard-HSA observation functions."""
ENCODINGS = ("lookahead", "deictic")
"""State-action encodings."""
CHANNELS = {"full": ("G_p", "G_d", "G_pd", "G_e"), "reduced": ("G_p", "G_d"), "faulty": ("peg", "disk")}


@njit(cache=True)
def full_masks(pegs: np.ndarray, disks: np.ndarray, level: int, prefix: int, L: int) -> tuple[int, int, int, int]:
    """``(G_p, G_d, G_pd, G_e)`` of the focus ``(level, prefix)``.

    Allocation-free in the common cases, since the learners call it at every HSA decision: an
    octant of one cell is empty iff no channel marks it, and an octant of more cells than there
    are objects always holds empty space; only otherwise are nonempty cells counted.
    """
    shift = 3 * (L - level)
    fshift = shift + 3
    gp = 0
    gpd = 0
    gd = 0
    n = pegs.shape[0]
    for i in range(n):
        c = pegs[i]
        if c == HAND or (c >> fshift) != prefix:
            continue
        if has_object(disks, c):
            gpd |= 1 << ((c >> shift) & 7)
        else:
            gp |= 1 << ((c >> shift) & 7)
    for k in range(n):
        c = disks[k]
        if (c >> fshift) == prefix and not has_object(pegs, c):
            gd |= 1 << ((c >> shift) & 7)
    per = 1 << shift  # cells per octant, 8^(L - level)
    if per == 1:
        return gp, gd, gpd, 255 & ~(gp | gd | gpd)
    if per > 2 * n:
        return gp, gd, gpd, 255
    cnt = np.zeros(8, np.int64)  # nonempty cells per octant: each peg's cell, each unoccupied disk's
    for i in range(n):
        c = pegs[i]
        if c != HAND and (c >> fshift) == prefix:
            cnt[(c >> shift) & 7] += 1
    for k in range(n):
        c = disks[k]
        if (c >> fshift) == prefix and not has_object(pegs, c):
            cnt[(c >> shift) & 7] += 1
    ge = 0
    for a in range(8):
        if cnt[a] < per:
            ge |= 1 << a
    return gp, gd, gpd, ge


@njit(cache=True)
def channels(sensor: int, gp: int, gd: int, gpd: int, ge: int) -> tuple[int, int, int, int]:
    """The masks sensor number ``sensor`` (its index in :data:`SENSORS`) shows, from the full masks.

    Unused channels are 0.  Hot loops call :func:`full_masks` and then this (one call level
    less than the named wrappers below, which matters at tens of nanoseconds per decision).
    """
    if sensor == 0:  # full
        return gp, gd, gpd, ge
    if sensor == 1:  # reduced
        return gp, gd, 0, 0
    return gp | gpd, gd | gpd, 0, 0  # faulty


@njit(cache=True)
def reduced_masks(pegs, disks, level, prefix, L):
    c = channels(1, *full_masks(pegs, disks, level, prefix, L))
    return c[0], c[1]


@njit(cache=True)
def faulty_masks(pegs, disks, level, prefix, L):
    c = channels(2, *full_masks(pegs, disks, level, prefix, L))
    return c[0], c[1]


@njit(cache=True)
def octant_code(gp: int, gd: int, a: int) -> int:
    """Lookahead encoding of octant ``a`` from the reduced masks: ``2*(unplaced peg) + (unoccupied disk)``."""
    return 2 * ((gp >> a) & 1) + ((gd >> a) & 1)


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
