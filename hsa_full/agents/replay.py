"""One network's experience list: FIFO, pruned to the newest ``max_experiences`` at each round.

An experience is ``(image, action, target)``: the observation the network saw (float16,
1 or 2 channels), the action index it took (-1 for a lookahead critic, whose image already encodes
the action) and the Monte Carlo target (the reward of the overt stage); with it a flag ``turnable``:
whether the place symmetry may move it (a bottles place stage whose rotation has a half-turn partner,
``place_symmetry``; set with the target, False wherever the option is off), and a flag ``expert``: whether the
domain's scripted expert took the action (``expert_episodes``), which the large-margin loss reads
(``expert_margin``).  Storage is a ring of
``capacity >= max_experiences + additions between rounds`` slots, so adding never moves images;
:meth:`Replay.prune` only advances the start.  Logical index 0 is the oldest kept experience.

>>> import numpy as np
>>> r = Replay(capacity=4, max_experiences=2, channels=1, image_px=2)
>>> s = r.add(np.ones((3, 1, 2, 2), np.float32), np.array([5, 6, 7]))
>>> r.set_targets(s, 1.0); len(r), r.prune(), r.actions_in_order().tolist()
(3, 2, [6, 7])
"""
from __future__ import annotations

import numpy as np


def replay_capacity(max_experiences: int, train_every: int, tmax: int) -> int:
    """Ring slots of one list: the kept ``max_experiences`` plus the most a list can grow between prunes
    (every stage of every episode of a round)."""
    return int(max_experiences) + int(train_every) * int(tmax)


class Replay:
    """A FIFO experience list in a ring buffer (see the module doc)."""

    def __init__(self, capacity: int, max_experiences: int, channels: int, image_px: int):
        if capacity < max_experiences:
            raise ValueError(f"replay capacity {capacity} is below max_experiences {max_experiences}")
        self.max_experiences = int(max_experiences)
        self.images = np.zeros((capacity, channels, image_px, image_px), np.float16)
        self.actions = np.zeros(capacity, np.int64)
        self.targets = np.zeros(capacity, np.float32)
        self.turnable = np.zeros(capacity, np.bool_)
        self.expert = np.zeros(capacity, np.bool_)
        self.start = 0
        self.count = 0

    @property
    def capacity(self) -> int:
        return self.images.shape[0]

    def __len__(self) -> int:
        return self.count

    def slots(self, logical: np.ndarray) -> np.ndarray:
        """Ring slots of logical indices (0 = oldest)."""
        return (self.start + np.asarray(logical, np.int64)) % self.capacity

    def add(self, images: np.ndarray, actions: np.ndarray) -> np.ndarray:
        """Append experiences (targets set later by :meth:`set_targets`); returns their slots."""
        k = images.shape[0]
        if self.count + k > self.capacity:
            raise RuntimeError(f"replay overflow: {self.count} + {k} > capacity {self.capacity}")
        s = self.slots(np.arange(self.count, self.count + k))
        self.images[s] = images
        self.actions[s] = actions
        self.targets[s] = 0.0
        self.turnable[s] = False
        self.expert[s] = False
        self.count += k
        return s

    def set_targets(self, slots: np.ndarray, targets) -> None:
        self.targets[slots] = targets

    def set_turnable(self, slots: np.ndarray, flags) -> None:
        """Mark the experiences at ``slots`` as ones the stage's symmetry may move (``place_symmetry``)."""
        self.turnable[slots] = flags

    def set_expert(self, slots: np.ndarray) -> None:
        """Mark the experiences at ``slots`` as the scripted expert's (``expert_episodes``)."""
        self.expert[slots] = True

    def prune(self) -> int:
        """Drop the oldest experiences beyond ``max_experiences``; returns the new length."""
        extra = self.count - self.max_experiences
        if extra > 0:
            self.start = (self.start + extra) % self.capacity
            self.count = self.max_experiences
        return self.count

    def n_positive(self) -> int:
        """Kept experiences whose target is above 0 (a grasp that held, a place that succeeded)."""
        return int(np.count_nonzero(self.targets[self.slots(np.arange(self.count))] > 0))

    def actions_in_order(self) -> np.ndarray:
        return self.actions[self.slots(np.arange(self.count))]

    # ------------------------------------------------------------------ checkpoints
    def compact(self) -> None:
        """Rotate the ring so that the oldest kept experience sits in slot 0 (logical order, and so every result,
        unchanged).  It costs one temporary copy of one field at a time."""
        if self.start:
            for a in (self.images, self.actions, self.targets, self.turnable, self.expert):
                a[:] = np.roll(a, -self.start, axis=0)
            self.start = 0

    def state(self) -> dict[str, np.ndarray]:
        """The kept experiences in logical order: views of the ring after :meth:`compact`, not copies, so that a
        checkpoint of large lists does not double them in memory (copy them before adding more; the ring layout is
        not part of the state)."""
        self.compact()
        k = self.count
        return {"images": self.images[:k], "actions": self.actions[:k], "targets": self.targets[:k],
                "turnable": self.turnable[:k], "expert": self.expert[:k]}

    def load(self, state: dict[str, np.ndarray]) -> None:
        """Continue from :meth:`state`; a checkpoint written before ``turnable`` or ``expert`` existed marks nothing
        turnable or the expert's (no run read them then)."""
        k = state["images"].shape[0]
        if k > self.capacity or state["images"].shape[1:] != self.images.shape[1:]:
            raise ValueError(f"checkpointed replay of shape {state['images'].shape} does not fit {self.images.shape}")
        self.start, self.count = 0, k
        self.images[:k] = state["images"]
        self.actions[:k] = state["actions"]
        self.targets[:k] = state["targets"]
        self.turnable[:k] = state["turnable"] if "turnable" in state else False
        self.expert[:k] = state["expert"] if "expert" in state else False
