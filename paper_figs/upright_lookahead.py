"""Paper figure "Standard HSA (blue) versus lookahead HSA (red)" (upright pegs on disks, 3 levels).

Mean and +-1 std across realizations per episode, then averaged over 1,000-episode segments.
Prints each curve's final return and wall time per realization beside the paper's (1.29 h
standard, 3.67 h lookahead, on a GTX 1080).

Run: ``python -m paper_figs.upright_lookahead RUNS [--out DIR] [--preset cpu]`` where RUNS holds
``standard-L123-cpu`` and ``lookahead-lookahead-cpu`` (``hsa train upright --variant lookahead``).
Writes ``upright_lookahead.png`` and ``.pdf``.
"""
from __future__ import annotations

import sys
from pathlib import Path

from analysis.upright import PAPER_HOURS

from ._upright import curves_figure
from ._upright import main as figure_main


def make(runs: Path, out: Path, preset: str = "cpu", segment: int = 1000) -> dict:
    curves = [(f"standard-L123-{preset}", "standard HSA", "tab:blue", PAPER_HOURS["L123"]),
              (f"lookahead-lookahead-{preset}", "lookahead HSA", "tab:red", PAPER_HOURS["lookahead"])]
    return curves_figure(runs, out, "upright_lookahead", curves, segment,
                         "upright pegs on disks, standard versus lookahead HSA (L = 3): return per episode")


def main(argv: list[str] | None = None) -> int:
    return figure_main(make, "paper_figs.upright_lookahead", __doc__, argv)


if __name__ == "__main__":
    sys.exit(main())
