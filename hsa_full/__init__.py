"""The continuous half: a core every domain shares, the shared objects and hands, three sibling domains, agents.

Importing the package registers its Gymnasium environments (:data:`GYM_IDS`), so that
``gymnasium.make("hsa/UprightPegs-v0")`` works after ``import hsa_full``.

Packages, bottom to top (a lower one never imports a higher one; a domain never imports another):

* ``core``    - what every domain shares: the batch and env bases, HSA level lists and design rules,
  point-cloud sensing, the experts' descent and loop, ``--set`` settings, rotations;
* ``objects`` - what bottles and 6-DoF share: object sets, the parallel-jaw hand, scene clouds, footprints;
* ``upright``, ``bottles``, ``sixdof`` - the three domains (upright pegs on disks, bottles on coasters,
  6-DoF pick-place), each a config, scene, world (the batched MDP), env, expert and pictures;
* ``agents``  - networks, agents, replay and the trainer, for any domain (the only package that imports torch).
"""

import importlib

import gymnasium as _gym

import hsa_theory  # noqa: E402,F401  (keys numba's cache on the source of both halves)

GYM_IDS = {
    "hsa/TabularGroundPegs-v0": "hsa_theory.envs:GroundEnv",
    "hsa/TabularHSAPegs-v0": "hsa_theory.envs:HSAEnv",
    "hsa/UprightPegs-v0": "hsa_full.upright.env:UprightPegsEnv",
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
