"""Paper table "pickPlace" (6-DoF pick-place, UR5: grasp, place and task success rates and attempts)
beside our simulated runs, and the paper's 96.54 h per realization beside our time.

Two steps, because a realization's weights stay in its runs folder and only records travel:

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
paper_figs/data/sixdof/sixdof_eval.json --out paper_figs``.  Writes ``sixdof_table.md`` and ``.json``.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from analysis.results import markdown_table, write_json, write_text

from . import exit_code
from .bottles_curves import across, finished, read_json, status
from .sixdof_curves import TASKS, WORLD, add_world_option, configurations

PAPER = {
    "blocks": {"grasp": 0.96, "place": 0.67, "task": 0.64, "n_grasps": 50, "n_places": 48},
    "mugs": {"grasp": 0.86, "place": 0.89, "task": 0.76, "n_grasps": 51, "n_places": 44},
    "bottles": {"grasp": 0.89, "place": 0.64, "task": 0.57, "n_grasps": 53, "n_places": 47},
}
"""The paper's Table pickPlace (UR5, novel objects in light to moderate clutter, t_max = 2)."""
PAPER_HOURS = 96.54
"""Table simulationTimes, 6-DoF pick-place: hours per realization (Intel Core i7 + NVIDIA GTX 1080)."""
PAPER_EPISODES = {"blocks": 400_000, "mugs": 500_000, "bottles": 500_000}
"""Episodes per realization of the earlier system the paper's 6-DoF results come from (200 or 250 rounds of 2,000)."""
TESTS = ("training objects", "held-out objects")
UR5_RULES = ["rewards=sparse", "retry=false"]
"""World settings of every test: the UR5 tests' one grasp and at most one place per episode, success = every
condition."""
_REPLACED = ("rewards=", "retry=", "families=", "set_seed=")


def held_out(task: str) -> list[str]:
    """World settings that draw a task's held-out objects.

    >>> held_out("mugs"), held_out("blocks")
    (['families=barrel'], ['set_seed=1'])
    """
    from hsa_full.sixdof.config import TASK_FAMILIES, TRAIN_FAMILIES
    rest = [f for f in TASK_FAMILIES[task] if f not in TRAIN_FAMILIES[task]]
    return [f"families={','.join(rest)}"] if rest else ["set_seed=1"]


def worlds_tested(task: str, world_settings: list[str]) -> dict[str, list[str]]:
    """The world settings of each test for a run of ``task`` trained with ``world_settings``.

    >>> worlds_tested("bottles", ["rewards=shaped", "task=bottles"])["held-out objects"]
    ['task=bottles', 'rewards=sparse', 'retry=false', 'families=flask']
    """
    base = [s for s in world_settings if not s.startswith(_REPLACED)]
    trained = [s for s in world_settings if s.startswith(("families=", "set_seed="))]
    return {"training objects": base + UR5_RULES + trained, "held-out objects": base + UR5_RULES + held_out(task)}


def evaluate_runs(runs: Path, preset: str = "cpu", world=WORLD, scenes: int = 500,
                  seed: int = 12345) -> list[dict]:
    """One record per finished realization and test: attempts and successes of grasps and places."""
    from analysis.upright import evaluate
    if scenes < 1:
        raise ValueError(f"--scenes must be >= 1, got {scenes}")
    recs = []
    for cfg in configurations(runs, preset, world):
        task = cfg["configuration"]
        for r in finished(cfg):
            folder = Path(runs) / cfg["variant"] / r["run"]
            trained = list(read_json(folder / "task.json")["config"]["world_settings"])
            for tested, ws in worlds_tested(task, trained).items():
                e = evaluate(folder, scenes=scenes, seed=seed, world_settings=ws)
                n = int(e["scenes"])
                grasps = int(round(e["grasped_mean"] * n))
                placed = int(round(e["placed_mean"] * n))
                tally = e["tally"]
                if (tally["grasp"]["attempts"], tally["grasp"]["held"], tally["place"]["attempts"],
                        tally["place"]["placed"]) != (n, grasps, grasps, placed):
                    raise ValueError(f"{folder}: the world's test counts {tally} disagree with the episode records "
                                     f"({n} episodes, {grasps} grasps, {placed} places)")
                recs.append({"task": task, "tested": tested, "realization": r["realization"], "episodes": n,
                             "grasp_attempts": n, "grasps": grasps, "place_attempts": grasps, "places": placed,
                             "grasp_tally": tally["grasp"], "place_tally": tally["place"],
                             "trained_episodes": int(e["trained_episodes"]), "world_settings": ws, "seed": seed,
                             "folder": str(folder)})
                print(f"{task} {r['run']} {tested}: grasps {grasps}/{n}, places {placed}/{grasps}")
    return recs


