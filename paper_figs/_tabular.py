"""What both tabular figures share: the runs they read, the exact ceiling, drawing a curve with its band."""
from __future__ import annotations

from pathlib import Path

from analysis.curves import final_performance, load_episodes, pooled
from hsa_theory.grid import Grid
from hsa_theory.solve import overt_values

from . import exit_code


def optimum(runs: Path, variant: str) -> int:
    """The exact optimum of pegs placed per episode on the runs' grid: ``V*`` at the start (empty hand,
    nothing placed, t = 0) from the theory core's exact solver."""
    cfg = pooled(runs, variant)[0][1]["config"]
    return int(overt_values(Grid(cfg["m"], cfg["n"]))[0, 0, 0])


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
    from analysis.results import write_figure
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


def main(make, module: str, doc: str, argv: list[str] | None) -> int:
    """The command line of a tabular figure script: ``RUNS [--out DIR]``; bad input -> one line, exit 2."""
    import argparse
    p = argparse.ArgumentParser(prog=f"python -m {module}", description=doc.split("\n\n")[0])
    p.add_argument("runs", type=Path, help="results folder holding the realizations")
    p.add_argument("--out", type=Path, default=None, help="where to write the figure (default: RUNS)")
    a = p.parse_args(argv)
    return exit_code(p.prog, lambda: make(a.runs, a.out or a.runs))
