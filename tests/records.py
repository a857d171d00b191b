"""Small run records made in a test's own folder, so that tests of the studies and of the report never read the
committed ``paper_figs/data``.

:func:`upright_runs` trains tiny upright realizations under the cpu preset's folder names (``standard-L123-cpu``,
...) and :func:`set_returns` then gives their episodes chosen returns, rewriting what the runner's marker
records of the file (size and SHA-256), so that every reader checks them as it checks a real run.
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.runner import FINISHED, run_tasks
from analysis.upright import tasks
from hsa_full.agents.config import preset

UPRIGHT = {"standard-L123-cpu": dict(levels="L123"), "standard-L12-cpu": dict(levels="L12"),
           "standard-L1-cpu": dict(levels="L1"), "standard-small-cpu": dict(levels="small"),
           "standard-large-cpu": dict(levels="large"), "lookahead-lookahead-cpu": dict(variant="lookahead")}
"""The upright variants the report reads, and the ``preset`` arguments that make each."""


def upright_runs(out: Path, variants=tuple(UPRIGHT), realizations=range(3), episodes: int = 8, **settings) -> Path:
    """Tiny realizations of ``variants`` (names of :data:`UPRIGHT`) in the results folder ``out``."""
    todo = []
    for v in variants:
        cfg = preset("tiny", n_episodes=episodes, greedy_from=episodes // 2, train_every=8, **UPRIGHT[v], **settings)
        todo += tasks(cfg, "cpu", realizations)
    run_tasks(todo, out, progress=False)
    return Path(out)


def finish(d: Path, train: dict, units: int | None = None) -> None:
    """Mark the CNN realization folder ``d`` (``.../<variant>/r0000``) finished as the runner does, for a folder a
    test wrote by hand: the task, the config ``train`` (cpu, one thread) and a root seed; no files recorded."""
    d = Path(d)
    task = {"fn": "analysis.upright:realization", "variant": d.parent.name, "realization": int(d.name[1:]),
            **({"units": units} if units is not None else {})}
    (d / FINISHED).write_text(json.dumps({"task": task, "config": {"train": train, "device": "cpu", "threads": 1},
                                          "seed": {"entropy": 0}}))


def rewrite_file(d: Path, name: str, data: bytes) -> None:
    """Write ``d / name`` and record its new size and SHA-256 in the realization's marker."""
    d = Path(d)
    (d / name).write_bytes(data)
    marker = json.loads((d / FINISHED).read_text())
    if marker.get("files") and name in marker["files"]:
        marker["files"][name] = {**marker["files"][name], "bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}
        (d / FINISHED).write_text(json.dumps(marker))


def set_returns(d: Path, returns, greedy_from: int | None = None, drop_stage_columns: bool = False) -> None:
    """Give the realization folder ``d`` the return per episode ``returns``.  A ``returns`` longer or shorter than
    the run stretches it to that many episodes (its other columns repeat its episodes; the marker and ``task.json``
    then record that horizon, with the greedy phase from ``greedy_from``), so that a run of a few trained episodes
    stands for one as long as a reader needs.  ``drop_stage_columns``: no per-stage rewards, as in runs recorded
    before the trainer kept them."""
    d = Path(d)
    returns = np.asarray(returns, dtype=np.float64)
    ep = pd.read_parquet(d / "episodes.parquet")
    n = len(returns)
    if n != len(ep):
        ep = ep.iloc[np.arange(n) % len(ep)].reset_index(drop=True)
        if "episode" in ep.columns:
            ep["episode"] = np.arange(n, dtype=ep["episode"].dtype)
        greedy = n // 2 if greedy_from is None else greedy_from
        marker = json.loads((d / FINISHED).read_text())
        marker["task"]["units"] = n
        marker["config"]["train"].update(n_episodes=n, greedy_from=greedy)
        (d / FINISHED).write_text(json.dumps(marker))
        task = json.loads((d / "task.json").read_text())
        task["config"].update(n_episodes=n, greedy_from=greedy)
        rewrite_file(d, "task.json", json.dumps(task).encode())
    ep["return"] = returns.astype(ep["return"].dtype)
    if drop_stage_columns:
        ep = ep[[c for c in ep.columns if not c.startswith(("reward_t", "holding_t"))]]
    path = d / "episodes.parquet"
    ep.to_parquet(path, index=False)
    rewrite_file(d, "episodes.parquet", path.read_bytes())


def realizations(runs: Path, variant: str) -> list[Path]:
    return sorted(p for p in (Path(runs) / variant).iterdir() if p.is_dir() and p.name.startswith("r"))
