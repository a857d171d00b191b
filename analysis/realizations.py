"""Reading the runner's realization folders of any domain, realization by realization.

Bottles and 6-DoF runs (``RUNS/<variant>/r0000/``) whose ``episodes.parquet`` holds the columns ``grasped``,
``placed`` and ``return``: what each realization holds (:func:`realization`), a configuration's realizations
(:func:`configuration`), finished or not (:func:`status`); and for any domain a realization's protocol
(:func:`run_config`), the return over the first episodes (:func:`first_returns`), the wall-clock hours at the end of
each episode (:func:`wall_hours`), and the protocol difference of a trial run from a kept one (:func:`change`).

There is one reader of result folders: every figure script, study and the report reads finished realizations
through :func:`analysis.curves.pooled` (one protocol per folder, each file checked against the marker) and the
checked readers built on it here (:func:`summary`, :func:`train_config`, :func:`table`, :func:`realization`), so a
folder mixing configs, or a damaged record, is refused with one line naming it instead of pooled.
"""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd

from .curves import check_units, finished_realizations, load_episodes, pooled, read_checked, read_table
from . import results
from .runner import FINISHED, check_files, read_record


CONFIGURATIONS = (("no clutter", ()), ("clutter", ("n_clutter=3",)))
"""The two bottles configurations and the world settings each adds to its preset's (``hsa train bottles [--clutter 3]``)."""


def variant_folders(preset: str) -> list[tuple[str, str]]:
    """``(configuration, variant folder)`` of :data:`CONFIGURATIONS` as ``hsa train bottles [--clutter 3] --preset
    PRESET`` names them (the tiny preset's own world settings included); an unknown preset is a ``ValueError``.

    >>> variant_folders("tiny")
    [('no clutter', 'standard-bottles-set_size8-tiny'), ('clutter', 'standard-bottles-set_size8-n_clutter3-tiny')]
    """
    import dataclasses

    from hsa_full.agents.config import preset as train_preset

    from .upright import variant_name
    cfg = train_preset(preset, domain="bottles", variant="standard")
    return [(name, variant_name(dataclasses.replace(cfg, world_settings=cfg.world_settings + extra), preset))
            for name, extra in CONFIGURATIONS]


METRICS = ("grasped", "placed", "return")


TIMERS = ("act", "sense", "world", "replay", "train", "checkpoint")
"""Activities of ``summary.json``'s ``timers_s`` (seconds); their fractions of the wall time, plus ``other``."""


_RUN = re.compile(r"^r\d{4}$")


def read_json(path: Path):
    """A JSON file, or ``ValueError`` naming it (one line)."""
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise ValueError(f"{path} is not JSON ({e.msg} at line {e.lineno})") from None
    except UnicodeDecodeError:
        raise ValueError(f"{path} is not JSON (not text)") from None


def _clutter(config: dict, path: Path) -> int | None:
    """Clutter blocks per scene of a run's config (its ``world_settings`` applied to the world's defaults);
    None for a world without clutter blocks (6-DoF pick-place)."""
    from hsa_full.agents.config import TrainConfig
    try:
        world = TrainConfig.from_dict(config).world_config()
        return int(world.n_clutter) if hasattr(world, "n_clutter") else None
    except (TypeError, ValueError, AttributeError, KeyError) as e:
        raise ValueError(f"{path}: config is not a bottles run's ({str(e).splitlines()[0] if str(e) else type(e).__name__})") from None


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _summary(data: bytes, path: Path) -> dict:
    """A ``summary.json`` (its bytes), checked for the types this module reads; ``ValueError`` naming it."""
    try:
        s = json.loads(data)
    except (json.JSONDecodeError, UnicodeDecodeError):
        raise ValueError(f"{path} is not JSON (damaged)") from None
    bad = None
    if not isinstance(s, dict):
        bad = "not a JSON object"
    elif not isinstance(s.get("timers_s", {}), dict) or not all(_number(v) for v in s.get("timers_s", {}).values()):
        bad = "timers_s is not seconds by activity"
    elif not all(s.get(k) is None or _number(s[k]) for k in ("wall_s", "episodes_done")):
        bad = "wall_s or episodes_done is not a number"
    elif not isinstance(s.get("load_average_1min") or [], list) or not all(_number(v) for v in s.get("load_average_1min") or []):
        bad = "load_average_1min is not a list of numbers"
    if bad:
        raise ValueError(f"{path} is damaged ({bad})")
    return s


