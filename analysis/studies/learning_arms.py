"""The learning arms of issue 48 at equal wall time on this machine: per domain folder (bottles without clutter,
upright L123, 6-DoF ``sixdof-<task>``), each arm's realizations on one wall clock
(:func:`analysis.realizations.wall_hours`), their greedy result against the issue's target (6-DoF: the held-out task
rate of the arm's evaluation records, :func:`held_out`), and the hours and episodes at which the training policy
first reached a few levels (:func:`compare`).  Its script: ``python -m investigations.learning_arms``."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.curves import check_units, pooled, read_table
from analysis.realizations import change, summary, train_config, wall_hours
from analysis.report.context import EXPERT_NOTE, SYMMETRY_NOTE, expert_seeded, symmetry_augmented
from analysis.sixdof import PAPER, TASKS, failures, rates, read_eval
from analysis.upright import variant_name
from hsa_full.agents.config import TrainConfig, preset

from .bottles_budget import TARGET as BOTTLES_PLACED


@dataclass(frozen=True)
class Target:
    """What an arm of a domain folder must reach (issue 48, "What it must reach"): greedy means of ``metrics`` at
    least ``at_least`` within ``budget_h`` wall-clock hours per realization; ``levels`` of the training policy's first
    metric whose first crossing the table dates; ``also``: metrics shown beside them, without a target; ``drawn``:
    those of ``also`` the figure draws beside the target's.  ``domain``: the runs' ``domain``; ``task``: the 6-DoF
    task they must train, whose target is judged on the held-out task rate instead (:func:`held_out`)."""

    domain: str
    metrics: tuple[str, ...]
    at_least: tuple[float, ...]
    budget_h: float
    levels: tuple[float, ...]
    also: tuple[str, ...] = ()
    drawn: tuple[str, ...] = ()
    task: str | None = None


def _sixdof(task: str) -> Target:
    return Target("sixdof", ("placed",), (PAPER[task]["task"],), 3.0, (0.05, 0.1, 0.25), ("grasped", "return"),
                  ("grasped",), task)


TARGETS = {"bottles": Target("bottles", ("placed", "grasped"), (BOTTLES_PLACED, 1.9), 2.0, (0.25, 0.5, 1.0), ("return",)),
           "upright": Target("upright", ("return",), (3.85,), 20 / 60, (1.0, 2.0, 3.0)),
           **{f"sixdof-{t}": _sixdof(t) for t in TASKS}}
"""Per domain folder: bottles without clutter (placed >= 1.6 and grasped >= 1.9 within 2 h), upright L123
(return >= 3.85 within 20 min) and 6-DoF ``sixdof-<task>`` (the task rate on held-out objects at least the UR5's of
the paper's Table pickPlace, :data:`analysis.sixdof.PAPER`, within 3 h; placed per episode is the task success)."""


EVAL = "sixdof_eval.json"
"""The evaluation records (:func:`analysis.sixdof.read_eval`) a 6-DoF arm's results folder may hold beside its
variant folder: the name ``python -m paper_figs.sixdof_table evaluate`` writes by default."""


KEPT = "kept"
"""The arm name of the kept cpu-preset runs (``--kept DOMAIN=FOLDER``)."""


def cpu_preset(domain: str) -> TrainConfig:
    """The cpu preset of a domain folder, as ``hsa train`` sets it up (6-DoF: with the task's ``task=...`` after the
    preset's world settings, as ``--task`` appends it)."""
    t = _domain(domain)
    base = preset("cpu", domain=t.domain)
    return base if t.task is None else dataclasses.replace(base, world_settings=(*base.world_settings, f"task={t.task}"))


def against_preset(domain: str, cfg: dict) -> dict:
    """What the training config ``cfg`` changes against the domain folder's cpu preset
    (:func:`analysis.realizations.change`), precision aside (the preset's ``auto`` resolves per CPU; the table gives
    it a column), fields the preset leaves out of its records shown at their defaults."""
    base = cpu_preset(domain)
    diff = change(cfg, {**base.to_dict(), "precision": cfg.get("precision")})
    return {k: (getattr(base, k, None) if a is None else a, b) for k, (a, b) in diff.items()}


def kept_variant(domain: str) -> str:
    """The variant folder the domain folder's cpu preset names: the kept runs read from a ``--kept`` results folder.

    >>> kept_variant("upright"), kept_variant("sixdof-blocks")
    ('standard-L123-cpu', 'standard-sixdof-rewardsshaped-level1_on_pointstrue-taskblocks-cpu')
    """
    return variant_name(cpu_preset(domain), "cpu")


def _domain(domain: str) -> Target:
    if domain not in TARGETS:
        raise ValueError(f"no target for the domain folder {domain!r}; the arms are compared in {', '.join(TARGETS)}")
    return TARGETS[domain]


def variant_of(folder: Path) -> str:
    """The one variant folder of an arm's results folder (the arm's runs); none or several is a ``ValueError``."""
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"{folder} is not a folder")
    found = sorted(p.name for p in folder.iterdir() if p.is_dir() and any(q.name.startswith("r") for q in p.iterdir()))
    if len(found) != 1:
        raise ValueError(f"{folder} holds {len(found)} variant folders ({', '.join(found) or 'none'}); an arm holds one")
    return found[0]


