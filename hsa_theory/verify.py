"""Is an HSA abstraction Q*-, a*- or pi*-irrelevant (Li, Walsh and Littman 2006)?  Decided exactly.

The states are all augmented states reachable from some initial state under some policy, at
every level and focus; ``Q*`` is exact (:mod:`hsa_theory.solve`).  For an observation function
``phi``:

* **Q*-irrelevant**: ``phi(s1) = phi(s2)`` implies ``Q*(s1, a) = Q*(s2, a)`` for every action.
* **a*-irrelevant**: every class has an action optimal for all its states, with one value across
  the class (``Q*(s1, a*) = Q*(s2, a*)``, so ``V*`` is constant on the class).
* **pi*-irrelevant**: every class has an action optimal for all its states.

Each is reported in two readings: ``pairwise`` (any two states with one observation share such
an action) and ``class`` (one action serves the whole class).  For Q* the two coincide.

Lookahead HSA and Deictic Image Mapping abstract state-action pairs: the agent sees ``(h, l, t)``
(resp. ``(h, t)``) and scores each action by its encoding (the octant's two reduced bits; the
cell's peg and disk bits).  Q*-irrelevance then asks equal Q* for equal ``(state part, encoding)``;
a class is the state part plus the set of encodings on offer, and an encoding is optimal when
*every* action carrying it is optimal (a greedy agent picks among them at random).  Deictic decides
over the cells of the ground MDP (one level), the others over octants of the augmented MDP.

>>> r = verify(2, 2, "reduced")
>>> r["q_star_irrelevant"], r["exhaustive"]
({'pairwise': False, 'class': False}, True)
"""
from __future__ import annotations

import copy
import gc
import sys
import time
import types
from dataclasses import dataclass, replace
from typing import Callable

import numpy as np
from numba import njit

from .draw import draw_state
from .grid import HAND, Grid, cell_xyz
from .decisions import (SIGMA, CellRecords, Records, cell_record_weights, check_records_memory, exhaustive_cost,
                        exhaustive_records, realize, record_weights, symmetry_records)
from .solve import TYPE_NAMES, foci_per_ground_state, q_cells, q_values, reachable_ground_states, type_counts
from .sensors import ENCODINGS, SENSORS
from .hierarchy import PROPERTIES as HIERARCHY, StateRecords, record_blocks, state_records, state_views
from .mdp import EXPORT_LIMIT, export_size, greedy_loss
from .views import BUILTIN, CONTENTS, Abstraction, BadAbstraction, DecisionView, GroundView, call_on_views

ABSTRACTIONS = SENSORS + ENCODINGS
EXHAUSTIVE_LIMIT = 2e9
"""Largest ``reachable ground states x cells`` that ``method="auto"`` enumerates explicitly."""
MAX_TMAX = 63
"""Largest horizon the decision records hold (``t`` is packed in 6 bits)."""
STATE_VIEW_LIMIT = 500_000
"""Most reachable augmented decision states over which a concrete-state abstraction (``state=True``) is decided:
each is one record, its :class:`~hsa_theory.views.StateView` built in Python (m = 4, n = 1 has 73,152;
m = 4, n = 2 has 145,152,000)."""
FAR = 2**62
"""Beyond every scaled value (:attr:`~hsa_theory.grid.Grid.value_scale` keeps them under ``2^60``): the
checks' stand-in for an action not on offer."""


# ----------------------------------------------------------------------------- generic class checks
@njit(cache=True)
def _pairwise(order, cls, opt, width):
    """First pair (in preference order) of same-class rows with disjoint optimal sets, per class.

    Returns ``(i, j)`` rows of the violation whose later row is the most preferred, or ``(-1, -1)``.
    """
    size = min(1 << width, order.shape[0] + 1)  # distinct optimal sets in one class
    seen_mask = np.empty(size, np.int64)
    seen_row = np.empty(size, np.int64)
    best_i, best_j, best_pos = -1, -1, order.shape[0]
    start = 0
    R = order.shape[0]
    while start < R:
        c = cls[order[start]]
        stop = start
        while stop < R and cls[order[stop]] == c:
            stop += 1
        k = 0
        found = False
        for pos in range(start, stop):
            r = order[pos]
            new = True
            for u in range(k):
                if seen_mask[u] == opt[r]:
                    new = False
                if not found and (seen_mask[u] & opt[r]) == 0:
                    if pos - start < best_pos:
                        best_i, best_j, best_pos = seen_row[u], r, pos - start
                    found = True
            if new:
                seen_mask[k] = opt[r]
                seen_row[k] = r
                k += 1
            if found:
                break
        start = stop
    return best_i, best_j


