"""Paper table "pickPlace" (6-DoF pick-place, UR5: grasp, place and task success rates and attempts)
beside our simulated runs, and the paper's 96.54 h per realization beside our time.

Two steps, because a realization's weights stay in its runs folder and only records travel.  The first is the one
step of ``paper_figs`` that plays trained networks (it needs their weights); the second reads saved records only:

1. ``python -m paper_figs.sixdof_table evaluate RUNS [--scenes 500] [--out FILE.json]``: the final networks
   of every finished realization play ``--scenes`` fresh scenes greedily (``analysis.upright.evaluate``:
   epsilon 0, nothing learned, the same seeded scenes for every realization) by the UR5 tests' rules,
   one grasp and, if it held, one place per episode (``retry=false``), a success meaning that every
   condition holds (``rewards=sparse``, whatever the run trained with), on the objects it trained on
   and on **held-out objects**: mugs of the ``barrel`` family, bottles of the ``flask`` family, blocks
   of a set generated from another seed (``set_seed=1``; every block size is new anyway).
2. ``python -m paper_figs.sixdof_table table RUNS [--eval FILE.json] [--out DIR]``: the table, ours
   beside the paper's, and hours per realization (with the machine's load) beside 96.54 h.

Rates: grasp = grasps that held / grasp attempts (one per episode); place = places that met every
condition / place attempts (one per grasp that held); task = episodes ending with the object placed,
so task = grasp x place, as in the paper's table.

Run ``python -m paper_figs.sixdof_table evaluate paper_figs/data/sixdof_runs --out
paper_figs/data/sixdof/sixdof_eval.json`` where the weights are, then ``table paper_figs/data/sixdof --eval
paper_figs/data/sixdof/sixdof_eval.json``.  Writes ``sixdof_table.md`` and ``.json`` (default into ``paper_figs/out/``).
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from analysis.realizations import across, finished, status
from analysis.results import markdown_table, write_json, write_text
from analysis.scripts import exit_code, parser
from analysis.sixdof import (PAPER, PAPER_EPISODES, PAPER_HOURS, TASKS, TESTS, WORLD, add_world_option, configurations,
                             evaluate_runs, failures, rates, read_eval, records_of)
from paper_figs import OUT


def _pm(s: dict) -> str:
    if s["mean"] is None:
        return "-"
    return f"{s['mean']:.2f}" + (f" +- {s['std']:.2f}" if s["std"] is not None else "")


def table(runs: Path, out: Path, preset: str = "cpu", world=WORLD, evals: Path | None = None) -> dict:
    cfgs = configurations(runs, preset, world)
    if not any(c["runs"] for c in cfgs):
        raise FileNotFoundError(f"no 6-DoF realization in {runs} ({'; '.join(c['missing'] for c in cfgs)})")
    recs = read_eval(evals) if evals is not None else []
    result = {"tasks": {}, "paper": PAPER, "paper_hours": PAPER_HOURS, "preset": preset, "world": list(world),
              "eval": str(evals) if evals else None}
    rows = []
    for c in cfgs:
        task = c["configuration"]
        done = finished(c)
        hours = [r["wall_s"] / 3600 for r in done if r["wall_s"] is not None]
        loads = [r["load_1min"][2] for r in done if r["load_1min"]]
        t = {"status": status(c) if c["runs"] else c["missing"], "hours": across(hours),
             "load_1min_mean": float(np.mean(loads)) if loads else None,
             "episodes": sorted({r["n_episodes"] for r in done if r["n_episodes"]}),
             "greedy_training_phase": {m: across([r["greedy"][m] for r in done]) for m in ("grasped", "placed", "return")},
             "tests": {tested: rates(records_of(recs, c, tested)) for tested in TESTS}}
        result["tasks"][task] = t
    for task in TASKS:
        t = result["tasks"][task]
        hours = _pm(t["hours"]) + (f" (load {t['load_1min_mean']:.1f})" if t["load_1min_mean"] is not None else "")
        episodes = ", ".join(f"{e:,}" for e in t["episodes"]) or "-"
        for tested in ("held-out objects", "training objects"):
            s = t["tests"][tested]
            rows.append({"task": task, "who": f"ours, {tested}", "grasp": _pm(s["grasp"]), "place": _pm(s["place"]),
                         "task success": _pm(s["task"]), "n grasps": str(s["n_grasps"]),
                         "n places": str(s["n_places"]), "realizations": str(s["realizations"]),
                         "hours per realization": hours, "episodes per realization": episodes})
        q = PAPER[task]
        rows.append({"task": task, "who": "paper, UR5, novel objects", "grasp": f"{q['grasp']:.2f}",
                     "place": f"{q['place']:.2f}", "task success": f"{q['task']:.2f}", "n grasps": str(q["n_grasps"]),
                     "n places": str(q["n_places"]), "realizations": "-", "hours per realization": f"{PAPER_HOURS}",
                     "episodes per realization": f"{PAPER_EPISODES[task]:,}"})
    columns = ["task", "who", "grasp", "place", "task success", "n grasps", "n places", "realizations",
               "hours per realization", "episodes per realization"]
    lines = [f"# 6-DoF pick-place: our simulation ({preset} preset, trained with {', '.join(world) or 'the default world'}) beside the paper's UR5",
             "", "Ours: greedy play of each finished realization's final networks, one grasp and at most one place "
             "per episode, success = every condition (`python -m paper_figs.sixdof_table evaluate`); mean +- std "
             "across realizations of the per-realization rates, pooled attempts. UR5: the paper's Table pickPlace "
             "(novel objects, light to moderate clutter). Hours: wall time of our realizations on the machine "
             "that ran them (load average beside), the paper's on an i7 + GTX 1080.", "",
             markdown_table(rows, columns), ""]
    for task in TASKS:
        lines.append(f"- {task}: {result['tasks'][task]['status']}")
        for tested in TESTS:
            why = failures(records_of(recs, next(c for c in cfgs if c["configuration"] == task), tested))
            result["tasks"][task]["tests"][tested]["failures"] = why
            if why["text"]:
                lines.append(f"  - {tested}: {why['text']}")
    if not recs:
        lines.append("- no evaluation records given (--eval): the success rates wait for `evaluate`")
    text = "\n".join(lines) + "\n"
    result["files"] = [str(write_text(Path(out) / "sixdof_table.md", text)),
                       str(write_json(Path(out) / "sixdof_table.json", result))]
    print(text)
    return result


def main(argv: list[str] | None = None) -> int:
    p = parser("paper_figs.sixdof_table", __doc__)
    sub = p.add_subparsers(dest="step", required=True)
    for name, what in (("evaluate", "greedy tests of the finished realizations (needs their weights)"),
                       ("table", "the table beside the paper's")):
        s = sub.add_parser(name, help=what)
        s.add_argument("runs", type=Path, help="results folder of hsa train sixdof")
        s.add_argument("--preset", default="cpu", help="protocol preset of the runs (default cpu)")
        add_world_option(s)
        if name == "evaluate":
            s.add_argument("--scenes", type=int, default=500, help="greedy scenes per realization and test (default 500)")
            s.add_argument("--out", type=Path, default=None, help="JSON file to write (default RUNS/sixdof_eval.json)")
        else:
            s.add_argument("--eval", type=Path, default=None, help="records written by evaluate (JSON)")
            s.add_argument("--out", type=Path, default=None, help="folder of sixdof_table.md/.json (default paper_figs/out/)")
    a = p.parse_args(argv)
    return exit_code(p.prog, lambda: _evaluate(a) if a.step == "evaluate" else
                     table(a.runs, a.out or OUT, a.preset, a.world or WORLD, a.eval))


def _evaluate(a) -> None:
    recs = evaluate_runs(a.runs, a.preset, a.world or WORLD, a.scenes)
    if not recs:
        raise ValueError(f"{a.runs}: no finished 6-DoF realization to evaluate")
    print(f"wrote {write_json(a.out or a.runs / 'sixdof_eval.json', recs)}")

if __name__ == "__main__":
    sys.exit(main())