def label(folder: Path) -> str:
    """The report's note for runs seeded by the expert or augmented by a symmetry group (``""`` for neither)."""
    evidence = [str(p) for p in Path(folder).glob("*/task.json")]
    notes = ([EXPERT_NOTE] if expert_seeded(evidence) else []) + (
        [SYMMETRY_NOTE.format(g)] if (g := symmetry_augmented(evidence)) else [])
    return "; ".join(notes)


def realization(d: Path, rec: dict, metrics: tuple[str, ...], last: int | None) -> dict:
    """One finished realization: its wall hours, load, precision and the mean of ``metrics`` over its ``last``
    episodes (None: its whole greedy phase; all of them in the greedy phase, else a ``ValueError``), and per
    episode the hours and metrics."""
    cfg, s = train_config(d, rec), summary(d, rec)
    ep = read_table(d, rec, "episodes.parquet", ["episode", "seconds", *metrics])
    check_units(d, rec, "episodes.parquet", len(ep))
    last = len(ep) - cfg["greedy_from"] if last is None else last
    if last < 1 or len(ep) < last or ep["episode"].iloc[-last] < cfg["greedy_from"]:
        raise ValueError(f"{d}: its last {last:,} episodes are not all greedy (greedy from episode "
                         f"{cfg['greedy_from']:,} of {len(ep):,})")
    load = s.get("load_average_1min") or []
    frame = ep[["episode", *metrics]].astype({m: np.float64 for m in metrics})
    frame["hours"] = wall_hours(d, ep, s.get("wall_s"))
    return {"realization": int(rec["task"]["realization"]), "config": cfg, "precision": str(cfg.get("precision")),
            "episodes": len(ep), "greedy_from": cfg["greedy_from"], "last": last, "wall_h": float(s["wall_s"]) / 3600.0,
            "load_mean": float(np.mean(load)) if load else None, "load_max": float(max(load)) if load else None,
            "greedy": {m: float(ep[m].iloc[-last:].astype(np.float64).mean()) for m in metrics}, "frame": frame}


