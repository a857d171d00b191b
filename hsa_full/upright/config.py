"""The world configuration of upright pegs on disks (frozen; numbers from the authors' code).

The defaults are the original's numbers with its geometry bugs fixed; :meth:`WorldConfig.original`
restores each bug that changes results (see the README section "Deviations from the original").

>>> WorldConfig().tmax, WorldConfig.original().footprint
(4, 'square')
>>> WorldConfig(peg_radius=(0.02, 0.01))
Traceback (most recent call last):
...
ValueError: peg_radius must be a range (lo, hi) with 0 < lo <= hi, got (0.02, 0.01)
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import NamedTuple

from ..core.settings import apply_settings

FOOTPRINTS = ("disc", "square")


class Physics(NamedTuple):
    """The scalars the numba kernels need, derived from a :class:`WorldConfig`."""

    table_z: float
    image_table_z: float
    square: bool
    place_below: float
    place_above: float
    settle: bool


@dataclass(frozen=True)
class WorldConfig:
    """Scene sizes, placement, checks and episode length of upright pegs on disks."""

    n_pegs: int = 2
    """Pegs per scene (original ``nObjects``)."""
    n_disks: int = 2
    """Disks per scene (original ``nSurfaceObjects``)."""
    tmax: int = 4
    """Overt stages (move-effect actions) per episode; reaching it terminates."""
    workspace_xy: float = 0.36
    """Object centres are uniform in ``[-w/2, w/2]^2`` (m)."""
    peg_radius: tuple[float, float] = (0.01, 0.02)
    """Uniform range of peg radii (m)."""
    peg_height: tuple[float, float] = (0.03, 0.10)
    """Uniform range of peg heights (m)."""
    disk_radius: tuple[float, float] = (0.03, 0.06)
    """Uniform range of disk radii (m)."""
    disk_height: tuple[float, float] = (0.01, 0.02)
    """Uniform range of disk heights (m)."""
    placement_tries: int = 10
    """xy draws per object until it overlaps nothing placed before; the last draw is kept."""
    table_z: float = 0.0
    """Height of the table top (m)."""
    place_below: float = 0.01
    """A placed peg's bottom may lie this far below the disk top (m)."""
    place_above: float = 0.02
    """... and this far above it (m)."""
    footprint: str = "disc"
    """Height-map footprint of a cylinder: ``disc`` (exact) or ``square`` (the original's bounding square)."""
    table_image_z: float | None = None
    """Table height drawn in height maps; ``None`` = ``table_z`` (the original drew 0.005, 5 mm high)."""
    spawn_gap: float = 0.0
    """Gap between a new object's bottom and the table (the original's objects float 2.5 mm)."""
    settle: bool = True
    """A placed peg drops onto the disk top; ``False`` leaves it where released (the original)."""

    def __post_init__(self) -> None:
        for name in ("n_pegs", "n_disks", "tmax", "placement_tries"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
        for name in ("peg_radius", "peg_height", "disk_radius", "disk_height"):
            v = tuple(getattr(self, name))
            if len(v) != 2 or not all(math.isfinite(x) for x in v) or not 0 < v[0] <= v[1]:
                raise ValueError(f"{name} must be a range (lo, hi) with 0 < lo <= hi, got {v}")
        if not (math.isfinite(self.workspace_xy) and self.workspace_xy > 0):
            raise ValueError(f"workspace_xy must be positive, got {self.workspace_xy}")
        for name in ("place_below", "place_above", "spawn_gap"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be >= 0, got {v}")
        if self.footprint not in FOOTPRINTS:
            raise ValueError(f"footprint must be one of {', '.join(FOOTPRINTS)}, got {self.footprint!r}")

    @property
    def n_objects(self) -> int:
        """Rows of a scene's object table: pegs first, then disks."""
        return self.n_pegs + self.n_disks

    @classmethod
    def original(cls, **changes) -> "WorldConfig":
        """The authors' behaviour: square footprints, table drawn at 5 mm, floating objects, no settling."""
        return replace(cls(footprint="square", table_image_z=0.005, spawn_gap=0.0025, settle=False), **changes)

    def with_settings(self, assignments) -> "WorldConfig":
        """A copy with ``field=value`` strings applied (the CLI's ``--set``); ranges are written ``lo,hi``.

        >>> WorldConfig().with_settings(["peg_height=0.05,0.08", "footprint=square"]).peg_height
        (0.05, 0.08)
        """
        return apply_settings(self, assignments)

    def physics(self) -> Physics:
        z_img = self.table_z if self.table_image_z is None else self.table_image_z
        return Physics(float(self.table_z), float(z_img), self.footprint == "square",
                       float(self.place_below), float(self.place_above), bool(self.settle))
