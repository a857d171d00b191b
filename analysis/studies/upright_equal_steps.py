"""L = 1 against L = 3 at equal episodes and equal gradient steps (upright pegs on disks, issue 16 item 3):
the three configurations over their first episodes and the verdict (:func:`compare`).  Its script:
``python -m investigations.upright_equal_steps``."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from analysis.curves import load_episodes
from analysis.realizations import first_returns

CONFIGS = (("L1", "runs", "standard-L1", "L = 1 (DQN), {} minibatches / round, {}", "gold"),
           ("L3", "runs", "standard-L123", "L = 3, {} minibatches / round, {}", "tab:blue"),
           ("L3-10", "steps", "standard-L123", "L = 3, {} minibatches / round, {}", "tab:green"),
           ("control", "control", "standard-L123", "L = 3, {} minibatches / round, {} (control)", "tab:purple"))
"""``(key, folder, variant without its preset, label, colour)``: which results folder (RUNS, STEPS or the optional
CONTROL) holds each configuration; the label takes its ``steps_per_round`` and ``precision``."""


EQUAL = ("L1", "L3-10")
"""The pair compared at equal episodes and equal gradient steps."""


WINDOW = 1000
"""Episodes per window of the table and per curve segment (the paper's 1,000-episode segments)."""


def configuration(runs: Path, variant: str, episodes: int, shorter: bool = False) -> dict:
    """One configuration's numbers over its first ``episodes`` episodes (``shorter``: or all it has): the return per
    realization (``wide``), the minibatches the level-1 grasp network took by then (mean over realizations), its protocol and the training seconds."""
    wide, cfg = first_returns(runs, variant, episodes, shorter)
    episodes = len(wide)
    ep = load_episodes(runs, variant, column="episode", file="rounds.parquet").iloc[:, 0].to_numpy()
    within = ep <= episodes          # a round follows its train_every episodes: the round at `episodes` counts
    per = load_episodes(runs, variant, column="batches_l1_grasp", file="rounds.parquet").to_numpy(np.float64)[within]
    secs = load_episodes(runs, variant, column="seconds", file="rounds.parquet").to_numpy(np.float64)[within]
    return {"variant": variant, "folder": str(runs), "wide": wide, "config": cfg, "realizations": wide.shape[1],
            "minibatches": float(per.sum(axis=0).mean()), "round_episode": ep[within],
            "cum_grasp_steps": per.mean(axis=1).cumsum(), "train_s": float(secs.sum(axis=0).mean())}


def windows(episodes: int, window: int = WINDOW) -> list[tuple[int, int]]:
    """The table's windows: the first, the middle and the last ``window`` episodes of the horizon.

    >>> windows(10_000)
    [(0, 1000), (5000, 6000), (9000, 10000)]
    """
    mid = (episodes // 2 // window) * window
    return sorted({(0, window), (mid, mid + window), (episodes - window, episodes)})


def welch(a: np.ndarray, b: np.ndarray) -> dict:
    """Welch's t-test of two sets of per-realization means (``p`` is None with fewer than 2 in a set)."""
    from scipy.stats import ttest_ind
    if min(a.size, b.size) < 2:
        return {"t": None, "p": None}
    t = ttest_ind(a, b, equal_var=False)
    return {"t": float(t.statistic), "p": float(t.pvalue)}


def compare(runs: Path, steps: Path, episodes: int = 10_000, preset: str = "cpu",
            window: int = WINDOW, control: Path | None = None) -> tuple[dict, dict]:
    """``(configurations, result)``: the three configurations (:func:`configuration`) and the numbers of the
    table, the Welch tests and the verdict, without writing anything."""
    if not 1 <= window <= episodes:
        raise ValueError(f"--episodes must be at least the window of {window:,} episodes, got {episodes:,}")
    folders = {"runs": runs, "steps": steps, "control": control}
    got = {key: configuration(folders[where], f"{variant}-{preset}", episodes, shorter=key == "control")
           for key, where, variant, _, _ in CONFIGS if folders[where] is not None}
    if "control" in got and got["control"]["config"]["steps_per_round"] != got["L3"]["config"]["steps_per_round"]:
        raise ValueError(f"the control takes {got['control']['config']['steps_per_round']} minibatches per round, "
                         f"L = 3 {got['L3']['config']['steps_per_round']}: a precision control needs L = 3's budget")
    for field in ("train_every", "batch_size", "max_experiences", "lr", "weight_decay", "n_scenes"):
        vals = {k: g["config"][field] for k, g in got.items()}
        if len(set(vals.values())) > 1:
            raise ValueError(f"the configurations differ in {field} ({vals}); compare like protocols")
    a, b = (got[k]["config"]["steps_per_round"] for k in EQUAL)
    if a != b:
        raise ValueError(f"{EQUAL[0]} takes {a} minibatches per round and {EQUAL[1]} {b}: not equal gradient steps")
    rows, result = [], {"episodes": episodes, "configurations": {}}
    wins = windows(episodes, window)
    for key, _, _, label, _ in CONFIGS:
        if key not in got:
            continue
        g = got[key]
        label = g["label"] = label.format(g["config"]["steps_per_round"], g["config"]["precision"])
        if key == "control":
            continue
        x = g["wide"].to_numpy(np.float64)
        row = {"configuration": label, "folder": g["folder"], "realizations": g["realizations"],
               "minibatches per level-1 grasp network": f"{g['minibatches']:,.0f}",
               "train h": f"{g['train_s'] / 3600:.2f}"}
        per_win = {}
        for lo, hi in wins:
            m = x[lo:hi].mean(axis=0)
            per_win[f"{lo}-{hi - 1}"] = m.tolist()
            sd = m.std(ddof=1) if m.size > 1 else 0.0
            row[f"episodes {lo:,}-{hi - 1:,}"] = f"{m.mean():.3f} +- {sd:.3f}"
        rows.append(row)
        result["configurations"][key] = {
            "variant": g["variant"], "folder": g["folder"], "label": label, "realizations": g["realizations"],
            "steps_per_round": g["config"]["steps_per_round"], "precision": g["config"]["precision"],
            "l1_grasp_minibatches_by_horizon": g["minibatches"], "train_s": g["train_s"], "window_means": per_win}
    last = f"{wins[-1][0]}-{wins[-1][1] - 1}"
    main = [k for k in got if k != "control"]
    mean = {k: float(np.mean(result["configurations"][k]["window_means"][last])) for k in main}
    tests = {f"{p} vs {q}": welch(np.asarray(result["configurations"][p]["window_means"][last]),
                                  np.asarray(result["configurations"][q]["window_means"][last]))
             for p, q in (("L3-10", "L1"), ("L3-10", "L3"), ("L3", "L1"))}
    spr = {k: got[k]["config"]["steps_per_round"] for k in got}
    prec = {k: got[k]["config"]["precision"] for k in got}
    gap, cut, lead = mean["L3"] - mean["L1"], mean["L3"] - mean["L3-10"], mean["L1"] - mean["L3-10"]
    verdict = (f"Last {window:,} of {episodes:,} episodes: L = 1 ({spr['L1']} minibatches per network per round, "
               f"{prec['L1']}) returns {mean['L1']:.3f}; L = 3 returns {mean['L3']:.3f} with {spr['L3']} ({prec['L3']}) "
               f"and {mean['L3-10']:.3f} with {spr['L3-10']} ({prec['L3-10']}). At equal episodes and equal steps L = 1 "
               f"{'leads' if lead > 0 else 'trails'} L = 3 by {abs(lead):.3f}")
    if gap > 0 and lead > 0:
        verdict += (f": L = 3's lead of {gap:.3f} at equal episodes comes with its {spr['L3'] / spr['L1']:.1f}x gradient "
                    f"budget, and cutting the budget costs L = 3 {cut:.3f}.")
    elif gap > 0:
        verdict += f"; cutting L = 3 to L = 1's budget accounts for {100 * cut / gap:.0f} % of the gap of {gap:.3f}."
    else:
        verdict += f"; L = 1 is not behind L = 3 at {spr['L3']} steps at this horizon."
    if "control" in got:         # the same budget as L = 3 in another precision, over its own (maybe shorter) horizon
        c, n = got["control"], len(got["control"]["wide"])
        wc = [(lo, min(lo + window, n)) for lo in range(0, n, window)]
        pc = {f"{lo}-{hi - 1}": {"control": float(c["wide"].to_numpy(np.float64)[lo:hi].mean()),
                                 "L3": float(got["L3"]["wide"].to_numpy(np.float64)[lo:hi].mean())} for lo, hi in wc}
        result["precision_control"] = {"episodes": n, "precision": prec["control"], "realizations": c["realizations"],
                                       "windows": pc}
        verdict += (f" Precision control (L = 3, {spr['control']} steps, {prec['control']}, {c['realizations']} "
                    f"realization(s), first {n:,} episodes) against {prec['L3']}: "
                    + ", ".join(f"{k} {v['control']:.3f} vs {v['L3']:.3f}" for k, v in pc.items()) + ".")
    result.update(means_last_window=mean, welch=tests, verdict=verdict)
    result["rows"], result["windows"] = rows, wins
    return got, result
