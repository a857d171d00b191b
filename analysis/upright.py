"""Upright pegs on disks with CNN HSA agents: one realization per folder, checkpointed and resumable.

:func:`train_realization` is one realization as a function of a config and a seed: it writes into
its own folder only, atomically, and continues from the folder's checkpoint when there is one.
:func:`realization` is the same thing in the shape the realizations runner
(:mod:`analysis.runner`) calls; :func:`tasks` lists the runner tasks of a set of runs.

Files of a realization folder:

=================== =====================================================================
``task.json``       config (protocol, device, threads) and seed; a folder holding another
                    task is refused
``checkpoint.npz``  everything to continue bit for bit (weights, Adam moments, experience lists,
                    generator states, records) and the task it belongs to (``task``: as in
                    ``task.json``), written every ``checkpoint_every`` rounds; removed when the run is
                    complete
``episodes.parquet`` one row per episode done: ``episode, return, placed, seconds, database_size,
                    epsilon_t0 .. epsilon_t3, reward_t0 .., holding_t0 ..`` (:mod:`hsa_full.agents.train`;
                    reward and holding per overt stage, NaN and -1 for episodes played before a resume
                    by a version that did not record them), rewritten with each checkpoint
``rounds.parquet``  one row per training round: ``round, episode, seconds`` and per network
                    (``l1_grasp`` ...) ``loss_*`` (mean minibatch MSE), ``l2_*``, ``batches_*``
``summary.json``    progress, final returns, wall time and where it went; ``complete`` at the end
``weights.npz``     the final network weights
=================== =====================================================================

Before anything is written (:func:`check_folder`, the runner's check of every task, and
:func:`train_realization` itself): the config must fit the memory budget and build its world, a folder's
``task.json`` and checkpoint must hold the asked task, and a folder whose summary says complete must have
result files that read back and agree with it; otherwise ``ValueError`` with one line.

>>> import tempfile, pathlib
>>> from hsa_full.agents.config import preset
>>> d = pathlib.Path(tempfile.mkdtemp()) / "r0000"
>>> s = train_realization(preset("tiny", n_episodes=8, greedy_from=8), 0, d)
>>> s["complete"], s["episodes_done"], sorted(p.name for p in d.iterdir() if not p.name.startswith("."))
(True, 8, ['episodes.parquet', 'rounds.parquet', 'summary.json', 'task.json', 'weights.npz'])
"""
from __future__ import annotations

import copy
import dataclasses
import functools
import json
import os
import time
import zipfile
import zlib
from pathlib import Path
from typing import Callable

import numpy as np

from .curves import episode_stats, final_performance, finished_realizations, load_episodes, segment_stats
from .results import prepare_results_dir, read_json, versions, write_json, write_npz, write_parquet

TASK_FN = "analysis.upright:realization"
CHECK_FN = "analysis.upright:check_folder"
"""The runner's pre-run check of an unfinished realization folder (:func:`check_folder`)."""
FILES = ("task.json", "checkpoint.npz", "episodes.parquet", "rounds.parquet", "summary.json", "weights.npz")


def _seed_record(seed) -> dict | int | list:
    if isinstance(seed, np.random.SeedSequence):
        return {"entropy": int(seed.entropy), "spawn_key": [int(k) for k in seed.spawn_key]}
    return json.loads(json.dumps(seed, default=int))


def tables(records: dict, episodes: int, rounds: int, train_every: int):
    """The records of the first ``episodes`` episodes and ``rounds`` rounds as two tidy frames."""
    import pandas as pd
    r = records
    ep = pd.DataFrame({"episode": np.arange(episodes, dtype=np.int64), "return": r["episode_return"][:episodes],
                       "placed": r["episode_placed"][:episodes], "seconds": r["episode_time"][:episodes],
                       "database_size": r["database_size"][:episodes]})
    if "episode_grasped" in r:
        ep.insert(3, "grasped", r["episode_grasped"][:episodes])
    for t in range(r["step_epsilon"].shape[1]):
        ep[f"epsilon_t{t}"] = r["step_epsilon"][:episodes, t]
    for key, name in (("step_reward", "reward"), ("step_holding", "holding")):
        for t in range(r[key].shape[1] if key in r else 0):
            ep[f"{name}_t{t}"] = r[key][:episodes, t]
    rd = {"round": np.arange(rounds, dtype=np.int64), "episode": train_every * np.arange(1, rounds + 1),
          "seconds": r["round_time"][:rounds]}
    for lv in range(r["loss"].shape[1]):
        for h, role in enumerate(("grasp", "place")):
            for key, name in (("loss", "loss"), ("l2", "l2"), ("batches", "batches")):
                rd[f"{name}_l{lv + 1}_{role}"] = r[key][:rounds, lv, h]
    return ep, pd.DataFrame(rd)


