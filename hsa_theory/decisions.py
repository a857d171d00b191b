"""Decision records: everything the abstraction checks need about the reachable augmented states.

For a decision at focus ``(l, p)`` of ground state ``g`` at overt time ``t``, the record is

    (h, j, t, l, S[0..7], Q[0..7])

where ``S[a]`` is the set of cell types (bit ``1 << type``, types of :mod:`hsa_theory.solve`)
present in octant ``a`` and ``Q[a] = Q*(state, a)``.  Every standard sensor's observation is a
function of ``(h, t, l, S)`` (the ``full`` sensor *is* ``S``: its four bits per octant are the
four types), and so are the lookahead encodings; ``j`` (pegs placed) is not observed and is
kept to rebuild a concrete witness state.  Deictic Image Mapping decides over cells of the
ground MDP; its record per ground state is ``(h, j, t, present types, min/max Q* per type)``.

Two independent generators produce the same set of distinct records (a test checks this):

* :func:`exhaustive_records` enumerates every reachable ground state explicitly (per disk set,
  forward reachability and the explicit backward DP of :mod:`hsa_theory.solve`), and every focus.
* :func:`symmetry_records` enumerates orbits.  The record of ``(g, l, p)`` does not change when
  cells are permuted within each octant of the focus and outside it (the rules and ``V*`` only
  see "peg here?" and "disk here?"), and moving focus ``p`` onto focus 0 is such a relabelling, so
  a record is fixed by ``(h, j, t, l)`` and how many cells of each type each octant and the rest
  of the grid hold.  Which octant type-sets ``S`` are possible is a transportation problem over
  4 types, decided exactly by Hall's condition on the 15 non-empty sets of types.  This makes the
  check exact at any grid size, the paper's ``m = 16, n = 3`` included.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange

from .grid import HAND, Grid
from .memory import memory_budget, require_memory
from .sensors import SIGMA  # each sensor's bits of one octant, by its type set (the sensor table)
from .solve import (INVALID, binomials, discount, explicit_successors, reachable_ground_states, reachable_orbits,
                    state_q, type_counts, type_q, unrank_set, value_book)
from .hash_index import EMPTY, find_or_insert, has_room

_MARK = np.int64(1) << np.int64(62)


@dataclass(frozen=True)
class Records:
    """Distinct decision records (see module docstring), one row each."""

    h: np.ndarray
    j: np.ndarray
    t: np.ndarray
    l: np.ndarray
    S: np.ndarray
    """``(rows, 8)`` type-set bits of each octant."""
    Q: np.ndarray
    """``(rows, 8)`` Q* of each octant."""

    def __len__(self) -> int:
        return int(self.h.shape[0])


@dataclass(frozen=True)
class CellRecords:
    """Distinct deictic records: per ground state, the types present and Q* per type."""

    h: np.ndarray
    j: np.ndarray
    t: np.ndarray
    present: np.ndarray
    """4-bit mask of the cell types on the grid."""
    qmin: np.ndarray
    """``(rows, 4)`` least Q* over the cells of each type (0 where absent)."""
    qmax: np.ndarray
    """``(rows, 4)`` greatest Q* over the cells of each type (0 where absent)."""

    def __len__(self) -> int:
        return int(self.h.shape[0])


# ----------------------------------------------------------------------------- packing and hash sets
@njit(cache=True)
def _pack_key(h, j, t, l, low32):
    return _MARK | (np.int64(j) << 44) | (np.int64(h) << 43) | (np.int64(t) << 37) | (np.int64(l) << 32) | low32


@njit(cache=True, inline="always")
def _insert(slots, keys, meta, kbuf, k1, k2) -> None:
    """Add the record ``(k1, k2)`` to a set held in a :mod:`~hsa_theory.hash_index` index (rows: the records);
    a full index sets ``meta[1]`` and the caller retries with a larger one."""
    if not has_room(slots, keys, meta, 1):
        meta[1] = 1
        return
    kbuf[0] = k1
    kbuf[1] = k2
    find_or_insert(slots, keys, meta, kbuf)


def _unpack(k1: np.ndarray, k2: np.ndarray, width: int):
    h = (k1 >> 43) & 1
    j = (k1 >> 44) & 127
    t = (k1 >> 37) & 63
    l = (k1 >> 32) & 31
    low = k1 & 0xFFFFFFFF
    u2 = k2.view(np.uint64)
    q = np.stack([((u2 >> np.uint64(8 * a)) & np.uint64(255)).astype(np.int64) - 128 for a in range(8)], axis=1)
    S = np.stack([(low >> (4 * a)) & 15 for a in range(width)], axis=1)
    return h, j, t, l, S, q


def _sort_rows(cols: list[np.ndarray]) -> np.ndarray:
    return np.lexsort(cols[::-1])


# ----------------------------------------------------------------------------- exhaustive generator
@njit(cache=True)
def _encode_values(q, book):
    """Replace each scaled value ``q[c]`` by its index in the sorted ``book`` minus 128 (what the 8-bit
    fields hold); a value not in the book gets index 255, which :func:`_decode_values` refuses."""
    n_book = min(book.shape[0], 255)
    for c in range(q.shape[0]):
        i = np.searchsorted(book, q[c])
        if i >= n_book or book[i] != q[c]:
            i = 255
        q[c] = i - 128


def _decode_values(codes: np.ndarray, book: np.ndarray) -> np.ndarray:
    """Inverse of :func:`_encode_values` (identity for an empty book, ``gamma = 1``)."""
    if len(book) == 0:
        return codes
    idx = codes + 128
    if (idx >= min(len(book), 255)).any():
        raise RuntimeError("an exhaustive Q* is not one of the orbit solver's values: the two solvers disagree")
    return book[idx]


@njit(cache=True)
def _emit_state(h, j, t, L, ty, q, units_s, units_q, scratch, kbuf, index, dindex, book):
    """Insert the node records of every focus of one ground state, and its deictic record; with a
    non-empty value ``book`` (``gamma < 1``) the records hold value indices (``q`` is overwritten)."""
    N = ty.shape[0]
    if book.shape[0] > 0:
        _encode_values(q, book)
    for c in range(N):
        units_s[c] = 1 << ty[c]
        units_q[c] = q[c]
    size = N
    last1 = np.int64(0)
    last2 = np.int64(0)
    for l in range(L, 0, -1):
        for p in range(size // 8):
            low = np.int64(0)
            k2 = np.int64(0)
            for a in range(8):
                low |= np.int64(units_s[8 * p + a]) << np.int64(4 * a)
                k2 |= np.int64(units_q[8 * p + a] + 128) << np.int64(8 * a)
            k1 = _pack_key(h, j, t, l, low)
            if k1 != last1 or k2 != last2:  # neighbouring foci often repeat (e.g. all empty)
                _insert(index[0], index[1], index[2], kbuf, k1, k2)
                last1, last2 = k1, k2
        for p in range(size // 8):
            s_ = 0
            q_ = -(2**30)
            for a in range(8):
                s_ |= units_s[8 * p + a]
                q_ = max(q_, units_q[8 * p + a])
            units_s[p] = s_
            units_q[p] = q_
        size //= 8
    qmin = scratch[:4]
    qmax = scratch[4:]
    qmin[:] = 2**30
    qmax[:] = -(2**30)
    present = 0
    for c in range(N):
        present |= 1 << ty[c]
        qmin[ty[c]] = min(qmin[ty[c]], q[c])
        qmax[ty[c]] = max(qmax[ty[c]], q[c])
    k2 = np.int64(0)
    for typ in range(4):
        lo = qmin[typ] if present & (1 << typ) else 0
        hi = qmax[typ] if present & (1 << typ) else 0
        k2 |= np.int64(lo + 128) << np.int64(8 * typ)
        k2 |= np.int64(hi + 128) << np.int64(8 * (typ + 4))
    _insert(dindex[0], dindex[1], dindex[2], kbuf, _pack_key(h, j, t, 0, np.int64(present)), k2)


@njit(cache=True)
def _exhaustive_disk_set(dr, N, n, L, tmax, B, index, dindex, per_t, disc, book):
    """All reachable states with the ``dr``-th disk set: forward reachability, then backward
    induction over the reachable states (their successors are reachable), emitting records."""
    D = np.empty(n, np.int64)
    unrank_set(dr, n, N, B, D)
    disk = np.zeros(N, np.bool_)
    for i in range(n):
        disk[D[i]] = True
    n0, n1 = B[N, n], B[N, n - 1]
    r0 = np.zeros((tmax + 1, n0), np.bool_)
    r1 = np.zeros((tmax + 1, n1), np.bool_)
    W0 = np.zeros((tmax + 1, n0), np.int64)
    W1 = np.zeros((tmax + 1, n1), np.int64)
    P = np.empty(n + 1, np.int64)
    tmp = np.empty(n + 1, np.int64)
    nh = np.empty(N, np.int64)
    nr = np.empty(N, np.int64)
    rew = np.empty(N, np.int64)
    ty = np.empty(N, np.int64)
    q = np.empty(N, np.int64)
    us = np.empty(N, np.int64)
    uq = np.empty(N, np.int64)
    scratch = np.empty(8, np.int64)
    kbuf = np.empty(2, np.int64)
    for r in range(n0):  # initial states: n pegs on distinct cells without a disk
        unrank_set(r, n, N, B, P)
        ok = True
        for i in range(n):
            if disk[P[i]]:
                ok = False
        r0[0, r] = ok
    for t in range(tmax - 1):
        for h in range(2):
            k = n - h
            reach = r0[t] if h == 0 else r1[t]
            for r in range(reach.shape[0]):
                if reach[r]:
                    unrank_set(r, k, N, B, P)
                    explicit_successors(P, k, h, disk, B, tmp, nh, nr, rew, ty)
                    for c in range(N):
                        if nh[c] == 0:
                            r0[t + 1, nr[c]] = True
                        else:
                            r1[t + 1, nr[c]] = True
    for t in range(tmax - 1, -1, -1):
        for h in range(2):
            k = n - h
            reach = r0[t] if h == 0 else r1[t]
            Wt = W0[t] if h == 0 else W1[t]
            for r in range(reach.shape[0]):
                if not reach[r]:
                    continue
                Wt[r] = state_q(r, k, h, disk, B, W0[t + 1], W1[t + 1], P, tmp, nh, nr, rew, ty, q, disc)
                j = 0
                for i in range(k):
                    if disk[P[i]]:
                        j += 1
                per_t[t] += 1
                _emit_state(h, j, t, L, ty, q, us, uq, scratch, kbuf, index, dindex, book)


@njit(cache=True, parallel=True)
def _exhaustive_kernel(N, n, L, tmax, slots, keys, meta, dslots, dkeys, dmeta, per_t, disc, book):
    B = binomials(N, n)
    n_sets = B[N, n]
    chunks = slots.shape[0]
    for ch in prange(chunks):
        for dr in range(ch, n_sets, chunks):
            if meta[ch, 1] or dmeta[ch, 1]:
                break
            _exhaustive_disk_set(dr, N, n, L, tmax, B, (slots[ch], keys[ch], meta[ch]),
                                 (dslots[ch], dkeys[ch], dmeta[ch]), per_t[ch], disc, book)


def exhaustive_cost(grid: Grid) -> float:
    """Rough work of :func:`exhaustive_records`: reachable ground states times cells."""
    return float(reachable_ground_states(grid)) * grid.n_cells


def exhaustive_records(grid: Grid, chunks: int = 2) -> tuple[Records, CellRecords, np.ndarray]:
    """Records of every reachable augmented state, by explicit enumeration.

    Returns the standard records, the deictic records and the number of reachable ground states
    at each overt time ``t = 0..tmax-1`` (counted, not computed).  Refuses grids whose records would
    not fit the memory budget (:func:`check_records_memory`).  At ``gamma < 1`` the scaled values are stored
    as indices into :func:`~hsa_theory.solve.value_book` (at most 255 distinct values) and decoded here.
    """
    check_records_memory(grid)
    N, n, L, T = grid.n_cells, grid.n, grid.L, grid.tmax
    disc, book = discount(grid), value_book(grid)
    if len(book) > 255:
        raise ValueError(f"gamma = {grid.gamma} gives {len(book)} distinct Q* values on m={grid.m}, n={n}, "
                         f"tmax={T}, over the 255 the exhaustive records hold; use method='symmetry'")
    rows = 1 << 15   # records per chunk; each set is a tables index of 2-word keys, meta = (rows used, full)
    while True:
        index = [np.full((chunks, 2 * rows), EMPTY, np.int64), np.zeros((chunks, rows, 2), np.int64),
                 np.zeros((chunks, 2), np.int64)]
        dindex = [np.full((chunks, 2 * rows), EMPTY, np.int64), np.zeros((chunks, rows, 2), np.int64),
                  np.zeros((chunks, 2), np.int64)]
        per_t = np.zeros((chunks, T), np.int64)
        _exhaustive_kernel(N, n, L, T, *index, *dindex, per_t, disc, book)
        if not (index[2][:, 1].any() or dindex[2][:, 1].any()):
            break
        rows *= 4
    h, j, t, l, S, Q = _distinct(index[1], index[2], 8)
    rows = Records(h=h, j=j, t=t, l=l, S=S, Q=_decode_values(Q, book))
    h, j, t, l, pres, q = _distinct(dindex[1], dindex[2], 1)
    if len(book):   # absent types hold 0, not an index
        on = np.tile(((pres[:, :1] >> np.arange(4)) & 1).astype(bool), 2)
        q = np.where(on, _decode_values(np.where(on, q, -128), book), 0)
    cells = CellRecords(h=h, j=j, t=t, present=pres[:, 0], qmin=q[:, :4], qmax=q[:, 4:])
    return rows, cells, per_t.sum(axis=0)


def _distinct(keys: np.ndarray, meta: np.ndarray, width: int):
    """The distinct records of every chunk's set (rows ``0..meta[ch, 0]`` of ``keys[ch]``), sorted."""
    pairs = np.unique(np.concatenate([keys[ch, :meta[ch, 0]] for ch in range(keys.shape[0])]), axis=0)
    return _unpack(pairs[:, 0], pairs[:, 1], width)


