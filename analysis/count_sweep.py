"""State-space counts over a sweep of grids: tables and a log-scale figure.

For every ``(m, n, tmax)`` of the sweep, one row of :func:`hsa_theory.counts.counts` (the paper's
ground formula and abstract bound, the exact reachable ground states, the observations each
standard sensor produces) and, where ``learn`` episodes are asked for and ``tmax = 2n`` (the
learners' episodes), the table entries a standard-HSA Sarsa learner with the reduced sensor
actually holds after them: updated entries (ours) and inserted entries (the authors' semantics).

>>> rows = sweep([2, 4], [1, 2], method="closed", progress=False)
>>> [(r["m"], r["n"], r["reachable_observations_reduced"]) for r in rows]
[(2, 1, 120), (2, 2, 2304), (4, 1, 291), (4, 2, 10403)]
"""
from __future__ import annotations

import math
from pathlib import Path

from .results import markdown_table, prepare_results_dir, versions, write_figure, write_json, write_text

SERIES = {
    "paper_ground_states": ("paper's ground formula C(m^3+1,n) C(m^3,n) tmax", "k", "-"),
    "reachable_ground_states": ("reachable ground states (exact)", "k", "--"),
    "paper_abstract_bound": ("paper's abstract bound 2^33 log2(m) tmax", "tab:red", "-"),
    "reachable_observations_full": ("observations, full sensor", "tab:blue", "-"),
    "reachable_observations_faulty": ("observations, faulty sensor", "tab:purple", "-"),
    "reachable_observations_reduced": ("observations, reduced sensor", "tab:green", "-"),
    "entries_inserted": ("learner entries, authors' semantics (inserted)", "tab:orange", ":"),
    "entries_updated": ("learner entries, ours (updated)", "tab:brown", ":"),
}
"""Columns drawn in the figure: label, colour, line style."""
COLUMNS = ["m", "n", "tmax", "levels", *SERIES, "method"]
"""Table columns; timings stay out of the table (same sweep, same bytes) and go to ``config.json``."""


def sweep(ms: list[int], ns: list[int], tmaxes: list[int] | None = None, method: str = "auto",
          learn: int = 0, seed: int = 0, progress: bool = True) -> list[dict]:
    """One row per ``(m, n, tmax)``; ``tmaxes=None`` takes each grid's ``2 n``.

    Grids that cannot hold ``2 n`` objects are skipped (a sweep over ``n`` is rectangular only
    where it fits); every other refusal (memory, bad method) is raised.
    """
    from hsa_theory.counts import check, counts

    from .progress import bar
    grids = [(m, n, t) for m in ms for n in ns if 2 * n <= m**3 for t in (tmaxes or [2 * n])]
    if not grids:
        raise ValueError("no grid of the sweep holds its 2n pegs and disks; make m larger or n smaller")
    for g in grids:
        check(*g[:2], method, g[2])     # every refusal before any work
    rows = []
    for m, n, t in bar(grids, desc="counts", unit="grid", progress=progress):
        c = counts(m, n, method=method, tmax=t)
        row = {k: c.get(k) for k in COLUMNS if k in c}
        row.update(entries_inserted=None, entries_updated=None)
        if learn and c["tmax"] == 2 * n:
            row.update(learner_entries(m, n, learn, seed))
        rows.append(row)
    return rows


def learner_entries(m: int, n: int, episodes: int, seed: int = 0) -> dict:
    """Table entries of a standard-HSA Sarsa learner (reduced sensor) after ``episodes``."""
    from hsa_theory.learners import TabularConfig, TabularLearner
    log = TabularLearner(TabularConfig(m=m, n=n, episodes=episodes, sensor="reduced"), seed).run()
    return {"entries_inserted": int(log.entries_inserted[-1]), "entries_updated": int(log.entries_updated[-1])}


