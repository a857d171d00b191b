"""Gymnasium face of 6-DoF pick-place: one scene of :class:`hsa_full.sixdof.world.SixdofBatch`.

>>> from hsa_full.sixdof.config import SixdofConfig
>>> env = SixdofEnv(world=SixdofConfig(set_size=12))
>>> obs, info = env.reset(seed=0)
>>> sorted(obs), obs["image"].shape, int(env.action_space.n), info["n_actions"]
(['holding', 'image', 'level', 't'], (6, 60, 60), 216, 216)
"""
from __future__ import annotations

import numpy as np

from ..core.env import BatchEnv
from ..core.levels import HSALevels
from .config import SixdofConfig
from .success import Tolerances
from .world import SixdofBatch


class SixdofEnv(BatchEnv):
    """The sense-move-effect MDP of 6-DoF pick-place with 6 HSA levels (paper, "6-DoF Pick-Place"): blocks on
    blocks, mugs upright on the table, or bottles on coasters (``world.task``).

    Each overt stage takes 6 decisions (preset ``"sixdof"``): three position levels that move the focus to a
    cell of a 6 x 6 x 6 grid around it, then three orientation levels that turn the hand about its approach,
    binormal and approach axes; the last one runs the move-effect action (:mod:`hsa_full.sixdof.world`).

    ## Action Space

    ``Discrete(216)``: the most actions of any level.  A position level has ``6^3 = 216`` cells (index
    ``(i n + j) n + k``, :mod:`hsa_full.core.levels`); the orientation levels have 120, 60 and 120 angles (3 degrees
    apart over 360, 180 and 360 degrees).  **An index is taken modulo the current count**, so every action of
    the space is legal; ``info["n_actions"]`` gives the count valid now and ``info["action_mask"]`` marks the
    indices ``< n_actions``.

    ## Observation Space

    A ``Dict``:

    * ``image``: ``Box(0, 1, (6, 60, 60), float32)``: channels 0-2 the current sense image (3 orthographic
      projections of the level's crop of the two-view cloud, in the current hand frame), channels 3-5 the
      hand-contents image (the held object's sensed points in the hand frame; zeros when the hand is empty).
      Grasp networks read channels 0-2, place networks all six (:attr:`SixdofBatch.channels`).
    * ``level``: ``Discrete(6)``, the current decision (0-based; 3-5 = orientation).
    * ``holding``: ``Discrete(2)``, the e.e. status.
    * ``t``: ``Discrete(tmax + 1)``, overt stages done.

    ## Starting State

    A scene of the task (:func:`hsa_full.sixdof.scene.sample_scene` from ``self.np_random``): 2-10 blocks, 1-5
    mugs, or 1-3 bottles and 3 coasters, each in one of its stable resting poses with a random yaw; the hand
    is empty and top-down, ``t = 0``, ``level = 0``, and the focus is the workspace centre.

    ## Rewards

    0 at every decision but the last of a stage.  There, with the paper's sparse rewards (default): +1 for a
    grasp that passes :func:`~hsa_full.sixdof.success.grasp_test`, +1 for a place that passes
    :func:`~hsa_full.sixdof.success.place_test`, else 0; ``Tolerances(rewards="shaped")`` gives the authors'
    shaped rewards in {0, .25, .5, .75, 1}.  The best return is 2.

    ## Episode End

    ``terminated`` when the ``tmax``-th (2nd) overt stage is done (``episode_steps`` = 12 decisions); a failed
    grasp leaves the hand empty and the second stage is another grasp (``SixdofConfig(retry=False)``: the episode ends there).
    Never truncated.  Stepping a finished episode raises ``RuntimeError``.

    ## Arguments

    * ``levels``: an HSA preset name (default ``"sixdof"``) or an :class:`~hsa_full.core.levels.HSALevels`.
    * ``world``: a :class:`~hsa_full.sixdof.config.SixdofConfig` (task, counts, object set; default
      ``SixdofConfig()``, blocks from a set of 1000; ``set_size=20`` is quick).
    * ``tol``: the success tests' :class:`~hsa_full.sixdof.success.Tolerances` (default: sparse rewards).
    * ``render_mode``: ``None`` or ``"rgb_array"`` (the current sense image's three channels side by side).

    ``info``: ``n_actions``, ``action_mask``, ``focus`` (m), ``placed`` and ``stage`` (``"grasp"`` or
    ``"place"``).  ``self.batch`` is the underlying world (e.g. for :class:`hsa_full.sixdof.expert.Expert`).

    >>> env = SixdofEnv(world=SixdofConfig(set_size=12))
    >>> obs, info = env.reset(seed=3)
    >>> for a in (100, 100, 100):
    ...     obs, reward, terminated, truncated, info = env.step(a)
    >>> int(obs["level"]), info["stage"], info["n_actions"], reward, terminated
    (3, 'grasp', 120, 0.0, False)
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, levels: HSALevels | str = "sixdof", world: SixdofConfig | None = None,
                 tol: Tolerances | None = None, render_mode: str | None = None):
        self._setup(SixdofBatch(1, levels, world, tol), render_mode)

    def render(self):
        """``rgb_array``: the sense image's 3 channels side by side, grey (uint8, 60 x 180 x 3)."""
        if self.render_mode != "rgb_array":
            return None
        img = np.concatenate(list(self.batch.images[0, :3]), axis=1)
        g = (np.clip(img, 0.0, 1.0) * 255).astype(np.uint8)
        return np.repeat(g[:, :, None], 3, axis=2)