def _class_checks(cls: np.ndarray, V: np.ndarray, opt: np.ndarray, pref: np.ndarray, width: int) -> dict:
    """pi* and a* verdicts (both readings) with witness rows, for rows grouped into classes ``cls``."""
    order = np.lexsort((pref, cls))
    cs = cls[order]
    starts = np.flatnonzero(np.r_[True, cs[1:] != cs[:-1]])
    both = np.bitwise_and.reduceat(opt[order], starts)
    vmin = np.minimum.reduceat(V[order], starts)
    vmax = np.maximum.reduceat(V[order], starts)
    i, j = _pairwise(order, cls, opt, width)
    out = {"pi_pair": i < 0, "pi_class": bool((both != 0).all()), "v_const": bool((vmin == vmax).all()),
           "pi_pair_rows": None if i < 0 else [int(i), int(j)], "pi_class_rows": None, "v_rows": None}
    if not out["v_const"]:
        seg = int(np.flatnonzero(vmin != vmax)[0])
        rows = order[starts[seg]:(starts[seg + 1] if seg + 1 < len(starts) else len(order))]
        first = rows[0]
        other = rows[np.flatnonzero(V[rows] != V[first])[0]]
        out["v_rows"] = [int(first), int(other)]
    if not out["pi_class"]:
        if out["pi_pair_rows"] is not None:
            out["pi_class_rows"] = out["pi_pair_rows"]
        else:  # pairwise fine, the class is not: a small set of rows with no common optimal action
            seg = int(np.flatnonzero(both == 0)[0])
            rows = order[starts[seg]:(starts[seg + 1] if seg + 1 < len(starts) else len(order))]
            pick, acc = [int(rows[0])], int(opt[rows[0]])
            while acc:
                r = min(rows, key=lambda x: bin(acc & int(opt[x])).count("1"))
                pick.append(int(r))
                acc &= int(opt[r])
            out["pi_class_rows"] = pick
    return out


def _group(cols: list[np.ndarray]) -> np.ndarray:
    return np.unique(np.column_stack(cols), axis=0, return_inverse=True)[1].ravel()


def _first_mismatch(cls: np.ndarray, values: np.ndarray, pref: np.ndarray):
    """Two rows of one class whose ``values`` rows differ, the later one most preferred; else None."""
    order = np.lexsort((pref, cls))
    cs = cls[order]
    first = order[np.r_[0, np.flatnonzero(cs[1:] != cs[:-1]) + 1]]
    lead = np.empty(cls.max() + 1 if len(cls) else 0, np.int64)
    lead[cls[first]] = first
    bad = np.flatnonzero((values != values[lead[cls]]).reshape(len(cls), -1).any(axis=1))
    if len(bad) == 0:
        return None
    r = bad[np.argmin(pref[bad])]
    return int(lead[cls[r]]), int(r)


# ----------------------------------------------------------------------------- the abstractions
def _pref(grid: Grid, t, l, j) -> np.ndarray:
    """Smaller is a smaller counterexample: fewest stages left, deepest focus, fewest placed pegs."""
    return (grid.tmax - t) * 10_000 + (grid.L - l) * 100 + j


def _standard(grid: Grid, rows: Records, cls: np.ndarray, w: np.ndarray | None = None) -> dict:
    """Checks for a state abstraction that puts record row ``r`` into class ``cls[r]`` (``w``: the states each
    row stands for, :func:`record_weights` by default)."""
    pref = _pref(grid, rows.t, rows.l, rows.j)
    V = rows.Q.max(axis=1)
    opt = ((rows.Q == V[:, None]) * (1 << np.arange(8))).sum(axis=1)
    checks = _class_checks(cls, V, opt, pref, 8)
    checks["q_rows"] = _first_mismatch(cls, rows.Q, pref)
    checks["classes"] = int(cls.max() + 1) if len(cls) else 0
    spread = (_per_class(cls, rows.Q, np.maximum) - _per_class(cls, rows.Q, np.minimum)).max(axis=1)
    checks["distance"] = _distance(grid, cls, V, V[:, None] - rows.Q, int(spread.max(initial=0)), (spread > 0)[cls],
                                   record_weights(grid, rows) if w is None else w)
    return checks


def _per_class(cls: np.ndarray, X: np.ndarray, ufunc) -> np.ndarray:
    """``ufunc`` reduced over the rows of each class (classes numbered 0..C-1), indexed by class."""
    order = np.argsort(cls, kind="stable")
    cs = cls[order]
    return ufunc.reduceat(X[order], np.flatnonzero(np.r_[True, cs[1:] != cs[:-1]]))


def _distance(grid: Grid, cls: np.ndarray, V: np.ndarray, gap: np.ndarray, eps_q: int, q_bad: np.ndarray,
              w: np.ndarray) -> dict:
    """How far the classes ``cls`` are from each irrelevance, exactly (Q* values are scaled integers,
    :attr:`~hsa_theory.grid.Grid.value_scale`; the measures are reported in real units, :meth:`Grid.real`):

    * ``epsilon_q``: the largest spread of one (abstract) action's Q* within a class;
    * ``epsilon_v``: the largest spread of V* within a class;
    * ``epsilon_pi``: over classes, the largest ``min over actions of max over the class of V* - Q*``
      (0 iff every class has an action optimal for all its states);
    * ``violating_share``: the share of reachable decision states (each record weighted by the states
      it stands for, ``w``) that lie in classes violating Q*-, a*- and pi*-irrelevance.

    ``gap[r, a] = V*(r) - Q*(r, a)`` (large where action ``a`` is not on offer); ``q_bad[r]``: row ``r``
    shares a class (state part and action key) with a different Q*."""
    v_spread = _per_class(cls, V, np.maximum) - _per_class(cls, V, np.minimum)
    eps_pi = _per_class(cls, gap, np.maximum).min(axis=1)
    wc = np.bincount(cls, weights=w)
    total = wc.sum()
    return {"epsilon_q": grid.real(eps_q), "epsilon_v": grid.real(v_spread.max(initial=0)),
            "epsilon_pi": grid.real(eps_pi.max(initial=0)),
            "violating_share": {"q_star": float(w[q_bad].sum() / total),
                                "a_star": float(wc[(eps_pi > 0) | (v_spread > 0)].sum() / total),
                                "pi_star": float(wc[eps_pi > 0].sum() / total)}}


