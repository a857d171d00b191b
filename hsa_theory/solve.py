"""Exact Q* and V* of tabular pegs on disks by finite-horizon dynamic programming.

Two exact solvers, both plain backward induction over ground states, never a closed form:

* :func:`explicit_values` solves the ground MDP over every explicit ground state that has a given
  disk set (pegs as sorted cell tuples); it is feasible for small grids and assumes nothing.
* :func:`overt_values` solves it over the orbits of the cell-permutation group.  The ground
  MDP's rules mention cells only through "peg here?" and "disk here?", so any permutation of the
  ``m^3`` cells (applied to pegs and disks alike) maps states to states, actions to actions and
  preserves rewards; ``V*`` is therefore constant on orbits, and the orbit of a state is named by
  ``(h, j)``: peg in hand or not, and ``j`` pegs standing on disks.  Tests check it against
  :func:`explicit_values` on every state of small grids.

The augmented MDP (level, focus) adds no reward between levels and is deterministic, so
``Q*(s, a) = max over cells c in octant a of [r(c) + V*(next ground state, t + 1)]``:
:func:`q_cells` gives the bracket for every cell (the ground MDP's own Q*, which Deictic Image
Mapping sees) and :func:`q_values` the 8 octant values of an augmented state.

Cell **types** (one per cell, in the order of the ``full`` sensor's channels):
``U`` unplaced peg (0), ``D`` unoccupied disk (1), ``PD`` placed peg (2), ``E`` neither (3).

>>> from hsa_theory.grid import Grid
>>> g = Grid(16, 3)
>>> W = overt_values(g)
>>> int(W[0, 0, 0]), int(W[1, 0, 1])        # empty hand at t=0: 3 places; holding at t=1: 3 places
(3, 3)
>>> closed_form_value(g, h=0, t=0)
3
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .grid import HAND, Grid

U, D, PD, E = 0, 1, 2, 3
TYPE_NAMES = ("unplaced peg", "unoccupied disk", "placed peg", "empty")
INVALID = -(2**30)
"""Value stored for combinations that name no state (e.g. holding a peg with all ``n`` placed)."""


# ----------------------------------------------------------------------------- orbit (h, j) world
def type_counts(grid: Grid, h: int, j: int) -> np.ndarray:
    """Number of cells of each type ``[U, D, PD, E]`` in a state of orbit ``(h, j)``."""
    n, N = grid.n, grid.n_cells
    return np.array([n - h - j, n - j, j, N - 2 * n + h + j], np.int64)


@njit(cache=True)
def successor(h: int, j: int, typ: int) -> tuple[int, int, int]:
    """``(h', j', reward)`` after move-effect at a cell of type ``typ`` in orbit ``(h, j)``."""
    if h == 0:
        if typ == U:
            return 1, j, 0
        if typ == PD:
            return 1, j - 1, -1
        return 0, j, 0
    if typ == D:
        return 0, j + 1, 1
    if typ == E:
        return 0, j, 0
    return 1, j, 0


def _valid(grid: Grid, h: int, j: int) -> bool:
    return 0 <= j <= grid.n - h


def backup(grid: Grid, r: int, v_next: int) -> int:
    """``r + gamma * V*(next)`` in scaled units (:attr:`~hsa_theory.grid.Grid.value_scale`): one overt stage.

    With ``gamma = p/q`` and scale ``K = q^tmax``, ``K V*_t`` is an integer whose denominator-free part
    keeps ``q^t`` as a factor, so ``p * K V*_{t+1} / q`` is exact; at ``gamma = 1`` it is ``r + V``.
    """
    g = grid.gamma
    if g == 1:
        return r + v_next
    return r * grid.value_scale + (g.numerator * v_next) // g.denominator


def overt_values(grid: Grid) -> np.ndarray:
    """``V*[h, j, t]`` at an overt stage (level 1) by backward induction over orbits.

    Shape ``(2, n + 1, tmax + 1)``; ``t = tmax`` is terminal (value 0); combinations that name no
    state hold :data:`INVALID`.  Values are scaled by :attr:`~hsa_theory.grid.Grid.value_scale` (1 at
    ``gamma = 1``): integers, exact.
    """
    n, T = grid.n, grid.tmax
    W = np.full((2, n + 1, T + 1), INVALID, np.int64)
    for h in (0, 1):
        for j in range(n + 1):
            if _valid(grid, h, j):
                W[h, j, T] = 0
    for t in range(T - 1, -1, -1):
        for h in (0, 1):
            for j in range(n + 1):
                if not _valid(grid, h, j):
                    continue
                cnt = type_counts(grid, h, j)
                W[h, j, t] = max(backup(grid, r, int(W[h2, j2, t + 1]))
                                 for h2, j2, r in (successor(h, j, typ) for typ in range(4) if cnt[typ] > 0))
    return W


def type_q(grid: Grid, W: np.ndarray | None = None) -> np.ndarray:
    """``q[h, j, t, type]`` = reward + ``gamma V*`` after move-effect at a cell of that type (scaled as
    :func:`overt_values`).

    Shape ``(2, n + 1, tmax, 4)``; :data:`INVALID` where no such cell exists.
    """
    W = overt_values(grid) if W is None else W
    n, T = grid.n, grid.tmax
    q = np.full((2, n + 1, T, 4), INVALID, np.int64)
    for h in (0, 1):
        for j in range(n + 1):
            if not _valid(grid, h, j):
                continue
            cnt = type_counts(grid, h, j)
            for t in range(T):
                for typ in range(4):
                    if cnt[typ] > 0:
                        h2, j2, r = successor(h, j, typ)
                        q[h, j, t, typ] = backup(grid, r, int(W[h2, j2, t + 1]))
    return q


def value_book(grid: Grid) -> np.ndarray:
    """The sorted distinct values of :func:`type_q` over every state: every ``Q*`` of a cell (and so of an
    octant, the best of its cells) is one of them.  The exhaustive records store a value's index here
    when ``gamma < 1`` (8 bits per octant), and nothing at ``gamma = 1`` (an empty book: the values themselves)."""
    if grid.gamma == 1:
        return np.zeros(0, np.int64)
    q = type_q(grid)
    return np.unique(q[q != INVALID])


def reachable_orbits(grid: Grid) -> np.ndarray:
    """``reach[h, j, t]``: some state of orbit ``(h, j)`` is reachable at overt time ``t``.

    The set of reachable ground states is a union of orbits (the initial states are closed under
    cell permutations and the rules commute with them), so this is exact reachability.
    """
    n, T = grid.n, grid.tmax
    reach = np.zeros((2, n + 1, T + 1), bool)
    reach[0, 0, 0] = True
    for t in range(T):
        for h in (0, 1):
            for j in range(n + 1):
                if not reach[h, j, t]:
                    continue
                cnt = type_counts(grid, h, j)
                for typ in range(4):
                    if cnt[typ] > 0:
                        h2, j2, _ = successor(h, j, typ)
                        reach[h2, j2, t + 1] = True
    return reach


def reachable_ground_states(grid: Grid, per_t: bool = False):
    """Number of reachable ground states at decision times, by counting orbits.

    A state of orbit ``(h, j)`` is fixed by its disk set, which ``j`` disks carry a peg and where
    the ``n - h - j`` unplaced pegs stand among the ``m^3 - n`` cells without a disk.
    """
    N, n, T = grid.n_cells, grid.n, grid.tmax
    reach = reachable_orbits(grid)
    out = []
    for t in range(T):
        k = 0
        for h in (0, 1):
            for j in range(n + 1 - h):
                if reach[h, j, t]:
                    k += math.comb(n, j) * math.comb(N - n, n - h - j)
        out.append(math.comb(N, n) * k)
    return out if per_t else sum(out)


def foci_per_ground_state(grid: Grid) -> int:
    """Foci over all levels, ``sum_l 8^(l-1)``: augmented states per ground state (per level:
    :meth:`Grid.n_foci`)."""
    return sum(8 ** (l - 1) for l in range(1, grid.L + 1))


def closed_form_value(grid: Grid, h: int, t: int) -> int:
    """The value the paper's proof implies at an overt stage: it depends on ``h`` and time left only.

    With ``T = tmax - t`` stages left, ``floor(T/2)`` with an empty hand and ``ceil(T/2)`` holding.
    It equals :func:`overt_values` on every reachable state (there are never fewer unplaced pegs
    than the time left can place), and fails on unreachable ones, e.g. all pegs placed at ``t = 0``.
    """
    left = grid.tmax - t
    return (left + 1) // 2 if h else left // 2


# ----------------------------------------------------------------------------- one explicit state
def cell_types(grid: Grid, pegs: np.ndarray, disks: np.ndarray) -> np.ndarray:
    """Type (``U``, ``D``, ``PD`` or ``E``) of every cell, in Morton order."""
    ty = np.full(grid.n_cells, E, np.int64)
    ty[np.asarray(disks)] = D
    for p in np.asarray(pegs):
        if p != HAND:
            ty[p] = PD if ty[p] == D else U
    return ty


def orbit_of(pegs: np.ndarray, disks: np.ndarray) -> tuple[int, int]:
    """``(h, j)`` of a ground state."""
    pegs = np.asarray(pegs)
    h = int((pegs == HAND).any())
    j = int(np.isin(pegs[pegs != HAND], np.asarray(disks)).sum())
    return h, j


def q_cells(grid: Grid, pegs: np.ndarray, disks: np.ndarray, t: int) -> np.ndarray:
    """Q* of the ground MDP for each cell (Morton order) at overt time ``t < tmax``.

    >>> import numpy as np
    >>> g = Grid(2, 1)
    >>> q_cells(g, np.array([0]), np.array([7]), 0).tolist()   # grasping the peg is worth 1
    [1, 0, 0, 0, 0, 0, 0, 0]
    """
    if not 0 <= t < grid.tmax:
        raise ValueError(f"overt time t must be in 0..{grid.tmax - 1}, got {t}")
    h, j = orbit_of(pegs, disks)
    return type_q(grid)[h, j, t][cell_types(grid, pegs, disks)]


def q_values(grid: Grid, pegs: np.ndarray, disks: np.ndarray, t: int, level: int, prefix: int) -> np.ndarray:
    """Q* of the augmented state ``(pegs, disks, t, level, prefix)`` for the 8 octants.

    >>> import numpy as np
    >>> g = Grid(4, 1)
    >>> q_values(g, np.array([63]), np.array([0]), 0, 1, 0).tolist()   # the peg sits in octant 7
    [0, 0, 0, 0, 0, 0, 0, 1]
    """
    if not 1 <= level <= grid.L or not 0 <= prefix < 8 ** (level - 1):
        raise ValueError(f"no focus prefix {prefix} at level {level} of a grid with L={grid.L}")
    q = q_cells(grid, pegs, disks, t)
    per = grid.cells_per_octant(level)
    start = prefix * 8 * per
    return q[start:start + 8 * per].reshape(8, per).max(axis=1)


# ----------------------------------------------------------------------------- explicit ground DP
@njit(cache=True)
def binomials(N: int, k: int) -> np.ndarray:
    """``B[a, b] = C(a, b)`` for ``a <= N``, ``b <= k``."""
    B = np.zeros((N + 1, k + 1), np.int64)
    for a in range(N + 1):
        B[a, 0] = 1
        for b in range(1, min(a, k) + 1):
            B[a, b] = B[a - 1, b - 1] + (B[a - 1, b] if b <= a - 1 else 0)
    return B


@njit(cache=True)
def rank_set(cells: np.ndarray, k: int, B: np.ndarray) -> int:
    """Combinatorial-number-system rank of the sorted ``cells[:k]``."""
    r = 0
    for i in range(k):
        r += B[cells[i], i + 1]
    return r


@njit(cache=True)
def unrank_set(r: int, k: int, N: int, B: np.ndarray, out: np.ndarray) -> None:
    """Inverse of :func:`rank_set`: the sorted ``k``-subset of ``0..N-1`` with rank ``r``."""
    c = N - 1
    for i in range(k - 1, -1, -1):
        while B[c, i + 1] > r:
            c -= 1
        out[i] = c
        r -= B[c, i + 1]
        c -= 1


@njit(cache=True)
def explicit_successors(P: np.ndarray, k: int, h: int, disk: np.ndarray, B: np.ndarray, tmp: np.ndarray,
                        nh: np.ndarray, nr: np.ndarray, rew: np.ndarray, ty: np.ndarray) -> None:
    """For the explicit state (pegs ``P[:k]`` sorted, ``h``), fill per cell ``c``: its type ``ty[c]``,
    the reward ``rew[c]`` of move-effect there and the successor: hand ``nh[c]`` and the rank ``nr[c]``
    of the successor's peg set (``n`` pegs if ``nh = 0``, ``n - 1`` if ``nh = 1``).

    Ranks of ``P`` with one peg removed or one cell inserted are prefix sums of the
    combinatorial number system, so each cell costs O(1); ``tmp`` (length ``k + 1``) is scratch.
    """
    N = disk.shape[0]
    own = rank_set(P, k, B)
    # tmp[i] = sum_{u < i} C(P_u, u + 1);  below/above parts give the ranks of the neighbours
    tmp[0] = 0
    for i in range(k):
        tmp[i + 1] = tmp[i] + B[P[i], i + 1]
    pos = 0  # P[pos] is the first peg cell >= c
    shifted = 0  # sum_{u >= pos} C(P_u, u + 2): the pegs after c move up one place
    for i in range(k):
        shifted += B[P[i], i + 2] if i + 2 < B.shape[1] else 0
    for c in range(N):
        while pos < k and P[pos] < c:
            shifted -= B[P[pos], pos + 2] if pos + 2 < B.shape[1] else 0
            pos += 1
        if pos < k and P[pos] == c:  # a peg is here
            ty[c] = PD if disk[c] else U
            nh[c] = 1
            if h == 0:  # grasp it: the pegs after it move down one place
                rew[c] = -1 if disk[c] else 0
                down = 0
                for i in range(pos + 1, k):
                    down += B[P[i], i]
                nr[c] = tmp[pos] + down
            else:  # holding: no-op
                rew[c] = 0
                nr[c] = own
        else:
            ty[c] = D if disk[c] else E
            if h == 0:  # nothing to grasp: no-op
                nh[c], rew[c] = 0, 0
                nr[c] = own
            else:  # place the held peg at c
                nh[c], rew[c] = 0, (1 if disk[c] else 0)
                nr[c] = tmp[pos] + B[c, pos + 1] + shifted


@njit(cache=True)
def explicit_q(nh: np.ndarray, nr: np.ndarray, rew: np.ndarray, W0n: np.ndarray, W1n: np.ndarray,
               q: np.ndarray, disc: np.ndarray) -> None:
    """``q[c] = rew[c] + gamma V*(successor, t + 1)`` from the successor arrays and ``V*`` at ``t + 1``;
    ``disc = (scale, p, q)`` of ``gamma = p/q`` (:func:`backup`; ``(1, 1, 1)``: undiscounted, as it always was)."""
    if disc[1] == disc[2]:
        for c in range(q.shape[0]):
            q[c] = rew[c] + (W0n[nr[c]] if nh[c] == 0 else W1n[nr[c]])
        return
    for c in range(q.shape[0]):
        q[c] = rew[c] * disc[0] + (disc[1] * (W0n[nr[c]] if nh[c] == 0 else W1n[nr[c]])) // disc[2]


@njit(cache=True)
def state_q(r: int, k: int, h: int, disk: np.ndarray, B: np.ndarray, W0n: np.ndarray, W1n: np.ndarray,
            P: np.ndarray, tmp: np.ndarray, nh: np.ndarray, nr: np.ndarray, rew: np.ndarray, ty: np.ndarray,
            q: np.ndarray, disc: np.ndarray) -> int:
    """One step of the backward induction: ``q[c]`` of every cell of the explicit state of rank ``r`` (``k``
    pegs on the grid, ``h`` in hand) from ``V*`` at ``t + 1``; returns ``max q``.  ``P`` gets the pegs,
    ``ty`` each cell's type; the rest is scratch; ``disc``: :func:`discount`.  :func:`explicit_dp` and the
    exhaustive records share it."""
    unrank_set(r, k, disk.shape[0], B, P)
    explicit_successors(P, k, h, disk, B, tmp, nh, nr, rew, ty)
    explicit_q(nh, nr, rew, W0n, W1n, q, disc)
    return q.max()


@njit(cache=True)
def explicit_dp(disk: np.ndarray, n: int, tmax: int, B: np.ndarray, disc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """V* over every explicit ground state with disk mask ``disk`` (bool per cell), scaled by ``disc``
    (:func:`discount`).

    Returns ``(W0, W1)``: ``W0[t, rank]`` for ``n`` pegs on the grid (empty hand) and ``W1[t, rank]``
    for ``n - 1`` pegs on the grid (one in hand), ``t = 0..tmax``.
    """
    N = disk.shape[0]
    W0 = np.zeros((tmax + 1, B[N, n]), np.int64)
    W1 = np.zeros((tmax + 1, B[N, n - 1]), np.int64)
    P = np.empty(n + 1, np.int64)
    tmp = np.empty(n + 1, np.int64)
    nh = np.empty(N, np.int64)
    nr = np.empty(N, np.int64)
    rew = np.empty(N, np.int64)
    ty = np.empty(N, np.int64)
    q = np.empty(N, np.int64)
    for t in range(tmax - 1, -1, -1):
        for h in range(2):
            k = n - h
            Wt = W0[t] if h == 0 else W1[t]
            for r in range(Wt.shape[0]):
                Wt[r] = state_q(r, k, h, disk, B, W0[t + 1], W1[t + 1], P, tmp, nh, nr, rew, ty, q, disc)
    return W0, W1


def explicit_values(grid: Grid, disks) -> tuple[np.ndarray, np.ndarray]:
    """V* of every explicit ground state with the given disks (see :func:`explicit_dp`).

    >>> g = Grid(2, 1)
    >>> W0, W1 = explicit_values(g, [7])
    >>> int(W0[0].max()), int(W1[1].max())
    (1, 1)
    """
    disk = np.zeros(grid.n_cells, np.bool_)
    disk[np.asarray(disks)] = True
    return explicit_dp(disk, grid.n, grid.tmax, binomials(grid.n_cells, grid.n), discount(grid))


def discount(grid: Grid) -> np.ndarray:
    """``(scale, p, q)`` of ``gamma = p/q`` for the compiled solvers (``(1, 1, 1)`` at ``gamma = 1``)."""
    return np.array([grid.value_scale, grid.gamma.numerator, grid.gamma.denominator], np.int64)
