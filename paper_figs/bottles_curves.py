"""Paper figures "Number of bottles grasped (blue) and placed (red)" and "Learning curves comparing
average sum of rewards when distractors are not present (blue) and present (red)" (bottles on coasters).

Panel (a): ``grasped`` (the authors' nGraspedObjects) and ``placed`` (nPlacedObjects) per episode of
the runs without clutter, ylim [0, 2]; panel (b): the return (sum of rewards) per episode without and
with the 3 clutter blocks, ylim [0, 4].  Both as the paper's MATLAB scripts draw them: per episode
the mean and sample std across realizations, then both averaged over 1,000-episode blocks (line at
the block start, band mean +- std).  Only finished realizations are drawn; unfinished ones and
missing configurations are named.  Prints each finished realization's means over its greedy
episodes (``episode >= greedy_from``), as the authors' script prints them.

This module also reads the bottles runs for :mod:`paper_figs.bottles_table`, and any domain's runs with the
columns ``grasped``, ``placed`` and ``return`` for :mod:`paper_figs.sixdof_curves` and :mod:`paper_figs.sixdof_table`.

Run: ``python -m paper_figs.bottles_curves RUNS [--out DIR] [--preset cpu] [--segment 1000]`` where
RUNS holds ``standard-bottles-cpu`` (``hsa train bottles``) and ``standard-bottles-n_clutter3-cpu``
(``hsa train bottles --clutter 3``).  Writes ``bottles_curves.png`` and ``.pdf``.
"""
from __future__ import annotations

import argparse
import json
import re
import sys
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd

from analysis.curves import episode_stats, segment_stats
from analysis.runner import FINISHED

from . import exit_code
from ._tabular import draw, save

CONFIGURATIONS = (("no clutter", "standard-bottles-{preset}"), ("clutter", "standard-bottles-n_clutter3-{preset}"))
"""The two configurations and their variant folders (``hsa train bottles [--clutter 3] --preset ...``)."""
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


def read_episodes(path: Path) -> pd.DataFrame:
    """``episodes.parquet`` of a bottles realization: ``episode`` and :data:`METRICS`, or ``ValueError`` naming it."""
    path = Path(path)
    if not path.exists():
        raise ValueError(f"{path} is missing from a finished realization")
    try:
        frame = pd.read_parquet(path)
    except Exception as e:  # pyarrow's errors differ by cause; all mean an unreadable file
        raise ValueError(f"{path} is not a readable parquet file ({type(e).__name__})") from None
    lacking = [c for c in ("episode", *METRICS) if c not in frame.columns]
    if lacking:
        raise ValueError(f"{path} lacks the column(s) {', '.join(lacking)}; is it a bottles or 6-DoF run?")
    return frame


def _clutter(config: dict, path: Path) -> int | None:
    """Clutter blocks per scene of a run's config (its ``world_settings`` applied to the world's defaults);
    None for a world without clutter blocks (6-DoF pick-place)."""
    from hsa_full.agents.config import TrainConfig
    try:
        world = TrainConfig.from_dict(config).world_config()
        return int(world.n_clutter) if hasattr(world, "n_clutter") else None
    except (TypeError, ValueError, AttributeError, KeyError) as e:
        raise ValueError(f"{path}: config is not a bottles run's ({str(e).splitlines()[0] if str(e) else type(e).__name__})") from None


