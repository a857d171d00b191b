"""The learning arms of issue 48 at equal wall time on this machine: per domain folder (bottles without clutter,
bottles in clutter, upright L123, 6-DoF ``sixdof-<task>``), each arm's realizations on one wall clock
(:func:`analysis.realizations.wall_hours`), their greedy result against the issue's target (6-DoF: the held-out task
rate of the arm's evaluation records, :func:`held_out`; bottles without clutter also the clutter cross-test of its
fresh-scene records, :func:`cross_test`), and the hours and episodes at which the training policy first reached a
few levels (:func:`compare`).  Its script: ``python -m investigations.learning_arms``."""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.bottles import read_cross
from analysis.curves import check_units, pooled, read_table
from analysis.realizations import across, change, summary, train_config, wall_hours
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
    those of ``also`` the figure draws beside the target's.  ``domain``: the runs' ``domain``; ``settings``: the
    world settings its runs add to the cpu preset's (``hsa train``'s ``--task``, ``--clutter``), which the runs must
    match; a ``task=<name>`` among them (:attr:`task`) is the 6-DoF task, whose target is judged on the held-out
    task rate instead (:func:`held_out`); ``cross``: placed per episode the networks must reach when tested in clutter
    (:func:`cross_test`)."""

    domain: str
    metrics: tuple[str, ...]
    at_least: tuple[float, ...]
    budget_h: float
    levels: tuple[float, ...]
    also: tuple[str, ...] = ()
    drawn: tuple[str, ...] = ()
    settings: tuple[str, ...] = ()
    cross: float | None = None

    @property
    def task(self) -> str | None:
        """The 6-DoF task named in ``settings`` (``task=<name>``), or None."""
        return next((s.partition("=")[2] for s in self.settings if s.startswith("task=")), None)


def _sixdof(task: str) -> Target:
    return Target("sixdof", ("placed",), (PAPER[task]["task"],), 3.0, (0.05, 0.1, 0.25), ("grasped", "return"),
                  ("grasped",), (f"task={task}",))


CROSS_PLACED = 1.24
"""The paper's bottles placed per episode by networks trained without clutter and tested in clutter (Bottles on
Coasters, Simulation Results; ``paper_figs.bottles_table.PAPER``): the issue's cross-test target."""


TARGETS = {"bottles": Target("bottles", ("placed", "grasped"), (BOTTLES_PLACED, 1.9), 2.0, (0.25, 0.5, 1.0), ("return",),
                             cross=CROSS_PLACED),
           "bottles-clutter": Target("bottles", ("placed",), (1.5,), 2.0, (0.25, 0.5, 1.0), ("grasped", "return"),
                                     ("grasped",), settings=("n_clutter=3",)),
           "upright": Target("upright", ("return",), (3.85,), 20 / 60, (1.0, 2.0, 3.0)),
           **{f"sixdof-{t}": _sixdof(t) for t in TASKS}}
"""Per domain folder: bottles without clutter (placed >= 1.6 and grasped >= 1.9 within 2 h; tested in clutter,
placed >= 1.24), bottles trained in 3 clutter blocks (placed >= 1.5 within 2 h), upright L123 (return >= 3.85 within
20 min) and 6-DoF ``sixdof-<task>`` (the task rate on held-out objects at least the UR5's of the paper's Table
pickPlace, :data:`analysis.sixdof.PAPER`, within 3 h; placed per episode is the task success)."""


CROSS = "bottles_cross.json"
"""The fresh-scene greedy tests (:func:`analysis.bottles.read_cross`) a bottles arm's results folder may hold beside
its variant folder: the name ``python -m investigations.bottles_cross`` writes."""


EVAL = "sixdof_eval.json"
"""The evaluation records (:func:`analysis.sixdof.read_eval`) a 6-DoF arm's results folder may hold beside its
variant folder: the name ``python -m paper_figs.sixdof_table evaluate`` writes by default."""


KEPT = "kept"
"""The arm name of the kept cpu-preset runs (``--kept DOMAIN=FOLDER``)."""


