"""Learning curves from realizations: per-episode mean and spread across realizations, segment
averages, and bootstrap confidence intervals of the final performance.

The paper's method (and the authors' MATLAB scripts): per episode, the mean and the sample
standard deviation (N - 1) across realizations; then both averaged over 1,000-episode segments,
so the band is the average per-episode spread, not the spread of segment means.

Only like is pooled with like: the finished realizations of a variant folder must share one task,
config and root seed (:func:`pooled`), each file read must hold what its realization's
``config.json`` records (size and SHA-256, where recorded), and every ``episodes.parquet`` must hold
the episodes its config asks for; anything else raises ``ValueError`` naming the realization.

>>> import numpy as np, pandas as pd
>>> wide = pd.DataFrame({0: np.zeros(4000), 1: np.r_[np.zeros(2000), np.full(2000, 2.0)]})
>>> segment_stats(episode_stats(wide), 1000)[["episode", "mean", "std"]].round(3).to_numpy().tolist()
[[0.0, 0.0, 0.0], [1000.0, 0.0, 0.0], [2000.0, 1.0, 1.414], [3000.0, 1.0, 1.414]]
"""
from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pandas as pd

from .runner import _REALIZATION, FINISHED, _mismatch, _protocol, check_files, read_record


NOT_READ = (".npz",)
"""Recorded files the readers of records never read (weights and checkpoints: large, and absent from the saved records
in ``paper_figs/data``); every other file a finished marker records is checked by :func:`pooled`."""


def pooled(runs: Path, variant: str) -> list[tuple[Path, dict]]:
    """``(folder, finished marker)`` of every finished realization of ``variant`` under ``runs``, in order,
    after checking that each is its own realization, that its record files hold what its marker records (all but
    :data:`NOT_READ`), and that they share one task, config and root seed (``ValueError`` names one that does not)."""
    d = Path(runs) / variant
    if not d.is_dir():
        raise FileNotFoundError(f"no realizations of {variant} in {runs}")
    out = [(p, read_record(p)) for p in sorted(d.iterdir()) if _REALIZATION.match(p.name) and (p / FINISHED).exists()]
    if not out:
        raise FileNotFoundError(f"no finished realization of {variant} in {runs}")
    for p, rec in out:   # a folder copied under another name would be pooled twice
        if rec["task"]["realization"] != int(p.name[1:]) or rec["task"].get("variant", variant) != variant:
            raise ValueError(f"{p} holds realization {rec['task']['realization']} of {rec['task'].get('variant')}, "
                             f"not its own; delete {p} to run that realization again")
        if not isinstance(rec.get("files") or {}, dict):
            raise ValueError(f"{p / FINISHED} is damaged (its files entry is not a mapping); delete {p} to run that "
                             f"realization again")
    first, rec0 = out[0]
    want = _protocol(rec0["task"]["fn"], rec0["config"], rec0["seed"]["entropy"])
    for p, rec in out[1:]:
        got = _protocol(rec["task"]["fn"], rec["config"], rec["seed"]["entropy"])
        if got != want:
            raise ValueError(f"{d} pools unlike realizations: {p.name} was run with a different "
                             f"{_mismatch(want, got)} than {first.name}; keep one protocol per folder")
    for p, rec in out:
        check_files(p, rec, [n for n in rec.get("files") or {} if not n.endswith(NOT_READ)])
    return out


def finished_realizations(runs: Path, variant: str) -> list[Path]:
    """Folders of the finished realizations of ``variant`` under the results folder ``runs``, in order
    (checked by :func:`pooled`)."""
    return [p for p, _ in pooled(runs, variant)]


def read_checked(d: Path, rec: dict, name: str) -> bytes:
    """The bytes of the file ``name`` of the finished realization ``d`` (marker ``rec``), checked against what the
    marker records of it (size and SHA-256, where recorded); a missing or altered file raises ``ValueError``."""
    data = check_files(d, rec, [name]).get(name)
    if data is None:
        raise ValueError(f"{Path(d) / name} is missing; delete {d} to run that realization again")
    return data