def _load_summary(d: Path) -> dict | None:
    """A realization's ``summary.json`` (None when there is none yet); a damaged one raises ``ValueError``
    naming it and saying how to recover."""
    p = Path(d) / "summary.json"
    if not p.exists():
        return None
    how = (f"delete it to continue from {Path(d) / 'checkpoint.npz'}" if (Path(d) / "checkpoint.npz").exists()
           else f"delete {Path(d)} to restart that realization")
    return read_json(p, ("complete",), recover=how)


def threads_text(summary: dict) -> str:
    """How a realization's ``summary.json`` says it used threads, for tables and the report.

    >>> threads_text({"torch_threads": 1, "fit_threads": 2})
    '1 torch thread(s), 2 networks fitted at once'
    """
    fit = summary.get("fit_threads") or 1
    return f"{summary.get('torch_threads')} torch thread(s)" + (f", {fit} networks fitted at once" if fit > 1 else "")


def _task_record(cfg, device: str, threads: int, seed) -> dict:
    return {"config": cfg.to_dict(), "device": device, "threads": int(threads), "seed": _seed_record(seed)}


def _same_task(old: dict, task: dict, config_type, where: Path) -> None:
    """Refuse (``ValueError``) a recorded task ``old`` (of ``task.json`` or a checkpoint, ``where``) other than
    ``task``; say which fields differ.

    A thread count of 1 or more resumes on any other count of 1 or more (they give the same numbers), not on 0
    (torch's own threading), nor 0 on them."""
    from .runner import describe_diff
    old = {k: old.get(k) for k in task}
    if old.get("threads") and task.get("threads"):   # N >= 1: N networks fitted at once, the same numbers for every N
        old["threads"] = task["threads"]
    try:   # a config written before a field was added reads with that field's default
        old["config"] = config_type.from_dict(old["config"]).to_dict()
    except (TypeError, ValueError, AttributeError):
        pass
    if old != task:
        raise ValueError(f"{where} holds a run with a different {', '.join(describe_diff(old, task))}; resume it "
                         f"with the options it was started with, or choose another results folder")


_BAD_FILE = (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error)
"""What reading a truncated, zeroed or overwritten npz or parquet file raises (pyarrow's errors are among them)."""


def _checkpoint_task(ck: Path, d: Path) -> dict | None:
    """The task a checkpoint records (None for one written before checkpoints recorded it); a checkpoint that
    cannot be opened (truncated, overwritten) raises ``ValueError`` saying how to recover."""
    try:
        with np.load(ck, allow_pickle=False) as z:
            if "meta" not in z.files:
                raise ValueError("no meta entry")
            task = json.loads(str(z["task"])) if "task" in z.files else None
        if task is not None and not isinstance(task, dict):
            raise ValueError("its task entry is not a JSON object")
        return task
    except (*_BAD_FILE, json.JSONDecodeError) as e:
        raise ValueError(f"{ck} is damaged ({e}); delete it to restart realization {d.name} from its first "
                         f"episode") from None


def _check_complete(d: Path, cfg, summary: dict) -> None:
    """Refuse (``ValueError``) a realization whose summary says complete but whose result files do not read
    back in full or disagree with the summary (deleted, truncated, zeroed, another realization's)."""
    import pandas as pd

    from hsa_full.agents.train import return_summary
    again = f"delete {d} to run that realization again"
    try:
        ep = pd.read_parquet(d / "episodes.parquet")
        rounds = len(pd.read_parquet(d / "rounds.parquet"))
        with np.load(d / "weights.npz", allow_pickle=False) as z:
            weights = {k: z[k] for k in z.files}
    except FileNotFoundError as e:
        raise ValueError(f"{e.filename} is missing though {d / 'summary.json'} says the run is complete; "
                         f"{again}") from None
    except _BAD_FILE as e:
        raise ValueError(f"a result file of {d} does not read back ({type(e).__name__}: {_first_line(e)}); "
                         f"{again}") from None
    n = cfg.n_episodes
    why = None
    if len(ep) != n or "return" not in ep or not np.array_equal(ep.get("episode"), np.arange(n)):
        why = f"{d / 'episodes.parquet'} holds {len(ep):,} episodes, the config {n:,}"
    elif rounds != cfg.rounds:
        why = f"{d / 'rounds.parquet'} holds {rounds:,} rounds, the config {cfg.rounds:,}"
    elif not weights or not all(k.startswith("net/") for k in weights):
        why = f"{d / 'weights.npz'} holds no network weights"
    else:
        mine = {"episodes_done": n, "rounds_done": rounds,
                **return_summary(ep["return"].to_numpy(np.float32), cfg.greedy_from)}
        if any(summary.get(k) != v for k, v in mine.items()):
            why = f"{d / 'summary.json'} does not describe {d / 'episodes.parquet'}"
    if why:
        raise ValueError(f"{why}; {again}")


