"""The batch base of every domain: many scenes stepped at once, one action index per scene.

A domain's batch (:class:`hsa_full.upright.world.Batch`, :class:`hsa_full.bottles.world.BottlesBatch`,
:class:`hsa_full.sixdof.world.SixdofBatch`) holds ``B`` scenes as public arrays (``held``, ``t``,
``level``, ``focus``, ``images``, ...) and subclasses :class:`BatchBase` for what they share: the
e.e. status, the episode end, the actions per decision and the checks of reset rows, crops and actions.
"""
from __future__ import annotations

import numpy as np


class BatchBase:
    """What every domain's batch shares: e.e. status, episode end, actions per decision, reset rows."""

    channels = ((0,), (0, 1))
    """Image channels of the grasp (hand empty) and place (holding) networks' inputs."""

    @property
    def n_scenes(self) -> int:
        return self.held.shape[0]

    def action_mask(self) -> np.ndarray | None:
        """``(B, n)`` bool: the actions each scene may take at the current decision, or None when every action
        that :meth:`n_actions` counts is allowed (every domain but an option of 6-DoF pick-place)."""
        return None

    @property
    def holding(self) -> np.ndarray:
        """E.e. status per scene (bool)."""
        return self.held >= 0

    @property
    def done(self) -> np.ndarray:
        """Scenes whose episode is over (``t == tmax``)."""
        return self.t >= self.world.tmax

    def n_actions(self, level: int) -> tuple[int, int]:
        """Actions of decision ``level`` for a grasp and for a place stage."""
        return self.levels.n_actions(level, False), self.levels.n_actions(level, True)

    def _hand_state(self, B: int) -> None:
        """Per-scene e.e. state of a domain whose hand holds an object at a pose: nothing held, the
        grip's rotation and offset in the hand frame, episode over (``t = tmax``), level 0 at ``T_s^1``."""
        self.held = np.full(B, -1, np.int64)
        self.grip_rot = np.tile(np.eye(3), (B, 1, 1))
        self.grip_pos = np.zeros((B, 3))
        self.t = np.full(B, self.world.tmax, np.int64)
        self.level = np.zeros(B, np.int64)
        self.centre = np.array(self.levels.centre, np.float64)
        self.focus = np.tile(self.centre, (B, 1))

    def _crops(self, scene_of, centres) -> tuple[np.ndarray, np.ndarray]:
        """``render``'s scene indices ``(K,)`` int64 and crop centres ``(K, 3)`` float64, checked."""
        scene_of = np.ascontiguousarray(scene_of, np.int64).ravel()
        centres = np.ascontiguousarray(centres, np.float64).reshape(-1, 3)
        K = centres.shape[0]
        if scene_of.shape[0] != K:
            raise ValueError(f"scene_of has {scene_of.shape[0]} entries for {K} crops")
        if K and (scene_of.min() < 0 or scene_of.max() >= self.n_scenes):
            raise ValueError(f"scene_of must lie in 0..{self.n_scenes - 1}")
        return scene_of, centres

    def _actions(self, actions) -> np.ndarray:
        """One action index per scene, int64 (each decision takes it modulo its own count)."""
        a = np.asarray(actions)
        if a.shape != (self.n_scenes,) or not np.issubdtype(a.dtype, np.integer):
            raise ValueError(f"actions must be {self.n_scenes} integers, got shape {a.shape} of {a.dtype}")
        if a.size and a.min() < 0:
            raise ValueError("action indices must be >= 0")
        return a.astype(np.int64)

    def _reset_rows(self, rng, rows) -> np.ndarray:
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng must be a numpy Generator (np.random.default_rng(seed)), got {type(rng).__name__}")
        rows = np.arange(self.n_scenes, dtype=np.int64) if rows is None else np.asarray(rows, np.int64).ravel()
        if rows.size and (rows.min() < 0 or rows.max() >= self.n_scenes):
            raise ValueError(f"rows must lie in 0..{self.n_scenes - 1}, got {rows.tolist()}")
        return rows
