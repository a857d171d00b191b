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

from analysis.figures import main as figure_main
from analysis.tabular_figures import faulty
from paper_figs import OUT


def main(argv: list[str] | None = None) -> int:
    return figure_main(faulty, "paper_figs.tabular_faulty", __doc__, argv, OUT)


if __name__ == "__main__":
    sys.exit(main())
