"""State and action counts: the paper's formulas next to exact counts of what is reachable.

* Ground MDP, paper's Eq.: ``|S| = C(m^3 + 1, n) C(m^3, n) tmax`` (peg sets over the cells and
  the hand, disk sets, decision times), ``|A| = m^3``.
* Sense-move-effect MDP, paper's bound: ``|S| <= 2^33 log2(m) tmax`` (four 8-bit grids and the
  hand bit, per level and decision time), ``|A| = 8``.
* Exact: ground states reachable from some initial state under some policy at decision times
  ``t = 0..tmax-1`` (pegs unlabelled, as in the formula), and the number of distinct
  observations each standard sensor (``full``, ``reduced``, ``faulty``) produces over all
  reachable augmented states, by up to three independent methods: closed forms
  (:mod:`hsa_theory.closed_forms`, any grid, observations where a closed form exists), orbit
  counting (:func:`reachable_ground_states`, :func:`~hsa_theory.decisions.symmetry_records`) and
  explicit enumeration (small grids).

>>> from hsa_theory.grid import Grid
>>> c = counts(16, 3, method="formula")
>>> f"{sci(c['paper_ground_state_actions'], 2)}", f"{sci(c['paper_abstract_bound'], 2)}"
('3.22e+24', '2.06e+11')
"""
from __future__ import annotations

import math
import time

import numpy as np

from . import closed_forms
from .grid import Grid
from .sensors import SIGMA
from .decisions import check_records_memory, exhaustive_cost, exhaustive_records, symmetry_records
from .solve import foci_per_ground_state, reachable_ground_states  # defined in solve (records needs them); still served from here


METHODS = ("auto", "enumerate", "formula", "closed")
"""Counting methods: closed forms always; ``formula`` adds orbit counting, ``enumerate`` explicit
enumeration, ``auto`` both where enumeration is cheap; ``closed`` alone answers any grid without
refusing for memory."""
SENSOR_NAMES = tuple(SIGMA)


def observation_counts(rows) -> dict[str, int]:
    """Distinct observations of each standard sensor among decision records."""
    return {s: int(np.unique(np.column_stack([rows.h, rows.t, rows.l, SIGMA[s][rows.S]]), axis=0).shape[0])
            for s in SENSOR_NAMES}


def _observation_keys(obs: dict) -> dict:
    return {f"reachable_observations_{s}": obs[s] for s in SENSOR_NAMES}


def check(m: int, n: int, method: str = "auto", tmax: int | None = None) -> Grid:
    """The grid, once every refusal :func:`counts` would make is passed (bad grid or method,
    memory, enumeration cost): a sweep checks all its grids before counting any."""
    if method not in METHODS:
        raise ValueError(f"unknown counting method {method!r}; choose {', '.join(METHODS)}")
    g = Grid(m, n, tmax)
    if method != "closed":
        check_records_memory(g, "counting")  # before any enumeration (refusal, one line)
        if method == "enumerate" and exhaustive_cost(g) > 3e9:
            raise ValueError(f"enumerating m={m}, n={n} would visit {exhaustive_cost(g):.2g} state-cells; "
                             "use --method formula")
    return g


def counts(m: int, n: int, method: str = "auto", tmax: int | None = None) -> dict:
    """Paper formulas and exact counts for an ``m^3`` grid with ``n`` pegs and disks.

    ``tmax``: overt stages per episode (default the paper's ``2 n``).  ``method``: see
    :data:`METHODS`.  Every answer holds the closed forms (``closed_form``); with orbit counting
    the reported counts are its, and ``closed_form["agrees"]`` compares the two.

    >>> c = counts(64, 3, method="closed")
    >>> f"{sci(c['reachable_ground_states'], 3)}", c["reachable_observations_reduced"]
    ('5.409e+31', 372075)
    """
    g = check(m, n, method, tmax)
    N, T, L = g.n_cells, g.tmax, g.L
    t0 = time.perf_counter()
    ground = math.comb(N + 1, n) * math.comb(N, n) * T
    bound = 2**33 * L * T
    closed_t = closed_forms.ground_states(m, n, T, per_t=True)
    closed_obs = {s: closed_forms.observations(m, n, s, T) for s in SENSOR_NAMES}
    out = {
        "m": m, "n": n, "tmax": T, "levels": L,
        "paper_ground_states": ground,
        "paper_ground_state_actions": ground * N,
        "paper_abstract_bound": bound,
        "paper_abstract_state_actions": bound * 8,
        "reachable_ground_states": sum(closed_t),
        "reachable_ground_states_per_t": closed_t,
        "reachable_augmented_states": sum(closed_t) * foci_per_ground_state(g),
        **_observation_keys(closed_obs),
        "closed_form": {"reachable_ground_states": sum(closed_t), "observations": closed_obs},
        "method": "closed forms",
    }
    if method != "closed":
        reach_t = reachable_ground_states(g, per_t=True)
        obs = observation_counts(symmetry_records(g)[0])
        out.update(reachable_ground_states=sum(reach_t), reachable_ground_states_per_t=reach_t,
                   reachable_augmented_states=sum(reach_t) * foci_per_ground_state(g), **_observation_keys(obs),
                   method="orbit counting")
        out["closed_form"]["agrees"] = reach_t == closed_t and closed_obs == obs
        if method == "enumerate" or (method == "auto" and exhaustive_cost(g) <= 2e8):
            rows, _, per_t = exhaustive_records(g)
            enum_obs = observation_counts(rows)
            out["enumerated"] = {"reachable_ground_states": int(per_t.sum()), **_observation_keys(enum_obs),
                                 "agrees": per_t.tolist() == reach_t and enum_obs == obs}
            out["method"] = "orbit counting, checked by enumeration"
    out["notes"] = notes(out)
    out["seconds"] = round(time.perf_counter() - t0, 3)
    return out


