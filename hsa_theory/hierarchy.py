"""The rest of Li, Walsh and Littman's hierarchy: model- and Q^pi-irrelevance, decided on the explicit MDP.

Li, Walsh and Littman (2006, *Towards a unified theory of state abstraction for MDPs*, Definition 2)
order five classes of abstraction.  For any two states ``s1``, ``s2`` with ``phi(s1) = phi(s2)`` and
every action ``a``:

* **model-irrelevant**: ``R(s1, a) = R(s2, a)`` and ``P(c | s1, a) = P(c | s2, a)`` for every class
  ``c`` (the terminal states, ``t = tmax``, form one class of their own);
* **Q^pi-irrelevant**: ``Q^pi(s1, a) = Q^pi(s2, a)``;
* Q*-, a*- and pi*-irrelevant: :mod:`hsa_theory.verify`.

LWL ask Q^pi-irrelevance for every policy; this module decides it for **one given policy**, by default
the uniformly random *abstract* policy: every abstract action equally likely (each of the 8 octants;
for a state-action abstraction, each action key on offer and then each action carrying it).  ``Q^pi``
is exact up to float64 rounding: backward induction over the finite horizon (``t`` is part of the
state), values equal within :data:`TOLERANCE` (at ``gamma < 1``: in exact fractions, equal exactly).  A state-action abstraction (an ``action_key``) is read
as :mod:`hsa_theory.verify` reads it for Q*: every action carrying one key, in every state with one
``phi``, must agree (reward and next class; ``Q^pi``).

For a policy that is a function of the class, model-irrelevance implies Q^pi-irrelevance (classes,
keys and rewards then form an MDP of their own) and Q*-irrelevance, and Q* implies a* implies pi*;
LWL's step from Q^pi to Q* takes ``pi = pi*`` and so needs every policy.  ``tests/theory/test_hierarchy.py``
checks the whole chain ``model => Q^pi => Q* => a* => pi*`` on random abstractions.

The MDP is the explicit one of :func:`hsa_theory.mdp.export_mdp` (``hsa``; ``ground`` for a ground
abstraction such as Deictic Image Mapping), so grids past its :data:`~hsa_theory.mdp.EXPORT_LIMIT`
state-actions (m = 4, n = 2 and larger) are refused with one line.  The user's functions are called once
per distinct view.

>>> from hsa_theory import Grid
>>> from hsa_theory.views import BUILTIN
>>> v = hierarchy_verdicts(Grid(4, 1), BUILTIN["full"])   # where in an octant a peg stands: not seen
>>> v["model_irrelevant"]["class"], v["q_pi_irrelevant"]["class"], v["q_pi_irrelevant"]["policy"]
(False, True, 'uniform')
>>> hierarchy_verdicts(Grid(2, 2), BUILTIN["full"])["model_irrelevant"]["class"]   # at m = 2 it sees every cell
True
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from fractions import Fraction
from typing import Callable

import numpy as np

from .decisions import Records
from .draw import draw_state
from .grid import Grid
from .mdp import EXPORT_LIMIT, MatrixMDP, export_mdp, export_size
from .views import CONTENTS, Abstraction, BadAbstraction, DecisionView, GroundView, StateView, call_on_views, state_view

TOLERANCE = 1e-9
"""Two Q^pi values closer than this are equal (float64 backward induction; exact for the uniform policy
on the grids this module takes, whose values are multiples of ``8^-horizon``)."""
PROPERTIES = ("model_irrelevant", "q_pi_irrelevant")


@dataclass(frozen=True)
class _Explicit:
    """The explicit MDP with what the checks read: per state its view (index into ``views``; -1 terminal),
    successor and reward per action, and per state and action the bits of the action's region (an octant,
    or a cell) as a :class:`~hsa_theory.views.Contents` index."""

    mdp: MatrixMDP
    live: np.ndarray
    succ: np.ndarray
    R: np.ndarray
    t: np.ndarray
    level: np.ndarray
    view_of: np.ndarray
    views: list
    region: np.ndarray


@functools.lru_cache(maxsize=4)
def _explicit(grid: Grid, ground: bool) -> _Explicit:
    kind = "ground" if ground else "hsa"
    mdp = export_mdp(grid, kind)
    S, A, N, L = mdp.n_states, mdp.n_actions, grid.n_cells, grid.L
    if not (np.diff(mdp.P.indptr) == 1).all():
        raise AssertionError("the explicit MDP is deterministic: one successor per state-action")
    succ = mdp.P.indices.reshape(S, A).astype(np.int64)
    R = mdp.R.reshape(S, A)
    st = mdp.states
    t = np.array([s[0] for s in st], np.int64)
    level = np.ones(S, np.int64) if ground else np.array([s[1] for s in st], np.int64)
    prefix = np.zeros(S, np.int64) if ground else np.array([s[2] for s in st], np.int64)
    pegs = np.array([s[-2] for s in st], np.int64).reshape(S, grid.n)
    disks = np.array([s[-1] for s in st], np.int64).reshape(S, grid.n)
    holding = (pegs < 0).any(axis=1)
    bits = np.full((S, N), 8, np.int64)                      # G_E, then G_D, G_PD, G_P (Contents bits)
    rows = np.repeat(np.arange(S), grid.n)
    bits[rows, disks.ravel()] = 2
    on = pegs.ravel() >= 0
    r_, c_ = rows[on], pegs.ravel()[on]
    bits[r_, c_] = np.where(bits[r_, c_] == 2, 4, 1)
    live = np.flatnonzero(~mdp.terminal)
    view_of = np.full(S, -1, np.int64)
    if ground:
        region = bits
        key = (holding[live].astype(np.int64) << 43) | (t[live] << 37) | np.bitwise_or.reduce(bits[live], axis=1)
        uniq, inv = np.unique(key, return_inverse=True)
        views = [GroundView(int((k >> 37) & 63), bool(k >> 43), CONTENTS[k & 15]) for k in uniq.tolist()]
    else:
        region = np.zeros((S, 8), np.int64)
        for l in range(1, L + 1):
            idx = live[level[live] == l]
            blocks = bits[idx].reshape(len(idx), 8 ** (l - 1), 8, 8 ** (L - l))[np.arange(len(idx)), prefix[idx]]
            region[idx] = np.bitwise_or.reduce(blocks, axis=2)
        low = (region[live] << (4 * np.arange(8))).sum(axis=1)
        key = (holding[live].astype(np.int64) << 43) | (t[live] << 37) | (level[live] << 32) | low
        uniq, inv = np.unique(key, return_inverse=True)
        views = [DecisionView(int((k >> 32) & 31), int((k >> 37) & 63), bool(k >> 43),
                              tuple(CONTENTS[(k >> (4 * a)) & 15] for a in range(8))) for k in uniq.tolist()]
    view_of[live] = inv.ravel()
    return _Explicit(mdp, live, succ, R, t, level, view_of, views, region)


@functools.lru_cache(maxsize=2)
def state_views(grid: Grid) -> list[StateView]:
    """The :class:`~hsa_theory.views.StateView` of every live (non-terminal) state of the explicit HSA MDP, in
    the order of ``_explicit(grid, False).live``."""
    x = _explicit(grid, False)
    return [state_view(grid, s[3], s[4], s[0], s[1], s[2]) for s in (x.mdp.states[i] for i in x.live.tolist())]


@dataclass(frozen=True)
class StateRecords(Records):
    """One record per live state of the explicit HSA MDP (the order of :func:`state_views`), with its cells:
    what :mod:`hsa_theory.verify` decides a concrete-state abstraction over, each record one state."""

    pegs: np.ndarray = None
    """``(rows, n)`` peg cells, ``-1`` in hand."""
    disks: np.ndarray = None
    """``(rows, n)`` disk cells."""
    prefix: np.ndarray = None
    """Each record's focus (its Morton prefix)."""


