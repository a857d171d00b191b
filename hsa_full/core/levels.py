"""HSA constraints: the level list ``[(z_i, d_i)]``, grids, index <-> offset, and the named presets.

A position level is :class:`hsa_full.core.design.PositionLevel` ``(z, d, samples)``: the crop size
``z`` (m, x y z), the sampling region ``d`` (candidates lie within ``+-d/2`` of the current focus
centre) and ``n = samples`` per axis.  Cell ``(i, j, k)`` of the ``n^3`` grid has the action
index ``(i n + j) n + k`` (rows x, columns y, channels z: the layout of the original's CNN output
maps) and the offset ``-d/2 + (idx + 0.5) d / n`` per axis, in world axes.  Level 1's focus is
``T_s^1`` (:attr:`HSALevels.centre`); level ``i + 1``'s is the cell chosen at level ``i``; the cell
chosen at the last level is the e.e. position.

Presets (numbers of the authors' parameter files; sizes in m):

============ ======================================================================== ============
preset       levels ``z`` (crop) / ``d`` (sampling) / samples                         outputs
============ ======================================================================== ============
``L1``       (.36 .36 .1375) / (.36 .36 .1375) / 64                                  4^9
``L12``      as L1 / 4, then (.09 .09 .2375) / (.09 .09 .09) / 16                     4^3 + 4^6
``L123``     as L12 / 4, then (.09 .09 .2375) / (.09 .09 .09) / 4, then z / .0225 / 4 3 x 4^3
``ideal``    = ``L123`` (the paper's table, column "Ideal")
``small``    ``L123`` with level 2 z = d = .06 and level 3 z = .06, d = .015 in x, y
``large``    ``L123`` with level 2 z = d = .12 and level 3 z = .12, d = .03 in x, y
``lookahead`` candidate crops (.90 .90 .2375), (.09 .09 .2375) x 2 around each candidate; d of L123
``deictic``  one lookahead level: (.09 .09 .2375) crops around 64^3 candidates     4^9 images
============ ======================================================================== ============

All start at ``T_s^1 = (0, 0, 0.06875)`` (the crop of level 1 spans z in [0, 0.1375]); the
hand-contents image crop is (.09 .09 .2375) at the e.e. pose.  The paper's table varies only the
x, y sizes; the depth sizes stay those of ``L123``.  ``lookahead36`` is ``lookahead`` with level-1
candidate crops of (.36 .36 .2375), L123's 0.56 cm per pixel instead of 1.4 (docs/upright.md, Lookahead).

>>> lv = level_preset("L123")
>>> lv.L, [lv.n_cells(i) for i in range(lv.L)], lv.outputs_per_decision, lv.leaf_actions
(3, [64, 64, 64], 192, 262144)
>>> [round(float(v), 5) for v in lv.offsets(1)[[0, -1], 0]]
[-0.03375, 0.03375]
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Callable

import numpy as np

from .design import PositionLevel, position_levels

VARIANTS = ("standard", "lookahead", "deictic")
"""The words of both halves (``hsa_theory.learners.VARIANTS`` less the ground MDP): ``standard`` images one
crop per level at the focus; ``lookahead`` one crop per candidate; ``deictic`` (Deictic Image Mapping) is
lookahead with a single level, every candidate of the workspace imaged at once."""
_TOL = 1e-9
ORIENTATION_AXES = ("approach", "binormal")
"""Hand axes an orientation level may turn about."""


def _vec(v, name: str) -> tuple[float, float, float]:
    t = tuple(float(x) for x in (v if np.ndim(v) else [v] * 3))
    if len(t) != 3 or not all(math.isfinite(x) and x > 0 for x in t):
        raise ValueError(f"{name} must be 3 positive sizes in m, got {list(t)}")
    return t  # type: ignore[return-value]


@dataclass(frozen=True)
class OrientationLevel:
    """An orientation-selecting level: ``samples`` angles about one hand axis, after the position levels."""

    z: tuple[float, float, float]
    """Crop size of the level's image (m)."""
    d: float
    """Angular range (rad): candidates lie within ``+-d/2`` of the current orientation."""
    samples: int
    """Number of angles; angle ``k`` is ``-d/2 + (k + 0.5) d / samples`` (no duplicated end point)."""
    place: int = 0
    """Place stages choose among this many fixed hand rotations instead (bottles: 3); 0 = the angles."""
    axis: str = "approach"
    """The hand axis the angles turn about (:data:`ORIENTATION_AXES`): ``approach`` (roll about the approach
    direction) or ``binormal`` (tilts the approach); approach, binormal, approach are the three Euler angles
    of a 6-DoF hand."""

    def n_actions(self, holding: bool) -> int:
        """Actions of this level for a grasp (hand empty) or a place (holding) stage."""
        return self.place if holding and self.place else self.samples

    def angles(self) -> np.ndarray:
        """The candidate angle offsets (rad)."""
        return -self.d / 2 + (np.arange(self.samples) + 0.5) * self.d / self.samples


