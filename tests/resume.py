"""The bit-for-bit resume check that the trainer tests share.

:func:`resumed` trains one realization to the end, another for a few rounds, and continues a third from the
second's :meth:`~hsa_full.agents.train.Trainer.state` (copied, as a file would hold it, since the state holds views
of the live lists); :func:`assert_same_run` then asks that the two finished ones agree in every record but the clocks
and in every array of the agent's state.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from hsa_full.agents.train import Trainer


def resumed(make: Callable[[], Trainer], rounds: int,
            through: Callable[[dict], dict] | None = None) -> tuple[Trainer, Trainer]:
    """``(full, cont)``: ``make()`` run uninterrupted, and ``make()`` continued from a run stopped after ``rounds``
    rounds; ``through`` maps the stopped run's state to what the continuation loads (default: copies of it)."""
    full = make()
    full.run()
    part = make()
    part.run(max_rounds=rounds)
    state = part.state()
    state = through(state) if through else {k: np.array(v, copy=True) for k, v in state.items()}
    cont = make()
    cont.load(state)
    assert (cont.episode, cont.round) == (part.episode, part.round)
    cont.run()
    return full, cont


def assert_same_run(a: Trainer, b: Trainer) -> None:
    """Equal records (but the clocks) and equal weights, optimizer moments and experience lists."""
    for k in a.records:
        if not k.endswith("_time"):
            np.testing.assert_array_equal(a.records[k], b.records[k], err_msg=k)
    sa, sb = a.agent.state(), b.agent.state()
    assert sa.keys() == sb.keys()
    for k in sa:
        np.testing.assert_array_equal(sa[k], sb[k], err_msg=k)