# ----------------------------------------------------------------------------- symmetry generator
@njit(cache=True)
def _popcount4(x):
    return (x & 1) + ((x >> 1) & 1) + ((x >> 2) & 1) + ((x >> 3) & 1)


@njit(cache=True)
def hall_feasible(S: np.ndarray, totals: np.ndarray, s: int, R: int) -> bool:
    """Can 8 octants of ``s`` cells each hold exactly the type sets ``S`` (rest of grid: ``R`` cells)?

    ``totals`` are the grid's cell counts per type; decided by Hall's condition on the transport
    of the cells left after one cell of each required type per octant.
    """
    k = np.zeros(4, np.int64)
    for a in range(8):
        if _popcount4(S[a]) > s:
            return False
        for typ in range(4):
            if S[a] & (1 << typ):
                k[typ] += 1
    for typ in range(4):
        if k[typ] > totals[typ]:
            return False
    for A in range(1, 16):
        supply = 0
        for typ in range(4):
            if A & (1 << typ):
                supply += totals[typ] - k[typ]
        demand = R
        for a in range(8):
            if S[a] & A:
                demand += s - _popcount4(S[a])
        if supply > demand:
            return False
    return True


@njit(cache=True)
def _feasible_tuples(totals, s, R):
    """All ordered 8-tuples of non-empty type sets realisable in one focus (odometer with pruning)."""
    opts = np.zeros(15, np.int64)
    n_opt = 0
    for S in range(1, 16):
        ok = _popcount4(S) <= s
        for typ in range(4):
            if S & (1 << typ) and totals[typ] == 0:
                ok = False
        if ok:
            opts[n_opt] = S
            n_opt += 1
    cap = 1024
    out = np.zeros((cap, 8), np.int64)
    n_out = 0
    if n_opt == 0:
        return out[:0]
    idx = np.zeros(8, np.int64)
    used = np.zeros((9, 4), np.int64)
    S = np.zeros(8, np.int64)
    a = 0
    while a >= 0:
        if idx[a] >= n_opt:
            idx[a] = 0
            a -= 1
            if a >= 0:
                idx[a] += 1
            continue
        S[a] = opts[idx[a]]
        ok = True
        for typ in range(4):
            used[a + 1, typ] = used[a, typ] + ((S[a] >> typ) & 1)
            if used[a + 1, typ] > totals[typ]:
                ok = False
        if not ok:
            idx[a] += 1
            continue
        if a < 7:
            a += 1
            idx[a] = 0
            continue
        if hall_feasible(S, totals, s, R):
            if n_out == cap:
                cap *= 2
                bigger = np.zeros((cap, 8), np.int64)
                bigger[:n_out] = out[:n_out]
                out = bigger
            out[n_out] = S
            n_out += 1
        idx[a] += 1
    return out[:n_out]


