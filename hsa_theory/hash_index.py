"""An open-addressing hash index in numba arrays: a key of ``K`` int64 words -> a dense row number.

Tabular learners meet states one at a time and never forget them, so an index only has to find
or append: rows are numbered ``0, 1, 2, ...`` in order of first insertion and everything stored
per state (Q-values, flags) lives in plain arrays indexed by row.  The index holds

* ``slots``: int64[capacity], a power of two; each is :data:`EMPTY` or a row number
  (linear probing, kept at most half full);
* ``keys``: int64[row_capacity, K], the key of each row;
* ``meta``: int64[1], the number of rows in use.

Growing (:func:`grown`) doubles both capacities and re-inserts the rows in row order, so row
numbers never change.  Nothing here allocates in the hot path.

>>> import numpy as np
>>> slots, keys, meta = new_index(1, rows=4)
>>> kbuf = np.array([42])
>>> find_or_insert(slots, keys, meta, kbuf), find_or_insert(slots, keys, meta, kbuf)
((0, True), (0, False))
>>> kbuf[0] = 7; find(slots, keys, kbuf)
-1
"""
from __future__ import annotations

import numpy as np
from numba import njit

EMPTY = -1
"""A free slot."""


def new_index(width: int, rows: int = 1024) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An empty index for keys of ``width`` words with room for ``rows`` rows."""
    rows = 1 << max(1, int(rows - 1).bit_length())
    return np.full(2 * rows, EMPTY, np.int64), np.zeros((rows, width), np.int64), np.zeros(1, np.int64)


@njit(cache=True, inline="always")
def _mix(h: np.uint64, word: np.int64) -> np.uint64:
    """Fold one key word into the hash (the splitmix64 finaliser)."""
    x = h ^ np.uint64(word)
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


@njit(cache=True, inline="always")
def _slot_of(slots: np.ndarray, keys: np.ndarray, kbuf: np.ndarray) -> int:
    """The slot holding ``kbuf``, or the free slot where it would go."""
    h = np.uint64(0x9E3779B97F4A7C15)
    for w in range(kbuf.shape[0]):
        h = _mix(h, kbuf[w])
    mask = slots.shape[0] - 1
    s = np.int64(h & np.uint64(mask))
    while True:
        row = slots[s]
        if row == EMPTY:
            return s
        same = True
        for w in range(kbuf.shape[0]):
            if keys[row, w] != kbuf[w]:
                same = False
                break
        if same:
            return s
        s = (s + 1) & mask


@njit(cache=True, inline="always")
def find(slots: np.ndarray, keys: np.ndarray, kbuf: np.ndarray) -> int:
    """Row of key ``kbuf``, or -1 when absent."""
    return slots[_slot_of(slots, keys, kbuf)]


@njit(cache=True, inline="always")
def find_or_insert(slots: np.ndarray, keys: np.ndarray, meta: np.ndarray, kbuf: np.ndarray) -> tuple[int, bool]:
    """``(row, inserted)`` for key ``kbuf``, appending a row when absent.

    The caller keeps room (:func:`has_room`); this never grows anything itself.
    """
    s = _slot_of(slots, keys, kbuf)
    row = slots[s]
    if row != EMPTY:
        return row, False
    row = meta[0]
    meta[0] = row + 1
    for w in range(kbuf.shape[0]):
        keys[row, w] = kbuf[w]
    slots[s] = row
    return row, True


@njit(cache=True, inline="always")
def has_room(slots: np.ndarray, keys: np.ndarray, meta: np.ndarray, new_rows: int) -> bool:
    """Whether ``new_rows`` more rows fit without growing (rows at most half the slots)."""
    need = meta[0] + new_rows
    return need <= keys.shape[0] and 2 * need <= slots.shape[0]


@njit(cache=True)
def _reinsert(slots: np.ndarray, keys: np.ndarray, n_rows: int) -> None:
    for row in range(n_rows):
        s = _slot_of(slots, keys, keys[row])
        slots[s] = row


def grown(slots: np.ndarray, keys: np.ndarray, meta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(slots, keys)`` with twice the capacity and the same rows; ``meta`` is unchanged."""
    n = int(meta[0])
    keys2 = np.zeros((2 * keys.shape[0], keys.shape[1]), np.int64)
    keys2[:n] = keys[:n]
    slots2 = np.full(2 * slots.shape[0], EMPTY, np.int64)
    _reinsert(slots2, keys2, n)
    return slots2, keys2


def grow_rows(a: np.ndarray, rows: int, fill) -> np.ndarray:
    """``a`` (rows along axis 0) extended to ``rows`` rows, new ones set to ``fill``."""
    out = np.full((rows,) + a.shape[1:], fill, a.dtype)
    out[: a.shape[0]] = a
    return out
