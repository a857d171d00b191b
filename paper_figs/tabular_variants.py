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

from analysis.figures import main as figure_main
from analysis.tabular_figures import variants
from paper_figs import OUT


def main(argv: list[str] | None = None) -> int:
    return figure_main(variants, "paper_figs.tabular_variants", __doc__, argv, OUT)


if __name__ == "__main__":
    sys.exit(main())
