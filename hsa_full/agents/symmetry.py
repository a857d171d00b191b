"""Exact symmetry augmentation: the groups, which networks they act on, and how they act on a minibatch.

A group element ``(k, f)`` turns the world by ``k`` quarter turns about the vertical axis through the
sensor pose after flipping world y (``f = 1``: ``y -> -y``).  Image row ``i`` is world x and column ``j``
world y (:mod:`hsa_full.core.sense`), so on an image it is ``torch.rot90(x.flip(-1) if f else x, k,
(-2, -1))``: a quarter turn takes x towards y.  On a position level's cell ``(i, j, k)`` of an ``n^3``
grid (rows x, columns y, channels z: the Q-map layout) it is the same map of ``(i, j)``, ``k`` kept.  On an
orientation level of ``s`` angles about a vertical approach axis it flips the angle (``theta -> -theta``:
index ``s - 1 - idx``) and then shifts it by a quarter turn (``s pi / (2 d)`` steps, modulo ``s``), which
needs that shift to be a whole number of steps and the range ``d`` to be a period of the hand
(``pi`` for the two-finger hand, which a half turn maps onto itself, or ``2 pi``).

Groups (:data:`GROUPS`): ``c4`` the four turns, ``d4`` those and the four reflections, ``d2`` the flips of x
and of y and the half turn (a subgroup of ``d4``: the symmetries of a hand that closes along world y).
Which networks each domain's rules let a group act on, and why, is :func:`plan` (docs/symmetry.md).

The bottles place networks have a symmetry of their own, the hand's half turn (:func:`place_plan`,
``place_symmetry=half_turn``): place rotations 0 and 2 differ by a half turn about the approach axis, so an
experience that placed with either is also one of the other, with the hand-contents image turned 180 degrees.

>>> p = plan("bottles", "d4", level_preset("bottles"))
>>> [m is not None for m in p.maps[3]], p.maps[3][0][1, :3].tolist()   # grasp angles turned a quarter: 30 steps
([True, False], [30, 31, 32])
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from ..core.levels import HSALevels, level_preset

__all__ = ["GROUPS", "SYMMETRIES", "PLACE_SYMMETRIES", "Plan", "plan", "HalfTurn", "place_plan", "compose", "cell_map",
           "angle_map", "transform_images", "turn_hands"]

GROUPS: dict[str, tuple[tuple[int, int], ...]] = {
    "none": ((0, 0),),
    "d2": ((0, 0), (2, 0), (0, 1), (2, 1)),
    "c4": ((0, 0), (1, 0), (2, 0), (3, 0)),
    "d4": tuple((k, f) for f in (0, 1) for k in range(4)),
}
"""Each group's elements ``(quarter turns, flip of y)``, the identity first."""
SYMMETRIES = tuple(GROUPS)
PLACE_SYMMETRIES = ("none", "half_turn")
"""Values of ``place_symmetry``: ``half_turn`` augments the bottles place networks by the hand's half turn."""

_UPRIGHT_HAND = ("the upright hand closes along world y, so a quarter turn changes which pegs a grasp holds and hits; "
                 "use symmetry=d2 (the flips of x and y), under which its rules are invariant")
_SIXDOF_VIEWS = ("the 6-DoF sense images hold side views from +x and +y only: a turn about z or a flip of x or y "
                 "maps them to views from -x or -y that no channel holds, so no position level can be augmented")


def matrix(e: tuple[int, int]) -> np.ndarray:
    """The 2 x 2 integer matrix of element ``e`` acting on world ``(x, y)``.

    >>> matrix((1, 0)).tolist(), matrix((0, 1)).tolist()
    ([[0, -1], [1, 0]], [[1, 0], [0, -1]])
    """
    k, f = e
    r = np.linalg.matrix_power(np.array([[0, -1], [1, 0]]), k)
    return r @ np.diag([1, -1]) if f else r