@dataclass(frozen=True)
class HSALevels:
    """HSA constraints for standard or lookahead HSA (see the module doc for the conventions).

    Rejected: non-positive sizes, an image size below 1 pixel, a level-1 region ``d_1`` smaller than
    the workspace, and (standard HSA) a crop ``z_i`` smaller than its region ``d_i``.  Holes in the
    reachable lattice (``d_{i+1}`` smaller than a level-``i`` cell, as in the paper's "small"
    setting) are allowed and reported by :meth:`coverage`.
    """

    levels: tuple[PositionLevel, ...]
    """Position levels, coarse to fine."""
    centre: tuple[float, float, float] = (0.0, 0.0, 0.06875)
    """Position of the first sensor pose ``T_s^1`` (the workspace centre), m."""
    workspace: tuple[float, float, float] = (0.36, 0.36, 0.1375)
    """Size of the region the e.e. must reach, centred on ``centre`` (m); level 1's d must cover it."""
    hand_crop: tuple[float, float, float] = (0.09, 0.09, 0.2375)
    """Crop of the hand-contents image, taken at the e.e. pose when a grasp succeeds (m)."""
    image_px: int = 64
    """Pixels per image side (``n_x = n_y``)."""
    variant: str = "standard"
    """``standard``: level ``i`` images one crop ``z_i`` at the focus; ``lookahead``: one crop ``z_i`` per candidate;
    ``deictic``: lookahead with exactly one level (:data:`VARIANTS`)."""
    orientations: tuple[OrientationLevel, ...] = ()
    """Orientation levels after the position levels (none for upright pegs)."""
    name: str = field(default="", compare=False)
    """Preset name, for messages and pictures."""

    def __post_init__(self) -> None:
        if not self.levels:
            raise ValueError("HSA needs at least one position level")
        if self.variant not in VARIANTS:
            raise ValueError(f"variant must be one of {', '.join(VARIANTS)}, got {self.variant!r}")
        if (self.variant == "deictic") != (self.variant != "standard" and len(self.levels) == 1):
            raise ValueError("Deictic Image Mapping is lookahead with exactly one level: variant deictic takes one "
                             f"level and a one-level lookahead is variant deictic; got {self.variant} with "
                             f"{len(self.levels)} levels")
        if not isinstance(self.image_px, (int, np.integer)) or self.image_px < 1:
            raise ValueError(f"image size must be >= 1 pixel, got {self.image_px}")
        _vec(self.hand_crop, "hand-contents crop")
        ws = _vec(self.workspace, "workspace")
        if len(self.centre) != 3 or not all(math.isfinite(float(c)) for c in self.centre):
            raise ValueError(f"centre must be 3 finite numbers, got {list(self.centre)}")
        for i, lv in enumerate(self.levels, 1):
            z = _vec(lv.z, f"level {i} crop size z")
            d = _vec(lv.d, f"level {i} sampling region d")
            if not isinstance(lv.samples, (int, np.integer)) or lv.samples < 1:
                raise ValueError(f"level {i} samples per axis must be >= 1, got {lv.samples}")
            if self.variant == "standard" and any(zi < di - _TOL for zi, di in zip(z, d)):
                raise ValueError(f"level {i} crop z = {list(z)} m cannot show its sampling region d = {list(d)} m")
        d1 = self.levels[0].d
        if any(di < wi - _TOL for di, wi in zip(d1, ws)):
            raise ValueError(f"level 1 sampling region d = {list(d1)} m cannot cover the workspace {list(ws)} m")
        for o in self.orientations:
            _vec(o.z, "orientation level crop size z")
            if not (isinstance(o.samples, (int, np.integer)) and o.samples >= 1 and math.isfinite(o.d) and o.d > 0
                    and isinstance(o.place, (int, np.integer)) and o.place >= 0):
                raise ValueError(f"orientation level needs samples >= 1 and a positive range, got {o}")
            if o.axis not in ORIENTATION_AXES:
                raise ValueError(f"orientation level axis must be one of {', '.join(ORIENTATION_AXES)}, got {o.axis!r}")

    # ------------------------------------------------------------------ sizes and mappings
    @property
    def L(self) -> int:
        """Number of position levels."""
        return len(self.levels)

    @property
    def n_levels(self) -> int:
        """Decisions per overt stage: the position levels, then the orientation levels."""
        return len(self.levels) + len(self.orientations)

    def n_cells(self, level: int) -> int:
        """Actions of ``level`` (0-based): ``samples^3``."""
        return self.levels[level].samples ** 3

    @property
    def max_cells(self) -> int:
        return max(self.n_cells(i) for i in range(self.L))

    @property
    def outputs_per_decision(self) -> int:
        """Q-values a standard agent evaluates per overt stage."""
        return sum(self.n_cells(i) for i in range(self.L)) + sum(o.samples for o in self.orientations)

    @property
    def outputs_per_place_decision(self) -> int:
        """Q-values per place stage (differs where the orientation level has fixed place rotations)."""
        return sum(self.n_cells(i) for i in range(self.L)) + sum(o.n_actions(True) for o in self.orientations)

    def n_actions(self, level: int, holding: bool) -> int:
        """Actions of decision ``level`` (0-based; position levels first, then orientation levels)."""
        return self.n_cells(level) if level < self.L else self.orientations[level - self.L].n_actions(holding)

    @property
    def leaf_actions(self) -> int:
        """Distinct e.e. choices per overt stage."""
        return math.prod(self.n_cells(i) for i in range(self.L)) * math.prod(o.samples for o in self.orientations)

    @cached_property
    def _offsets(self) -> tuple[np.ndarray, ...]:
        out = []
        for lv in self.levels:
            o = lv.offsets()
            o.flags.writeable = False
            out.append(o)
        return tuple(out)

    def offsets(self, level: int) -> np.ndarray:
        """``(n^3, 3)`` offsets of ``level``'s cells from the focus centre, by action index (read-only)."""
        return self._offsets[level]

    def cell_of(self, level: int, index: int) -> tuple[int, int, int]:
        """Action index -> grid cell ``(i, j, k)``.

        >>> level_preset("L12").cell_of(1, 4095)
        (15, 15, 15)
        """
        n = self.levels[level].samples
        if not 0 <= index < n**3:
            raise ValueError(f"level {level} action index must be in 0..{n**3 - 1}, got {index}")
        return index // (n * n), (index // n) % n, index % n

    def index_of(self, level: int, offset) -> int:
        """The action index whose offset is nearest ``offset`` (per axis; clipped to the grid).

        >>> lv = level_preset("L1"); lv.index_of(0, lv.offsets(0)[12345])
        12345
        """
        lv = self.levels[level]
        n = lv.samples
        ijk = [min(n - 1, max(0, int(math.floor((float(o) + lv.d[a] / 2) / (lv.d[a] / n)))))
               for a, o in enumerate(offset)]
        return (ijk[0] * n + ijk[1]) * n + ijk[2]

    def leaf_position(self, indices) -> np.ndarray:
        """E.e. position reached by one action index per level."""
        p = np.array(self.centre, np.float64)
        for level, a in enumerate(indices):
            self.cell_of(level, int(a))
            p = p + self.offsets(level)[int(a)]
        return p

    def coverage(self) -> dict:
        """Reachable e.e. coordinates per axis: extent, finest spacing and largest hole (m)."""
        out = {}
        for a, axis in enumerate("xyz"):
            pos = np.array([self.centre[a]])
            for lv in self.levels:
                n = lv.samples
                off = -lv.d[a] / 2 + (np.arange(n) + 0.5) * lv.d[a] / n
                pos = (pos[:, None] + off[None, :]).ravel()
            pos = np.unique(np.round(pos, 12))
            gaps = np.diff(pos) if pos.size > 1 else np.array([0.0])
            out[axis] = {"min": float(pos.min()), "max": float(pos.max()),
                         "spacing": float(gaps.min()), "largest_hole": float(gaps.max())}
        return out

    # ------------------------------------------------------------------ kernel tables
    def offset_table(self) -> np.ndarray:
        """``(L, max_cells, 3)`` float64 offsets, zero-padded past each level's ``n_cells``."""
        t = np.zeros((self.L, self.max_cells, 3))
        for i in range(self.L):
            t[i, : self.n_cells(i)] = self.offsets(i)
        return t

    def cells_table(self) -> np.ndarray:
        """``(L,)`` int64 action counts."""
        return np.array([self.n_cells(i) for i in range(self.L)], np.int64)

    def crop_table(self) -> np.ndarray:
        """``(L + 1, 3)`` float64 crop sizes: the levels', then the hand-contents crop."""
        return np.array([lv.z for lv in self.levels] + [self.hand_crop], np.float64)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_rules(cls, workspace=(0.36, 0.36, 0.1375), precision=0.005625, samples=4,
                   largest_object: float = 0.0, **kw) -> "HSALevels":
        """Levels by the paper's rules (:func:`hsa_full.core.design.position_levels`), centred on ``centre``.

        >>> [lv.d[0] for lv in HSALevels.from_rules(largest_object=0.09).levels]
        [0.36, 0.09, 0.0225]
        """
        lv = position_levels(workspace, precision, samples, largest_object)
        ws = _vec(workspace, "workspace")
        kw.setdefault("centre", (0.0, 0.0, ws[2] / 2))
        return cls(levels=tuple(lv), workspace=ws, **kw)


