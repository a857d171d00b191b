"""The Gymnasium base of every domain: one scene of a batched world (:mod:`hsa_full.core.batch`) as an env.

The domains' envs (:class:`hsa_full.upright.env.UprightPegsEnv`, :class:`hsa_full.bottles.env.BottlesEnv`,
:class:`hsa_full.sixdof.env.SixdofEnv`) subclass :class:`BatchEnv`.
"""
from __future__ import annotations

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from hsa_theory.actions import checked_action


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
        self._act[0] = checked_action(self.action_space, action)
        r = float(self.batch.step(self._act)[0])
        return self._obs(), r, bool(self.batch.done[0]), False, self._info()