def _encoded(grid: Grid, scls, t, l, j, present, qmin, qmax, w) -> dict:
    """Checks for a state-action encoding: row ``r`` shows state part ``scls[r]``; per row and encoding
    ``e``: present?, min and max Q* of the actions carrying it; ``w``: the states each row stands for."""
    width = qmin.shape[1]
    has = ((present[:, None] >> np.arange(width)) & 1).astype(bool)
    pref = _pref(grid, t, l, j)
    # Q*: one value per (state part, e) over every row and every action carrying e
    r_idx, e_idx = np.nonzero(has)
    key = _group([scls[r_idx], e_idx])
    lo = np.full(key.max() + 1, FAR)
    hi = np.full(key.max() + 1, -FAR)
    np.minimum.at(lo, key, qmin[r_idx, e_idx])
    np.maximum.at(hi, key, qmax[r_idx, e_idx])
    q_rows = None
    if (lo != hi).any():
        spread = qmin[r_idx, e_idx] != qmax[r_idx, e_idx]
        if spread.any():  # one state, two actions with one encoding and different Q*
            k = np.flatnonzero(spread)[np.argmin(pref[r_idx[spread]])]
            q_rows = (int(r_idx[k]), int(r_idx[k]), int(e_idx[k]))
        else:
            pair = _first_mismatch(key, qmin[r_idx, e_idx], pref[r_idx])
            q_rows = (int(r_idx[pair[0]]), int(r_idx[pair[1]]), int(e_idx[pair[1]]))
    V = np.where(has, qmax, -FAR).max(axis=1)
    opt = ((has & (qmin == V[:, None])) * (1 << np.arange(width))).sum(axis=1)
    cls = _group([scls, present])
    checks = _class_checks(cls, V, opt, pref, width)
    checks["q_rows"] = q_rows
    checks["classes"] = int(cls.max() + 1) if len(cls) else 0
    q_bad = np.zeros(len(scls), bool)
    q_bad[r_idx[(hi - lo)[key] > 0]] = True
    gap = np.where(has, V[:, None] - qmin, FAR)
    checks["distance"] = _distance(grid, cls, V, gap, int((hi - lo).max(initial=0)), q_bad, w)
    return checks


def _encoding_inputs(e: np.ndarray, Q: np.ndarray, width: int):
    """Per row: the mask of encodings on offer and the least and greatest Q* of the actions carrying each,
    from each action's encoding ``e`` (rows, actions) and ``Q`` (rows, actions); 0 where not on offer."""
    present = np.zeros(len(e), np.int64)
    qmin = np.full((len(e), width), FAR)
    qmax = np.full((len(e), width), -FAR)
    rows = np.arange(len(e))
    for a in range(e.shape[1]):
        present |= 1 << e[:, a]
        np.minimum.at(qmin, (rows, e[:, a]), Q[:, a])
        np.maximum.at(qmax, (rows, e[:, a]), Q[:, a])
    return present, np.where(qmin == FAR, 0, qmin), np.where(qmax == -FAR, 0, qmax)


# ----------------------------------------------------------------------------- witnesses
def _standard_state(grid: Grid, rows: Records, r: int) -> dict:
    if isinstance(rows, StateRecords):   # a concrete state: itself
        pegs, disks, prefix = rows.pegs[r], rows.disks[r], int(rows.prefix[r])
    else:
        pegs, disks, prefix = realize(grid, int(rows.h[r]), int(rows.j[r]), int(rows.l[r]), rows.S[r])
    t, level = int(rows.t[r]), int(rows.l[r])
    q = q_values(grid, pegs, disks, t, level, prefix)
    if q.tolist() != rows.Q[r].tolist():  # the witness is recomputed from scratch
        raise RuntimeError(f"witness Q* {q.tolist()} disagrees with record {rows.Q[r].tolist()}")
    return {"pegs": [int(p) for p in pegs], "disks": [int(d) for d in disks], "t": t, "level": level,
            "prefix": int(prefix), "holding": bool((np.asarray(pegs) == HAND).any()),
            "q_star": [grid.real(x) for x in q], "v_star": grid.real(q.max()),
            "picture": draw_state(grid, pegs, disks, level=level, prefix=prefix, t=t)}


def _cell_state(grid: Grid, cells: CellRecords, r: int) -> tuple[dict, np.ndarray, np.ndarray]:
    h, j, t = int(cells.h[r]), int(cells.j[r]), int(cells.t[r])
    cnt = type_counts(grid, h, j)
    ty = np.repeat(np.arange(4), cnt)
    pegs = list(np.flatnonzero((ty == 0) | (ty == 2)))
    disks = np.flatnonzero((ty == 1) | (ty == 2))
    pegs = np.array(pegs + ([HAND] if h else []), np.int64)
    q = q_cells(grid, pegs, disks, t)
    d = {"pegs": [int(p) for p in pegs], "disks": [int(x) for x in disks], "t": t, "level": 1, "prefix": 0,
         "holding": bool(h), "v_star": grid.real(q.max()), "picture": draw_state(grid, pegs, disks, t=t)}
    return d, ty, q


