"""The ``hsa`` command line.  Each subcommand has ``--help``; most have ``--json``.

Bad input ends with one line on stderr naming the problem and exit status 2, before anything is
written; so does every failure a user can cause later (a full disk, a damaged results file, a
realization refused inside a worker): :func:`main` turns them into that line in one place.  Ctrl-C
ends with one line and exit status 130.  Set ``HSA_DEBUG=1`` to see the traceback instead.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import sys
import time
from pathlib import Path
from typing import Callable

from analysis.options import add_options, given

COUNT_METHODS = ("auto", "enumerate", "formula", "closed")
"""`hsa counts --method` choices (hsa_theory.counts.METHODS; a test keeps the two equal, importing it here costs numba)."""

TABULAR_OPTIONS = ("variant", "sensor", "learner", "m", "n", "episodes", "alpha", "gamma", "epsilon", "tmax")
"""The ``TabularConfig`` fields ``hsa train tabular`` has options for: all of them (a test keeps it so)."""

MAX_REALIZATIONS = 100_000
"""Most realizations one run may name (``--realizations``); ranges are counted before they are expanded."""


class _Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are a single line, and which reads ``-0.36,0.36`` as a value."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-\.?\d")   # "-0.36,0.36,0.36" is a value, not an option

    def error(self, message: str):  # noqa: D102 - argparse API
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())}\n")


def _emit(result, as_json: bool, text: Callable[[object], str]) -> None:
    from analysis.results import jsonable
    print(json.dumps(result, indent=2, default=jsonable) if as_json else text(result))


# --------------------------------------------------------------------------------- theory commands
def _cmd_counts(a) -> None:
    from hsa_theory.counts import counts, format_counts
    if len(a.m) == len(a.n) == len(a.tmax or [None]) == 1 and not a.out and not a.learn:
        _emit(counts(a.m[0], a.n[0], method=a.method, tmax=(a.tmax or [None])[0]), a.json, format_counts)
        return   # (refuses grids too large for memory before enumerating)
    from analysis import count_sweep
    if a.out:
        from analysis.results import check_results_dir
        check_results_dir(a.out)   # before any work: nothing is written into a folder we would refuse
    t0 = time.perf_counter()
    rows = count_sweep.sweep(a.m, a.n, a.tmax, method=a.method, learn=a.learn, seed=a.seed, progress=not a.json)
    if a.out:
        command = " ".join(["hsa counts", f"--m {','.join(map(str, a.m))}", f"--n {','.join(map(str, a.n))}"]
                           + ([f"--tmax {','.join(map(str, a.tmax))}"] if a.tmax else [])
                           + [f"--method {a.method}"] + ([f"--learn {a.learn} --seed {a.seed}"] if a.learn else [])
                           + [f"--out {a.out}"])
        count_sweep.write(rows, a.out, {"command": command, "m": a.m, "n": a.n, "tmax": a.tmax,
                                        "method": a.method, "learn": a.learn, "seed": a.seed,
                                        "seconds": round(time.perf_counter() - t0, 3)})
    _emit(rows, a.json, count_sweep.summary)


def _cmd_verify(a) -> None:
    from hsa_theory.views import load_abstraction
    mine = [load_abstraction(s) for s in a.abstraction or []]   # a bad FILE.py:NAME is refused before any work
    if len(a.m) > 1 or len(a.n) > 1 or len(a.tmax or []) > 1 or a.out:
        _verify_sweep(a, mine)
        return
    from hsa_theory.grid import Grid
    from hsa_theory.verify import (check_state_view, choose_method, decision_records, format_verdict, verify,
                                   verify_abstraction)
    if not a.sensor and not mine:
        raise ValueError("required: --sensor NAME or --abstraction FILE.py:NAME (repeatable)")
    m, n, tmax = a.m[0], a.n[0], (a.tmax or [None])[0]
    grid = Grid(m, n, tmax, a.gamma)   # a bad gamma is refused here, before any work
    for x in mine:
        if x.state:
            check_state_view(grid, a.method or "auto")   # before any enumeration
    method = choose_method(grid, a.method or "auto")   # refuses grids too large for memory before enumerating
    records = decision_records(grid, method)  # shared by every abstraction asked for
    out = [verify(m, n, s, method=method, records=records, tmax=tmax, gamma=grid.gamma)
           for s in dict.fromkeys(a.sensor or [])]
    out += [verify_abstraction(grid, x, method=method, records=records).to_dict() for x in mine]
    _emit(out[0] if len(out) == 1 else out, a.json,
          lambda r: "\n\n".join(format_verdict(x) for x in (r if isinstance(r, list) else [r])))


def _verify_sweep(a, mine: list) -> None:
    """``hsa verify`` over a sweep of grids: every grid checked (values, memory) and ``--out`` refused before
    any verdict; the table, figure and JSON into ``--out`` when given."""
    from analysis import horizon_sweep
    from hsa_theory.horizon import plan, sweep_horizon
    method = a.method or "symmetry"
    plan(a.m, a.n, a.tmax, method, a.gamma)   # refusals first
    if a.out:
        from analysis.results import check_results_dir
        check_results_dir(a.out)   # before any work: nothing is written into a folder we would refuse
    from analysis.progress import bar
    sensors = a.sensor or ([] if mine else ["full"])
    t0 = time.perf_counter()
    rows = sweep_horizon(a.m, a.n, a.tmax, sensors=sensors, abstractions=mine, method=method, gamma=a.gamma,
                         progress=lambda todo: bar(todo, progress=not a.json, desc="verify", unit="grid"))
    command = " ".join(["hsa verify", f"--m {','.join(map(str, a.m))}", f"--n {','.join(map(str, a.n))}"]
                       + ([f"--tmax {','.join(map(str, a.tmax))}"] if a.tmax else [])
                       + ([f"--gamma {a.gamma}"] if a.gamma != "1" else [])
                       + [f"--sensor {s}" for s in a.sensor or []] + [f"--abstraction {x}" for x in a.abstraction or []]
                       + ([f"--method {a.method}"] if a.method else []) + ([f"--out {a.out}"] if a.out else []))
    if a.out:
        horizon_sweep.write(rows, a.out, {"command": command, "m": a.m, "n": a.n, "tmax": a.tmax,
                                          **({} if a.gamma == "1" else {"gamma": a.gamma}), "sensors": sensors,
                                          "abstractions": a.abstraction or [], "method": method,
                                          "seconds": round(time.perf_counter() - t0, 3)})
    _emit(horizon_sweep.document(rows, command), a.json, lambda d: horizon_sweep.summary(rows))


_DESIGN_DEFAULTS = {"workspace": [0.36, 0.36, 0.36], "precision": [0.005625], "samples": [4], "orientations": [],
                    "largest_object": 0.0}


def _cmd_design(a) -> None:
    from hsa_full.core.design import design, format_design, paper_examples
    given = [k for k in _DESIGN_DEFAULTS if getattr(a, k) is not None]
    if a.paper:
        if given:
            raise ValueError(f"--paper computes the paper's own examples and takes no "
                             f"{', '.join('--' + k.replace('_', '-') for k in given)}; leave out --paper to use them")
        _emit(paper_examples(), a.json, lambda rs: "\n\n".join(format_design(r) for r in rs))
        return
    v = {k: _DESIGN_DEFAULTS[k] if getattr(a, k) is None else getattr(a, k) for k in _DESIGN_DEFAULTS}
    r = design(workspace=v["workspace"], precision=v["precision"], samples=v["samples"],
               orientations=v["orientations"], largest_object=v["largest_object"])
    _emit(r, a.json, format_design)


def _cmd_reproduce(a) -> None:
    from analysis.reproduce import reproduce
    preset = "paper" if a.paper else "quick"
    m = reproduce(a.out, preset=preset, jobs=a.jobs)
    _emit(m, a.json, lambda r: f"results in {a.out}/: " + ", ".join(
        f for s in r["steps"].values() for f in s["files"]))


def _cmd_report(a) -> None:
    from analysis.report.render import write_report
    r = write_report(a.out, claims=a.claims, data=a.data)
    _emit(r, a.json, lambda r: f"wrote {', '.join(r['files'])} into {r['out']}/ in {r['seconds']} s: {r['claims']} claims, "
                               + ", ".join(f"{n} {s}" for s, n in r["counts"].items()))


def _floats(s: str) -> list[float]:
    try:
        v = [float(x) for x in s.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {s!r}") from None
    return v


def _ints(s: str) -> list[int]:
    try:
        v = [int(x) for x in s.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated integers, got {s!r}") from None
    return v


def _nonnegative(s: str) -> int:
    """A root seed or a count: an integer >= 0."""
    try:
        v = int(s)
    except ValueError:
        v = -1
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {s!r}")
    return v


# ------------------------------------------------------------------ training commands (tabular learning)
_INDEX = re.compile(r"[0-9]{1,100}")


def _spans(s: str, example: str, cap: int, what: str) -> list[int]:
    """``"2,4,8"`` or ``"1-4"`` or a mix -> the integers in order, without repeats; counted before
    expanding, at most ``cap``."""
    spans, total = [], 0
    for part in s.split(","):
        lo, dash, hi = part.strip().partition("-")
        if not _INDEX.fullmatch(lo) or (dash and not _INDEX.fullmatch(hi)) or int(hi or lo) < int(lo):
            raise argparse.ArgumentTypeError(f"expected {what} like {example}, got {s!r}")
        a, b = int(lo), int(hi or lo)
        spans.append((a, b))
        total += b - a + 1
    if total > cap:
        raise argparse.ArgumentTypeError(f"{s!r} names {total:,} {what}; at most {cap:,}")
    return list(dict.fromkeys(r for a, b in spans for r in range(a, b + 1)))


def _sweep(what: str, example: str) -> Callable[[str], list[int]]:
    """Parser of a ``--m`` / ``--n`` / ``--tmax`` value: one integer or a sweep (at most 64 values); an error
    shows ``example``, a value valid for that option (``--m`` takes powers of two only, so no range).

    >>> _sweep("grid sides", "2,4,8,16")("2,4,8-8")
    [2, 4, 8]
    """
    return lambda s: _spans(s, example, 64, what)


def _realizations(s: str) -> list[int]:
    """``"0-29"``, ``"4"`` or ``"0,3,7-9"`` -> the realization indices; counted before expanding, at most
    :data:`MAX_REALIZATIONS`.

    >>> _realizations("0-2,5,1")
    [0, 1, 2, 5]
    """
    return _spans(s, "0-29 or 0,3,7-9", MAX_REALIZATIONS, "realizations")


def _cmd_train_tabular(a) -> None:
    from analysis.curves import final_performance, load_episodes
    from analysis.runner import run_tasks
    from analysis.tabular import check_memory, tabular_tasks
    from hsa_theory.learners import TabularConfig
    cfg = TabularConfig(**given(a, TabularConfig))
    check_memory(cfg, 1 if a.scheduler else min(a.jobs, len(a.realizations)))
    report = run_tasks(tabular_tasks([cfg], a.realizations), a.out, jobs=a.jobs, scheduler=a.scheduler,
                       resume=a.resume, seed=a.seed)
    wide = load_episodes(a.out, cfg.name)
    result = {"variant": cfg.name, "config": cfg.to_dict(), "seed": a.seed, "out": str(a.out), **report,
              "final_placed": final_performance(wide, min(1000, max(1, len(wide) // 10)))}
    f = result["final_placed"]
    _emit(result, a.json, lambda r: (
        f"{cfg.name}: {report['ran']} realizations run, {report['skipped']} already finished, in "
        f"{report['seconds']:.1f} s; results in {a.out}/{cfg.name}/\n"
        f"pegs placed over the last {f['episodes']} episodes of {f['realizations']} realizations: "
        f"{f['mean']:.3f} +- {f['std']:.3f} (95% CI {f['ci'][0]:.3f}-{f['ci'][1]:.3f})"))


def _add_train(sub, named: set[str] | None):
    tp = sub.add_parser("train", help="train agents over seeded realizations")
    t = tp.add_subparsers(dest="what", metavar="WHAT", parser_class=_Parser)
    tp.set_defaults(func=lambda a: tp.error(f"name what to train: {', '.join(t.choices)} (hsa train WHAT --help)"))
    _command(t, "tabular", _tabular_options, named, help="tabular Sarsa / Q-learning / MC on tabular pegs on disks")
    return t


def _tabular_options(p) -> None:
    from hsa_theory.learners import TabularConfig   # (imports numba; only for the options' texts)
    add_options(p, TabularConfig, TABULAR_OPTIONS, defaults={"sensor": "reduced for standard", "tmax": "2n, the paper's"})
    p.add_argument("--realizations", type=_realizations, default=[0], help="e.g. 0-29 (default 0)")
    p.add_argument("--seed", type=_nonnegative, default=0, help="root seed, an integer >= 0 (default 0)")
    p.add_argument("--out", type=Path, required=True, help="results folder (new, empty, or one of ours)")
    p.add_argument("--jobs", type=int, default=1, help="local worker processes (default 1)")
    p.add_argument("--scheduler", default=None, help="address of a running Dask scheduler, e.g. tcp://host:8786")
    p.add_argument("--resume", action="store_true", help="keep finished realizations, run the rest")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=_cmd_train_tabular)
# ------------------------------------------------------------------ end of training commands


# ------------------------------------------------------------ continuous world (hsa_full; issue 4)
def _cmd_render(a) -> None:
    from analysis.results import check_results_dir, prepare_results_dir, write_figure
    from hsa_full.core.levels import LEVEL_PRESETS, level_preset
    if a.preset in LEVEL_PRESETS and LEVEL_PRESETS[a.preset].domain == "sixdof":
        raise ValueError("hsa render has no 6-DoF scene picture yet (python -m paper_figs.sixdof_objects draws its "
                         "scenes); hsa levels --preset sixdof describes the levels")
    levels = level_preset(a.preset, **({} if a.image_px is None else {"image_px": a.image_px}))
    if levels.orientations:   # bottles on coasters
        from hsa_full.bottles.config import BottlesConfig as World
        from hsa_full.bottles.draw import levels_figure
    else:
        from hsa_full.upright.config import WorldConfig as World
        from hsa_full.upright.draw import levels_figure
    world = (World.original() if a.original else World()).with_settings(a.set)
    if a.fields:
        from analysis.options import fields_table
        print(f"hsa render --preset {a.preset}{' --original' if a.original else ''}: --set FIELD=VALUE\n"
              f"{fields_table(world)}")
        return
    if a.out.suffix.lower() != ".png":
        raise ValueError(f"picture path must end in .png, got {str(a.out)!r}")
    if a.out.is_dir():
        raise ValueError(f"picture path {a.out} is a folder; name the PNG to write, e.g. {a.out / 'levels.png'}")
    check_results_dir(a.out.parent)
    fig, info = levels_figure(levels, seed=a.seed, world=world)
    prepare_results_dir(a.out.parent)
    info["path"] = str(write_figure(fig, a.out))
    if levels.orientations:
        _emit(info, a.json, lambda r: f"wrote {r['path']}: preset {a.preset}, seed {r['seed']}, expert rewards "
                                      + ", ".join(f"{x['stage']} {x['reward']:+.0f}" for x in r["rows"]))
    else:
        _emit(info, a.json, lambda r: f"wrote {r['path']}: preset {r['preset']}, seed {r['seed']}, "
                                      f"expert rewards grasp {r['rewards'][0]:+.0f}, place {r['rewards'][1]:+.0f}")


def _cmd_levels(a) -> None:
    from hsa_full.core.levels import describe, format_levels, level_preset
    _emit(describe(level_preset(a.preset, **({} if a.image_px is None else {"image_px": a.image_px}))), a.json,
          format_levels)


def _add_full_commands(sub, named: set[str] | None) -> None:
    _command(sub, "render", _render_options, named, help="picture of a scene and what each HSA level sees (PNG)")
    _command(sub, "levels", _levels_options, named, help="an HSA level list: z, d, grids, outputs per decision, reach")


def _presets() -> str:
    from hsa_full.core.levels import presets_help
    return f"HSA level list (default L123): {presets_help()}"


def _render_options(r) -> None:
    r.add_argument("--preset", default="L123", help=_presets())
    r.add_argument("--seed", type=int, default=8, help="scene seed (default 8)")
    r.add_argument("--image-px", type=int, default=None, help="pixels per image side (default: the preset's, 64, 48 or 60)")
    r.add_argument("--original", action="store_true", help="the authors' geometry (square footprints, ...)")
    r.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="change a field of the scene's world config, e.g. peg_height=0.05,0.08 (repeatable; "
                        "--fields lists them)")
    r.add_argument("--fields", action="store_true",
                   help="list every world field with its value (after --original and --set) and what it means; "
                        "draw nothing")
    r.add_argument("--out", type=Path, default=Path("results/levels.png"),
                   help="PNG to write (default results/levels.png; its folder becomes a results folder)")
    r.add_argument("--json", action="store_true", help="machine-readable output")
    r.set_defaults(func=_cmd_render)


def _levels_options(v) -> None:
    v.add_argument("--preset", default="L123", help=_presets())
    v.add_argument("--image-px", type=int, default=None, help="pixels per image side (default: the preset's, 64, 48 or 60)")
    v.add_argument("--json", action="store_true", help="machine-readable output")
    v.set_defaults(func=_cmd_levels)
# ----------------------------------------------------------------------- end of hsa_full section


# ------------------------------------------------ CNN agents on upright pegs (hsa_full.agents; issue 5)
def _train_config(a):
    """The TrainConfig of ``hsa train upright|bottles`` arguments (ValueError on anything bad)."""
    import dataclasses

    from hsa_full.agents.config import preset
    from hsa_full.core.settings import apply_settings
    # world.FIELD=VALUE addresses the domain's world config (a value may hold commas: ranges lo,hi)
    world = [item.split(".", 1)[1] for item in a.set if item.partition("=")[0].strip().startswith("world.")]
    rest = [item for item in a.set if not item.partition("=")[0].strip().startswith("world.")]
    domain = a.domain
    for name in ("n_clutter", "task", "families"):
        value = getattr(a, name, None)
        if value is not None:
            world.append(f"{name}={','.join(value) if isinstance(value, tuple) else value}")
    changes = {k: v for k, v in (("levels", a.levels), ("grid", a.grid)) if v is not None}
    cfg = preset(a.preset, domain=domain, variant=a.variant or "standard", **changes)
    # the --set fields, typed by TrainConfig's (the world's parser; options of their own stay fixed)
    cfg = apply_settings(cfg, rest, what="--set", fixed=("domain", "variant", "levels", "grid", "world_settings"),
                         hint="or world.FIELD")
    if world:   # after the preset's own world settings (tiny: a small object set)
        cfg = dataclasses.replace(cfg, world_settings=cfg.world_settings + tuple(world))
    return cfg


def _cmd_train_upright(a) -> None:
    from analysis.upright import collect, tasks
    from hsa_full.agents.nets import resolve_device
    cfg = _train_config(a)
    if a.fields:
        from analysis.options import fields_table
        print(f"hsa train {a.domain} --preset {a.preset}: --set FIELD=VALUE\n{fields_table(cfg)}\n"
              f"{fields_table(cfg.world_config(), prefix='world.')}")
        return
    if a.out is None:
        raise ValueError("--out is required: the results folder (new, empty, or one of ours)")
    if a.threads < 0 or a.jobs < 1:
        raise ValueError(f"--threads must be >= 0 and --jobs >= 1, got {a.threads} and {a.jobs}")
    from analysis.upright import check_config
    from hsa_full.agents.agent import resolve_precision
    device = resolve_device(a.device).type
    cfg = resolve_precision(cfg, device)   # precision=auto: what it means on this device, before any check or write
    check_config(cfg, 1 if a.scheduler else min(a.jobs, len(a.realizations)))   # memory and world, before any write
    todo = tasks(cfg, a.preset, a.realizations, device=device, threads=a.threads)
    from analysis.runner import plan, run_tasks
    if a.dry_run:   # every check of a real run, the results folder's included; nothing written
        to_run = [t.realization for t in plan(todo, a.out, resume=a.resume, seed=a.seed)]
        sym = {}
        if cfg.symmetry != "none":   # which networks the group acts on, and why the others are left as they are
            from hsa_full.agents.symmetry import plan
            sym["symmetry"] = plan(cfg.domain, cfg.symmetry, cfg.hsa_levels(), cfg.variant).summary()
        if cfg.place_symmetry != "none":
            from hsa_full.agents.symmetry import place_plan
            sym["place_symmetry"] = place_plan(cfg.domain, cfg.place_symmetry, cfg.hsa_levels(), cfg.variant).summary()
        _emit({"variant": todo[0].variant, "config": cfg.to_dict(), "device": device,
               "realizations": [t.realization for t in todo], "to_run": to_run, **sym}, a.json,
              lambda r: f"{r['variant']}: realizations {r['realizations']} on {r['device']} ({len(r['to_run'])} to "
                        f"run), config {r['config']}" + "".join(f"\n{r[k]}" for k in ("symmetry", "place_symmetry")
                                                                if k in r))
        return
    report = run_tasks(todo, a.out, jobs=a.jobs, scheduler=a.scheduler, resume=a.resume, seed=a.seed,
                       progress=not a.json)
    _emit({"variant": todo[0].variant, "out": str(a.out), **report, "runs": collect(a.out, todo)}, a.json,
          _format_train)


def _format_train(r: dict) -> str:
    lines = [f"{r['variant']}: {r['ran']} realization(s) run, {r['skipped']} already finished, in "
             f"{r['seconds']:.0f} s; results in {r['out']}/{r['variant']}/"]
    for x in r["runs"]:
        lines.append(f"  {Path(x['folder']).name}: return {x['final_return_mean']:.3f} +- {x['final_return_std']:.3f} "
                     f"over the last {x['final_episodes']} episodes, wall {x['wall_s'] / 3600:.2f} h")
    return "\n".join(lines)


def _add_train_upright(train, named: set[str] | None) -> None:
    _command(train, "upright", _upright_options, named,
             help="CNN HSA agents on upright pegs on disks (standard, lookahead, deictic)")
    _command(train, "bottles", _bottles_options, named,
             help="CNN HSA agents on bottles on coasters (standard HSA, 4 levels)")
    _command(train, "sixdof", _sixdof_options, named,
             help="CNN HSA agents on 6-DoF pick-place (standard HSA, 6 levels; no run yet)")


def _upright_options(u) -> None:
    from hsa_full.agents.config import VARIANTS, TrainConfig
    from hsa_full.core.levels import presets_help, presets_of
    u.add_argument("--preset", default="cpu",
                   help="protocol: paper (published, for a GPU), cpu (budgeted, default) or tiny (tests)")
    add_options(u, TrainConfig, ["variant", "levels", "grid"], choices={"variant": VARIANTS, "levels": presets_of("upright")},
                extra={"levels": f"Here: {presets_help('upright')}."},
                defaults={"variant": "standard", "levels": "the variant's: L123, lookahead or deictic",
                          "grid": "the preset's"})
    _add_run_options(u)
    u.set_defaults(func=_cmd_train_upright, domain="upright")


def _bottles_options(b) -> None:
    from hsa_full.agents.config import TrainConfig
    from hsa_full.bottles.config import BottlesConfig
    from hsa_full.core.levels import presets_help, presets_of
    b.add_argument("--preset", default="cpu",
                   help="protocol: paper (the authors', for a GPU), cpu (budgeted, default) or tiny (tests)")
    add_options(b, TrainConfig, ["levels"], choices={"levels": presets_of("bottles")},
                extra={"levels": f"Here: {presets_help('bottles')}."}, defaults={"levels": "bottles"})
    add_options(b, BottlesConfig, ["n_clutter", "families"], flags={"n_clutter": "--clutter"},
                extra={"n_clutter": "The paper's clutter variant: 3."})
    b.set_defaults(grid=None, variant="standard")
    _add_run_options(b)
    b.set_defaults(func=_cmd_train_upright, domain="bottles")


def _sixdof_options(x) -> None:
    from hsa_full.agents.config import TrainConfig
    from hsa_full.core.levels import presets_help, presets_of
    from hsa_full.sixdof.config import SixdofConfig
    x.add_argument("--preset", default="cpu",
                   help="protocol: paper (the earlier system's, for a GPU), cpu (a first budget, default) or tiny (tests)")
    add_options(x, TrainConfig, ["levels"], choices={"levels": presets_of("sixdof")},
                extra={"levels": f"Here: {presets_help('sixdof')}."}, defaults={"levels": "sixdof"})
    add_options(x, SixdofConfig, ["task", "families"], defaults={"families": "the task's training families"})
    x.set_defaults(grid=None, variant="standard")
    _add_run_options(x)
    x.set_defaults(func=_cmd_train_upright, domain="sixdof")


def _add_run_options(u) -> None:
    u.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="change a protocol field, e.g. n_episodes=20000, or a world field, e.g. world.tmax=6 "
                        "(repeatable; --fields lists them all)")
    u.add_argument("--fields", action="store_true",
                   help="list every protocol and world field with its value under --preset and what it means; train nothing")
    u.add_argument("--realizations", type=_realizations, default=[0], help="e.g. 0-2 (default 0)")
    u.add_argument("--seed", type=_nonnegative, default=0, help="root seed, an integer >= 0 (default 0)")
    u.add_argument("--out", type=Path, default=None, help="results folder (new, empty, or one of ours); required")
    u.add_argument("--resume", action="store_true", help="keep finished realizations, continue the rest from checkpoints")
    u.add_argument("--jobs", type=int, default=1, help="local worker processes (default 1)")
    u.add_argument("--scheduler", default=None, help="address of a running Dask scheduler, e.g. tcp://host:8786")
    u.add_argument("--device", default="auto", help="auto (CUDA when present), cpu or cuda (default auto)")
    u.add_argument("--threads", type=int, default=1, help="threads per realization: a training round fits this many networks at once, one "
                   "thread each, with the same numbers for every count (so --resume may change it); 0 = one network at "
                   "a time on torch's default threads, other numbers (default 1)")
    u.add_argument("--dry-run", action="store_true", help="check the config and print it; train nothing")
    u.add_argument("--json", action="store_true", help="machine-readable output")
# ------------------------------------------------------------------------ end of hsa_full.agents section


def _counts_options(c) -> None:
    c.add_argument("--m", type=_sweep("grid sides", "2,4,8,16"), default=[16],
                   help="grid side, a power of two, or a sweep like 2,4,8,16 (default 16)")
    c.add_argument("--n", type=_sweep("peg counts", "1,2,3 or 1-4"), default=[3],
                   help="number of pegs and of disks, or a sweep like 1-4 (default 3)")
    c.add_argument("--tmax", type=_sweep("tmax values", "2,4,6 or 2-8"), default=None,
                   help="overt stages per episode, or a sweep like 2-8 (default 2n for each grid)")
    c.add_argument("--method", choices=list(COUNT_METHODS), default="auto",
                   help="closed forms always; formula adds orbit counting, enumerate explicit enumeration, "
                        "auto both where cheap (default); closed alone answers any grid")
    c.add_argument("--learn", type=_nonnegative, default=0,
                   help="also train a standard-HSA Sarsa learner (reduced sensor) for this many episodes per "
                        "grid with tmax = 2n and report the table entries it holds (default 0: no learner)")
    c.add_argument("--seed", type=_nonnegative, default=0, help="the learner's seed (default 0)")
    c.add_argument("--out", type=Path, default=None,
                   help="write counts.csv, counts.md, counts.png and config.json into this folder")
    c.add_argument("--json", action="store_true", help="machine-readable output")
    c.set_defaults(func=_cmd_counts)


def _verify_options(v) -> None:
    from hsa_theory.sensors import ENCODINGS, SENSORS   # (imports numba)
    v.add_argument("--m", type=_sweep("grid sides", "2,4,8,16"), default=[4],
                   help="grid side, a power of two, or a sweep like 4,8,16 (default 4)")
    v.add_argument("--n", type=_sweep("peg counts", "1,2,3 or 1-4"), default=[2],
                   help="number of pegs and of disks, or a sweep like 1-3 (default 2)")
    v.add_argument("--sensor", action="append", default=None,
                   choices=[*SENSORS, *ENCODINGS],
                   help="built-in abstraction to check; repeat to check several from one solve")
    v.add_argument("--abstraction", action="append", default=None, metavar="FILE.py:NAME",
                   help="your own abstraction (or module:NAME): a function of hsa_theory.views.DecisionView, or an "
                        "hsa_theory.views.Abstraction (Abstraction(f, state=True): f of the concrete "
                        "hsa_theory.views.StateView, small grids only); repeatable, and combines with --sensor")
    v.add_argument("--tmax", type=_sweep("tmax values", "2,4,6 or 2-8"), default=None,
                   help="overt stages per episode, 1..63, or a sweep like 1-9 (default 2n, the paper's horizon)")
    v.add_argument("--gamma", default="1",
                   help="discount per overt stage, in (0, 1], read exactly by its digits (0.9 is 9/10; default 1, "
                        "the paper's undiscounted return)")
    v.add_argument("--method", choices=["auto", "exhaustive", "symmetry"], default=None,
                   help="enumerate every reachable state, reduce by symmetry, or auto (the default for one grid; "
                        "a sweep's default is symmetry, exact and the fastest on every grid of 4,8,16 x 1-3 x 1-9)")
    v.add_argument("--out", type=Path, default=None,
                   help="a sweep (several --m, --n or --tmax; the full sensor unless --sensor or --abstraction "
                        "says): write horizon.md, horizon.json, horizon.png and config.json into this folder")
    v.add_argument("--json", action="store_true", help="machine-readable output")
    v.set_defaults(func=_cmd_verify)


def _design_options(d) -> None:
    d.add_argument("--workspace", type=_floats, default=None, help="workspace size x,y,z in m (default 0.36)")
    d.add_argument("--precision", type=_floats, default=None, help="e.e. precision per axis in m (default 0.005625)")
    d.add_argument("--samples", type=_ints, default=None,
                   help="samples per axis: one value for every level, or one per level (default 4)")
    d.add_argument("--orientations", type=_ints, default=None,
                   help="orientation samples per orientation level, e.g. 60 (default none)")
    d.add_argument("--largest-object", type=float, default=None, help="size of the largest object in m (default 0)")
    d.add_argument("--paper", action="store_true", help="reproduce the paper's action counts")
    d.add_argument("--json", action="store_true", help="machine-readable output")
    d.set_defaults(func=_cmd_design)


def _reproduce_options(r) -> None:
    g = r.add_mutually_exclusive_group()
    g.add_argument("--quick", action="store_true", help="reduced protocols, a few minutes (default)")
    g.add_argument("--paper", action="store_true", help="the published protocols (hours)")
    r.add_argument("--out", type=Path, default=Path("results"), help="results folder (default results/)")
    r.add_argument("--jobs", type=int, default=2, help="worker processes for realizations (default 2)")
    r.add_argument("--json", action="store_true", help="print the manifest as JSON")
    r.set_defaults(func=_cmd_reproduce)


def _report_options(rp) -> None:
    from analysis.report.context import CLAIMS, DATA
    rp.add_argument("--out", type=Path, required=True, help="results folder (new, empty, or one of ours)")
    rp.add_argument("--claims", type=Path, default=CLAIMS, help="claims file (default paper_figs/claims.toml)")
    rp.add_argument("--data", type=Path, default=DATA, help="saved records (default paper_figs/data)")
    rp.add_argument("--json", action="store_true", help="machine-readable output")
    rp.set_defaults(func=_cmd_report)


def _command(sub, name: str, options: Callable[[argparse.ArgumentParser], None], named: set[str] | None,
             help: str) -> None:
    """Add command ``name`` to ``sub``, with its options (``options(parser)``) only where it is ``named``."""
    p = sub.add_parser(name, help=help)
    if named is None or name in named:
        options(p)


def build_parser(argv: list[str] | None = None) -> argparse.ArgumentParser:
    """The ``hsa`` parser.  Given the command line ``argv``, only the commands it names get their options:
    a command's options import its modules (numba, torch's configs, the report), so ``hsa --help`` and
    ``hsa train tabular`` import none of the others'.  Without ``argv``, every command's."""
    named = None if argv is None else set(argv)
    p = _Parser(prog="hsa", description="hsa-toolkit: hierarchical spatial attention, exact and continuous.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    _command(sub, "counts", _counts_options, named,
             help="state and action counts: the paper's formulas next to exact counts")
    _command(sub, "verify", _verify_options, named,
             help="decide Q*-, a*- and pi*-irrelevance of an HSA abstraction")
    _command(sub, "design", _design_options, named,
             help="HSA parameter calculator (levels, d_i, z_i, actions per decision)")
    _command(sub, "reproduce", _reproduce_options, named,
             help="regenerate the paper's counts, verdicts and curves into a folder")
    _command(sub, "report", _report_options, named,
             help="every claim of the paper beside ours: REPORT.md, report.html, report.json")
    _add_train_upright(_add_train(sub, named), named)
    _add_full_commands(sub, named)
    p.set_defaults(func=lambda a: p.error(f"name a command: {', '.join(sub.choices)} (hsa --help)"))
    return p


def _one_line(e: BaseException) -> str:
    """The message of a failure a user can cause, on one line."""
    if isinstance(e, OSError) and e.strerror:
        where = e.filename2 or e.filename   # os.replace(tmp, dest): the destination says more
        msg = e.strerror + (f": {where}" if where else "")
    elif isinstance(e, MemoryError):
        msg = f"out of memory{f' ({e})' if str(e) else ''}"
    elif isinstance(e, OverflowError):
        msg = f"a number is too large to compute with ({e})"
    elif type(e).__name__ == "BrokenProcessPool":
        msg = "a worker process died (killed, or out of memory); finished realizations are kept, --resume runs the rest"
    else:
        msg = str(e) or type(e).__name__
    return " ".join(msg.split())


def _user_error(e: BaseException) -> str | None:
    """One line for a failure the user can cause (bad input, full disk, damaged files, a refusal raised
    inside a task, wherever it ran); None for anything else, which is a bug and keeps its traceback."""
    from analysis.runner import TaskError
    if isinstance(e, TaskError):
        inner = _user_error(e.error)
        return None if inner is None else f"realization {e.task.realization} of {e.task.variant}: {inner}"
    if isinstance(e, (ValueError, OSError, OverflowError, MemoryError)) or type(e).__name__ == "BrokenProcessPool":
        return _one_line(e)
    return None


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    prog = " ".join(["hsa"] + [x for x in (args.command, getattr(args, "what", None)) if x])
    try:
        args.func(args)
    except KeyboardInterrupt as e:   # Ctrl-C, or SIGTERM during a run (analysis.runner.Terminated)
        import signal
        signal.signal(signal.SIGINT, signal.SIG_IGN)   # a second Ctrl-C during the shutdown keeps the exit status
        signum = getattr(e, "signum", signal.SIGINT)
        print(f"{prog}: {'terminated' if signum == signal.SIGTERM else 'interrupted'}; finished results are kept",
              file=sys.stderr)
        return 128 + int(signum)
    except BrokenPipeError:   # the reader of our output went away (| head): stop quietly
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except OSError:
            pass
        return 141
    except Exception as e:
        line = _user_error(e)
        if line is None or os.environ.get("HSA_DEBUG"):
            raise
        print(f"{prog}: error: {line}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    code = main()
    if code == 130:
        # Under `python -m`, CPython ends a run whose Ctrl-C landed inside string-exec'd code (numba compiles that
        # way) by killing itself with SIGINT at exit, even though main() handled it: leave with 130 now instead.
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(130)
    sys.exit(code)
