"""The report's sources of numbers from the upright-pegs records (``paper_figs/data/upright`` and the studies'
folders beside it), with the studies of :mod:`analysis.studies` that read them."""
from __future__ import annotations

import json
from pathlib import Path

from ..context import Context, Missing, Ours, _files, fmt, source


def upright_records(ctx: Context, variant: str):
    """``(row of analysis.upright.curve, wide returns, finished folders)`` or :class:`Missing`."""
    from analysis.curves import finished_realizations, load_episodes
    from analysis.upright import curve
    runs = ctx.runs("upright")

    def load():
        try:
            done = finished_realizations(runs, variant)
        except FileNotFoundError:
            return None
        return curve(runs, variant, 1000)[1], load_episodes(runs, variant, column="return"), done
    got = ctx.memo(("upright", str(runs), variant), load)
    if got is None:
        raise Missing(f"no finished realization of {variant} in {ctx.rel(runs)}/ yet",
                      f"hsa train upright ... --out {ctx.rel(runs)}")
    return got


def _up_cmd(ctx: Context, module: str) -> str:
    return f"python -m {module} {ctx.rel(ctx.runs('upright'))}"


PROTOCOL_FOLDER = "upright_protocol"
"""The data folder of the z-d large protocol trials (``investigations.upright_large_protocol``), one subfolder per trial."""
STAGES_FILE = "greedy_stages.json"
"""Where a sessions folder keeps its greedy stage-by-stage records (``investigations.upright_large_stages evaluate``)."""


@source
def upright_final(ctx: Context, variant: str, stat: str, sessions: str | None = None) -> Ours:
    """``sessions``: a records folder (under the data folder) with more realizations of ``variant`` in another
    protocol (e.g. float32 where the kept runs are bfloat16); the note then adds
    :func:`analysis.studies.upright_large_sessions.summarise`'s count of failed realizations over both folders."""
    row, _, done = upright_records(ctx, variant)
    more = _more_sessions(ctx, variant, sessions) if sessions is not None else None
    f = row["final"]
    if stat == "mean":
        v, note = f["mean"], f"last {f['episodes']:,} episodes, mean of {f['realizations']} realizations (95% CI " \
                             f"{f['ci'][0]:.3f}-{f['ci'][1]:.3f})"
    elif stat == "pooled_std":
        v, note = row["pooled_std"], f"std over the last {f['episodes']:,} episodes of {f['realizations']} realizations " \
                                     f"pooled; across realizations {f['std']:.3f}"
    else:
        raise ValueError(f"upright_final: stat must be mean or pooled_std, got {stat!r}")
    command, files = _up_cmd(ctx, "paper_figs.upright_zd_table"), _files(ctx, done)
    if more is not None:
        note += f"; {more['note']}"
        if more["done"]:
            command += f"; {more['command']}"
            files += _files(ctx, more["done"])
    return Ours(v, f"{v:.3f}", command, files, note)


def _more_sessions(ctx: Context, variant: str, sessions: str) -> dict:
    """The realizations of ``variant`` in the data folder ``sessions`` pooled with the kept ones (issue 16 item 1)."""
    from analysis.curves import finished_realizations
    from analysis.studies.upright_large_sessions import summarise
    folder = ctx.runs(sessions)
    try:
        done = finished_realizations(folder, variant)
    except FileNotFoundError:
        done = []
    if not done:
        return {"done": [], "note": f"more realizations (issue 16) are not in {ctx.rel(folder)}/ yet"}
    folders = [ctx.runs("upright"), folder]
    preset = variant.rsplit("-", 1)[1]

    res = ctx.memo(("large_sessions", str(folder), variant), lambda: summarise(folders, preset)[1])
    out = {"done": done, "note": f"with {ctx.rel(folder)}/ (upright_large_sessions): {res['verdict']}",
           "command": f"python -m investigations.upright_large_sessions {' '.join(ctx.rel(f) for f in folders)}"}
    stages = folder / STAGES_FILE
    if stages.exists():   # greedy episodes stage by stage (investigations.upright_large_stages)
        from analysis.studies.upright_large_stages import summarise as stage_summary
        got = ctx.memo(("large_stages", str(stages)), lambda: stage_summary(stages))
        out["note"] += f" Stage by stage ({ctx.rel(stages)}, upright_large_stages): {got['verdict']}"
        out["command"] += f"; python -m investigations.upright_large_stages table {ctx.rel(stages)}"
    trials = ctx.runs(PROTOCOL_FOLDER)
    if trials.is_dir():   # short trials of ideal and large under one changed protocol field
        from analysis.studies.upright_large_protocol import compare
        from analysis.studies.upright_large_stages import LOWER
        try:
            got = ctx.memo(("large_protocol", str(trials)), lambda: compare(trials, folders, preset, threshold=LOWER)[1])
        except FileNotFoundError:
            return out
        out["note"] += f" Protocol trials ({ctx.rel(trials)}/, upright_large_protocol, stall line {LOWER:g}): {got['verdict']}"
        out["command"] += (f"; python -m investigations.upright_large_protocol {ctx.rel(trials)} "
                           f"{' '.join(ctx.rel(f) for f in folders)} --threshold {LOWER:g}")
    return out


