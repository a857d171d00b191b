"""Table of every upright run in a results folder: finished or not, return, wall time and where it went.

Reads each realization's ``summary.json`` (written at every checkpoint, so unfinished runs show
their progress).  Time columns: ``act`` = network forward passes while acting, ``sense`` = rendering
sense images (standard: world.observe; lookahead: candidate crops), ``world`` = scene sampling and
move-effect, ``replay`` = storing experiences, ``train`` = training rounds, ``ckpt`` = checkpoints and
results files.

Run: ``python -m paper_figs.extra.upright_runs RUNS [--out DIR]``; writes ``upright_runs.md``.
"""
from __future__ import annotations

import sys
from pathlib import Path

from analysis.figures import main as figure_main
from analysis.results import markdown_table, read_json, write_text
from analysis.realizations import summary
from analysis.runner import FINISHED
from paper_figs import OUT


def rows(runs: Path) -> list[dict]:
    out = []
    for s in sorted(Path(runs).glob("*/r*/summary.json")):
        d = s.parent
        keys = ("timers_s", "episodes_done", "final_return_mean", "final_return_std", "wall_s", "load_average_1min")
        sm = read_json(s, keys, recover=f"delete {d} to restart that realization")
        if (d / FINISHED).exists():   # a finished one through the reader: the summary its marker records
            sm = summary(d)
        if not (all(isinstance(sm.get(k), (int, float)) for k in keys[1:5]) and sm["load_average_1min"]):
            raise ValueError(f"{s} is damaged (its returns, wall time or load are not numbers)")
        t = sm["timers_s"]
        out.append({"variant": d.parent.name, "run": d.name,
                    "finished": "yes" if (d / FINISHED).exists() else f"no ({sm['episodes_done']:,} episodes)",
                    "return": f"{sm['final_return_mean']:.3f} +- {sm['final_return_std']:.3f}",
                    "wall_h": f"{sm['wall_s'] / 3600:.2f}",
                    **{k: f"{t.get(k, 0.0):.0f}" for k in ("act", "sense", "world", "replay", "train", "checkpoint")},
                    "load": f"{min(sm['load_average_1min']):.1f}-{max(sm['load_average_1min']):.1f}"})
    if not out:
        raise FileNotFoundError(f"no upright runs (*/r*/summary.json) in {runs}")
    return out


def make(runs: Path, out: Path) -> str:
    cols = ["variant", "run", "finished", "return", "wall_h", "act", "sense", "world", "replay", "train",
            "checkpoint", "load"]
    table = markdown_table(rows(runs), cols)
    write_text(Path(out) / "upright_runs.md", "Upright runs: return over the last 1,000 episodes done (mean +- "
               "per-episode std), wall hours, seconds per activity, 1-minute load average at checkpoints\n\n"
               + table + "\n")
    print(table)
    return table


def main(argv: list[str] | None = None) -> int:
    return figure_main(make, "paper_figs.extra.upright_runs", __doc__, argv, OUT)


if __name__ == "__main__":
    sys.exit(main())
