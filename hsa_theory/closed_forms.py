"""Closed forms for the exact counts of tabular pegs on disks: finite sums, nothing enumerated.

Derivations in ``docs/counts.md``; :mod:`hsa_theory.counts` reports them beside enumeration and
the orbit-counting method, and ``tests/theory/test_closed_forms.py`` checks them on every small grid.

Notation: ``N = m^3`` cells, ``n`` pegs and disks, ``T = tmax`` overt stages.  Orbit ``(h, j)``: a
peg in hand (``h``) and ``j`` pegs on disks; its cells hold ``C = (U, D, PD, E) = (n-h-j, n-j, j,
N-2n+h+j)`` unplaced pegs, free disks, placed pegs and empty cells.  The orbit is reachable at
overt time ``t`` iff ``j + h <= n`` and ``2 j + h <= t`` (each placement takes a grasp and a place,
and an empty-handed move onto a free disk or an empty cell waits a stage).

* Reachable ground states at ``t``: ``C(N, n) * sum_h sum_{j <= jmax(t, h)} C(n, j) C(N-n, n-h-j)``
  with ``jmax = min(n-h, floor((t-h)/2))``; for ``t >= 2n`` this is ``C(N, n) C(N+1, n)``, the
  paper's per-stage formula.
* Observations of a standard sensor at level ``l`` (``B = 8^(L-l)`` cells per octant): a sum,
  over the multisets of the 8 octants' type sets that some reachable orbit can fill (a Hall
  test on 16 type sets), of the number of distinct sensor images they arrange into.  At most
  ``C(22, 8) = 319,770`` multisets per level, whatever ``m``; with one cell per octant, or
  octants too large for the objects alone (``B > 2n``), the test reduces to per-type bounds
  and the sum to products of binomials (``docs/counts.md``).

>>> ground_states(4, 2), observations(4, 2, "full"), observations(4, 2, "reduced")
(16128000, 12459, 10403)
"""
from __future__ import annotations

import itertools
import math
from functools import lru_cache

import numpy as np

from .grid import Grid
from .sensors import SIGMA
from .solve import type_counts

U, D, PD, E = range(4)
"""Cell types, the bits of an octant's type set (as in :mod:`hsa_theory.decisions`)."""


