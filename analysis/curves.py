"""Learning curves from realizations: per-episode mean and spread across realizations, segment
averages, and bootstrap confidence intervals of the final performance.

The paper's method (and the authors' MATLAB scripts): per episode, the mean and the sample
standard deviation (N - 1) across realizations; then both averaged over 1,000-episode segments,
so the band is the average per-episode spread, not the spread of segment means.  Runs of
different lengths are cut to the shortest.

>>> import numpy as np, pandas as pd
>>> wide = pd.DataFrame({0: np.zeros(4000), 1: np.r_[np.zeros(2000), np.full(2000, 2.0)]})
>>> segment_stats(episode_stats(wide), 1000)[["episode", "mean", "std"]].round(3).to_numpy().tolist()
[[0.0, 0.0, 0.0], [1000.0, 0.0, 0.0], [2000.0, 1.0, 1.414], [3000.0, 1.0, 1.414]]
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from .runner import FINISHED


def finished_realizations(runs: Path, variant: str) -> list[Path]:
    """Folders of the finished realizations of ``variant`` under the results folder ``runs``, in order."""
    d = Path(runs) / variant
    if not d.is_dir():
        raise FileNotFoundError(f"no realizations of {variant} in {runs}")
    out = sorted(p for p in d.iterdir() if (p / FINISHED).exists())
    if not out:
        raise FileNotFoundError(f"no finished realization of {variant} in {runs}")
    return out


def load_episodes(runs: Path, variant: str, column: str = "placed", file: str = "episodes.parquet") -> pd.DataFrame:
    """One column per finished realization (named by its index), one row per episode, cut to the shortest."""
    cols = {}
    for d in finished_realizations(runs, variant):
        r = json.loads((d / FINISHED).read_text())["task"]["realization"]
        cols[r] = pd.read_parquet(d / file, columns=[column])[column].to_numpy()
    n = min(len(v) for v in cols.values())
    return pd.DataFrame({r: v[:n] for r, v in cols.items()})


def episode_stats(wide: pd.DataFrame) -> pd.DataFrame:
    """Per episode: ``mean`` and sample ``std`` (N - 1; 0 with one realization) across realizations."""
    x = wide.to_numpy(dtype=np.float64)
    std = x.std(axis=1, ddof=1) if x.shape[1] > 1 else np.zeros(x.shape[0])
    return pd.DataFrame({"episode": np.arange(x.shape[0]), "mean": x.mean(axis=1), "std": std,
                         "realizations": x.shape[1]})


def _segments(stats: pd.DataFrame, starts: np.ndarray) -> pd.DataFrame:
    ends = np.r_[starts[1:], len(stats)]
    m, s = stats["mean"].to_numpy(), stats["std"].to_numpy()
    return pd.DataFrame({"episode": starts.astype(float), "episodes": ends - starts,
                         "mean": [m[a:b].mean() for a, b in zip(starts, ends)],
                         "std": [s[a:b].mean() for a, b in zip(starts, ends)]})


def segment_stats(stats: pd.DataFrame, segment: int = 1000) -> pd.DataFrame:
    """:func:`episode_stats` averaged over consecutive ``segment``-episode blocks (``episode``: block
    start); a last, shorter block is dropped, as in the paper's figures."""
    if segment < 1:
        raise ValueError(f"segment must be >= 1, got {segment}")
    n = len(stats) // segment * segment
    if n == 0:
        raise ValueError(f"runs of {len(stats)} episodes are shorter than one segment of {segment}")
    return _segments(stats.iloc[:n], np.arange(0, n, segment))


def log_segment_stats(stats: pd.DataFrame, per_decade: int = 20) -> pd.DataFrame:
    """:func:`episode_stats` averaged over blocks that grow geometrically (``per_decade`` per factor
    of 10; single episodes at first), for a log episode axis; ``episode`` is the block's 1-based start."""
    decades = np.log10(len(stats) + 1)
    edges = np.unique(np.floor(np.logspace(0, decades, int(np.ceil(per_decade * decades)) + 1)).astype(int))
    edges = edges[edges <= len(stats)]                              # 1-based block starts
    if len(edges) > 1 and len(stats) + 1 - edges[-1] < edges[-1] - edges[-2]:
        edges = edges[:-1]                                          # no stub of a last block
    starts = edges - 1
    seg = _segments(stats, starts)
    seg["episode"] += 1
    return seg


def final_performance(wide: pd.DataFrame, last: int = 1000, confidence: float = 0.95, seed: int = 0) -> dict:
    """Each realization's mean over its ``last`` episodes, summarised: mean, std across realizations and
    a bootstrap confidence interval of the mean (``scipy.stats.bootstrap``, BCa, seeded)."""
    from scipy.stats import bootstrap
    per = wide.iloc[-last:].to_numpy(dtype=np.float64).mean(axis=0)
    out = {"episodes": int(min(last, len(wide))), "realizations": int(per.size), "mean": float(per.mean()),
           "std": float(per.std(ddof=1)) if per.size > 1 else 0.0, "confidence": confidence}
    if per.size > 1 and np.ptp(per) > 0:
        ci = bootstrap((per,), np.mean, confidence_level=confidence, random_state=np.random.default_rng(seed)).confidence_interval
        out["ci"] = [float(ci.low), float(ci.high)]
    else:  # every realization agrees: the interval is that value
        out["ci"] = [float(per.mean())] * 2
    return out