def _first_line(e: BaseException) -> str:
    return (str(e).strip().splitlines() or [type(e).__name__])[0]


def _check_existing(d: Path, task: dict, cfg) -> dict | None:
    """Check an existing realization folder against ``task`` before anything is written (``ValueError`` with
    what differs or what to delete); returns its summary when the run in it is complete and reads back."""
    ck, recorded = d / "checkpoint.npz", d / "task.json"
    if recorded.exists():
        old = read_json(recorded, ("config",), recover=f"delete {d} to restart that realization")
        _same_task(old, task, type(cfg), recorded)
    if ck.exists():
        old = _checkpoint_task(ck, d)
        if old is not None:
            _same_task(old, task, type(cfg), ck)
        elif not recorded.exists():
            raise ValueError(f"{d} has no task.json and its checkpoint does not record its task, so whose run it "
                             f"continues cannot be told; delete {d} to restart that realization")
    elif not recorded.exists() and any((d / n).exists() for n in FILES):
        raise ValueError(f"{d} holds results but no task.json, so which task made them cannot be told; delete {d} "
                         f"to run that realization again")
    done = _load_summary(d)
    if done and done.get("complete"):
        _check_complete(d, cfg, done)
        return done
    return None


@functools.lru_cache(maxsize=8)
def _world_builds(config_json: str) -> None:
    from hsa_full.agents.config import TrainConfig
    TrainConfig.from_dict(json.loads(config_json)).make_world(n_scenes=1)


def check_config(cfg, parallel: int = 1) -> None:
    """Refuse (``ValueError``, one line) a config that cannot run, before anything is written or allocated: one
    whose realizations, ``parallel`` at a time, would need more memory than the budget
    (:func:`hsa_full.agents.train.memory_needed`, :func:`hsa_theory.memory.require_memory`), or whose world
    cannot be built (a scene needing more objects than its set holds, ...).

    >>> from hsa_full.agents.config import preset
    >>> cfg = preset("tiny", domain="bottles")
    >>> check_config(dataclasses.replace(cfg, world_settings=cfg.world_settings + ("n_bottles=9",)))
    Traceback (most recent call last):
    ValueError: the object set holds 4 bottles of the chosen kind, a scene needs 9; raise set_size
    """
    from hsa_full.agents.train import memory_needed
    from hsa_theory.memory import require_memory
    need, what = memory_needed(cfg)
    require_memory(need * max(1, parallel), f"{max(1, parallel)} {cfg.domain} realization(s) at a time", what,
                   at_least=True)
    _world_builds(json.dumps(cfg.to_dict(), sort_keys=True))


def check_folder(config: dict, seed, folder) -> None:
    """Runner check (:attr:`analysis.runner.Task.check`) of a realization before anything is written: the
    config must run (:func:`check_config`) and an existing folder must hold this task (config, device,
    threads, seed: in ``task.json`` and in its checkpoint), a checkpoint that opens, and, where its summary
    says complete, results that read back; otherwise ``ValueError`` says which fields differ or what to delete."""
    from hsa_full.agents.config import TrainConfig
    d = Path(folder)
    cfg = TrainConfig.from_dict(config["train"])
    check_config(cfg)
    if d.exists():
        _check_existing(d, _task_record(cfg, config.get("device", "cpu"), int(config.get("threads", 0)), seed), cfg)


