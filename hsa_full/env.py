"""Gymnasium face of upright pegs on disks: one scene of :class:`hsa_full.world.Batch`.

>>> env = UprightPegsEnv("L123")
>>> obs, info = env.reset(seed=0)
>>> sorted(obs), obs["image"].shape
(['holding', 'image', 'level', 't'], (2, 64, 64))
>>> obs, reward, terminated, truncated, info = env.step(21)
>>> int(obs["level"]), reward, terminated
(1, 0.0, False)
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .config import WorldConfig
from .levels import HSALevels
from .world import Batch


class BatchEnv(gym.Env):
    """One scene of a batched world (``self.batch``, one row) as a Gymnasium env: what every domain shares.

    A subclass calls :meth:`_setup` with its one-scene batch, or sets ``batch``, ``action_space`` and
    ``observation_space`` itself and writes :meth:`_info` (upright pegs).
    """

    metadata = {"render_modes": ["rgb_array"]}
    _act: np.ndarray

    def _setup(self, batch, render_mode: str | None) -> None:
        """Spaces of a world whose decisions have ``batch.n_actions(level)`` = (grasp, place) actions: one
        ``Discrete`` over the most of any decision (an action past a decision's count is taken modulo it)
        and the batch's images as they are."""
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.batch, self.render_mode = batch, render_mode
        self.levels, self.world = batch.levels, batch.world
        self._counts = [batch.n_actions(lv) for lv in range(self.levels.n_levels)]
        self.action_space = spaces.Discrete(max(max(c) for c in self._counts))
        self.observation_space = spaces.Dict({
            "image": spaces.Box(0.0, 1.0, batch.images.shape[1:], np.float32),
            "level": spaces.Discrete(self.levels.n_levels),
            "holding": spaces.Discrete(2),
            "t": spaces.Discrete(self.world.tmax + 1),
        })
        self._act = np.zeros(1, np.int64)

    @property
    def n_actions(self) -> int:
        """Actions valid at the current decision (an index is taken modulo this)."""
        b = self.batch
        return self._counts[int(b.level[0])][int(b.held[0] >= 0)]

    def _obs(self) -> dict:
        b = self.batch
        return {"image": b.images[0].copy(), "level": int(b.level[0]), "holding": int(b.held[0] >= 0),
                "t": int(b.t[0])}

    def _info(self) -> dict:
        b, n = self.batch, self.n_actions
        mask = np.zeros(self.action_space.n, np.int8)
        allowed = b.action_mask()
        mask[:n] = 1 if allowed is None else allowed[0, :n]
        return {"n_actions": n, "action_mask": mask, "focus": b.focus[0].copy(), "placed": int(b.placed()[0]),
                "stage": "place" if b.held[0] >= 0 else "grasp"}

    @property
    def episode_steps(self) -> int:
        """Steps of every episode: one decision per level per overt stage."""
        return self.world.tmax * self.levels.n_levels

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self.batch.reset(self.np_random)
        return self._obs(), self._info()

    def step(self, action):
        if self.batch.done[0]:
            raise RuntimeError("episode is over; call reset()")
        a = int(action)
        if not 0 <= a < self.action_space.n:
            raise ValueError(f"action must lie in 0..{self.action_space.n - 1}, got {action!r}")
        self._act[0] = a
        r = float(self.batch.step(self._act)[0])
        return self._obs(), r, bool(self.batch.done[0]), False, self._info()


class UprightPegsEnv(BatchEnv):
    """The sense-move-effect MDP of upright pegs on disks with HSA constraints (paper, "Upright Pegs on
    Disks"; ``gymnasium.make("hsa/UprightPegs-v0")``).

    ## Action Space

    ``Discrete(max_i n_i^3)``: the grid index of the current level's cell (:mod:`hsa_full.levels`);
    at a level with fewer cells the index is taken modulo its count, ``info["action_mask"]`` marks
    the valid ones.

    ## Observation Space

    ``image`` float32 ``(2, P, P)`` in [0, 1] - channel 0 the current sense image, channel 1 the
    hand-contents image of the last grasp (zeros when the hand is empty); ``level`` (0-based),
    ``holding`` (e.e. status) and ``t`` (overt stages done).

    ## Starting State

    2 pegs then 2 disks drawn as in :mod:`hsa_full.scene` from ``self.np_random``; hand empty.

    ## Rewards

    At the last level, +1 grasping an unplaced peg, -1 grasping a placed peg, +1 placing a peg on
    an unoccupied disk, 0 otherwise; 0 at other levels.  The best return is 4.

    ## Episode End

    ``terminated`` when the ``tmax``-th (4th) overt stage is done (``episode_steps`` = 12
    decisions with ``L123``); never truncated.

    ## Arguments

    ``levels`` (a preset name, default ``"L123"``, or :class:`~hsa_full.levels.HSALevels`),
    ``world`` (:class:`~hsa_full.config.WorldConfig`), ``render_mode`` (``None`` or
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
