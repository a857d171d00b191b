"""Upright pegs on disks, many scenes at once: the batched sense-move-effect MDP with HSA constraints.

:class:`Batch` holds ``B`` scenes as public, preallocated arrays and steps them with numba
kernels; :class:`hsa_full.upright.env.UprightPegsEnv` is a one-scene face over the same kernels.

State arrays (``B`` scenes, ``N = n_pegs + n_disks`` rows, ``P = image_px``):

=============== ===================== ===============================================================
array           dtype, shape          meaning
=============== ===================== ===============================================================
``objs``        float64 (B, N, 13)    object tables (:mod:`hsa_full.upright.scene`)
``held``        int64 (B,)            row of the peg in hand, -1 when empty (the e.e. status)
``grip``        float64 (B, 3)        held peg's base relative to the hand centre (its pose in the hand)
``t``           int64 (B,)            overt stages done, ``0 .. tmax``; ``t == tmax`` is terminal
``level``       int64 (B,)            current HSA level, 0-based
``focus``       float64 (B, 3)        centre of the current level's crop (``T_s`` position)
``images``      float32 (B, 2, P, P)  channel 0: current sense image; channel 1: hand-contents image
                                      (taken at the last successful grasp; zeros when the hand is empty)
=============== ===================== ===============================================================

A grasp agent feeds ``images[:, :1]``, a place agent ``images[:, :2]`` (the original's 1- and
2-channel inputs).  Image row ``i`` is world x, column ``j`` world y, both increasing.

A step takes one action index per scene: at a level below the last it moves the focus to the
chosen cell (reward 0); at the last level the chosen cell is the e.e. position, move-effect runs
(grasp if the hand is empty, else place), ``t`` advances and the focus returns to level 1.  An index
beyond a level's ``n_cells`` (only possible where levels differ in size, e.g. ``L12``) is taken
modulo ``n_cells``.  Rows that reached ``tmax`` are left unchanged (reward 0) until reset.

>>> import numpy as np
>>> w = Batch(4, "L123")
>>> w.reset(np.random.default_rng(0))
>>> w.images.shape, w.level.tolist()
((4, 2, 64, 64), [0, 0, 0, 0])
>>> r = w.step(np.zeros(4, np.int64)); w.level.tolist()
[1, 1, 1, 1]
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..core.batch import BatchBase
from ..core.levels import HSALevels, level_preset
from ..core.sense import check_size
from .config import WorldConfig
from .gripper import move_effect
from .heightmap import analytic_heightmap, analytic_heightmaps
from .scene import LINK, N_FIELDS, PEG, PRESENT, ROLE, sample_rows, sampler_args


@njit(cache=True)
def advance(objs, held, grip, t, level, focus, actions, offsets, n_cells, crops, centre, tmax, phys,
            images, rewards) -> None:
    """Apply one action per scene (see the module doc); writes ``rewards (B,)``, renders nothing."""
    L = n_cells.shape[0]
    for b in range(objs.shape[0]):
        rewards[b] = 0.0
        if t[b] >= tmax:
            continue
        lv = level[b]
        a = actions[b] % n_cells[lv]
        x = focus[b, 0] + offsets[lv, a, 0]
        y = focus[b, 1] + offsets[lv, a, 1]
        z = focus[b, 2] + offsets[lv, a, 2]
        if lv < L - 1:
            focus[b, 0], focus[b, 1], focus[b, 2] = x, y, z
            level[b] = lv + 1
        else:
            rewards[b] = move_effect(objs[b], held, grip, b, x, y, z, crops[L], phys, images[b, 1])
            t[b] += 1
            level[b] = 0
            focus[b, 0], focus[b, 1], focus[b, 2] = centre[0], centre[1], centre[2]


@njit(cache=True)
def observe(objs, level, focus, crops, phys, images) -> None:
    """Render every scene's current sense image into ``images[:, 0]``."""
    for b in range(objs.shape[0]):
        c = crops[level[b]]
        analytic_heightmap(objs[b], focus[b, 0], focus[b, 1], focus[b, 2], c[0], c[1], c[2], phys.image_table_z,
                  phys.square, images[b, 0])


@njit(cache=True)
def reset_rows(rng, objs, held, grip, t, level, focus, images, rows, centre, n_pegs, peg_r, peg_h, disk_r,
               disk_h, half, tries, z0) -> None:
    """Draw new scenes for ``rows`` (in that order, from ``rng``) and clear their hand and HSA state."""
    sample_rows(rng, objs, rows, n_pegs, peg_r, peg_h, disk_r, disk_h, half, tries, z0)
    for b in rows:
        held[b] = -1
        grip[b, :] = 0.0
        t[b] = 0
        level[b] = 0
        focus[b, 0], focus[b, 1], focus[b, 2] = centre[0], centre[1], centre[2]
        images[b, 1] = 0.0