_W = (0.36, 0.36, 0.1375)
_NEAR = (0.09, 0.09, 0.2375)


def _lv(z, d, n) -> PositionLevel:
    return PositionLevel(z=tuple(z), d=tuple(d), samples=n)


def _l123(z2: float, d2: float, z3: float, d3: float) -> tuple[PositionLevel, ...]:
    return (_lv(_W, _W, 4), _lv((z2, z2, _NEAR[2]), (d2, d2, 0.09), 4), _lv((z3, z3, _NEAR[2]), (d3, d3, 0.0225), 4))


_BOTTLE_CROPS = ((0.36, 0.36, 0.2375), (0.105, 0.105, 0.475), (0.105, 0.105, 0.475))
_BOTTLE_W = (0.36, 0.36, 0.1375)
GRASP_ORIENTATIONS = 60
"""Grasp angles of the bottles' orientation level (over 180 degrees about the approach axis)."""


_SIXDOF_W = (0.36, 0.36, 0.24)


def _sixdof() -> dict:
    """6-DoF pick-place (docs/sixdof.md, Levels): the paper's L = 6, 3 position levels of 6^3 cells with
    d_i = w / 6^(i-1) (1.7 x 1.7 x 1.1 mm at the last), then one level per Euler angle (approach, binormal,
    approach) at 3 degrees; 60 x 60 images, 36 cm then 9 cm crops (the earlier system's)."""
    d = [tuple(w / 6**i for w in _SIXDOF_W) for i in range(3)]
    z = [(0.36,) * 3, (0.09,) * 3, (0.09,) * 3]
    o = (0.09,) * 3
    return dict(levels=tuple(_lv(zi, di, 6) for zi, di in zip(z, d)), centre=(0.0, 0.0, 0.12), workspace=_SIXDOF_W,
                hand_crop=(0.24,) * 3, image_px=60,
                orientations=(OrientationLevel(z=o, d=2 * math.pi, samples=120),
                              OrientationLevel(z=o, d=math.pi, samples=60, axis="binormal"),
                              OrientationLevel(z=o, d=2 * math.pi, samples=120)))


