"""The learning arms of issue 48 at equal wall time on this machine: per domain (bottles without clutter, upright
L123), each arm's realizations on one wall clock (:func:`analysis.realizations.wall_hours`), their greedy result
against the issue's target, and the hours and episodes at which the training policy first reached a few levels
(:func:`compare`).  Its script: ``python -m investigations.learning_arms``."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.curves import check_units, pooled, read_table
from analysis.realizations import change, summary, train_config, wall_hours
from analysis.report.context import EXPERT_NOTE, SYMMETRY_NOTE, expert_seeded, symmetry_augmented
from analysis.upright import variant_name
from hsa_full.agents.config import preset

from .bottles_budget import TARGET as BOTTLES_PLACED


@dataclass(frozen=True)
class Target:
    """What an arm of a domain must reach (issue 48, "What it must reach"): greedy means of ``metrics`` at least
    ``at_least`` within ``budget_h`` wall-clock hours per realization; ``levels`` of the training policy's first
    metric whose first crossing the table dates; ``also``: metrics shown beside them, without a target."""

    metrics: tuple[str, ...]
    at_least: tuple[float, ...]
    budget_h: float
    levels: tuple[float, ...]
    also: tuple[str, ...] = ()


TARGETS = {"bottles": Target(("placed", "grasped"), (BOTTLES_PLACED, 1.9), 2.0, (0.25, 0.5, 1.0), ("return",)),
           "upright": Target(("return",), (3.85,), 20 / 60, (1.0, 2.0, 3.0))}
"""Per domain folder: bottles without clutter (placed >= 1.6 and grasped >= 1.9 within 2 h) and upright L123
(return >= 3.85 within 20 min)."""


KEPT = "kept"
"""The arm name of the kept cpu-preset runs (``--kept DOMAIN=FOLDER``)."""


def against_preset(domain: str, cfg: dict) -> dict:
    """What the training config ``cfg`` changes against the domain's cpu preset (:func:`analysis.realizations.change`),
    precision aside (the preset's ``auto`` resolves per CPU; the table gives it a column), fields the preset leaves
    out of its records shown at their defaults."""
    base = preset("cpu", domain=domain)
    diff = change(cfg, {**base.to_dict(), "precision": cfg.get("precision")})
    return {k: (getattr(base, k, None) if a is None else a, b) for k, (a, b) in diff.items()}


def kept_variant(domain: str) -> str:
    """The variant folder the domain's cpu preset names (``standard-bottles-cpu``, ``standard-L123-cpu``): the kept
    runs read from a ``--kept`` results folder."""
    return variant_name(preset("cpu", domain=domain), "cpu")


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


def realization(d: Path, rec: dict, metrics: tuple[str, ...], last: int) -> dict:
    """One finished realization: its wall hours, load, precision and the mean of ``metrics`` over its ``last``
    episodes (all of them in the greedy phase, else a ``ValueError``), and per episode the hours and metrics."""
    cfg, s = train_config(d, rec), summary(d, rec)
    ep = read_table(d, rec, "episodes.parquet", ["episode", "seconds", *metrics])
    check_units(d, rec, "episodes.parquet", len(ep))
    if len(ep) < last or ep["episode"].iloc[-last] < cfg["greedy_from"]:
        raise ValueError(f"{d}: its last {last:,} episodes are not all greedy (greedy from episode "
                         f"{cfg['greedy_from']:,} of {len(ep):,})")
    load = s.get("load_average_1min") or []
    frame = ep[["episode", *metrics]].astype({m: np.float64 for m in metrics})
    frame["hours"] = wall_hours(d, ep, s.get("wall_s"))
    return {"realization": int(rec["task"]["realization"]), "config": cfg, "precision": str(cfg.get("precision")),
            "episodes": len(ep), "greedy_from": cfg["greedy_from"], "wall_h": float(s["wall_s"]) / 3600.0,
            "load_mean": float(np.mean(load)) if load else None, "load_max": float(max(load)) if load else None,
            "greedy": {m: float(ep[m].iloc[-last:].astype(np.float64).mean()) for m in metrics}, "frame": frame}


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
        last: int = 1_000) -> dict:
    """One arm of ``domain``: its realizations (:func:`realization`), its change against the cpu preset (precision
    aside: a column of its own), its label, greedy means across realizations against the target (``met`` where every
    realization reached it within the budget; ``short``: where some did not), and its curve."""
    t = _domain(domain)
    variant = variant or variant_of(folder)
    runs = [realization(d, rec, t.metrics + t.also, last) for d, rec in pooled(folder, variant)]
    cfg = runs[0]["config"]
    if cfg.get("domain", "upright") != domain:
        raise ValueError(f"{Path(folder) / variant} holds {cfg.get('domain')} runs, not {domain}")
    diff = against_preset(domain, cfg)
    c = curve(runs, t.metrics, window)
    greedy = {m: [r["greedy"][m] for r in runs] for m in t.metrics + t.also}
    short = ([f"wall over {t.budget_h * 60:g} min"] if any(r["wall_h"] > t.budget_h for r in runs) else []) + [
        f"{m} below {a:g}" for m, a in zip(t.metrics, t.at_least) if any(r["greedy"][m] < a for r in runs)]
    return {"domain": domain, "arm": name, "folder": str(folder), "variant": variant, "label": label(Path(folder) / variant),
            "change": {k: list(v) for k, v in diff.items()}, "precision": sorted({r["precision"] for r in runs}),
            "realizations": [r["realization"] for r in runs], "episodes": runs[0]["episodes"],
            "wall_h": [r["wall_h"] for r in runs], "load_mean": [r["load_mean"] for r in runs],
            "load_max": [r["load_max"] for r in runs],
            "greedy": {m: {"per_realization": v, "mean": float(np.mean(v)), "std": float(np.std(v, ddof=1)) if len(v) > 1 else None}
                       for m, v in greedy.items()},
            "target": dict(zip(t.metrics, t.at_least)), "budget_h": t.budget_h, "met": not short, "short": short,
            "first_reached": {f"{t.metrics[0]} {lv:g}": first_reached(c, t.metrics[0], lv) for lv in t.levels},
            "curve": c.to_dict(orient="list"),
            "greedy_point": {"hours": float(np.mean([r["wall_h"] for r in runs])), "episodes": runs[0]["episodes"],
                             **{m: float(np.mean(v)) for m, v in greedy.items()}}}


def compare(root: Path, kept: dict[str, Path] | None = None, window: int = 1_000, last: int = 1_000) -> list[dict]:
    """Every arm of every domain folder of ``root`` (``ROOT/<domain>/<arm>/``, each arm a results folder of one
    variant) and, per domain of ``kept``, the kept runs (the variant the domain's cpu preset names in that results
    folder); writes nothing.

    >>> compare(Path("/nonexistent"))
    Traceback (most recent call last):
    ...
    FileNotFoundError: /nonexistent is not a folder of domain folders
    """
    root, kept = Path(root), dict(kept or {})
    if not root.is_dir():
        raise FileNotFoundError(f"{root} is not a folder of domain folders")
    if window < 1 or last < 1:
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
