"""Why lookahead HSA ends lower than standard HSA under the cpu preset (upright pegs on disks, issue 16 item 2).

The paper finds the two alike; our 30,000-episode cpu runs end at about 3.4 (lookahead) against 3.9 (standard),
and the gap is already there at 10,000 episodes.  Each *candidate* cause is a short run of lookahead with one
protocol field changed (``hsa train upright --variant lookahead --set FIELD=VALUE --set n_episodes=10000
--set greedy_from=10000 ...``), kept in a subfolder of CANDIDATES, one candidate per subfolder.  A candidate is
described by the fields in which it differs from the kept lookahead runs (the horizon and the checkpoint
interval aside).  A candidate that differs only in ``precision`` is the *control*: where there is one, the other
candidates of that precision are measured against it, else against the kept lookahead runs of the same seeds.

For the last ``--window`` episodes of the horizon the table gives each configuration's mean return (under the
epsilon schedule; no greedy phase inside it), its change against lookahead (same realizations), and the share of
the standard - lookahead gap that change closes.  A candidate *separates* when its change exceeds twice the
spread (std) of the kept lookahead realizations there and it closes at least half the gap.

Run: ``python -m investigations.upright_lookahead_causes RUNS CANDIDATES [--episodes 10000] [--out DIR]`` with RUNS the
30,000-episode runs (``paper_figs/data/upright``) and CANDIDATES e.g. ``paper_figs/data/upright_lookahead``.
Writes ``upright_lookahead_causes.png/.pdf/.md/.json`` into ``--out`` (default ``investigations/out/``).
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from analysis.curves import episode_stats, segment_stats
from analysis.figures import draw, save
from analysis.realizations import change_label
from analysis.results import markdown_table
from analysis.scripts import exit_code, parser
from analysis.studies.upright_lookahead_causes import WINDOW, compare
from investigations import OUT, horizon_args, publish

COLOURS = ("tab:green", "tab:purple", "tab:brown", "tab:olive", "tab:cyan", "tab:pink", "tab:gray")


def make(runs: Path, cands: Path, out: Path, episodes: int = 10_000, preset: str = "cpu", window: int = WINDOW) -> dict:
    got, result = compare(runs, cands, episodes, preset, window)
    rows = result.pop("rows")
    _figure(got, result, out, episodes, window)
    md = ["# Upright pegs: why lookahead ends lower than standard (candidate causes, first "
          f"{episodes:,} episodes)", "",
          "Mean return over the last window of the horizon, under the epsilon schedule. Change in return: against "
          "the reference's same realizations (the precision control where there is one, else the kept lookahead "
          "runs); gap closed: that change over standard - reference. `python -m investigations.upright_lookahead_causes`.", "",
          markdown_table(rows, list(rows[0])), "", result["verdict"], ""]
    return publish(out, "upright_lookahead_causes", md, result)


def _figure(got: dict, result: dict, out: Path, episodes: int, window: int) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 3.8), gridspec_kw={"width_ratios": (3, 2)})
    colours = {"standard": "tab:blue", "lookahead": "tab:red"}
    names = list(got)
    for i, k in enumerate(names):
        c = colours.get(k, COLOURS[(i - 2) % len(COLOURS)])
        label = k if k in colours else f"{k}: {change_label(got[k]['change'])}"
        draw(ax, segment_stats(episode_stats(got[k]["wide"]), window), label, c)
        vals = list(result["configurations"][k]["per_realization"].values())
        bx.scatter([i] * len(vals), vals, color=c, s=18, zorder=3)
        bx.hlines(np.mean(vals), i - 0.3, i + 0.3, color=c, lw=2)
    ax.set(xlabel="episode", ylabel="return (sum of rewards)", ylim=(0, 4), xlim=(0, episodes),
           title=f"per {window:,}-episode segment (mean +- std over realizations)")
    ax.legend(loc="lower right", fontsize=7)
    lo, hi = result["window"]
    bx.set(xticks=range(len(names)), ylabel=f"mean return, episodes {lo:,}-{hi - 1:,}",
           title="per realization (dots) and mean (bar)")
    bx.set_xticklabels(names, rotation=30, ha="right", fontsize=8)
    fig.suptitle("upright pegs on disks: lookahead against standard HSA, candidate causes of the gap", fontsize=10)
    fig.tight_layout()
    save(fig, out, "upright_lookahead_causes")
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = parser("investigations.upright_lookahead_causes", __doc__)
    p.add_argument("runs", type=Path, help="results folder with standard-L123-cpu and lookahead-lookahead-cpu")
    p.add_argument("candidates", type=Path, help="folder with one subfolder (a results folder) per candidate")
    p.add_argument("--out", type=Path, default=OUT, help="where to write the figure and table (default: investigations/out/)")
    horizon_args(p, WINDOW)
    a = p.parse_args(argv)
    return exit_code(p.prog, lambda: make(a.runs, a.candidates, a.out, a.episodes, a.preset, a.window))


if __name__ == "__main__":
    sys.exit(main())
