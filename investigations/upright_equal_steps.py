"""L = 1 against L = 3 at equal episodes *and* equal gradient steps (upright pegs on disks, issue 16 item 3).

The paper compares L = 1, 2 and 3 at equal episodes and equal gradient steps.  Our cpu preset cannot:
an L = 1 minibatch step costs ~2 s here, so its runs take 10 minibatches per network per round where
L = 3 takes 79.  This script puts three configurations side by side over the first ``--episodes``
(default 10,000) episodes:

- L = 1 (DQN), 10 minibatches per network per round: the ``standard-L1-cpu`` runs;
- L = 3, 79 per round: the ``standard-L123-cpu`` runs;
- L = 3, 10 per round: runs of ``hsa train upright --levels L123 --set steps_per_round=10 --set
  n_episodes=10000 --set greedy_from=10000 [--set precision=float32]`` in a second results folder.

The first and the last have equal episodes and equal minibatches per network, the paper's comparison.
If L = 3 at 10 steps falls to L = 1's level, the gap in the 30,000-episode runs is the gradient budget;
if it stays with L = 3 at 79, the budget does not explain it.  Runs made where bfloat16 is emulated (no AMX)
use float32; ``--control`` then names a folder of L = 3 runs at 79 steps in float32, the reference of the
verdict, so that precision is not mistaken for the budget.  Every configuration must share the protocol
fields that shape learning (``train_every``, ``batch_size``, lists, ``lr``, weight decay, scenes), and the two
compared at equal steps must have equal ``steps_per_round`` (else a one-line error).

Run: ``python -m investigations.upright_equal_steps RUNS STEPS [--control DIR] [--out DIR] [--episodes 10000]`` where RUNS holds
the 30,000-episode runs (``paper_figs/data/upright``) and STEPS the 10-step L = 3 runs
(``paper_figs/data/upright_steps``).  Writes ``upright_equal_steps.png/.pdf/.md/.json`` into ``--out``
(default ``investigations/out/``).
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from analysis.curves import episode_stats, segment_stats
from analysis.figures import draw, save
from analysis.results import markdown_table
from analysis.scripts import exit_code, parser
from analysis.studies.upright_equal_steps import CONFIGS, WINDOW, compare
from investigations import OUT, horizon_args, publish


def make(runs: Path, steps: Path, out: Path, episodes: int = 10_000, preset: str = "cpu", window: int = WINDOW,
         control: Path | None = None) -> dict:
    got, result = compare(runs, steps, episodes, preset, window, control)
    rows, wins, tests, verdict = result.pop("rows"), result.pop("windows"), result["welch"], result["verdict"]
    _figure(got, out, episodes, window)
    cols = ["configuration", "realizations", "minibatches per level-1 grasp network",
            *[f"episodes {lo:,}-{hi - 1:,}" for lo, hi in wins], "train h", "folder"]
    md = ["# Upright pegs: L = 1 against L = 3 at equal gradient steps (first "
          f"{episodes:,} episodes)", "",
          "Mean return per window, +- std across realizations of the per-realization means (all under the "
          "epsilon schedule; no greedy phase inside this horizon). Train h: hours in training rounds by the end of the "
          "horizon, on the machine that ran each (its summary.json). `python -m investigations.upright_equal_steps`.", "",
          markdown_table(rows, cols), "",
          "Welch t-tests on the last window's per-realization means: "
          + "; ".join(f"{k}: t = {v['t']:.2f}, p = {v['p']:.3f}" if v["p"] is not None else f"{k}: n/a"
                      for k, v in tests.items()) + ".", "", verdict, ""]
    return publish(out, "upright_equal_steps", md, result)


def _figure(got: dict, out: Path, episodes: int, window: int) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 3.6), sharey=True)
    for key, _, _, _, colour in CONFIGS:
        if key not in got:
            continue
        g = got[key]
        seg = segment_stats(episode_stats(g["wide"]), window)
        draw(ax, seg, g["label"], colour)
        ends = seg["episode"].to_numpy() + window       # minibatches taken by the end of each segment
        k = np.searchsorted(g["round_episode"], ends, side="right") - 1
        x = np.where(k >= 0, g["cum_grasp_steps"][np.maximum(k, 0)], np.nan)
        bx.plot(x, seg["mean"], color=colour, marker="o", ms=3, label=g["label"])
    ax.set(xlabel="episode", ylabel="return (sum of rewards)", ylim=(0, 4), xlim=(0, episodes),
           title=f"per {window:,}-episode segment")
    bx.set(xlabel="minibatches per level-1 grasp network (log)", xscale="log", title="against gradient steps")
    ax.legend(loc="lower right", fontsize=8)
    fig.suptitle("upright pegs on disks: L = 1 against L = 3 at equal episodes and equal gradient steps", fontsize=10)
    fig.tight_layout()
    save(fig, out, "upright_equal_steps")
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = parser("investigations.upright_equal_steps", __doc__)
    p.add_argument("runs", type=Path, help="results folder with standard-L1-cpu and standard-L123-cpu (30,000 episodes)")
    p.add_argument("steps", type=Path, help="results folder with the 10-minibatch standard-L123-cpu runs")
    p.add_argument("--out", type=Path, default=OUT, help="where to write the figure and table (default: investigations/out/)")
    horizon_args(p, WINDOW)
    p.add_argument("--control", type=Path, default=None,
                   help="results folder with standard-L123 runs at L = 3's own budget in the STEPS runs' precision")
    a = p.parse_args(argv)
    return exit_code(p.prog, lambda: make(a.runs, a.steps, a.out, a.episodes, a.preset, a.window,
                                          a.control))


if __name__ == "__main__":
    sys.exit(main())