def _bottles(samples: tuple[int, int, int], d: tuple) -> dict:
    lv = tuple(_lv(z, di, n) for z, di, n in zip(_BOTTLE_CROPS, d, samples))
    return dict(levels=lv, centre=(0.0, 0.0, 0.11875), workspace=_BOTTLE_W, hand_crop=(0.30, 0.30, 0.475),
                image_px=48, orientations=(OrientationLevel(z=(0.09, 0.09, 0.475), d=math.pi,
                                                            samples=GRASP_ORIENTATIONS, place=3),))


@dataclass(frozen=True)
class LevelPreset:
    """A named level list: its domain, one line for help texts, and the fields of its :class:`HSALevels`."""

    domain: str
    """``"upright"`` (pegs on disks), ``"bottles"`` (bottles on coasters) or ``"sixdof"`` (6-DoF pick-place)."""
    about: str
    build: Callable[[], dict]
    """The :class:`HSALevels` fields other than ``variant`` and ``name`` (built on use)."""
    variant: str = "standard"


LEVEL_PRESETS = {
    "L1": LevelPreset("upright", "one level of 64^3 cells", lambda: dict(levels=(_lv(_W, _W, 64),))),
    "L12": LevelPreset("upright", "4^3 then 16^3 cells",
                       lambda: dict(levels=(_lv(_W, _W, 4), _lv(_NEAR, (0.09, 0.09, 0.09), 16)))),
    "L123": LevelPreset("upright", "4^3 cells per level, 3 levels (the paper's; default)",
                        lambda: dict(levels=_l123(0.09, 0.09, 0.09, 0.0225))),
    "small": LevelPreset("upright", "L123 with smaller crops (the z-d table)",
                         lambda: dict(levels=_l123(0.06, 0.06, 0.06, 0.015))),
    "ideal": LevelPreset("upright", "L123 (the z-d table's ideal)", lambda: dict(levels=_l123(0.09, 0.09, 0.09, 0.0225))),
    "large": LevelPreset("upright", "L123 with larger crops (the z-d table)",
                         lambda: dict(levels=_l123(0.12, 0.12, 0.12, 0.03))),
    "lookahead": LevelPreset("upright", "lookahead HSA, 3 levels of 4^3 candidates",
                             lambda: dict(levels=(_lv((0.9, 0.9, 0.2375), _W, 4), _lv(_NEAR, (0.09, 0.09, 0.09), 4),
                                                  _lv(_NEAR, (0.0225,) * 3, 4))), "lookahead"),
    "lookahead36": LevelPreset("upright", "lookahead with 36 cm level-1 candidate crops (L123's 0.56 cm per pixel)",
                               lambda: dict(levels=(_lv((0.36, 0.36, 0.2375), _W, 4), _lv(_NEAR, (0.09, 0.09, 0.09), 4),
                                                    _lv(_NEAR, (0.0225,) * 3, 4))), "lookahead"),
    "deictic": LevelPreset("upright", "Deictic Image Mapping: one level, 64^3 candidates",
                           lambda: dict(levels=(_lv(_NEAR, _W, 64),)), "deictic"),
    # the authors' windows d_i = w / 4^(i-1) with 6 samples per axis (redundant: 708 outputs)
    "bottles": LevelPreset("bottles", "the authors' 6^3 cells per level, 708 outputs (default)",
                           lambda: _bottles((6, 6, 6), (_BOTTLE_W, (0.09, 0.09, 0.09), (0.0225,) * 3))),
    # the paper's non-redundant factorisation 96 = 4 * 4 * 6 cells per axis (404 outputs)
    "bottles404": LevelPreset("bottles", "the paper's non-redundant 4 x 4 x 6, 404 outputs",
                              lambda: _bottles((4, 4, 6), (_BOTTLE_W, tuple(w / 4 for w in _BOTTLE_W),
                                                           tuple(w / 16 for w in _BOTTLE_W)))),
    "sixdof": LevelPreset("sixdof", "6 levels: 3 of 6^3 cells, then approach, binormal, approach angles at 3 degrees",
                          _sixdof),
}
"""**The one table of level presets**: ``level_preset(name)``, :data:`PRESETS`, the trainers' checks and
the command line's choices and help all read it; a new preset is one entry here (its test:
``tests/full/test_full_levels.py``)."""
PRESETS = tuple(LEVEL_PRESETS)


