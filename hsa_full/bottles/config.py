"""The world configuration of bottles on coasters (frozen; numbers from the authors' code, docs/bottles.md).

The defaults keep the authors' rules with two geometric fixes of the upright domain carried over:
the table top is at 0 and is drawn there (the authors' top was at 5 mm with objects 1 mm above
it), and a bottle that is placed drops onto the coaster top, exactly upright (the authors left it
where it was released, up to 2 cm above or inside).  :meth:`BottlesConfig.original` restores both.

>>> BottlesConfig().n_objects, BottlesConfig(n_clutter=3).n_objects
(4, 7)
>>> BottlesConfig(families=("jug",))
Traceback (most recent call last):
...
ValueError: families must name bottle families among round, flask; got ('jug',)
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

from ..core.settings import apply_settings
from ..objects.sets import FAMILIES


@dataclass(frozen=True)
class BottlesConfig:
    """Scene sizes, placement, grasp and place tests, and episode length of bottles on coasters."""

    n_bottles: int = 2
    """Bottles per scene (original ``nObjects``)."""
    n_coasters: int = 2
    """Coasters per scene (original ``nSupportObjects``)."""
    n_clutter: int = 0
    """Clutter blocks per scene (the clutter variant: 3); a block that cannot be placed freely is dropped."""
    tmax: int = 4
    """Overt stages per episode."""
    families: tuple[str, ...] = ("round",)
    """Bottle families the scenes draw from; the others are held out as novel objects."""
    set_size: int = 1000
    """Bottles in the generated set (the authors: 1,000); coasters and blocks sets have the same size."""
    set_seed: int = 0
    """Seed of the generated object sets (the authors: 0)."""
    workspace_xy: float = 0.36
    """Object centres are uniform in ``[-w/2, w/2]^2`` (m)."""
    p_upright: float = 1.0 / 3.0
    """Probability that a bottle stands upright; otherwise it lies on its side."""
    coaster_radius: tuple[float, float] = (0.04, 0.06)
    """Uniform range of coaster radii (m)."""
    coaster_height: tuple[float, float] = (0.005, 0.02)
    """Uniform range of coaster heights (m)."""
    block_side: tuple[float, float] = (0.01, 0.04)
    """Uniform range of each clutter block side (m)."""
    placement_tries: int = 10
    """xy draws per bottle or coaster until its footprint overlaps nothing placed before; the last is kept."""
    clutter_tries: int = 5
    """xy draws per clutter block; a block that still overlaps is dropped."""
    table_z: float = 0.0
    """Height of the table top (m)."""
    table_image_z: float | None = None
    """Table height assumed by the images; ``None`` = ``table_z`` (the authors: 0.005)."""
    spawn_gap: float = 0.0
    """Gap between an object's lowest point and the table (the authors: 1 mm)."""
    grasp_cone_deg: float = 15.0
    """Friction cone of the antipodal test (degrees)."""
    min_grasp_height: float = 0.04
    """A grasp whose hand centre is less than this far from the bottle's bottom, along its axis, is "too low"."""
    place_angle_deg: float = 3.0
    """A placed bottle's axis must lie within this of world up (degrees); also the upright test of
    :func:`~hsa_full.bottles.world.centre_in_hand`."""
    place_margin: float = 0.02
    """The bottle origin must lie this far inside the coaster rim (m)."""
    place_height_tol: float = 0.02
    """The bottle bottom must lie within this of the coaster top (m)."""
    settle: bool = True
    """A placed bottle drops onto the coaster exactly upright; ``False`` leaves it where released."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "families", tuple(self.families))
        for name, lo in (("n_bottles", 1), ("n_coasters", 1), ("n_clutter", 0), ("tmax", 1), ("set_size", 1),
                         ("placement_tries", 1), ("clutter_tries", 1), ("set_seed", 0)):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < lo:
                raise ValueError(f"{name} must be an integer >= {lo}, got {v!r}")
        if not self.families or any(f not in FAMILIES for f in self.families) or \
                len(set(self.families)) != len(self.families):
            raise ValueError(f"families must name bottle families among {', '.join(FAMILIES)}; got {self.families}")
        for name in ("coaster_radius", "coaster_height", "block_side"):
            v = tuple(getattr(self, name))
            if len(v) != 2 or not all(math.isfinite(x) for x in v) or not 0 < v[0] <= v[1]:
                raise ValueError(f"{name} must be a range (lo, hi) with 0 < lo <= hi, got {v}")
        if not 0.0 <= self.p_upright <= 1.0:
            raise ValueError(f"p_upright must lie in [0, 1], got {self.p_upright}")
        for name in ("workspace_xy", "grasp_cone_deg", "place_angle_deg"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be positive, got {v}")
        for name in ("spawn_gap", "min_grasp_height", "place_margin", "place_height_tol"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be >= 0, got {v}")
        if not math.isfinite(self.table_z) or (self.table_image_z is not None and not math.isfinite(self.table_image_z)):
            raise ValueError("table heights must be finite")

    @property
    def n_objects(self) -> int:
        """Slots of a scene: bottles first, then coasters, then clutter blocks."""
        return self.n_bottles + self.n_coasters + self.n_clutter

    @property
    def image_table_z(self) -> float:
        return self.table_z if self.table_image_z is None else self.table_image_z

    @classmethod
    def original(cls, **changes) -> "BottlesConfig":
        """The authors' geometry: table top at 5 mm, objects 1 mm above it, placed bottles left where released."""
        return replace(cls(table_z=0.005, spawn_gap=0.001, settle=False), **changes)

    def with_settings(self, assignments) -> "BottlesConfig":
        """A copy with ``field=value`` strings applied (the CLI's ``--set world_settings=...``).

        >>> BottlesConfig().with_settings(["n_clutter=3", "families=round,flask"]).families
        ('round', 'flask')
        """
        return apply_settings(self, assignments)
