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

import time

import numpy as np
from numba import njit

from .draw import draw_state
from .grid import HAND, Grid, cell_xyz
from .decisions import (SIGMA, CellRecords, Records, check_records_memory, exhaustive_cost, exhaustive_records, realize,
                      symmetry_records)
from .solve import TYPE_NAMES, foci_per_ground_state, q_cells, q_values, reachable_ground_states, type_counts
from .sensors import ENCODINGS, SENSORS

ABSTRACTIONS = SENSORS + ENCODINGS
EXHAUSTIVE_LIMIT = 2e9
"""Largest ``reachable ground states x cells`` that ``method="auto"`` enumerates explicitly."""


# ----------------------------------------------------------------------------- generic class checks
@njit(cache=True)
def _pairwise(order, cls, opt, width):
    """First pair (in preference order) of same-class rows with disjoint optimal sets, per class.

    Returns ``(i, j)`` rows of the violation whose later row is the most preferred, or ``(-1, -1)``.
    """
    seen_mask = np.empty(1 << width, np.int64)
    seen_row = np.empty(1 << width, np.int64)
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


def _standard(grid: Grid, rows: Records, sensor: str) -> dict:
    K = SIGMA[sensor][rows.S]
    cls = _group([rows.h, rows.t, rows.l, K])
    pref = _pref(grid, rows.t, rows.l, rows.j)
    V = rows.Q.max(axis=1)
    opt = ((rows.Q == V[:, None]) * (1 << np.arange(8))).sum(axis=1)
    checks = _class_checks(cls, V, opt, pref, 8)
    checks["q_rows"] = _first_mismatch(cls, rows.Q, pref)
    checks["classes"] = int(cls.max() + 1) if len(cls) else 0
    return checks


def _encoded(grid: Grid, h, t, l, j, present, qmin, qmax) -> dict:
    """Checks for a state-action encoding; per row and encoding ``e``: present?, min and max Q*."""
    has = ((present[:, None] >> np.arange(4)) & 1).astype(bool)
    pref = _pref(grid, t, l, j)
    # Q*: one value per (h, t, l, e) over every row and every action carrying e
    r_idx, e_idx = np.nonzero(has)
    key = _group([h[r_idx], t[r_idx], l[r_idx], e_idx])
    lo = np.full(key.max() + 1, 2**30)
    hi = np.full(key.max() + 1, -(2**30))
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
    V = np.where(has, qmax, -(2**30)).max(axis=1)
    opt = ((has & (qmin == V[:, None])) * (1 << np.arange(4))).sum(axis=1)
    cls = _group([h, t, l, present])
    checks = _class_checks(cls, V, opt, pref, 4)
    checks["q_rows"] = q_rows
    checks["classes"] = int(cls.max() + 1) if len(cls) else 0
    return checks


def _lookahead_inputs(rows: Records):
    e = SIGMA["reduced"][rows.S]  # (rows, 8) encoding of each octant
    present = np.zeros(len(rows), np.int64)
    qmin = np.full((len(rows), 4), 2**30)
    qmax = np.full((len(rows), 4), -(2**30))
    for a in range(8):
        present |= 1 << e[:, a]
        np.minimum.at(qmin, (np.arange(len(rows)), e[:, a]), rows.Q[:, a])
        np.maximum.at(qmax, (np.arange(len(rows)), e[:, a]), rows.Q[:, a])
    return present, np.where(qmin > 2**29, 0, qmin), np.where(qmax < -(2**29), 0, qmax)


# ----------------------------------------------------------------------------- witnesses
def _state_dict(grid: Grid, pegs, disks, t: int, level: int, prefix: int) -> dict:
    q = q_values(grid, pegs, disks, t, level, prefix)
    return {"pegs": [int(p) for p in pegs], "disks": [int(d) for d in disks], "t": int(t), "level": int(level),
            "prefix": int(prefix), "holding": bool((np.asarray(pegs) == HAND).any()),
            "q_star": [int(x) for x in q], "v_star": int(q.max()),
            "picture": draw_state(grid, pegs, disks, level=level, prefix=prefix, t=int(t))}


