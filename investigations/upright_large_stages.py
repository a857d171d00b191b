"""Which overt stage loses the reward?  Greedy episodes of finished z-d ``large`` realizations, stage by stage
(upright pegs on disks, issue 16 item 1).

Some ``large`` realizations end about 0.5 below the rest (README, issue 16).  Their training records hold each
episode's return and pegs placed but, for runs made before the trainer recorded rewards per stage, not which
stage missed.  This script plays each realization's final networks greedily on the same fresh scenes and counts,
per episode, the grasps and places ending with each reward (:func:`analysis.upright.stage_outcomes`): a grasp
earning 0 took nothing, -1 took a peg off a disk; a place earning 0 left the peg off a free disk.  It also lists
the commonest stage sequences (:func:`analysis.upright.stage_patterns`) and, per kind of grasp, how far each
level's chosen cell lay from a free peg (:func:`analysis.upright.grasp_foci`), which names the level that erred,
which hand height level 1 chose, and how often a lone free peg was taken by its height, beside the shortest peg the
finer levels can still reach from each level-1 height (:func:`analysis.upright.shortest_graspable`).

Two steps, as weights are not kept in the repository (records are); ``evaluate`` plays trained networks:

- ``evaluate FOLDER [FOLDER ...] --out FILE.json``: realization folders holding ``weights.npz`` (or
  results folders holding ``standard-large-<preset>/r*/``); adds one record per realization to ``FILE.json``
  (a realization already there is replaced).
- ``table FILE.json [--out DIR]``: ``upright_large_stages.md/.json/.png/.pdf`` from those records (default into
  ``investigations/out/``).
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from analysis.figures import save
from analysis.results import markdown_table, write_json
from analysis.scripts import exit_code, parser
from analysis.studies.upright_large_stages import (LOWER, OUTCOMES, PATTERN_SHARE, evaluate_folders, merge,
                                                   misses_by_peg, read_eval, realization_folders, summarise)
from investigations import OUT, publish


def make(path: Path, out: Path, lower: float = LOWER) -> dict:
    result = summarise(path, lower)
    recs, text = result["records"], result["verdict"]
    table = [{"realization": r["realization"], "mode": "lower" if r["final"] < lower else "upper",
              "return, last 1,000 of training": f"{r['final']:.3f}",
              "greedy scenes": f"{r['stages']['episodes']:,}", "greedy return": f"{r['greedy_return_mean']:.3f}",
              **{f"{what} (per episode)": f"{r['stages'][k]:.3f}" for k, what in OUTCOMES},
              **{f"{what} (per episode)": f"{v:.3f}" for what, v in misses_by_peg(r).items()}} for r in recs]
    files = _figure(recs, out, lower, result["heights"])
    md = ["# Upright pegs, z-d large: where greedy episodes lose reward, stage by stage", "",
          f"`python -m investigations.upright_large_stages table {path}`", "",
          markdown_table(table, list(table[0])), "", text, "",
          f"Stage sequences of at least {PATTERN_SHARE:.0%} of the greedy episodes (G grasp, P place, with the "
          "stage's reward):", ""]
    md += [f"- r{r['realization']}: " + "; ".join(f"{k} {v:.1%}" for k, v in r.get("patterns", {}).items()
                                                  if v >= PATTERN_SHARE) for r in recs] + [""]
    md += ["Grasps by pegs on disks as the stage began and reward: how many, and the median xy distance (mm) from the "
           "cell chosen at each level (1 first) to the nearest peg not on a disk:", ""]
    md += [f"- r{r['realization']}: " + "; ".join(f"{k} ({g['grasps']}): " + "/".join(f"{1000 * m:.0f}" for m in g["median_m"])
                                                  for k, g in r.get("foci", {}).items()) for r in recs] + [""]
    heights = result["heights"]
    if heights:
        bins = heights["rows"][0]["one_free_peg"]["bins_mm"]
        rows = [{"realization": x["realization"],
                 f"level-1 hand at {heights['highest_level1_mm']} mm (share of grasps)": f"{x['top_share']:.2f}",
                 **{f"{lo}-{hi} mm": "-" if not n else f"{t:.2f} ({n})"
                    for lo, hi, n, t in zip(bins[:-1], bins[1:], x["one_free_peg"]["grasps"], x["one_free_peg"]["took"])}}
                for x in heights["rows"]]
        floor = ", ".join(f"{z} mm: {v:.1f} mm" for z, v in heights["shortest_graspable_mm"].items())
        md += ["Grasps with one peg off the disks (its second grasp, or a retry), by that peg's height: the share that "
               "took it (grasps); and how often level 1 chose its highest hand height. The shortest peg a grasp can "
               f"take from each level-1 hand height: {floor}.", "", markdown_table(rows, list(rows[0])), ""]
    result["files"] = files + ["upright_large_stages.md", "upright_large_stages.json"]
    return publish(out, "upright_large_stages", md, result)


def _figure(recs: list[dict], out: Path, lower: float, heights: dict | None) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2 if heights else 1, figsize=(11.0 if heights else 6.4, 3.6), squeeze=False)
    ax = axes[0, 0]
    x = np.arange(len(recs))
    bars = [(what, [misses_by_peg(r)[what] for r in recs], c)
            for what, c in zip(misses_by_peg(recs[0]), ("tab:orange", "tab:red"))]
    bars += [(what, [r["stages"][k] for r in recs], c) for (k, what), c in zip(OUTCOMES[1:], ("tab:purple", "tab:gray"))]
    width = 0.8 / len(bars)
    for j, (what, ys, c) in enumerate(bars):
        ax.bar(x + (j - (len(bars) - 1) / 2) * width, ys, width, color=c, label=what)
    ax.set_xticks(x)
    ax.set_xticklabels([f"r{r['realization']}\n{r['final']:.2f}" + ("\nlower" if r["final"] < lower else "")
                        for r in recs], fontsize=8)
    ax.set(ylabel="stages per greedy episode", xlabel="realization, final training return",
           title="standard HSA, z-d large: the stages that earn nothing or cost")
    ax.legend(fontsize=8)
    if heights:
        _heights_panel(axes[0, 1], heights)
    fig.tight_layout()
    files = save(fig, out, "upright_large_stages")
    plt.close(fig)
    return files


def _heights_panel(ax, heights: dict) -> None:
    """Share of lone free pegs taken per height bin (:func:`height_summary`), one line per realization, beside the
    shortest peg reachable from the highest level-1 hand height."""
    for x in heights["rows"]:
        b = np.array(x["one_free_peg"]["bins_mm"], float)
        low = x["lower"]
        ax.plot((b[:-1] + b[1:]) / 2, x["one_free_peg"]["took"], marker="o", ms=3, lw=1.5 if low else 1,
                color="tab:red" if low else "tab:blue", alpha=1 if low else 0.6,
                label=f"r{x['realization']} ({'lower' if low else 'upper'})")
    top = heights["highest_level1_mm"]
    ax.axvline(heights["shortest_graspable_mm"][top], color="k", ls="--", lw=1,
               label=f"shortest peg reachable from\nlevel-1 hand height {top} mm")
    ax.set(xlabel="height of the one free peg (mm)", ylabel="share of grasps that took it", ylim=(-0.03, 1.05),
           title="grasps with one free peg, by its height")
    ax.legend(fontsize=7, loc="lower right")


def main(argv: list[str] | None = None) -> int:
    p = parser("investigations.upright_large_stages", __doc__)
    sub = p.add_subparsers(dest="step", required=True)
    e = sub.add_parser("evaluate", help="greedy episodes of finished realizations (needs their weights)")
    e.add_argument("folders", type=Path, nargs="+", help="realization folders, or results folders holding them")
    e.add_argument("--out", type=Path, required=True, help="JSON file of records (added to when it exists)")
    e.add_argument("--preset", default="cpu", help="protocol preset of results folders (default cpu)")
    e.add_argument("--scenes", type=int, default=1000, help="greedy scenes per realization (default 1000)")
    e.add_argument("--seed", type=int, default=1, help="seed of the scenes (default 1)")
    t = sub.add_parser("table", help="the table and figure from the records")
    t.add_argument("records", type=Path, help="JSON file written by evaluate")
    t.add_argument("--out", type=Path, default=OUT, help="folder of the outputs (default investigations/out/)")
    t.add_argument("--lower", type=float, default=LOWER, help=f"final return below which a realization is in the "
                   f"lower mode (default {LOWER:g})")
    a = p.parse_args(argv)
    return exit_code(p.prog, lambda: _evaluate(a) if a.step == "evaluate" else make(a.records, a.out, a.lower))


def _evaluate(a) -> None:
    folders = realization_folders(a.folders, a.preset)
    if a.out.exists():
        read_eval(a.out)   # a broken records file fails now, not after the evaluations
    print(f"wrote {write_json(a.out, merge(a.out, evaluate_folders(folders, a.scenes, a.seed)))}")


if __name__ == "__main__":
    sys.exit(main())