def cpu_preset(domain: str) -> TrainConfig:
    """The cpu preset of a domain folder, as ``hsa train`` sets it up: the domain's ``settings`` after the preset's
    world settings, as ``--task`` and ``--clutter`` append them."""
    t = _domain(domain)
    base = preset("cpu", domain=t.domain)
    return dataclasses.replace(base, world_settings=(*base.world_settings, *t.settings)) if t.settings else base


def against_preset(domain: str, cfg: dict) -> dict:
    """What the training config ``cfg`` changes against the domain folder's cpu preset
    (:func:`analysis.realizations.change`), precision aside (the preset's ``auto`` resolves per CPU; the table gives
    it a column), fields the preset leaves out of its records shown at their defaults."""
    base = cpu_preset(domain)
    diff = change(cfg, {**base.to_dict(), "precision": cfg.get("precision")})
    return {k: (getattr(base, k, None) if a is None else a, b) for k, (a, b) in diff.items()}


def kept_variant(domain: str) -> str:
    """The variant folder the domain folder's cpu preset names: the kept runs read from a ``--kept`` results folder.

    >>> kept_variant("upright"), kept_variant("bottles-clutter"), kept_variant("sixdof-blocks")
    ('standard-L123-cpu', 'standard-bottles-n_clutter3-cpu', 'standard-sixdof-rewardsshaped-level1_on_pointstrue-taskblocks-cpu')
    """
    return variant_name(cpu_preset(domain), "cpu")


def _domain(domain: str) -> Target:
    if domain not in TARGETS:
        raise ValueError(f"no target for the domain folder {domain!r}; the arms are compared in {', '.join(TARGETS)}")
    return TARGETS[domain]


def check_world(domain: str, where: Path, cfg: dict) -> None:
    """Refuse (``ValueError``) runs whose world differs from the domain folder's in a field that a domain folder's
    ``settings`` sets (bottles: ``n_clutter``; 6-DoF: ``task``): a clutter run among the runs without clutter would
    be judged against the wrong target."""
    t = _domain(domain)
    keys = sorted({s.partition("=")[0] for u in TARGETS.values() if u.domain == t.domain for s in u.settings})
    got, want = TrainConfig.from_dict(cfg).world_config(), cpu_preset(domain).world_config()
    for k in keys:
        if getattr(got, k) != getattr(want, k):
            raise ValueError(f"{where} holds {t.domain} runs with {k} {getattr(got, k)}, not {getattr(want, k)} "
                             f"(domain folder {domain})")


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


def _matched(path: Path, i: int, rec: dict, variant: str, held: dict[int, dict]) -> str | None:
    """Whose test record ``i`` of ``path`` is: None for another variant's; for one of ``variant``'s realizations
    (``held``, by realization), a phrase naming it, once its folder's name is checked against its realization, the
    arm found to hold that realization and its weights (``trained_episodes``, where recorded) found to be the
    realization's final ones; ``ValueError`` otherwise.  A record's ``folder`` is a path on the machine that ran the
    test: its parent names the variant, its name the realization."""
    if rec.get("folder") is None:
        raise ValueError(f"{path}: record {i} names no folder, so it cannot be matched to a realization")
    folder = Path(rec["folder"])
    if folder.parent.name != variant:
        return None
    where = f"{path}: record {i} ({folder.name} of {variant})"
    if folder.name != f"r{rec['realization']:04d}":
        raise ValueError(f"{where} records realization {rec['realization']}, not its folder's")
    if rec["realization"] not in held:
        raise ValueError(f"{where} tests a realization the arm does not hold (it holds {sorted(held)})")
    trained, final = rec.get("trained_episodes"), held[rec["realization"]]["episodes"]
    if trained is not None and trained != final:
        raise ValueError(f"{where} tests weights after {trained:,} episodes, not the realization's final {final:,}")
    return where