@functools.lru_cache(maxsize=2)
def state_records(grid: Grid) -> StateRecords:
    """:class:`StateRecords` of ``grid``, with Q* by backward induction on the explicit MDP, in the solvers'
    scaled integers (:attr:`~hsa_theory.grid.Grid.value_scale`; one factor ``gamma`` per overt stage)."""
    x = _explicit(grid, False)
    live = x.live
    R, succ = np.rint(x.R[live]).astype(np.int64), x.succ[live]
    K, p, q = grid.value_scale, grid.gamma.numerator, grid.gamma.denominator
    overt = x.t[succ] > x.t[live][:, None]   # a move-effect: t advances, the one step gamma discounts

    def backup(nxt: np.ndarray) -> np.ndarray:
        # a value after an overt stage holds at most tmax - 1 factors, so it is a multiple of q: exact
        return np.where(overt, R * K + nxt // q * p, nxt) if K > 1 else R + nxt

    V = np.zeros(x.mdp.n_states, np.int64)
    for _ in range(x.mdp.horizon):
        V[live] = backup(V[succ]).max(axis=1)
    st = [x.mdp.states[i] for i in live.tolist()]
    pegs = np.array([s[3] for s in st], np.int64).reshape(len(st), grid.n)
    disks = np.array([s[4] for s in st], np.int64).reshape(len(st), grid.n)
    placed = (pegs[:, :, None] == disks[:, None, :]).any(axis=2).sum(axis=1)
    return StateRecords(h=(pegs < 0).any(axis=1).astype(np.int64), j=placed.astype(np.int64), t=x.t[live],
                        l=x.level[live], S=x.region[live], Q=backup(V[succ]), pegs=pegs, disks=disks,
                        prefix=np.array([s[2] for s in st], np.int64))


def _views(grid: Grid, x: _Explicit, abst: Abstraction) -> tuple[list, np.ndarray]:
    """The views ``abst`` reads and, per live state, the index of its view."""
    if abst.state:
        return state_views(grid), np.arange(len(x.live))
    return x.views, x.view_of[x.live]


def _policy(x: _Explicit, codes: np.ndarray | None, policy: Callable | None, name: str) -> np.ndarray:
    """``pi[s, a]`` for the live states: the uniform abstract policy, or ``policy(view)`` (8 probabilities)."""
    live = x.live
    A = x.succ.shape[1]
    if policy is not None:
        probs = []
        for v in x.views:
            try:
                p = np.asarray(policy(v), dtype=np.float64)
            except Exception as e:
                raise BadAbstraction(f"policy {name} raised {type(e).__name__} ({' '.join(str(e).split())})") from e
            if p.shape != (A,) or (p < 0).any() or abs(p.sum() - 1) > 1e-9:
                raise BadAbstraction(f"policy {name} must return {A} non-negative probabilities summing to 1, "
                                     f"got {p.tolist()}")
            probs.append(p)
        return np.array(probs)[x.view_of[live]]
    if codes is None:
        return np.full((len(live), A), 1.0 / A)
    count = (codes[:, :, None] == np.arange(codes.max() + 1)).sum(axis=1)   # actions carrying each key
    same = np.take_along_axis(count, codes, axis=1)
    return 1.0 / (same * (count > 0).sum(axis=1, keepdims=True))


def _witness(group: np.ndarray, values: np.ndarray, tol: float, pref: np.ndarray):
    """Two members of one group whose ``values`` rows differ by more than ``tol`` (the first one the most
    preferred member of any such group), or None."""
    order = np.argsort(group, kind="stable")
    g = group[order]
    starts = np.flatnonzero(np.r_[True, g[1:] != g[:-1]])
    spread = (np.maximum.reduceat(values[order], starts) - np.minimum.reduceat(values[order], starts)).max(axis=1)
    bad = g[starts[spread > tol]]
    if len(bad) == 0:
        return None
    members = np.flatnonzero(np.isin(group, bad))
    k = members[np.argmin(pref[members])]
    mates = np.flatnonzero(group == group[k])
    i = mates[np.argmax(np.abs(values[mates] - values[k]).max(axis=1))]
    return int(k), int(i)


def _q_pi(grid: Grid, x: _Explicit, pi: np.ndarray) -> tuple[np.ndarray, float]:
    """``Q^pi`` of the live states by backward induction, and the tolerance its comparison takes.  At
    ``gamma = 1`` in float64 (:data:`TOLERANCE`); at ``gamma < 1`` in exact fractions (the discount's
    powers make distinct values closer than any fixed tolerance), so that the verdict is exact: the policy's
    probabilities as the binary fractions they are, ``gamma`` on the overt rows only."""
    S, A = x.mdp.n_states, x.succ.shape[1]
    live = x.live
    if grid.gamma == 1:
        V = np.zeros(S)
        Q = np.zeros((len(live), A))
        for _ in range(x.mdp.horizon):
            Q = x.R[live] + V[x.succ[live]]
            V = np.zeros(S)
            V[live] = (pi * Q).sum(axis=1)
        return Q, TOLERANCE
    exact = np.vectorize(Fraction, otypes=[object])
    disc = np.where(x.mdp.overt_rows().reshape(S, A)[live], grid.gamma, Fraction(1)).astype(object)
    R, P = exact(x.R[live]), exact(pi)
    V = np.full(S, Fraction(0), object)
    Q = R
    for _ in range(x.mdp.horizon):
        Q = R + disc * V[x.succ[live]]
        V = np.full(S, Fraction(0), object)
        V[live] = (P * Q).sum(axis=1)
    return Q, 0


def hierarchy_verdicts(grid: Grid, phi: Callable | Abstraction, *, policy: Callable | None = None) -> dict:
    """Model- and Q^pi-irrelevance of ``phi`` (as :func:`~hsa_theory.verify_abstraction` takes it) on ``grid``.

    ``policy``: a function of a :class:`~hsa_theory.views.DecisionView` returning the 8 octants'
    probabilities (a state abstraction only); None is the uniform abstract policy.  Returns one block per
    property, ``{"pairwise", "class"}`` (they coincide, as for Q*), the method, and a counterexample or None;
    the Q^pi block names its policy.  Refuses grids past the explicit limit with one line.
    """
    abst = phi if isinstance(phi, Abstraction) else Abstraction(phi)
    if not isinstance(grid, Grid):
        raise ValueError(f"grid must be a hsa_theory.Grid, got {type(grid).__name__}")
    kind = "ground" if abst.ground else "hsa"
    if export_size(grid, kind) > EXPORT_LIMIT:
        raise ValueError(f"model- and Q^pi-irrelevance take the explicit MDP, and m={grid.m}, n={grid.n}, "
                         f"tmax={grid.tmax} has {export_size(grid, kind):.2g} state-actions, over {EXPORT_LIMIT:.0g}")
    if policy is not None and (abst.action_key is not None or abst.ground):
        raise ValueError(f"a policy can be given for a state abstraction only; {abst.name} has an action key")
    x = _explicit(grid, abst.ground)
    live, A = x.live, x.succ.shape[1]
    views, view_of = _views(grid, x, abst)
    part, labels = call_on_views(abst.phi, [(v,) for v in views], f"phi of {abst.name}")
    part = part[view_of]
    codes = keys = None
    if abst.action_key is not None:
        if abst.ground:
            args = [(v, CONTENTS[1 << b]) for v in x.views for b in range(4)]
            per_view, keys = call_on_views(abst.action_key, args, f"action_key of {abst.name}")
            bit = np.log2(x.region[live]).astype(np.int64)
            codes = per_view.reshape(len(x.views), 4)[x.view_of[live][:, None], bit]
        else:
            per_view, keys = call_on_views(abst.action_key, [(v, a) for v in views for a in range(8)],
                                           f"action_key of {abst.name}")
            codes = per_view.reshape(len(views), 8)[view_of]
        if len(keys) > 62:
            raise BadAbstraction(f"action_key of {abst.name} names actions by {len(keys)} distinct keys; "
                                 f"at most 62 are supported")
        offer = np.bitwise_or.reduce(np.int64(1) << codes, axis=1)   # the keys on offer
        cls = np.unique(np.stack([part, offer], 1), axis=0, return_inverse=True)[1].ravel()
        act = codes
    else:
        cls = part
        act = np.broadcast_to(np.arange(A), (len(live), A))
    S = x.mdp.n_states
    cls_of = np.full(S, -1, np.int64)           # every state's class and phi; the terminal states: -1
    cls_of[live] = cls
    part_of = np.full(S, -1, np.int64)
    part_of[live] = part
    group = np.unique(np.stack([np.repeat(part, A), act.ravel()], 1), axis=0, return_inverse=True)[1].ravel()
    pref = np.repeat((grid.tmax - x.t[live]) * 100 + (grid.L - x.level[live]), A)
    model = np.stack([x.R[live].ravel(), cls_of[x.succ[live]].ravel()], 1).astype(np.float64)
    # Q^pi by backward induction
    pi = _policy(x, codes, policy, getattr(policy, "__name__", "policy"))
    Q, tol = _q_pi(grid, x, pi)
    out = {}
    for prop, values, tol in (("model_irrelevant", model, 0.5), ("q_pi_irrelevant", Q.reshape(-1, 1), tol)):
        w = _witness(group, values, tol, pref)
        block = {"pairwise": w is None, "class": w is None, "method": "explicit"}
        if prop == "q_pi_irrelevant":
            block["policy"] = "uniform" if policy is None else getattr(policy, "__name__", "policy")
        block["counterexample"] = None if w is None else _counterexample(
            grid, x, prop, [divmod(m, A) for m in w], labels, keys, codes, part_of, Q)
        out[prop] = block
    return out


def _counterexample(grid: Grid, x: _Explicit, prop: str, members: list, labels: list, keys, codes,
                    part_of: np.ndarray, Q: np.ndarray) -> dict:
    """Two decisions of one class (and action, or action key) that disagree, in words."""
    states = []
    for r, a in members:
        s = int(x.live[r])
        d = x.mdp.decode(s)
        nxt = int(x.succ[s, a])
        d.update(action=int(a), reward=int(x.R[s, a]), q_pi=float(Q[r, a]),
                 next_phi="terminal" if part_of[nxt] < 0 else repr(labels[part_of[nxt]]),
                 picture=draw_state(grid, np.array(d["pegs"]), np.array(d["disks"]), level=d.get("level", 1),
                                    prefix=d.get("prefix", 0), t=d["t"]))
        if codes is not None:
            d["action_key"] = repr(keys[codes[r, a]])
        states.append(d)
    return {"property": prop, "phi": repr(labels[part_of[x.live[members[0][0]]]]), "states": states}


def record_blocks(grid: Grid, abst: Abstraction) -> dict:
    """The two blocks for an ``hsa verify`` record: :func:`hierarchy_verdicts`, or on a grid past the
    explicit limit ``{"pairwise": None, "class": None, "reason": ...}`` each."""
    rows = export_size(grid, "ground" if abst.ground else "hsa")
    if rows > EXPORT_LIMIT:
        reason = f"the explicit MDP would have {rows:.2g} state-actions, over {EXPORT_LIMIT:.0g}"
        return {p: {"pairwise": None, "class": None, "reason": reason} for p in PROPERTIES}
    return hierarchy_verdicts(grid, abst)