def train_realization(cfg, seed, folder, *, device: str = "cpu", threads: int = 0,
                      progress: Callable[[int], None] | None = None, max_rounds: int | None = None) -> dict:
    """Run (or continue) one realization of ``cfg`` (a :class:`~hsa_full.agents.config.TrainConfig`) into ``folder``.

    ``seed`` is an int, a list of ints or a ``numpy.random.SeedSequence``.  A folder already
    holding this task continues from its checkpoint (or returns the summary when complete); one
    holding another task is refused with ``ValueError`` before anything is written.
    ``max_rounds`` stops after that many more rounds (for tests and time slicing); ``progress(k)``
    is told of every ``k`` episodes done, first of those restored from a checkpoint (0 on a fresh start).
    """
    import torch

    from hsa_full.agents.agent import resolve_precision
    from hsa_full.agents.nets import resolve_device
    from hsa_full.agents.train import Trainer

    dev = resolve_device(device)
    if threads < 0:
        raise ValueError(f"threads must be >= 0, got {threads}")
    cfg = resolve_precision(cfg, dev)
    check_config(cfg)
    task = _task_record(cfg, dev.type, threads, seed)
    d = Path(folder)
    if d.exists():
        done = _check_existing(d, task, cfg)
        if done:
            return done
    d = prepare_results_dir(d)
    write_json(d / "task.json", {**task, "versions": versions()})
    if threads:   # N threads: N networks fitted at once, one thread each (the same numbers for every N)
        torch.set_num_threads(1)
    tr = Trainer(cfg, seed, device=dev.type, workers=max(1, threads))
    ck = d / "checkpoint.npz"
    if ck.exists():
        try:
            with np.load(ck, allow_pickle=False) as z:
                tr.load(z)
        except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile, zlib.error) as e:
            raise ValueError(f"{ck} is damaged or does not fit this run ({type(e).__name__}: {e}); delete it to "
                             f"restart realization {d.name} from its first episode") from None
    mark = time.perf_counter()
    load = [os.getloadavg()[0]]
    reported = tr.episode
    if progress is not None:   # the episodes a checkpoint restored (0 on a fresh start): bars start where the run is
        progress(reported)

    def save(t) -> None:
        nonlocal mark, reported
        now = time.perf_counter()
        t.timers["wall"] += now - mark
        mark = now
        load.append(os.getloadavg()[0])
        if t.done:
            write_npz(d / "weights.npz", {k: v for k, v in t.agent.state().items() if k.startswith("net/")})
        ep, rd = tables(t.records, t.episode, t.round, cfg.train_every)
        write_parquet(d / "episodes.parquet", ep)
        write_parquet(d / "rounds.parquet", rd)
        if not t.done:   # the checkpoint carries its task, so that a resume can tell whose run it continues
            write_npz(ck, {**t.state(), "task": np.array(json.dumps(task))})
        s = {"complete": t.done, **t.summary(), "wall_s": round(t.timers["wall"], 1),
             "levels": cfg.levels, "variant": cfg.variant, "device": dev.type,
             "torch_threads": torch.get_num_threads(), "fit_threads": t.workers, "load_average_1min": [round(x, 2) for x in load]}
        write_json(d / "summary.json", s)
        if t.done:
            ck.unlink(missing_ok=True)
        t.timers["checkpoint"] += time.perf_counter() - now
        if progress is not None:
            progress(t.episode - reported)
        reported = t.episode

    def on_round(t) -> None:
        if t.round % cfg.checkpoint_every == 0 and not t.done:
            save(t)

    tr.run(on_round=on_round, max_rounds=max_rounds)
    save(tr)
    return _load_summary(d)


def load_trained(folder, seed: int = 0, world_settings=None):
    """A greedy :class:`~hsa_full.agents.train.Trainer` holding a realization folder's trained weights.

    Returns ``(cfg, trainer, weights file name, trained episodes)``: ``cfg`` is the folder's config
    with ``world_settings`` (``FIELD=VALUE`` strings) replacing its world settings; the trainer plays
    one batch of ``n_scenes`` greedy episodes per ``play()`` (epsilon 0 from episode 0) and has the
    weights of ``checkpoint.npz`` while the run is going, of ``weights.npz`` once it is complete.
    """
    from hsa_full.agents.config import TrainConfig
    from hsa_full.agents.train import Trainer

    d = Path(folder)
    if not (d / "task.json").exists():
        raise FileNotFoundError(f"{d} holds no realization (no task.json)")
    cfg = TrainConfig.from_dict(read_json(d / "task.json", ("config",))["config"])
    if world_settings is not None:
        cfg = dataclasses.replace(cfg, world_settings=tuple(world_settings))
    name = next((n for n in ("checkpoint.npz", "weights.npz") if (d / n).exists()), None)
    if name is None:
        raise FileNotFoundError(f"{d} has neither checkpoint.npz nor weights.npz")
    # one batch of greedy episodes per play(): epsilon 0 from episode 0, records of one batch
    B = cfg.n_scenes
    tr = Trainer(dataclasses.replace(cfg, n_episodes=B, greedy_from=0, train_every=B), seed)
    with np.load(d / name, allow_pickle=False) as z:
        if "meta" in z.files:  # a checkpoint: the agent's arrays are under agent/
            episode = int(json.loads(str(z["meta"]))["episode"])
            tr.agent.load_weights({k.removeprefix("agent/"): z[k] for k in z.files if k.startswith("agent/net/")})
        else:
            episode = cfg.n_episodes
            tr.agent.load_weights(z)
    return cfg, tr, name, episode


def _known_stages(reward, holding) -> tuple[np.ndarray, np.ndarray]:
    """The per-stage records of the episodes whose every stage is known (holding -1: played before a resume)."""
    reward, holding = np.asarray(reward, np.float64), np.asarray(holding)
    known = (holding >= 0).all(axis=1)
    return reward[known], holding[known]


