"""Small run records made in a test's own folder, so that tests of the studies and of the report never read the
committed ``paper_figs/data``.

:func:`upright_runs` trains tiny upright realizations under the cpu preset's folder names (``standard-L123-cpu``,
...) and :func:`set_returns` then gives their episodes chosen returns, rewriting what the runner's marker
records of the file (size and SHA-256), so that every reader checks them as it checks a real run.
:func:`cnn_run` writes a finished realization of any domain's config by hand, with random episodes, without training.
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


def digest(p: Path) -> dict:
    """A file's size and SHA-256, as the runner's marker records them."""
    data = p.read_bytes()
    return {"bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}


def cnn_run(runs: Path, cfg, preset: str, r: int, rng, episodes: int = 1000, greedy_from: int | None = None) -> Path:
    """A finished CNN realization of ``cfg`` written as ``hsa train`` writes one (``task.json``, ``summary.json``,
    ``episodes.parquet``, ``rounds.parquet`` and the marker recording their sizes and SHA-256), with random
    episodes (the greedy phase from ``greedy_from``, by default the last tenth): the readers read records only, so no
    training is needed."""
    from analysis.results import prepare_results_dir, write_json, write_parquet
    from analysis.upright import variant_name
    cfg = type(cfg).from_dict({**cfg.to_dict(), "n_episodes": episodes, "greedy_from": episodes * 9 // 10 if greedy_from is None else greedy_from})
    variant = variant_name(cfg, preset)
    d = prepare_results_dir(Path(runs)) / variant / f"r{r:04d}"
    write_json(d / "task.json", {"config": cfg.to_dict(), "device": "cpu", "threads": 1, "seed": r})
    grasped = rng.binomial(2, 0.6, episodes).astype(np.int8)
    placed = rng.binomial(grasped, 0.7).astype(np.int8)
    write_parquet(d / "episodes.parquet", pd.DataFrame({
        "episode": np.arange(episodes, dtype=np.int64), "return": (grasped + placed).astype(np.float32),
        "placed": placed, "grasped": grasped, "seconds": np.full(episodes, 0.1, np.float32)}))
    rounds = episodes // 10
    write_parquet(d / "rounds.parquet", pd.DataFrame({
        "round": np.arange(rounds, dtype=np.int64), "episode": np.arange(rounds, dtype=np.int64) * 10,
        "seconds": rng.uniform(0.1, 0.2, rounds), "batches_l1_grasp": np.full(rounds, 4, np.int64)}))
    wall = float(rng.uniform(3000, 9000))
    write_json(d / "summary.json", {
        "complete": True, "episodes_done": episodes, "final_return_mean": 2.0 + r / 10, "final_return_std": 0.5,
        "wall_s": wall, "device": "cpu", "torch_threads": 1, "fit_threads": 1,
        "timers_s": {"act": 0.1 * wall, "train": 0.6 * wall, "wall": wall}, "load_average_1min": [1.0, 2.0 + r]})
    finish(d, cfg.to_dict(), episodes)
    marker = json.loads((d / FINISHED).read_text())
    marker["seed"] = {"entropy": 0, "spawn_key": [r]}
    marker["files"] = {n: digest(d / n) for n in ("task.json", "summary.json", "episodes.parquet", "rounds.parquet")}
    (d / FINISHED).write_text(json.dumps(marker))
    return d
