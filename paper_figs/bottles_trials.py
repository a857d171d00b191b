"""Bottles on coasters: trial changes of the cpu preset against the kept runs, over their first episodes (issue 13).

Each subfolder of TRIALS is a results folder of ``hsa train bottles`` (no clutter) whose protocol differs from the
kept runs' in a few fields (:func:`paper_figs._upright.change` names them; the horizon aside), e.g.
``hsa train bottles --set eps_decay=0,1000 --set n_episodes=25000 --set greedy_from=24000 --out TRIALS/NAME``.
Every configuration is compared over the same first ``--episodes`` episodes, under its training policy
(epsilon; a trial's own greedy phase lies after the horizon): bottles grasped and placed per episode in windows
of ``--window`` episodes, the realizations' mean.  A trial helps where its placed per episode in the last
window exceeds the kept runs' by more than twice their spread across realizations (with one kept
realization: at least doubles it) and by at least 0.05.

A trial with fewer episodes than the horizon is left out and named; RUNS may be one of the trials (e.g. the
longest one, to compare the others over more episodes), which is then not compared with itself.

Run: ``python -m paper_figs.bottles_trials RUNS TRIALS [--episodes 19000] [--window 1000] [--variant V] [--name N]
[--out DIR]`` with RUNS holding the kept ``standard-bottles-cpu`` (``paper_figs/data/bottles``; ``--variant
standard-bottles-n_clutter3-cpu`` for the clutter runs) and TRIALS e.g. ``paper_figs/data/bottles_trials``.  Writes
``N.png/.pdf/.md/.json`` (default ``bottles_trials``) into ``--out`` (default TRIALS).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from analysis.curves import episode_stats, finished_realizations, load_episodes, segment_stats
from analysis.results import markdown_table, write_json, write_text
from analysis.runner import FINISHED
from hsa_full.agents.config import preset

from . import exit_code
from ._tabular import draw, save
from ._upright import change, change_label, run_config
from .bottles_table import realization_ids

HORIZON = preset("cpu", domain="bottles").greedy_from
"""Episodes compared by default: the cpu preset's training-policy episodes (19,000), before its greedy phase."""
KEPT = "standard-bottles-cpu"
"""The variant folder (no clutter, cpu preset) of the kept runs that every trial is measured against."""
MIN_GAIN = 0.05
"""Placed per episode a trial must gain over the kept runs to count as helping, whatever their spread."""
COLOURS = ("tab:red", "tab:green", "tab:purple", "tab:brown", "tab:olive", "tab:cyan")


def _load(folder: Path, variant: str, episodes: int) -> dict:
    """Grasped and placed per episode (one column per finished realization) over the first ``episodes``."""
    done = finished_realizations(folder, variant)
    got = {"folder": str(folder), "variant": variant, "config": run_config(done[0])}
    for m in ("grasped", "placed"):
        wide = load_episodes(folder, variant, column=m)
        if len(wide) < episodes:
            raise ValueError(f"{Path(folder) / variant} has {len(wide):,} episodes, fewer than --episodes {episodes:,}")
        got[m] = wide.iloc[:episodes].astype(np.float64)
    return got


def trials(folder: Path, variant: str) -> list[tuple[str, Path]]:
    """``(name, results folder)`` of each subfolder of ``folder`` with a finished realization of ``variant``."""
    if not Path(folder).is_dir():
        raise FileNotFoundError(f"{folder} is not a folder of trial runs")
    found = [(p.name, p) for p in sorted(Path(folder).iterdir())
             if (p / variant).is_dir() and any((r / FINISHED).exists() for r in (p / variant).iterdir())]
    if not found:
        raise FileNotFoundError(f"{folder} holds no finished trial of {variant}")
    return found


def compare(runs: Path, folder: Path, episodes: int = HORIZON, variant: str = KEPT, window: int = 1_000) -> dict:
    """Window means of the kept runs and every trial, and which trials help; writes nothing."""
    if not 1 <= window <= episodes:
        raise ValueError(f"--episodes must be at least the window of {window:,} episodes, got {episodes:,}")
    got, left_out = {"kept": _load(runs, variant, episodes)}, {}
    for name, f in trials(folder, variant):
        if Path(f).resolve() == Path(runs).resolve():
            continue                                   # the kept runs may be one of the trials: not against itself
        n = run_config(finished_realizations(f, variant)[0])["n_episodes"]
        if n < episodes:
            left_out[name] = f"{n:,} episodes, fewer than the {episodes:,} compared"
            continue
        got[name] = _load(f, variant, episodes)
        got[name]["change"] = change(got[name]["config"], got["kept"]["config"])
    starts = list(range(0, episodes - window + 1, window))
    kept_last = got["kept"]["placed"].iloc[starts[-1]:starts[-1] + window].mean()
    spread = float(kept_last.std(ddof=1)) if len(kept_last) > 1 else None
    out = {}
    for k, g in got.items():
        blocks = {m: [float(g[m].iloc[s:s + window].to_numpy().mean()) for s in starts] for m in ("grasped", "placed")}
        rec = {"folder": g["folder"], "realizations": [int(c) for c in g["placed"].columns],
               "change": {f: list(x) for f, x in g.get("change", {}).items()}, **blocks}
        if k != "kept":
            d = blocks["placed"][-1] - float(kept_last.mean())
            rec["placed_gain"] = d
            rec["helps"] = bool(d > max(2 * spread, MIN_GAIN) if spread is not None
                                else d > max(float(kept_last.mean()), MIN_GAIN))
        out[k] = rec
    return {"episodes": episodes, "window": window, "starts": starts, "kept_spread": spread, "configurations": out,
            "helps": [k for k, r in out.items() if r.get("helps")], "left_out": left_out}


