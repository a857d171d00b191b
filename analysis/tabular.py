"""Tabular learning at paper scale: the runner task and the paper's protocol.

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
from pathlib import Path
from dataclasses import dataclass, replace

import numpy as np

from hsa_theory.grid import Grid
from hsa_theory.learners import TabularConfig, TabularLearner
from hsa_theory.solve import overt_values

from .curves import pooled
from .results import write_parquet
from .runner import Context, Task

TASK_FN = "analysis.tabular:train_realization"
"""The runner's path to :func:`train_realization`."""


def train_realization(ctx: Context) -> dict:
    """Runner task: train one realization of ``TabularConfig(**ctx.config)`` into ``ctx.dir``."""
    import pandas as pd
    cfg = TabularConfig(**ctx.config)
    learner = TabularLearner(cfg, ctx.seed)
    t0, c0 = time.perf_counter(), time.process_time()
    log = learner.run(progress=ctx.progress)
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    frame = pd.DataFrame({"episode": np.arange(cfg.episodes, dtype=np.int32), **log.columns()})
    write_parquet(ctx.dir / "episodes.parquet", frame)
    last = log.placed[-min(1000, cfg.episodes):]
    return {"learn_seconds": round(seconds, 3), "learn_cpu_seconds": round(cpu, 3), "us_per_episode": round(seconds / cfg.episodes * 1e6, 3),
            "final_placed": float(last.mean()), "states": learner.n_states, "table_bytes": learner.table_bytes,
            "entries_updated": int(log.entries_updated[-1]), "entries_inserted": int(log.entries_inserted[-1])}


def approach_to_optimum(m: int, n: int, checkpoints: list[int], seed: int = 0, rollouts: int = 100,
                        sensor: str = "full") -> list[dict]:
    """How a standard-HSA Sarsa learner's greedy policy and values approach the exact Q*.

    After training to each of ``checkpoints`` episodes, ``rollouts`` greedy episodes (ties broken at
    random, no learning) visit states; per visited decision, the greedy actions are compared with
    :func:`hsa_theory.solve.q_values`.  Returns per checkpoint the share of decisions whose greedy
    actions are all optimal, and the mean and max of ``|Q - Q*|`` over greedy actions.

    >>> r = approach_to_optimum(4, 1, [30_000], rollouts=20)[0]
    >>> r["optimal_share"], r["max_abs_error"]
    (1.0, 0.0)
    """
    from hsa_theory.grid import Grid
    from hsa_theory.solve import q_values
    from hsa_theory.world import hsa_step, sample_initial
    g = Grid(m, n)
    learner = TabularLearner(TabularConfig(sensor=sensor, m=m, n=n), seed)
    out = []
    for episodes in checkpoints:
        learner.run(episodes - learner.episodes_done)
        rng = np.random.default_rng(seed + 1)
        pegs, disks = np.empty(n, np.int64), np.empty(n, np.int64)
        optimal, errors = [], []
        for _ in range(rollouts):
            sample_initial(rng, g.n_cells, pegs, disks)
            t, level, prefix = 0, 1, 0
            while t < g.tmax:
                v = learner.action_values(pegs, disks, t, level, prefix)
                qs = q_values(g, pegs, disks, t, level, prefix)
                greedy = np.flatnonzero(v == v.max())
                optimal.append(bool((qs[greedy] == qs.max()).all()))
                errors.append(float(np.abs(v[greedy] - qs[greedy]).max()))
                _, t, level, prefix = hsa_step(pegs, disks, t, level, prefix, int(rng.choice(greedy)), g.L)
        out.append({"episodes": episodes, "decisions": len(optimal), "optimal_share": float(np.mean(optimal)),
                    "mean_abs_error": float(np.mean(errors)), "max_abs_error": float(np.max(errors)),
                    "states": learner.n_states})
    return out


EPISODE_BYTES = 64
"""Peak bytes per episode of one realization: the log (19 B), its frame and the parquet buffer."""


def check_memory(cfg: TabularConfig, parallel: int = 1) -> None:
    """Refuse (:class:`~hsa_theory.memory.TooLarge`, one line) a run whose episode logs, ``parallel``
    realizations at a time, would not fit the memory budget; before anything is written."""
    from hsa_theory.memory import require_memory
    require_memory(cfg.episodes * EPISODE_BYTES * max(1, parallel),
                   f"{parallel} realization(s) of {cfg.episodes:,} episodes at a time")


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


def optimum(runs: Path, variant: str) -> int:
    """The exact optimum of pegs placed per episode on the runs' grid: ``V*`` at the start (empty hand,
    nothing placed, t = 0) from the theory core's exact solver."""
    cfg = pooled(runs, variant)[0][1]["config"]
    return int(overt_values(Grid(cfg["m"], cfg["n"]))[0, 0, 0])
