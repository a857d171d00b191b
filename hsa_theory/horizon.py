"""Where Q*-irrelevance holds over the horizon: exact verdicts over a sweep of grids ``(m, n, tmax)``.

The paper's theorem (and its proof) takes ``tmax = 2 n``: just enough overt stages to grasp and place
every peg.  :func:`sweep_horizon` decides an abstraction (the full sensor by default) on every grid of a
sweep, with the same exact methods as :func:`hsa_theory.verify.verify`, and :func:`first_breaks` reads
off, per ``(m, n)``, the largest ``tmax`` up to which it holds and the first that breaks it, with that
grid's smallest counterexample.  Every grid is checked (bad values, the memory estimate) before any is
computed, so a sweep that cannot finish is refused up front with one line.

>>> rows = sweep_horizon([2, 4], [1], range(3, 7))
>>> [(r["m"], r["tmax"], r["q_star_irrelevant"]) for r in rows if r["m"] == 4]
[(4, 3, True), (4, 4, True), (4, 5, False), (4, 6, False)]
>>> [(b["m"], b["n"], b["holds_up_to"], b["first_break"]) for b in first_breaks(rows)]
[(2, 1, 6, None), (4, 1, 4, 5)]
"""
from __future__ import annotations

from typing import Callable, Iterable

from .grid import HAND, Grid
from .memory import require_memory
from .verify import ABSTRACTIONS, choose_method, decision_records, verify, verify_abstraction
from .views import Abstraction

ROW_BYTES = 4_000
"""What one row of a sweep keeps (its verdict's numbers and a counterexample's two states), for the
estimate of the whole sweep; each grid's records are held one grid at a time and checked on their own."""


def plan(ms: Iterable[int], ns: Iterable[int], tmaxes: Iterable[int] | None = None,
         method: str = "auto", gamma=1) -> list[tuple[Grid, str]]:
    """The grids of a sweep with the method each is decided by, every one checked before any work:
    a bad value, a grid whose records would not fit the memory budget, or a ``tmax`` the records cannot
    hold is refused (``ValueError``, one line).  Grids that cannot hold ``2 n`` objects are skipped
    (a sweep over ``n`` is rectangular only where it fits); ``tmaxes=None`` takes each grid's ``2 n``;
    ``gamma``: every grid's discount (:class:`~hsa_theory.grid.Grid`)."""
    ms, ns = list(ms), list(ns)
    ts = None if tmaxes is None else list(tmaxes)
    grids = [Grid(m, n, t, gamma) for m in ms for n in ns if not _too_full(m, n) for t in (ts or [None])]
    if not grids:
        raise ValueError("no grid of the sweep holds its 2n pegs and disks; make m larger or n smaller")
    out = [(g, choose_method(g, method)) for g in grids]   # refusals (memory, tmax) before any enumeration
    require_memory(len(out) * ROW_BYTES, f"a sweep of {len(out):,} grids")
    return out


def _too_full(m: int, n: int) -> bool:
    """A valid grid side and peg count whose ``2 n`` objects do not fit on the ``m^3`` cells (any
    other bad value is left to :class:`~hsa_theory.grid.Grid`'s one-line refusal)."""
    return m >= 2 and m & (m - 1) == 0 and n >= 1 and 2 * n > m**3


