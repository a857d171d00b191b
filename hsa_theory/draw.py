"""Plain-text pictures of tabular states, for counterexamples and ``render()``.

The focus (or the whole grid) is drawn as slices, one per z; rows are x and columns y.  Symbols:
``P`` unplaced peg, ``@`` placed peg (peg on a disk), ``o`` unoccupied disk, ``.`` empty.  On
grids wider than 4 only the focus is drawn, slices without objects are skipped when the focus is
wider than 8, and objects outside the focus are listed by coordinates.

>>> import numpy as np
>>> print(draw_state(Grid(2, 1), np.array([0]), np.array([7])))
hand: empty
z=0  z=1
P.  ..
..  .o
"""
from __future__ import annotations

import numpy as np

from .grid import HAND, Grid, cell_index, cell_xyz, focus_box


def _symbol(c: int, peg: set, disk: set) -> str:
    if c in peg:
        return "@" if c in disk else "P"
    return "o" if c in disk else "."


def draw_state(grid: Grid, pegs: np.ndarray, disks: np.ndarray, level: int | None = None,
               prefix: int = 0, t: int | None = None) -> str:
    """Multi-line picture of a ground state, optionally with the focus ``(level, prefix)``."""
    m, L = grid.m, grid.L
    peg = {int(c) for c in pegs if c != HAND}
    disk = {int(c) for c in disks}
    (x0, y0, z0), side = ((0, 0, 0), m) if level is None else focus_box(level, prefix, L)
    head = ["hand: peg" if (np.asarray(pegs) == HAND).any() else "hand: empty"]
    if t is not None:
        head.append(f"t={t} of {grid.tmax}")
    if level is not None:
        head.append(f"level {level} focus x{x0}-{x0 + side - 1} y{y0}-{y0 + side - 1} z{z0}-{z0 + side - 1}")
    if m <= 4:  # small grids: everything
        (x0, y0, z0), side = (0, 0, 0), m
    inside = {c for c in peg | disk if all(o <= v < o + side for o, v in zip((x0, y0, z0), cell_xyz(c, L)))}
    zs = list(range(z0, z0 + side))
    skipped = False
    if side > 8:
        keep = [z for z in zs if any(cell_xyz(c, L)[2] == z for c in inside)]
        skipped = len(keep) < len(zs)
        zs = keep
    out = ["  ".join(head)]
    per_row = max(1, 64 // (side + 2))
    for k in range(0, len(zs), per_row):
        row_zs = zs[k:k + per_row]
        out.append("  ".join(f"z={z}".ljust(side) for z in row_zs).rstrip())
        for x in range(x0, x0 + side):
            out.append("  ".join("".join(_symbol(cell_index(x, y, z, L), peg, disk) for y in range(y0, y0 + side))
                                 for z in row_zs).rstrip())
    if skipped:
        out.append(f"(slices of x{x0}-{x0 + side - 1} y{y0}-{y0 + side - 1} without objects not drawn)")
    if side < m:
        rest = sorted(peg | disk - inside)
        listed = [f"{_symbol(c, peg, disk)} at {cell_xyz(c, L)}" for c in sorted(set(rest) - inside)]
        out.append("outside the focus: " + (", ".join(listed) if listed else "nothing"))
    return "\n".join(out)