# ----------------------------------------------------------------------------- size before enumerating
RECORD_BYTES = 1000
"""Peak bytes per decision record while counting or verifying (records, observation classes and their
sorts), measured at m = 16, n = 4 (3.8 million records): ~500 (``hsa counts``) to ~830 (``hsa verify``
with every sensor)."""
_POP = [bin(S).count("1") for S in range(16)]


def _tuples_bound(caps: tuple, opts: tuple) -> int:
    """8-tuples over ``opts`` (type sets) in which type ``k`` occurs in at most ``caps[k]`` octants."""
    tracked = [k for k in range(4) if caps[k] < 8]
    if not tracked:
        return len(opts) ** 8
    shape = tuple(caps[k] + 1 for k in tracked)
    state = np.zeros(shape, np.int64)
    state[(0,) * len(tracked)] = 1
    for _ in range(8):
        new = np.zeros(shape, np.int64)
        for S in opts:
            inc = [S >> k & 1 for k in tracked]
            new[tuple(slice(i, None) for i in inc)] += state[tuple(slice(0, d - i) for d, i in zip(shape, inc))]
        state = new
    return int(state.sum())


def reach_times(grid: Grid, h: int, j: int) -> int:
    """Overt times ``t < tmax`` at which orbit ``(h, j)`` is reachable (:func:`~hsa_theory.solve.reachable_orbits`
    in closed form: an orbit is first reached at ``t = 2 j + h`` and a move that keeps it is always on offer)."""
    return max(0, grid.tmax - 2 * j - h) if 0 <= j <= grid.n - h else 0


