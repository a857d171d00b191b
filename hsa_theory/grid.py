"""The tabular grid: cells in Morton order, octants, foci and the problem size.

Conventions (used everywhere in ``hsa_theory``):

* A cell is a point ``(x, y, z)`` of ``{0, ..., m-1}^3`` (the paper counts from 1).
* Cells are indexed in **Morton (Z-order)**: the index interleaves the bits of x, y and z,
  most significant level first, so that the octree is a plain prefix tree of the index.
* An **octant** of a cubic focus is ``a = 4*bx + 2*by + bz`` in ``0..7``, where ``bx`` is 1
  for the upper half of the focus along x (likewise y, z).
* Levels run ``l = 1..L`` with ``L = log2(m)``.  The **focus** at level ``l`` is the cube
  named by the Morton prefix ``p`` of ``l - 1`` octant digits (``p = 0`` at level 1 is the
  whole grid).  Choosing octant ``a`` at level ``l < L`` moves the focus to ``8 p + a``; at
  level ``L`` the chosen cell is ``8 p + a``.

>>> g = Grid(m=4, n=2)
>>> (g.L, g.n_cells, g.tmax)
(2, 64, 4)
>>> c = cell_index(3, 0, 1, g.L)
>>> cell_xyz(c, g.L), octant_of(c, 1, g.L), octant_of(c, 2, g.L)
((3, 0, 1), 4, 5)
"""
from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from numba import njit

HAND = -1
"""Location code of a peg held by the end effector."""
MAX_SIDE = 1 << 20
"""Largest grid side: cell indices (``m^3``, Morton) are 64-bit integers."""
MAX_DENOMINATOR = 10_000
"""Largest denominator of a discount ``gamma`` (exact values are integers scaled by ``denominator^tmax``)."""
MAX_SCALED = 1 << 60
"""Largest ``numerator * denominator^tmax * (tmax + 1)`` a discount may reach: every scaled value and every
intermediate product of the backward induction then fits an int64 with room for the checks' sentinels."""


def parse_gamma(gamma) -> Fraction:
    """The discount as an exact fraction: a string or float by its decimal digits (``"0.9"`` and ``0.9``
    are 9/10), an int or :class:`~fractions.Fraction` as it is; ``ValueError`` (one line) outside (0, 1].

    >>> parse_gamma("0.9"), parse_gamma(0.99), parse_gamma(1)
    (Fraction(9, 10), Fraction(99, 100), Fraction(1, 1))
    """
    try:
        if isinstance(gamma, bool):
            raise TypeError
        g = Fraction(gamma) if isinstance(gamma, (int, Fraction, np.integer)) else Fraction(str(gamma).strip())
    except (TypeError, ValueError, ZeroDivisionError):
        raise ValueError(f"gamma (the discount) must be a number in (0, 1], got {gamma!r}") from None
    if not 0 < g <= 1:
        raise ValueError(f"gamma (the discount) must be in (0, 1], got {gamma}")
    if g.denominator > MAX_DENOMINATOR:
        raise ValueError(f"gamma = {gamma} is {g}; exact values take a denominator of at most {MAX_DENOMINATOR:,} "
                         f"(write it with fewer digits)")
    return g


