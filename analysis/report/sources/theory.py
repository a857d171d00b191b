"""The report's sources of numbers from the exact tabular tools of ``hsa_theory``: state counts and bounds, the
grid's levels, the exact optimum, the theorem's verdicts, the closed forms (no records read)."""
from __future__ import annotations

from functools import lru_cache

from ..context import Context, NotHere, Ours, source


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


@source
def distance(ctx: Context, m: int, n: int, sensor: str) -> Ours:
    """How far a built-in sensor is from Q*-irrelevance (beyond the paper): its distances, checked against its
    verdicts (zero distance exactly where the class reading holds)."""
    v = ctx.verify(m, n, sensor)
    d, share = v["distance"], v["distance"]["violating_share"]
    q, pi = v["q_star_irrelevant"]["class"], v["pi_star_irrelevant"]["class"]
    ok = (d["epsilon_q"] == 0) == (share["q_star"] == 0) == q and (d["epsilon_pi"] == 0) == (share["pi_star"] == 0) == pi
    return Ours(ok, f"epsilon_q = {d['epsilon_q']}, epsilon_v = {d['epsilon_v']}, epsilon_pi = {d['epsilon_pi']}; "
                    f"reachable decision states in violating classes: Q* {share['q_star']:.3%}, a* {share['a_star']:.3%}, "
                    f"pi* {share['pi_star']:.3%}",
                f"hsa verify --m {m} --n {n} --sensor {sensor}", [f"tool: hsa_theory.verify.verify({m}, {n}, {sensor!r})"],
                f"{'Q*-irrelevant' if q else 'not Q*-irrelevant'}, {'pi*-irrelevant' if pi else 'not pi*-irrelevant'}; "
                f"shares weighted by orbit sizes (docs/abstraction-distance.md); {_greedy_clause(v['greedy_loss'])}")


def _greedy_clause(g: dict) -> str:
    if g["worst_state"] is None:
        return f"greedy loss not computed here ({g['reason']})"
    return f"greedy loss {g['worst_state']:g} at worst <= bound 2 epsilon_q H = {g['bound']}"


@source
def greedy_loss(ctx: Context, m: int, n: int, sensor: str) -> Ours:
    """The exact value a greedy agent loses on a built-in sensor's class Q* (beyond the paper), beside the bound
    ``2 epsilon_q H`` of docs/abstraction-distance.md: it holds when the loss stays under the bound, and is zero
    where the sensor is Q*-irrelevant."""
    v = ctx.verify(m, n, sensor)
    g, eps = v["greedy_loss"], v["distance"]["epsilon_q"]
    cmd, evidence = f"hsa verify --m {m} --n {n} --sensor {sensor}", [f"tool: hsa_theory.verify.verify({m}, {n}, {sensor!r})"]
    if g["worst_state"] is None:
        raise NotHere(f"the greedy loss is not computed here: {g['reason']}", cmd)
    ok = g["worst_state"] <= g["bound"] and (g["worst_state"] == 0 or not v["q_star_irrelevant"]["class"])
    return Ours(ok, f"greedy loss {g['worst_state']:g} at worst over reachable decision states, {g['worst_start']:g} "
                    f"from the start states (mean {g['mean_start']:g}) <= bound 2 epsilon_q H = {g['bound']} "
                    f"(epsilon_q = {eps}, H = {g['horizon']})", cmd, evidence,
                f"{'Q*-irrelevant' if v['q_star_irrelevant']['class'] else 'not Q*-irrelevant'}; the agent acts greedily "
                f"on each class's mean Q*, ties broken against it (docs/abstraction-distance.md)")


@lru_cache(maxsize=None)
def _horizon(m: int, n: int, sensor: str, beyond: int) -> tuple[list[dict], dict]:
    """The verdicts at ``t_max = 2n, 2n + 1, ...`` up to the first that breaks (or ``2n + beyond``) and the break.
    Exact and deterministic, so computed once per process: every report built in it shares them."""
    from hsa_theory.horizon import first_breaks, sweep_horizon
    rows: list[dict] = []
    for t in range(2 * n, 2 * n + beyond + 1):
        rows += sweep_horizon([m], [n], [t], sensors=[sensor], method="symmetry")
        if not rows[-1]["q_star_irrelevant"]:
            break
    return rows, first_breaks(rows)[0]


@source
def horizon(ctx: Context, m: int, n: int, sensor: str = "full", beyond: int = 6) -> Ours:
    """Whether the theorem's verdict holds at the paper's ``t_max = 2n`` and breaks at a longer horizon (beyond the
    paper), deciding ``t_max = 2n, 2n + 1, ...`` up to ``2n + beyond`` until the first that breaks it."""
    rows, b = _horizon(m, n, sensor, beyond)
    ok = rows[0]["q_star_irrelevant"] and b["first_break"] is not None
    cmd = f"hsa verify --m {m} --n {n} --tmax 1-{2 * n + beyond}" + (f" --sensor {sensor}" if sensor != "full" else "")
    if b["first_break"] is None:
        text = f"Q*-irrelevant at every t_max = {2 * n}..{rows[-1]['tmax']}"
        note = "no break within the horizons checked"
    else:
        ce = b["counterexample"]
        s1, s2 = ce["states"]
        text = (f"Q*-irrelevant at t_max = {2 * n}..{b['holds_up_to']}, not at t_max = {b['first_break']} "
                f"({rows[-1]['observation_classes']:,} classes, {rows[-1]['violating_share']:.2%} of decision states in "
                f"violating classes)" if b["holds_up_to"] is not None else f"not Q*-irrelevant at t_max = {2 * n}")
        note = (f"smallest counterexample at t_max = {b['first_break']}: two states alike to the sensor at t = {s1['t']}, "
                f"level {s1['level']}, hand {'full' if s1['holding'] else 'empty'}, with Q* {ce['q_star_at_action'][0]} "
                f"vs {ce['q_star_at_action'][1]} (V* {s1['v_star']} vs {s2['v_star']}), with {b['pegs_left'][0]} vs "
                f"{b['pegs_left'][1]} pegs left to grasp, which the focus does not show (docs/theory.md)")
    return Ours(ok, text, cmd, [f"tool: hsa_theory.horizon.sweep_horizon([{m}], [{n}], tmax = {2 * n}..)"], note)
