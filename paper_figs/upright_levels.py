"""Paper figure "Standard HSA with varying number of levels" (upright pegs on disks): return per
episode for L = 3 (blue), L = 2 (red) and L = 1, the DQN case (yellow).

Mean and +-1 std across realizations per episode, then averaged over 1,000-episode segments (the
paper's caption).  Prints each curve's final return and its wall time per realization beside the
paper's (1.29 h for L = 3, 2.55 h for L = 1, on a GTX 1080).

Run: ``python -m paper_figs.upright_levels RUNS [--out DIR] [--preset cpu]`` where RUNS holds
``standard-L123-cpu``, ``standard-L12-cpu`` and ``standard-L1-cpu`` (``hsa train upright --levels ...``).
Writes ``upright_levels_curves.png`` and ``.pdf``.
"""
from __future__ import annotations

import sys
from pathlib import Path

from analysis.upright import PAPER_HOURS

from ._upright import curves_figure
from ._upright import main as figure_main


def make(runs: Path, out: Path, preset: str = "cpu", segment: int = 1000) -> dict:
    curves = [(f"standard-L123-{preset}", "L = 3", "tab:blue", PAPER_HOURS["L123"]),
              (f"standard-L12-{preset}", "L = 2", "tab:red", None),
              (f"standard-L1-{preset}", "L = 1 (DQN)", "gold", PAPER_HOURS["L1"])]
    return curves_figure(runs, out, "upright_levels_curves", curves, segment,
                         "upright pegs on disks, standard HSA with 1, 2 and 3 levels: return per episode")


def main(argv: list[str] | None = None) -> int:
    return figure_main(make, "paper_figs.upright_levels", __doc__, argv)


if __name__ == "__main__":
    sys.exit(main())
