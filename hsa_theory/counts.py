"""State and action counts: the paper's formulas next to exact counts of what is reachable.

* Ground MDP, paper's Eq.: ``|S| = C(m^3 + 1, n) C(m^3, n) tmax`` (peg sets over the cells and
  the hand, disk sets, decision times), ``|A| = m^3``.
* Sense-move-effect MDP, paper's bound: ``|S| <= 2^33 log2(m) tmax`` (four 8-bit grids and the
  hand bit, per level and decision time), ``|A| = 8``.
* Exact: ground states reachable from some initial state under some policy at decision times
  ``t = 0..tmax-1`` (pegs unlabelled, as in the formula), by orbit counting
  (:func:`reachable_ground_states`) or by explicit enumeration; and the number of distinct
  observations the ``full`` and ``reduced`` sensors produce over all reachable augmented states.

>>> from hsa_theory.grid import Grid
>>> c = counts(16, 3, method="formula")
>>> f"{c['paper_ground_state_actions']:.2e}", f"{c['paper_abstract_bound']:.2e}"
('3.22e+24', '2.06e+11')
"""
from __future__ import annotations

import math
import time

import numpy as np

from .grid import Grid
from .records import SIGMA, check_records_memory, exhaustive_cost, exhaustive_records, symmetry_records
from .solve import n_foci, reachable_ground_states  # defined in solve (records needs them); still served from here


def observation_counts(rows) -> tuple[int, int]:
    """Distinct ``full`` and ``reduced`` observations among decision records."""
    full = np.unique(np.column_stack([rows.h, rows.t, rows.l, rows.S]), axis=0).shape[0]
    red = np.unique(np.column_stack([rows.h, rows.t, rows.l, SIGMA["reduced"][rows.S]]), axis=0).shape[0]
    return int(full), int(red)


def counts(m: int, n: int, method: str = "auto") -> dict:
    """Paper formulas and exact counts for an ``m^3`` grid with ``n`` pegs and disks.

    ``method``: ``"enumerate"`` (explicit enumeration of reachable states, small grids),
    ``"formula"`` (orbit counting and orbit enumeration, any grid) or ``"auto"`` (both where
    enumeration is cheap, so that they can be compared).
    """
    if method not in ("auto", "enumerate", "formula"):
        raise ValueError(f"unknown counting method {method!r}; choose auto, enumerate or formula")
    g = Grid(m, n)
    check_records_memory(g, "counting")  # before any enumeration (refusal, one line)
    cost = exhaustive_cost(g)
    if method == "enumerate" and cost > 3e9:
        raise ValueError(f"enumerating m={m}, n={n} would visit {cost:.2g} state-cells; use --method formula")
    do_enum = method == "enumerate" or (method == "auto" and cost <= 2e8)
    N, T, L = g.n_cells, g.tmax, g.L
    t0 = time.perf_counter()
    ground = math.comb(N + 1, n) * math.comb(N, n) * T
    bound = 2**33 * L * T
    reach_t = reachable_ground_states(g, per_t=True)
    sym_rows, _, _ = symmetry_records(g)
    full, red = observation_counts(sym_rows)
    out = {
        "m": m, "n": n, "tmax": T, "levels": L,
        "paper_ground_states": ground,
        "paper_ground_state_actions": ground * N,
        "paper_abstract_bound": bound,
        "paper_abstract_state_actions": bound * 8,
        "reachable_ground_states": sum(reach_t),
        "reachable_ground_states_per_t": reach_t,
        "reachable_augmented_states": sum(reach_t) * n_foci(g),
        "reachable_observations_full": full,
        "reachable_observations_reduced": red,
        "method": "orbit counting",
    }
    if do_enum:
        rows, _, per_t = exhaustive_records(g)
        ef, er = observation_counts(rows)
        out["enumerated"] = {"reachable_ground_states": int(per_t.sum()),
                             "reachable_observations_full": ef, "reachable_observations_reduced": er,
                             "agrees": int(per_t.sum()) == out["reachable_ground_states"] and (ef, er) == (full, red)}
        out["method"] = "orbit counting, checked by enumeration"
    out["notes"] = notes(out)
    out["seconds"] = round(time.perf_counter() - t0, 3)
    return out


def notes(c: dict) -> list[str]:
    """Plain statements about how the paper's orders of magnitude compare."""
    out = []
    if (c["m"], c["n"]) == (16, 3):
        out.append("The paper's '10^24' for m=16, n=3 is a state-action count (|S| x m^3 = "
                   f"{c['paper_ground_state_actions']:.2e}); its '10^11' is the abstract *state* bound "
                   f"2^33 log2(m) tmax = {c['paper_abstract_bound']:.2e}, whose state-action count is "
                   f"{c['paper_abstract_state_actions']:.2e}: the two figures compare unlike with like.")
    out.append(f"Like with like: ground states {c['paper_ground_states']:.2e} vs abstract states "
               f"{c['paper_abstract_bound']:.2e}; state-actions {c['paper_ground_state_actions']:.2e} vs "
               f"{c['paper_abstract_state_actions']:.2e}.")
    out.append("The ground formula counts every peg and disk layout, pegs on disks at t=0 included; "
               f"{c['reachable_ground_states']:.4g} ground states are reachable "
               f"({c['reachable_ground_states'] / c['paper_ground_states']:.2%} of the formula).")
    out.append(f"The abstract bound allows 2^33 grid patterns per level and time; "
               f"{c['reachable_observations_full']:,} full and {c['reachable_observations_reduced']:,} reduced "
               f"observations occur.")
    return out


def format_counts(c: dict) -> str:
    lines = [f"m={c['m']} n={c['n']} (tmax={c['tmax']}, L={c['levels']})  [{c['method']}]",
             f"  paper ground |S|            {c['paper_ground_states']:.4e}   x m^3 actions = "
             f"{c['paper_ground_state_actions']:.4e}",
             f"  reachable ground states     {c['reachable_ground_states']:,}",
             f"  reachable augmented states  {c['reachable_augmented_states']:,}",
             f"  paper abstract bound        {c['paper_abstract_bound']:.4e}   x 8 actions   = "
             f"{c['paper_abstract_state_actions']:.4e}",
             f"  reachable observations      full {c['reachable_observations_full']:,}, "
             f"reduced {c['reachable_observations_reduced']:,}"]
    if "enumerated" in c:
        e = c["enumerated"]
        lines.append(f"  enumeration                 ground {e['reachable_ground_states']:,}, full "
                     f"{e['reachable_observations_full']:,}, reduced {e['reachable_observations_reduced']:,}"
                     f" -> {'agrees' if e['agrees'] else 'DISAGREES'}")
    lines += [f"  * {s}" for s in c["notes"]]
    return "\n".join(lines)
