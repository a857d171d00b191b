"""The continuous half: scenes, sense images, HSA levels and upright pegs on disks.

Importing the package registers its Gymnasium environments (:data:`GYM_IDS`), so that
``gymnasium.make("hsa/UprightPegs-v0")`` works after ``import hsa_full``.

Modules, in the order data flows (none imports torch; matplotlib loads only in ``draw``):

* ``design``  - the paper's HSA parameter rules and action counts;
* ``config``  - :class:`~hsa_full.config.WorldConfig`, the world's numbers (and ``original()``);
* ``shapes``  - the shape protocol (cylinder, box, surface of revolution);
* ``scene``   - object tables, seeded generation, complete surface clouds;
* ``camera``  - a simulated top-down depth camera (ray casting);
* ``sense``   - ``Proj(Crop(Trans(T, C), z))`` on clouds and the analytic height map;
* ``levels``  - HSA level lists and presets (``L1``, ``L12``, ``L123``, ``small``/``ideal``/``large``, ...);
* ``gripper`` - hand boxes, collisions, grasp and place checks;
* ``world``   - :class:`~hsa_full.world.Batch`, many scenes stepped at once (the training API);
* ``env``     - :class:`~hsa_full.env.UprightPegsEnv`, the Gymnasium face of one scene;
* ``expert``  - a scripted reference policy; ``draw`` - pictures.
"""

import importlib

import gymnasium as _gym

import hsa_theory  # noqa: E402,F401  (keys numba's cache on the source of both halves)

GYM_IDS = {
    "hsa/TabularGroundPegs-v0": "hsa_theory.envs:GroundEnv",
    "hsa/TabularHSAPegs-v0": "hsa_theory.envs:HSAEnv",
    "hsa/UprightPegs-v0": "hsa_full.env:UprightPegsEnv",
    "hsa/BottlesOnCoasters-v0": "hsa_full.bottles.env:BottlesEnv",
    "hsa/SixdofPickPlace-v0": "hsa_full.sixdof.env:SixdofEnv",
}
"""Gymnasium id -> entry point.  ``gymnasium.make`` wraps each env in a ``TimeLimit`` of its own
episode length (``env.unwrapped.episode_steps``, which follows the keyword arguments: a larger
``n`` or more levels lengthen it), so ``env.spec.max_episode_steps`` is always the horizon."""


def _timed(entry: str):
    def make(**kwargs) -> _gym.Env:
        module, name = entry.split(":")
        env = getattr(importlib.import_module(module), name)(**kwargs)
        return _gym.wrappers.TimeLimit(env, env.episode_steps)
    make.__name__ = make.__qualname__ = entry.split(":")[1]
    return make


for _id, _entry in GYM_IDS.items():
    if _id not in _gym.registry:
        _gym.register(id=_id, entry_point=_timed(_entry))
