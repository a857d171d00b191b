"""The continuous half: scenes, sense images, HSA levels and upright pegs on disks.

Modules, in the order data flows (none imports torch; matplotlib and gymnasium load only in
``draw`` and ``env``):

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
