"""Learning curves of 6-DoF pick-place (the paper shows none: its results are the UR5's, Table pickPlace).

One panel per task (blocks on blocks, mugs upright, bottles on coasters): objects grasped (blue) and
placed (red) per episode, and a fourth panel with the return of each task, drawn as the bottles curves
are (per episode the mean and sample std across finished realizations, then both averaged over
``--segment``-episode blocks).  ``grasped`` counts grasps that held the object: with the earlier
system's shaped rewards (the cpu preset's, ``rewards=shaped``) any partial credit holds it, as in that
system; ``placed`` counts places that met every condition.  The greedy-phase means are printed.

Run: ``python -m paper_figs.extra.sixdof_curves RUNS [--out DIR] [--preset cpu] [--segment 1000] [--world FIELD=VALUE ...]``
where RUNS holds the folders of ``hsa train sixdof --task <task> --preset PRESET --set world.FIELD=VALUE ...``
(e.g. ``standard-sixdof-rewardsshaped-level1_on_pointstrue-taskmugs-cpu``), found by their configs: a folder's world must be the
task's default world with the ``--world`` settings (default the cpu preset's: ``rewards=shaped``,
``level1_on_points=true``) applied.  Writes ``sixdof_curves.png`` and ``.pdf``.
"""
from __future__ import annotations

import sys
from pathlib import Path

from analysis.figures import save
from analysis.realizations import status
from analysis.scripts import exit_code, parser
from analysis.sixdof import TASKS, WORLD, add_world_option, configurations
from paper_figs import OUT
from paper_figs.bottles_curves import _panel, greedy_lines


def make(runs: Path, out: Path, preset: str = "cpu", segment: int = 1000, world=WORLD) -> dict:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if segment < 1:
        raise ValueError(f"--segment must be >= 1, got {segment}")
    cfgs = configurations(runs, preset, world)
    label = ", ".join(world) or "default world"
    if all(c["missing"] for c in cfgs):
        raise FileNotFoundError(f"no finished 6-DoF realization in {runs} ({'; '.join(c['missing'] for c in cfgs)})")
    fig, axes = plt.subplots(1, 4, figsize=(17, 3.8))
    notes = []
    for ax, c in zip(axes, cfgs):
        notes += _panel(ax, [(c, "grasped", "grasped", "tab:blue"), (c, "placed", "placed", "tab:red")], segment,
                        "objects per episode", (0, 1), f"{c['configuration']}: grasped (blue), placed (red)\n"
                        + (f"{c['variant']}: {status(c)}" if c["variant"] else "no run yet"))
    colors = dict(zip(TASKS, ("tab:blue", "tab:orange", "tab:green")))
    notes += _panel(axes[3], [(c, "return", c["configuration"], colors[c["configuration"]]) for c in cfgs], segment,
                    "return (sum of rewards)", (0, 2), "return (sum of rewards) per task")
    fig.suptitle(f"6-DoF pick-place, {preset} preset, {label}: mean +- std across finished realizations, "
                 f"{segment:,}-episode blocks", fontsize=9)
    fig.tight_layout()
    files = save(fig, out, "sixdof_curves")
    plt.close(fig)
    lines = [f"6-DoF pick-place, mean +- std across finished realizations, {segment:,}-episode blocks"]
    for c in cfgs:
        lines.append(f"  {c['configuration']} ({c['variant']}): {status(c) if c['runs'] else c['missing']}")
        lines += greedy_lines(c)
    lines += [f"  {n}" for n in notes]
    print("\n".join(lines))
    return {"configurations": [{k: v for k, v in c.items() if k != "episodes"} for c in cfgs], "segment": segment,
            "files": files}


def main(argv: list[str] | None = None) -> int:
    p = parser("paper_figs.extra.sixdof_curves", __doc__)
    p.add_argument("runs", type=Path, help="results folder of hsa train sixdof")
    p.add_argument("--out", type=Path, default=OUT, help="where to write the files (default: paper_figs/out/)")
    p.add_argument("--preset", default="cpu", help="protocol preset of the runs (default cpu)")
    p.add_argument("--segment", type=int, default=1000, help="episodes per curve segment (default 1000)")
    add_world_option(p)
    a = p.parse_args(argv)
    return exit_code(p.prog, lambda: make(a.runs, a.out, a.preset, a.segment, a.world or WORLD))


if __name__ == "__main__":
    sys.exit(main())