@dataclass(frozen=True, repr=False)
class Grid:
    """Problem size of tabular pegs on disks: an ``m x m x m`` grid with ``n`` pegs and ``n`` disks."""

    m: int
    """Grid side; a power of two, at least 2."""
    n: int
    """Number of pegs (and of disks); at least 1 and ``2 n <= m^3``."""
    tmax: int | None = None
    """Number of overt stages per episode; ``None`` means the paper's ``2 n`` (the counts explore others)."""
    gamma: Fraction = Fraction(1)
    """Discount per overt stage, in (0, 1]; 1 is the paper's (undiscounted).  Kept exact (:func:`parse_gamma`
    reads a string or float by its digits); the sense levels between two overt stages are not discounted."""

    def __post_init__(self) -> None:
        m, n, tmax = self.m, self.n, self.tmax
        if not isinstance(m, (int, np.integer)) or m < 2 or (m & (m - 1)) != 0:
            raise ValueError(f"grid side m must be a power of two >= 2, got m={m}")
        if m > MAX_SIDE:
            raise ValueError(f"grid side m must be at most 2^20 = {MAX_SIDE:,} (cells are 64-bit indices), got m={m}")
        if not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"number of pegs n must be >= 1, got n={n}")
        if 2 * n > m**3:
            raise ValueError(f"2n = {2 * n} objects do not fit on {m}^3 = {m**3} cells")
        if tmax is None:
            object.__setattr__(self, "tmax", 2 * n)
        elif not isinstance(tmax, (int, np.integer)) or isinstance(tmax, bool) or not 1 <= tmax <= 1_000:
            raise ValueError(f"tmax (overt stages per episode) must be an integer in 1..1000, got tmax={tmax}")
        g = parse_gamma(self.gamma)
        object.__setattr__(self, "gamma", g)
        if g != 1 and g.numerator * g.denominator ** self.tmax * (self.tmax + 1) > MAX_SCALED:
            raise ValueError(f"gamma = {g} with tmax = {self.tmax}: exact values scaled by {g.denominator}^{self.tmax} "
                             f"would not fit 64-bit integers; use a shorter gamma (fewer digits) or a smaller tmax")

    def __repr__(self) -> str:
        g = "" if self.gamma == 1 else f", gamma={self.gamma}"
        return f"Grid(m={self.m}, n={self.n}, tmax={self.tmax}{g})"

    @property
    def value_scale(self) -> int:
        """``denominator(gamma)^tmax``: the exact solvers store every value times this, an integer (1 when
        ``gamma = 1``).  Rewards are 0 or +-1 per overt stage, so ``Q*`` has at most ``tmax`` discount factors."""
        return 1 if self.gamma == 1 else self.gamma.denominator ** self.tmax

    def real(self, scaled):
        """A scaled value (:attr:`value_scale`) in real units: the int itself when ``gamma = 1``, else the
        nearest float of the exact fraction.

        >>> Grid(2, 1, gamma="0.5").real(3)      # scale 2^2 = 4
        0.75
        """
        return int(scaled) if self.gamma == 1 else float(Fraction(int(scaled), self.value_scale))

    @property
    def L(self) -> int:
        """Number of HSA levels, ``log2(m)``."""
        return int(self.m).bit_length() - 1

    @property
    def n_cells(self) -> int:
        return self.m**3

    def n_foci(self, level: int) -> int:
        """Number of possible foci at ``level`` (``8^(level-1)``)."""
        return 8 ** (level - 1)

    def cells_per_octant(self, level: int) -> int:
        """Cells in one octant of a level-``level`` focus (``8^(L-level)``)."""
        return 8 ** (self.L - level)


@njit(cache=True)
def cell_index(x: int, y: int, z: int, L: int) -> int:
    """Morton index of cell ``(x, y, z)`` in a grid of side ``2**L``."""
    c = 0
    for k in range(L - 1, -1, -1):
        c = c * 8 + 4 * ((x >> k) & 1) + 2 * ((y >> k) & 1) + ((z >> k) & 1)
    return c


@njit(cache=True)
def cell_xyz(c: int, L: int) -> tuple[int, int, int]:
    """Inverse of :func:`cell_index`."""
    x = y = z = 0
    for k in range(L - 1, -1, -1):
        a = (c >> (3 * k)) & 7
        x = 2 * x + (a >> 2)
        y = 2 * y + ((a >> 1) & 1)
        z = 2 * z + (a & 1)
    return x, y, z


@njit(cache=True)
def octant_of(c: int, level: int, L: int) -> int:
    """Octant (0..7) of the level-``level`` focus that holds cell ``c``."""
    return (c >> (3 * (L - level))) & 7


@njit(cache=True)
def focus_of(c: int, level: int, L: int) -> int:
    """Morton prefix of the level-``level`` focus that holds cell ``c``."""
    return c >> (3 * (L - level + 1))


def focus_box(level: int, prefix: int, L: int) -> tuple[tuple[int, int, int], int]:
    """Corner ``(x, y, z)`` and side of the focus ``(level, prefix)``, for drawing."""
    side = 2 ** (L - level + 1)
    corner = cell_xyz(prefix << (3 * (L - level + 1)), L)
    return corner, side