@dataclass(frozen=True)
class _Encoding:
    """How an abstraction names actions: ``standard`` (by octant), ``octants`` (``codes[r, a]``: key of
    octant ``a`` in record row ``r``) or ``cells`` (``codes[r, x]``: key of a cell of type ``x``)."""

    kind: str
    codes: np.ndarray | None = None
    label: Callable[[int], str] | None = None


def _counterexample(grid: Grid, enc: _Encoding, prop: str, rows, i: int, j: int, e: int | None = None) -> dict:
    """Readable counterexample from two record rows (``i`` may equal ``j`` for encodings)."""
    if enc.kind == "cells":
        (s1, ty1, q1), (s2, ty2, q2) = _cell_state(grid, rows, i), _cell_state(grid, rows, j)
        k1, k2 = enc.codes[i][ty1], enc.codes[j][ty2]  # each cell's key
        if e is None:  # a*/pi*: the key of an optimal cell of the first state
            e = int(k1[int(np.flatnonzero(q1 == q1.max())[0])])
        c1 = np.flatnonzero(k1 == e)
        c2 = np.flatnonzero(k2 == e)
        a1 = int(c1[np.argmax(q1[c1])] if i == j else c1[0])
        a2 = int(c2[np.argmin(q2[c2])] if i == j else c2[0])
        if i != j and q1[a1] == q2[a2]:
            a1, a2 = int(c1[np.argmax(q1[c1])]), int(c2[np.argmin(q2[c2])])
        return {"property": prop, "encoding": enc.label(e),
                "actions": [{"cell": a1, "xyz": list(cell_xyz(a1, grid.L))},
                            {"cell": a2, "xyz": list(cell_xyz(a2, grid.L))}],
                "states": [s1, s2], "q_star_at_action": [grid.real(q1[a1]), grid.real(q2[a2])]}
    s1, s2 = _standard_state(grid, rows, i), _standard_state(grid, rows, j)
    q1, q2 = rows.Q[i], rows.Q[j]   # scaled, exact (the states' q_star are checked equal to them)
    if enc.kind == "octants":
        if e is None:
            e = int(enc.codes[i][int(np.argmax(q1))])
        o1 = np.flatnonzero(enc.codes[i] == e)
        o2 = np.flatnonzero(enc.codes[j] == e)
        a1 = int(o1[np.argmax(q1[o1])])
        a2 = int(o2[np.argmin(q2[o2])])
        return {"property": prop, "encoding": enc.label(e),
                "actions": [{"octant": a1}, {"octant": a2}], "states": [s1, s2],
                "q_star_at_action": [grid.real(q1[a1]), grid.real(q2[a2])]}
    if prop == "q_star_irrelevant":
        a = int(np.flatnonzero(q1 != q2)[0])
    else:
        a = int(np.argmax(q1))  # optimal in the first state
    return {"property": prop, "action": a, "states": [s1, s2], "q_star_at_action": [grid.real(q1[a]), grid.real(q2[a])]}


# ----------------------------------------------------------------------------- a user's abstraction
MAX_ACTION_KEYS = 60
"""Most distinct action keys of a state-action abstraction (the checks hold them as bits of an integer)."""


def _decision_views(rows: Records) -> tuple[list[DecisionView], np.ndarray]:
    """The distinct views of the records and, per record row, the index of its view."""
    low = np.zeros(len(rows), np.int64)
    for a in range(8):
        low |= rows.S[:, a] << (4 * a)
    packed = (rows.h << 43) | (rows.t << 37) | (rows.l << 32) | low
    uniq, inv = np.unique(packed, return_inverse=True)
    lows, low_inv = np.unique(uniq & 0xFFFFFFFF, return_inverse=True)   # views share their octants
    octants = [tuple(CONTENTS[(x >> (4 * a)) & 15] for a in range(8)) for x in lows.tolist()]
    make = DecisionView._make
    views = [make((l, t, h == 1, octants[o])) for h, t, l, o in
             zip(((uniq >> 43) & 1).tolist(), ((uniq >> 37) & 63).tolist(), ((uniq >> 32) & 31).tolist(),
                 low_inv.ravel().tolist())]
    return views, inv.ravel()


def _ground_views(cells: CellRecords) -> tuple[list[GroundView], np.ndarray]:
    packed = (cells.h << 43) | (cells.t << 37) | cells.present
    uniq, inv = np.unique(packed, return_inverse=True)
    views = [GroundView(t, bool(h), CONTENTS[p]) for h, t, p in
             zip(((uniq >> 43) & 1).tolist(), ((uniq >> 37) & 63).tolist(), (uniq & 15).tolist())]
    return views, inv.ravel()


def _action_codes(abst: Abstraction, args: list[tuple], shape: tuple) -> tuple[np.ndarray, list]:
    codes, distinct = call_on_views(abst.action_key, args, f"action_key of {abst.name}")
    if len(distinct) > MAX_ACTION_KEYS:
        raise BadAbstraction(f"action_key of {abst.name} names actions by {len(distinct)} distinct keys; "
                             f"at most {MAX_ACTION_KEYS} are supported")
    return codes.reshape(shape), distinct


