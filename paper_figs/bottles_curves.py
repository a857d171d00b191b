"""Paper figures "Number of bottles grasped (blue) and placed (red)" and "Learning curves comparing
average sum of rewards when distractors are not present (blue) and present (red)" (bottles on coasters).

Panel (a): ``grasped`` (the authors' nGraspedObjects) and ``placed`` (nPlacedObjects) per episode of
the runs without clutter, ylim [0, 2]; panel (b): the return (sum of rewards) per episode without and
with the 3 clutter blocks, ylim [0, 4].  Both as the paper's MATLAB scripts draw them: per episode
the mean and sample std across realizations, then both averaged over 1,000-episode blocks (line at
the block start, band mean +- std).  Only finished realizations are drawn; unfinished ones and
missing configurations are named.  Prints each finished realization's means over its greedy
episodes (``episode >= greedy_from``), as the authors' script prints them.

The runs are read by :mod:`analysis.realizations` (as the report and :mod:`paper_figs.bottles_table` read them);
this module draws them, and lends its panels to :mod:`paper_figs.extra.sixdof_curves`.

Run: ``python -m paper_figs.bottles_curves RUNS [--out DIR] [--preset cpu] [--segment 1000]`` where
RUNS holds ``standard-bottles-cpu`` (``hsa train bottles``) and ``standard-bottles-n_clutter3-cpu``
(``hsa train bottles --clutter 3``), or the folders another ``--preset`` names (tiny:
``standard-bottles-set_size8-tiny``, :func:`analysis.realizations.variant_folders`).  Writes ``bottles_curves.png``
and ``.pdf``.
"""
from __future__ import annotations

import sys
import textwrap
from pathlib import Path

from analysis.curves import episode_stats, segment_stats
from analysis.figures import draw, save
from analysis.realizations import METRICS, across, configurations, finished, status, wide
from analysis.scripts import exit_code, parser
from paper_figs import OUT


def greedy_lines(cfg: dict) -> list[str]:
    """The printed greedy-phase means of a configuration's finished realizations and their mean +- std."""
    lines = []
    for r in finished(cfg):
        g = r["greedy"]
        if not g["episodes"]:
            lines.append(f"    {r['run']}: no greedy episodes (greedy_from {r['greedy_from']:,} >= {r['episodes_done']:,} episodes)")
            continue
        lines.append(f"    {r['run']}: greedy episodes {g['first']:,}-{r['episodes_done'] - 1:,} ({g['episodes']:,}): "
                     + ", ".join(f"{m} {g[m]:.3f}" for m in METRICS))
    stats = {m: across([r["greedy"][m] for r in finished(cfg)]) for m in METRICS}
    if stats["placed"]["n"] > 1:
        lines.append(f"    mean +- std over {stats['placed']['n']} realizations: "
                     + ", ".join(f"{m} {stats[m]['mean']:.3f} +- {stats[m]['std']:.3f}" for m in METRICS))
    return lines


def _panel(ax, cfgs: list[tuple[dict, str, str, str]], segment: int, ylabel: str, ylim, title: str) -> list[str]:
    """Draw ``(configuration, column, label, color)`` curves on ``ax``; return the printed lines of what is not drawn."""
    notes, greedy, end = [], set(), 0
    for cfg, column, label, color in cfgs:
        why = cfg["missing"]
        if why is None:
            w = wide(cfg, column)
            if len(w) < segment:
                why = f"runs of {len(w):,} episodes are shorter than one segment of {segment:,}"
        if why is not None:
            notes.append(f"{cfg['configuration']} {column}: not drawn: {why}")
            continue
        draw(ax, segment_stats(episode_stats(w), segment), f"{label}: {w.shape[1]} finished realization(s)", color)
        greedy |= {r["greedy_from"] for r in finished(cfg)}
        end = max(end, len(w))
    for i, g in enumerate(sorted(greedy)):
        ax.axvline(g, color="0.4", ls=":", lw=1, label=None if i else "greedy from here")
    ax.set(xlabel="episode", ylabel=ylabel, ylim=ylim, xlim=(0, end or 1))
    ax.set_title(title, fontsize=8)
    if end:
        ax.legend(loc="upper left", fontsize=7)
    if notes:
        ax.text(0.5, 0.5, "\n".join(textwrap.fill(n, 48) for n in notes), transform=ax.transAxes, ha="center",
                va="center", fontsize=7)
    return notes


def make(runs: Path, out: Path, preset: str = "cpu", segment: int = 1000) -> dict:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if segment < 1:
        raise ValueError(f"--segment must be >= 1, got {segment}")
    plain, clutter = configurations(runs, preset)
    if plain["missing"] and clutter["missing"]:
        raise FileNotFoundError(f"no finished realization of {plain['variant']} or {clutter['variant']} in {runs}")
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 3.8))
    notes = _panel(a, [(plain, "grasped", "grasped", "tab:blue"), (plain, "placed", "placed", "tab:red")], segment,
                   "bottles per episode", (0, 2), f"(a) bottles grasped (blue) and placed (red), no clutter\n"
                   f"{plain['variant']}: {status(plain)}")
    notes += _panel(b, [(plain, "return", "no clutter", "tab:blue"), (clutter, "return", "clutter", "tab:red")], segment,
                    "return (sum of rewards)", (0, 4), "(b) sum of rewards without (blue) and with (red) distractors\n"
                    f"no clutter: {status(plain)}\nclutter: {status(clutter)}")
    files = save(fig, out, "bottles_curves")
    plt.close(fig)
    lines = [f"bottles on coasters, mean +- std across finished realizations, {segment:,}-episode blocks"]
    for cfg in (plain, clutter):
        lines.append(f"  {cfg['configuration']} ({cfg['variant']}): {status(cfg) if cfg['runs'] else cfg['missing']}")
        lines += greedy_lines(cfg)
    lines += [f"  {n}" for n in notes]
    print("\n".join(lines))
    return {"configurations": [{k: v for k, v in c.items() if k != "episodes"} for c in (plain, clutter)],
            "segment": segment, "files": files}


def cli(make, module: str, doc: str, argv: list[str] | None, segment: bool = True, cross: bool = False,
        out: Path = OUT) -> int:
    """``RUNS [--out DIR] [--preset cpu] [--segment 1000] [--cross FILE]``; bad input -> one line, exit 2."""
    p = parser(module, doc)
    p.add_argument("runs", type=Path, help="results folder of hsa train (bottles or sixdof)")
    p.add_argument("--out", type=Path, default=out, help=f"where to write the files (default: {out.parent.name}/{out.name}/)")
    p.add_argument("--preset", default="cpu", help="protocol preset of the runs (default cpu)")
    if segment:
        p.add_argument("--segment", type=int, default=1000, help="episodes per curve segment (default 1000)")
    if cross:
        p.add_argument("--cross", type=Path, default=None, help="cross-test records (JSON list), optional")
    a = p.parse_args(argv)
    extra = {k: getattr(a, k) for k in ("segment", "cross") if hasattr(a, k)}
    return exit_code(p.prog, lambda: make(a.runs, a.out, a.preset, **extra))


def main(argv: list[str] | None = None) -> int:
    return cli(make, "paper_figs.bottles_curves", __doc__, argv)


if __name__ == "__main__":
    sys.exit(main())
