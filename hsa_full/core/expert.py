"""What every domain's scripted expert shares: the greedy descent of the levels and the per-decision loop.

An expert reads the true scene, plans an e.e. target at the first decision of each overt stage and then
takes, level by level, the action of the plan.  :func:`descend` finds the cells nearest a target;
:class:`PlanningExpert` is the loop (bottles, 6-DoF), a subclass says how to plan and what a plan
chooses at each level.

>>> from hsa_full.core.levels import level_preset
>>> acts, reached = descend(level_preset("L123"), (0.0, 0.0, 0.05))
>>> len(acts)
3
"""
from __future__ import annotations

import numpy as np

from .levels import HSALevels


def descend(levels: HSALevels, target, start_level: int = 0, focus=None) -> tuple[list[int], np.ndarray]:
    """Greedy nearest-cell indices from ``start_level`` and the e.e. position they reach."""
    f = np.array(levels.centre if focus is None else focus, np.float64)
    idx = []
    for lv in range(start_level, levels.L):
        a = levels.index_of(lv, np.asarray(target) - f)
        idx.append(a)
        f = f + levels.offsets(lv)[a]
    return idx, f


class PlanningExpert:
    """Plans per scene and overt stage (:meth:`plan`, at level 0), then takes the plan's action at each level.

    ``world`` is a domain's batch; ``plans[b]`` is scene ``b``'s current plan (``None``: no plan works).
    """

    def __init__(self, world):
        self.w = world
        self.plans: dict[int, object] = {}

    def plan(self, b: int):
        """Scene ``b``'s plan for its current overt stage, or ``None`` where none is found."""
        raise NotImplementedError

    def action(self, plan, b: int, level: int) -> int:
        """The action that ``plan`` takes at decision ``level`` of scene ``b``."""
        raise NotImplementedError

    def actions(self) -> np.ndarray:
        """One action per scene for the current decision (random-free; 0 where no plan exists)."""
        w = self.w
        out = np.zeros(w.n_scenes, np.int64)
        for b in range(w.n_scenes):
            if w.done[b]:
                continue
            lv = int(w.level[b])
            if lv == 0:
                self.plans[b] = self.plan(b)
            plan = self.plans.get(b)
            if plan is not None:
                out[b] = self.action(plan, b, lv)
        return out
