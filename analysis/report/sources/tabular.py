"""The report's sources of numbers from the tabular learning records (``paper_figs/data/tabular``)."""
from __future__ import annotations

from ..context import Context, Missing, Ours, _files, fmt, source


def _tabular(ctx: Context, variant: str):
    from analysis.curves import finished_realizations, load_episodes
    runs = ctx.runs("tabular")
    try:
        done = finished_realizations(runs, variant)
    except FileNotFoundError:
        raise Missing(f"no records of {variant} in {ctx.rel(runs)}/ yet",
                      f"hsa train tabular ... --out {ctx.rel(runs)}") from None
    wide = ctx.memo(("tabular", str(runs), variant), lambda: load_episodes(runs, variant))
    return runs, done, wide


def _tab_cmd(ctx: Context) -> str:
    r = ctx.rel(ctx.runs("tabular"))
    return f"python -m paper_figs.tabular_faulty {r} && python -m paper_figs.tabular_variants {r}"


def _tab_final(wide):
    from analysis.curves import final_performance
    return final_performance(wide, min(1000, max(1, len(wide) // 10)))


@source
def tabular_final(ctx: Context, variant: str) -> Ours:
    runs, done, wide = _tabular(ctx, variant)
    f = _tab_final(wide)
    return Ours(f["mean"], f"{f['mean']:.3f} (95% CI {f['ci'][0]:.3f}-{f['ci'][1]:.3f})", _tab_cmd(ctx), _files(ctx, done),
                f"last {f['episodes']:,} episodes of {f['realizations']} realizations")


@source
def tabular_below(ctx: Context, low: str, high: str) -> Ours:
    (_, d1, w1), (_, d2, w2) = _tabular(ctx, low), _tabular(ctx, high)
    a, b = _tab_final(w1), _tab_final(w2)
    ok = a["ci"][1] < b["ci"][0]
    return Ours(ok, f"{'yes' if ok else 'no'}: {low} {a['mean']:.3f} ({a['ci'][0]:.3f}-{a['ci'][1]:.3f}) vs {high} "
                    f"{b['mean']:.3f} ({b['ci'][0]:.3f}-{b['ci'][1]:.3f})",
                _tab_cmd(ctx), _files(ctx, d1 + d2), "final pegs placed, 95% bootstrap CIs")


@source
def tabular_faster(ctx: Context, fast: list[str], slow: str, level: float) -> Ours:
    import numpy as np

    from analysis.curves import episode_stats
    from analysis.tabular import optimum as exact_optimum
    files, reach = [], {}
    for v in [*fast, slow]:
        runs, done, wide = _tabular(ctx, v)
        files += _files(ctx, done)
        mean = episode_stats(wide)["mean"].to_numpy()
        target = level * exact_optimum(runs, v)
        hit = np.flatnonzero(mean >= target)
        reach[v] = int(hit[0]) + 1 if hit.size else None
    s = reach[slow]
    ok = all(reach[f] is not None and (s is None or reach[f] < s) for f in fast)
    text = ", ".join(f"{v} {'never' if e is None else f'{e:,}'}" for v, e in reach.items())
    return Ours(ok, f"{'yes' if ok else 'no'}: {text} episodes", _tab_cmd(ctx), files,
                f"first episode whose mean across realizations reaches {level:.0%} of the exact optimum")


@source
def tabular_realizations(ctx: Context, variants: list[str]) -> Ours:
    v, files = [], []
    for x in variants:
        _, done, _ = _tabular(ctx, x)
        v.append(len(done))
        files += _files(ctx, done, ("config.json",))
    return Ours(v, fmt(v), _tab_cmd(ctx), files, f"finished realizations of {', '.join(variants)}")


@source
def tabular_hours(ctx: Context, variant: str) -> Ours:
    import numpy as np
    _, done, _ = _tabular(ctx, variant)
    from analysis.runner import read_record
    secs = []
    for d in done:
        s = read_record(d).get("wall_seconds")
        if not isinstance(s, (int, float)) or isinstance(s, bool):
            raise ValueError(f"{d / 'config.json'} is damaged (wall_seconds is not a number)")
        secs.append(s)
    h = float(np.mean(secs)) / 3600
    return Ours(h, f"{h:.4f} h ({np.mean(secs):.1f} s)", _tab_cmd(ctx), _files(ctx, done, ("config.json",)),
                f"mean over {len(done)} realizations on this machine")