def compose(a: tuple[int, int], b: tuple[int, int]) -> tuple[int, int]:
    """The element ``a b`` (``b`` first).

    >>> compose((1, 0), (0, 1)), compose((0, 1), (1, 0))
    ((1, 1), (3, 1))
    """
    m = matrix(a) @ matrix(b)
    for e in GROUPS["d4"]:
        if np.array_equal(matrix(e), m):
            return e
    raise AssertionError(m)


def cell_map(n: int, group: tuple[tuple[int, int], ...]) -> np.ndarray:
    """``(|G|, n^3)``: the index of cell ``a``'s image under each element, for an ``n^3`` grid (index
    ``(i n + j) n + k``).  Built by moving an index grid exactly as :func:`transform_images` moves images."""
    idx = torch.arange(n**3).reshape(1, n, n, n).permute(0, 3, 1, 2)    # (1, z, x, y): an image with n channels
    out = np.empty((len(group), n**3), np.int64)
    for g, e in enumerate(group):
        moved = transform_images(idx, np.array([g]), group)[0].permute(1, 2, 0).reshape(-1).numpy()
        out[g, moved] = np.arange(n**3)     # the cell now at position p came from cell moved[p]
    return out


def angle_map(s: int, d: float, group: tuple[tuple[int, int], ...]) -> np.ndarray | None:
    """``(|G|, s)``: each element's map of ``s`` angles over a range ``d`` about a vertical axis, or None where
    the grid does not allow it (a quarter or half turn that is no whole number of steps, or a range that is
    not a period of the two-finger hand).

    >>> angle_map(60, math.pi, GROUPS["d4"])[[1, 4], :2].tolist()
    [[30, 31], [59, 58]]
    >>> angle_map(45, math.pi, GROUPS["c4"]) is None     # a quarter turn is 22.5 steps
    True
    """
    if not any(math.isclose(d, p) for p in (math.pi, 2 * math.pi)):
        return None
    out = np.empty((len(group), s), np.int64)
    for g, (k, f) in enumerate(group):
        steps = k * s * (math.pi / 2) / d
        if k and not math.isclose(steps, round(steps)):
            return None
        idx = np.arange(s)
        out[g] = ((s - 1 - idx if f else idx) + round(steps)) % s
    return out


@dataclass(frozen=True)
class Plan:
    """The networks one run augments: ``maps[level][h]`` (``h`` 0 grasp, 1 place) is the ``(|G|, actions)``
    action map of that network, or None where it is not augmented; ``notes`` says which and why."""

    name: str
    group: tuple[tuple[int, int], ...]
    maps: tuple[tuple[np.ndarray | None, np.ndarray | None], ...]
    notes: tuple[str, ...]

    def summary(self) -> str:
        """One line: the group and the networks it acts on."""
        if self.name == "none":
            return "symmetry none: no augmentation"
        on = [f"L{lv + 1} {'grasp' if h == 0 else 'place'}" for lv, pair in enumerate(self.maps)
              for h, m in enumerate(pair) if m is not None]
        return "; ".join((f"symmetry {self.name} ({len(self.group)} elements) augments {', '.join(on)}",) + self.notes)


