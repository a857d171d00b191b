"""CNN agents of every domain: standard HSA, lookahead HSA and Deictic Image Mapping.

Modules, in the order data flows (``config`` and ``replay`` need only numpy; the others import
torch, so ``import hsa_full`` never does):

* ``config`` - :class:`~hsa_full.agents.config.TrainConfig`, the protocol, and its presets
  (``paper``: the published protocol; ``cpu``: the budgeted one; ``tiny``: tests);
* ``nets``   - the paper's Q-map CNN per level and e.e. status, the lookahead critic, TF "same" padding;
* ``replay`` - one FIFO experience list per network;
* ``agent``  - acting over many scenes at once (epsilon-greedy per network), the training round,
  top-n sampling;
* ``train``  - :class:`~hsa_full.agents.train.Trainer`, one realization as a resumable state machine.
"""