def records_bound(grid: Grid, stop: float | None = None) -> tuple[int, bool]:
    """An upper bound of the decision records (rows) of :func:`symmetry_records` (and so of
    :func:`exhaustive_records`, which finds the same set), without enumerating anything.

    It counts octant type-set tuples that respect each type's total and each octant's size (every
    necessary condition but Hall's), within a few percent of the records on the paper's grids.
    Returns ``(bound, exact)``; past ``j = 200`` placed pegs the sum stops once it passes ``stop``
    (``exact`` is then False), so that it takes well under a second at any size.

    >>> records_bound(Grid(16, 3))[0], len(symmetry_records(Grid(16, 3))[0])
    (458512, 445435)
    """
    n, L = grid.n, grid.L
    memo: dict = {}
    total = 0
    for j in range(n + 1):
        for h in (0, 1):
            times = reach_times(grid, h, j)
            if not times:
                continue
            tot = (n - h - j, n - j, j, grid.n_cells - 2 * n + h + j)
            caps = tuple(min(x, 8) for x in tot)
            for l in range(1, L + 1):
                s = 8 ** (L - l)
                opts = tuple(S for S in range(1, 16) if _POP[S] <= s
                             and all(tot[k] > 0 for k in range(4) if S >> k & 1)
                             and sum(tot[k] for k in range(4) if S >> k & 1) >= s)
                key = (caps, opts)
                if key not in memo:
                    memo[key] = _tuples_bound(caps, opts)
                total += memo[key] * times
        if stop is not None and j >= 200 and total > stop:
            return total, False
    return total, True