def read_eval(path: Path) -> list[dict]:
    """Records written by :func:`evaluate_runs`, checked; ``ValueError`` naming the file and record otherwise."""
    recs = read_json(path)
    if not isinstance(recs, list):
        raise ValueError(f"{path}: expected a JSON list of evaluation records, got {type(recs).__name__}")
    keys = ("task", "tested", "realization", "grasp_attempts", "grasps", "place_attempts", "places")
    for i, r in enumerate(recs):
        if not isinstance(r, dict) or not set(keys) <= set(r):
            raise ValueError(f"{path}: record {i} must have the keys {', '.join(keys)}")
        if r["task"] not in TASKS or r["tested"] not in TESTS:
            raise ValueError(f"{path}: record {i}: task must be one of {', '.join(TASKS)} and tested one of "
                             f"{', '.join(TESTS)}; got {r['task']!r}, {r['tested']!r}")
        counts = [r[k] for k in keys[3:]]
        if not all(isinstance(c, int) and not isinstance(c, bool) and c >= 0 for c in counts) or not (
                r["grasps"] <= r["grasp_attempts"] and r["place_attempts"] == r["grasps"] and r["places"] <= r["grasps"]):
            raise ValueError(f"{path}: record {i}: counts must be integers with places <= place_attempts = grasps "
                             f"<= grasp_attempts; got {dict(zip(keys[3:], counts))}")
    return recs


def rates(recs: list[dict]) -> dict:
    """Per-realization rates (mean +- std across realizations) and pooled counts of one task and test."""
    def rate(num, den):
        return num / den if den else None
    per = [{"grasp": rate(r["grasps"], r["grasp_attempts"]), "place": rate(r["places"], r["place_attempts"]),
            "task": rate(r["places"], r["grasp_attempts"])} for r in recs]
    out = {k: across([p[k] for p in per]) for k in ("grasp", "place", "task")}
    out.update(realizations=len(recs), n_grasps=sum(r["grasp_attempts"] for r in recs),
               n_places=sum(r["place_attempts"] for r in recs))
    return out


def failures(recs: list[dict]) -> dict:
    """Pooled test counts (``SixdofBatch.tally``) of some records, and a sentence on why grasps and places failed.

    >>> r = {"grasp_tally": {"attempts": 10, "held": 2, "no_target": 6, "approach_failed": 1, "antipodal_failed": 2,
    ...      "collision_failed": 1}, "place_tally": {"attempts": 2, "placed": 1, "orientation_failed": 0,
    ...      "position_failed": 1, "collision_failed": 0}}
    >>> print(failures([r])["text"])
    grasps held 2 of 10; no single object between the fingers 6, antipodal failed 2, collision 1, approach 1; placed 1 of 2; position failed 1
    """
    tallies = [r for r in recs if "grasp_tally" in r and "place_tally" in r]
    pooled = {k: {} for k in ("grasp", "place")}
    for r in tallies:
        for k in pooled:
            for name, v in r[f"{k}_tally"].items():
                pooled[k][name] = pooled[k].get(name, 0) + int(v)
    g, p = pooled["grasp"], pooled["place"]
    if not g:
        return {**pooled, "text": ""}
    causes = [("no single object between the fingers", g["no_target"]), ("antipodal failed", g["antipodal_failed"]),
              ("collision", g["collision_failed"]), ("approach", g["approach_failed"])]
    text = f"grasps held {g['held']} of {g['attempts']}; " + ", ".join(f"{k} {v}" for k, v in causes if v)
    if p.get("attempts"):
        pc = [("orientation failed", p["orientation_failed"]), ("position failed", p["position_failed"]),
              ("collision", p["collision_failed"])]
        text += f"; placed {p['placed']} of {p['attempts']}" + "".join(f"; {k} {v}" for k, v in pc if v)
    return {**pooled, "text": text}


def records_of(recs: list[dict], cfg: dict, tested: str) -> list[dict]:
    """The records of one configuration's task and test; a record naming its folder must come from that
    configuration's (an evaluation of other runs is never mixed in)."""
    return [r for r in recs if r["task"] == cfg["configuration"] and r["tested"] == tested
            and ("folder" not in r or Path(r["folder"]).parent.name == cfg["variant"])]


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
    p = argparse.ArgumentParser(prog="python -m paper_figs.sixdof_table", description=__doc__.split("\n\n")[0])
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
            s.add_argument("--out", type=Path, default=None, help="folder of sixdof_table.md/.json (default RUNS)")
    a = p.parse_args(argv)
    return exit_code(p.prog, lambda: _evaluate(a) if a.step == "evaluate" else
                     table(a.runs, a.out or a.runs, a.preset, a.world or WORLD, a.eval))


def _evaluate(a) -> None:
    recs = evaluate_runs(a.runs, a.preset, a.world or WORLD, a.scenes)
    if not recs:
        raise ValueError(f"{a.runs}: no finished 6-DoF realization to evaluate")
    print(f"wrote {write_json(a.out or a.runs / 'sixdof_eval.json', recs)}")

if __name__ == "__main__":
    sys.exit(main())