def realization(d: Path) -> tuple[dict, pd.DataFrame | None]:
    """What one realization folder holds: a JSON-able record and, when finished, its episodes."""
    d = Path(d)
    rec: dict = {"run": d.name, "realization": int(d.name[1:]), "finished": (d / FINISHED).exists(),
                 "episodes_done": 0, "n_episodes": None, "greedy_from": None, "n_clutter": None,
                 "wall_s": None, "load_1min": None, "device": None, "torch_threads": None, "fit_threads": None,
                 "timers_s": {}, "fractions": {}, "greedy": None}
    config = None
    if (d / "task.json").exists():
        config = read_json(d / "task.json")["config"]
        where = d / "task.json"
    elif rec["finished"]:
        config = read_json(d / FINISHED)["config"]["train"]
        where = d / FINISHED
    if config is not None:
        rec.update(n_episodes=int(config["n_episodes"]), greedy_from=int(config["greedy_from"]),
                   n_clutter=_clutter(config, where))
    if (d / "summary.json").exists():
        s = read_json(d / "summary.json")
        t = {k: float(v) for k, v in s.get("timers_s", {}).items()}
        wall = t.get("wall", s.get("wall_s"))
        load = s.get("load_average_1min") or []
        rec.update(episodes_done=int(s.get("episodes_done", 0)), wall_s=s.get("wall_s"), device=s.get("device"),
                   torch_threads=s.get("torch_threads"), fit_threads=s.get("fit_threads"), timers_s=t,
                   load_1min=[float(min(load)), float(max(load)), float(np.mean(load))] if load else None)
        if wall:
            fr = {k: t.get(k, 0.0) / wall for k in TIMERS}
            fr["other"] = 1.0 - sum(fr.values())
            rec["fractions"] = fr
    if not rec["finished"]:
        return rec, None
    if config is None:
        raise ValueError(f"{d} is finished but holds no task.json")
    ep = read_episodes(d / "episodes.parquet")
    rec["episodes_done"] = len(ep)
    g = ep[ep["episode"] >= rec["greedy_from"]]
    rec["greedy"] = {"episodes": len(g), "first": rec["greedy_from"],
                     **{m: float(g[m].astype(np.float64).mean()) if len(g) else None for m in METRICS}}
    return rec, ep


def configuration(runs: Path, name: str, variant: str) -> dict:
    """Every realization of ``variant`` in ``runs``: ``runs`` (records), ``episodes`` (frames of the
    finished ones, by run), ``missing`` (why nothing can be drawn, or None)."""
    d = Path(runs) / variant
    out = {"configuration": name, "variant": variant, "runs": [], "episodes": {}, "missing": None}
    if not d.is_dir():
        out["missing"] = f"no realizations of {variant} in {runs}"
        return out
    for r in sorted(p for p in d.iterdir() if p.is_dir() and _RUN.match(p.name)):
        rec, ep = realization(r)
        out["runs"].append(rec)
        if ep is not None:
            out["episodes"][rec["run"]] = ep
    if not out["episodes"]:
        out["missing"] = f"no finished realization of {variant} in {runs}" + (
            f" ({unfinished(out)})" if out["runs"] else "")
    return out


def configurations(runs: Path, preset: str) -> list[dict]:
    return [configuration(runs, name, v.format(preset=preset)) for name, v in CONFIGURATIONS]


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


def greedy_lines(cfg: dict) -> list[str]:
    """The printed greedy-phase means of a configuration's finished realizations and their mean +- std."""
    lines = []
    for r in finished(cfg):
        g = r["greedy"]
        if not g["episodes"]:
            lines.append(f"    {r['run']}: no greedy episodes (greedy_from {r['greedy_from']:,} >= {r['episodes_done']:,} episodes)")
            continue
        lines.append(f"    {r['run']}: greedy episodes {g['first']:,}-{r['episodes_done'] - 1:,} ({g['episodes']:,}): "
                     + ", ".join(f"{m} {g[m]:.3f}" for m in METRICS))
    stats = {m: across([r["greedy"][m] for r in finished(cfg)]) for m in METRICS}
    if stats["placed"]["n"] > 1:
        lines.append(f"    mean +- std over {stats['placed']['n']} realizations: "
                     + ", ".join(f"{m} {stats[m]['mean']:.3f} +- {stats[m]['std']:.3f}" for m in METRICS))
    return lines