def held_out(path: Path, variant: str, task: str, runs: list[dict]) -> dict:
    """The held-out test of each realization of ``runs`` (of ``variant``, a 6-DoF ``task``) in the evaluation
    records ``path`` (:func:`analysis.sixdof.read_eval`): per realization its counts and rates, their mean and std
    across realizations (:func:`analysis.sixdof.rates`) and the pooled failure tally
    (:func:`analysis.sixdof.failures`).

    A record's ``folder`` is a path on the machine that ran the test, so a record belongs to the variant its
    folder's parent names and to the realization its folder names.  Records of other variants are left out (a
    results folder's file may test several); a record without a folder, of another task, of a realization the arm
    does not hold, of other weights (``trained_episodes``) or a second one of a realization, and a realization
    without one, are a ``ValueError``."""
    held = {r["realization"]: r for r in runs}
    found: dict[int, dict] = {}
    for i, rec in enumerate(read_eval(path)):
        if "folder" not in rec:
            raise ValueError(f"{path}: record {i} names no folder, so it cannot be matched to a realization")
        folder = Path(rec["folder"])
        if folder.parent.name != variant:
            continue
        where = f"{path}: record {i} ({folder.name} of {variant})"
        if folder.name != f"r{rec['realization']:04d}":
            raise ValueError(f"{where} records realization {rec['realization']}, not its folder's")
        if rec["task"] != task:
            raise ValueError(f"{where} tests the task {rec['task']}, not {task}")
        if rec["realization"] not in held:
            raise ValueError(f"{where} tests a realization the arm does not hold (it holds {sorted(held)})")
        trained = rec.get("trained_episodes", held[rec["realization"]]["episodes"])
        if trained != held[rec["realization"]]["episodes"]:
            raise ValueError(f"{where} tests weights after {trained:,} episodes, not the realization's final "
                             f"{held[rec['realization']]['episodes']:,}")
        if rec["tested"] == "held-out objects":
            if rec["grasp_attempts"] < 1:
                raise ValueError(f"{where} tests no episode")
            if rec["realization"] in found:
                raise ValueError(f"{where} is a second held-out test of that realization")
            found[rec["realization"]] = rec
    missing = sorted(set(held) - set(found))
    if missing:
        raise ValueError(f"{path} holds no held-out test of realization(s) {', '.join(map(str, missing))} of {variant}")
    recs = [found[r] for r in sorted(found)]
    per = [{"realization": r["realization"], "episodes": r["grasp_attempts"], "grasps": r["grasps"],
            "places": r["places"], "task": r["places"] / r["grasp_attempts"], "grasp": r["grasps"] / r["grasp_attempts"]}
           for r in recs]
    return {"file": str(path), "per_realization": per, **rates(recs), "failures": failures(recs)}


def curve(runs: list[dict], metrics: tuple[str, ...], window: int) -> pd.DataFrame:
    """The arm's training-policy curve: per consecutive ``window`` of episodes before the greedy phase, the mean
    over realizations of each metric, the mean hours at the window's end and the episodes done by then."""
    n = min(r["greedy_from"] for r in runs) // window
    if n == 0:
        raise ValueError(f"the training phase of {min(r['greedy_from'] for r in runs):,} episodes is shorter than "
                         f"one window of {window:,}")
    per = [r["frame"].iloc[:n * window] for r in runs]
    k = np.arange(n * window) // window
    out = {"episodes": (np.arange(n) + 1) * window,
           "hours": np.mean([f["hours"].to_numpy().reshape(n, window)[:, -1] for f in per], axis=0)}
    for m in metrics:
        out[m] = np.mean([f[m].groupby(k).mean().to_numpy() for f in per], axis=0)
    return pd.DataFrame(out)


def first_reached(c: pd.DataFrame, metric: str, level: float) -> dict | None:
    """The first window of the curve ``c`` whose mean ``metric`` is at least ``level``: its hours and episodes."""
    hit = c[c[metric] >= level]
    return None if hit.empty else {"hours": float(hit["hours"].iloc[0]), "episodes": int(hit["episodes"].iloc[0])}