def _standard_state(grid: Grid, rows: Records, r: int) -> dict:
    pegs, disks, prefix = realize(grid, int(rows.h[r]), int(rows.j[r]), int(rows.l[r]), rows.S[r])
    d = _state_dict(grid, pegs, disks, int(rows.t[r]), int(rows.l[r]), prefix)
    if d["q_star"] != [int(x) for x in rows.Q[r]]:  # the witness is recomputed from scratch
        raise RuntimeError(f"witness Q* {d['q_star']} disagrees with record {rows.Q[r].tolist()}")
    return d


def _cell_state(grid: Grid, cells: CellRecords, r: int) -> tuple[dict, np.ndarray, np.ndarray]:
    h, j, t = int(cells.h[r]), int(cells.j[r]), int(cells.t[r])
    cnt = type_counts(grid, h, j)
    ty = np.repeat(np.arange(4), cnt)
    pegs = list(np.flatnonzero((ty == 0) | (ty == 2)))
    disks = np.flatnonzero((ty == 1) | (ty == 2))
    pegs = np.array(pegs + ([HAND] if h else []), np.int64)
    q = q_cells(grid, pegs, disks, t)
    d = {"pegs": [int(p) for p in pegs], "disks": [int(x) for x in disks], "t": t, "level": 1, "prefix": 0,
         "holding": bool(h), "v_star": int(q.max()), "picture": draw_state(grid, pegs, disks, t=t)}
    return d, ty, q


def _counterexample(grid: Grid, kind: str, prop: str, rows, i: int, j: int, e: int | None = None) -> dict:
    """Readable counterexample from two record rows (``i`` may equal ``j`` for encodings)."""
    if kind == "deictic":
        (s1, ty1, q1), (s2, ty2, q2) = _cell_state(grid, rows, i), _cell_state(grid, rows, j)
        if e is None:  # a*/pi*: an optimal type of the first state
            e = int(np.flatnonzero(q1 == q1.max())[0])
            e = int(ty1[e])
        c1 = np.flatnonzero(ty1 == e)
        c2 = np.flatnonzero(ty2 == e)
        a1 = int(c1[np.argmax(q1[c1])] if i == j else c1[0])
        a2 = int(c2[np.argmin(q2[c2])] if i == j else c2[0])
        if i != j and q1[a1] == q2[a2]:
            a1, a2 = int(c1[np.argmax(q1[c1])]), int(c2[np.argmin(q2[c2])])
        return {"property": prop, "encoding": f"cell ({TYPE_NAMES[e]})",
                "actions": [{"cell": a1, "xyz": list(cell_xyz(a1, grid.L))},
                            {"cell": a2, "xyz": list(cell_xyz(a2, grid.L))}],
                "states": [s1, s2], "q_star_at_action": [int(q1[a1]), int(q2[a2])]}
    s1, s2 = _standard_state(grid, rows, i), _standard_state(grid, rows, j)
    q1, q2 = np.array(s1["q_star"]), np.array(s2["q_star"])
    if kind == "lookahead":
        enc = SIGMA["reduced"][rows.S]
        if e is None:
            e = int(enc[i][int(np.argmax(q1))])
        o1 = np.flatnonzero(enc[i] == e)
        o2 = np.flatnonzero(enc[j] == e)
        a1 = int(o1[np.argmax(q1[o1])])
        a2 = int(o2[np.argmin(q2[o2])])
        return {"property": prop, "encoding": f"octant bits (G_p, G_d) = ({e & 1}, {e >> 1})",
                "actions": [{"octant": a1}, {"octant": a2}], "states": [s1, s2],
                "q_star_at_action": [int(q1[a1]), int(q2[a2])]}
    if prop == "q_star_irrelevant":
        a = int(np.flatnonzero(q1 != q2)[0])
    else:
        a = int(np.argmax(q1))  # optimal in the first state
    return {"property": prop, "action": a, "states": [s1, s2], "q_star_at_action": [int(q1[a]), int(q2[a])]}


# ----------------------------------------------------------------------------- entry point
def choose_method(grid: Grid, method: str) -> str:
    if method not in ("auto", "exhaustive", "symmetry"):
        raise ValueError(f"unknown method {method!r}; choose auto, exhaustive or symmetry")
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