def stage_outcomes(reward, holding) -> dict[str, float]:
    """Mean number per episode of grasp and place stages ending with each reward, from the per-stage
    records ``reward, holding (N, tmax)`` (:mod:`hsa_full.agents.train`), always with the rewards -1, 0 and 1
    (so records of several runs share their keys); episodes with an unknown stage
    (holding -1, from before a resume) are left out, and ``episodes`` says how many were counted.

    On upright pegs a grasp earns 1 (a free peg), 0 (nothing taken) or -1 (a peg taken off a disk); a place
    earns 1 (on a free disk) or 0, so the keys tell which stage an episode's missing reward went to.

    >>> stage_outcomes(np.array([[1, 1, 0, 0], [-1, 0, 1, 1]]), np.array([[0, 1, 0, 0], [0, 1, 0, 1]]))
    {'episodes': 2, 'grasp -1': 0.5, 'grasp 0': 1.0, 'grasp 1': 1.0, 'place -1': 0.0, 'place 0': 0.5, 'place 1': 1.0}
    """
    reward, holding = _known_stages(reward, holding)
    n = len(reward)
    out: dict[str, float] = {"episodes": n}
    for role, h in (("grasp", 0), ("place", 1)):
        values = np.unique(np.concatenate([reward[holding == h], [-1.0, 0.0, 1.0]]))
        for v in values:
            out[f"{role} {v:g}"] = float(((holding == h) & (reward == v)).sum() / n) if n else float("nan")
    return out


def misses_by_placed(reward, holding) -> dict[int, float]:
    """Grasps that took nothing (reward 0) per episode, by how many pegs were on disks as the stage began
    (a place earning 1 adds one, a grasp earning -1 takes one away); episodes with an unknown stage left out.

    >>> misses_by_placed(np.array([[1, 1, 0, 0], [0, 0, 1, 1]]), np.array([[0, 1, 0, 0], [0, 0, 0, 1]]))
    {0: 1.0, 1: 1.0}
    """
    reward, holding = _known_stages(reward, holding)
    change = ((holding == 1) & (reward == 1)).astype(int) - ((holding == 0) & (reward == -1))
    before = np.cumsum(change, axis=1) - change
    miss = (holding == 0) & (reward == 0)
    n = max(len(reward), 1)
    return {int(k): float((miss & (before == k)).sum() / n) for k in np.unique(before[miss])} if miss.any() else {}


def stage_patterns(reward, holding) -> dict[str, float]:
    """The share of episodes with each sequence of stages, most common first: ``G`` a grasp and ``P`` a place,
    each followed by its reward (episodes with an unknown stage left out, as in :func:`stage_outcomes`).

    >>> stage_patterns(np.array([[1, 1, 0, 0], [1, 1, 0, 0], [1, 1, 1, 1]]), np.zeros((3, 4), int) + [0, 1, 0, 0])
    {'G+1 P+1 G+0 G+0': 0.667, 'G+1 P+1 G+1 G+1': 0.333}
    """
    reward, holding = _known_stages(reward, holding)
    seqs = [" ".join(("P" if h else "G") + f"{r:+g}" for r, h in zip(rr, hh))
            for rr, hh in zip(reward.tolist(), holding.astype(int).tolist())]
    if not seqs:
        return {}
    names, counts = np.unique(seqs, return_counts=True)
    order = sorted(range(len(names)), key=lambda i: (-counts[i], names[i]))
    return {str(names[i]): round(float(counts[i] / len(seqs)), 3) for i in order}


def _greedy_batches(tr, scenes: int):
    """Play ``tr``'s greedy batches until ``scenes`` episodes are done, yielding its records after each batch."""
    played = 0
    while played < scenes:
        tr.episode = 0
        tr.play()
        played += tr.cfg.n_scenes
        yield tr.records
        for lv in tr.agent.replay:  # play() appends experiences; the ring buffers hold one interval past the cap, so prune as a round would
            for r in lv:
                r.prune()


HEIGHT_BINS_MM = (30, 35, 40, 45, 50, 60, 70, 80, 100)
"""Bins of peg height (mm) for :func:`grasp_foci`'s ``one_free_peg`` (the default world draws 30-100 mm; the
end bins take any shorter or taller peg)."""


