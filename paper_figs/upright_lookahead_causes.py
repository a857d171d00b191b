"""Why lookahead HSA ends lower than standard HSA under the cpu preset (upright pegs on disks, issue 16 item 2).

The paper finds the two alike; our 30,000-episode cpu runs end at about 3.4 (lookahead) against 3.9 (standard),
and the gap is already there at 10,000 episodes.  Each *candidate* cause is a short run of lookahead with one
protocol field changed (``hsa train upright --variant lookahead --set FIELD=VALUE --set n_episodes=10000
--set greedy_from=10000 ...``), kept in a subfolder of CANDIDATES, one candidate per subfolder.  A candidate is
described by the fields in which it differs from the kept lookahead runs (the horizon and the checkpoint
interval aside).  A candidate that differs only in ``precision`` is the *control*: where there is one, the other
candidates of that precision are measured against it, else against the kept lookahead runs of the same seeds.

For the last ``--window`` episodes of the horizon the table gives each configuration's mean return (under the
epsilon schedule; no greedy phase inside it), its change against lookahead (same realizations), and the share of
the standard - lookahead gap that change closes.  A candidate *separates* when its change exceeds twice the
spread (std) of the kept lookahead realizations there and it closes at least half the gap.

Run: ``python -m paper_figs.upright_lookahead_causes RUNS CANDIDATES [--episodes 10000] [--out DIR]`` with RUNS the
30,000-episode runs (``paper_figs/data/upright``) and CANDIDATES e.g. ``paper_figs/data/upright_lookahead``.
Writes ``upright_lookahead_causes.png/.pdf/.md/.json`` into ``--out`` (default CANDIDATES).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from analysis.curves import episode_stats, finished_realizations, segment_stats
from analysis.results import markdown_table

from . import exit_code
from ._tabular import draw, save
from ._upright import change, change_label, first_returns, horizon_args, publish

STANDARD, LOOKAHEAD = "standard-L123", "lookahead-lookahead"
"""The kept 30,000-episode runs compared (variant folder names without their preset)."""
WINDOW = 1000
COLOURS = ("tab:green", "tab:purple", "tab:brown", "tab:olive", "tab:cyan", "tab:pink", "tab:gray")


def _load(runs: Path, variant: str, episodes: int) -> dict:
    wide, cfg = first_returns(runs, variant, episodes)
    return {"variant": variant, "folder": str(runs), "wide": wide, "config": cfg}


def candidates(folder: Path, preset: str = "cpu") -> list[tuple[str, Path, str]]:
    """``(name, results folder, variant)`` for each subfolder of ``folder`` that holds one lookahead variant with a
    finished realization, sorted by name (a subfolder without one is skipped: a run still going)."""
    if not Path(folder).is_dir():
        raise FileNotFoundError(f"{folder} is not a folder of candidate runs")
    found = []
    for sub in sorted(p for p in Path(folder).iterdir() if p.is_dir()):
        variants = [v.name for v in sub.iterdir() if v.is_dir() and v.name.startswith("lookahead-")
                    and v.name.endswith(f"-{preset}") and finished_realizations(sub, v.name)]
        if len(variants) > 1:
            raise ValueError(f"{sub} holds {len(variants)} lookahead configurations ({', '.join(variants)}); "
                             "keep one candidate per subfolder")
        if variants:
            found.append((sub.name, sub, variants[0]))
    if not found:
        raise FileNotFoundError(f"{folder} holds no finished lookahead candidate run")
    return found


def _window_means(wide, lo: int, hi: int) -> dict[int, float]:
    return {int(r): float(wide[r].to_numpy(np.float64)[lo:hi].mean()) for r in wide.columns}


def compare(runs: Path, cands: Path, episodes: int = 10_000, preset: str = "cpu", window: int = WINDOW) -> tuple[dict, dict]:
    """``(configurations, result)``: the kept standard and lookahead runs and every candidate over the first
    ``episodes`` episodes, the last window's numbers and the verdict, without writing anything."""
    if not 1 <= window <= episodes:
        raise ValueError(f"--episodes must be at least the window of {window:,} episodes, got {episodes:,}")
    got = {"standard": _load(runs, f"{STANDARD}-{preset}", episodes),
           "lookahead": _load(runs, f"{LOOKAHEAD}-{preset}", episodes)}
    base = got["lookahead"]["config"]
    for name, folder, variant in candidates(cands, preset):
        g = _load(folder, variant, episodes)
        g["change"] = change(g["config"], base)
        got[name] = g
    lo, hi = episodes - window, episodes
    means = {k: _window_means(g["wide"], lo, hi) for k, g in got.items()}
    controls = {got[k]["config"]["precision"]: k for k in got
                if k not in ("standard", "lookahead") and set(got[k]["change"]) == {"precision"}}
    noise = float(np.std(list(means["lookahead"].values()), ddof=1)) if len(means["lookahead"]) > 1 else None
    rows, out = [], {}
    for k, g in got.items():
        reals = sorted(means[k])
        m = float(np.mean([means[k][r] for r in reals]))
        row = {"configuration": k, "change": change_label(g.get("change", {})) if k not in ("standard", "lookahead")
               else f"kept cpu run ({g['config']['precision']})", "realizations": len(reals),
               f"return {lo:,}-{hi - 1:,}": f"{m:.3f}", "against": "", "change in return": "", "gap closed": ""}
        rec = {"variant": g["variant"], "folder": g["folder"], "realizations": reals, "mean": m,
               "per_realization": {str(r): means[k][r] for r in reals},
               "change": {f: list(v) for f, v in g.get("change", {}).items()}}
        if k not in ("standard", "lookahead"):
            ref = controls.get(g["config"]["precision"])
            ref = "lookahead" if ref in (None, k) else ref
            shared = [r for r in reals if r in means[ref] and r in means["standard"]]
            if not shared:
                raise ValueError(f"candidate {k} has realizations {reals}; none of them is in {ref} and standard")
            delta = float(np.mean([means[k][r] - means[ref][r] for r in shared]))
            gap = float(np.mean([means["standard"][r] - means[ref][r] for r in shared]))
            closed = delta / gap if gap > 0 else None
            separates = (noise is not None and delta > 2 * noise and closed is not None and closed >= 0.5)
            rec.update(reference=ref, shared=shared, delta=delta, gap=gap, closed=closed, separates=separates)
            row.update({"against": ref, "change in return": f"{delta:+.3f}",
                        "gap closed": "n/a" if closed is None else f"{100 * closed:.0f} %"})
        rows.append(row)
        out[k] = rec
    gap_all = out["standard"]["mean"] - out["lookahead"]["mean"]
    tested = [k for k in out if k not in ("standard", "lookahead")]
    causes = [k for k in tested if out[k]["separates"] and k not in controls.values()]
    verdict = (f"Episodes {lo:,}-{hi - 1:,}: standard {out['standard']['mean']:.3f}, lookahead "
               f"{out['lookahead']['mean']:.3f} (gap {gap_all:.3f}; lookahead's realizations spread "
               f"{'n/a' if noise is None else f'{noise:.3f}'} std). "
               + "; ".join(f"{k} ({change_label(got[k]['change'])}): {out[k]['mean']:.3f}, {out[k]['delta']:+.3f} against "
                           f"{out[k]['reference']}" + ("" if out[k]["closed"] is None
                                                       else f", {100 * out[k]['closed']:.0f} % of the gap")
                           for k in tested) + ". ")
    if causes:
        verdict += ("Separates (change above twice the seed spread, at least half the gap): "
                    + ", ".join(f"{k} ({change_label(got[k]['change'])})" for k in causes) + ".")
    else:
        verdict += "No candidate separates (change above twice the seed spread and at least half the gap)."
    result = {"episodes": episodes, "window": [lo, hi], "seed_spread": noise, "gap": gap_all,
              "configurations": out, "causes": causes, "verdict": verdict}
    return got, dict(result, rows=rows)