def _train_config(config, path: Path) -> dict:
    if not (isinstance(config, dict) and all(isinstance(config.get(k), int) and not isinstance(config.get(k), bool)
                                             for k in ("n_episodes", "greedy_from"))):
        raise ValueError(f"{path} is damaged (its config lacks n_episodes or greedy_from)")
    return config


def summary(d: Path, rec: dict | None = None) -> dict:
    """The ``summary.json`` of the finished realization ``d`` (marker ``rec``, read when None), checked against the
    marker and for the types the readers use."""
    rec = read_record(d) if rec is None else rec
    return _summary(read_checked(d, rec, "summary.json"), Path(d) / "summary.json")


def train_config(d: Path, rec: dict | None = None) -> dict:
    """The training config a finished CNN realization ``d`` was run with (its marker's, which the readers pool by),
    checked for ``n_episodes`` and ``greedy_from``."""
    rec = read_record(d) if rec is None else rec
    return _train_config(rec["config"].get("train") if isinstance(rec["config"], dict) else None, Path(d) / FINISHED)


def realization(d: Path, rec: dict | None = None) -> tuple[dict, pd.DataFrame | None]:
    """What one realization folder holds: a JSON-able record and, when finished, its episodes.  A finished one is
    read through its marker ``rec`` (read here when None): every file read must hold what the marker records
    (:func:`analysis.curves.read_checked`) and its episodes the number its task asks for; anything else is a
    ``ValueError`` naming the file."""
    d = Path(d)
    if rec is None and (d / FINISHED).exists():
        rec = read_record(d)
    out: dict = {"run": d.name, "realization": int(d.name[1:]), "finished": rec is not None,
                 "episodes_done": 0, "n_episodes": None, "greedy_from": None, "n_clutter": None,
                 "wall_s": None, "load_1min": None, "device": None, "torch_threads": None, "fit_threads": None,
                 "timers_s": {}, "fractions": {}, "greedy": None}
    if rec is not None:
        where, config = d / FINISHED, train_config(d, rec)
        check_files(d, rec, ["task.json"])   # where the marker records it
        s = summary(d, rec) if (d / "summary.json").exists() or "summary.json" in (rec.get("files") or {}) else None
    else:
        config, where, s = None, d / "task.json", None
        if (d / "task.json").exists():
            config = _train_config(results.read_json(d / "task.json", ("config",))["config"], where)
        if (d / "summary.json").exists():
            s = _summary((d / "summary.json").read_bytes(), d / "summary.json")
    if config is not None:
        out.update(n_episodes=config["n_episodes"], greedy_from=config["greedy_from"], n_clutter=_clutter(config, where))
    if s is not None:
        t = {k: float(v) for k, v in s.get("timers_s", {}).items()}
        wall = t.get("wall", s.get("wall_s"))
        load = s.get("load_average_1min") or []
        out.update(episodes_done=int(s.get("episodes_done", 0)), wall_s=s.get("wall_s"), device=s.get("device"),
                   torch_threads=s.get("torch_threads"), fit_threads=s.get("fit_threads"), timers_s=t,
                   load_1min=[float(min(load)), float(max(load)), float(np.mean(load))] if load else None)
        if wall:
            fr = {k: t.get(k, 0.0) / wall for k in TIMERS}
            fr["other"] = 1.0 - sum(fr.values())
            out["fractions"] = fr
    if rec is None:
        return out, None
    ep = read_table(d, rec, "episodes.parquet")
    lacking = [c for c in ("episode", *METRICS) if c not in ep.columns]
    if lacking:
        raise ValueError(f"{d / 'episodes.parquet'} lacks the column(s) {', '.join(lacking)}; is it a bottles or 6-DoF run?")
    check_units(d, rec, "episodes.parquet", len(ep))
    out["episodes_done"] = len(ep)
    g = ep[ep["episode"] >= out["greedy_from"]]
    out["greedy"] = {"episodes": len(g), "first": out["greedy_from"],
                     **{m: float(g[m].astype(np.float64).mean()) if len(g) else None for m in METRICS}}
    return out, ep