def grasp_foci(folder, scenes: int = 1000, seed: int = 0) -> dict:
    """Where each level's attention went in a realization's greedy grasps, upright pegs on disks.

    Plays ``scenes`` greedy episodes (as :func:`evaluate`) and, for every grasp stage, measures the xy distance
    from the centre of the cell chosen at each level to the nearest peg not on a disk.  Grasps are grouped by how
    many pegs were on disks when the stage began and by the stage's reward; each group gives its count and the
    median distance per level (m) and how many chose each level-1 height (``level1_z_mm``: the hand height of the
    level-1 cell, mm, as text).  A level whose distance jumps between the rewarded and the unrewarded grasps of a
    group is where those grasps went wrong.

    ``one_free_peg`` splits the grasps made with exactly one peg off the disks (so the target is known: the second
    grasp, or a retry) by that peg's height, in :data:`HEIGHT_BINS_MM` bins: per bin the grasps (``grasps``) and
    the share that took it (``took``; NaN for an empty bin).  A level-1 height from which the finer levels cannot
    reach a peg's top (:func:`shortest_graspable`) shows as a bin of short pegs that are seldom taken.

    >>> import tempfile, pathlib
    >>> from hsa_full.agents.config import preset
    >>> d = pathlib.Path(tempfile.mkdtemp()) / "r0000"
    >>> _ = train_realization(preset("tiny", n_episodes=8, greedy_from=8), 0, d)
    >>> g = grasp_foci(d, scenes=8)
    >>> sum(v["grasps"] for v in g["groups"].values()) >= 8, {len(v["median_m"]) for v in g["groups"].values()}
    (True, {3})
    >>> h = g["one_free_peg"]; len(h["grasps"]) == len(h["took"]) == len(h["bins_mm"]) - 1
    True
    """
    from hsa_full.upright import shapes
    from hsa_full.upright.scene import KIND, LINK, PEG, PRESENT, PRM, ROLE, X, Y, Z
    _, tr, _, _ = load_trained(folder, seed)
    w, L = tr.world, tr.levels.n_levels
    if not hasattr(w, "objs") or not hasattr(w, "candidates"):
        raise ValueError(f"{folder}: grasp_foci reads upright pegs on disks, not this world")
    chosen: dict[int, list] = {}
    rows = []   # (pegs placed before the stage, reward, distance per level, level-1 hand height, lone free peg's height)
    play_advance = w.advance

    def advance(actions):
        hold, level, objs = w.held >= 0, w.level.copy(), w.objs.copy()
        for b in np.flatnonzero(~hold):
            cands = w.candidates(int(b))
            chosen.setdefault(int(b), []).append(cands[int(actions[b]) % len(cands)].copy())
        rewards = play_advance(actions)
        for b in np.flatnonzero(~hold & (level == L - 1)):
            o = objs[b]
            pegs = o[(o[:, ROLE] == PEG) & (o[:, PRESENT] > 0)]
            free = pegs[pegs[:, LINK] < 0]
            path = np.array(chosen.pop(int(b)))
            if len(free):
                dist = np.hypot(*(path[:, None, :2] - free[None, :, [X, Y]]).transpose(2, 0, 1)).min(axis=1)
                lone = (free[0, Z] + shapes.height(int(free[0, KIND]), free[0, PRM:PRM + shapes.N_PARAMS])
                        if len(free) == 1 else np.nan)
                rows.append((int((pegs[:, LINK] >= 0).sum()), float(rewards[b]), dist, float(path[0, 2]), lone))
        return rewards

    w.advance = advance
    played = sum(len(rec["episode_return"]) for rec in _greedy_batches(tr, scenes))
    groups = {}
    for placed, reward in sorted({row[:2] for row in rows}, key=lambda k: (k[0], -k[1])):
        group = [row for row in rows if row[:2] == (placed, reward)]
        z1, counts = np.unique(np.round([1000 * row[3] for row in group]).astype(int), return_counts=True)
        groups[f"{placed} placed, reward {reward:g}"] = {
            "grasps": len(group), "median_m": np.median([row[2] for row in group], axis=0).round(4).tolist(),
            "level1_z_mm": {str(z): int(c) for z, c in zip(z1, counts)}}
    lone = np.array([(1000 * row[4], row[1] == 1) for row in rows if np.isfinite(row[4])]).reshape(-1, 2)
    which = np.digitize(lone[:, 0], HEIGHT_BINS_MM[1:-1])
    n = np.bincount(which, minlength=len(HEIGHT_BINS_MM) - 1)
    took = np.bincount(which, weights=lone[:, 1], minlength=len(n))
    return {"folder": str(folder), "scenes": played, "seed": seed, "groups": groups,
            "one_free_peg": {"bins_mm": list(HEIGHT_BINS_MM), "grasps": n.tolist(),
                             "took": [round(float(t / k), 4) if k else float("nan") for t, k in zip(took, n)]}}


def shortest_graspable(levels, closing_dz: float | None = None) -> dict[int, float]:
    """Per level-1 hand height (mm), the shortest upright peg (its top's height, mm, on a table at z = 0 as in
    the default world) that a grasp can still take after choosing that level-1 cell.

    The finer levels move the hand down by at most the sum of their lowest cell offsets, and a grasp takes a peg
    whose top lies within ``closing_dz`` (default: the gripper's closing region, 37.5 mm) below the hand centre,
    so a level-1 cell set too high rules out every shorter peg whatever the finer levels do (a necessary
    condition: collisions may rule out more).

    >>> from hsa_full.core.levels import level_preset
    >>> shortest_graspable(level_preset("large"))
    {17: 0.0, 52: 0.0, 86: 6.2, 120: 40.6}
    """
    from hsa_full.upright.gripper import CLOSING
    dz = float(CLOSING[4]) if closing_dz is None else -float(closing_dz)
    below = sum(float(levels.offsets(lv)[:, 2].min()) for lv in range(1, levels.L))
    z1 = levels.centre[2] + np.unique(levels.offsets(0)[:, 2])
    return {int(round(1000 * z)): round(max(0.0, 1000 * float(z + below + dz)), 1) for z in z1}