def verify(m: int, n: int, sensor: str, method: str = "auto", records=None) -> dict:
    """Verdicts for one abstraction (``full``, ``reduced``, ``faulty``, ``lookahead``, ``deictic``).

    ``records`` may pass precomputed :func:`decision_records` for the same grid and method.
    """
    if sensor not in ABSTRACTIONS:
        raise ValueError(f"unknown sensor {sensor!r}; choose one of {', '.join(ABSTRACTIONS)}")
    grid = Grid(m, n)
    method = choose_method(grid, method)
    t0 = time.perf_counter()
    rows, cells, checked = decision_records(grid, method) if records is None else records
    t_records = time.perf_counter() - t0
    if sensor in SENSORS:
        c = _standard(grid, rows, sensor)
        kind, src = "standard", rows
    elif sensor == "lookahead":
        present, qmin, qmax = _lookahead_inputs(rows)
        c = _encoded(grid, rows.h, rows.t, rows.l, rows.j, present, qmin, qmax)
        kind, src = "lookahead", rows
    else:
        ones = np.ones(len(cells), np.int64)
        c = _encoded(grid, cells.h, cells.t, ones, cells.j, cells.present, cells.qmin, cells.qmax)
        kind, src = "deictic", cells
    q_ok = c["q_rows"] is None
    verdict = {
        "m": m, "n": n, "sensor": sensor, "method": method,
        "exhaustive": method == "exhaustive",
        "proved": True,
        "q_star_irrelevant": {"pairwise": q_ok, "class": q_ok},
        "a_star_irrelevant": {"pairwise": c["v_const"] and c["pi_pair"], "class": c["v_const"] and c["pi_class"]},
        "pi_star_irrelevant": {"pairwise": c["pi_pair"], "class": c["pi_class"]},
        "states_checked": int(checked["ground" if sensor == "deictic" else "augmented"]),
        "reachable_decision_states": int(reachable_ground_states(grid))
        * (1 if sensor == "deictic" else foci_per_ground_state(grid)),
        "observation_classes": c["classes"],
        "distinct_records": len(src),
    }
    cex = {}
    if not q_ok:
        i, j, *e = c["q_rows"]
        cex["q_star_irrelevant"] = _counterexample(grid, kind, "q_star_irrelevant", src, i, j, *(e or [None]))
    if not c["v_const"] or not c["pi_pair"]:
        i, j = c["v_rows"] if not c["v_const"] else c["pi_pair_rows"]
        cex["a_star_irrelevant"] = _counterexample(grid, kind, "a_star_irrelevant", src, i, j)
    if not c["pi_class"]:
        rws = c["pi_class_rows"]
        ce = _counterexample(grid, kind, "pi_star_irrelevant", src, rws[0], rws[1])
        if len(rws) > 2:
            ce["more_states"] = [(_standard_state(grid, src, r) if kind != "deictic" else _cell_state(grid, src, r)[0])
                                 for r in rws[2:]]
        cex["pi_star_irrelevant"] = ce
    verdict["counterexample"] = next(iter(cex.values()), None)
    verdict["counterexamples"] = cex
    verdict["seconds"] = {"records": round(t_records, 3), "total": round(time.perf_counter() - t0, 3)}
    return verdict


def format_verdict(v: dict) -> str:
    how = ("proved by exhaustive enumeration" if v["exhaustive"] else
           "proved by symmetry reduction (exact orbit enumeration)")
    yes = {True: "yes", False: "NO"}
    lines = [f"sensor {v['sensor']} on m={v['m']} n={v['n']}: {how}",
             f"  {v['reachable_decision_states']:,} reachable decision states, {v['states_checked']:,} "
             f"{'states' if v['exhaustive'] else 'orbit representatives'} checked, "
             f"{v['observation_classes']:,} observation classes, {v['seconds']['total']} s",
             "                      pairwise  class"]
    for k, name in (("q_star_irrelevant", "Q*-irrelevant"), ("a_star_irrelevant", "a*-irrelevant"),
                    ("pi_star_irrelevant", "pi*-irrelevant")):
        lines.append(f"  {name:<20}{yes[v[k]['pairwise']]:<10}{yes[v[k]['class']]}")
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
    return "\n".join(lines)
