"""Gymnasium face of bottles on coasters: one scene of :class:`hsa_full.bottles.world.BottlesBatch`.

>>> from hsa_full.bottles.config import BottlesConfig
>>> env = BottlesEnv(world=BottlesConfig(set_size=8))
>>> obs, info = env.reset(seed=0)
>>> sorted(obs), obs["image"].shape, int(env.action_space.n), info["n_actions"]
(['holding', 'image', 'level', 't'], (3, 48, 48), 216, 216)
"""
from __future__ import annotations

from ..core.env import BatchEnv
from ..core.levels import HSALevels
from .config import BottlesConfig
from .world import BottlesBatch


class BottlesEnv(BatchEnv):
    """The sense-move-effect MDP of bottles on coasters with HSA constraints (paper, "Bottles on
    Coasters"; ``gymnasium.make("hsa/BottlesOnCoasters-v0")``).

    Each overt stage takes 4 decisions (``levels="bottles"`` or ``"bottles404"``): three position
    levels that move the sensor's focus to a cell of a 3-d grid around it, then an orientation level
    whose choice runs the move-effect action at the focus (:mod:`hsa_full.bottles.world`).

    ## Action Space

    ``Discrete(n)`` with ``n`` the most actions of any level and e.e. status (216 for both
    presets: the 6^3 cells of a position level).  The valid count depends on the decision:
    a position level has ``samples^3`` cells (index ``(i n + j) n + k``, :mod:`hsa_full.core.levels`),
    the orientation level has 60 grasp angles over 180 degrees about the vertical approach axis
    when the hand is empty and 3 place hand rotations (:data:`~hsa_full.bottles.world.PLACE_ROTATIONS`)
    when holding.  **An index is taken modulo the current count**, so every action of the space is
    legal; ``info["n_actions"]`` gives the count valid now and ``info["action_mask"]`` marks
    the indices ``< n_actions``.

    ## Observation Space

    A ``Dict``:

    * ``image``: ``Box(0, 1, (3, P, P), float32)`` with ``P = 48``: channel 0 the current sense image
      (height map of the level's crop at the focus), channel 1 the hand-contents image of the last
      grasp (zeros when the hand is empty), channel 2 the time plane ``(tmax - t) / tmax``.  The
      authors' grasp networks read channels (0, 2), the place networks (0, 1)
      (:attr:`BottlesBatch.channels`).
    * ``level``: ``Discrete(4)``, the current decision (0-based; 3 = orientation).
    * ``holding``: ``Discrete(2)``, the e.e. status (1 when a bottle is in the hand).
    * ``t``: ``Discrete(tmax + 1)``, overt stages done.

    ## Starting State

    ``n_bottles`` bottles (upright with probability ``p_upright``, else lying) then ``n_coasters``
    coasters (then ``n_clutter`` blocks) drawn uniformly in the 36 x 36 cm workspace by
    :func:`hsa_full.bottles.scene.sample_scene` from ``self.np_random``; the hand is empty, ``t = 0``,
    ``level = 0`` and the focus is the workspace centre.

    ## Rewards

    0 at the position levels.  At the orientation level: a grasp gives +1 for an unplaced bottle
    held more than ``min_grasp_height`` (4 cm) above its bottom, 0 for one held lower, -1 for a
    bottle taken off a coaster, 0 for a failed grasp; a place gives +1 for a bottle stood upright
    on an unoccupied coaster and 0 otherwise (the bottle is then deleted).  With 2 bottles and 2
    coasters the best return of the 4 stages is 4.

    ## Episode End

    ``terminated`` when the ``tmax``-th overt stage is done (``t == tmax``, ``episode_steps`` = 16
    decisions by default); never truncated.  Stepping a finished episode raises ``RuntimeError``.

    ## Arguments

    * ``levels``: an HSA preset name (``"bottles"``, the authors' 6 x 6 x 6 grids, default; or
      ``"bottles404"``) or an :class:`~hsa_full.core.levels.HSALevels`.
    * ``world``: a :class:`~hsa_full.bottles.config.BottlesConfig` (default ``BottlesConfig()``,
      whose 1000-bottle object set takes some seconds to build; ``set_size=8`` is quick).
    * ``render_mode``: ``None`` or ``"rgb_array"`` (a top view of the scene cloud by height beside
      the current sense image).

    ``info``: ``n_actions``, ``action_mask``, ``focus`` (crop centre, m), ``placed`` (bottles on
    coasters) and ``stage`` (``"grasp"`` or ``"place"``).  ``self.batch`` is the underlying world
    (e.g. for :class:`hsa_full.bottles.expert.Expert`).

    >>> from hsa_full.bottles.config import BottlesConfig
    >>> env = BottlesEnv("bottles", BottlesConfig(set_size=8))
    >>> obs, info = env.reset(seed=3)
    >>> for a in (100, 100, 100):
    ...     obs, reward, terminated, truncated, info = env.step(a)
    >>> int(obs["level"]), info["stage"], info["n_actions"], reward, terminated
    (3, 'grasp', 60, 0.0, False)
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, levels: HSALevels | str = "bottles", world: BottlesConfig | None = None,
                 render_mode: str | None = None):
        if not isinstance(levels, (str, HSALevels)):
            raise ValueError(f"levels must be a preset name or HSALevels, got {type(levels).__name__}")
        if world is not None and not isinstance(world, BottlesConfig):
            raise ValueError(f"world must be a BottlesConfig, got {type(world).__name__}")
        self._setup(BottlesBatch(1, levels, world), render_mode)

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        from .draw import env_frame
        return env_frame(self.batch, 0)

