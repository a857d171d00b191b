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

Run: ``python -m paper_figs.upright_large_sessions RUNS [RUNS ...] [--out DIR]``, e.g.
``paper_figs/data/upright paper_figs/data/upright_large``.  Writes ``upright_large_sessions.png/.pdf/.md/.json``
into ``--out`` (default the first RUNS).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from analysis.curves import failure_mixtures, finished_realizations, load_episodes
from analysis.results import markdown_table, read_json

from . import exit_code
from ._tabular import save
from ._upright import PAPER_ZD, publish, run_config
from .upright_zd_table import LOWEST_RETURN, PAPER_SESSIONS

THRESHOLD = 3.0
"""A realization whose last-window return is below this failed (the issue's line: ideal and large end near 3.9)."""
COLOURS = {"bfloat16": "tab:blue", "float32": "tab:orange"}


def sessions(folders: list[Path], variant: str, last: int = 1000) -> list[dict]:
    """One record per finished realization of ``variant`` in ``folders``: its folder, index, precision, mean
    return over the last ``last`` episodes and over the ``last`` under epsilon before its greedy phase (``None``
    without room for them), its :func:`second_grasp_misses`, wall hours, networks fitted at once and the return per episode.
    A realization index found twice is an error: the same seed run twice is one sample, not two."""
    out, seen = [], {}
    for folder in folders:
        folder = Path(folder)
        if not (folder / variant).is_dir():
            raise FileNotFoundError(f"{folder} has no {variant}/ (a results folder of hsa train upright --levels large)")
        done = finished_realizations(folder, variant)
        if not done:
            raise FileNotFoundError(f"{folder / variant} holds no finished realization")
        wide = load_episodes(folder, variant, column="return")
        if len(wide) < last:
            raise ValueError(f"{folder / variant} has {len(wide):,} episodes, fewer than --last {last:,}")
        for d in done:
            r = int(d.name[1:])
            if r in seen:
                raise ValueError(f"realization {r} is in both {seen[r]} and {folder}; keep one of them")
            seen[r] = folder
            ret = wide[r].to_numpy(np.float64)
            cfg = run_config(d)
            g = int(cfg["greedy_from"])
            summary = read_json(d / "summary.json", ("wall_s",), recover=f"delete {d} to run it again")
            out.append({"folder": str(folder), "realization": r, "precision": cfg["precision"],
                        "final": float(ret[-last:].mean()), "second_misses": second_grasp_misses(d, g),
                        "epsilon": float(ret[g - last:g].mean()) if last <= g <= len(ret) else None,
                        "hours": float(summary["wall_s"]) / 3600,
                        "fit_threads": int(summary.get("fit_threads") or 1), "returns": ret})
    return sorted(out, key=lambda s: s["realization"])


def second_grasp_misses(d: Path, greedy_from: int) -> float | None:
    """Grasps per greedy episode that took nothing with one peg already on a disk, from a realization's per-stage
    records (``reward_t*``, ``holding_t*`` of ``episodes.parquet``); ``None`` for runs recorded without them."""
    import pandas as pd
    from analysis.upright import misses_by_placed
    ep = pd.read_parquet(d / "episodes.parquet")
    tmax = sum(c.startswith("reward_t") for c in ep.columns)
    greedy = ep.iloc[greedy_from:]
    if not tmax or greedy.empty:
        return None
    hold = greedy[[f"holding_t{t}" for t in range(tmax)]].to_numpy()
    if (hold < 0).any():   # some greedy episodes were played before the records existed
        return None
    return misses_by_placed(greedy[[f"reward_t{t}" for t in range(tmax)]].to_numpy(), hold).get(1, 0.0)


def failure_odds(n: int, failed: int, rate: float) -> dict:
    """The chance of ``failed`` or fewer failures in ``n`` sessions at failure rate ``rate``, and the exact 95 %
    (Clopper-Pearson) interval of the rate given ``failed`` of ``n``.

    >>> r = failure_odds(10, 0, 0.3)
    >>> round(r["p_at_most"], 4), [round(x, 3) for x in r["rate_ci"]]
    (0.0282, [0.0, 0.308])
    """
    from scipy.stats import binom, binomtest
    ci = binomtest(failed, n).proportion_ci(0.95, method="exact")
    return {"n": n, "failed": failed, "rate": rate, "p_at_most": float(binom.cdf(failed, n, rate)),
            "rate_ci": [float(ci.low), float(ci.high)]}