def plan(domain: str, symmetry: str, levels: HSALevels, variant: str = "standard") -> Plan:
    """Which networks of a run ``symmetry`` augments, with their action maps; ValueError (one line) where the
    group is unknown or the domain's rules break it, so that nothing would be augmented correctly.

    Upright pegs: every position level, grasp and place, under ``d2`` (the hand-contents image and the peg's
    offset in the hand move with the scene).  Bottles: the grasp networks of every position level and the
    grasp angles (60 over 180 degrees), under any group; the place networks are not augmented (their hand
    rotations are fixed in the world, two approaching along +x, and their hand-contents image is taken in the
    hand frame).  6-DoF: refused.  Every level of a stage must map onto itself, since a level's target depends on
    the choices of the levels after it: position levels with crops and sampling regions square in x, y (crops are
    centred on the sensor pose by construction), angle grids that the group's turns shift by whole steps.

    >>> plan("upright", "d2", level_preset("L123")).summary()[:61]
    'symmetry d2 (4 elements) augments L1 grasp, L1 place, L2 gras'
    >>> plan("upright", "d4", level_preset("L123"))
    Traceback (most recent call last):
    ...
    ValueError: symmetry=d4 cannot be served on upright: the upright hand closes along world y, so a quarter turn changes which pegs a grasp holds and hits; use symmetry=d2 (the flips of x and y), under which its rules are invariant
    """
    if symmetry not in GROUPS:
        raise ValueError(f"symmetry must be one of {', '.join(SYMMETRIES)}, got {symmetry!r}")
    group = GROUPS[symmetry]
    none = tuple((None, None) for _ in range(levels.n_levels))
    if symmetry == "none":
        return Plan("none", group, none, ())
    why = None
    if variant != "standard":
        why = (f"variant {variant}'s critics score crops centred on candidate cells, not on the sensor pose; "
               "augmentation is built for standard HSA's Q-maps")
    elif domain == "sixdof":
        why = _SIXDOF_VIEWS
    elif domain == "upright" and symmetry != "d2":
        why = _UPRIGHT_HAND
    for lv, x in enumerate(levels.levels):
        if not why and not (math.isclose(x.z[0], x.z[1]) and math.isclose(x.d[0], x.d[1])):
            why = (f"level {lv + 1}'s crop or sampling region is not square in x, y (the levels above it would "
                   "learn targets that depend on its choices)")
    for j, o in enumerate(levels.orientations, levels.L + 1):
        if not why and (o.axis != "approach" or angle_map(o.samples, o.d, group) is None):
            why = f"the angles of level {j} do not map onto themselves under {symmetry}"
    if why:
        raise ValueError(f"symmetry={symmetry} cannot be served on {domain}: {why}")
    maps = [(cell_map(x.samples, group),) * 2 for x in levels.levels]
    maps += [(angle_map(o.samples, o.d, group), None) for o in levels.orientations]   # grasp angles only
    notes = ()
    if domain == "bottles":   # its place networks learn from place stages alone: leaving them out is exact
        maps = [(grasp, None) for grasp, _ in maps]
        notes = ("place networks not augmented: the place hand rotations are fixed in the world and the "
                 "hand-contents image is taken in the hand frame",)
    return Plan(symmetry, group, tuple(maps), notes)


def transform_images(x: torch.Tensor, elements: np.ndarray, group: tuple[tuple[int, int], ...]) -> torch.Tensor:
    """A batch ``x (B, C, H, W)`` with sample ``b`` moved by element ``group[elements[b]]``, every channel alike:
    one ``flip``/``rot90`` per element over its samples (at most 8 calls), not one per sample.

    >>> x = torch.arange(4.0).reshape(1, 1, 2, 2)      # x[0, 0] = [[0, 1], [2, 3]]: rows x, columns y
    >>> transform_images(x, np.array([1]), GROUPS["c4"])[0, 0].tolist()   # a quarter turn: x -> y
    [[1.0, 3.0], [0.0, 2.0]]
    """
    out = x.clone()
    for g, (k, f) in enumerate(group):
        if not (k or f):
            continue
        rows = np.flatnonzero(elements == g)
        if not rows.size:
            continue
        t = torch.from_numpy(rows).to(x.device)
        y = x[t]
        if f:
            y = y.flip(-1)
        if k:
            y = torch.rot90(y, k, (-2, -1))
        out[t] = y
    return out


@dataclass(frozen=True)
class HalfTurn:
    """The hand's half turn on the bottles place networks: ``partner[k]`` is the place rotation that equals rotation
    ``k`` followed by a half turn about the hand's approach axis, -1 where the set holds none (top-down); ``hand``
    is the index of the hand-contents image among the place networks' input channels."""

    partner: np.ndarray
    hand: int

    @property
    def turnable(self) -> np.ndarray:
        """``(rotations,)`` bool: the place rotations whose experiences the half turn may act on."""
        return self.partner >= 0

    def summary(self) -> str:
        """One line: what the half turn acts on."""
        pairs = ", ".join(f"{k} <-> {j}" for k, j in enumerate(self.partner) if 0 <= k < j)
        return (f"place_symmetry half_turn augments every place network: the hand-contents image turned 180 degrees, "
                f"place rotations {pairs}, on the experiences of stages that placed with one of them")