def wall_hours(d: Path, episodes: pd.DataFrame, wall_s: float | None) -> np.ndarray:
    """The wall-clock hours at the end of each of ``episodes`` (all of the finished realization ``d``'s, with the columns
    ``episode`` and ``seconds``): the play seconds recorded per episode plus the training seconds of the rounds done
    by then (``rounds.parquet``), scaled so that the last episode ends at the recorded wall time ``wall_s`` (the
    scaling spreads checkpoint writing and all else evenly).  Runs on different clocks (load, precision, arms) are
    compared on these hours; a record without seconds or a wall time is a ``ValueError`` naming it."""
    d = Path(d)
    if not wall_s:
        raise ValueError(f"{d} is not a finished realization with a wall time")
    if "seconds" not in episodes.columns:
        raise ValueError(f"{d / 'episodes.parquet'} lacks the column seconds")
    r = table(d, "rounds.parquet", ["episode", "seconds"])
    done = episodes["episode"].to_numpy() + 1                             # episodes done at the end of each
    trained = np.concatenate([[0.0], np.cumsum(r["seconds"].to_numpy())])
    seconds = np.cumsum(episodes["seconds"].to_numpy()) + trained[np.searchsorted(r["episode"].to_numpy(), done, "right")]
    if seconds[-1] <= 0:
        raise ValueError(f"{d}: its records hold no time")
    return seconds * float(wall_s) / seconds[-1] / 3600.0


def table(d: Path, name: str, columns: list[str] | None = None) -> pd.DataFrame:
    """The parquet file ``name`` of the finished realization ``d``, read through its marker
    (:func:`analysis.curves.read_table`); ``FileNotFoundError`` where the realization neither holds nor records it."""
    d = Path(d)
    rec = read_record(d)
    if not (d / name).exists() and name not in (rec.get("files") or {}):
        raise FileNotFoundError(f"{d / name} does not exist")
    return read_table(d, rec, name, columns)


def configuration(runs: Path, name: str, variant: str) -> dict:
    """Every realization of ``variant`` in ``runs``: ``runs`` (records), ``episodes`` (frames of the
    finished ones, by run), ``missing`` (why nothing can be drawn, or None).  The finished ones are those
    :func:`analysis.curves.pooled` pools (one protocol, each its own realization): realizations of another
    config are refused, never pooled."""
    d = Path(runs) / variant
    out = {"configuration": name, "variant": variant, "runs": [], "episodes": {}, "missing": None}
    if not d.is_dir():
        out["missing"] = f"no realizations of {variant} in {runs}"
        return out
    try:
        markers = {p.name: rec for p, rec in pooled(runs, variant)}
    except FileNotFoundError:
        markers = {}
    for r in sorted(p for p in d.iterdir() if p.is_dir() and _RUN.match(p.name)):
        rec, ep = realization(r, markers.get(r.name))   # every finished one is in markers
        out["runs"].append(rec)
        if ep is not None:
            out["episodes"][rec["run"]] = ep
    if not out["episodes"]:
        out["missing"] = f"no finished realization of {variant} in {runs}" + (
            f" ({unfinished(out)})" if out["runs"] else "")
    return out


def configurations(runs: Path, preset: str) -> list[dict]:
    """Both bottles configurations of ``preset`` in ``runs`` (:func:`configuration`)."""
    return [configuration(runs, name, v) for name, v in variant_folders(preset)]


def finished(cfg: dict) -> list[dict]:
    return [r for r in cfg["runs"] if r["finished"]]


