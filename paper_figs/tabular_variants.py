"""Paper figure "tabular pegs on disks, standard vs lookahead vs deictic": pegs placed per episode by
standard HSA (blue), lookahead HSA (red) and Deictic Image Mapping (yellow); m = 16, n = 3, Sarsa.

Mean and +-1 std across realizations per episode, on a log episode axis so that the short
lookahead and deictic runs are visible; for legibility the per-episode curves are averaged over
segments that grow geometrically (single episodes at first, 20 segments per decade).  The dashed
line is the exact optimum from the theory core's ``V*``.

Run: ``python -m paper_figs.tabular_variants RUNS [--out DIR]`` where RUNS holds the realizations of
``standard-reduced-sarsa``, ``lookahead-sarsa`` and ``deictic-sarsa``.  Writes
``tabular_variants.png`` and ``.pdf`` and prints the final numbers it plots.
"""
from __future__ import annotations

import sys
from pathlib import Path

from analysis.curves import episode_stats, load_episodes, log_segment_stats

from ._tabular import ceiling, draw, finish, optimum, summary
from ._tabular import main as figure_main

CURVES = (("standard-reduced-sarsa", "standard HSA", "tab:blue"), ("lookahead-sarsa", "lookahead HSA", "tab:red"),
          ("deictic-sarsa", "Deictic Image Mapping", "gold"))


def make(runs: Path, out: Path) -> dict:
    """Draw the figure from the realizations in ``runs`` into ``out``; returns (and prints) its numbers."""
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    rows, right = [], 1
    for variant, label, color in CURVES:
        seg = log_segment_stats(episode_stats(load_episodes(runs, variant)), 20)
        draw(ax, seg, label, color)
        rows.append(summary(runs, variant, seg))
        right = max(right, seg["episode"].iloc[-1])
    best = optimum(runs, CURVES[0][0])
    ceiling(ax, best)
    ax.set_xscale("log")
    ax.set(xlabel="episode", ylabel="pegs placed", ylim=(0, best + 0.5), xlim=(1, right))
    ax.legend(loc="upper left", fontsize=8)
    return finish(fig, out, "tabular_variants", rows, best)


def main(argv: list[str] | None = None) -> int:
    return figure_main(make, "paper_figs.tabular_variants", __doc__, argv)


if __name__ == "__main__":
    sys.exit(main())
