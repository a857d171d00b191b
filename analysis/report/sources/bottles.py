"""The report's sources of numbers from the bottles-on-coasters records (``paper_figs/data/bottles``), with the
budget study of :mod:`analysis.studies.bottles_budget`."""
from __future__ import annotations

from ..context import Context, Missing, Ours, _files, fmt, source
from .upright import greedy_return, upright_records


def _bottles(ctx: Context) -> dict:
    from analysis.realizations import configurations
    runs = ctx.runs("bottles")
    return ctx.memo(("bottles", str(runs)), lambda: {c["configuration"]: c for c in configurations(runs, "cpu")})


def _bot_cfg(ctx: Context, name: str):
    from analysis.realizations import finished, status
    runs = ctx.runs("bottles")
    cfg = _bottles(ctx)[name]
    done = finished(cfg)
    if not done:
        why = (f"runs in progress ({status(cfg)})" if cfg["runs"] else
               f"no records in {ctx.rel(runs)}/ yet (runs in progress; copied there when finished)")
        raise Missing(f"{name}: {why}", f"hsa train bottles --preset cpu ... --out {ctx.rel(runs)}")
    folders = [runs / cfg["variant"] / r["run"] for r in done]
    return cfg, done, _files(ctx, folders)


def _bot_cmd(ctx: Context, script: str = "bottles_table") -> str:
    return f"python -m paper_figs.{script} {ctx.rel(ctx.runs('bottles'))}"


def _greedy_mean(done: list[dict], metric: str) -> float:
    import numpy as np
    return float(np.mean([r["greedy"][metric] for r in done]))


@source
def bottles_hours(ctx: Context, configuration: str) -> Ours:
    import numpy as np
    _, done, files = _bot_cfg(ctx, configuration)
    h = float(np.mean([r["wall_s"] for r in done])) / 3600
    return Ours(h, f"{h:.2f} h", _bot_cmd(ctx), files, f"{len(done)} realizations ({configuration}), 2 CPU cores")


@source
def bottles_paper_price(ctx: Context) -> Ours:
    from analysis.studies.bottles_budget import paper_price
    cfg, done, files = _bot_cfg(ctx, "no clutter")
    cmd = (f"python -m investigations.bottles_budget {ctx.rel(ctx.runs('bottles'))} "
           f"{ctx.rel(ctx.runs('bottles').parent / 'bottles_trials')}")
    try:
        p = paper_price([ctx.runs("bottles") / cfg["variant"] / r["run"] for r in done])
    except FileNotFoundError as e:
        raise Missing(f"the kept bottles runs lack their round records ({e})", cmd) from None
    h = p["train_hours_both_cores"]
    return Ours(h, f"{h:.1f} h", cmd, files,
                f"an estimate: {p['minibatches']:,} minibatches x {p['seconds_per_minibatch'] * 1e3:.0f} ms measured by "
                f"{len(done)} kept realizations (one core each), halved for 2 cores; training only")


@source
def bottles_realizations(ctx: Context, configuration: str) -> Ours:
    _, done, files = _bot_cfg(ctx, configuration)
    return Ours(len(done), str(len(done)), _bot_cmd(ctx), files, f"finished realizations ({configuration})")


@source
def bottles_below_upright(ctx: Context, upright: str) -> Ours:
    _, done, files = _bot_cfg(ctx, "no clutter")
    row, wide, udone = upright_records(ctx, upright)
    b, u = _greedy_mean(done, "return"), greedy_return(row, wide)
    ok = b < u
    return Ours(ok, f"{'yes' if ok else 'no'}: bottles {b:.3f} vs upright {u:.3f}", _bot_cmd(ctx), files + _files(ctx, udone),
                "greedy-phase mean return")


@source
def bottles_clutter_lower(ctx: Context, margin: float) -> Ours:
    _, d1, f1 = _bot_cfg(ctx, "no clutter")
    _, d2, f2 = _bot_cfg(ctx, "clutter")
    a, b = _greedy_mean(d1, "return"), _greedy_mean(d2, "return")
    ok = b < a and a - b <= margin
    return Ours(ok, f"{'yes' if ok else 'no'}: no clutter {a:.3f}, clutter {b:.3f}", _bot_cmd(ctx, "bottles_curves"), f1 + f2,
                f"greedy-phase mean return; 'slightly' read as at most {margin:g} lower")


@source
def bottles_cross(ctx: Context, trained: str, tested: str) -> Ours:
    from analysis.bottles import cross_groups, read_cross
    path = ctx.runs("bottles") / "bottles_cross.json"
    cmd = f"python -m investigations.bottles_cross {ctx.rel(ctx.runs('bottles'))} --out {ctx.rel(ctx.runs('bottles'))}"
    if path.exists():
        g = cross_groups(read_cross(path)).get((trained, tested))
        if g is not None:
            p = g["placed"]
            return Ours(p["mean"], f"{p['mean']:.3f}", cmd, [ctx.rel(path)],
                        f"greedy play of {p['n']} realizations' final networks, {fmt(g['episodes'])} scenes each")
    if trained == tested:   # trained and tested in the same world: the greedy phase of its training runs
        _, done, files = _bot_cfg(ctx, trained)
        v = _greedy_mean(done, "placed")
        return Ours(v, f"{v:.3f}", _bot_cmd(ctx), files, f"greedy phase of the {trained} training runs ({len(done)} realizations)")
    raise Missing(f"no cross-test records ({ctx.rel(path)}) yet: the bottles runs are in progress", cmd)


@source
def bottles_topn(ctx: Context) -> Ours:
    path = ctx.runs("bottles") / "topn" / "bottles_topn.json"
    cmd = (f"python -m investigations.bottles_topn {ctx.rel(ctx.runs('bottles'))}/standard-bottles-cpu/r0000 "
           f"--out {ctx.rel(path.parent)}")
    if not path.exists():
        raise Missing(f"no top-n records ({ctx.rel(path)}) yet: the bottles runs are in progress", cmd)
    from analysis.bottles import read_topn
    res = read_topn(path)
    by = {(c["rank"], c["n"]): c["placed"]["mean"] for c in res["configurations"]}
    common = sorted({n for r, n in by if r == "p"} & {n for r, n in by if r == "q"})
    if not common:
        raise Missing(f"{ctx.rel(path)} does not hold both rankings", cmd)
    n = common[-1]
    p, q = by[("p", n)], by[("q", n)]
    return Ours(p > q, f"{'yes' if p > q else 'no'}: n = {n}: by p {p:.3f}, by Q {q:.3f} bottles placed", cmd, [ctx.rel(path)],
                f"{res['episodes']} greedy episodes per ranking with the reachability model")