def j_max(n: int, h: int, t: int) -> int:
    """Most pegs on disks at overt time ``t`` with ``h`` pegs in hand (``-1``: no such state)."""
    return min(n - h, (t - h) // 2)


def ground_states(m: int, n: int, tmax: int | None = None, per_t: bool = False) -> int | list[int]:
    """Reachable ground states at decision times ``t = 0..tmax-1`` (pegs unlabelled).

    >>> ground_states(2, 1, per_t=True)          # 8 disk cells x (7 pegs beside it; then + 8 in hand or on it)
    [56, 64]
    """
    g = Grid(m, n, tmax)
    N = g.n_cells
    per = [math.comb(N, n) * sum(math.comb(n, j) * math.comb(N - n, n - h - j)
                                 for h in (0, 1) for j in range(j_max(n, h, t) + 1))
           for t in range(g.tmax)]
    return per if per_t else sum(per)


_SUBSETS = np.arange(16)
_BITS = (_SUBSETS[:, None] >> np.arange(4)) & 1                 # (type sets, types)
_CONTENTS = np.arange(1, 16)                                    # nonempty type sets


@lru_cache(maxsize=None)
def _all_multisets() -> np.ndarray:
    """Every multiset of the 8 octants over the 15 nonempty type sets: rows of multiplicities."""
    picks = np.array(list(itertools.combinations_with_replacement(range(len(_CONTENTS)), 8)), np.int64)
    rows = np.zeros((len(picks), len(_CONTENTS)), np.int64)
    np.add.at(rows, (np.arange(len(picks))[:, None], picks), 1)
    return rows


@lru_cache(maxsize=None)
def _octant_multisets(B: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Contents an octant of ``B`` cells can have, their multisets, and the cells each needs.

    Returns ``(contents, combos, need)``: the nonempty type sets of at most ``B`` types, the
    multisets of 8 octants over them, and ``need[:, Y]``, for each type set ``Y``, the cells of
    types in ``Y`` a multiset needs at least: one of each type per octant holding it, plus all
    the cells of the octants whose types lie within ``Y``.
    """
    allowed = _BITS[_CONTENTS].sum(1) <= B
    everything = _all_multisets()
    combos = everything[(everything[:, ~allowed] == 0).all(1)][:, allowed]
    contents = _CONTENTS[allowed]
    within = (contents[:, None] & ~_SUBSETS[None, :]) == 0           # content is a subset of Y
    # per content and Y: its types in Y (one cell each), or all B cells if it lies within Y
    per = np.where(within, B, (_BITS[contents] @ _BITS.T))
    return contents, combos, combos @ per


def _fillable(totals: np.ndarray, B: int) -> np.ndarray:
    """Multisets of octant contents that an orbit with cells ``totals`` of each type can fill.

    Each octant holds one cell of each of its types, and the rest of its cells come from its
    types; the cells outside the focus take what is left over.  By Hall's theorem (octants'
    remaining cells against the types' remaining supply) this is possible iff for every type
    set ``Y`` the cells the multiset needs from ``Y`` (:func:`_octant_multisets`) are at most the
    orbit's cells of types in ``Y``.  When the focus is the whole grid, supply equals demand and
    the same test forces every cell to be used.
    """
    need = _octant_multisets(B)[2]
    return (need <= totals @ _BITS.T).all(1)


_FACTORIAL = np.array([math.factorial(i) for i in range(9)], np.int64)


@lru_cache(maxsize=None)
def _images(B: int, sensor: str) -> tuple[np.ndarray, np.ndarray]:
    """Per multiset, the id of the sensor-image multiset it shows, and per id its arrangements."""
    if B > 4:
        return _images(4, sensor)          # every content allowed from 4 cells on: the same multisets
    contents, combos, _ = _octant_multisets(B)
    symbol = SIGMA[sensor][contents]                               # what the sensor shows of each content
    per_symbol = combos @ (symbol[:, None] == np.arange(16)).astype(np.int64)
    shown, ids = np.unique(per_symbol @ 9 ** np.arange(16, dtype=np.int64), return_inverse=True)  # base 9
    digits = (shown[:, None] // 9 ** np.arange(16, dtype=np.int64)) % 9
    return ids.reshape(-1), math.factorial(8) // _FACTORIAL[digits].prod(1)


@lru_cache(maxsize=None)
def _level_counts(grid: Grid, h: int, B: int) -> dict[str, tuple[int, ...]]:
    """Distinct observations of each sensor at one level with hand ``h``, for pegs on disks
    ``0..jm``, indexed by ``jm`` (the orbits reachable by a time are those up to its ``jmax``)."""
    ok = np.zeros(len(_octant_multisets(B)[1]), bool)
    out: dict[str, list[int]] = {s: [] for s in SIGMA}
    for j in range(grid.n - h + 1):
        ok |= _fillable(type_counts(grid, h, j), B)
        for s in SIGMA:
            ids, weights = _images(B, s)
            shown = np.zeros(len(weights), bool)
            shown[ids[ok]] = True
            out[s].append(int(weights[shown].sum()))
    return {s: tuple(v) for s, v in out.items()}


def observations(m: int, n: int, sensor: str = "full", tmax: int | None = None) -> int:
    """Distinct observations ``(h, t, l, masks)`` of a standard sensor over reachable augmented states.

    >>> observations(2, 1, "reduced", tmax=3), observations(2, 1, "full", tmax=3)
    (185, 192)
    """
    if sensor not in SIGMA:
        raise ValueError(f"unknown sensor {sensor!r}; choose one of {', '.join(SIGMA)}")
    g = Grid(m, n, tmax)
    total = 0
    for t in range(g.tmax):
        for h in (0, 1):
            jm = j_max(n, h, t)
            if jm < 0:
                continue
            for level in range(1, g.L + 1):
                # (the counts do not depend on tmax: one cache entry per grid whatever the horizon)
                total += _level_counts(Grid(m, n), h, g.cells_per_octant(level))[sensor][jm]
    return total
