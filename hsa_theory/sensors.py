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

G_P, G_D, G_PD, G_E = 1, 2, 4, 8
"""The four full masks (cell types: unplaced peg, unoccupied disk, placed peg, empty), as bits."""
SENSOR_TABLE = {
    # name:    (channel name, the full masks OR-ed into it) per channel
    "full":    (("G_p", G_P), ("G_d", G_D), ("G_pd", G_PD), ("G_e", G_E)),
    "reduced": (("G_p", G_P), ("G_d", G_D)),
    "faulty":  (("peg", G_P | G_PD), ("disk", G_D | G_PD)),
}
"""**The one place that defines a standard sensor**: what each of its channels shows, as an OR
of the full masks.  The kernel (:func:`channels`), the names, the per-octant rule of the exact
tools (:data:`SIGMA`) and every CLI choice derive from it: a new sensor is one row here (its
tests: ``tests/theory/test_sensor_table.py``)."""
SENSORS = tuple(SENSOR_TABLE)
"""Standard-HSA observation functions; a sensor's code in the kernels is its index here."""
FULL, REDUCED, FAULTY = (SENSORS.index(s) for s in ("full", "reduced", "faulty"))
ENCODINGS = ("lookahead", "deictic")
"""State-action encodings."""
CHANNELS = {name: tuple(c for c, _ in chans) for name, chans in SENSOR_TABLE.items()}
_MIX = np.zeros((len(SENSORS), 4), np.int64)
for _k, _chans in enumerate(SENSOR_TABLE.values()):
    for _c, (_, _bits) in enumerate(_chans):
        _MIX[_k, _c] = _bits
_TYPE_SETS = np.arange(16)
SIGMA = {name: sum((((_TYPE_SETS & bits) > 0).astype(np.int64) << c) for c, (_, bits) in enumerate(chans))
         for name, chans in SENSOR_TABLE.items()}
"""Each sensor's bits of one octant as a function of the octant's type set ``S`` (bit ``x`` of
``S``: a cell of type ``x`` lies in the octant), for the exact tools (:mod:`hsa_theory.decisions`)."""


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
def _mixed(bits: int, gp: int, gd: int, gpd: int, ge: int) -> int:
    """OR of the full masks that ``bits`` selects (branch-free: hot loops call it 4 times a decision)."""
    return (gp * (bits & 1)) | (gd * ((bits >> 1) & 1)) | (gpd * ((bits >> 2) & 1)) | (ge * (bits >> 3))


@njit(cache=True)
def channels(sensor: int, gp: int, gd: int, gpd: int, ge: int) -> tuple[int, int, int, int]:
    """The masks sensor number ``sensor`` (its index in :data:`SENSORS`) shows, from the full masks,
    by :data:`SENSOR_TABLE`.

    Unused channels are 0.  Hot loops call :func:`full_masks` and then this (one call level
    less than the named wrappers below, which matters at tens of nanoseconds per decision).
    """
    # the table's three rows written out (measured: the generic OR costs ~20% of a tabular episode);
    # tests/theory/test_sensor_table.py checks them against the table; a new row takes the generic path
    if sensor == FULL:
        return gp, gd, gpd, ge
    if sensor == REDUCED:
        return gp, gd, 0, 0
    if sensor == FAULTY:
        return gp | gpd, gd | gpd, 0, 0
    return (_mixed(_MIX[sensor, 0], gp, gd, gpd, ge), _mixed(_MIX[sensor, 1], gp, gd, gpd, ge),
            _mixed(_MIX[sensor, 2], gp, gd, gpd, ge), _mixed(_MIX[sensor, 3], gp, gd, gpd, ge))


@njit(cache=True)
def reduced_masks(pegs, disks, level, prefix, L):
    c = channels(REDUCED, *full_masks(pegs, disks, level, prefix, L))
    return c[0], c[1]


@njit(cache=True)
def faulty_masks(pegs, disks, level, prefix, L):
    c = channels(FAULTY, *full_masks(pegs, disks, level, prefix, L))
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
    if sensor in SENSOR_TABLE:
        k = SENSORS.index(sensor)
        return tuple(int(x) for x in channels(k, *full_masks(pegs, disks, level, prefix, L))[: len(CHANNELS[sensor])])
    raise ValueError(f"unknown sensor {sensor!r}; choose one of {', '.join(SENSORS)}")
