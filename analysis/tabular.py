"""Tabular learning at paper scale: the runner task, the paper's protocol, and ``reproduce_tabular``.

A realization trains one :class:`~hsa_theory.learners.TabularLearner` from its seed and writes
``episodes.parquet`` (one row per episode: ``episode, return, placed, entries_updated,
entries_inserted``) next to the runner's ``config.json``.

The protocol of the paper's two tabular figures (m = 16, n = 3, Sarsa, 30 realizations):
standard HSA with the reduced sensor and with the faulty sensor for 500,000 episodes, lookahead
HSA and Deictic Image Mapping for 1,000.  ``quick`` keeps the variants and shortens the runs.

>>> [c.name for c in PROTOCOLS["paper"].configs]
['standard-reduced-sarsa', 'standard-faulty-sarsa', 'lookahead-sarsa', 'deictic-sarsa']
"""
from __future__ import annotations

import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from hsa_theory.learners import TabularConfig, TabularLearner

from .results import write_parquet
from .runner import Context, Task, run_tasks

TASK_FN = "analysis.tabular:train_realization"
"""The runner's path to :func:`train_realization`."""


def train_realization(ctx: Context) -> dict:
    """Runner task: train one realization of ``TabularConfig(**ctx.config)`` into ``ctx.dir``."""
    import pandas as pd
    cfg = TabularConfig(**ctx.config)
    learner = TabularLearner(cfg, ctx.seed)
    t0 = time.perf_counter()
    log = learner.run(progress=ctx.progress)
    seconds = time.perf_counter() - t0
    frame = pd.DataFrame({"episode": np.arange(cfg.episodes, dtype=np.int32), **log.columns()})
    write_parquet(ctx.dir / "episodes.parquet", frame)
    last = log.placed[-min(1000, cfg.episodes):]
    return {"learn_seconds": round(seconds, 3), "us_per_episode": round(seconds / cfg.episodes * 1e6, 3),
            "final_placed": float(last.mean()), "states": learner.n_states, "table_bytes": learner.table_bytes,
            "entries_updated": int(log.entries_updated[-1]), "entries_inserted": int(log.entries_inserted[-1])}


def tabular_tasks(configs: list[TabularConfig], realizations) -> list[Task]:
    """One runner task per config and realization; each config's :attr:`~TabularConfig.name` is its variant."""
    return [Task(TASK_FN, c.to_dict(), c.name, int(r), units=c.episodes) for c in configs for r in realizations]


@dataclass(frozen=True)
class Protocol:
    """What the tabular part of ``hsa reproduce`` runs."""

    configs: tuple
    """The runs of both figures (standard, faulty, lookahead, deictic)."""
    realizations: int
    """Realizations of each."""
    seed: int = 0
    """Root seed."""


_PAPER = (TabularConfig(), TabularConfig(sensor="faulty"), TabularConfig(variant="lookahead", episodes=1000),
          TabularConfig(variant="deictic", episodes=1000))
PROTOCOLS = {
    "paper": Protocol(_PAPER, realizations=30),
    "quick": Protocol(tuple(replace(c, episodes=min(c.episodes, 200_000)) for c in _PAPER), realizations=8),
}


def reproduce_tabular(out_dir: Path, preset: str, jobs: int) -> dict:
    """Run the tabular protocol ``preset`` (``quick`` or ``paper``) into ``out_dir / "tabular"``
    (resuming what is there) and draw both tabular figures into ``out_dir``.

    Returns what the figures plot, the files written and the seconds taken.
    """
    from paper_figs import tabular_faulty, tabular_variants
    if preset not in PROTOCOLS:
        raise ValueError(f"unknown preset {preset!r}; choose {', '.join(PROTOCOLS)}")
    p = PROTOCOLS[preset]
    out_dir = Path(out_dir)
    runs = out_dir / "tabular"
    t0 = time.perf_counter()
    report = run_tasks(tabular_tasks(list(p.configs), range(p.realizations)), runs, jobs=jobs, resume=True,
                       seed=p.seed)
    figures = {"faulty": tabular_faulty.make(runs, out_dir), "variants": tabular_variants.make(runs, out_dir)}
    return {"preset": preset, "realizations": p.realizations, "configs": [c.to_dict() for c in p.configs],
            "seed": p.seed, "runs": report, "figures": figures, "seconds": round(time.perf_counter() - t0, 2)}