def presets_of(domain: str) -> tuple[str, ...]:
    """The preset names of a domain, in table order.

    >>> presets_of("bottles")
    ('bottles', 'bottles404')
    """
    return tuple(n for n, p in LEVEL_PRESETS.items() if p.domain == domain)


def presets_help(domain: str | None = None) -> str:
    """``name (about), ...`` for a help text."""
    return ", ".join(f"{n} ({p.about})" for n, p in LEVEL_PRESETS.items() if domain in (None, p.domain))


def level_preset(name: str, **changes) -> HSALevels:
    """A named level list (:data:`LEVEL_PRESETS`); ``changes`` replace fields, e.g. ``image_px=32``."""
    if name not in LEVEL_PRESETS:
        raise ValueError(f"unknown HSA preset {name!r}; choose one of {', '.join(PRESETS)}")
    p = LEVEL_PRESETS[name]
    return replace(HSALevels(**p.build(), variant=p.variant, name=name), **changes)


def describe(lv: HSALevels) -> dict:
    """A plain summary of a level list: per-level z, d, grid, plus counts and coverage.

    >>> describe(level_preset("L12"))["outputs_per_decision"]
    4160
    """
    return {
        "preset": lv.name or "custom", "variant": lv.variant, "centre_m": list(lv.centre),
        "image_px": lv.image_px, "hand_crop_m": list(lv.hand_crop),
        "levels": [{"z_m": list(x.z), "d_m": list(x.d), "samples_per_axis": x.samples, "cells": x.samples**3}
                   for x in lv.levels],
        "orientation_levels": [{"z_m": list(o.z), "range_deg": math.degrees(o.d), "samples": o.samples,
                                "step_deg": math.degrees(o.d) / o.samples, "place": o.place, "axis": o.axis}
                               for o in lv.orientations],
        "outputs_per_decision": lv.outputs_per_decision, "outputs_per_place_decision": lv.outputs_per_place_decision,
        "leaf_actions": lv.leaf_actions,
        "coverage_m": lv.coverage(),
    }


