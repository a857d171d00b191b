"""Reading the 6-DoF pick-place runs: each task's results folder (:func:`configurations`), the greedy UR5-rule
tests of their final networks (:func:`evaluate_runs`, which plays them) and those tests' records (:func:`read_eval`,
:func:`rates`, :func:`failures`), beside the paper's Table pickPlace (:data:`PAPER`)."""
from __future__ import annotations

import argparse
from pathlib import Path

from . import results
from .realizations import across, configuration, finished, read_json, run_config


TASKS = ("blocks", "mugs", "bottles")


WORLD = ("rewards=shaped", "level1_on_points=true")
"""The world settings (besides the task) of the runs read by default: the cpu preset's (a test checks they agree)."""


def variants(runs: Path, preset: str = "cpu", world=WORLD) -> dict[str, str]:
    """The results folder of each task in ``runs``: a folder ``...-PRESET`` of ``hsa train sixdof`` whose first
    realization's world is the task's default with the ``world`` settings applied (``ValueError`` when two
    folders qualify, or a setting does not parse)."""
    from hsa_full.agents.config import TrainConfig
    from hsa_full.sixdof.config import TASKS as WORLD_TASKS
    from hsa_full.sixdof.config import SixdofConfig
    world = tuple(world)
    wanted = {t: SixdofConfig(task=t).with_settings([f"task={t}", *world]) for t in WORLD_TASKS}
    found: dict[str, str] = {}
    for d in sorted(p for p in Path(runs).iterdir() if p.is_dir() and p.name.endswith(f"-{preset}")) \
            if Path(runs).is_dir() else []:
        first = next((r / "task.json" for r in sorted(d.iterdir()) if (r / "task.json").exists()), None)
        if first is None:
            continue
        config = results.read_json(first, ("config",))["config"]
        if not isinstance(config, dict):
            raise ValueError(f"{first} is damaged (its config is not a JSON object)")
        if config.get("domain") != "sixdof":
            continue
        try:
            trained = TrainConfig.from_dict(config).world_config()
        except (TypeError, ValueError, KeyError) as e:
            raise ValueError(f"{first}: config is not a 6-DoF run's ({e})") from None
        if trained != wanted[trained.task]:
            continue
        if trained.task in found:
            raise ValueError(f"{runs}: two {preset} folders train {trained.task} in the same world: "
                             f"{found[trained.task]} and {d.name}; give a folder holding one")
        found[trained.task] = d.name
    return found


def configurations(runs: Path, preset: str = "cpu", world=WORLD) -> list[dict]:
    """Every task's realizations in ``runs`` (:func:`analysis.realizations.configuration`)."""
    found, out = variants(runs, preset, world), []
    for task in TASKS:
        if task in found:
            out.append(configuration(runs, task, found[task]))
        else:
            out.append({"configuration": task, "variant": None, "runs": [], "episodes": {},
                        "missing": f"no {preset} run with {', '.join(world) or 'the default world'} in {runs}"})
    return out


def add_world_option(p: argparse.ArgumentParser) -> None:
    """``--world FIELD=VALUE`` (repeatable): the world settings besides the task of the runs to read."""
    p.add_argument("--world", action="append", default=[], metavar="FIELD=VALUE",
                   help="a world setting the runs trained with besides the task (repeatable; default the cpu preset's: " + ", ".join(WORLD) + ")")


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
            trained = list(run_config(folder)["world_settings"])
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
