"""What the upright-pegs figures share: drawing the curves of a results folder beside the paper's hours, and the
``RUNS [--out DIR] [--preset cpu] [--segment 1000]`` command line.

Runs are the runner's folders ``RUNS/<variant>/r0000/`` written by ``hsa train upright`` (variant
names like ``standard-L123-cpu``, :func:`analysis.upright.variant_name`); only finished
realizations are read (:func:`analysis.upright.curve`).  Curves follow the paper's method (:mod:`analysis.curves`):
per episode the mean and sample std across realizations, then both averaged over segments.
"""
from __future__ import annotations

from pathlib import Path

from analysis.figures import draw, save
from analysis.scripts import exit_code, parser
from analysis.upright import curve
from paper_figs import OUT


def describe(row: dict, paper_hours: float | None = None) -> str:
    f = row["final"]
    s = (f"  {row['variant']:24s} {row['realizations']} realization(s) x {row['episodes']} episodes: last "
         f"{f['episodes']} episodes {f['mean']:.3f} +- {f['std']:.3f} across realizations (95% CI {f['ci'][0]:.3f}-"
         f"{f['ci'][1]:.3f}; per-episode std {row['pooled_std']:.3f}); wall {row['hours_mean']:.2f} +- "
         f"{row['hours_std']:.2f} h per realization")
    if paper_hours is not None:
        s += f" (paper: {paper_hours} h on a GTX 1080)"
    return s


def curves_figure(runs: Path, out: Path, stem: str, curves: list[tuple], segment: int, title: str) -> dict:
    """Draw ``curves = [(variant, label, color, paper_hours), ...]``; save ``stem.png/.pdf``, print the numbers."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    rows, lines, end = [], [title], 0.0
    for variant, label, color, hours in curves:
        try:
            seg, row = curve(runs, variant, segment)
        except FileNotFoundError as e:  # draw what is finished, say what is not
            lines.append(f"  {variant:24s} not drawn: {e}")
            continue
        draw(ax, seg, label, color)
        rows.append(row)
        lines.append(describe(row, hours))
        end = max(end, float(seg["episode"].iloc[-1]))
    if not rows:
        raise FileNotFoundError(f"no finished realization of {', '.join(c[0] for c in curves)} in {runs}")
    for i, g in enumerate(sorted({r["greedy_from"] for r in rows})):
        ax.axvline(g, color="0.4", ls=":", lw=1, label=None if i else "greedy from here")
    ax.set(xlabel="episode", ylabel="return (sum of rewards)", ylim=(0, 4), xlim=(0, end))
    ax.legend(loc="lower right", fontsize=8)
    files = save(fig, out, stem)
    plt.close(fig)
    print("\n".join(lines))
    return {"curves": rows, "files": files}


def main(make, module: str, doc: str, argv: list[str] | None) -> int:
    """``RUNS [--out DIR] [--preset cpu] [--segment 1000]``; bad input -> one line, exit 2."""
    p = parser(module, doc)
    p.add_argument("runs", type=Path, help="results folder of hsa train upright")
    p.add_argument("--out", type=Path, default=OUT, help="where to write the figure (default: paper_figs/out/)")
    p.add_argument("--preset", default="cpu", help="protocol preset of the runs (default cpu)")
    p.add_argument("--segment", type=int, default=1000, help="episodes per curve segment (default 1000)")
    a = p.parse_args(argv)
    return exit_code(p.prog, lambda: make(a.runs, a.out, a.preset, a.segment))