def place_plan(domain: str, place_symmetry: str, levels: HSALevels, variant: str = "standard") -> HalfTurn | None:
    """The half turn the place networks of a run are augmented by (None for ``none``); ValueError (one line) where
    the domain has no pair of place rotations it relates.

    Only bottles qualify: their place rotations are fixed hand poses, two of them a half turn apart about the
    approach axis, and their hand-contents image is taken in the hand frame, so grasping the same bottle at yaw
    ``theta + pi`` turns that image by 180 degrees and the grip by ``Rz(pi)`` (docs/symmetry.md, the hand's half
    turn).  The pairs come from the world's own :data:`~hsa_full.bottles.world.PLACE_ROTATIONS`.

    >>> hp = place_plan("bottles", "half_turn", level_preset("bottles"))
    >>> hp.partner.tolist(), hp.turnable.tolist(), hp.hand
    ([2, -1, 0], [True, False, True], 1)
    >>> place_plan("upright", "half_turn", level_preset("L123"))
    Traceback (most recent call last):
    ...
    ValueError: place_symmetry=half_turn cannot be served on upright: it pairs place rotations a half turn of the hand apart, which only the bottles place rotations are
    """
    if place_symmetry not in PLACE_SYMMETRIES:
        raise ValueError(f"place_symmetry must be one of {', '.join(PLACE_SYMMETRIES)}, got {place_symmetry!r}")
    if place_symmetry == "none":
        return None
    why = None
    if domain != "bottles":
        why = "it pairs place rotations a half turn of the hand apart, which only the bottles place rotations are"
    elif variant != "standard":
        why = f"variant {variant} has no place rotation level"
    elif not math.isclose(levels.hand_crop[0], levels.hand_crop[1]):
        why = "the hand-contents crop is not square in x, y, so a half turn does not map its image onto itself"
    if why:
        raise ValueError(f"place_symmetry={place_symmetry} cannot be served on {domain}: {why}")
    from ..bottles.world import BottlesBatch, PLACE_ROTATIONS
    turned = [R @ np.diag([-1.0, -1.0, 1.0]) for R in PLACE_ROTATIONS]
    partner = np.array([next((j for j, Q in enumerate(PLACE_ROTATIONS) if np.array_equal(T, Q)), -1) for T in turned])
    return HalfTurn(partner, BottlesBatch.channels[1].index(1))


def turn_hands(x: torch.Tensor, actions: np.ndarray, turn: np.ndarray, half: HalfTurn, orientation: bool
               ) -> tuple[torch.Tensor, np.ndarray]:
    """A place minibatch ``x (B, C, P, P)`` and its ``actions (B,)`` with the samples where ``turn`` is set moved by the
    half turn: their hand-contents channel turned 180 degrees (the scene channel kept) and, at the orientation level
    (``orientation``), their rotation replaced by its partner; a position level's cell is kept.

    >>> hp = place_plan("bottles", "half_turn", level_preset("bottles"))
    >>> x = torch.arange(8.0).reshape(1, 2, 2, 2)
    >>> y, a = turn_hands(x, np.array([0]), np.array([True]), hp, orientation=True)
    >>> y[0, 0].tolist(), y[0, 1].tolist(), a.tolist()
    ([[0.0, 1.0], [2.0, 3.0]], [[7.0, 6.0], [5.0, 4.0]], [2])
    """
    rows = np.flatnonzero(turn)
    if not rows.size:
        return x, actions
    out = x.clone()
    t = torch.from_numpy(rows).to(x.device)
    out[t, half.hand] = torch.rot90(x[t, half.hand], 2, (-2, -1))
    if orientation:
        actions = actions.copy()
        moved = half.partner[actions[rows]]
        if (moved < 0).any():
            raise ValueError("a sample marked for the half turn placed with a rotation that has no partner")
        actions[rows] = moved
    return out, actions
