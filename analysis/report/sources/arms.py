"""The report's sources for the learning arms (``paper_figs/data/arms``, :mod:`analysis.studies.learning_arms`):
whether an arm met its domain's target within the wall-time budget of this 2-core CPU, beside the paper's numbers
the targets come from."""
from __future__ import annotations

from pathlib import Path

from analysis.realizations import plus_minus

from ..context import Context, Missing, Ours, _files, source


def _arm(ctx: Context, domain: str, arm: str) -> dict:
    from analysis.studies import learning_arms as study
    folder = ctx.runs("arms") / domain / arm
    cmd = f"python -m investigations.learning_arms {ctx.rel(ctx.runs('arms'))}"
    if not folder.is_dir():
        raise Missing(f"no records of the {arm} arm in {ctx.rel(folder.parent)}/ yet", cmd)
    a = ctx.memo(("arm", domain, arm), lambda: study.arm(domain, arm, folder))
    return {**a, "command": cmd,
            "files": _files(ctx, sorted(p for p in (folder / a["variant"]).iterdir() if p.is_dir()))}


@source
def arm_target(ctx: Context, domain: str, arm: str) -> Ours:
    """Whether every realization of ``arm`` met its domain's greedy target within the budget
    (:func:`analysis.studies.learning_arms.arm`); 6-DoF: on its held-out test."""
    a = _arm(ctx, domain, arm)
    if a["met"] is None:
        raise Missing(f"the {arm} arm has no held-out evaluation (sixdof_eval.json) yet",
                      f"python -m paper_figs.sixdof_table evaluate RUNS   # RUNS: the {arm} arm's weights")
    n = len(a["realizations"])
    minutes = a["budget_h"] < 1
    hours = " / ".join(f"{h * 60:.1f}" if minutes else f"{h:.2f}" for h in a["wall_h"]) + (" min" if minutes else " h")
    each = lambda v: "" if len(v) < 2 else f" ({' / '.join(f'{x:.2f}' for x in v)})"
    if a["held_out"] is not None:
        got = f"held-out task rate {plus_minus(a['held_out']['task'], '.3f')}"
    else:
        got = ", ".join(f"{m} {plus_minus(a['greedy'][m])}{each(a['greedy'][m]['per_realization'])}" for m in a["target"])
    why = "" if a["met"] else f" ({', '.join(a['short'])})"
    budget = f"{a['budget_h'] * 60:g} min"
    return Ours(bool(a["met"]), f"{'yes' if a['met'] else 'no'}{why}: {got} in {hours}, {n} realization{'s' * (n > 1)}",
                a["command"], a["files"], f"the {arm} arm; every realization must reach the target within {budget} "
                f"of wall time on this 2-core CPU, one core each")


@source
def arm_cross(ctx: Context, arm: str) -> Ours:
    """Bottles placed per episode in clutter by the final networks of ``arm`` (trained without clutter), on 500
    fresh scenes per realization (its ``bottles_cross.json``)."""
    a = _arm(ctx, "bottles", arm)
    c = a["cross"]
    if c is None:
        raise Missing(f"the {arm} arm has no clutter cross-test (bottles_cross.json) yet",
                      f"python -m investigations.bottles_cross RUNS   # RUNS: the {arm} arm's weights")
    return Ours(c["placed"]["mean"], plus_minus(c["placed"]), a["command"], a["files"] + [ctx.rel(Path(c["file"]))],
                f"the {arm} arm, {len(c['per_realization'])} realization{'s' * (len(c['per_realization']) > 1)}, greedy in clutter "
                f"on fresh scenes")