@source
def upright_hours(ctx: Context, variant: str) -> Ours:
    from analysis.realizations import summary
    from analysis.upright import threads_text
    row, _, done = upright_records(ctx, variant)
    s = summary(done[0])
    return Ours(row["hours_mean"], f"{row['hours_mean']:.2f} h", _up_cmd(ctx, "paper_figs.extra.upright_runs"), _files(ctx, done),
                f"{row['realizations']} realizations of {row['episodes']:,} episodes ({variant}) on {s.get('device')} with "
                f"{threads_text(s)} each, std {row['hours_std']:.2f} h")


@source
def upright_slower(ctx: Context, slow: str, fast: str, factor: float) -> Ours:
    (a, _, d1), (b, _, d2) = upright_records(ctx, slow), upright_records(ctx, fast)
    ratio = a["hours_mean"] / b["hours_mean"]
    ok = ratio > factor
    return Ours(ok, f"{'yes' if ok else 'no'}: {a['hours_mean']:.2f} h / {b['hours_mean']:.2f} h = {ratio:.2f}",
                _up_cmd(ctx, "paper_figs.extra.upright_runs"), _files(ctx, d1 + d2),
                f"{slow} over {fast} per realization; the statement asks for a ratio above {factor:g}")


@source
def upright_realizations(ctx: Context, variants: list[str]) -> Ours:
    v, files = [], []
    for x in variants:
        _, _, done = upright_records(ctx, x)
        v.append(len(done))
        files += _files(ctx, done, ("config.json",))
    return Ours(v, fmt(v), _up_cmd(ctx, "paper_figs.extra.upright_runs"), files,
                "finished realizations per configuration (the cpu budget: 2 cores)")


def _mean(wide, rows: slice) -> float:
    return float(wide.iloc[rows].to_numpy(dtype="float64").mean())


@source
def upright_early(ctx: Context, first: str, others: list[str], fraction: float) -> Ours:
    got = {v: upright_records(ctx, v) for v in [first, *others]}
    means, files = {}, []
    for v, (row, wide, done) in got.items():
        means[v] = _mean(wide, slice(0, int(round(fraction * len(wide)))))
        files += _files(ctx, done)
    n = int(round(fraction * len(got[first][1])))
    ok = all(means[first] > means[o] for o in others)
    return Ours(ok, f"{'yes' if ok else 'no'}: " + ", ".join(f"{v} {m:.3f}" for v, m in means.items()),
                _up_cmd(ctx, "paper_figs.upright_levels"), files, f"mean return over episodes 0-{n - 1:,}")


@source
def upright_eps_higher(ctx: Context, higher: list[str], than: str, last: int) -> Ours:
    means, files = {}, []
    for v in [*higher, than]:
        row, wide, done = upright_records(ctx, v)
        g = row["greedy_from"]
        means[v] = _mean(wide, slice(max(0, g - last), g))
        files += _files(ctx, done)
    ok = all(means[h] > means[than] for h in higher)
    return Ours(ok, f"{'yes' if ok else 'no'}: " + ", ".join(f"{v} {m:.3f}" for v, m in means.items()),
                _up_cmd(ctx, "paper_figs.upright_levels"), files, f"mean return over the {last:,} episodes before greedy_from")


def greedy_return(row, wide) -> float:
    return _mean(wide, slice(row["greedy_from"], len(wide)))