def evaluate(folder, scenes: int = 200, seed: int = 0, world_settings=None) -> dict:
    """Greedy return of a realization's networks on ``scenes`` fresh scenes drawn from ``seed``.

    ``world_settings`` (``FIELD=VALUE`` strings) replaces the run's world settings: the clutter
    cross-test plays networks trained without clutter in clutter (``["n_clutter=3"]``), the
    novel-object test plays them on a held-out bottle family (``["families=flask"]``).

    Uses the checkpoint while the run is going (so progress can be judged mid-run on the same
    scenes every time) and ``weights.npz`` once it is complete; trains nothing and writes nothing.
    Scenes are played ``n_scenes`` at a time, so ``scenes`` is rounded up to a multiple of it.  A world that
    counts its success tests (6-DoF: ``SixdofBatch.tally``) adds those counts as ``tally``; ``stages`` is
    :func:`stage_outcomes` of the greedy episodes (which stage the missing reward went to), ``patterns``
    their :func:`stage_patterns` and ``misses_by_placed`` their :func:`misses_by_placed` (keys as text, as JSON has them).

    >>> import tempfile, pathlib
    >>> from hsa_full.agents.config import preset
    >>> d = pathlib.Path(tempfile.mkdtemp()) / "r0000"
    >>> _ = train_realization(preset("tiny", n_episodes=8, greedy_from=8), 0, d)
    >>> r = evaluate(d, scenes=8)
    >>> r["scenes"], r["weights"], 0 <= r["greedy_return_mean"] <= 4
    (8, 'weights.npz', True)
    """
    cfg, tr, name, episode = load_trained(folder, seed, world_settings)
    d = Path(folder)
    returns, placed, grasped, stage_r, stage_h = [], [], [], [], []
    for rec in _greedy_batches(tr, scenes):
        returns.append(rec["episode_return"].copy())
        stage_r.append(rec["step_reward"].copy())
        stage_h.append(rec["step_holding"].copy())
        placed.append(rec["episode_placed"].copy())
        if "episode_grasped" in rec:
            grasped.append(rec["episode_grasped"].copy())
    ret = np.concatenate(returns)
    stage_r, stage_h = np.concatenate(stage_r), np.concatenate(stage_h)
    return {"folder": str(d), "weights": name, "trained_episodes": episode, "scenes": int(ret.size), "seed": seed,
            "greedy_return_mean": float(ret.mean()), "greedy_return_std": float(ret.std(ddof=1)) if ret.size > 1 else 0.0,
            "placed_mean": float(np.concatenate(placed).mean()),
            "stages": stage_outcomes(stage_r, stage_h), "patterns": stage_patterns(stage_r, stage_h),
            "misses_by_placed": {str(k): v for k, v in misses_by_placed(stage_r, stage_h).items()},
            **({"grasped_mean": float(np.concatenate(grasped).mean())} if grasped else {}),
            **({"tally": copy.deepcopy(tr.world.tally)} if hasattr(tr.world, "tally") else {}),
            "world_settings": list(cfg.world_settings)}


# ------------------------------------------------------------------------------ the runner's side
def realization(ctx) -> dict:
    """Runner entry point: ``ctx.config = {"train": TrainConfig dict, "device": ..., "threads": ...}``."""
    from hsa_full.agents.config import TrainConfig
    c = ctx.config
    s = train_realization(TrainConfig.from_dict(c["train"]), ctx.seed, ctx.dir, device=c.get("device", "cpu"),
                          threads=int(c.get("threads", 0)), progress=ctx.progress)
    return {k: s[k] for k in ("final_return_mean", "final_return_std", "greedy_return_mean", "wall_s")}


def normalise_config(config: dict) -> dict:
    """A recorded task config in today's form, as the runner compares protocols: training fields added since it
    was written take their defaults, and any ``threads`` of 1 or more counts as 1, because fitting N networks at
    once, one torch thread each, changes the speed and never the numbers (``tests/agents/test_agent_train.py``);
    ``threads`` 0 (torch's own threading, whose numbers may differ) stays apart. A config that no longer parses
    keeps its training fields as they are.

    >>> c = normalise_config({"train": {"levels": "L1"}, "device": "cpu", "threads": 2})
    >>> c["train"]["eps_decay"], c["threads"]
    ([0, 0], 1)
    """
    from hsa_full.agents.config import TrainConfig
    if "threads" in config:
        config = {**config, "threads": min(int(config["threads"]), 1)}
    try:
        return {**config, "train": json.loads(json.dumps(TrainConfig.from_dict(config["train"]).to_dict()))}
    except (KeyError, TypeError, ValueError):
        return config


