"""What the figure scripts share: a curve drawn with its band, saving a figure as png and pdf, the tabular
figures' exact ceiling and printed numbers, and the ``RUNS [--out DIR]`` command line."""
from __future__ import annotations

from pathlib import Path

from .curves import final_performance, load_episodes
from .results import write_figure
from .scripts import exit_code, parser


def draw(ax, seg, label: str, color: str) -> None:
    """Mean line and a +-1 std band (alpha 0.3), as in the paper."""
    x, mu, sd = seg["episode"].to_numpy(), seg["mean"].to_numpy(), seg["std"].to_numpy()
    ax.plot(x, mu, color=color, label=label, lw=1.5)
    ax.fill_between(x, mu - sd, mu + sd, color=color, alpha=0.3, lw=0)


def ceiling(ax, value: int) -> None:
    """The exact optimum as a dashed line."""
    ax.axhline(value, color="0.3", ls="--", lw=1, label=f"exact optimum ({value})")


def summary(runs: Path, variant: str, seg) -> dict:
    """The numbers a curve ends on: its last plotted point, and the final performance of the
    realizations over their last 1,000 episodes (the last tenth of shorter runs)."""
    last = seg.iloc[-1]
    wide = load_episodes(runs, variant)
    return {"variant": variant, "last_point_episode": float(last["episode"]), "last_point_mean": float(last["mean"]),
            "last_point_std": float(last["std"]), "final": final_performance(wide, min(1000, max(1, len(wide) // 10)))}


def report(title: str, rows: list[dict]) -> str:
    """The printed lines: per curve its last plotted point and the final performance with its CI."""
    lines = [title]
    for r in rows:
        f = r["final"]
        lines.append(f"  {r['variant']:24s} last point (episode {r['last_point_episode']:.0f}): "
                     f"{r['last_point_mean']:.3f} +- {r['last_point_std']:.3f}; last {f['episodes']} episodes over "
                     f"{f['realizations']} realizations: {f['mean']:.3f} (95% CI {f['ci'][0]:.3f}-{f['ci'][1]:.3f})")
    return "\n".join(lines)


def save(fig, out: Path, stem: str) -> list[str]:
    """``stem.png`` and ``stem.pdf`` in ``out``, atomically."""
    files = []
    for ext in ("png", "pdf"):
        write_figure(fig, Path(out) / f"{stem}.{ext}")
        files.append(f"{stem}.{ext}")
    return files


def finish(fig, out: Path, stem: str, rows: list[dict], best: int) -> dict:
    """Save the figure, print its numbers, and return them with the file names."""
    import matplotlib.pyplot as plt
    files = save(fig, out, stem)
    plt.close(fig)
    print(report(f"{stem}: pegs placed per episode", rows))
    return {"optimum": best, "curves": rows, "files": files}


def main(make, module: str, doc: str, argv: list[str] | None, out: Path) -> int:
    """The command line of a figure script drawn from one results folder: ``RUNS [--out DIR]`` (default ``out``);
    bad input -> one line, exit 2."""
    p = parser(module, doc)
    p.add_argument("runs", type=Path, help="results folder holding the realizations")
    p.add_argument("--out", type=Path, default=out, help=f"where to write the figure (default: {_shown(out)})")
    a = p.parse_args(argv)
    return exit_code(p.prog, lambda: make(a.runs, a.out))


def _shown(out: Path) -> str:
    """A default output folder as the help shows it: relative to the repository (``paper_figs/out``)."""
    root = Path(__file__).resolve().parents[1]
    try:
        return str(Path(out).resolve().relative_to(root))
    except ValueError:
        return str(out)
