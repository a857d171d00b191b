"""Do some z-d ``large`` sessions fail?  Our ``large`` realizations one by one, beside the paper's mu and sigma
(upright pegs on disks, issue 16 item 1).

The paper's ``large`` row (mu 2.83, sigma 1.75 over 10 sessions) sits far below our realizations, which end
with ``ideal``.  Read as a spread across sessions, it fits a mixture: most sessions ending where ours do and a
few failing (:func:`analysis.curves.failure_mixtures`; for 3.90 the fit is 3 failures near 0.3).  This script
pools every finished ``standard-large-<preset>`` realization from one or more results folders (e.g. the kept
bfloat16 runs and later float32 ones, which cannot share one folder because their protocols differ), takes
each one's mean return over its last ``--last`` episodes, counts those below ``--threshold``, and asks how
likely so few failures would be if our protocol failed as often as the mixture says the paper's did
(binomial; with the exact Clopper-Pearson interval of our own failure rate).

Run: ``python -m investigations.upright_large_sessions RUNS [RUNS ...] [--out DIR]``, e.g.
``paper_figs/data/upright paper_figs/data/upright_large``.  Writes ``upright_large_sessions.png/.pdf/.md/.json``
into ``--out`` (default ``investigations/out/``).
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from analysis.figures import save
from analysis.results import markdown_table
from analysis.scripts import exit_code, parser
from analysis.studies.upright_large_sessions import THRESHOLD, summarise
from analysis.upright import PAPER_SESSIONS, PAPER_ZD
from investigations import OUT, publish

COLOURS = {"bfloat16": "tab:blue", "float32": "tab:orange"}


def make(folders: list[Path], out: Path, preset: str = "cpu", last: int = 1000, threshold: float = THRESHOLD,
         segment: int = 1000) -> dict:
    got, result = summarise(folders, preset, last, threshold)
    table = [{"realization": s["realization"], "folder": s["folder"], "precision": s["precision"],
              f"return, last {last:,}": f"{s['final']:.3f}",
              f"under epsilon, {last:,} before greedy": "-" if s["epsilon"] is None else f"{s['epsilon']:.3f}",
              "second grasps missed per greedy episode": "-" if s["second_misses"] is None else f"{s['second_misses']:.3f}",
              "failed": "yes" if s["final"] < threshold else "no",
              "wall (h)": f"{s['hours']:.2f}", "fit threads": s["fit_threads"]} for s in got]
    files = _figure(got, result, out, segment)
    md = ["# Upright pegs, z-d large: our realizations beside the paper's 10 sessions", "",
          f"`python -m investigations.upright_large_sessions {' '.join(str(f) for f in folders)}`", "",
          markdown_table(table, list(table[0])), "", result["verdict"], ""]
    result["files"] = files + ["upright_large_sessions.md", "upright_large_sessions.json"]
    return publish(out, "upright_large_sessions", md, result)


def _figure(got: list[dict], result: dict, out: Path, segment: int) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    mixture, last, threshold = result["mixture"], result["last"], result["threshold"]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(10, 3.8), gridspec_kw={"width_ratios": (3, 2)})
    labelled = set()
    for s in got:
        r = s["returns"]
        k = len(r) // segment
        seg = r[: k * segment].reshape(k, segment).mean(axis=1)
        c = COLOURS.get(s["precision"], "tab:gray")
        ax.plot((np.arange(k) + 1) * segment, seg, color=c, lw=1, alpha=0.8,
                label=None if s["precision"] in labelled else f"ours, {s['precision']}")
        labelled.add(s["precision"])
    ax.axhline(threshold, color="0.4", ls=":", lw=1, label=f"failure line ({threshold:g})")
    ax.set(xlabel="episode", ylabel=f"return, mean per {segment:,} episodes", ylim=(0, 4),
           title="each realization of large")
    ax.legend(loc="lower right", fontsize=8)
    rng = np.random.default_rng(0)  # fixed jitter: the figure regenerates byte for byte
    for s in got:
        bx.scatter(rng.uniform(-0.12, 0.12), s["final"], color=COLOURS.get(s["precision"], "tab:gray"), s=22, zorder=3)
    mu, sigma = PAPER_ZD["large"]
    bx.errorbar([1], [mu], yerr=[sigma], fmt="s", color="k", capsize=4, label=f"paper: mu {mu} +- sigma {sigma}")
    if mixture is not None:
        k = mixture["failed"]
        ys = [result["success_mean"]] * (PAPER_SESSIONS - k) + [mixture["failure_return"]] * k
        bx.scatter(2 + np.linspace(-0.15, 0.15, PAPER_SESSIONS), ys, facecolors="none", edgecolors="k", s=22,
                   label=f"a mixture that fits it: {PAPER_SESSIONS - k} at ours, {k} failed")
    bx.axhline(threshold, color="0.4", ls=":", lw=1)
    bx.set(xticks=[0, 1, 2], xlim=(-0.5, 2.5), ylim=(0, 4.3), ylabel=f"mean return, last {last:,} episodes",
           title="per realization / session")
    bx.set_xticklabels([f"ours ({len(got)})", "paper (10)", "mixture"], fontsize=8)
    bx.legend(loc="lower left", fontsize=7)
    fig.suptitle("upright pegs on disks, standard HSA with z-d large", fontsize=10)
    fig.tight_layout()
    files = save(fig, out, "upright_large_sessions")
    plt.close(fig)
    return files


def main(argv: list[str] | None = None) -> int:
    p = parser("investigations.upright_large_sessions", __doc__)
    p.add_argument("runs", type=Path, nargs="+", help="results folders holding standard-large-<preset>/")
    p.add_argument("--out", type=Path, default=OUT, help="where to write the figure and table (default: investigations/out/)")
    p.add_argument("--preset", default="cpu", help="protocol preset of the runs (default cpu)")
    p.add_argument("--last", type=int, default=1000, help="episodes at the end averaged per realization (default 1000)")
    p.add_argument("--threshold", type=float, default=THRESHOLD, help=f"failure line (default {THRESHOLD:g})")
    p.add_argument("--segment", type=int, default=1000, help="episodes per curve point (default 1000)")
    a = p.parse_args(argv)
    return exit_code(p.prog, lambda: make(a.runs, a.out, a.preset, a.last, a.threshold, a.segment))


if __name__ == "__main__":
    sys.exit(main())