def make(runs: Path, folder: Path, out: Path, episodes: int = HORIZON, variant: str = KEPT, window: int = 1_000,
         name: str = "bottles_trials") -> dict:
    result = compare(runs, folder, episodes, variant, window)
    starts, confs = result["starts"], result["configurations"]
    rows = []
    for k, r in confs.items():
        row = {"configuration": k, "change": "kept run" if k == "kept" else change_label(
            {f: tuple(x) for f, x in r["change"].items()}), "realizations": realization_ids(r["realizations"])}
        row.update({f"{s:,}": f"{g:.2f} / {p:.3f}" for s, g, p in zip(starts, r["grasped"], r["placed"])})
        rows.append(row)
    last = f"{starts[-1]:,}-{starts[-1] + window - 1:,}"
    verdict = (f"Placed per episode in episodes {last}: kept {confs['kept']['placed'][-1]:.3f}; "
               + "; ".join(f"{k} {r['placed'][-1]:.3f} ({r['placed_gain']:+.3f})" for k, r in confs.items() if k != "kept")
               + ". Helps: " + (", ".join(result["helps"]) or "none") + "."
               + "".join(f" Left out: {k} ({why})." for k, why in result["left_out"].items()))
    md = [f"# Bottles on coasters: trials of the cpu preset ({variant}), first {episodes:,} episodes", "",
          f"Grasped / placed per episode under the training policy, per {window:,}-episode window (column: its first "
          "episode), mean over the realizations named; change: the protocol fields in which a trial differs from the kept run. "
          "`python -m paper_figs.bottles_trials`.", "", markdown_table(rows, list(rows[0])), "", verdict, ""]
    _figure(result, out, name, variant)
    write_text(Path(out) / f"{name}.md", "\n".join(md))
    write_json(Path(out) / f"{name}.json", dict(result, variant=variant, verdict=verdict))
    print("\n".join(md))
    return result


def _figure(result: dict, out: Path, name: str, variant: str) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import pandas as pd
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), sharex=True)
    w = result["window"]
    mid = [s + w / 2 for s in result["starts"]]
    for i, (k, r) in enumerate(result["configurations"].items()):
        c = "tab:blue" if k == "kept" else COLOURS[(i - 1) % len(COLOURS)]
        label = (f"kept run ({realization_ids(r['realizations'])})" if k == "kept" else
                 f"{k} ({realization_ids(r['realizations'])}): {change_label({f: tuple(x) for f, x in r['change'].items()})}")
        for ax, m in zip(axes, ("grasped", "placed")):
            draw(ax, pd.DataFrame({"episode": mid, "mean": r[m], "std": 0.0}), label, c)
    for ax, m in zip(axes, ("grasped", "placed")):
        ax.set(xlabel="episode", ylabel=f"bottles {m} per episode", ylim=(0, 2), xlim=(0, result["episodes"]),
               title=f"{m}, mean per {w:,}-episode window (training policy)")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=7, frameon=False)
    fig.suptitle(f"bottles on coasters: trial changes of the cpu preset ({variant})", fontsize=10)
    fig.tight_layout(rect=(0, 0.12, 1, 1))
    save(fig, out, name)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m paper_figs.bottles_trials", description=__doc__.split("\n\n")[0])
    p.add_argument("runs", type=Path, help="results folder with the kept standard-bottles-cpu runs")
    p.add_argument("trials", type=Path, help="folder with one subfolder (a results folder) per trial")
    p.add_argument("--out", type=Path, default=None, help="where to write the figure and table (default: TRIALS)")
    p.add_argument("--episodes", type=int, default=HORIZON, help=f"horizon compared (default {HORIZON}: the preset's greedy_from)")
    p.add_argument("--variant", default=KEPT, help=f"variant folder compared (default {KEPT})")
    p.add_argument("--window", type=int, default=1_000, help="episodes per window (default 1000)")
    p.add_argument("--name", default="bottles_trials", help="file name of the outputs (default bottles_trials)")
    a = p.parse_args(argv)
    return exit_code(p.prog, lambda: make(a.runs, a.trials, a.out or a.trials, a.episodes, a.variant, a.window, a.name))


if __name__ == "__main__":
    sys.exit(main())
