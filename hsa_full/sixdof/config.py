"""Scene settings of 6-DoF pick-place (frozen, validated): the task, object counts, families, placement.

The defaults are the authors' (blocks 2-10, mugs 1-5, bottles 1-3 with 3 coasters; xy ~ N(0, 9 cm)
per axis; objects at rest on a table whose top is z = 0) with two choices of ours: the Gaussian is
truncated to the 36 cm square the level-1 crop covers, and footprints never overlap (the authors
kept the last of 10 tries, overlapping or not); a scene whose objects cannot all be placed is
drawn again.  Families select the objects scenes draw from; the others are held out as novel
objects (mugs: train "straight", test "barrel"; bottles: train "round", test "flask").  Blocks have
no families: novel blocks are those of another ``set_seed``.

>>> SixdofConfig(task="mugs").counts, SixdofConfig(task="mugs").families, SixdofConfig(task="bottles").n_slots
((1, 5), ('straight',), 6)
>>> SixdofConfig(task="cups")
Traceback (most recent call last):
...
ValueError: task must be one of blocks, mugs, bottles; got 'cups'
>>> SixdofConfig(task="blocks", n_max=11)
Traceback (most recent call last):
...
ValueError: n_max must be an integer in [2, 10] for blocks, got 11
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .objects import BLOCK_SIDE, BOTTLE_FAMILIES, COASTER_HEIGHT, COASTER_RADIUS, MUG_FAMILIES

TASKS = ("blocks", "mugs", "bottles")
"""The three tasks: stack a block on a block, put a mug upright on the table, stand a bottle on a coaster."""
COUNT_RANGE = {"blocks": (2, 10), "mugs": (1, 5), "bottles": (1, 3)}
"""Objects per scene (inclusive) of each task: the authors' ranges, also the limits a config may ask for."""
TASK_FAMILIES = {"blocks": (), "mugs": MUG_FAMILIES, "bottles": BOTTLE_FAMILIES}
"""The families each task's objects come in."""
TRAIN_FAMILIES = {"blocks": (), "mugs": ("straight",), "bottles": ("round",)}
"""Default families of the scenes; the others are the held-out novel objects."""
COASTER_RANGE = (1, 3)
"""Coasters a bottles scene may hold."""