def _fmt(v) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    if isinstance(v, int) and abs(v) >= 10**7:
        from hsa_theory.counts import sci
        return sci(v, 3)
    return f"{v:,}" if isinstance(v, int) else str(v)


def figure(rows: list[dict]):
    """Log-scale counts against the grid side: one panel per ``n``, and per ``tmax`` when the
    sweep names ``tmax`` values (else every grid has its ``tmax = 2n``)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ns = sorted({r["n"] for r in rows})
    paper_t = all(r["tmax"] == 2 * r["n"] for r in rows)
    ts = [None] if paper_t else sorted({r["tmax"] for r in rows})
    fig, axes = plt.subplots(len(ts), len(ns), figsize=(3.6 * len(ns), 3.0 * len(ts)), squeeze=False, sharey=True)
    seen: dict = {}
    for i, t in enumerate(ts):
        for k, n in enumerate(ns):
            ax = axes[i][k]
            sel = sorted((r for r in rows if r["n"] == n and (t is None or r["tmax"] == t)), key=lambda r: r["m"])
            if not sel:
                ax.set_visible(False)
                continue
            for key, (label, colour, style) in SERIES.items():
                pts = [(r["m"], math.log10(r[key])) for r in sel if r.get(key)]   # exact for any size
                if pts:
                    x, y = zip(*pts)
                    seen[label], = ax.plot(x, y, style, color=colour, marker="o", ms=3, label=label)
            ax.set_xscale("log", base=2)
            ax.set_title(f"n = {n}, " + ("tmax = 2n" if t is None else f"tmax = {t}"), fontsize=10)
            ax.set_xlabel("grid side m")
            ax.grid(alpha=0.3)
        axes[i][0].set_ylabel("log10 count")
    fig.legend(list(seen.values()), list(seen), loc="upper center", ncol=2, fontsize=8,
               bbox_to_anchor=(0.5, 0.0))
    fig.suptitle("State-space size: the paper's formulas against exact counts (learner entries: state-actions)",
                 fontsize=10)
    fig.tight_layout()
    return fig


def write(rows: list[dict], out: Path, config: dict) -> dict[str, Path]:
    """Write ``counts.csv``, ``counts.md``, ``counts.png`` and ``config.json`` into ``out``, atomically."""
    import pandas as pd
    out = prepare_results_dir(Path(out))
    frame = pd.DataFrame(rows, columns=COLUMNS)
    paths = {"csv": write_text(out / "counts.csv", frame.to_csv(index=False))}
    shown = [c for c in COLUMNS if c != "method"
             and any(r.get(c) is not None for r in rows)]
    md = ("# State-space counts\n\nRegenerate: `" + config["command"] + "`. A dash: no closed form for "
          "that grid with `--method closed`, or no learner run.\n\n"
          + markdown_table(rows, shown, {c: _fmt for c in shown}) + "\n")
    paths["md"] = write_text(out / "counts.md", md)
    paths["png"] = write_figure(figure(rows), out / "counts.png")
    paths["config"] = write_json(out / "config.json", {**config, "versions": versions()})
    return paths


def summary(rows: list[dict]) -> str:
    """A short text table of the sweep, for the terminal."""
    cols = ["m", "n", "tmax", "paper_ground_states", "reachable_ground_states", "paper_abstract_bound",
            "reachable_observations_full", "reachable_observations_reduced", "reachable_observations_faulty"]
    if any(r.get("entries_updated") is not None for r in rows):
        cols += ["entries_inserted", "entries_updated"]
    head = ["m", "n", "tmax", "paper |S|", "reachable", "abstract bound", "obs full", "obs reduced", "obs faulty",
            "inserted", "updated"][:len(cols)]
    table = [head] + [[_fmt(r.get(c)) for c in cols] for r in rows]
    w = [max(len(str(x[i])) for x in table) for i in range(len(cols))]
    return "\n".join("  ".join(str(x[i]).rjust(w[i]) for i in range(len(cols))) for x in table)

