"""Which overt stage loses the reward?  Greedy episodes of finished z-d ``large`` realizations, stage by stage
(upright pegs on disks, issue 16 item 1).

Some ``large`` realizations end about 0.5 below the rest (README, issue 16).  Their training records hold each
episode's return and pegs placed but, for runs made before the trainer recorded rewards per stage, not which
stage missed.  This script plays each realization's final networks greedily on the same fresh scenes and counts,
per episode, the grasps and places ending with each reward (:func:`analysis.upright.stage_outcomes`): a grasp
earning 0 took nothing, -1 took a peg off a disk; a place earning 0 left the peg off a free disk.  It also lists
the commonest stage sequences (:func:`analysis.upright.stage_patterns`) and, per kind of grasp, how far each
level's chosen cell lay from a free peg (:func:`analysis.upright.grasp_foci`), which names the level that erred.

Two steps, as weights are not kept in the repository (records are):

- ``evaluate FOLDER [FOLDER ...] --out FILE.json``: realization folders holding ``weights.npz`` (or
  results folders holding ``standard-large-<preset>/r*/``); adds one record per realization to ``FILE.json``
  (a realization already there is replaced).
- ``table FILE.json [--out DIR]``: ``upright_large_stages.md/.json/.png/.pdf`` from those records.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from analysis.results import markdown_table, read_json, write_json

from . import exit_code
from ._tabular import save
from ._upright import publish

LOWER = 3.6
"""A realization whose final return (last 1,000 training episodes) is below this is in the lower mode."""
PATTERN_SHARE = 0.01
"""Stage sequences listed in the table: those of at least this share of a realization's greedy episodes."""
OUTCOMES = (("grasp 0", "grasp took nothing"), ("grasp -1", "grasp took a placed peg"), ("place 0", "place missed"))


def realization_folders(paths: list[Path], preset: str = "cpu") -> list[Path]:
    """The realization folders named by ``paths``: each one itself (it holds ``task.json``) or the finished
    realizations under its ``standard-large-<preset>/``."""
    out = []
    for p in map(Path, paths):
        if (p / "task.json").exists():
            out.append(p)
            continue
        found = sorted(d for d in (p / f"standard-large-{preset}").glob("r[0-9]*") if (d / "weights.npz").exists())
        if not found:
            raise FileNotFoundError(f"{p} is neither a realization folder nor holds finished realizations under "
                                    f"standard-large-{preset}/ with weights.npz")
        out += found
    return out


def evaluate_folders(folders: list[Path], scenes: int = 1000, seed: int = 1) -> list[dict]:
    """One record per realization folder: its final training return, and its greedy return, pegs placed and stage
    outcomes and stage sequences on ``scenes`` scenes drawn from ``seed`` (the same scenes for every realization)."""
    from analysis.upright import evaluate, grasp_foci
    if scenes < 1:
        raise ValueError(f"--scenes must be >= 1, got {scenes}")
    recs = []
    for d in folders:
        summary = read_json(d / "summary.json", ("complete",), recover=f"let {d} finish first")
        if not summary["complete"] or not (d / "weights.npz").exists():
            raise ValueError(f"{d} is not a finished realization (no weights.npz); let it finish first")
        e = evaluate(d, scenes=scenes, seed=seed)
        rec = {"realization": int(d.name[1:]), "folder": str(d), "final": float(summary["final_return_mean"]),
               "greedy_return_mean": e["greedy_return_mean"], "placed_mean": e["placed_mean"],
               "stages": e["stages"], "patterns": e["patterns"], "misses_by_placed": e["misses_by_placed"],
               "scenes": e["scenes"], "seed": seed,
               "foci": grasp_foci(d, scenes, seed)["groups"]}
        print(f"{d}: greedy {rec['greedy_return_mean']:.3f} over {rec['scenes']} scenes; "
              + ", ".join(f"{k} {v:.3f}" for k, v in e["stages"].items() if k != "episodes"))
        recs.append(rec)
    return recs


def merge(path: Path, recs: list[dict]) -> dict:
    """``path``'s records with ``recs`` replacing any of the same realization, sorted by realization, in the
    form the file holds (``{"records": [...]}``)."""
    old = read_eval(path) if Path(path).exists() else []
    by = {r["realization"]: r for r in old}
    by.update({r["realization"]: r for r in recs})
    return {"records": [by[k] for k in sorted(by)]}


def read_eval(path: Path) -> list[dict]:
    """Records written by ``evaluate``, checked; ``ValueError`` naming the file and the record otherwise."""
    recs = read_json(path, ("records",), recover="run the evaluate step again")["records"]
    if not isinstance(recs, list) or not recs:
        raise ValueError(f"{path}: expected a non-empty list of records written by the evaluate step")
    for i, r in enumerate(recs):
        if not isinstance(r, dict) or not {"realization", "final", "greedy_return_mean", "stages", "misses_by_placed"} <= set(r):
            raise ValueError(f"{path}: record {i} lacks realization, final, greedy_return_mean, stages or misses_by_placed")
        if not isinstance(r["stages"], dict) or any(k not in r["stages"] for k, _ in OUTCOMES):
            raise ValueError(f"{path}: record {i}'s stages lack {', '.join(k for k, _ in OUTCOMES)}")
    return recs


