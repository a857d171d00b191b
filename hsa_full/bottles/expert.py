"""A scripted expert for bottles on coasters, reading the true scene (not the images).

At the first decision of each overt stage it plans a hand pose - grasp: for each unplaced bottle in
slot order, a few poses across its body (a lying bottle: hand x along its axis at 30-60 % of its
length, the fingers' tips just above the table; an upright one: from above, the palm just over its
top) - and keeps the first whose **lattice point** (the pose HSA can reach: nearest cell at each
level, nearest angle) passes the world's own grasp test and is not too low; place: the first
unoccupied coaster and place rotation that stand the bottle upright, origin over the coaster's
centre, bottom 4 mm above its top, checked at the lattice point by the world's place test.  Each
level then takes the cell nearest the plan.  It is an upper reference for learners, the pictures'
selected cells, and an end-to-end test that the world's rules can be met from its action lattice.

>>> import numpy as np
>>> from hsa_full.bottles.world import BottlesBatch
>>> from hsa_full.bottles.config import BottlesConfig
>>> w = BottlesBatch(4, world=BottlesConfig(set_size=16)); w.reset(np.random.default_rng(3))
>>> ex = Expert(w)
>>> while not w.done.all():
...     _ = w.step(ex.actions())
>>> bool((w.placed() >= 1).all())
True
"""
from __future__ import annotations

import math

import numpy as np

from ..core.expert import PlanningExpert, descend
from ..core.rotations import rz
from .world import PLACE_ROTATIONS, BottlesBatch


def nearest_angle(angles: np.ndarray, theta: float) -> int:
    """Index of the grasp angle nearest ``theta``, angles taken modulo 180 degrees (a two-finger grasp's symmetry)."""
    d = (theta - angles + math.pi / 2) % math.pi - math.pi / 2
    return int(np.argmin(np.abs(d)))


class Expert(PlanningExpert):
    """Plans per scene and overt stage, then descends the levels (module doc); a plan is ``(target, orientation)``."""

    def __init__(self, world: BottlesBatch):
        super().__init__(world)

    def _lattice(self, target) -> tuple[list[int], np.ndarray]:
        return descend(self.w.levels, target)

    def _grasp_plan(self, b: int):
        w = self.w
        s, o = w.scenes, w.objects
        for k in range(w.world.n_bottles):
            if not s["present"][b, k] or s["link"][b, k] >= 0:
                continue
            Ro, po = s["rot"][b, k], s["pos"][b, k]
            bb = o.bbox[s["obj"][b, k]]
            a = Ro[:, 2]
            cands = []
            if a[2] > math.cos(math.radians(3)):
                top = po[2] + bb[2, 1]
                for dz in (0.0, 0.004, 0.008):
                    for theta in (0.0, math.pi / 4, -math.pi / 4, math.pi / 2 - 0.01):
                        cands.append((np.array([po[0], po[1], top - 0.0375 + 0.002 + dz]), theta))
            else:
                theta = math.atan2(a[1], a[0])
                for f in (0.4, 0.3, 0.5, 0.6):
                    q = po + (bb[2, 0] + f * (bb[2, 1] - bb[2, 0])) * a
                    for cz in (max(q[2] + 0.005, w.world.table_z + 0.0395), q[2] + 0.015):
                        cands.append((np.array([q[0], q[1], cz]), theta))
            for c, theta in cands:
                _, cl = self._lattice(c)
                ia = nearest_angle(w.angles, theta)
                if w.grasp_check(b, rz(float(w.angles[ia])), cl) == k and not w.too_low(b, k, cl):
                    return cl, ia
        return None

    def _place_plan(self, b: int):
        w = self.w
        s, o = w.scenes, w.objects
        k = int(w.held[b])
        zmin = o.bbox[s["obj"][b, k], 2, 0]
        for j, _, top in w.free_coasters(b):
            target = np.array([s["pos"][b, j, 0], s["pos"][b, j, 1], top + 0.004 - zmin])
            for r, Rp in enumerate(PLACE_ROTATIONS):
                if (Rp @ w.grip_rot[b])[2, 2] < math.cos(math.radians(w.world.place_angle_deg)):
                    continue
                _, cl = self._lattice(target - Rp @ w.grip_pos[b])
                if w.place_check(b, Rp, cl)[0] == j:
                    return cl, r
        return None

    def plan(self, b: int):
        return self._place_plan(b) if self.w.holding[b] else self._grasp_plan(b)

    def action(self, plan, b: int, level: int) -> int:
        target, orient = plan
        return self.w.levels.index_of(level, target - self.w.focus[b]) if level < self.w.levels.L else orient
