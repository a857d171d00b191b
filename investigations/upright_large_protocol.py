"""Which part of the protocol could make z-d ``large`` fail where ``ideal`` does not?  Short trials of both
under one changed protocol field (upright pegs on disks, issue 16 item 1).

Our ``large`` realizations under the cpu preset end with ``ideal`` (:mod:`investigations.upright_large_sessions`),
while the paper's ``large`` sessions look like a mixture of successes and outright failures.  A *trial* changes
one protocol field (e.g. ``max_experiences=5000``: epsilon decays twice as fast) and runs ``ideal`` and
``large`` alike on a short horizon with a greedy phase at its end::

    hsa train upright --levels ideal --set precision=float32 --set max_experiences=5000 \\
        --set n_episodes=15000 --set greedy_from=14000 --realizations 0-2 --out TRIALS/lists5000 --resume
    (the same with --levels large)

Each subfolder of TRIALS is one trial: a results folder holding ``standard-ideal-<preset>`` and
``standard-large-<preset>`` run with the same protocol (they may differ only in ``levels``).  Per realization the
table gives the mean greedy return (episodes ``greedy_from`` to the end), the mean return under epsilon over the
``--window`` episodes before it, whether the greedy return is below ``--threshold`` (a *stall*), and the greedy
grasps per episode that took nothing with one peg already placed (the lower mode's mark:
:mod:`investigations.upright_large_stages`; ``-`` for runs recorded without per-stage rewards).  The kept
30,000-episode runs (RUNS: ``standard-L123-<preset>`` for ideal, whose levels are the same, and
``standard-large-<preset>`` pooled over every RUNS folder) give the same under-epsilon window for reference.

A trial *singles out* ``large`` when, under it, ``large`` stalls in more realizations than ``ideal`` or its mean
greedy return falls below ideal's by more than twice the larger seed spread (std across realizations) of the two;
the second test needs two realizations of each (with one, a spread is unknown and only stalls count).

Run: ``python -m investigations.upright_large_protocol TRIALS RUNS [RUNS ...] [--out DIR]``, e.g.
``paper_figs/data/upright_protocol paper_figs/data/upright paper_figs/data/upright_large``.  Writes
``upright_large_protocol.png/.pdf/.md/.json`` into ``--out`` (default ``investigations/out/``).
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from analysis.figures import save
from analysis.results import markdown_table
from analysis.scripts import exit_code, parser
from analysis.studies.upright_large_protocol import LEVELS, THRESHOLD, WINDOW, compare
from investigations import OUT, publish

COLOURS = {"ideal": "tab:blue", "large": "tab:orange"}


def make(trials_folder: Path, runs: list[Path], out: Path, preset: str = "cpu", window: int = WINDOW,
         threshold: float = THRESHOLD) -> dict:
    found, result = compare(trials_folder, runs, preset, window, threshold)
    rows = result.pop("rows")
    files = _figure(found, result, out, window)
    md = ["# Upright pegs, z-d large against ideal under changed protocols (short trials)", "",
          f"`python -m investigations.upright_large_protocol {trials_folder} {' '.join(map(str, runs))}`. Greedy: the mean "
          "return of the greedy phase at the end of each trial; kept runs: the 30,000-episode cpu runs over the same "
          "episodes (under epsilon).", "", markdown_table(rows, list(rows[0])), "", result["verdict"], ""]
    result["files"] = files + ["upright_large_protocol.md", "upright_large_protocol.json"]
    return publish(out, "upright_large_protocol", md, result)


def _figure(found: list[dict], result: dict, out: Path, window: int) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    n = len(found)
    fig, axes = plt.subplots(1, n + 1, figsize=(4.2 * n + 3.2, 3.6), squeeze=False)
    axes = axes[0]
    for ax, t in zip(axes, found):
        for lv in LEVELS:
            for j, (r, v) in enumerate(sorted(t["levels"][lv].items())):
                x = v["returns"]
                k = len(x) // window
                ax.plot((np.arange(k) + 1) * window, x[: k * window].reshape(k, window).mean(axis=1),
                        color=COLOURS[lv], lw=1, alpha=0.8, label=None if j else lv)
        ax.axvline(int(t["config"]["greedy_from"]), color="0.4", ls=":", lw=1)
        ax.axhline(result["threshold"], color="0.7", ls="--", lw=0.8)
        ax.set(title=t["name"], xlabel="episode", ylabel=f"return, mean per {window:,} episodes", ylim=(0, 4))
        ax.legend(loc="lower right", fontsize=8)
    bx = axes[-1]
    for i, rec in enumerate(result["trials"]):
        for lv, dx in zip(LEVELS, (-0.15, 0.15)):
            vals = [v["greedy"] for v in rec["levels"][lv]["per_realization"].values()]
            bx.scatter([i + dx] * len(vals), vals, color=COLOURS[lv], s=20, zorder=3)
    bx.axhline(result["threshold"], color="0.7", ls="--", lw=0.8)
    bx.set(xticks=range(len(found)), xlim=(-0.6, len(found) - 0.4), ylim=(0, 4.2), ylabel="greedy return",
           title="per realization (blue ideal, orange large)")
    bx.set_xticklabels([t["name"] for t in found], fontsize=8)
    fig.suptitle("upright pegs on disks: z-d large against ideal under changed protocols", fontsize=10)
    fig.tight_layout()
    files = save(fig, out, "upright_large_protocol")
    plt.close(fig)
    return files


def main(argv: list[str] | None = None) -> int:
    p = parser("investigations.upright_large_protocol", __doc__)
    p.add_argument("trials", type=Path, help="folder with one subfolder (a results folder) per trial")
    p.add_argument("runs", type=Path, nargs="+", help="results folders of the kept runs (standard-L123-, standard-large-)")
    p.add_argument("--out", type=Path, default=OUT, help="where to write the figure and table (default: investigations/out/)")
    p.add_argument("--preset", default="cpu", help="protocol preset of the runs (default cpu)")
    p.add_argument("--window", type=int, default=WINDOW, help=f"episodes per window and curve point (default {WINDOW})")
    p.add_argument("--threshold", type=float, default=THRESHOLD, help=f"stall line (default {THRESHOLD:g})")
    a = p.parse_args(argv)
    return exit_code(p.prog, lambda: make(a.trials, a.runs, a.out, a.preset, a.window, a.threshold))


if __name__ == "__main__":
    sys.exit(main())