def check_records_memory(grid: Grid, what: str = "enumerating the decision records of") -> int:
    """Refuse (:class:`~hsa_theory.memory.TooLarge`) before enumerating records that would not fit the
    memory budget; returns the bound of the records otherwise.  Takes milliseconds at any size.

    >>> from hsa_theory.memory import TooLarge
    >>> try:
    ...     check_records_memory(Grid(16, 10), "verifying")
    ... except TooLarge as e:
    ...     print(e)  # doctest: +ELLIPSIS
    verifying m=16, n=10 would need about ... of memory (about ... decision records), over the ...
    """
    rows, exact = records_bound(grid, stop=memory_budget() / RECORD_BYTES)
    require_memory(rows * RECORD_BYTES, f"{what} m={grid.m}, n={grid.n}",
                   f"{'about' if exact else 'more than'} {rows:.2g} decision records", at_least=not exact)
    return rows


def symmetry_records(grid: Grid) -> tuple[Records, CellRecords, int]:
    """The records of every reachable augmented state, by enumerating orbits.

    Returns the standard records, the deictic records and the number of orbit representatives.
    Refuses grids whose records would not fit the memory budget (:func:`check_records_memory`).
    """
    check_records_memory(grid)
    n, N, L, T = grid.n, grid.n_cells, grid.L, grid.tmax
    reach = reachable_orbits(grid)
    q = type_q(grid)
    parts = {k: [] for k in ("h", "j", "t", "l", "S", "Q")}
    dparts = {k: [] for k in ("h", "j", "t", "present", "qmin", "qmax")}
    reps = 0
    for h in (0, 1):
        for j in range(n + 1 - h):
            ts = [t for t in range(T) if reach[h, j, t]]
            if not ts:
                continue
            totals = type_counts(grid, h, j)
            present = int(sum(1 << typ for typ in range(4) if totals[typ] > 0))
            for t in ts:
                qt = q[h, j, t]
                dparts["h"].append(h), dparts["j"].append(j), dparts["t"].append(t)
                dparts["present"].append(present)
                dparts["qmin"].append(np.where(totals > 0, qt, 0))
                dparts["qmax"].append(np.where(totals > 0, qt, 0))
            for l in range(1, L + 1):
                s = 8 ** (L - l)
                tup = _feasible_tuples(totals, s, N - 8 * s)
                reps += len(tup) * len(ts)
                # Q of an octant = best type it holds; a table over the 16 type sets
                for t in ts:
                    qt = q[h, j, t]
                    best = np.array([max([qt[typ] for typ in range(4) if S >> typ & 1], default=INVALID)
                                     for S in range(16)], np.int64)
                    k = len(tup)
                    for name, val in (("h", h), ("j", j), ("t", t), ("l", l)):
                        parts[name].append(np.full(k, val, np.int64))
                    parts["S"].append(tup)
                    parts["Q"].append(best[tup])
    rows = Records(**{k: np.concatenate(v) if v else np.zeros((0, 8) if k in "SQ" else 0, np.int64)
                      for k, v in parts.items()})
    cells = CellRecords(h=np.array(dparts["h"], np.int64), j=np.array(dparts["j"], np.int64),
                        t=np.array(dparts["t"], np.int64), present=np.array(dparts["present"], np.int64),
                        qmin=np.array(dparts["qmin"], np.int64).reshape(-1, 4),
                        qmax=np.array(dparts["qmax"], np.int64).reshape(-1, 4))
    return rows, cells, reps


