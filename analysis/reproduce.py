"""``hsa reproduce``: regenerate the paper's counts, verdicts, action counts and curves into a folder.

``--quick`` finishes in minutes on a 2-core machine; ``--paper`` runs the published protocols.
Every file is written atomically; ``manifest.json`` records the preset, its full config, the
seed, the versions and how long each step took.  Steps that run realizations resume where an
interrupted run stopped.
"""
from __future__ import annotations

import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

from hsa_theory.sensors import ENCODINGS, SENSORS as _STANDARD

from .results import markdown_table, prepare_results_dir, versions, write_json, write_text

SENSORS = _STANDARD + ENCODINGS
"""Every abstraction the verdicts cover: the standard sensors, then the two encodings."""


@dataclass(frozen=True)
class Preset:
    """What ``hsa reproduce`` runs."""

    name: str
    """``quick`` or ``paper``."""
    count_sizes: tuple = ((2, 1), (2, 2), (4, 1), (4, 2), (8, 1), (8, 3), (16, 3))
    """``(m, n)`` grids of the counts table."""
    verdict_sizes: tuple = ((2, 2), (4, 2), (16, 3))
    """``(m, n)`` grids on which every abstraction is verified."""
    seed: int = 0
    """Root seed of every stochastic step."""
    extra: dict = field(default_factory=dict)


PRESETS = {
    "quick": Preset("quick"),
    "paper": Preset("paper", verdict_sizes=((2, 1), (2, 2), (2, 3), (4, 1), (4, 2), (8, 1), (8, 3), (16, 3))),
}


def _log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _counts_step(p: Preset, out: Path, jobs: int) -> dict:
    from hsa_theory.counts import counts
    rows = [counts(m, n) for m, n in p.count_sizes]
    write_json(out / "counts.json", rows)
    cols = ["m", "n", "paper_ground_states", "reachable_ground_states", "paper_ground_state_actions",
            "paper_abstract_bound", "paper_abstract_state_actions", "reachable_observations_full",
            "reachable_observations_reduced"]
    write_text(out / "counts.csv", "\n".join([",".join(cols)] + [",".join(str(r[c]) for c in cols) for r in rows]) + "\n")
    sci = "{:.3e}".format
    table = markdown_table(rows, cols, {c: sci for c in cols[2:7]})
    notes = "\n".join(f"- {s}" for s in rows[-1]["notes"])
    write_text(out / "counts.md", f"# State and action counts\n\n{table}\n\n{notes}\n")
    return {"files": ["counts.json", "counts.csv", "counts.md"]}


def _verdicts_step(p: Preset, out: Path, jobs: int) -> dict:
    from hsa_theory.grid import Grid
    from hsa_theory.verify import choose_method, decision_records, format_verdict, verify
    results, text = [], []
    for m, n in p.verdict_sizes:
        grid = Grid(m, n)
        method = choose_method(grid, "auto")
        t0 = time.perf_counter()
        rec = decision_records(grid, method)
        _log(f"  m={m} n={n}: records by {method} in {time.perf_counter() - t0:.1f} s")
        for s in SENSORS:
            v = verify(m, n, s, method=method, records=rec)
            results.append(v)
            text.append(format_verdict(v))
    write_json(out / "verdicts.json", results)
    mark = {True: "yes", False: "no"}
    cols = ["m", "n", "method", "sensor", "Q*-irrelevant", "a*-irrelevant", "pi*-irrelevant"]
    table = [{**{c: v[c] for c in cols[:4]},
              **{name: f"{mark[v[k]['pairwise']]} / {mark[v[k]['class']]}" for name, k in
                 zip(cols[4:], ("q_star_irrelevant", "a_star_irrelevant", "pi_star_irrelevant"))}} for v in results]
    lines = ["# Abstraction verdicts (exact)", "", "Each cell: pairwise / class reading.", "",
             markdown_table(table, cols)]
    lines += ["", "## Details and smallest counterexamples", "", "```", "\n\n".join(text), "```", ""]
    write_text(out / "verdicts.md", "\n".join(lines))
    return {"files": ["verdicts.json", "verdicts.md"]}


def _design_step(p: Preset, out: Path, jobs: int) -> dict:
    from hsa_full.core.design import format_design, paper_examples
    ex = paper_examples()
    write_json(out / "design.json", ex)
    write_text(out / "design.md", "# HSA action counts\n\n```\n" + "\n\n".join(format_design(r) for r in ex) + "\n```\n")
    return {"files": ["design.json", "design.md"]}


def _world_step(p: Preset, out: Path, jobs: int) -> dict:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .results import write_figure
    from hsa_full.upright.draw import levels_figure
    fig, info = levels_figure("L123", seed=8)
    write_figure(fig, out / "upright_sense_images.png")
    plt.close(fig)
    return {"files": ["upright_sense_images.png"], "expert_rewards": info["rewards"]}


def reproduce_tabular(out_dir: Path, preset: str, jobs: int) -> dict:
    """Run the tabular protocol ``preset`` (``quick`` or ``paper``) into ``out_dir / "tabular"``
    (resuming what is there) and draw both tabular figures into ``out_dir``.

    Returns what the figures plot, ``files`` (relative to ``out_dir``) and the seconds taken.

    >>> from analysis.tabular import PROTOCOLS
    >>> PROTOCOLS["quick"].realizations, [c.episodes for c in PROTOCOLS["quick"].configs]
    (8, [200000, 200000, 1000, 1000])
    """
    from .runner import run_tasks
    from .tabular_figures import faulty, variants
    from .tabular import PROTOCOLS, tabular_tasks
    if preset not in PROTOCOLS:
        raise ValueError(f"unknown preset {preset!r}; choose {', '.join(PROTOCOLS)}")
    p = PROTOCOLS[preset]
    out_dir = Path(out_dir)
    runs = out_dir / "tabular"
    t0 = time.perf_counter()
    report = run_tasks(tabular_tasks(list(p.configs), range(p.realizations)), runs, jobs=jobs, resume=True,
                       seed=p.seed)
    figures = {"faulty": faulty(runs, out_dir), "variants": variants(runs, out_dir)}
    files = [f for fig in figures.values() for f in fig["files"]] + ["tabular/"]
    return {"preset": preset, "realizations": p.realizations, "configs": [c.to_dict() for c in p.configs],
            "seed": p.seed, "runs": report, "figures": figures, "files": files,
            "seconds": round(time.perf_counter() - t0, 2)}


STEPS = {"counts": _counts_step, "verdicts": _verdicts_step, "design": _design_step, "world": _world_step,
         "tabular": lambda p, out, jobs: reproduce_tabular(out, p.name, jobs)}


def reproduce(out: Path, preset: str = "quick", jobs: int = 2) -> dict:
    """Run every step of ``preset`` into ``out``; returns the manifest (also written to ``out``)."""
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r}; choose {', '.join(PRESETS)}")
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    p = PRESETS[preset]
    out = prepare_results_dir(Path(out))
    manifest = {"preset": asdict(p), "seed": p.seed, "jobs": jobs, "versions": versions(), "steps": {}}
    for name, step in STEPS.items():
        _log(f"[{name}]")
        t0 = time.perf_counter()
        info = step(p, out, jobs)
        info["seconds"] = round(time.perf_counter() - t0, 2)
        manifest["steps"][name] = info
        write_json(out / "manifest.json", manifest)
        _log(f"[{name}] done in {info['seconds']} s")
    return manifest