def _user_checks(grid: Grid, abst: Abstraction, rows: Records, cells: CellRecords):
    """Checks, source records and encoding of a user's abstraction; its functions are called once per
    distinct view (and action), never per state.  The garbage collector pauses meanwhile: the views
    and keys are hundreds of thousands of small tuples that would trigger it again and again (about a
    third of the time at m = 16, n = 3), and none of them is garbage until the checks end."""
    paused = gc.isenabled()
    gc.disable()
    try:
        return _user_checks_now(grid, abst, rows, cells)
    finally:
        if paused:
            gc.enable()


def _user_checks_now(grid: Grid, abst: Abstraction, rows: Records, cells: CellRecords):
    if abst.ground:
        views, inv = _ground_views(cells)
        scls = call_on_views(abst.phi, [(v,) for v in views], f"phi of {abst.name}")[0]
        args = [(v, CONTENTS[1 << x]) for v in views for x in range(4)]
        codes, distinct = _action_codes(abst, args, (len(views), 4))
        codes = codes[inv]
        present = np.zeros(len(cells), np.int64)
        qmin = np.full((len(cells), len(distinct)), FAR)
        qmax = np.full((len(cells), len(distinct)), -FAR)
        for x in range(4):
            on = np.flatnonzero((cells.present >> x) & 1)
            k = codes[on, x]
            present[on] |= 1 << k
            qmin[on, k] = np.minimum(qmin[on, k], cells.qmin[on, x])
            qmax[on, k] = np.maximum(qmax[on, k], cells.qmax[on, x])
        qmin, qmax = np.where(qmin == FAR, 0, qmin), np.where(qmax == -FAR, 0, qmax)
        c = _encoded(grid, scls[inv], cells.t, np.ones(len(cells), np.int64), cells.j, present, qmin, qmax,
                     cell_record_weights(grid, cells))
        return c, cells, _Encoding("cells", codes, lambda e: f"cell key {distinct[e]!r}")
    views, inv = _decision_views(rows)
    cls = call_on_views(abst.phi, [(v,) for v in views], f"phi of {abst.name}")[0][inv]
    if abst.action_key is None:
        return _standard(grid, rows, cls), rows, _Encoding("standard")
    codes, distinct = _action_codes(abst, [(v, a) for v in views for a in range(8)], (len(views), 8))
    codes = codes[inv]
    c = _encoded(grid, cls, rows.t, rows.l, rows.j, *_encoding_inputs(codes, rows.Q, len(distinct)),
                 record_weights(grid, rows))
    return c, rows, _Encoding("octants", codes, lambda e: f"action key {distinct[e]!r}")


def _state_checks(grid: Grid, abst: Abstraction, rows: StateRecords, views: list):
    """Checks and encoding of a concrete-state abstraction over ``rows``, one record per reachable augmented state
    (its view in ``views``), and ``abst`` answering from its one call per state (so that the model, Q^pi and
    greedy-loss checks reuse them)."""
    cls, labels = call_on_views(abst.phi, [(v,) for v in views], f"phi of {abst.name}")
    seen = dict(zip(views, map(labels.__getitem__, cls.tolist())))
    ones = np.ones(len(rows))
    if abst.action_key is None:
        return _standard(grid, rows, cls, ones), rows, _Encoding("standard"), replace(abst, phi=seen.__getitem__)
    args = [(v, a) for v in views for a in range(8)]
    codes, distinct = _action_codes(abst, args, (len(views), 8))
    keys = dict(zip(args, map(distinct.__getitem__, codes.ravel().tolist())))
    c = _encoded(grid, cls, rows.t, rows.l, rows.j, *_encoding_inputs(codes, rows.Q, len(distinct)), ones)
    return (c, rows, _Encoding("octants", codes, lambda e: f"action key {distinct[e]!r}"),
            replace(abst, phi=seen.__getitem__, action_key=lambda v, a: keys[v, a]))


def check_state_view(grid: Grid, method: str) -> None:
    """Refuse, in one line, a concrete-state abstraction by ``method`` on ``grid``: only the exhaustive method
    serves it, on grids of at most :data:`STATE_VIEW_LIMIT` reachable augmented states."""
    if method not in ("auto", "exhaustive"):
        raise ValueError(f"a concrete-state abstraction is decided state by state (method exhaustive), not by {method}")
    states = int(reachable_ground_states(grid)) * foci_per_ground_state(grid)
    if states > STATE_VIEW_LIMIT or export_size(grid, "hsa") > EXPORT_LIMIT:
        raise ValueError(f"a concrete-state abstraction is decided state by state, and m={grid.m}, n={grid.n}, "
                         f"tmax={grid.tmax} has {states:,} reachable augmented states, over {STATE_VIEW_LIMIT:,}; "
                         f"write phi of a DecisionView")


def _greedy(grid: Grid, abst: Abstraction, eps_q: int) -> dict:
    """The ``greedy_loss`` block: :func:`~hsa_theory.mdp.greedy_loss` where the explicit MDP fits, beside the
    bound ``2 epsilon_q H`` of docs/abstraction-distance.md (``H``: decisions per episode); else the reason."""
    H = grid.tmax * (1 if abst.ground else grid.L)
    out = {"worst_state": None, "worst_start": None, "mean_start": None, "bound": 2 * eps_q * H, "horizon": H}
    if abst.ground or abst.action_key is not None:
        return {**out, "reason": "the abstraction has an action key, and greedy_loss takes state abstractions"}
    rows = export_size(grid, "hsa")
    if rows > EXPORT_LIMIT:
        return {**out, "reason": f"the explicit MDP would have {rows:.2g} state-actions, over {EXPORT_LIMIT:.0g}"}
    return {**out, **greedy_loss(grid, abst)}


