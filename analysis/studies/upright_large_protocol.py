"""Short trials of z-d ``ideal`` and ``large`` under one changed protocol field (upright pegs on disks, issue 16
item 1): per trial whether it singles out ``large`` (:func:`compare`).  Its script:
``python -m investigations.upright_large_protocol``."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from analysis.curves import finished_realizations, load_episodes
from analysis.realizations import change, change_label, run_config

from .upright_large_sessions import second_grasp_misses

LEVELS = ("ideal", "large")


KEPT = {"ideal": "L123", "large": "large"}
"""The kept runs' levels name per trial levels name (``ideal`` is ``L123``'s list under its z-d table name)."""


THRESHOLD = 3.0


WINDOW = 1000


def _returns(folder: Path, variant: str) -> tuple[dict[int, np.ndarray], dict, dict[int, Path]]:
    """Return per episode of each finished realization of ``variant`` in ``folder``, its protocol, and the
    realization folders by realization."""
    done = finished_realizations(folder, variant)
    wide = load_episodes(folder, variant, column="return")
    return ({int(r): wide[r].to_numpy(np.float64) for r in wide.columns}, run_config(done[0]),
            {int(d.name[1:]): d for d in done})


def trial(folder: Path, preset: str = "cpu", window: int = WINDOW, threshold: float = THRESHOLD) -> dict:
    """The numbers of one trial folder: per levels name and realization its greedy and under-epsilon means."""
    got, cfgs = {}, {}
    for lv in LEVELS:
        variant = f"standard-{lv}-{preset}"
        if not (Path(folder) / variant).is_dir():
            raise FileNotFoundError(f"trial {folder} has no {variant}/ (run it with hsa train upright --levels {lv})")
        returns, cfgs[lv], dirs = _returns(folder, variant)
        g = int(cfgs[lv]["greedy_from"])
        if not window <= g < int(cfgs[lv]["n_episodes"]):
            raise ValueError(f"{Path(folder) / variant} has greedy_from {g:,} and {cfgs[lv]['n_episodes']:,} episodes; "
                             f"a trial needs a greedy phase and {window:,} episodes under epsilon before it")
        got[lv] = {r: {"greedy": float(x[g:].mean()), "epsilon": float(x[g - window:g].mean()),
                       "stalled": bool(x[g:].mean() < threshold), "returns": x,
                       "second_misses": second_grasp_misses(dirs[r], g)} for r, x in returns.items()}
    other = change(cfgs["large"], cfgs["ideal"])
    other.pop("levels", None)
    if other:
        raise ValueError(f"trial {folder} runs ideal and large under different protocols ({change_label(other)}); "
                         "keep one protocol per trial")
    return {"name": Path(folder).name, "folder": str(folder), "levels": got, "config": cfgs["large"]}


def kept(folders: list[Path], lo: int, hi: int, preset: str = "cpu") -> dict:
    """The kept runs' mean return per realization over episodes ``lo``-``hi - 1``, per trial levels name (a
    realization found in two folders is an error: one seed is one sample)."""
    out = {}
    for lv, name in KEPT.items():
        variant, got = f"standard-{name}-{preset}", {}
        for folder in folders:
            if not (Path(folder) / variant).is_dir():
                continue
            returns, cfg, _ = _returns(folder, variant)
            for r, x in returns.items():
                if r in got:
                    raise ValueError(f"realization {r} of {variant} is in two of {', '.join(map(str, folders))}")
                if len(x) < hi:
                    raise ValueError(f"{Path(folder) / variant} has {len(x):,} episodes, fewer than {hi:,}")
                got[r] = {"epsilon": float(x[lo:hi].mean()), "precision": cfg["precision"], "config": cfg}
        if not got:
            raise FileNotFoundError(f"no finished {variant} in {', '.join(map(str, folders))}")
        out[lv] = got
    return out


def _finished(folder: Path, variant: str) -> bool:
    try:
        return bool(finished_realizations(folder, variant))
    except FileNotFoundError:
        return False


def _stats(v: list[float]) -> tuple[float, float]:
    return float(np.mean(v)), float(np.std(v, ddof=1)) if len(v) > 1 else 0.0


def spread_known(ideal: dict, large: dict) -> bool:
    """Whether both arms have two or more realizations, so that a seed spread can weigh their gap."""
    return min(len(large["realizations"]), len(ideal["realizations"])) > 1


def singles_out(ideal: dict, large: dict) -> bool:
    """Whether ``large`` stalls in more realizations than ``ideal``, or (with two or more realizations of each, so
    that a seed spread is known) its mean greedy return lies below ideal's by more than twice the larger spread.

    >>> def arm(g, std, n, stalled=()):
    ...     return {"greedy": g, "greedy_std": std, "realizations": list(range(n)), "stalled": list(stalled)}
    >>> singles_out(arm(3.9, 0.02, 3), arm(3.7, 0.05, 3)), singles_out(arm(3.9, 0.0, 1), arm(3.7, 0.0, 1))
    (True, False)
    >>> singles_out(arm(3.9, 0.0, 1), arm(3.3, 0.0, 1, stalled=[0]))
    True
    """
    if len(large["stalled"]) > len(ideal["stalled"]):
        return True
    if not spread_known(ideal, large):
        return False
    return bool(large["greedy"] - ideal["greedy"] < -2 * max(large["greedy_std"], ideal["greedy_std"]))


def compare(trials_folder: Path, runs: list[Path], preset: str = "cpu", window: int = WINDOW,
            threshold: float = THRESHOLD) -> tuple[list[dict], dict]:
    """``(trials, result)``: every trial under ``trials_folder`` (:func:`trial`; a subfolder without both finished
    runs is skipped: still going), and beside the kept runs whether each singles out ``large``; nothing is written."""
    if not Path(trials_folder).is_dir():
        raise FileNotFoundError(f"{trials_folder} is not a folder of trials")
    found = [trial(p, preset, window, threshold) for p in sorted(Path(trials_folder).iterdir())
             if p.is_dir() and all(_finished(p, f"standard-{lv}-{preset}") for lv in LEVELS)]
    if not found:
        raise FileNotFoundError(f"{trials_folder} holds no trial with finished ideal and large runs")
    out, rows, lines = [], [], []
    for t in found:
        g = int(t["config"]["greedy_from"])
        ref = kept(runs, g - window, g, preset)
        like = [k["config"] for k in ref["large"].values() if k["precision"] == t["config"]["precision"]]
        diff = change(t["config"], (like or [next(iter(ref["large"].values()))["config"]])[0])
        rec = {"name": t["name"], "folder": t["folder"], "change": {k: list(v) for k, v in diff.items()},
               "greedy_from": g, "levels": {}}
        for lv in LEVELS:
            reals = t["levels"][lv]
            greedy, spread = _stats([v["greedy"] for v in reals.values()])
            eps, _ = _stats([v["epsilon"] for v in reals.values()])
            keps, kspread = _stats([v["epsilon"] for v in ref[lv].values()])
            stalls = sorted(r for r, v in reals.items() if v["stalled"])
            rec["levels"][lv] = {"realizations": sorted(reals), "greedy": greedy, "greedy_std": spread,
                                 "epsilon": eps, "stalled": stalls,
                                 "per_realization": {str(r): {k: v[k] for k in ("greedy", "epsilon", "second_misses")}
                                                     for r, v in reals.items()},
                                 "kept_epsilon": keps, "kept_epsilon_std": kspread, "kept_realizations": sorted(ref[lv])}
            rows.append({"trial": t["name"], "levels": lv, "realizations": len(reals),
                         "greedy, per realization": " ".join(f"{reals[r]['greedy']:.2f}" for r in sorted(reals)),
                         "greedy": f"{greedy:.3f} +- {spread:.3f}", f"stalled (< {threshold:g})": f"{len(stalls)} of {len(reals)}",
                         f"under epsilon, {g - window:,}-{g - 1:,}": f"{eps:.3f}",
                         "second grasps missed per greedy episode, per realization": " ".join(
                             "-" if reals[r]["second_misses"] is None else f"{reals[r]['second_misses']:.3f}"
                             for r in sorted(reals)),
                         "kept runs there": f"{keps:.3f} +- {kspread:.3f} ({len(ref[lv])})"})
        i, la = rec["levels"]["ideal"], rec["levels"]["large"]
        gap = la["greedy"] - i["greedy"]
        kept_gap = la["kept_epsilon"] - i["kept_epsilon"]
        rec.update(gap=gap, kept_gap=kept_gap, singles_out=singles_out(i, la), spread_known=spread_known(i, la))
        lines.append(f"{t['name']} ({change_label(diff)}): greedy ideal {i['greedy']:.3f} +- {i['greedy_std']:.3f} "
                     f"({len(i['stalled'])} of {len(i['realizations'])} stalled), large {la['greedy']:.3f} +- "
                     f"{la['greedy_std']:.3f} ({len(la['stalled'])} of {len(la['realizations'])} stalled); large - ideal "
                     f"{gap:+.3f}, against {kept_gap:+.3f} under the kept protocol (episodes {g - window:,}-{g - 1:,}, "
                     f"under epsilon). " + ("It singles out large." if rec["singles_out"] else "It does not single out large.")
                     + ("" if rec["spread_known"] else " (One realization of ideal or large: its gap is not weighed against "
                                                "a seed spread, only stalls are counted.)"))
        out.append(rec)
    return found, {"threshold": threshold, "window": window, "trials": out, "rows": rows, "verdict": " ".join(lines)}
