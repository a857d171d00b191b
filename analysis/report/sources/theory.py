"""The report's sources of numbers from the exact tabular tools of ``hsa_theory``: state counts and bounds, the
grid's levels, the exact optimum, the theorem's verdicts, the closed forms (no records read)."""
from __future__ import annotations

from ..context import Context, Ours, source


@source
def counts_field(ctx: Context, m: int, n: int, field: str) -> Ours:
    c = ctx.counts(m, n)
    v = c[field]
    notes = {"paper_ground_state_actions": f"|S| = {c['paper_ground_states']:.3g} ground states x m^3 = {m ** 3:,} actions",
             "paper_abstract_state_actions": f"2^33 log2(m) t_max = {c['paper_abstract_bound']:.3g} is a bound on states; "
                                             f"x |A| = 8 actions gives {v:.3g}"}
    return Ours(v, f"{v:.3g}", f"hsa counts --m {m} --n {n}", [f"tool: hsa_theory.counts.counts({m}, {n})"],
                notes.get(field, field))


@source
def counts_ground_bound(ctx: Context, m: int, n: int) -> Ours:
    c = ctx.counts(m, n)
    reach, formula = c["reachable_ground_states"], c["paper_ground_states"]
    ok = reach <= formula
    return Ours(ok, f"{'yes' if ok else 'no'}: {reach:.4g} reachable of {formula:.4g} ({reach / formula:.2%})",
                f"hsa counts --m {m} --n {n}", [f"tool: hsa_theory.counts.counts({m}, {n})"],
                "the formula also counts layouts no episode reaches, such as pegs already on disks at t = 0")


@source
def counts_abstract_bound(ctx: Context, m: int, n: int) -> Ours:
    c = ctx.counts(m, n)
    full, bound = c["reachable_observations_full"], c["paper_abstract_bound"]
    ok = full <= bound
    return Ours(ok, f"{'yes' if ok else 'no'}: {full:,} distinct full-sensor observations <= {bound:.3g}",
                f"hsa counts --m {m} --n {n}", [f"tool: hsa_theory.counts.counts({m}, {n})"],
                f"reduced sensor: {c['reachable_observations_reduced']:,} observations")


@source
def grid_levels(ctx: Context, m: int, n: int) -> Ours:
    from hsa_theory.grid import Grid
    v = Grid(m, n).L
    return Ours(v, str(v), f"hsa counts --m {m} --n {n}", [f"tool: hsa_theory.grid.Grid({m}, {n}).L"], "log2(m)")


@source
def optimum(ctx: Context, m: int, n: int) -> Ours:
    from hsa_theory.grid import Grid
    from hsa_theory.solve import overt_values
    g = Grid(m, n)
    v = int(overt_values(g)[0, 0, 0])
    return Ours(v, str(v), f"python -c \"from hsa_theory.solve import overt_values; from hsa_theory.grid import Grid; "
                           f"print(overt_values(Grid({m}, {n}))[0, 0, 0])\"",
                [f"tool: hsa_theory.solve.overt_values(Grid({m}, {n}))"],
                f"V* at t = 0 with an empty hand, t_max = {g.tmax}, by backward induction")


@source
def theorem(ctx: Context, m: int, n: int, sensor: str, method: str = "auto") -> Ours:
    v = ctx.verify(m, n, sensor, method)
    q = v["q_star_irrelevant"]
    ok = bool(q["pairwise"] and q["class"])
    how = "every reachable state enumerated" if v["exhaustive"] else "exact orbit enumeration (symmetry reduction)"
    ce = "" if ok else "; counterexample drawn by hsa verify"
    return Ours(ok, f"{'Q*-irrelevant' if ok else 'not Q*-irrelevant'} ({v['reachable_decision_states']:.3g} states, "
                    f"{v['observation_classes']:,} observation classes)",
                f"hsa verify --m {m} --n {n} --sensor {sensor}" + (f" --method {method}" if method != "auto" else ""),
                [f"tool: hsa_theory.verify.verify({m}, {n}, {sensor!r}, method={v['method']!r})"], how + ce)


@source
def closed_form(ctx: Context, m: int, n: int) -> Ours:
    from hsa_theory.grid import Grid
    from hsa_theory.solve import closed_form_value, overt_values, reachable_orbits
    g = Grid(m, n)
    W, reach = overt_values(g), reachable_orbits(g)
    checked = bad = unreach_bad = 0
    for h in (0, 1):
        for j in range(n + 1 - h):
            for t in range(g.tmax):
                same = int(W[h, j, t]) == closed_form_value(g, h, t)
                if reach[h, j, t]:
                    checked += 1
                    bad += not same
                else:
                    unreach_bad += not same
    ok = bad == 0
    return Ours(ok, f"{'yes' if ok else 'no'}: equal on all {checked} reachable (h, j, t) orbits" if ok else
                f"no: {bad} of {checked} reachable orbits differ",
                "python -m pytest tests/theory/test_solve.py -k closed", [f"tool: hsa_theory.solve.closed_form_value vs overt_values({m}, {n})"],
                f"it fails on {unreach_bad} unreachable orbits (e.g. pegs on disks at t = 0)")