def held_out(path: Path, variant: str, task: str, runs: list[dict]) -> dict:
    """The held-out test of each realization of ``runs`` (of ``variant``, a 6-DoF ``task``) in the evaluation
    records ``path`` (:func:`analysis.sixdof.read_eval`): per realization its counts and rates, their mean and std
    across realizations (:func:`analysis.sixdof.rates`) and the pooled failure tally
    (:func:`analysis.sixdof.failures`).

    Records are matched to realizations by their folder (:func:`_matched`); records of other variants are left out
    (a results folder's file may test several); a record without a folder, of another task, of a realization the
    arm does not hold, of other weights (``trained_episodes``) or a second one of a realization, and a realization
    without one, are a ``ValueError``."""
    held = {r["realization"]: r for r in runs}
    found: dict[int, dict] = {}
    for i, rec in enumerate(read_eval(path)):
        if (where := _matched(path, i, rec, variant, held)) is None:
            continue
        if rec["task"] != task:
            raise ValueError(f"{where} tests the task {rec['task']}, not {task}")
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


def cross_test(path: Path, variant: str, runs: list[dict], at_least: float) -> dict | None:
    """The clutter cross-test of each realization of ``runs`` (of ``variant``, trained without clutter) in the
    fresh-scene records ``path`` (:func:`analysis.bottles.read_cross`): per realization the placed and grasped per
    episode of its networks played greedily in clutter, their mean and std across realizations, and ``met``: every
    realization placed at least ``at_least``.  None where ``path`` holds no such test of ``variant``.

    Records are matched to realizations by their folder (:func:`_matched`); other variants' records and other tests
    are left out, and a record without a folder, of a realization the arm does not hold or of other weights
    (``trained_episodes``), and a realization without one, are a ``ValueError`` (:func:`analysis.bottles.read_cross`
    refuses a realization tested twice the same way)."""
    held = {r["realization"]: r for r in runs}
    found: dict[int, dict] = {}
    for i, rec in enumerate(read_cross(path)):
        if (rec["trained"], rec["tested"]) == ("no clutter", "clutter") and _matched(path, i, rec, variant, held):
            found[rec["realization"]] = rec
    if not found:
        return None
    missing = sorted(set(held) - set(found))
    if missing:
        raise ValueError(f"{path} holds no clutter cross-test of realization(s) {', '.join(map(str, missing))} of {variant}")
    per = [{"realization": r, "scenes": found[r]["episodes"], "placed": found[r]["placed_mean"],
            "grasped": found[r]["grasped_mean"]} for r in sorted(found)]
    return {"file": str(path), "per_realization": per, "placed": across([p["placed"] for p in per]),
            "grasped": across([p["grasped"] for p in per]), "target": at_least,
            "met": all(p["placed"] >= at_least for p in per)}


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
    without one its ``held_out`` and ``met`` are None: not judged.  A bottles arm without clutter has its clutter
    cross-test (:func:`cross_test`) as ``cross`` where its folder holds :data:`CROSS` with one (else None), judged
    on its own: ``met`` is the greedy target's."""
    t = _domain(domain)
    variant = variant or variant_of(folder)
    runs = [realization(d, rec, t.metrics + t.also, last) for d, rec in pooled(folder, variant)]
    cfg = runs[0]["config"]
    if cfg.get("domain", "upright") != t.domain:
        raise ValueError(f"{Path(folder) / variant} holds {cfg.get('domain')} runs, not {t.domain}")
    check_world(domain, Path(folder) / variant, cfg)
    diff = against_preset(domain, cfg)
    c = curve(runs, t.metrics + t.drawn, window)
    greedy = {m: [r["greedy"][m] for r in runs] for m in t.metrics + t.also}
    test = held_out(Path(folder) / EVAL, variant, t.task, runs) if t.task and (Path(folder) / EVAL).exists() else None
    cross = cross_test(Path(folder) / CROSS, variant, runs, t.cross) if t.cross and (Path(folder) / CROSS).exists() else None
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
            "target": target, "budget_h": t.budget_h, "held_out": test, "cross": cross,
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