realization.normalise_config = normalise_config


def variant_name(cfg, preset_name: str) -> str:
    """Folder label of a run:
    ``<variant>-<levels>[-g<grid>][-<world settings>][-<network>][-expert<N>][-margin<m>][-<symmetry>][-halfturn]-<preset>``,
    e.g. ``standard-L123-cpu``, ``standard-L123-d2-cpu`` or ``standard-bottles-d4-halfturn-cpu``; a run with another
    network, seeded by expert episodes or augmented by a symmetry gets a folder of its own."""
    grid = f"-g{'x'.join(map(str, cfg.grid))}" if cfg.grid else ""
    world = "" if cfg.world == "default" else f"-{cfg.world}"
    for item in cfg.world_settings:   # e.g. n_clutter=3 -> -n_clutter3, peg_height=0.05,0.08 -> -peg_height005x008
        world += "-" + "".join(ch if ch.isalnum() or ch == "_" else ("x" if ch == "," else "") for ch in item)
    network = "" if cfg.network == "paper" else f"-{cfg.network}"
    expert = f"-expert{cfg.expert_episodes}" if cfg.expert_episodes else ""   # never pooled with the paper's protocol
    expert += f"-margin{cfg.expert_margin:g}".replace(".", "") if cfg.expert_margin else ""
    sym = "" if cfg.symmetry == "none" else f"-{cfg.symmetry}"
    sym += "" if cfg.place_symmetry == "none" else "-" + cfg.place_symmetry.replace("_", "")
    return f"{cfg.variant}-{cfg.levels}{grid}{world}{network}{expert}{sym}-{preset_name}"


def tasks(cfg, preset_name: str, realizations, *, device: str = "cpu", threads: int = 1) -> list:
    """Runner tasks (:class:`analysis.runner.Task`) for realizations of one config, in ``OUT/<variant_name>/r....``."""
    from hsa_full.agents.agent import resolve_precision

    from .runner import Task
    cfg = resolve_precision(cfg, device)   # records and resume checks hold the precision it means here, never auto
    config = {"train": cfg.to_dict(), "device": device, "threads": int(threads)}
    return [Task(TASK_FN, config, variant_name(cfg, preset_name), int(r), units=cfg.n_episodes, check=CHECK_FN)
            for r in realizations]


def collect(out, todo) -> list[dict]:
    """The summaries of the tasks' folders that have one (finished or in progress)."""
    rows = []
    for t in todo:
        s = _load_summary(t.folder(Path(out)))
        if s is not None:
            rows.append({"folder": str(t.folder(Path(out))), **s})
    return rows


PAPER_HOURS = {"L123": 1.29, "L1": 2.55, "lookahead": 3.67}
"""Wall time per realization in the paper (GTX 1080 + Core i7): standard L = 3, L = 1 (DQN), lookahead."""


PAPER_ZD = {"small": (2.69, 1.32), "ideal": (3.91, 0.01), "large": (2.83, 1.75)}
"""The paper's z-d table: mean and std of the return over the last 1,000 episodes of 10 sessions."""


def curve(runs: Path, variant: str, segment: int, last: int = 1000) -> tuple:
    """Segment curve of ``variant`` and its numbers: final return (per-realization means, and pooled per
    episode), wall hours per realization."""
    wide = load_episodes(runs, variant, column="return")
    seg = segment_stats(episode_stats(wide), segment)
    last = min(last, len(wide))
    tail = wide.iloc[-last:].to_numpy(np.float64)
    done = finished_realizations(runs, variant)
    from .realizations import summary, train_config
    hours = []
    for d in done:
        wall = summary(d).get("wall_s")
        if wall is None:
            raise ValueError(f"{d / 'summary.json'} is damaged (no wall_s); delete {d} to run that realization again")
        hours.append(wall / 3600)
    greedy_from = train_config(done[0])["greedy_from"]
    row = {"variant": variant, "realizations": wide.shape[1], "episodes": len(wide),
           "final": final_performance(wide, last), "pooled_std": float(tail.std(ddof=1)),
           "greedy_from": int(greedy_from), "hours_mean": float(np.mean(hours)), "hours_std": float(np.std(hours, ddof=1)) if len(hours) > 1 else 0.0}
    return seg, row


PAPER_SESSIONS = 10
"""Sessions behind each of the paper's mu and sigma (its caption)."""


LOWEST_RETURN = 0.0
"""No upright-pegs return is negative: a -1 (grasping a placed peg) undoes an earlier +1 place."""
