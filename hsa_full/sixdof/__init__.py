"""6-DoF pick-place (the paper's fourth domain), simulated: blocks on blocks, mugs upright, bottles on coasters.

Modules, in the order data flows (numpy + numba; no simulator, no torch):

* ``objects`` - the object sets: blocks, procedural mugs (two profile families), and the bottles and
  coasters of :mod:`hsa_full.objects.sets`, in one :class:`~hsa_full.sixdof.objects.SixdofSet`;
* ``rest``    - stable resting poses (a quasi-static topple on the surface samples) and the stability test;
* ``config``  - :class:`~hsa_full.sixdof.config.SixdofConfig`, the frozen, validated scene settings;
* ``scene``   - seeded scenes per task (objects at rest, random yaw, non-overlapping footprints) and their
  complete clouds;
* ``camera``  - two depth cameras (a numba surfel z-buffer with back-face culling), the voxelised two-view
  cloud, and 60 x 60 x 3 crops of it at any 6-DoF pose (:mod:`hsa_full.core.sense`).

* ``success`` - grasp and place tests at any hand pose (the hand of :mod:`hsa_full.objects.hand`), sparse or
  shaped rewards.

* ``world``   - :class:`~hsa_full.sixdof.world.SixdofBatch`, the batched MDP with 6 HSA levels (t_max = 2);
* ``expert``  - a scripted expert on the true scene state, snapped to the action lattice;
* ``env``     - :class:`~hsa_full.sixdof.env.SixdofEnv`, the Gymnasium face of one scene.

The level list is ``hsa_full.core.levels.level_preset("sixdof")``; agents and runs build on these (docs/sixdof.md).
"""