def format_levels(r: dict) -> str:
    cm = lambda v: " x ".join(f"{x * 100:.4g}" for x in v)  # noqa: E731
    lines = [f"HSA preset {r['preset']} ({r['variant']}), T_s^1 at {cm(r['centre_m'])} cm, "
             f"{r['image_px']}x{r['image_px']} images, hand-contents crop {cm(r['hand_crop_m'])} cm"]
    for i, x in enumerate(r["levels"], 1):
        lines.append(f"  level {i}: z = {cm(x['z_m'])} cm, d = {cm(x['d_m'])} cm, "
                     f"{x['samples_per_axis']}^3 = {x['cells']:,} cells")
    for j, o in enumerate(r.get("orientation_levels", ()), len(r["levels"]) + 1):
        fixed = f"; place: {o['place']} fixed hand rotations" if o.get("place") else ""
        lines.append(f"  level {j}: z = {cm(o['z_m'])} cm, {o['samples']} angles over {o['range_deg']:.4g} degrees "
                     f"(step {o['step_deg']:.4g} degrees) about the {o.get('axis', 'approach')} axis{fixed}")
    place = r.get("outputs_per_place_decision", r["outputs_per_decision"])
    per = (f"{r['outputs_per_decision']:,} outputs per decision" if place == r["outputs_per_decision"] else
           f"{r['outputs_per_decision']:,} outputs per grasp decision, {place:,} per place decision")
    lines.append(f"  {per}, {r['leaf_actions']:,} leaf actions")
    for axis, c in r["coverage_m"].items():
        lines.append(f"  reach {axis}: {c['min'] * 1000:.4g} .. {c['max'] * 1000:.4g} mm, finest spacing "
                     f"{c['spacing'] * 1000:.4g} mm, largest hole {c['largest_hole'] * 1000:.4g} mm")
    return "\n".join(lines)
