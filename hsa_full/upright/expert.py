"""A scripted expert for upright pegs on disks, reading the true scene (not the images).

At each overt stage it picks a target e.e. position - grasp: the first unplaced peg (row order)
with a collision-free hand height that puts its top-centre in the closing region; place: the first
unoccupied disk accepting the held peg 5 mm above the disk top - checks the target at the lattice
point that HSA can actually reach, and at each level chooses the cell nearest the target.  It gives
an upper reference for learners, the pictures' selected cells, and an end-to-end test of the world.

>>> import numpy as np
>>> from hsa_full.upright.world import Batch
>>> w = Batch(8, "L123"); w.reset(np.random.default_rng(1))
>>> while not w.done.all():
...     _ = w.step(expert_actions(w))
>>> w.placed().tolist()
[1, 2, 2, 2, 2, 2, 2, 2]
"""
from __future__ import annotations

import numpy as np

from . import shapes
from ..core.expert import descend
from ..core.levels import HSALevels
from .gripper import FINGER_DEPTH, collides, pegs_in_hand, place_target
from .scene import DISK, KIND, LINK, PEG, PRESENT, PRM, ROLE, X, Y, Z
from .world import Batch


def _height(objs, o) -> float:
    return float(shapes.height(int(objs[o, KIND]), objs[o, PRM:PRM + shapes.N_PARAMS]))


def grasp_centre(w: Batch, b: int) -> np.ndarray | None:
    """A reachable hand centre that grasps an unplaced peg of scene ``b``, or ``None``."""
    objs, table = w.objs[b], w.phys.table_z
    for o in range(objs.shape[0]):
        if objs[o, ROLE] != PEG or objs[o, PRESENT] <= 0 or objs[o, LINK] >= 0:
            continue
        top = objs[o, Z] + _height(objs, o)
        lo, hi = max(top - FINGER_DEPTH, table + FINGER_DEPTH), top + FINGER_DEPTH
        for z in np.linspace(lo + 0.003, hi - 0.003, 12):
            _, p = descend(w.levels, (objs[o, X], objs[o, Y], z))
            if not collides(objs, p[0], p[1], p[2], table) and pegs_in_hand(objs, p[0], p[1], p[2]) == o:
                return p
    return None


def place_centre(w: Batch, b: int) -> np.ndarray | None:
    """A reachable hand centre that places the held peg of scene ``b`` on a free disk, or ``None``."""
    objs, k, g = w.objs[b], int(w.held[b]), w.grip[b]
    for d in range(objs.shape[0]):
        if objs[d, ROLE] != DISK or objs[d, PRESENT] <= 0 or objs[d, LINK] >= 0:
            continue
        base = objs[d, Z] + _height(objs, d) + 0.005
        _, p = descend(w.levels, (objs[d, X] - g[0], objs[d, Y] - g[1], base - g[2]))
        if place_target(objs, k, p[0] + g[0], p[1] + g[1], p[2] + g[2], w.phys.place_below,
                        w.phys.place_above) == d:
            return p
    return None


def target(w: Batch, b: int) -> np.ndarray:
    """The expert's e.e. target for scene ``b``'s current overt stage (the workspace centre if none works)."""
    p = grasp_centre(w, b) if w.held[b] < 0 else place_centre(w, b)
    return np.array(w.levels.centre) if p is None else p


def expert_actions(w: Batch) -> np.ndarray:
    """One action index per scene at its current level."""
    out = np.zeros(w.n_scenes, np.int64)
    for b in range(w.n_scenes):
        if w.done[b]:
            continue
        lv = int(w.level[b])
        out[b] = w.levels.index_of(lv, target(w, b) - w.focus[b])
    return out


def expert_returns(levels: HSALevels | str = "L123", scenes: int = 500, seed: int = 0) -> np.ndarray:
    """The expert's return per scene over ``scenes`` scenes drawn from ``seed``: what a level list lets an agent
    that sees the true scene reach (a reference, not a proven optimum: the expert takes the first peg and disk
    that work).  Scenes are drawn in row order, so every list meets the same scenes.

    >>> r = expert_returns("large", scenes=8, seed=1)
    >>> r.tolist(), bool(expert_returns("small", scenes=8, seed=1).mean() < r.mean())
    ([4.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0, 4.0], True)
    """
    if not isinstance(scenes, (int, np.integer)) or scenes < 1:
        raise ValueError(f"scenes must be an integer >= 1, got {scenes!r}")
    w = Batch(int(scenes), levels)
    w.reset(np.random.default_rng(seed))
    total = np.zeros(w.n_scenes)
    while not w.done.all():
        total += w.step(expert_actions(w))
    return total


def random_first_grasp(levels: HSALevels | str = "L123", scenes: int = 400_000, seed: int = 0,
                       chunk: int = 10_000) -> tuple[float, float]:
    """Share of scenes whose first grasp succeeds when every level's cell is drawn uniformly, as at epsilon = 1
    (the start of every run), and its binomial standard error: how sparse a levels list's first positive
    targets are, beside what :func:`expert_returns` says the list allows (400,000 scenes: a standard error of about
    0.009 %).  Scenes are drawn ``chunk`` at a time (each holds its images); one ``seed`` draws the same scenes
    and cell indices for every levels list, so that two lists' rates differ by less noise than their errors say.

    >>> p, se = random_first_grasp("ideal", scenes=20_000)
    >>> 0.002 < p < 0.005 and se < 0.0005
    True
    """
    if int(scenes) < 1:
        raise ValueError(f"scenes must be >= 1, got {scenes!r}")
    rng, hits, left = np.random.default_rng(seed), 0, int(scenes)
    while left > 0:
        b = Batch(min(chunk, left), levels)
        b.reset(rng)
        for lv in range(b.levels.L):
            r = b.advance(rng.integers(0, b.levels.n_cells(lv), b.n_scenes))
        hits, left = hits + int((r > 0).sum()), left - b.n_scenes
    p = hits / scenes
    return p, float(np.sqrt(p * (1 - p) / scenes))
