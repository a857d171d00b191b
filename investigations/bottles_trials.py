"""Bottles on coasters: trial changes of the cpu preset against the kept runs, over their first episodes (issue 13).

Each subfolder of TRIALS is a results folder of ``hsa train bottles`` (no clutter) whose protocol differs from the
kept runs' in a few fields (:func:`analysis.realizations.change` names them; the horizon aside), e.g.
``hsa train bottles --set eps_decay=0,1000 --set n_episodes=25000 --set greedy_from=24000 --out TRIALS/NAME``.
Every configuration is compared over the same first ``--episodes`` episodes, under its training policy
(epsilon; a trial's own greedy phase lies after the horizon): bottles grasped and placed per episode in windows
of ``--window`` episodes, the realizations' mean.  A trial helps where its placed per episode in the last
window exceeds the kept runs' by more than twice their spread across realizations (with one kept
realization: at least doubles it) and by at least 0.05.

A trial with fewer episodes than the horizon is left out and named; RUNS may be one of the trials (e.g. the
longest one, to compare the others over more episodes), which is then not compared with itself.

Run: ``python -m investigations.bottles_trials RUNS TRIALS [--episodes 19000] [--window 1000] [--variant V] [--name N]
[--out DIR]`` with RUNS holding the kept ``standard-bottles-cpu`` (``paper_figs/data/bottles``; ``--variant
standard-bottles-n_clutter3-cpu`` for the clutter runs) and TRIALS e.g. ``paper_figs/data/bottles_trials``.  Writes
``N.png/.pdf/.md/.json`` (default ``bottles_trials``) into ``--out`` (default ``investigations/out/``).
"""
from __future__ import annotations

import sys
from pathlib import Path

from analysis.bottles import realization_ids
from analysis.figures import draw, save
from analysis.realizations import change_label
from analysis.results import markdown_table, write_json, write_text
from analysis.scripts import exit_code, parser
from analysis.studies.bottles_trials import HORIZON, KEPT, compare
from investigations import OUT

COLOURS = ("tab:red", "tab:green", "tab:purple", "tab:brown", "tab:olive", "tab:cyan")


def make(runs: Path, folder: Path, out: Path, episodes: int = HORIZON, variant: str = KEPT, window: int = 1_000,
         name: str = "bottles_trials") -> dict:
    result = compare(runs, folder, episodes, variant, window)
    starts, confs = result["starts"], result["configurations"]
    rows = []
    for k, r in confs.items():
        row = {"configuration": k, "change": "kept run" if k == "kept" else change_label(
            {f: tuple(x) for f, x in r["change"].items()}), "realizations": realization_ids(r["realizations"])}
        row.update({f"{s:,}": f"{g:.2f} / {p:.3f}" for s, g, p in zip(starts, r["grasped"], r["placed"])})
        rows.append(row)
    last = f"{starts[-1]:,}-{starts[-1] + window - 1:,}"
    verdict = (f"Placed per episode in episodes {last}: kept {confs['kept']['placed'][-1]:.3f}; "
               + "; ".join(f"{k} {r['placed'][-1]:.3f} ({r['placed_gain']:+.3f})" for k, r in confs.items() if k != "kept")
               + ". Helps: " + (", ".join(result["helps"]) or "none") + "."
               + "".join(f" Left out: {k} ({why})." for k, why in result["left_out"].items()))
    md = [f"# Bottles on coasters: trials of the cpu preset ({variant}), first {episodes:,} episodes", "",
          f"Grasped / placed per episode under the training policy, per {window:,}-episode window (column: its first "
          "episode), mean over the realizations named; change: the protocol fields in which a trial differs from the kept run. "
          "`python -m investigations.bottles_trials`.", "", markdown_table(rows, list(rows[0])), "", verdict, ""]
    _figure(result, out, name, variant)
    write_text(Path(out) / f"{name}.md", "\n".join(md))
    write_json(Path(out) / f"{name}.json", dict(result, variant=variant, verdict=verdict))
    print("\n".join(md))
    return result


def _figure(result: dict, out: Path, name: str, variant: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), sharex=True)
    w = result["window"]
    mid = [s + w / 2 for s in result["starts"]]
    for i, (k, r) in enumerate(result["configurations"].items()):
        c = "tab:blue" if k == "kept" else COLOURS[(i - 1) % len(COLOURS)]
        label = (f"kept run ({realization_ids(r['realizations'])})" if k == "kept" else
                 f"{k} ({realization_ids(r['realizations'])}): {change_label({f: tuple(x) for f, x in r['change'].items()})}")
        for ax, m in zip(axes, ("grasped", "placed")):
            draw(ax, pd.DataFrame({"episode": mid, "mean": r[m], "std": 0.0}), label, c)
    for ax, m in zip(axes, ("grasped", "placed")):
        ax.set(xlabel="episode", ylabel=f"bottles {m} per episode", ylim=(0, 2), xlim=(0, result["episodes"]),
               title=f"{m}, mean per {w:,}-episode window (training policy)")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=7, frameon=False)
    fig.suptitle(f"bottles on coasters: trial changes of the cpu preset ({variant})", fontsize=10)
    fig.tight_layout(rect=(0, 0.12, 1, 1))
    save(fig, out, name)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = parser("investigations.bottles_trials", __doc__)
    p.add_argument("runs", type=Path, help="results folder with the kept standard-bottles-cpu runs")
    p.add_argument("trials", type=Path, help="folder with one subfolder (a results folder) per trial")
    p.add_argument("--out", type=Path, default=OUT, help="where to write the figure and table (default: investigations/out/)")
    p.add_argument("--episodes", type=int, default=HORIZON, help=f"horizon compared (default {HORIZON}: the preset's greedy_from)")
    p.add_argument("--variant", default=KEPT, help=f"variant folder compared (default {KEPT})")
    p.add_argument("--window", type=int, default=1_000, help="episodes per window (default 1000)")
    p.add_argument("--name", default="bottles_trials", help="file name of the outputs (default bottles_trials)")
    a = p.parse_args(argv)
    return exit_code(p.prog, lambda: make(a.runs, a.trials, a.out, a.episodes, a.variant, a.window, a.name))


if __name__ == "__main__":
    sys.exit(main())