# ----------------------------------------------------------------------------- how many states a record stands for
@njit(cache=True)
def _ways(S, totals, s, R, lf):
    """Ground states of an orbit with cell counts ``totals`` (per type) whose 8 octants of ``s`` cells each
    hold exactly the type sets ``S`` (the rest of the grid: ``R`` cells): a sum of products of multinomials,
    by dynamic programming over the octants on the counts of pegs, disks and placed pegs used so far."""
    TU, TD, TP, TE = totals[0], totals[1], totals[2], totals[3]
    cur = np.zeros((TU + 1, TD + 1, TP + 1))
    cur[0, 0, 0] = 1.0
    for a in range(8):
        Sa = S[a]
        nxt = np.zeros_like(cur)
        for u in range(TU + 1):
            for d in range(TD + 1):
                for p in range(TP + 1):
                    w = cur[u, d, p]
                    if w == 0.0:
                        continue
                    e_used = a * s - u - d - p
                    for xu in range(1 if Sa & 1 else 0, (min(TU - u, s) if Sa & 1 else 0) + 1):
                        for xd in range(1 if Sa & 2 else 0, (min(TD - d, s) if Sa & 2 else 0) + 1):
                            for xp in range(1 if Sa & 4 else 0, (min(TP - p, s) if Sa & 4 else 0) + 1):
                                xe = s - xu - xd - xp
                                if xe < 0 or (xe > 0) != ((Sa & 8) != 0) or e_used + xe > TE:
                                    continue
                                nxt[u + xu, d + xd, p + xp] += w * np.exp(lf[s] - lf[xu] - lf[xd] - lf[xp] - lf[xe])
        cur = nxt
    total = 0.0
    for u in range(TU + 1):
        for d in range(TD + 1):
            for p in range(TP + 1):
                e = 8 * s - u - d - p
                if cur[u, d, p] > 0.0 and 0 <= e <= TE:
                    total += cur[u, d, p] * np.exp(lf[R] - lf[TU - u] - lf[TD - d] - lf[TP - p] - lf[TE - e])
    return total


@njit(cache=True)
def _ways_all(S, totals, s, R, lf):
    out = np.empty(S.shape[0])
    for r in range(S.shape[0]):
        out[r] = _ways(S[r], totals[r], s[r], R[r], lf)
    return out


def _log_factorials(N: int) -> np.ndarray:
    from scipy.special import gammaln
    return gammaln(np.arange(N + 1) + 1.0)


