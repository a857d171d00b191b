"""The one check of an action passed to ``env.step``, shared by every Gymnasium env of the toolkit
(the tabular envs here and :class:`hsa_full.core.env.BatchEnv`, which imports it from this lowest layer).

It takes what ``gymnasium.spaces.Discrete.contains`` takes, so that ``env.step(a)`` runs exactly when
``env.action_space.contains(a)``: a Python ``int`` (a ``bool`` too, as gymnasium counts it an int) or a
numpy integer scalar or 0-d integer array, inside the space.  Everything else (floats, even 1.0;
strings; numpy bools; arrays with a shape) is refused with a one-line ``ValueError``: an env that read
1.5 as 1 would learn from actions nobody chose.

>>> from gymnasium.spaces import Discrete
>>> checked_action(Discrete(8), np.int64(3))
3
>>> checked_action(Discrete(8), 1.5)
Traceback (most recent call last):
ValueError: action must be an integer in 0..7 (a Python int or a numpy integer), got float 1.5
>>> checked_action(Discrete(8), 8)
Traceback (most recent call last):
ValueError: action must lie in 0..7, got 8
"""
from __future__ import annotations

import numpy as np
from gymnasium import spaces


def checked_action(space: spaces.Discrete, action) -> int:
    """``action`` as a Python int if ``space`` contains it; otherwise ``ValueError`` saying why, on one line."""
    if space.contains(action):
        return int(action)
    lo, hi = int(space.start), int(space.start) + int(space.n) - 1
    integer = isinstance(action, int) or (isinstance(action, (np.generic, np.ndarray)) and action.shape == ()
                                          and np.issubdtype(action.dtype, np.integer))
    if integer and lo <= int(action) <= hi:   # in range, but of a dtype gymnasium will not cast (uint64)
        raise ValueError(f"action must be an integer in {lo}..{hi} of a type that casts to {space.dtype}, "
                         f"got {action!r} of {action.dtype}")
    if integer:
        raise ValueError(f"action must lie in {lo}..{hi}, got {action!r}")
    raise ValueError(f"action must be an integer in {lo}..{hi} (a Python int or a numpy integer), "
                     f"got {type(action).__name__} {' '.join(repr(action).split())}")
