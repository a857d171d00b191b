"""Our ablation (not a figure of the paper): 6-DoF pick-place learning with and without the level-1 mask.

The dense grid of level 1 (216 cells over the workspace) against ``world.level1_on_points=true``, which lets
level 1 choose only cells holding sensed points (the earlier system's level 1 scored 500 points sampled on the
cloud): per task found in RUNS, grasped and placed per episode of both configurations, mean +- std across
finished realizations in ``--segment``-episode blocks, and the greedy-phase means printed.

Run: ``python -m investigations.sixdof_level1 RUNS [--out DIR] [--preset cpu] [--segment 1000]``.  Reads the folders of
``hsa train sixdof --task T [--set world.level1_on_points=false]`` (the cpu preset's world, and that with the dense
level 1); writes
``sixdof_level1.png`` and ``.pdf``.
"""
from __future__ import annotations

import sys
from pathlib import Path

from analysis.figures import save
from analysis.realizations import status
from analysis.sixdof import TASKS, WORLD, configurations
from investigations import OUT
from paper_figs.bottles_curves import _panel, cli, greedy_lines

DENSE = tuple(w for w in WORLD if w != "level1_on_points=true")
"""The cpu preset's world with level 1 dense over the workspace (216 cells)."""


def make(runs: Path, out: Path, preset: str = "cpu", segment: int = 1000) -> dict:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if segment < 1:
        raise ValueError(f"--segment must be >= 1, got {segment}")
    dense, masked = configurations(runs, preset, DENSE), configurations(runs, preset, WORLD)
    tasks = [i for i, t in enumerate(TASKS) if not (dense[i]["missing"] and masked[i]["missing"])]
    if not tasks:
        raise FileNotFoundError(f"no finished 6-DoF realization in {runs} with or without the level-1 mask")
    fig, axes = plt.subplots(1, len(tasks), figsize=(5.5 * len(tasks), 3.8), squeeze=False)
    notes, lines = [], [f"6-DoF pick-place, level 1 dense versus on points, {segment:,}-episode blocks"]
    for ax, i in zip(axes[0], tasks):
        d, m = dense[i], masked[i]
        notes += _panel(ax, [(d, "grasped", "grasped, dense level 1", "tab:blue"),
                             (m, "grasped", "grasped, level 1 on points", "tab:cyan"),
                             (d, "placed", "placed, dense level 1", "tab:red"),
                             (m, "placed", "placed, level 1 on points", "tab:orange")], segment,
                        "objects per episode", (0, 1), f"{TASKS[i]}: dense {status(d)}; on points {status(m)}")
        for c, what in ((d, "dense"), (m, "on points")):
            lines.append(f"  {TASKS[i]}, {what} ({c['variant']}): {status(c) if c['runs'] else c['missing']}")
            lines += greedy_lines(c)
    fig.tight_layout()
    files = save(fig, out, "sixdof_level1")
    plt.close(fig)
    print("\n".join(lines + [f"  {n}" for n in notes]))
    return {"tasks": [TASKS[i] for i in tasks], "files": files}


def main(argv: list[str] | None = None) -> int:
    return cli(make, "investigations.sixdof_level1", __doc__, argv, out=OUT)

if __name__ == "__main__":
    sys.exit(main())