@dataclass(frozen=True)
class SixdofConfig:
    """Task, object counts and families, object sets and placement of 6-DoF pick-place scenes."""

    task: str = "blocks"
    """``blocks`` (a block on a block), ``mugs`` (a mug upright on the table) or ``bottles`` (a bottle on a coaster)."""
    n_min: int | None = None
    """Fewest objects (blocks, mugs or bottles) per scene; ``None`` = the task's lower bound (:data:`COUNT_RANGE`).

    ``None`` here and in ``n_max`` and ``families`` is resolved when the config is made, so a config made
    for one task and ``replace``-d to another keeps the first task's values: make a new one instead."""
    n_max: int | None = None
    """Most objects per scene; ``None`` = the task's upper bound.  The count is uniform in ``[n_min, n_max]``."""
    n_coasters: int = 3
    """Coasters of a bottles scene (ignored by the other tasks)."""
    families: tuple[str, ...] | None = None
    """Families the scenes draw from (mugs: ``straight``, ``barrel``; bottles: ``round``, ``flask``); ``None`` = the
    task's training families (:data:`TRAIN_FAMILIES`), the others being held out."""
    set_size: int = 1000
    """Objects in the generated set of the task's kind (the authors: 1000), all families together."""
    set_seed: int = 0
    """Seed of the generated object sets."""
    block_side: tuple[float, float] = BLOCK_SIDE
    """Uniform range of each block side (m)."""
    coaster_radius: tuple[float, float] = COASTER_RADIUS
    """Uniform range of coaster radii (m)."""
    coaster_height: tuple[float, float] = COASTER_HEIGHT
    """Uniform range of coaster heights (m)."""
    xy_sigma: float = 0.09
    """Standard deviation of an object's x and y (m), centred at the origin (the authors: 0.09)."""
    workspace_xy: float = 0.36
    """The Gaussian is truncated to ``[-w/2, w/2]^2`` (m)."""
    placement_tries: int = 50
    """xy draws per object until its footprint overlaps none placed before."""
    scene_tries: int = 20
    """Whole scenes drawn again when an object cannot be placed; then ValueError."""
    table_z: float = 0.0
    """Height of the table top (m)."""
    spawn_gap: float = 0.0
    """Gap between an object's lowest point and the table (the authors: 5 mm)."""
    tmax: int = 2
    """Overt stages per episode (the paper's 2: a grasp, then a place; :mod:`hsa_full.sixdof.world`)."""
    rewards: str = "sparse"
    """``sparse`` (the paper's: 1 for a grasp, 1 for a place) or ``shaped`` (the earlier system's good / half
    conditions, rewards in 0, .25, .5, .75, 1): the world's :class:`~hsa_full.sixdof.success.Tolerances`."""
    level1_on_points: bool = False
    """Level 1 may choose only cells holding a sensed point: above the table (z > table + 2 mm) for a grasp and for
    a place on a block or coaster, on the table for a mug's place (a cell without such points allows everything).
    The dense-grid analogue of the earlier system's level-1 candidates, 500 points of the cloud; off by default,
    as the paper's HSA searches the whole grid."""
    retry: bool = True
    """After a failed grasp the next stage grasps again (true) or the episode ends (false: the UR5 tests' one
    grasp and at most one place per episode, :mod:`paper_figs.sixdof_table`)."""

    def __post_init__(self) -> None:
        if self.task not in TASKS:
            raise ValueError(f"task must be one of {', '.join(TASKS)}; got {self.task!r}")
        if self.rewards not in ("sparse", "shaped"):
            raise ValueError(f"rewards must be sparse or shaped; got {self.rewards!r}")
        for name in ("retry", "level1_on_points"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"{name} must be true or false; got {getattr(self, name)!r}")
        lo, hi = COUNT_RANGE[self.task]
        object.__setattr__(self, "n_min", lo if self.n_min is None else self.n_min)
        object.__setattr__(self, "n_max", hi if self.n_max is None else self.n_max)
        for name in ("n_min", "n_max"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or not lo <= v <= hi:
                raise ValueError(f"{name} must be an integer in [{lo}, {hi}] for {self.task}, got {v!r}")
        if self.n_min > self.n_max:
            raise ValueError(f"n_min must be <= n_max, got {self.n_min} > {self.n_max}")
        c0, c1 = COASTER_RANGE
        if not isinstance(self.n_coasters, int) or isinstance(self.n_coasters, bool) or not c0 <= self.n_coasters <= c1:
            raise ValueError(f"n_coasters must be an integer in [{c0}, {c1}], got {self.n_coasters!r}")
        fam = TRAIN_FAMILIES[self.task] if self.families is None else self.families
        fam = (fam,) if isinstance(fam, str) else tuple(fam)
        allowed = TASK_FAMILIES[self.task]
        if self.task == "blocks":
            if fam:
                raise ValueError(f"blocks have no families (mugs and bottles do); leave families out, got {fam}")
        elif not fam or any(f not in allowed for f in fam) or len(set(fam)) != len(fam):
            raise ValueError(f"families must name {self.task} families among {', '.join(allowed)}; got {fam}")
        object.__setattr__(self, "families", fam)
        for name in ("set_size", "placement_tries", "scene_tries", "tmax"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
        if not isinstance(self.set_seed, int) or isinstance(self.set_seed, bool) or self.set_seed < 0:
            raise ValueError(f"set_seed must be an integer >= 0, got {self.set_seed!r}")
        for name in ("block_side", "coaster_radius", "coaster_height"):
            v = tuple(getattr(self, name))
            numbers = len(v) == 2 and all(isinstance(x, (int, float)) and math.isfinite(x) for x in v)
            if not numbers or not 0 < v[0] <= v[1]:
                raise ValueError(f"{name} must be a range (lo, hi) with 0 < lo <= hi (m), got {v}")
            object.__setattr__(self, name, (float(v[0]), float(v[1])))
        for name in ("xy_sigma", "workspace_xy"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a positive number (m), got {v!r}")
        if not (isinstance(self.spawn_gap, (int, float)) and math.isfinite(self.spawn_gap) and self.spawn_gap >= 0):
            raise ValueError(f"spawn_gap must be a number >= 0 (m), got {self.spawn_gap!r}")
        if not (isinstance(self.table_z, (int, float)) and math.isfinite(self.table_z)):
            raise ValueError(f"table_z must be a finite number (m), got {self.table_z!r}")
        if self.set_size < self.n_max:
            raise ValueError(f"set_size ({self.set_size}) must hold at least n_max ({self.n_max}) objects")

    @property
    def counts(self) -> tuple[int, int]:
        """``(n_min, n_max)``."""
        return self.n_min, self.n_max

    @property
    def n_slots(self) -> int:
        """Object slots of a scene: ``n_max`` task objects first, then the coasters of a bottles scene."""
        return self.n_max + (self.n_coasters if self.task == "bottles" else 0)

    @classmethod
    def original(cls, **changes) -> "SixdofConfig":
        """The authors' placement: objects float 5 mm above the table."""
        return cls(**{"spawn_gap": 0.005, **changes})

    def with_settings(self, assignments) -> "SixdofConfig":
        """A copy with ``FIELD=VALUE`` strings applied (the CLI's ``--set world.FIELD=VALUE``).

        A ``task=`` setting starts from that task's own counts and families (those of ``self`` were
        resolved for its task), which the other settings may then change.

        >>> SixdofConfig().with_settings(["task=mugs", "n_max=3"]).counts
        (1, 3)
        """
        from dataclasses import fields, replace

        from ..core.settings import apply_settings
        tasks = [a for a in assignments if a.partition("=")[0].strip() == "task"]
        base = self
        if tasks:
            task = tasks[-1].partition("=")[2].strip()
            keep = {f.name: getattr(self, f.name) for f in fields(self) if f.name not in ("task", "n_min", "n_max",
                                                                                         "families")}
            base = replace(type(self)(task=task), **keep) if task in TASKS else apply_settings(self, tasks)
        return apply_settings(base, [a for a in assignments if a not in tasks])
