"""Bottles on coasters: what the 2-hour budget buys on this machine, and what the paper's protocol would cost (issue 13).

Every finished no-clutter realization of the kept runs and of the trials (each subfolder of TRIALS, as
:mod:`investigations.bottles_trials` reads them) is put on one clock: the wall-clock hours at the end of each episode,
from the records' own seconds (play per episode, training per round) scaled so that the last episode ends at the
run's recorded wall time (that scaling spreads checkpoint writing evenly). Against those hours: bottles placed per
episode under the training policy, in windows of ``--window`` episodes, with the budget (``--budget``, 2 h) and the
issue's target (1.6 placed) drawn. The table gives per realization its network width, episodes, networks fitted at
once, precision (the bfloat16 runs ran on a CPU with bfloat16 hardware, not this one: their hours are another
machine's, triangles in the figure), wall hours and mean load, the greedy-phase grasped / placed, and the
fresh-scene test of a ``bottles_cross.json`` beside it (placed without clutter).

The paper's protocol is priced from the same records: its minibatches (one epoch of each of the 8 networks' lists
per round, every list growing by ``tmax / 2`` experiences per episode up to the paper's 50,000, i.e. the stages split
evenly between grasp and place) times the seconds per minibatch that the kept runs (the paper's width, float32)
measured, as core-hours of training; on both cores at best half of that.

Run: ``python -m investigations.bottles_budget RUNS TRIALS [--out DIR] [--budget 2] [--window 2500] [--variant V]``
with RUNS the kept runs (``paper_figs/data/bottles``) and TRIALS e.g. ``paper_figs/data/bottles_trials``. Writes
``bottles_budget.png/.pdf/.md/.json`` into ``--out`` (default ``investigations/out/``).
"""
from __future__ import annotations

import sys
from pathlib import Path

from analysis.figures import save
from analysis.results import markdown_table, write_json, write_text
from analysis.scripts import exit_code, parser
from analysis.studies.bottles_budget import TARGET, paper_price, row, runs
from analysis.studies.bottles_trials import KEPT
from investigations import OUT


def make(kept: Path, folder: Path, out: Path, budget: float = 2.0, window: int = 2_500, variant: str = KEPT) -> dict:
    if budget <= 0 or window < 1:
        raise ValueError(f"--budget must be > 0 hours and --window >= 1 episode, got {budget} and {window}")
    found = runs(kept, folder, variant)
    rows, curves = [], []
    for name, f, r in found:
        got, w = row(name, f, r, budget, window)
        rows.append(got)
        curves.append((f"{name} r{got['realization']:04d}" + ("" if got["precision"] == "float32" else
                                                                 f" ({got['precision']}, another CPU)"), w))
    price = paper_price([r for n, _, r in found if n == "preset"])
    ended = [r for r in rows if r["greedy_placed"] is not None]
    here = [r for r in ended if r["wall_h"] <= budget and r["precision"] == "float32"]
    say = lambda r: f"{r['greedy_placed']:.2f} ({r['run']} r{r['realization']:04d}, {r['wall_h']:.2f} h)"
    verdict = (f"Within {budget:g} h (float32, this machine): best greedy placed "
               + (say(max(here, key=lambda r: r["greedy_placed"])) if here else "none")
               + f"; target {TARGET}. Best of all: "
               + (say(max(ended, key=lambda r: r["greedy_placed"])) if ended else "none")
               + f". The paper's protocol here: {price['minibatches']:,} minibatches x "
               f"{price['seconds_per_minibatch'] * 1e3:.0f} ms = {price['train_core_hours']:.1f} core-hours of training, "
               f"at best {price['train_hours_both_cores']:.1f} h on both cores (the paper: 8.12 h on a GTX 1080).")
    fmt = lambda v, f: "-" if v is None else format(v, f)
    table = [{"run": r["run"], "realization": f"r{r['realization']:04d}", "width": f"{r['width']:g}",
              "precision": r["precision"], "episodes": f"{r['episodes']:,}", "fit threads": r["fit_threads"],
              "wall h": f"{r['wall_h']:.2f}",
              "load": fmt(r["load"], ".2f"), f"placed by {budget:g} h (training policy)": fmt(r["placed_by_budget"], ".2f"),
              "greedy grasped / placed": f"{fmt(r['greedy_grasped'], '.2f')} / {fmt(r['greedy_placed'], '.2f')}",
              "fresh scenes placed": fmt(r["fresh_placed"], ".2f")} for r in rows]
    md = [f"# Bottles on coasters: what {budget:g} hours buy on this machine", "",
          f"Per finished no-clutter realization: placed per episode under the training policy in the last "
          f"{window:,}-episode window that ended within {budget:g} h, the greedy phase, and the fresh-scene test "
          "(`bottles_cross.json`). `python -m investigations.bottles_budget`.", "",
          markdown_table(table, list(table[0])), "", verdict, ""]
    _figure(curves, rows, out, budget, price)
    write_text(Path(out) / "bottles_budget.md", "\n".join(md))
    write_json(Path(out) / "bottles_budget.json", {"budget_h": budget, "window": window, "target": TARGET,
                                                   "rows": rows, "paper_protocol": price, "verdict": verdict})
    print("\n".join(md))
    return {"rows": rows, "paper_protocol": price, "verdict": verdict}