def sci(v: int | float, digits: int = 2) -> str:
    """``v`` in scientific notation, also for integers beyond floating point (``10^400``).

    >>> sci(3 * 10**400), sci(1234.0, 3)
    ('3.00e+400', '1.234e+03')
    """
    if isinstance(v, int) and abs(v) >= 10**300:
        d = str(abs(v))
        mant = round(int(d[:digits + 2]) / 10 ** (digits + 1), digits)
        exp = len(d) - 1 + (mant >= 10)
        return f"{'-' if v < 0 else ''}{mant / 10 if mant >= 10 else mant:.{digits}f}e+{exp}"
    return f"{v:.{digits}e}"


def notes(c: dict) -> list[str]:
    """Plain statements about how the paper's orders of magnitude compare."""
    out = []
    if (c["m"], c["n"]) == (16, 3):
        out.append("The paper's '10^24' for m=16, n=3 is a state-action count (|S| x m^3 = "
                   f"{sci(c['paper_ground_state_actions'], 2)}); its '10^11' is the abstract *state* bound "
                   f"2^33 log2(m) tmax = {sci(c['paper_abstract_bound'], 2)}, whose state-action count is "
                   f"{sci(c['paper_abstract_state_actions'], 2)}: the two figures compare unlike with like.")
    out.append(f"Like with like: ground states {sci(c['paper_ground_states'], 2)} vs abstract states "
               f"{sci(c['paper_abstract_bound'], 2)}; state-actions {sci(c['paper_ground_state_actions'], 2)} vs "
               f"{sci(c['paper_abstract_state_actions'], 2)}.")
    out.append("The ground formula counts every peg and disk layout, pegs on disks at t=0 included; "
               f"{sci(c['reachable_ground_states'], 3)} ground states are reachable "
               f"({c['reachable_ground_states'] / c['paper_ground_states']:.2%} of the formula).")
    obs = ", ".join(f"{c[f'reachable_observations_{s}']:,} {s}" for s in SENSOR_NAMES)
    out.append(f"The abstract bound allows 2^33 grid patterns per level and time; {obs} observations occur.")
    return out


def format_counts(c: dict) -> str:
    lines = [f"m={c['m']} n={c['n']} (tmax={c['tmax']}, L={c['levels']})  [{c['method']}]",
             f"  paper ground |S|            {sci(c['paper_ground_states'], 4)}   x m^3 actions = "
             f"{sci(c['paper_ground_state_actions'], 4)}",
             f"  reachable ground states     {c['reachable_ground_states']:,}",
             f"  reachable augmented states  {c['reachable_augmented_states']:,}",
             f"  paper abstract bound        {sci(c['paper_abstract_bound'], 4)}   x 8 actions   = "
             f"{sci(c['paper_abstract_state_actions'], 4)}",
             "  reachable observations      " + ", ".join(f"{s} {c[f'reachable_observations_{s}']:,}"
                                                           for s in SENSOR_NAMES)]
    cf = c["closed_form"]
    if "agrees" in cf:
        lines.append(f"  closed forms                ground {cf['reachable_ground_states']:,}, "
                     + ", ".join(f"{s} {v:,}" for s, v in cf["observations"].items())
                     + f" -> {'agrees' if cf['agrees'] else 'DISAGREES'}")
    if "enumerated" in c:
        e = c["enumerated"]
        lines.append(f"  enumeration                 ground {e['reachable_ground_states']:,}, "
                     + ", ".join(f"{s} {e[f'reachable_observations_{s}']:,}" for s in SENSOR_NAMES)
                     + f" -> {'agrees' if e['agrees'] else 'DISAGREES'}")
    lines += [f"  * {s}" for s in c["notes"]]
    return "\n".join(lines)