@source
def upright_greedy_similar(ctx: Context, variants: list[str], tol: float, equal_steps: str | None = None,
                           control: str | None = None) -> Ours:
    """``equal_steps``: the records folder (under the data folder) of the L = 3 runs at L = 1's gradient budget,
    ``control`` that of L = 3 at its own budget in their precision; when they hold finished runs, the note adds
    :func:`analysis.studies.upright_equal_steps.compare`'s verdict."""
    means, files = {}, []
    for v in variants:
        row, wide, done = upright_records(ctx, v)
        means[v] = greedy_return(row, wide)
        files += _files(ctx, done)
    spread = max(means.values()) - min(means.values())
    ok = spread <= tol
    note = f"greedy-phase (epsilon = 0) mean return, the statement read as a spread of at most {tol:g}"
    command = _up_cmd(ctx, "paper_figs.upright_levels")
    if equal_steps is not None:
        from analysis.curves import finished_realizations
        from analysis.studies.upright_equal_steps import compare
        steps = ctx.runs(equal_steps)
        ctl = ctx.runs(control) if control is not None and ctx.runs(control).is_dir() else None
        try:
            got, res = ctx.memo(("equal_steps", str(steps)), lambda: compare(ctx.runs("upright"), steps, control=ctl))
        except FileNotFoundError:
            note += f"; the equal-steps runs (issue 16) are not in {ctx.rel(steps)}/ yet"
        else:
            note += f"; equal gradient steps (upright_equal_steps): {res['verdict']}"
            files += _files(ctx, finished_realizations(steps, res["configurations"]["L3-10"]["variant"]))
            command += (f"; python -m investigations.upright_equal_steps {ctx.rel(ctx.runs('upright'))} {ctx.rel(steps)}"
                        + (f" --control {ctx.rel(ctl)}" if ctl is not None else ""))
            if ctl is not None:
                files += _files(ctx, finished_realizations(ctl, got["control"]["variant"]))
    return Ours(ok, f"{'yes' if ok else 'no'}: " + ", ".join(f"{v} {m:.3f}" for v, m in means.items())
                + f" (spread {spread:.3f})", command, files, note)


@source
def upright_worse(ctx: Context, worse: list[str], than: str, margin: float) -> Ours:
    means, files = {}, []
    for v in [*worse, than]:
        row, _, done = upright_records(ctx, v)
        means[v] = row["final"]["mean"]
        files += _files(ctx, done)
    ok = all(means[w] <= means[than] - margin for w in worse)
    return Ours(ok, f"{'yes' if ok else 'no'}: " + ", ".join(f"{v} {m:.3f}" for v, m in means.items()),
                _up_cmd(ctx, "paper_figs.upright_zd_table"), files, f"last 1,000 episodes; 'much worse' read as at least {margin:g} below")


@source
def upright_similar(ctx: Context, a: str, b: str, tol: float, causes: str | None = None) -> Ours:
    """``causes``: the records folder (under the data folder) of the short lookahead runs that each change one
    protocol field; when it holds finished runs, the note adds :func:`analysis.studies.upright_lookahead_causes.compare`'s
    verdict."""
    (ra, _, d1), (rb, _, d2) = upright_records(ctx, a), upright_records(ctx, b)
    x, y = ra["final"]["mean"], rb["final"]["mean"]
    ok = abs(x - y) <= tol
    note, files, command = f"last 1,000 episodes; 'similarly' read as within {tol:g}", _files(ctx, d1 + d2), \
        _up_cmd(ctx, "paper_figs.upright_lookahead")
    if causes is not None:
        from analysis.studies.upright_lookahead_causes import compare
        from analysis.curves import finished_realizations
        folder = ctx.runs(causes)
        try:
            got, res = ctx.memo(("lookahead_causes", str(folder)), lambda: compare(ctx.runs("upright"), folder))
        except FileNotFoundError:
            note += f"; the candidate-cause runs (issue 16) are not in {ctx.rel(folder)}/ yet"
        else:
            note += f"; candidate causes (upright_lookahead_causes): {res['verdict']}"
            command += f"; python -m investigations.upright_lookahead_causes {ctx.rel(ctx.runs('upright'))} {ctx.rel(folder)}"
            for k, g in got.items():
                if k not in ("standard", "lookahead"):
                    files += _files(ctx, finished_realizations(Path(g["folder"]), g["variant"]))
    return Ours(ok, f"{'yes' if ok else 'no'}: {a} {x:.3f}, {b} {y:.3f}", command, files, note)