def unfinished(cfg: dict) -> str:
    """``r0002 at 1,500 of 60,000 episodes, ...`` or ``""``."""
    return ", ".join(f"{r['run']} at {r['episodes_done']:,}" + (f" of {r['n_episodes']:,}" if r["n_episodes"] else "")
                     + " episodes" for r in cfg["runs"] if not r["finished"])


def status(cfg: dict) -> str:
    """``2 finished (r0000, r0001); unfinished: r0002 at 1,500 of 3,000 episodes``."""
    done = finished(cfg)
    s = f"{len(done)} finished" + (f" ({', '.join(r['run'] for r in done)})" if done else "")
    u = unfinished(cfg)
    return s + (f"; unfinished: {u}" if u else "")


def wide(cfg: dict, column: str) -> pd.DataFrame:
    """One column per finished realization (its index), one row per episode, cut to the shortest."""
    cols = {int(run[1:]): ep[column].to_numpy(np.float64) for run, ep in cfg["episodes"].items()}
    n = min(len(v) for v in cols.values())
    return pd.DataFrame({r: v[:n] for r, v in cols.items()})


def across(values: list[float | None]) -> dict:
    """Mean and sample std (None with fewer than 2) of per-realization numbers."""
    v = np.array([x for x in values if x is not None], dtype=np.float64)
    return {"n": int(v.size), "mean": float(v.mean()) if v.size else None,
            "std": float(v.std(ddof=1)) if v.size > 1 else None}


def plus_minus(s: dict, f: str = ".2f") -> str:
    """``mean ± std`` of :func:`across`, the std left out for one realization.

    >>> plus_minus(across([1.0, 1.2])), plus_minus(across([0.5]), ".3f")
    ('1.10 ± 0.14', '0.500')
    """
    return format(s["mean"], f) + (f" ± {s['std']:{f}}" if s["std"] is not None else "")


def run_config(folder: Path) -> dict:
    """The protocol (``task.json``'s ``config``) of one realization folder."""
    return results.read_json(folder / "task.json", ("config",), recover=f"delete {folder} to run that realization again")["config"]


def first_returns(runs: Path, variant: str, episodes: int, shorter: bool = False) -> tuple:
    """``(wide, config)``: the return per episode and finished realization over the first ``episodes`` episodes
    (``shorter``: or all there are; else fewer is a ValueError), and the protocol of the first realization."""
    done = finished_realizations(runs, variant)
    if not done:
        raise FileNotFoundError(f"{Path(runs) / variant} holds no finished realization")
    wide = load_episodes(runs, variant, column="return")
    episodes = min(episodes, len(wide)) if shorter else episodes
    if len(wide) < episodes:
        raise ValueError(f"{Path(runs) / variant} has {len(wide):,} episodes, fewer than --episodes {episodes:,}")
    return wide.iloc[:episodes], run_config(done[0])


NOT_A_CHANGE = ("n_episodes", "greedy_from", "checkpoint_every")
"""Fields in which a short candidate run may differ from the kept runs without that being its candidate cause."""


def change(cfg: dict, base: dict) -> dict:
    """The protocol fields in which ``cfg`` differs from ``base`` (``{field: (base value, value)}``), the horizon
    aside.  Both are first brought to today's form (:func:`analysis.upright.normalise_config`), so that a field added
    since the kept runs were made counts at its default there.

    >>> change({"steps_per_round": 158, "checkpoint_every": 5, "lr": 1e-4}, {"steps_per_round": 79})
    {'steps_per_round': (79, 158)}
    """
    from analysis.upright import normalise_config
    cfg, base = (normalise_config({"train": c})["train"] for c in (cfg, base))
    return {k: (base.get(k), v) for k, v in cfg.items() if k not in NOT_A_CHANGE and base.get(k) != v}


def change_label(diff: dict) -> str:
    """``lr 0.0001 -> 0.0003, ...`` for a :func:`change`, or ``no change``."""
    return ", ".join(f"{k} {a} -> {b}" for k, (a, b) in diff.items()) or "no change"