def record_weights(grid: Grid, rows: Records) -> np.ndarray:
    """How many reachable augmented states each record stands for (float64: at the paper's size they pass
    2^63): the ground states of its orbit ``(h, j)`` at its ``t`` whose focus has its octant type sets,
    times the foci of its level.  They sum to every reachable decision state (a test checks it).

    >>> g = Grid(4, 1)
    >>> from hsa_theory.solve import foci_per_ground_state, reachable_ground_states
    >>> round(record_weights(g, symmetry_records(g)[0]).sum()) == reachable_ground_states(g) * foci_per_ground_state(g)
    True
    """
    N, L = grid.n_cells, grid.L
    Ssorted = np.sort(rows.S, axis=1)  # the count does not depend on the octants' order
    low = np.zeros(len(rows), np.int64)
    for a in range(8):
        low |= Ssorted[:, a] << (4 * a)
    key = (rows.j << 38) | (rows.h << 37) | (rows.l << 32) | low
    uniq, inv = np.unique(key, return_inverse=True)
    h, j, l = (uniq >> 37) & 1, uniq >> 38, (uniq >> 32) & 31
    S = np.stack([(uniq >> (4 * a)) & 15 for a in range(8)], axis=1)
    totals = np.stack([grid.n - h - j, grid.n - j, j, N - 2 * grid.n + h + j], axis=1)
    s = 8 ** (L - l)
    ways = _ways_all(S, totals, s, N - 8 * s, _log_factorials(N))
    return (ways * 8.0 ** (l - 1))[inv.ravel()]


def cell_record_weights(grid: Grid, cells: CellRecords) -> np.ndarray:
    """How many reachable ground states each deictic record stands for: its orbit's size."""
    lf = _log_factorials(grid.n_cells)
    T = np.stack([type_counts(grid, int(h), int(j)) for h, j in zip(cells.h, cells.j)]) if len(cells) else np.zeros((0, 4), np.int64)
    return np.exp(lf[grid.n_cells] - lf[T].sum(axis=1))


# ----------------------------------------------------------------------------- concrete witnesses
def realize(grid: Grid, h: int, j: int, l: int, S, rng: np.random.Generator | None = None
            ) -> tuple[np.ndarray, np.ndarray, int]:
    """A ground state of orbit ``(h, j)`` whose level-``l`` focus 0 has octant type sets ``S``.

    Returns ``(pegs, disks, prefix)``.  With ``rng``, cells are placed at random within each
    octant and outside the focus (any such placement has the same record).
    """
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import maximum_flow

    S = np.asarray(S, np.int64)
    N, L = grid.n_cells, grid.L
    s = 8 ** (L - l)
    R = N - 8 * s
    totals = type_counts(grid, h, j)
    if not hall_feasible(S, totals, s, R):
        raise ValueError(f"no state of orbit (h={h}, j={j}) shows octant type sets {S.tolist()} at level {l}")
    # flow: 0 source, 1..4 types, 5..12 octants, 13 outside, 14 sink (after the mandatory cells)
    base = np.array([[(S[a] >> typ) & 1 for typ in range(4)] for a in range(8)], np.int64)
    supply = totals - base.sum(axis=0)
    cap = np.zeros((15, 15), np.int64)
    cap[0, 1:5] = supply
    for a in range(8):
        for typ in range(4):
            if base[a, typ]:
                cap[1 + typ, 5 + a] = N
        cap[5 + a, 14] = s - base[a].sum()
    cap[1:5, 13] = N
    cap[13, 14] = R
    flow = maximum_flow(csr_matrix(cap.astype(np.int32)), 0, 14).flow.toarray()
    counts = np.zeros((9, 4), np.int64)  # octants 0..7 then outside
    counts[:8] = base + flow[1:5, 5:13].T
    counts[8] = flow[1:5, 13]
    ty = np.empty(N, np.int64)
    for blk in range(9):
        lo, hi = (blk * s, (blk + 1) * s) if blk < 8 else (8 * s, N)
        block = np.repeat(np.arange(4), counts[blk])
        if rng is not None:
            block = rng.permutation(block)
        ty[lo:hi] = block
    pegs = list(np.flatnonzero((ty == 0) | (ty == 2)))
    disks = np.flatnonzero((ty == 1) | (ty == 2))
    if h:
        pegs.append(HAND)
    pegs = np.array(pegs, np.int64)
    if rng is not None:
        pegs = rng.permutation(pegs)
        disks = rng.permutation(disks)
    return pegs, disks, 0
