"""The paper's two tabular figures, drawn from a results folder of tabular realizations (``hsa train tabular`` or
``hsa reproduce``): :func:`faulty` (standard HSA with the reduced and with the faulty sensor) and :func:`variants`
(standard, lookahead and deictic).  ``python -m paper_figs.tabular_faulty`` and ``paper_figs.tabular_variants``
are their command lines; ``hsa reproduce`` draws both."""
from __future__ import annotations

from pathlib import Path

from .curves import episode_stats, load_episodes, log_segment_stats, segment_stats
from .figures import ceiling, draw, finish, summary
from .tabular import optimum


FAULTY = (("standard-reduced-sarsa", "standard HSA", "tab:blue"), ("standard-faulty-sarsa", "faulty sensor", "tab:red"))


def faulty(runs: Path, out: Path) -> dict:
    """Draw the figure from the realizations in ``runs`` into ``out``; returns (and prints) its numbers."""
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    rows = []
    for variant, label, color in FAULTY:
        seg = segment_stats(episode_stats(load_episodes(runs, variant)), 1000)
        draw(ax, seg, label, color)
        rows.append(summary(runs, variant, seg))
    best = optimum(runs, FAULTY[0][0])
    ceiling(ax, best)
    last = max(1, seg["episode"].iloc[-1])   # a run of one window still gets an axis of some width
    ax.set(xlabel="episode", ylabel="pegs placed", ylim=(0, best + 0.5), xlim=(0, last))
    ax.legend(loc="lower right", fontsize=8)
    return finish(fig, out, "tabular_faulty", rows, best)


VARIANTS = (("standard-reduced-sarsa", "standard HSA", "tab:blue"), ("lookahead-sarsa", "lookahead HSA", "tab:red"),
          ("deictic-sarsa", "Deictic Image Mapping", "gold"))


def variants(runs: Path, out: Path) -> dict:
    """Draw the figure from the realizations in ``runs`` into ``out``; returns (and prints) its numbers."""
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    rows, right = [], 1
    for variant, label, color in VARIANTS:
        seg = log_segment_stats(episode_stats(load_episodes(runs, variant)), 20)
        draw(ax, seg, label, color)
        rows.append(summary(runs, variant, seg))
        right = max(right, seg["episode"].iloc[-1])
    best = optimum(runs, VARIANTS[0][0])
    ceiling(ax, best)
    ax.set_xscale("log")
    ax.set(xlabel="episode", ylabel="pegs placed", ylim=(0, best + 0.5), xlim=(1, right))
    ax.legend(loc="upper left", fontsize=8)
    return finish(fig, out, "tabular_variants", rows, best)