# ----------------------------------------------------------------------------- entry points
def choose_method(grid: Grid, method: str) -> str:
    if method not in ("auto", "exhaustive", "symmetry"):
        raise ValueError(f"unknown method {method!r}; choose auto, exhaustive or symmetry")
    if grid.tmax > MAX_TMAX:
        raise ValueError(f"verifying takes tmax <= {MAX_TMAX} (records hold t in 6 bits), got tmax={grid.tmax}")
    check_records_memory(grid, "verifying")  # before any enumeration (refusal, one line)
    if method == "auto":
        return "exhaustive" if exhaustive_cost(grid) <= EXHAUSTIVE_LIMIT else "symmetry"
    if method == "exhaustive" and exhaustive_cost(grid) > 50 * EXHAUSTIVE_LIMIT:
        raise ValueError(f"exhaustive enumeration of m={grid.m}, n={grid.n} would visit "
                         f"{exhaustive_cost(grid):.2g} state-cells; use --method symmetry")
    return method


def decision_records(grid: Grid, method: str):
    """``(records, deictic records, checked)`` by the chosen method; ``checked`` counts the decision
    states enumerated (or orbit representatives), augmented and ground (deictic) separately."""
    if method == "exhaustive":
        rows, cells, per_t = exhaustive_records(grid)
        ground = int(per_t.sum())
        return rows, cells, {"augmented": ground * foci_per_ground_state(grid), "ground": ground}
    rows, cells, reps = symmetry_records(grid)
    return rows, cells, {"augmented": reps, "ground": len(cells)}


def verify(m: int, n: int, sensor: str, method: str = "auto", records=None, *, tmax: int | None = None,
           gamma=1) -> dict:
    """Verdicts for one built-in abstraction (``full``, ``reduced``, ``faulty``, ``lookahead``, ``deictic``).

    ``tmax``: overt stages per episode (default ``2 n``, the paper's); ``gamma``: discount per overt stage
    in (0, 1], exact (``"0.9"`` is 9/10; default 1, the paper's).  ``records`` may pass precomputed
    :func:`decision_records` for the same grid and method.

    >>> r = verify(4, 1, "full", gamma="0.9")
    >>> r["gamma"], r["q_star_irrelevant"]["class"], r["counterexample"]
    (0.9, True, None)
    """
    if sensor not in ABSTRACTIONS:
        raise ValueError(f"unknown sensor {sensor!r}; choose one of {', '.join(ABSTRACTIONS)}")
    grid = Grid(m, n, tmax, gamma)
    method = choose_method(grid, method)
    t0 = time.perf_counter()
    rows, cells, checked = decision_records(grid, method) if records is None else records
    t_records = time.perf_counter() - t0
    if sensor in SENSORS:
        c = _standard(grid, rows, _group([rows.h, rows.t, rows.l, SIGMA[sensor][rows.S]]))
        src, enc = rows, _Encoding("standard")
    elif sensor == "lookahead":
        codes = SIGMA["reduced"][rows.S]
        c = _encoded(grid, _group([rows.h, rows.t, rows.l]), rows.t, rows.l, rows.j,
                     *_encoding_inputs(codes, rows.Q, 4), record_weights(grid, rows))
        src, enc = rows, _Encoding("octants", codes, lambda e: f"octant bits (G_p, G_d) = ({e & 1}, {e >> 1})")
    elif sensor == "deictic":
        codes = np.tile(np.arange(4), (len(cells), 1))  # a cell is keyed by its type
        c = _encoded(grid, _group([cells.h, cells.t]), cells.t, np.ones(len(cells), np.int64), cells.j,
                     cells.present, cells.qmin, cells.qmax, cell_record_weights(grid, cells))
        src, enc = cells, _Encoding("cells", codes, lambda e: f"cell ({TYPE_NAMES[e]})")
    else:  # a name in ABSTRACTIONS that no branch handles is a bug, never another branch's verdict
        raise AssertionError(f"no check for abstraction {sensor!r}")
    return _verdict(grid, method, sensor, c, src, enc, checked, t0, t_records, BUILTIN[sensor])