def sweep_horizon(ms: Iterable[int], ns: Iterable[int], tmaxes: Iterable[int] | None = None,
                  sensors: Iterable[str] = ("full",), abstractions: Iterable = (), method: str = "auto",
                  progress: Callable[[list], Iterable] | None = None, gamma=1) -> list[dict]:
    """One row per grid and abstraction: the class readings of Q*-, a*- and pi*-irrelevance, the
    observation classes, the distances (``epsilon_q``, ``epsilon_v``, ``epsilon_pi``, the share of
    reachable decision states in Q*-violating classes) and, where Q*-irrelevance fails, its smallest
    counterexample (``counterexample``, as in an ``hsa verify --json`` record).  ``progress``, if given,
    wraps the list of grids for a progress bar (the command line passes :func:`analysis.progress.bar`'s).

    ``sensors`` are built-in names; ``abstractions`` are a user's ``phi`` (functions of
    :class:`~hsa_theory.views.DecisionView`) or :class:`~hsa_theory.views.Abstraction` s, decided by
    :func:`~hsa_theory.verify.verify_abstraction`.  Every grid's records are computed once and shared.
    ``gamma``: the discount of every grid (default 1, the paper's); rows then carry it.
    """
    sensors = list(dict.fromkeys(sensors))
    for s in sensors:
        if s not in ABSTRACTIONS:
            raise ValueError(f"unknown sensor {s!r}; choose one of {', '.join(ABSTRACTIONS)}")
    mine = [a if isinstance(a, Abstraction) else Abstraction(a) for a in abstractions]
    if not sensors and not mine:
        raise ValueError("name what to sweep: a sensor or an abstraction")
    todo = plan(ms, ns, tmaxes, method, gamma)
    rows = []
    for grid, how in (progress(todo) if progress else todo):
        records = decision_records(grid, how)
        checks: list[tuple[str, Callable[[], dict]]] = [
            (s, lambda s=s: verify(grid.m, grid.n, s, method=how, records=records, tmax=grid.tmax, gamma=grid.gamma))
            for s in sensors]
        checks += [(a.name, lambda a=a: verify_abstraction(grid, a, method=how, records=records).to_dict()) for a in mine]
        for _, check in checks:
            rows.append(row_of(grid, check()))
    return rows


def row_of(grid: Grid, v: dict) -> dict:
    """A sweep's row from one ``hsa verify --json`` record of ``grid``."""
    d = v["distance"]
    return {"sensor": v["sensor"], "m": grid.m, "n": grid.n, "tmax": grid.tmax,
            **({} if grid.gamma == 1 else {"gamma": float(grid.gamma)}),
            "paper_horizon": grid.tmax == 2 * grid.n,
            "q_star_irrelevant": v["q_star_irrelevant"]["class"],
            "a_star_irrelevant": v["a_star_irrelevant"]["class"],
            "pi_star_irrelevant": v["pi_star_irrelevant"]["class"],
            "observation_classes": v["observation_classes"],
            "reachable_decision_states": v["reachable_decision_states"],
            "epsilon_q": d["epsilon_q"], "epsilon_v": d["epsilon_v"], "epsilon_pi": d["epsilon_pi"],
            "violating_share": d["violating_share"]["q_star"], "method": v["method"],
            "counterexample": v["counterexamples"].get("q_star_irrelevant")}


def pegs_left(state: dict) -> int:
    """Pegs of a counterexample's state (``hsa verify --json``) still to be grasped: neither held nor on a disk."""
    return sum(p != HAND and p not in state["disks"] for p in state["pegs"])


def first_breaks(rows: list[dict]) -> list[dict]:
    """Per abstraction and ``(m, n)``, in the rows' order: the ``tmax`` values swept, the largest up to
    which Q*-irrelevance holds at every swept ``tmax`` (``holds_up_to``; None if it fails at the first),
    the first that breaks it (``first_break``; None if none does), that grid's smallest
    counterexample and its two states' :func:`pegs_left` (``pegs_left``)."""
    out: dict[tuple, dict] = {}
    for r in rows:
        b = out.setdefault((r["sensor"], r["m"], r["n"]), {
            "sensor": r["sensor"], "m": r["m"], "n": r["n"], "paper_tmax": 2 * r["n"], "tmax": [],
            "holds_up_to": None, "first_break": None, "counterexample": None, "pegs_left": None})
        b["tmax"].append(r["tmax"])
    for b in out.values():
        mine = sorted((r for r in rows if (r["sensor"], r["m"], r["n"]) == (b["sensor"], b["m"], b["n"])),
                      key=lambda r: r["tmax"])
        for r in mine:
            if not r["q_star_irrelevant"]:
                b["first_break"], b["counterexample"] = r["tmax"], r["counterexample"]
                b["pegs_left"] = [pegs_left(s) for s in r["counterexample"]["states"]]
                break
            b["holds_up_to"] = r["tmax"]
        b["tmax"] = sorted(b["tmax"])
    return list(out.values())