def _figure(curves: list, rows: list[dict], out: Path, budget: float, price: dict) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.8))
    cmap = plt.get_cmap("tab20")
    for i, (label, w) in enumerate(curves):
        a.plot(w["hours"], w["placed"], lw=1.2, color=cmap(i % 20), label=label, ls="--" if "another CPU" in label else "-")
    for r in rows:
        if r["greedy_placed"] is not None:
            b.scatter(r["wall_h"], r["greedy_placed"], s=18 + 48 * r["width"], alpha=0.7,
                      color="tab:red" if r["run"] == "preset" else "tab:blue",
                      marker="o" if r["precision"] == "float32" else "^")
            b.annotate(r["run"], (r["wall_h"], r["greedy_placed"]), fontsize=6, xytext=(3, 2), textcoords="offset points")
    for ax in (a, b):
        ax.axvline(budget, color="0.3", ls="--", lw=1, label=f"budget {budget:g} h")
        ax.axhline(TARGET, color="tab:green", ls=":", lw=1.2, label=f"target {TARGET} placed (greedy)")
        ax.set(xlabel="wall-clock hours (this machine)", ylim=(0, 2))
    a.set(ylabel="placed per episode (training policy)", title="placed per window against wall time")
    b.set(ylabel="greedy placed per episode (last phase)",
          title=f"where each run ended (paper's protocol here: ~{price['train_hours_both_cores']:.0f} h on 2 cores)")
    a.legend(fontsize=6, ncol=2, frameon=False, loc="upper left")
    fig.suptitle("bottles on coasters: what the wall-time budget buys", fontsize=10)
    fig.tight_layout()
    save(fig, out, "bottles_budget")
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = parser("investigations.bottles_budget", __doc__)
    p.add_argument("runs", type=Path, help="results folder with the kept standard-bottles-cpu runs")
    p.add_argument("trials", type=Path, help="folder with one subfolder (a results folder) per trial")
    p.add_argument("--out", type=Path, default=OUT, help="where to write the figure and table (default: investigations/out/)")
    p.add_argument("--budget", type=float, default=2.0, help="wall-clock hours per realization (default 2)")
    p.add_argument("--window", type=int, default=2_500, help="episodes per window (default 2500)")
    p.add_argument("--variant", default=KEPT, help=f"variant folder compared (default {KEPT})")
    a = p.parse_args(argv)
    return exit_code(p.prog, lambda: make(a.runs, a.trials, a.out, a.budget, a.window, a.variant))


if __name__ == "__main__":
    sys.exit(main())