def arm(domain: str, name: str, folder: Path, variant: str | None = None, window: int = 1_000,
        last: int | None = None) -> dict:
    """One arm of a domain folder: its realizations (:func:`realization`), its change against the cpu preset
    (precision aside: a column of its own), its label, greedy means across realizations, its curve, and whether
    every realization reached the target within the budget (``met``; ``short``: where some did not).  A 6-DoF
    arm's target is judged on its held-out test (:func:`held_out`) when its folder holds :data:`EVAL`;
    without one its ``held_out`` and ``met`` are None: not judged."""
    t = _domain(domain)
    variant = variant or variant_of(folder)
    runs = [realization(d, rec, t.metrics + t.also, last) for d, rec in pooled(folder, variant)]
    cfg = runs[0]["config"]
    if cfg.get("domain", "upright") != t.domain:
        raise ValueError(f"{Path(folder) / variant} holds {cfg.get('domain')} runs, not {t.domain}")
    if t.task is not None and (task := TrainConfig.from_dict(cfg).world_config().task) != t.task:
        raise ValueError(f"{Path(folder) / variant} holds sixdof {task} runs, not {t.task} (domain folder {domain})")
    diff = against_preset(domain, cfg)
    c = curve(runs, t.metrics + t.drawn, window)
    greedy = {m: [r["greedy"][m] for r in runs] for m in t.metrics + t.also}
    test = held_out(Path(folder) / EVAL, variant, t.task, runs) if t.task and (Path(folder) / EVAL).exists() else None
    if t.task is None:
        target = dict(zip(t.metrics, t.at_least))
        below = [m for m, a in target.items() if any(r["greedy"][m] < a for r in runs)]
    else:
        target = {"held-out task rate": t.at_least[0]}
        below = [m for m, a in target.items() if test and any(r["task"] < a for r in test["per_realization"])]
    short = ([f"wall over {t.budget_h * 60:g} min"] if any(r["wall_h"] > t.budget_h for r in runs) else []) + [
        f"{m} below {target[m]:g}" for m in below]
    return {"domain": domain, "arm": name, "folder": str(folder), "variant": variant, "label": label(Path(folder) / variant),
            "change": {k: list(v) for k, v in diff.items()}, "precision": sorted({r["precision"] for r in runs}),
            "realizations": [r["realization"] for r in runs], "episodes": runs[0]["episodes"],
            "greedy_episodes": runs[0]["last"],
            "wall_h": [r["wall_h"] for r in runs], "load_mean": [r["load_mean"] for r in runs],
            "load_max": [r["load_max"] for r in runs],
            "greedy": {m: {"per_realization": v, "mean": float(np.mean(v)), "std": float(np.std(v, ddof=1)) if len(v) > 1 else None}
                       for m, v in greedy.items()},
            "target": target, "budget_h": t.budget_h, "held_out": test,
            "met": None if t.task is not None and test is None else not short, "short": short,
            "first_reached": {f"{t.metrics[0]} {lv:g}": first_reached(c, t.metrics[0], lv) for lv in t.levels},
            "curve": c.to_dict(orient="list"),
            "greedy_point": {"hours": float(np.mean([r["wall_h"] for r in runs])), "episodes": runs[0]["episodes"],
                             **{m: float(np.mean(v)) for m, v in greedy.items()}}}


def compare(root: Path, kept: dict[str, Path] | None = None, window: int = 1_000, last: int | None = None) -> list[dict]:
    """Every arm of every domain folder of ``root`` (``ROOT/<domain>/<arm>/``, each arm a results folder of one
    variant) and, per domain of ``kept``, the kept runs (the variant the domain's cpu preset names in that results
    folder); writes nothing.  ``last``: the greedy episodes of each realization's greedy result (None: its greedy
    phase).

    >>> compare(Path("/nonexistent"))
    Traceback (most recent call last):
    ...
    FileNotFoundError: /nonexistent is not a folder of domain folders
    """
    root, kept = Path(root), dict(kept or {})
    if not root.is_dir():
        raise FileNotFoundError(f"{root} is not a folder of domain folders")
    if window < 1 or (last is not None and last < 1):
        raise ValueError(f"--window and --last must be at least 1 episode, got {window} and {last}")
    domains = sorted(p.name for p in root.iterdir() if p.is_dir())
    for d in [*domains, *kept]:
        _domain(d)
    out = []
    for d in sorted(set(domains) | set(kept)):
        if d in kept:
            out.append(arm(d, KEPT, Path(kept[d]), kept_variant(d), window, last))
        if d in domains:
            arms = sorted(p for p in (root / d).iterdir() if p.is_dir())
            if not arms:
                raise FileNotFoundError(f"{root / d} holds no arm folder")
            out += [arm(d, p.name, p, None, window, last) for p in arms]
    if not out:
        raise FileNotFoundError(f"{root} holds no domain folder ({', '.join(TARGETS)})")
    return out
