"""The report's sources for what this project cannot reproduce: the 6-DoF pick-place records
(``paper_figs/data/sixdof``) beside the paper's UR5 numbers, the robot's experiments and what we lack."""
from __future__ import annotations

from ..context import Context, Missing, NotHere, Ours, _files, source


def _sixdof(ctx: Context) -> dict:
    from analysis.sixdof import configurations
    runs = ctx.runs("sixdof")
    return ctx.memo(("sixdof", str(runs)), lambda: {c["configuration"]: c for c in configurations(runs, "cpu")}
                    if runs.is_dir() else {})


@source
def sixdof_hours(ctx: Context) -> Ours:
    import numpy as np

    from analysis.realizations import finished
    runs = ctx.runs("sixdof")
    done = {t: finished(c) for t, c in _sixdof(ctx).items()}
    walls = [r["wall_s"] for rs in done.values() for r in rs if r["wall_s"] is not None]
    cmd = f"python -m paper_figs.sixdof_table table {ctx.rel(runs)}"
    if not walls:
        raise Missing(f"no finished 6-DoF realization in {ctx.rel(runs)}/ yet", "hsa train sixdof --preset cpu "
                      f"--task blocks|mugs|bottles ... (records copied to {ctx.rel(runs)})")
    cfgs = _sixdof(ctx)
    folders = [runs / cfgs[t]["variant"] / r["run"] for t, rs in done.items() for r in rs]
    h = float(np.mean(walls)) / 3600
    per = ", ".join(f"{t} {len(rs)}" for t, rs in done.items() if rs)
    return Ours(h, f"{h:.2f} h", cmd, _files(ctx, folders),
                f"{len(walls)} cpu-preset realization(s) ({per}) of 20,000 episodes, against the earlier system's "
                f"400,000-500,000; 2 CPU cores, one torch thread each")


@source
def sixdof_success(ctx: Context, measure: str, products: list | None = None) -> Ours:
    """Our simulated counterpart of a UR5 number (``paper_figs.sixdof_table``: greedy, held-out objects, one grasp
    and at most one place per episode), per task; without evaluation records, the robot row alone."""
    from analysis.sixdof import TASKS, rates, read_eval, records_of
    path = ctx.runs("sixdof") / "sixdof_eval.json"
    if not path.exists():
        return robot(ctx, products)
    recs, cfgs = read_eval(path), _sixdof(ctx)
    per = {t: rates(records_of(recs, cfgs[t], "held-out objects") if t in cfgs else []) for t in TASKS}
    vals = [per[t][measure]["mean"] if isinstance(per[t][measure], dict) else per[t][measure] for t in TASKS]
    text = " / ".join("-" if v is None else f"{v:.2f}" if isinstance(v, float) else str(v) for v in vals)
    n = ", ".join(f"{t} {per[t]['realizations']}" for t in TASKS)
    return Ours(vals, text, f"python -m paper_figs.sixdof_table table {ctx.rel(ctx.runs('sixdof'))} --eval "
                f"{ctx.rel(path)}", [ctx.rel(path)],
                f"simulated: greedy play on held-out objects by the UR5 rules, blocks / mugs / bottles; realizations {n}")


@source
def absent(ctx: Context, what: str) -> Ours:
    raise NotHere(f"this project lacks {what}")


@source
def robot(ctx: Context, products: list | None = None) -> Ours:
    parts = []
    for label, a, i, b, j in products or []:
        x = _as_list(ctx.claims[a]["paper"])[i] * _as_list(ctx.claims[b]["paper"])[j]
        parts.append(f"{label} {x:.3g}")
    tail = f" (the paper's own numbers multiply out to: {', '.join(parts)})" if parts else ""
    raise NotHere(f"a physical-robot experiment{tail}")


def _as_list(v) -> list:
    return list(v) if isinstance(v, (list, tuple)) else [v]
