"""Trial changes of the bottles cpu preset against the kept runs over their first episodes (issue 13): which
trial helps (:func:`compare`).  Its script: ``python -m investigations.bottles_trials``."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from analysis.curves import finished_realizations, load_episodes
from analysis.realizations import change, run_config
from analysis.runner import FINISHED
from hsa_full.agents.config import preset

HORIZON = preset("cpu", domain="bottles").greedy_from
"""Episodes compared by default: the cpu preset's training-policy episodes (19,000), before its greedy phase."""


KEPT = "standard-bottles-cpu"
"""The variant folder (no clutter, cpu preset) of the kept runs that every trial is measured against."""


MIN_GAIN = 0.05
"""Placed per episode a trial must gain over the kept runs to count as helping, whatever their spread."""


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
