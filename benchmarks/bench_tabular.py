"""Benchmark: tabular learners at the paper's size (m = 16, n = 3), and realizations on 2 workers.

Run on demand: ``python benchmarks/bench_tabular.py [--realizations 30] [--repeats 3]``.

Prints, for each line, the best of ``--repeats`` runs as wall time and as CPU time of this
process (on a machine shared with other work the CPU time is the steadier number):

* the numba compile of the learner (a fresh cache folder, in a subprocess) and the cached load;
* microseconds per episode of standard HSA (every sensor), lookahead, deictic and the ground MDP;
* one 500,000-episode standard-HSA Sarsa realization (reduced sensor), nothing but the run;
* ``--realizations`` such realizations through the runner with 2 local worker processes.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from hsa_theory.learners import TabularConfig, TabularLearner

_FIRST_RUN = "import time; t = time.perf_counter(); from hsa_theory.learners import TabularConfig, TabularLearner; " \
             "TabularLearner(TabularConfig(m=4, n=1), 0).run(10); print(time.perf_counter() - t)"


def first_run_seconds(cache: str) -> float:
    """Import and first run of the learner in a fresh interpreter using numba cache folder ``cache``."""
    env = {**os.environ, "NUMBA_CACHE_DIR": cache}
    out = subprocess.run([sys.executable, "-c", _FIRST_RUN], env=env, capture_output=True, text=True, check=True)
    return float(out.stdout.split()[-1])


def best_of(repeats: int, fn) -> tuple[float, float]:
    """Minimum wall and CPU seconds of ``fn()`` over ``repeats`` calls."""
    wall, cpu = [], []
    for _ in range(repeats):
        w, c = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - w)
        cpu.append(time.process_time() - c)
    return min(wall), min(cpu)


def episodes_timing(cfg: TabularConfig, repeats: int) -> tuple[float, float]:
    """Best wall and CPU seconds of a fresh learner running ``cfg.episodes`` episodes."""
    return best_of(repeats, lambda: TabularLearner(cfg, seed=0).run())


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description="tabular learner benchmark")
    p.add_argument("--realizations", type=int, default=30, help="realizations for the 2-worker run (0: skip)")
    p.add_argument("--repeats", type=int, default=3, help="repeats per timing; the best is reported")
    a = p.parse_args(argv)

    with tempfile.TemporaryDirectory() as cache:
        cold = first_run_seconds(cache)
        warm = min(first_run_seconds(cache) for _ in range(a.repeats))
    print(f"first run in a fresh interpreter: {cold:.2f} s compiling (empty numba cache), {warm:.2f} s with the cache")
    TabularLearner(TabularConfig(m=4, n=1), 0).run(10)   # load this process's cache

    rows = [(TabularConfig(episodes=100_000), "standard, reduced sensor"),
            (TabularConfig(sensor="full", episodes=100_000), "standard, full sensor"),
            (TabularConfig(sensor="faulty", episodes=100_000), "standard, faulty sensor"),
            (TabularConfig(variant="lookahead", episodes=20_000), "lookahead"),
            (TabularConfig(variant="deictic", episodes=1_000), "deictic (scans 4096 cells a step)"),
            (TabularConfig(variant="ground", episodes=5_000), "ground MDP, sparse table"),
            (TabularConfig(variant="ground", m=2, n=1, episodes=20_000), "ground MDP at m=2, n=1")]
    for cfg, label in rows:
        wall, cpu = episodes_timing(cfg, a.repeats)
        print(f"{label:36s} m={cfg.m:2d}: {wall / cfg.episodes * 1e6:8.2f} us/episode wall, "
              f"{cpu / cfg.episodes * 1e6:8.2f} CPU  ({cfg.episodes:,} episodes from empty tables)")

    cfg = TabularConfig()
    wall, cpu = episodes_timing(cfg, a.repeats)
    lr = TabularLearner(cfg, seed=0)
    log = lr.run()
    print(f"one 500,000-episode standard-HSA Sarsa realization: {wall:.2f} s wall, {cpu:.2f} s CPU; "
          f"{lr.n_states:,} states, {lr.table_bytes / 2**20:.1f} MiB of tables, "
          f"placed over the last 1,000 episodes {log.placed[-1000:].mean():.3f}")

    if a.realizations:
        from analysis.runner import run_tasks
        from analysis.tabular import tabular_tasks
        with tempfile.TemporaryDirectory() as out:
            t0 = time.perf_counter()
            run_tasks(tabular_tasks([cfg], range(a.realizations)), Path(out) / "runs", jobs=2, progress=False)
            print(f"{a.realizations} such realizations, 2 local worker processes: {time.perf_counter() - t0:.1f} s wall "
                  f"(process start, numba cache loads and parquet writes included)")


if __name__ == "__main__":
    main()