def misses_by_peg(rec: dict) -> dict[str, float]:
    """Grasps that took nothing per greedy episode, split by pegs already on disks (the record's ``misses_by_placed``)."""
    m = rec["misses_by_placed"]
    return {what: m.get(placed, 0.0) for placed, what in (("0", "grasp took nothing, no peg placed yet"),
                                                           ("1", "grasp took nothing, one peg placed"))}


def summarise(path: Path, lower: float = LOWER) -> dict:
    """The records of ``path`` (:func:`read_eval`) and what they say: per mode, the mean stages per greedy episode
    that earned nothing or cost, and where the lower mode's unrewarded second grasps looked at level 1."""
    recs = read_eval(path)
    modes = {}
    for name in ("lower", "upper"):
        group = [r for r in recs if (r["final"] < lower) == (name == "lower")]
        if group:
            split = [misses_by_peg(r) for r in group]
            modes[name] = {"realizations": [r["realization"] for r in group],
                           **{k: float(np.mean([r["stages"][k] for r in group])) for k, _ in OUTCOMES},
                           **{what: float(np.mean([m[what] for m in split])) for what in split[0]}}
    parts = []
    for name, m in modes.items():
        parts.append(f"{name} mode (realization{'s' if len(m['realizations']) > 1 else ''} "
                     f"{', '.join(map(str, m['realizations']))}): per greedy episode {m['grasp 0']:.3f} grasps take "
                     f"nothing ({m['grasp took nothing, one peg placed']:.3f} of them with one peg already placed), "
                     f"{m['grasp -1']:.3f} take a placed peg and {m['place 0']:.3f} places miss")
    text = "; ".join(parts)
    text = text[:1].upper() + text[1:] + "."
    level1 = [(r["realization"], r["foci"]["1 placed, reward 0"]["median_m"][0], r["foci"]["1 placed, reward 1"]["median_m"][0])
              for r in recs if r["final"] < lower and {"1 placed, reward 0", "1 placed, reward 1"} <= set(r.get("foci", {}))]
    if level1:
        text += (" The lower mode's second grasps that take nothing are off already at level 1: the cell it "
                 "chooses lies a median " + ", ".join(f"{1000 * a:.0f} mm (realization {k})" for k, a, _ in level1)
                 + " from the free peg, against " + ", ".join(f"{1000 * b:.0f} mm" for _, _, b in level1)
                 + " for the second grasps that take it.")
    return {"records": recs, "lower_line": lower, "modes": modes, "verdict": text}


def make(path: Path, out: Path, lower: float = LOWER) -> dict:
    result = summarise(path, lower)
    recs, text = result["records"], result["verdict"]
    table = [{"realization": r["realization"], "mode": "lower" if r["final"] < lower else "upper",
              "return, last 1,000 of training": f"{r['final']:.3f}",
              "greedy scenes": f"{r['stages']['episodes']:,}", "greedy return": f"{r['greedy_return_mean']:.3f}",
              **{f"{what} (per episode)": f"{r['stages'][k]:.3f}" for k, what in OUTCOMES},
              **{f"{what} (per episode)": f"{v:.3f}" for what, v in misses_by_peg(r).items()}} for r in recs]
    files = _figure(recs, out, lower)
    md = ["# Upright pegs, z-d large: where greedy episodes lose reward, stage by stage", "",
          f"`python -m paper_figs.upright_large_stages table {path}`", "",
          markdown_table(table, list(table[0])), "", text, "",
          f"Stage sequences of at least {PATTERN_SHARE:.0%} of the greedy episodes (G grasp, P place, with the "
          "stage's reward):", ""]
    md += [f"- r{r['realization']}: " + "; ".join(f"{k} {v:.1%}" for k, v in r.get("patterns", {}).items()
                                                  if v >= PATTERN_SHARE) for r in recs] + [""]
    md += ["Grasps by pegs on disks as the stage began and reward: how many, and the median xy distance (mm) from the "
           "cell chosen at each level (1 first) to the nearest peg not on a disk:", ""]
    md += [f"- r{r['realization']}: " + "; ".join(f"{k} ({g['grasps']}): " + "/".join(f"{1000 * m:.0f}" for m in g["median_m"])
                                                  for k, g in r.get("foci", {}).items()) for r in recs] + [""]
    result["files"] = files + ["upright_large_stages.md", "upright_large_stages.json"]
    return publish(out, "upright_large_stages", md, result)


def _figure(recs: list[dict], out: Path, lower: float) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 3.4))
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
    fig.tight_layout()
    files = save(fig, out, "upright_large_stages")
    plt.close(fig)
    return files


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m paper_figs.upright_large_stages", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="step", required=True)
    e = sub.add_parser("evaluate", help="greedy episodes of finished realizations (needs their weights)")
    e.add_argument("folders", type=Path, nargs="+", help="realization folders, or results folders holding them")
    e.add_argument("--out", type=Path, required=True, help="JSON file of records (added to when it exists)")
    e.add_argument("--preset", default="cpu", help="protocol preset of results folders (default cpu)")
    e.add_argument("--scenes", type=int, default=1000, help="greedy scenes per realization (default 1000)")
    e.add_argument("--seed", type=int, default=1, help="seed of the scenes (default 1)")
    t = sub.add_parser("table", help="the table and figure from the records")
    t.add_argument("records", type=Path, help="JSON file written by evaluate")
    t.add_argument("--out", type=Path, default=Path("paper_figs"), help="folder of the outputs (default paper_figs)")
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
