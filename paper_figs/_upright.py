"""What the upright-pegs figures share: the runs they read, the paper's numbers, curve summaries, the CLI, and
the protocol difference of a trial run from a kept one (:func:`change`, also used by the bottles trials).

Runs are the runner's folders ``RUNS/<variant>/r0000/`` written by ``hsa train upright`` (variant
names like ``standard-L123-cpu``, :func:`analysis.upright.variant_name`); only finished
realizations are read.  Curves follow the paper's method (:mod:`analysis.curves`): per episode
the mean and sample std across realizations, then both averaged over segments.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from analysis.curves import episode_stats, final_performance, finished_realizations, load_episodes, segment_stats
from analysis.results import read_json, write_json, write_text

from . import exit_code
from ._tabular import draw, save

PAPER_HOURS = {"L123": 1.29, "L1": 2.55, "lookahead": 3.67}
"""Wall time per realization in the paper (GTX 1080 + Core i7): standard L = 3, L = 1 (DQN), lookahead."""
PAPER_ZD = {"small": (2.69, 1.32), "ideal": (3.91, 0.01), "large": (2.83, 1.75)}
"""The paper's z-d table: mean and std of the return over the last 1,000 episodes of 10 sessions."""


def curve(runs: Path, variant: str, segment: int, last: int = 1000) -> tuple:
    """Segment curve of ``variant`` and its numbers: final return (per-realization means, and pooled per
    episode), wall hours per realization."""
    wide = load_episodes(runs, variant, column="return")
    seg = segment_stats(episode_stats(wide), segment)
    last = min(last, len(wide))
    tail = wide.iloc[-last:].to_numpy(np.float64)
    done = finished_realizations(runs, variant)
    hours = [read_json(d / "summary.json", ("wall_s",), recover=f"delete {d} to run that realization again")["wall_s"]
             / 3600 for d in done]
    greedy_from = read_json(done[0] / "task.json", ("config",),
                            recover=f"delete {done[0]} to run that realization again")["config"]["greedy_from"]
    row = {"variant": variant, "realizations": wide.shape[1], "episodes": len(wide),
           "final": final_performance(wide, last), "pooled_std": float(tail.std(ddof=1)),
           "greedy_from": int(greedy_from), "hours_mean": float(np.mean(hours)), "hours_std": float(np.std(hours, ddof=1)) if len(hours) > 1 else 0.0}
    return seg, row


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
    p = argparse.ArgumentParser(prog=f"python -m {module}", description=doc.split("\n\n")[0])
    p.add_argument("runs", type=Path, help="results folder of hsa train upright")
    p.add_argument("--out", type=Path, default=None, help="where to write the figure (default: RUNS)")
    p.add_argument("--preset", default="cpu", help="protocol preset of the runs (default cpu)")
    p.add_argument("--segment", type=int, default=1000, help="episodes per curve segment (default 1000)")
    a = p.parse_args(argv)
    return exit_code(p.prog, lambda: make(a.runs, a.out or a.runs, a.preset, a.segment))


def publish(out: Path, stem: str, md: list[str], result: dict) -> dict:
    """Write a script's table ``stem.md`` (the lines ``md``) and numbers ``stem.json`` (``result``) into ``out``,
    each atomically, print the table and return ``result``."""
    write_text(Path(out) / f"{stem}.md", "\n".join(md))
    write_json(Path(out) / f"{stem}.json", result)
    print("\n".join(md))
    return result


def run_config(folder: Path) -> dict:
    """The protocol (``task.json``'s ``config``) of one realization folder."""
    return read_json(folder / "task.json", ("config",), recover=f"delete {folder} to run that realization again")["config"]


def first_returns(runs: Path, variant: str, episodes: int, shorter: bool = False) -> tuple:
    """``(wide, config)``: the return per episode and finished realization over the first ``episodes`` episodes
    (``shorter``: or all there are; else fewer is a ValueError), and the protocol of the first realization."""
    done = finished_realizations(runs, variant)
    if not done:
        raise FileNotFoundError(f"{Path(runs) / variant} holds no finished realization")
    wide = load_episodes(runs, variant, column="return")
    episodes = min(episodes, len(wide)) if shorter else episodes
    if len(wide) < episodes:
        raise ValueError(f"{Path(runs) / variant} has {len(wide):,} episodes, fewer than --episodes {episodes:,}")
    return wide.iloc[:episodes], run_config(done[0])


def horizon_args(p: argparse.ArgumentParser, window: int) -> None:
    """The options of the scripts that compare short runs over their first episodes: --episodes, --preset, --window."""
    p.add_argument("--episodes", type=int, default=10_000, help="horizon compared (default 10000)")
    p.add_argument("--preset", default="cpu", help="protocol preset of the runs (default cpu)")
    p.add_argument("--window", type=int, default=window, help=f"episodes per window and segment (default {window})")


NOT_A_CHANGE = ("n_episodes", "greedy_from", "checkpoint_every")
"""Fields in which a short candidate run may differ from the kept runs without that being its candidate cause."""


def change(cfg: dict, base: dict) -> dict:
    """The protocol fields in which ``cfg`` differs from ``base`` (``{field: (base value, value)}``), the horizon
    aside.  Both are first brought to today's form (:func:`analysis.upright.normalise_config`), so that a field added
    since the kept runs were made counts at its default there.

    >>> change({"steps_per_round": 158, "checkpoint_every": 5, "lr": 1e-4}, {"steps_per_round": 79})
    {'steps_per_round': (79, 158)}
    """
    from analysis.upright import normalise_config
    cfg, base = (normalise_config({"train": c})["train"] for c in (cfg, base))
    return {k: (base.get(k), v) for k, v in cfg.items() if k not in NOT_A_CHANGE and base.get(k) != v}


def change_label(diff: dict) -> str:
    """``lr 0.0001 -> 0.0003, ...`` for a :func:`change`, or ``no change``."""
    return ", ".join(f"{k} {a} -> {b}" for k, (a, b) in diff.items()) or "no change"
