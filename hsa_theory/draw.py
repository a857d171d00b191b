"""Plain-text pictures of tabular states, for counterexamples and ``render()``.

The grid is drawn as ``m`` slices (one per z), rows are x and columns y.  Symbols: ``P`` unplaced
peg, ``@`` placed peg (peg on a disk), ``o`` unoccupied disk, ``.`` empty; cells outside the
current focus draw empty as ``-``.

>>> import numpy as np
>>> print(draw_state(Grid(2, 1), np.array([0]), np.array([7])))
hand: empty
z=0  z=1
P.  ..
..  .o
"""
from __future__ import annotations

import numpy as np

from .grid import HAND, Grid, cell_index, focus_box


def draw_state(grid: Grid, pegs: np.ndarray, disks: np.ndarray, level: int | None = None,
               prefix: int = 0, t: int | None = None) -> str:
    """Multi-line picture of a ground state, optionally with the focus ``(level, prefix)``."""
    m, L = grid.m, grid.L
    peg = {int(c) for c in pegs if c != HAND}
    disk = {int(c) for c in disks}
    if level is None:
        lo, side = (0, 0, 0), m
    else:
        lo, side = focus_box(level, prefix, L)
    head = ["hand: peg" if (np.asarray(pegs) == HAND).any() else "hand: empty"]
    if t is not None:
        head.append(f"t={t} of {grid.tmax}")
    if level is not None:
        head.append(f"level {level} focus x{lo[0]}-{lo[0] + side - 1} y{lo[1]}-{lo[1] + side - 1} "
                    f"z{lo[2]}-{lo[2] + side - 1}")
    per_row = max(1, min(m, 64 // (m + 2)))
    out = ["  ".join(head)]
    for z0 in range(0, m, per_row):
        zs = range(z0, min(m, z0 + per_row))
        out.append("  ".join(f"z={z}".ljust(m) for z in zs).rstrip())
        for x in range(m):
            row = []
            for z in zs:
                s = ""
                for y in range(m):
                    c = cell_index(x, y, z, L)
                    inside = all(lo[k] <= v < lo[k] + side for k, v in enumerate((x, y, z)))
                    if c in peg:
                        s += "@" if c in disk else "P"
                    elif c in disk:
                        s += "o"
                    else:
                        s += "." if inside else "-"
                row.append(s)
            out.append("  ".join(row).rstrip())
    return "\n".join(out)
