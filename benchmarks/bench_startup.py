"""Benchmark: start-up cost, as whole processes, against the work they do.

Run on demand: ``python benchmarks/bench_startup.py [--repeats 3] [--episodes 500000]``.

Prints the best of ``--repeats`` runs of

* ``python -c "import numpy"``, the floor of any numerical command;
* ``hsa --help`` (run as ``python -m analysis.cli --help``), and its ratio to the floor
  (the target is at most 3x);
* one ``--episodes`` tabular realization, ``hsa train tabular --episodes N --out DIR``, as a whole
  process, and its ratio to its own learning time, read from the run's record
  (``summary.learn_seconds`` of its ``config.json``; the target is at most 2x on an idle machine).

One unmeasured run first fills numba's cache, so every measured run loads compiled code.  The
machine's load average is printed beside the figures: on a shared machine the ratios move with it.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from analysis.runner import FINISHED


def wall(cmd: list[str]) -> float:
    """Seconds one run of ``cmd`` takes, start to exit (it must succeed)."""
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def realization(episodes: int, out: Path) -> tuple[float, float]:
    """Whole-process seconds of one tabular realization into the new folder ``out``, and its learning seconds."""
    seconds = wall([sys.executable, "-m", "analysis.cli", "train", "tabular", "--episodes", str(episodes),
                    "--out", str(out)])
    record = json.loads(next(out.rglob(FINISHED)).read_text())
    return seconds, record["summary"]["learn_seconds"]


def load() -> str:
    """The 1, 5 and 15 minute load averages, as ``uptime`` shows them."""
    return ", ".join(f"{x:.2f}" for x in os.getloadavg())


def main(argv: list[str] | None = None) -> None:
    p = argparse.ArgumentParser(description="start-up benchmark")
    p.add_argument("--repeats", type=int, default=3, help="runs per timing; the best is reported (default 3)")
    p.add_argument("--episodes", type=int, default=500_000, help="episodes of the realization (default 500000)")
    a = p.parse_args(argv)
    print(f"load average before: {load()} ({os.cpu_count()} CPUs)")
    with tempfile.TemporaryDirectory() as tmp:
        realization(1000, Path(tmp) / "warm-up")   # compiles into numba's cache if it is empty
        numpy = min(wall([sys.executable, "-c", "import numpy"]) for _ in range(a.repeats))
        helps = min(wall([sys.executable, "-m", "analysis.cli", "--help"]) for _ in range(a.repeats))
        whole, learn = min(realization(a.episodes, Path(tmp) / f"r{i}") for i in range(a.repeats))
    print(f'python -c "import numpy": {numpy:.3f} s')
    print(f"hsa --help:               {helps:.3f} s = {helps / numpy:.1f}x import numpy (target <= 3x)")
    print(f"hsa train tabular --episodes {a.episodes}: {whole:.2f} s whole process, {learn:.2f} s learning "
          f"= {whole / learn:.2f}x (target <= 2x idle)")
    print(f"load average after: {load()}")


if __name__ == "__main__":
    main()