def read_table(d: Path, rec: dict, name: str, columns: list[str] | None = None) -> pd.DataFrame:
    """The parquet file ``name`` of a finished realization (:func:`read_checked`), with ``columns`` (all when None);
    an unreadable file or one lacking a column raises ``ValueError`` naming it."""
    path, again = Path(d) / name, f"delete {d} to run that realization again"
    data = read_checked(d, rec, name)
    try:
        frame = pd.read_parquet(io.BytesIO(data))
    except Exception as e:  # pyarrow's errors differ by cause; all mean an unreadable file
        raise ValueError(f"{path} cannot be read ({type(e).__name__}: {' '.join(str(e).split())[:100]}); {again}") from None
    lacking = [c for c in columns or [] if c not in frame.columns]
    if lacking:
        raise ValueError(f"{path} lacks the column(s) {', '.join(lacking)}; {again}")
    return frame if columns is None else frame[columns]


def load_episodes(runs: Path, variant: str, column: str = "placed", file: str = "episodes.parquet") -> pd.DataFrame:
    """One column per finished realization (named by its index), one row per episode.

    The realizations must share one protocol (:func:`pooled`), each file must hold what its
    ``config.json`` records, and each ``episodes.parquet`` the episodes its task asks for
    (``task.units``); files of other names must all have one length."""
    cols = {}
    for d, rec in pooled(runs, variant):
        v = read_table(d, rec, file, [column])[column].to_numpy()
        check_units(d, rec, file, len(v))
        cols[rec["task"]["realization"]] = v
    lengths = {len(v) for v in cols.values()}
    if len(lengths) > 1:
        raise ValueError(f"the {file} files of {Path(runs) / variant} have different lengths "
                         f"({', '.join(f'{n:,}' for n in sorted(lengths))}); keep one protocol per folder")
    return pd.DataFrame(cols)


def check_units(d: Path, rec: dict, file: str, rows: int) -> None:
    """Refuse (``ValueError``) an ``episodes.parquet`` of ``rows`` episodes where the task asks for another number."""
    want = rec["task"].get("units") if file == "episodes.parquet" else None
    if want is not None and rows != want:
        raise ValueError(f"{Path(d) / file} holds {rows:,} episodes, not the {want:,} of its config; "
                         f"delete {d} to run that realization again")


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
    per = wide.iloc[-last:].to_numpy(dtype=np.float64).mean(axis=0)
    out = {"episodes": int(min(last, len(wide))), "realizations": int(per.size), "mean": float(per.mean()),
           "std": float(per.std(ddof=1)) if per.size > 1 else 0.0, "confidence": confidence}
    if per.size > 1 and np.ptp(per) > 0:
        from scipy.stats import bootstrap   # (a second of imports: only where there is an interval to compute)
        ci = bootstrap((per,), np.mean, confidence_level=confidence, random_state=np.random.default_rng(seed)).confidence_interval
        out["ci"] = [float(ci.low), float(ci.high)]
    else:  # every realization agrees: the interval is that value
        out["ci"] = [float(per.mean())] * 2
    return out


def failure_mixtures(mu: float, sigma: float, n: int, success: float, lowest: float) -> list[dict]:
    """Could ``n`` sessions with mean ``mu`` and standard deviation ``sigma`` be ``n - k`` that reached
    ``success`` and ``k`` that failed at one common return ``f``?

    For each ``k`` the mean fixes ``f = success - n (success - mu) / k``, and then the sample standard
    deviation (``n - 1`` in the denominator) of that two-value set is
    ``sqrt(k (n - k) / (n (n - 1))) (success - f)``; rows where ``f`` lies below ``lowest`` (the least
    possible return) are marked impossible.  The row whose ``sigma`` is nearest the given one answers
    the question; the spread within each group only raises ``sigma``, so a mixture needs at most that.

    The paper's z-d ``large`` (2.83, 1.75 over 10 sessions) beside sessions that end at 3.90, as ours did;
    upright pegs returns cannot fall below 0 (a -1 undoes an earlier +1 place):

    >>> rows = failure_mixtures(2.83, 1.75, 10, 3.90, lowest=0.0)
    >>> [(r["failed"], round(r["failure_return"], 2), round(r["sigma"], 2), r["possible"]) for r in rows[1:4]]
    [(2, -1.45, 2.26, False), (3, 0.33, 1.72, True), (4, 1.23, 1.38, True)]
    """
    if not (n >= 2 and success > mu):
        raise ValueError(f"need n >= 2 sessions and success > mu, got n={n}, success={success}, mu={mu}")
    rows = []
    for k in range(1, n):
        f = success - n * (success - mu) / k
        sd = float(np.sqrt(k * (n - k) / (n * (n - 1)))) * (success - f)
        rows.append({"failed": k, "failure_return": f, "sigma": sd, "possible": f >= lowest})
    return rows
