"""The MDP as matrices, for another solver: every reachable state, explicit, with ``t`` part of the state.

:func:`export_mdp` enumerates the states reachable from every start state (``n`` pegs and ``n``
disks on distinct cells, t = 0) of the ground MDP (actions: the ``m^3`` cells) or of the HSA
augmented MDP (actions: the 8 octants of the focus; level and focus are part of the state), and
returns the transition matrix ``P`` (``scipy.sparse``, shape ``(S*A, S)``, row ``s*A + a``), the
rewards ``R`` (length ``S*A``), the start states and the terminal mask (``t = tmax``: absorbing,
reward 0, so ``V = 0`` there).  The matrices do not depend on a discount: a solver for ``gamma < 1``
multiplies the next state's value by ``gamma`` on the rows of :meth:`MatrixMDP.overt_rows` only (the
overt stages; the sense levels between them are not discounted, as in :mod:`hsa_theory.solve`).  It is explicit, so it refuses past :data:`EXPORT_LIMIT`
state-actions, or past the memory budget, with one line.

Undiscounted backward induction on the matrices gets the paper's ``V* = n`` from every start state:

>>> import numpy as np
>>> from hsa_theory import Grid
>>> mdp = export_mdp(Grid(2, 2), kind="hsa")
>>> mdp.P.shape, mdp.n_actions, len(mdp.initial)
((31360, 3920), 8, 420)
>>> V = np.zeros(mdp.n_states)
>>> for _ in range(mdp.horizon):
...     V = np.where(mdp.terminal, 0.0, (mdp.R + mdp.P @ V).reshape(-1, mdp.n_actions).max(axis=1))
>>> set(V[mdp.initial].tolist())
{2.0}
>>> mdp.decode(int(mdp.initial[0]))
{'t': 0, 'pegs': [2, 3], 'disks': [0, 1], 'holding': False, 'level': 1, 'prefix': 0}
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from .grid import HAND, Grid
from .memory import require_memory
from .solve import foci_per_ground_state, reachable_ground_states
from .views import Abstraction, decision_view, state_view
from .world import move_effect

KINDS = ("ground", "hsa")
EXPORT_LIMIT = 5_000_000
"""Most state-actions (rows of ``P``) :func:`export_mdp` builds (it enumerates them in Python)."""
BYTES_PER_ROW = 64
"""Peak bytes per state-action while building (the COO triplets, the CSR copy, the state index)."""


@dataclass(frozen=True)
class MatrixMDP:
    """An explicit finite MDP (see the module docstring)."""

    P: object
    """``scipy.sparse.csr_matrix`` of shape ``(S*A, S)``: row ``s*A + a`` is the next-state distribution."""
    R: np.ndarray
    """Reward of each state-action, length ``S*A``."""
    n_actions: int
    initial: np.ndarray
    """Indices of the start states."""
    terminal: np.ndarray
    """Bool mask of the terminal states (absorbing, reward 0)."""
    states: list
    """State ``i`` as ``(t, pegs, disks)`` (ground) or ``(t, level, prefix, pegs, disks)`` (hsa), cell tuples."""
    kind: str
    horizon: int
    """Steps after which every path has reached a terminal state (``tmax``, times ``L`` for hsa)."""

    @property
    def n_states(self) -> int:
        return len(self.states)

    def overt_rows(self) -> np.ndarray:
        """Bool per row of ``P``: the state-action is an overt stage (a move-effect: ``t`` advances), the
        one step a discount ``gamma`` applies to (every live row of the ground MDP; level ``L`` of hsa)."""
        t = np.array([s[0] for s in self.states], np.int64)
        return t[self.P.indices] > np.repeat(t, self.n_actions)   # deterministic: one successor per row

    def decode(self, i: int) -> dict:
        """State ``i`` in words: ``t``, ``pegs`` (``-1``: in hand), ``disks``, ``holding`` (and ``level``, ``prefix``)."""
        s = self.states[i]
        t, pegs, disks = (s[0], s[3], s[4]) if self.kind == "hsa" else s
        out = {"t": t, "pegs": list(pegs), "disks": list(disks), "holding": HAND in pegs}
        if self.kind == "hsa":
            out.update(level=s[1], prefix=s[2])
        return out


def export_size(grid: Grid, kind: str) -> int:
    """State-actions of :func:`export_mdp` (exact: reachable states by orbit counting, times actions)."""
    ground = int(reachable_ground_states(grid)) + _terminal_states(grid)
    if kind == "ground":
        return ground * grid.n_cells
    return (int(reachable_ground_states(grid)) * foci_per_ground_state(grid) + _terminal_states(grid)) * 8


def _terminal_states(grid: Grid) -> int:
    """Ground states reachable at ``t = tmax``."""
    return int(reachable_ground_states(Grid(grid.m, grid.n, grid.tmax + 1), per_t=True)[grid.tmax])


def export_mdp(grid: Grid, kind: str = "ground") -> MatrixMDP:
    """The ground (``kind="ground"``) or HSA (``kind="hsa"``) MDP of ``grid`` as matrices."""
    if kind not in KINDS:
        raise ValueError(f"unknown kind {kind!r}; choose {' or '.join(KINDS)}")
    if not isinstance(grid, Grid):
        raise ValueError(f"grid must be a hsa_theory.Grid, got {type(grid).__name__}")
    rows = export_size(grid, kind)
    if rows > EXPORT_LIMIT:
        raise ValueError(f"exporting the {kind} MDP of m={grid.m}, n={grid.n}, tmax={grid.tmax} would build "
                         f"{rows:,} state-actions, over {EXPORT_LIMIT:,}; use a smaller grid")
    require_memory(rows * BYTES_PER_ROW, f"exporting the {kind} MDP of m={grid.m}, n={grid.n}", f"{rows:,} state-actions")
    from scipy.sparse import csr_matrix

    N, n, L, T = grid.n_cells, grid.n, grid.L, grid.tmax
    hsa = kind == "hsa"
    A = 8 if hsa else N
    index: dict = {}
    states: list = []

    def add(s) -> int:
        i = index.get(s)
        if i is None:
            i = index[s] = len(states)
            states.append(s)
        return i

    def ground_of(t, pegs, disks):
        return (t, 1, 0, pegs, disks) if hsa else (t, pegs, disks)

    for D in itertools.combinations(range(N), n):
        free = [c for c in range(N) if c not in D]
        for Pg in itertools.combinations(free, n):
            add(ground_of(0, Pg, D))
    initial = np.arange(len(states))
    nxt, rew = [], []
    buf_p = np.empty(n, np.int64)
    k = 0
    while k < len(states):  # breadth first: every successor is appended, so the loop visits all
        s = states[k]
        t, pegs, disks = (s[0], s[3], s[4]) if hsa else s
        if t == T:
            nxt.extend([k] * A)
            rew.extend([0.0] * A)
        elif hsa and s[1] < L:
            for a in range(A):
                nxt.append(add((t, s[1] + 1, 8 * s[2] + a, pegs, disks)))
                rew.append(0.0)
        else:
            d_arr = np.array(disks, np.int64)
            cells = [8 * s[2] + a for a in range(8)] if hsa else range(N)
            for c in cells:
                buf_p[:] = pegs
                r = move_effect(buf_p, d_arr, c)
                nxt.append(add(ground_of(t + 1, tuple(sorted(buf_p.tolist())), disks)))
                rew.append(float(r))
        k += 1
    S = len(states)
    P = csr_matrix((np.ones(S * A), (np.arange(S * A), np.array(nxt, np.int64))), shape=(S * A, S))
    terminal = np.array([s[0] == T for s in states], bool)
    return MatrixMDP(P=P, R=np.array(rew), n_actions=A, initial=initial, terminal=terminal, states=states,
                     kind=kind, horizon=T * (L if hsa else 1))


def greedy_loss(grid: Grid, phi) -> dict:
    """The exact value lost by acting greedily on a state abstraction's class Q*, on a grid small enough
    to export (:func:`export_mdp`, kind ``hsa``).

    A class's Q* is the mean of its reachable decision states' Q* (each concrete state once); the agent
    takes an action of greatest class Q* and ties are broken against it (worst case).  The grid's
    ``gamma`` discounts each overt stage; values are exact (scaled integers) and reported in real units.  Returns the
    largest ``V* - V^greedy`` over every reachable decision state and over the start states, and its
    mean over the start distribution (uniform over the start states).  ``phi`` is called on every state
    (on its :class:`~hsa_theory.views.StateView` for a ``state=True`` abstraction).

    >>> from hsa_theory import Grid
    >>> greedy_loss(Grid(2, 2), lambda v: (v.holding, v.t, v.level, tuple(o.bits for o in v.octants)))
    {'worst_state': 0.0, 'worst_start': 0.0, 'mean_start': 0.0}
    >>> greedy_loss(Grid(2, 2), lambda v: v.holding)["mean_start"] > 0
    True
    """
    abst = phi if isinstance(phi, Abstraction) else Abstraction(phi)
    if abst.action_key is not None or abst.ground:
        raise ValueError(f"greedy_loss takes a state abstraction (a phi without action_key, not ground); {abst.name} is not")
    mdp = export_mdp(grid, "hsa")
    A, S = mdp.n_actions, mdp.n_states
    succ = mdp.P.indices.reshape(S, A)        # deterministic: one successor per state-action
    R = np.rint(mdp.R).astype(np.int64).reshape(S, A)
    overt = mdp.overt_rows().reshape(S, A)
    # exact backward induction in scaled integers (Grid.value_scale; the solvers' own arithmetic)
    K, p, q = grid.value_scale, grid.gamma.numerator, grid.gamma.denominator

    def backup(W):
        nxt = W[succ]
        return np.where(overt, R * K + (p * nxt) // q, nxt) if K > 1 else R + nxt
    V = np.zeros(S, np.int64)
    for _ in range(mdp.horizon):
        V = np.where(mdp.terminal, 0, backup(V).max(axis=1))
    Q = backup(V)
    live = np.flatnonzero(~mdp.terminal)
    ids: dict = {}
    view = state_view if abst.state else decision_view
    cls = np.array([ids.setdefault(abst.phi(view(grid, s[3], s[4], s[0], s[1], s[2])), len(ids))
                    for s in (mdp.states[i] for i in live)], np.int64)
    # integer sums (Python ints past the scale of gamma = 1): one count per class, so exact ties
    sums = np.zeros((len(ids), A), np.int64 if K == 1 else object)
    np.add.at(sums, cls, Q[live] if K == 1 else Q[live].astype(object))
    greedy = np.zeros((S, A), bool)
    greedy[live] = sums[cls] == sums[cls].max(axis=1, keepdims=True)
    W = np.zeros(S, np.int64)
    for _ in range(mdp.horizon):
        W = np.where(mdp.terminal, 0, np.where(greedy, backup(W), np.iinfo(np.int64).max).min(axis=1))
    loss = V - W
    return {"worst_state": float(grid.real(loss[live].max())), "worst_start": float(grid.real(loss[mdp.initial].max())),
            "mean_start": float(Fraction(sum(loss[mdp.initial].tolist()), grid.value_scale * len(mdp.initial)))}