def make(runs: Path, cands: Path, out: Path, episodes: int = 10_000, preset: str = "cpu", window: int = WINDOW) -> dict:
    got, result = compare(runs, cands, episodes, preset, window)
    rows = result.pop("rows")
    _figure(got, result, out, episodes, window)
    md = ["# Upright pegs: why lookahead ends lower than standard (candidate causes, first "
          f"{episodes:,} episodes)", "",
          "Mean return over the last window of the horizon, under the epsilon schedule. Change in return: against "
          "the reference's same realizations (the precision control where there is one, else the kept lookahead "
          "runs); gap closed: that change over standard - reference. `python -m paper_figs.upright_lookahead_causes`.", "",
          markdown_table(rows, list(rows[0])), "", result["verdict"], ""]
    return publish(out, "upright_lookahead_causes", md, result)


def _figure(got: dict, result: dict, out: Path, episodes: int, window: int) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 3.8), gridspec_kw={"width_ratios": (3, 2)})
    colours = {"standard": "tab:blue", "lookahead": "tab:red"}
    names = list(got)
    for i, k in enumerate(names):
        c = colours.get(k, COLOURS[(i - 2) % len(COLOURS)])
        label = k if k in colours else f"{k}: {change_label(got[k]['change'])}"
        draw(ax, segment_stats(episode_stats(got[k]["wide"]), window), label, c)
        vals = list(result["configurations"][k]["per_realization"].values())
        bx.scatter([i] * len(vals), vals, color=c, s=18, zorder=3)
        bx.hlines(np.mean(vals), i - 0.3, i + 0.3, color=c, lw=2)
    ax.set(xlabel="episode", ylabel="return (sum of rewards)", ylim=(0, 4), xlim=(0, episodes),
           title=f"per {window:,}-episode segment (mean +- std over realizations)")
    ax.legend(loc="lower right", fontsize=7)
    lo, hi = result["window"]
    bx.set(xticks=range(len(names)), ylabel=f"mean return, episodes {lo:,}-{hi - 1:,}",
           title="per realization (dots) and mean (bar)")
    bx.set_xticklabels(names, rotation=30, ha="right", fontsize=8)
    fig.suptitle("upright pegs on disks: lookahead against standard HSA, candidate causes of the gap", fontsize=10)
    fig.tight_layout()
    save(fig, out, "upright_lookahead_causes")
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m paper_figs.upright_lookahead_causes", description=__doc__.split("\n\n")[0])
    p.add_argument("runs", type=Path, help="results folder with standard-L123-cpu and lookahead-lookahead-cpu")
    p.add_argument("candidates", type=Path, help="folder with one subfolder (a results folder) per candidate")
    p.add_argument("--out", type=Path, default=None, help="where to write the figure and table (default: CANDIDATES)")
    horizon_args(p, WINDOW)
    a = p.parse_args(argv)
    return exit_code(p.prog, lambda: make(a.runs, a.candidates, a.out or a.candidates, a.episodes, a.preset, a.window))


if __name__ == "__main__":
    sys.exit(main())