def verify_abstraction(grid: Grid, phi: Callable | Abstraction, *, method: str = "auto", records=None) -> Verdict:
    """Verdicts for a user's abstraction: exact, by the same records and methods as :func:`verify`.

    ``phi`` is a function of a :class:`~hsa_theory.views.DecisionView` returning any hashable, or an
    :class:`~hsa_theory.views.Abstraction` (with an action key, or over ground states).  It is called
    once per distinct view of the decision records (plus :data:`~hsa_theory.views.SAMPLE` repeat calls that check it is a
    function of the view), never once per state; a ``phi`` that raises, returns an unhashable or is
    not a function of its view is refused with one line (:class:`BadAbstraction`).

    >>> from hsa_theory import Grid
    >>> v = verify_abstraction(Grid(2, 2), lambda v: (v.holding, v.t, v.level, tuple(o.bits for o in v.octants)))
    >>> v.q_star_irrelevant, v.to_dict()["observation_classes"]
    (True, 2912)
    >>> no_t = verify_abstraction(Grid(2, 2), lambda v: (v.holding, tuple(o.bits for o in v.octants)))
    >>> no_t.q_star_irrelevant, no_t.pi_star_irrelevant
    (False, True)

    A concrete-state abstraction (``Abstraction(phi, state=True)``, ``phi`` of a
    :class:`~hsa_theory.views.StateView`) is decided over every reachable augmented state, ``phi`` called
    once per state, on grids of at most :data:`STATE_VIEW_LIMIT` of them (``records`` is not used):

    >>> exact = verify_abstraction(Grid(2, 1), Abstraction(lambda s: s, state=True))   # each state its own class
    >>> exact.q_star_irrelevant, exact.to_dict()["observation_classes"]
    (True, 120)
    """
    if not isinstance(grid, Grid):
        raise ValueError(f"grid must be a hsa_theory.Grid, got {type(grid).__name__}")
    abst = phi if isinstance(phi, Abstraction) else Abstraction(phi)
    if abst.state:
        check_state_view(grid, method)
        method = choose_method(grid, "exhaustive")
        t0 = time.perf_counter()
        rows, views = state_records(grid), state_views(grid)
        t_records = time.perf_counter() - t0
        c, src, enc, seen = _state_checks(grid, abst, rows, views)
        checked = {"augmented": len(rows), "ground": len(rows)}
        return Verdict(_verdict(grid, method, abst.name, c, src, enc, checked, t0, t_records, seen))
    method = choose_method(grid, method)
    t0 = time.perf_counter()
    rows, cells, checked = decision_records(grid, method) if records is None else records
    t_records = time.perf_counter() - t0
    c, src, enc = _user_checks(grid, abst, rows, cells)
    return Verdict(_verdict(grid, method, abst.name, c, src, enc, checked, t0, t_records, abst))


@dataclass(frozen=True)
class Verdict:
    """What :func:`verify_abstraction` decided; :meth:`to_dict` is an ``hsa verify --json`` record."""

    record: dict

    def to_dict(self) -> dict:
        return copy.deepcopy(self.record)

    @property
    def q_star_irrelevant(self) -> bool:
        return self.record["q_star_irrelevant"]["class"]

    @property
    def a_star_irrelevant(self) -> bool:
        """The class reading (one action optimal for every state of a class, with one value)."""
        return self.record["a_star_irrelevant"]["class"]

    @property
    def pi_star_irrelevant(self) -> bool:
        """The class reading (one action optimal for every state of a class)."""
        return self.record["pi_star_irrelevant"]["class"]

    @property
    def model_irrelevant(self) -> bool | None:
        """Same rewards and next classes (:mod:`hsa_theory.hierarchy`); None past its explicit limit."""
        return self.record["model_irrelevant"]["class"]

    @property
    def q_pi_irrelevant(self) -> bool | None:
        """One Q^pi per class and action, for the uniform abstract policy; None past the explicit limit."""
        return self.record["q_pi_irrelevant"]["class"]

    def __str__(self) -> str:
        return format_verdict(self.record)


def _verdict(grid: Grid, method: str, name: str, c: dict, src, enc: _Encoding, checked: dict, t0: float,
             t_records: float, abst: Abstraction) -> dict:
    """The ``hsa verify --json`` record from the checks ``c`` over records ``src``, with model- and
    Q^pi-irrelevance of ``abst`` (:mod:`hsa_theory.hierarchy`; undecided, with the reason, past its limit)."""
    ground = enc.kind == "cells"
    q_ok = c["q_rows"] is None
    verdict = {
        "m": grid.m, "n": grid.n, "sensor": name, "method": method,
        "exhaustive": method == "exhaustive",
        "proved": True,
        "q_star_irrelevant": {"pairwise": q_ok, "class": q_ok},
        "a_star_irrelevant": {"pairwise": c["v_const"] and c["pi_pair"], "class": c["v_const"] and c["pi_class"]},
        "pi_star_irrelevant": {"pairwise": c["pi_pair"], "class": c["pi_class"]},
        "states_checked": int(checked["ground" if ground else "augmented"]),
        "reachable_decision_states": int(reachable_ground_states(grid))
        * (1 if ground else foci_per_ground_state(grid)),
        "observation_classes": c["classes"],
        "distinct_records": len(src),
        "distance": c["distance"],
        "greedy_loss": _greedy(grid, abst, c["distance"]["epsilon_q"]),
    }
    if grid.tmax != 2 * grid.n:  # the paper's horizon is implied; another one is said
        verdict["tmax"] = grid.tmax
    if grid.gamma != 1:  # likewise the paper's undiscounted return
        verdict["gamma"] = float(grid.gamma)
        verdict["gamma_exact"] = str(grid.gamma)
    cex = {}
    if not q_ok:
        i, j, *e = c["q_rows"]
        cex["q_star_irrelevant"] = _counterexample(grid, enc, "q_star_irrelevant", src, i, j, *(e or [None]))
    if not c["v_const"] or not c["pi_pair"]:
        i, j = c["v_rows"] if not c["v_const"] else c["pi_pair_rows"]
        cex["a_star_irrelevant"] = _counterexample(grid, enc, "a_star_irrelevant", src, i, j)
    if not c["pi_class"]:
        rws = c["pi_class_rows"]
        ce = _counterexample(grid, enc, "pi_star_irrelevant", src, rws[0], rws[1])
        if len(rws) > 2:
            ce["more_states"] = [(_cell_state(grid, src, r)[0] if ground else _standard_state(grid, src, r))
                                 for r in rws[2:]]
        cex["pi_star_irrelevant"] = ce
    verdict["counterexample"] = next(iter(cex.values()), None)
    verdict["counterexamples"] = cex
    verdict.update(record_blocks(grid, abst))
    verdict["seconds"] = {"records": round(t_records, 3), "total": round(time.perf_counter() - t0, 3)}
    return verdict


