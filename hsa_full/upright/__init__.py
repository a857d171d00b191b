"""Upright pegs on disks (the paper's first continuous domain).

Modules, in the order data flows (none imports torch; matplotlib loads only in ``draw``):

* ``config``    - :class:`~hsa_full.upright.config.WorldConfig`, the world's numbers (and ``original()``);
* ``shapes``    - the shape protocol (cylinder, box, surface of revolution);
* ``scene``     - object tables, seeded generation, complete surface clouds;
* ``camera``    - a simulated top-down depth camera (ray casting);
* ``heightmap`` - the analytic height map of the object table (the original's shortcut for :mod:`hsa_full.core.sense`);
* ``gripper``   - hand boxes, collisions, grasp and place checks;
* ``world``     - :class:`~hsa_full.upright.world.Batch`, many scenes stepped at once (the training API);
* ``env``       - :class:`~hsa_full.upright.env.UprightPegsEnv`, the Gymnasium face of one scene;
* ``expert``    - a scripted reference policy; ``draw`` - pictures.
"""