def _panel(ax, cfgs: list[tuple[dict, str, str, str]], segment: int, ylabel: str, ylim, title: str) -> list[str]:
    """Draw ``(configuration, column, label, color)`` curves on ``ax``; return the printed lines of what is not drawn."""
    notes, greedy, end = [], set(), 0
    for cfg, column, label, color in cfgs:
        why = cfg["missing"]
        if why is None:
            w = wide(cfg, column)
            if len(w) < segment:
                why = f"runs of {len(w):,} episodes are shorter than one segment of {segment:,}"
        if why is not None:
            notes.append(f"{cfg['configuration']} {column}: not drawn: {why}")
            continue
        draw(ax, segment_stats(episode_stats(w), segment), f"{label}: {w.shape[1]} finished realization(s)", color)
        greedy |= {r["greedy_from"] for r in finished(cfg)}
        end = max(end, len(w))
    for i, g in enumerate(sorted(greedy)):
        ax.axvline(g, color="0.4", ls=":", lw=1, label=None if i else "greedy from here")
    ax.set(xlabel="episode", ylabel=ylabel, ylim=ylim, xlim=(0, end or 1))
    ax.set_title(title, fontsize=8)
    if end:
        ax.legend(loc="upper left", fontsize=7)
    if notes:
        ax.text(0.5, 0.5, "\n".join(textwrap.fill(n, 48) for n in notes), transform=ax.transAxes, ha="center",
                va="center", fontsize=7)
    return notes


def make(runs: Path, out: Path, preset: str = "cpu", segment: int = 1000) -> dict:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if segment < 1:
        raise ValueError(f"--segment must be >= 1, got {segment}")
    plain, clutter = configurations(runs, preset)
    if plain["missing"] and clutter["missing"]:
        raise FileNotFoundError(f"no finished realization of {plain['variant']} or {clutter['variant']} in {runs}")
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 3.8))
    notes = _panel(a, [(plain, "grasped", "grasped", "tab:blue"), (plain, "placed", "placed", "tab:red")], segment,
                   "bottles per episode", (0, 2), f"(a) bottles grasped (blue) and placed (red), no clutter\n"
                   f"{plain['variant']}: {status(plain)}")
    notes += _panel(b, [(plain, "return", "no clutter", "tab:blue"), (clutter, "return", "clutter", "tab:red")], segment,
                    "return (sum of rewards)", (0, 4), "(b) sum of rewards without (blue) and with (red) distractors\n"
                    f"no clutter: {status(plain)}\nclutter: {status(clutter)}")
    files = save(fig, out, "bottles_curves")
    plt.close(fig)
    lines = [f"bottles on coasters, mean +- std across finished realizations, {segment:,}-episode blocks"]
    for cfg in (plain, clutter):
        lines.append(f"  {cfg['configuration']} ({cfg['variant']}): {status(cfg) if cfg['runs'] else cfg['missing']}")
        lines += greedy_lines(cfg)
    lines += [f"  {n}" for n in notes]
    print("\n".join(lines))
    return {"configurations": [{k: v for k, v in c.items() if k != "episodes"} for c in (plain, clutter)],
            "segment": segment, "files": files}


def cli(make, module: str, doc: str, argv: list[str] | None, segment: bool = True, cross: bool = False) -> int:
    """``RUNS [--out DIR] [--preset cpu] [--segment 1000] [--cross FILE]``; bad input -> one line, exit 2."""
    p = argparse.ArgumentParser(prog=f"python -m {module}", description=doc.split("\n\n")[0])
    p.add_argument("runs", type=Path, help="results folder of hsa train (bottles or sixdof)")
    p.add_argument("--out", type=Path, default=None, help="where to write the files (default: RUNS)")
    p.add_argument("--preset", default="cpu", help="protocol preset of the runs (default cpu)")
    if segment:
        p.add_argument("--segment", type=int, default=1000, help="episodes per curve segment (default 1000)")
    if cross:
        p.add_argument("--cross", type=Path, default=None, help="cross-test records (JSON list), optional")
    a = p.parse_args(argv)
    extra = {k: getattr(a, k) for k in ("segment", "cross") if hasattr(a, k)}
    return exit_code(p.prog, lambda: make(a.runs, a.out or a.runs, a.preset, **extra))


def main(argv: list[str] | None = None) -> int:
    return cli(make, "paper_figs.bottles_curves", __doc__, argv)


if __name__ == "__main__":
    sys.exit(main())
