"""What every continuous domain shares (imports nothing of the domains):

* ``design``    - the paper's HSA parameter rules and action counts;
* ``levels``    - HSA level lists and presets (``L1``, ``L12``, ``L123``, ``small``/``ideal``/``large``, ...);
* ``sense``     - ``Proj(Crop(Trans(T, C), z))``, the sense images of point clouds;
* ``rotations`` - rotations about the axes and the 4 x 4 transform of a pose;
* ``batch``     - :class:`~hsa_full.core.batch.BatchBase`, the base of every domain's batched world;
* ``env``       - :class:`~hsa_full.core.env.BatchEnv`, the Gymnasium base of one scene of a batch;
* ``expert``    - :func:`~hsa_full.core.expert.descend` and the scripted experts' per-decision loop;
* ``settings``  - :func:`~hsa_full.core.settings.apply_settings`, the ``--set FIELD=VALUE`` parser of every config.
"""
