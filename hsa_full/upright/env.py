"""Gymnasium face of upright pegs on disks: one scene of :class:`hsa_full.upright.world.Batch`.

>>> env = UprightPegsEnv("L123")
>>> obs, info = env.reset(seed=0)
>>> sorted(obs), obs["image"].shape
(['holding', 'image', 'level', 't'], (2, 64, 64))
>>> obs, reward, terminated, truncated, info = env.step(21)
>>> int(obs["level"]), reward, terminated
(1, 0.0, False)
"""
from __future__ import annotations

import numpy as np
from gymnasium import spaces

from ..core.env import BatchEnv
from ..core.levels import HSALevels
from .config import WorldConfig
from .world import Batch


class UprightPegsEnv(BatchEnv):
    """The sense-move-effect MDP of upright pegs on disks with HSA constraints (paper, "Upright Pegs on
    Disks"; ``gymnasium.make("hsa/UprightPegs-v0")``).

    ## Action Space

    ``Discrete(max_i n_i^3)``: the grid index of the current level's cell (:mod:`hsa_full.core.levels`);
    at a level with fewer cells the index is taken modulo its count, ``info["action_mask"]`` marks
    the valid ones.

    ## Observation Space

    ``image`` float32 ``(2, P, P)`` in [0, 1] - channel 0 the current sense image, channel 1 the
    hand-contents image of the last grasp (zeros when the hand is empty); ``level`` (0-based),
    ``holding`` (e.e. status) and ``t`` (overt stages done).

    ## Starting State

    2 pegs then 2 disks drawn as in :mod:`hsa_full.upright.scene` from ``self.np_random``; hand empty.

    ## Rewards

    At the last level, +1 grasping an unplaced peg, -1 grasping a placed peg, +1 placing a peg on
    an unoccupied disk, 0 otherwise; 0 at other levels.  The best return is 4.

    ## Episode End

    ``terminated`` when the ``tmax``-th (4th) overt stage is done (``episode_steps`` = 12
    decisions with ``L123``); never truncated.

    ## Arguments

    ``levels`` (a preset name, default ``"L123"``, or :class:`~hsa_full.core.levels.HSALevels`),
    ``world`` (:class:`~hsa_full.upright.config.WorldConfig`), ``render_mode`` (``None`` or
    ``"rgb_array"``).  ``info``: ``focus`` (crop centre), ``placed`` (pegs on disks) and
    ``action_mask``.
    """

    def __init__(self, levels: HSALevels | str = "L123", world: WorldConfig | None = None,
                 render_mode: str | None = None):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.batch = Batch(1, levels, world)
        self.levels, self.world = self.batch.levels, self.batch.world
        self.render_mode = render_mode
        P = self.levels.image_px
        self.action_space = spaces.Discrete(self.levels.max_cells)
        self.observation_space = spaces.Dict({
            "image": spaces.Box(0.0, 1.0, (2, P, P), np.float32),
            "level": spaces.Discrete(self.levels.L),
            "holding": spaces.Discrete(2),
            "t": spaces.Discrete(self.world.tmax + 1),
        })
        self._act = np.zeros(1, np.int64)
        self._masks = []
        for lv in range(self.levels.L):
            m = np.zeros(self.levels.max_cells, np.int8)
            m[: self.levels.n_cells(lv)] = 1
            self._masks.append(m)

    def _info(self) -> dict:
        b = self.batch
        return {"focus": b.focus[0].copy(), "placed": int(b.placed()[0]),
                "action_mask": self._masks[int(b.level[0])].copy()}

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from .draw import env_frame
        return env_frame(self.batch, 0)
