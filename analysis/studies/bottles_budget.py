"""What the 2-hour budget buys on this machine and what the paper's protocol would cost (bottles on coasters,
issue 13): every finished no-clutter realization of the kept runs and of the trials on one clock (:func:`clock`,
:func:`row`), and the paper's protocol priced from the same records (:func:`paper_price`).  Its script:
``python -m investigations.bottles_budget``."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.bottles import read_cross
from analysis.curves import finished_realizations
from analysis.realizations import realization as bottles_realization
from analysis.realizations import run_config, table, wall_hours
from hsa_full.agents.config import preset
from hsa_full.bottles.config import BottlesConfig
from hsa_full.core.levels import level_preset

from .bottles_trials import KEPT, trials

TARGET = 1.6
"""The issue's target: greedy bottles placed per episode, without clutter."""


TMAX = BottlesConfig().tmax
"""Overt stages per episode (grasp, place, grasp, place)."""


def clock(realization: Path) -> tuple[dict, pd.DataFrame]:
    """One finished realization: its record (:func:`analysis.realizations.realization`: greedy means, wall,
    load, threads) and per episode ``episode, hours`` (wall-clock at its end), ``placed``, ``grasped``, ``greedy``
    (in the greedy phase); the hours are :func:`analysis.realizations.wall_hours`."""
    rec, e = bottles_realization(realization)
    if e is None:
        raise ValueError(f"{realization} is not a finished realization with a wall time")
    return rec, pd.DataFrame({"episode": e["episode"].to_numpy() + 1, "hours": wall_hours(realization, e, rec["wall_s"]),
                              "placed": e["placed"].to_numpy(), "grasped": e["grasped"].to_numpy(),
                              "greedy": e["episode"].to_numpy() >= rec["greedy_from"]})


def _windows(c: pd.DataFrame, window: int) -> pd.DataFrame:
    """Training-policy episodes in consecutive windows: hours at each window's end and its mean placed."""
    c = c[~c["greedy"]]
    k = np.arange(len(c)) // window
    return c.groupby(k).agg(hours=("hours", "max"), placed=("placed", "mean"), n=("placed", "size")).query(
        "n == @window")


def _fresh(folder: Path, realization: int) -> float | None:
    """Placed per episode on the fresh no-clutter scenes of ``folder/bottles_cross.json``, if it holds that test."""
    path = Path(folder) / "bottles_cross.json"
    if not path.exists():
        return None
    got = [r["placed_mean"] for r in read_cross(path) if r["trained"] == "no clutter" and r["tested"] == "no clutter"
           and r["realization"] == realization]
    return got[0] if got else None


def runs(kept: Path, folder: Path, variant: str = KEPT) -> list[tuple[str, Path, Path]]:
    """``(name, results folder, realization folder)`` of every finished realization: the kept runs first."""
    out = [("preset", Path(kept), r) for r in finished_realizations(kept, variant)]
    if not out:
        raise FileNotFoundError(f"{Path(kept) / variant} holds no finished realization")
    for name, f in trials(folder, variant):
        if Path(f).resolve() != Path(kept).resolve():
            out += [(name, f, r) for r in finished_realizations(f, variant)]
    return out


def row(name: str, folder: Path, realization: Path, budget: float, window: int) -> tuple[dict, pd.DataFrame]:
    """One realization's table row and its windows."""
    (rec, c), cfg = clock(realization), run_config(realization)
    w = _windows(c, window)
    within, g = w[w["hours"] <= budget], rec["greedy"]
    return {"run": name, "realization": rec["realization"], "width": float(cfg.get("width", 1.0)),
            "episodes": rec["episodes_done"], "precision": str(cfg.get("precision", "float32")),
            "fit_threads": int(rec["fit_threads"] or 1), "wall_h": float(rec["wall_s"]) / 3600.0,
            "load": rec["load_1min"][2] if rec["load_1min"] else None,
            "placed_by_budget": float(within["placed"].iloc[-1]) if len(within) else None,
            "greedy_grasped": g["grasped"], "greedy_placed": g["placed"],
            "fresh_placed": _fresh(folder, rec["realization"])}, w


def paper_price(kept: list[Path]) -> dict:
    """The paper's protocol priced from the kept runs' seconds per minibatch (see the module docstring)."""
    p = preset("paper", domain="bottles")
    per_round = TMAX // 2 * p.train_every
    lists = [min(r * per_round, p.max_experiences) for r in range(1, p.n_episodes // p.train_every + 1)]
    networks = 2 * level_preset(p.levels).n_levels                       # a grasp and a place network per level
    minibatches = networks * sum(math.ceil(n / p.batch_size) for n in lists if n >= p.min_experiences)
    train = batches = 0.0
    for r in kept:
        rounds = table(r, "rounds.parquet")
        seconds = bottles_realization(r)[0]["timers_s"].get("train")
        if seconds is None:
            raise ValueError(f"{r / 'summary.json'} is damaged (no train seconds in timers_s)")
        train += seconds
        batches += float(rounds[[c for c in rounds.columns if c.startswith("batches_")]].to_numpy().sum())
    if not batches:
        raise ValueError("the kept runs recorded no minibatch")
    widths = {float(run_config(r).get("width", 1.0)) for r in kept}
    if widths != {p.width}:
        raise ValueError(f"the kept runs' networks have width {sorted(widths)}, not the paper's {p.width}: "
                         "their minibatches do not price the paper's")
    core_h = minibatches * train / batches / 3600.0
    return {"minibatches": minibatches, "seconds_per_minibatch": train / batches,
            "networks": networks, "train_core_hours": core_h, "train_hours_both_cores": core_h / 2, "n_episodes": p.n_episodes,
            "max_experiences": p.max_experiences, "batch_size": p.batch_size}