def format_verdict(v: dict) -> str:
    how = ("proved by exhaustive enumeration" if v["exhaustive"] else
           "proved by symmetry reduction (exact orbit enumeration)")
    yes = {True: "yes", False: "NO"}
    horizon = (f" tmax={v['tmax']}" if "tmax" in v else "") + (f" gamma={v['gamma_exact']}" if "gamma" in v else "")
    lines = [f"sensor {v['sensor']} on m={v['m']} n={v['n']}{horizon}: {how}",
             f"  {v['reachable_decision_states']:,} reachable decision states, {v['states_checked']:,} "
             f"{'states' if v['exhaustive'] else 'orbit representatives'} checked, "
             f"{v['observation_classes']:,} observation classes, {v['seconds']['total']} s",
             "                      pairwise  class"]
    for k, name in (("model_irrelevant", "model-irrelevant"), ("q_pi_irrelevant", "Q^pi-irrelevant"),
                    ("q_star_irrelevant", "Q*-irrelevant"), ("a_star_irrelevant", "a*-irrelevant"),
                    ("pi_star_irrelevant", "pi*-irrelevant")):
        if v[k]["class"] is None:
            lines.append(f"  {name:<20}not decided: {v[k]['reason']}")
        else:
            lines.append(f"  {name:<20}{yes[v[k]['pairwise']]:<10}{yes[v[k]['class']]}")
    if "policy" in v["q_pi_irrelevant"]:
        lines.append(f"  (Q^pi: the {v['q_pi_irrelevant']['policy']} abstract policy; model and Q^pi on the explicit MDP)")
    d = v["distance"]
    share = d["violating_share"]
    lines.append(f"  distance: epsilon_q = {d['epsilon_q']}, epsilon_v = {d['epsilon_v']}, "
                 f"epsilon_pi = {d['epsilon_pi']}; decision states in violating classes: "
                 f"Q* {share['q_star']:.2%}, a* {share['a_star']:.2%}, pi* {share['pi_star']:.2%}")
    g = v["greedy_loss"]
    lines.append(f"  greedy loss (V* - V of acting greedily on class Q*, ties against it): " + (
        f"not computed: {g['reason']}" if g["worst_state"] is None else
        f"worst {g['worst_state']:g} over decision states, {g['worst_start']:g} over start states (mean "
        f"{g['mean_start']:g}); bound 2 epsilon_q H = {g['bound']} (H = {g['horizon']})"))
    ce = v["counterexample"]
    if ce:
        lines.append(f"  smallest counterexample ({ce['property']}):")
        if "action" in ce:
            lines.append(f"    action: octant {ce['action']}; Q* = {ce['q_star_at_action'][0]} vs "
                         f"{ce['q_star_at_action'][1]}")
        else:
            lines.append(f"    encoding {ce['encoding']}: actions {ce['actions'][0]} and {ce['actions'][1]}; "
                         f"Q* = {ce['q_star_at_action'][0]} vs {ce['q_star_at_action'][1]}")
        for k, s in enumerate(ce["states"], 1):
            qs = f" Q* per octant {s['q_star']}" if "q_star" in s else ""
            lines.append(f"    state {k}: V* = {s['v_star']}{qs}")
            lines += ["      " + x for x in s["picture"].splitlines()]
    for prop, other in v["counterexamples"].items():
        if other is not ce:
            v1, v2 = (s["v_star"] for s in other["states"])
            at = f"octant {other['action']}" if "action" in other else other["encoding"]
            lines.append(f"  {prop} fails too: {at} has Q* {other['q_star_at_action'][0]} vs "
                         f"{other['q_star_at_action'][1]} (V* {v1} vs {v2}); pictures in --json")
    for prop in HIERARCHY:
        ce = v[prop].get("counterexample")
        if ce:
            s1, s2 = ce["states"]
            what = (f"reward {s1['reward']} vs {s2['reward']}, next phi {s1['next_phi']} vs {s2['next_phi']}"
                    if prop == "model_irrelevant" else f"Q^pi {s1['q_pi']:.6g} vs {s2['q_pi']:.6g}")
            lines.append(f"  {prop} fails: action {s1['action']} vs {s2['action']} at phi {ce['phi']}: {what}; "
                         f"pictures in --json")
    return "\n".join(lines)


class _CallableModule(types.ModuleType):
    """This module, callable as its entry point: ``hsa_theory.verify(m, n, sensor)`` is :func:`verify`
    (the package exports the name ``verify``, and a submodule of that name would shadow a function)."""

    def __call__(self, *args, **kwargs) -> dict:
        return verify(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