class Batch(BatchBase):
    """``B`` scenes of upright pegs on disks under HSA constraints, stepped together (module doc)."""

    def __init__(self, n_scenes: int, levels: HSALevels | str = "L123", world: WorldConfig | None = None):
        if not isinstance(n_scenes, (int, np.integer)) or n_scenes < 1:
            raise ValueError(f"number of scenes must be >= 1, got {n_scenes!r}")
        self.levels = level_preset(levels) if isinstance(levels, str) else levels
        if self.levels.orientations:
            raise ValueError("upright pegs on disks selects positions only; drop the orientation levels")
        self.world = WorldConfig() if world is None else world
        self.phys = self.world.physics()
        B, N, P = int(n_scenes), self.world.n_objects, self.levels.image_px
        self.objs = np.zeros((B, N, N_FIELDS))
        self.held = np.full(B, -1, np.int64)
        self.grip = np.zeros((B, 3))
        self.t = np.full(B, self.world.tmax, np.int64)
        self.level = np.zeros(B, np.int64)
        self.centre = np.array(self.levels.centre, np.float64)
        self.focus = np.tile(self.centre, (B, 1))
        self.images = np.zeros((B, 2, P, P), np.float32)
        self.rewards = np.zeros(B)
        self.offsets = self.levels.offset_table()
        self.n_cells = self.levels.cells_table()
        self.crops = self.levels.crop_table()
        self._sampler = sampler_args(self.world)

    def placed(self) -> np.ndarray:
        """Pegs standing on a disk, per scene."""
        o = self.objs
        return ((o[..., ROLE] == PEG) & (o[..., PRESENT] > 0) & (o[..., LINK] >= 0)).sum(axis=1)

    def reset(self, rng: np.random.Generator, rows=None) -> None:
        """New seeded scenes for ``rows`` (default all, drawn in row order) and their first images."""
        rows = self._reset_rows(rng, rows)
        reset_rows(rng, self.objs, self.held, self.grip, self.t, self.level, self.focus, self.images, rows,
                   self.centre, *self._sampler)
        self.observe()

    def _actions(self, actions) -> np.ndarray:
        a = np.asarray(actions)
        if a.shape != (self.n_scenes,) or not np.issubdtype(a.dtype, np.integer):
            raise ValueError(f"actions must be {self.n_scenes} integers, got shape {a.shape} of {a.dtype}")
        if a.size and (a.min() < 0 or a.max() >= self.levels.max_cells):
            raise ValueError(f"action indices must lie in 0..{self.levels.max_cells - 1}")
        return np.ascontiguousarray(a, np.int64)

    def advance(self, actions) -> np.ndarray:
        """Apply the actions without rendering (for lookahead agents that render candidates themselves)."""
        advance(self.objs, self.held, self.grip, self.t, self.level, self.focus, self._actions(actions),
                self.offsets, self.n_cells, self.crops, self.centre, self.world.tmax, self.phys, self.images,
                self.rewards)
        return self.rewards

    def observe(self) -> None:
        """Render each scene's current sense image into ``images[:, 0]``."""
        observe(self.objs, self.level, self.focus, self.crops, self.phys, self.images)

    def step(self, actions) -> np.ndarray:
        """:meth:`advance` then :meth:`observe`; returns the rewards ``(B,)`` (a view, overwritten next step)."""
        self.advance(actions)
        self.observe()
        return self.rewards

    def candidates(self, b: int) -> np.ndarray:
        """``(n_cells, 3)`` centres of scene ``b``'s candidate cells at its current level."""
        return self.focus[b] + self.levels.offsets(int(self.level[b]))

    def render_candidates(self, out: np.ndarray | None = None) -> np.ndarray:
        """Lookahead: ``(B, n_cells, P, P)`` images of every scene's candidate cells at the current level.

        Candidate ``a`` of scene ``b`` is a crop ``z_l`` centred at ``focus[b] + offsets(l)[a]``; all
        scenes must be at the same level ``l`` (they are when stepped together).
        """
        lv = int(self.level[0])
        if np.any(self.level != lv):
            raise ValueError(f"scenes are at different levels {sorted(set(self.level.tolist()))}; step them together")
        n, P = self.levels.n_cells(lv), self.levels.image_px
        centres = self.focus[:, None, :] + self.levels.offsets(lv)[None]
        flat = None if out is None else out.reshape(self.n_scenes * n, *out.shape[2:])
        imgs = self.render(np.repeat(np.arange(self.n_scenes), n), centres.reshape(-1, 3), self.crops[lv], flat)
        return imgs.reshape(self.n_scenes, n, P, P) if out is None else out

    def render(self, scene_of, centres, sizes, out: np.ndarray | None = None) -> np.ndarray:
        """Height maps of many crops ``(K, P, P)`` float32: crop ``k`` of scene ``scene_of[k]`` at ``centres[k]``.

        ``sizes`` is one crop size ``(3,)`` for all or ``(K, 3)``; ``out`` is reused when given.
        """
        scene_of, centres = self._crops(scene_of, centres)
        K, P = centres.shape[0], self.levels.image_px
        s = np.asarray(sizes, np.float64)
        sizes = np.ascontiguousarray(np.broadcast_to(check_size(s, "crop size") if s.size <= 3 else s, (K, 3)))
        if out is None:
            out = np.empty((K, P, P), np.float32)
        if out.shape[0] != K or out.dtype != np.float32 or not out.flags.c_contiguous:
            raise ValueError(f"out must be a C-contiguous float32 array of {K} images")
        analytic_heightmaps(self.objs, scene_of, centres, sizes, self.phys.image_table_z, self.phys.square, out)
        return out
