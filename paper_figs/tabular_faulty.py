"""Paper figure "tabular pegs on disks, faulty sensor": pegs placed per episode by standard HSA with
the reduced sensor (blue) and with the faulty sensor (red); m = 16, n = 3, Sarsa.

Mean and +-1 std across realizations per episode, then averaged over 1,000-episode segments (the
paper's caption); the dashed line is the exact optimum from the theory core's ``V*``.

Run: ``python -m paper_figs.tabular_faulty RUNS [--out DIR]`` where RUNS holds the realizations of
``standard-reduced-sarsa`` and ``standard-faulty-sarsa`` (``hsa train tabular`` or ``hsa reproduce``).
Writes ``tabular_faulty.png`` and ``.pdf`` and prints the final numbers it plots.
"""
from __future__ import annotations

import sys
from pathlib import Path

from analysis.curves import episode_stats, load_episodes, segment_stats

from ._tabular import ceiling, draw, finish, optimum, summary
from ._tabular import main as figure_main

CURVES = (("standard-reduced-sarsa", "standard HSA", "tab:blue"), ("standard-faulty-sarsa", "faulty sensor", "tab:red"))


def make(runs: Path, out: Path) -> dict:
    """Draw the figure from the realizations in ``runs`` into ``out``; returns (and prints) its numbers."""
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    rows = []
    for variant, label, color in CURVES:
        seg = segment_stats(episode_stats(load_episodes(runs, variant)), 1000)
        draw(ax, seg, label, color)
        rows.append(summary(runs, variant, seg))
    best = optimum(runs, CURVES[0][0])
    ceiling(ax, best)
    ax.set(xlabel="episode", ylabel="pegs placed", ylim=(0, best + 0.5), xlim=(0, seg["episode"].iloc[-1]))
    ax.legend(loc="lower right", fontsize=8)
    return finish(fig, out, "tabular_faulty", rows, best)


def main(argv: list[str] | None = None) -> int:
    return figure_main(make, "paper_figs.tabular_faulty", __doc__, argv)


if __name__ == "__main__":
    sys.exit(main())
