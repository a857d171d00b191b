"""Greedy episodes of finished z-d ``large`` realizations, stage by stage (upright pegs on disks, issue 16 item 1):
:func:`evaluate_folders` plays each realization's final networks on the same fresh scenes; :func:`summarise` and
:func:`height_summary` read the records it wrote.  Its script: ``python -m investigations.upright_large_stages``."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from analysis.realizations import run_config
from analysis.results import read_json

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
        e, g = evaluate(d, scenes=scenes, seed=seed), grasp_foci(d, scenes, seed)
        rec = {"realization": int(d.name[1:]), "folder": str(d), "final": float(summary["final_return_mean"]),
               "levels": run_config(d)["levels"],
               "greedy_return_mean": e["greedy_return_mean"], "placed_mean": e["placed_mean"],
               "stages": e["stages"], "patterns": e["patterns"], "misses_by_placed": e["misses_by_placed"],
               "scenes": e["scenes"], "seed": seed, "foci": g["groups"], "one_free_peg": g["one_free_peg"]}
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
    heights = height_summary(recs, lower)
    if heights:
        text += " " + heights["text"]
    return {"records": recs, "lower_line": lower, "modes": modes, "heights": heights, "verdict": text}


def top_share(rec: dict) -> tuple[int, float]:
    """The highest level-1 hand height (mm) among the record's grasps and the share of its grasps that chose it."""
    counts: dict[int, int] = {}
    for g in rec["foci"].values():
        for z, c in g.get("level1_z_mm", {}).items():
            counts[int(z)] = counts.get(int(z), 0) + c
    top = max(counts)
    return top, counts[top] / sum(counts.values())


def short_pegs_taken(rec: dict, below_mm: float) -> tuple[float, int]:
    """Share of grasps with one free peg that took it when the peg was in a height bin ending at or below
    ``below_mm``, and how many such grasps there were."""
    h = rec["one_free_peg"]
    rows = [(n, t) for hi, n, t in zip(h["bins_mm"][1:], h["grasps"], h["took"]) if hi <= below_mm and n]
    n = sum(k for k, _ in rows)
    return (sum(k * t for k, t in rows) / n if n else float("nan")), n


def height_summary(recs: list[dict], lower: float = LOWER) -> dict | None:
    """Whether the lower mode's level 1 holds the hand too high for short pegs: per record the share of grasps at
    the highest level-1 hand height and the share of lone short pegs taken, with the shortest peg that height can
    reach (:func:`analysis.upright.shortest_graspable`); None when no record has the per-height counts."""
    from analysis.upright import shortest_graspable
    from hsa_full.core.levels import level_preset
    recs = [r for r in recs if "one_free_peg" in r and all("level1_z_mm" in g for g in r["foci"].values())]
    if not recs:
        return None
    floor = shortest_graspable(level_preset(recs[0].get("levels", "large")))
    top = max(floor)
    cut = max(b for b in recs[0]["one_free_peg"]["bins_mm"] if b <= floor[top])
    rows = []
    for r in recs:
        z, share = top_share(r)
        took, n = short_pegs_taken(r, cut)
        rows.append({"realization": r["realization"], "lower": r["final"] < lower, "one_free_peg": r["one_free_peg"],
                     "top_share": share if z == top else 0.0, "short_took": took, "short_grasps": n})

    def mean(key, low):
        v = [x[key] for x in rows if x["lower"] == low and np.isfinite(x[key])]
        return float(np.mean(v)) if v else float("nan")

    low = [x["realization"] for x in rows if x["lower"]]
    text = (f"Level 1 holds the hand at its highest cell ({top} mm) in {mean('top_share', True):.0%} of the lower "
            f"mode's grasps (realization{'s' if len(low) > 1 else ''} {', '.join(map(str, low))}) against "
            f"{mean('top_share', False):.0%} of the upper mode's; from there the finer levels cannot bring the hand "
            f"low enough to take a peg shorter than {floor[top]:.1f} mm (`shortest_graspable`), and a lone free peg "
            f"under {cut} mm is taken in {mean('short_took', True):.0%} of the lower mode's grasps against "
            f"{mean('short_took', False):.0%} of the upper mode's.") if low else ""
    return {"highest_level1_mm": top, "shortest_graspable_mm": floor, "short_below_mm": cut, "rows": rows,
            "text": text}