def summarise(folders: list[Path], preset: str = "cpu", last: int = 1000, threshold: float = THRESHOLD) -> tuple:
    """``(sessions, result)``: the realizations (:func:`sessions`) and what they say against the paper (the
    failures, the mixture that fits the paper's mu and sigma, the odds of so few failures at its rate, a verdict)."""
    variant = f"standard-large-{preset}"
    got = sessions(folders, variant, last)
    finals = np.array([s["final"] for s in got])
    failed = [s for s in got if s["final"] < threshold]
    ok = finals[finals >= threshold]
    mu, sigma = PAPER_ZD["large"]
    mixture, odds = None, None
    if ok.size and ok.mean() > mu:
        rows = [r for r in failure_mixtures(mu, sigma, PAPER_SESSIONS, float(ok.mean()), LOWEST_RETURN) if r["possible"]]
        mixture = min(rows, key=lambda r: abs(r["sigma"] - sigma)) if rows else None
    if mixture is not None:
        odds = failure_odds(len(got), len(failed), mixture["failed"] / PAPER_SESSIONS)
    n = len(got)
    text = (f"{n} realizations of {variant}: {len(failed)} end below {threshold:g} over their last {last:,} episodes "
            f"(range {finals.min():.3f}-{finals.max():.3f}; mean {finals.mean():.3f}, std across realizations "
            f"{finals.std(ddof=1) if n > 1 else 0.0:.3f}), against the paper's mu {mu} and sigma {sigma} over "
            f"{PAPER_SESSIONS} sessions.")
    if mixture is not None:
        text += (f" The paper's mu and sigma fit {PAPER_SESSIONS - mixture['failed']} sessions ending at ours "
                 f"({ok.mean():.2f}) and {mixture['failed']} failing near {mixture['failure_return']:.2f} (sigma "
                 f"{mixture['sigma']:.2f}). Were ours to fail at that rate ({mixture['failed']} in {PAPER_SESSIONS}), "
                 f"{len(failed)} or fewer failures in {n} would have probability {odds['p_at_most']:.3f}; our failure "
                 f"rate's exact 95 % interval is {odds['rate_ci'][0]:.2f}-{odds['rate_ci'][1]:.2f}.")
    result = {"variant": variant, "last": last, "threshold": threshold, "paper": {"mu": mu, "sigma": sigma,
              "sessions": PAPER_SESSIONS}, "realizations": n, "failed": [s["realization"] for s in failed],
              "finals": {str(s["realization"]): s["final"] for s in got},
              "precision": {str(s["realization"]): s["precision"] for s in got},
              "epsilon": {str(s["realization"]): s["epsilon"] for s in got},
              "second_misses": {str(s["realization"]): s["second_misses"] for s in got},
              "mean": float(finals.mean()), "std": float(finals.std(ddof=1)) if n > 1 else 0.0,
              "success_mean": float(ok.mean()) if ok.size else None, "mixture": mixture, "odds": odds, "verdict": text}
    return got, result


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
          f"`python -m paper_figs.upright_large_sessions {' '.join(str(f) for f in folders)}`", "",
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
    p = argparse.ArgumentParser(prog="python -m paper_figs.upright_large_sessions", description=__doc__.split("\n\n")[0])
    p.add_argument("runs", type=Path, nargs="+", help="results folders holding standard-large-<preset>/")
    p.add_argument("--out", type=Path, default=None, help="where to write the figure and table (default: the first RUNS)")
    p.add_argument("--preset", default="cpu", help="protocol preset of the runs (default cpu)")
    p.add_argument("--last", type=int, default=1000, help="episodes at the end averaged per realization (default 1000)")
    p.add_argument("--threshold", type=float, default=THRESHOLD, help=f"failure line (default {THRESHOLD:g})")
    p.add_argument("--segment", type=int, default=1000, help="episodes per curve point (default 1000)")
    a = p.parse_args(argv)
    return exit_code(p.prog, lambda: make(a.runs, a.out or a.runs[0], a.preset, a.last, a.threshold, a.segment))


if __name__ == "__main__":
    sys.exit(main())
