"""Bottles on coasters with an arm that cannot reach every pose: top-n sampling against n and the ranking.

The paper's robot test (Sections Top-n Sampling and Robot Experiments) takes, at each overt stage,
the top ``n = 200`` e.e. poses by ``p_L`` and executes the first one the UR5 can reach.
:func:`topn_study` plays that in simulation with a realization's trained networks: the arm is
:class:`hsa_full.bottles.reach.Reach` (near and far limits, height, approach direction, random
motion-planning failures), the poses come from :meth:`hsa_full.agents.agent.Agent.top_n` ranked
by ``p`` (the paper) or by the raw ``Q`` of each level (the authors' code; docs/bottles.md, Top-n
sampling and reach),
and every (n, ranking) plays the same seeded scenes and the same stream of planning failures.

A stage whose ``n`` poses are all unreachable does nothing (reward 0, the stage is used up).  A
grasp attempt is an executed grasp pose, a success holds a bottle afterwards (the paper: "lifted to
the home configuration"; the world's reward is then +1, or 0 for a too-low grasp, or -1 for a
placed bottle); a place attempt is an executed place pose, a success gets reward +1.  Bottles
grasped per episode are the world's ``grasped`` (successful grasps, re-grasps included), bottles
placed the ``placed_count`` at the end (the paper's "Number of objects"); the task succeeds when
every bottle stands on a coaster at the end.

>>> import tempfile, pathlib
>>> from hsa_full.agents.config import preset
>>> from analysis.upright import train_realization
>>> d = pathlib.Path(tempfile.mkdtemp()) / "r0000"
>>> _ = train_realization(preset("tiny", domain="bottles", n_episodes=8, greedy_from=8), 0, d)
>>> r = topn_study(d, ns=(1, 3), episodes=2, rank="p")
>>> [(c["n"], c["rank"], c["stages"]) for c in r["configurations"]]
[(1, 'p', 8), (3, 'p', 8)]
"""
from __future__ import annotations

import dataclasses
import math
import time
from pathlib import Path

import numpy as np

from hsa_full.bottles.reach import RULES, Reach

from .realizations import METRICS, across, read_json

RANKS = ("p", "q")

PAPER_UR5 = {
    "grasp_attempts": {"value": 60, "section": "Robot Experiments, Table ur5Results (Attempts, Grasp)"},
    "place_attempts": {"value": 59, "section": "Robot Experiments, Table ur5Results (Attempts, Place)"},
    "grasp_success_rate": {"value": 0.98, "section": "Robot Experiments, Table ur5Results (Success Rate, Grasp)"},
    "place_success_rate": {"value": 0.90, "section": "Robot Experiments, Table ur5Results (Success Rate, Place)"},
    "grasped_mean": {"value": 1.97, "section": "Robot Experiments, Table ur5Results (Number of Objects, Grasp)"},
    "grasped_std": {"value": 0.18, "section": "Robot Experiments, Table ur5Results (Number of Objects, Grasp, sigma)"},
    "placed_mean": {"value": 1.67, "section": "Robot Experiments, Table ur5Results (Number of Objects, Place)"},
    "placed_std": {"value": 0.48, "section": "Robot Experiments, Table ur5Results (Number of Objects, Place, sigma)"},
    "task_success_rate": {"value": 0.67, "section": "Robot Experiments, caption of Table ur5Results"},
    "tmax": {"value": 4, "section": "Robot Experiments, caption of Table ur5Results (t_max = 4)"},
    "episodes": {"value": 30, "section": "Robot Experiments, caption of Table ur5Results (30 episodes)"},
    "n": {"value": 200, "section": "Robot Experiments (\"Top-n sampling with n = 200 was used\")"},
}
"""The paper's UR5 numbers for bottles on coasters, each with the section it comes from."""


def _spread(values) -> dict:
    v = np.asarray(values, np.float64)
    return {"mean": float(v.mean()) if v.size else None,
            "std": float(v.std(ddof=1)) if v.size > 1 else None, "n": int(v.size)}


def _rate(k: int, n: int) -> float | None:
    return k / n if n else None


def _ranks(rank) -> tuple[str, ...]:
    ranks = (rank,) if isinstance(rank, str) else tuple(rank)
    if not ranks or any(r not in RANKS for r in ranks) or len(set(ranks)) != len(ranks):
        raise ValueError(f"rank must name distinct rankings among {', '.join(RANKS)}, got {rank!r}")
    return ranks


def _ns(ns) -> tuple[int, ...]:
    out = tuple(ns)
    if not out or any(not isinstance(n, (int, np.integer)) or isinstance(n, bool) or n < 1 for n in out) \
            or len(set(out)) != len(out):
        raise ValueError(f"ns must be distinct integers >= 1, got {ns!r}")
    return tuple(int(n) for n in out)


def play_topn(agent, world, n: int, rank: str, reach: Reach, scene_rng, reach_rng) -> dict:
    """Greedy top-n episodes in every scene of ``world`` (reset from ``scene_rng``); counts (module doc)."""
    from hsa_full.bottles.world import PLACE_ROTATIONS
    from hsa_full.core.rotations import rz

    B, T = world.n_scenes, world.world.tmax
    world.reset(scene_rng)
    returns = np.zeros(B)
    c = dict(grasp_attempts=0, grasp_successes=0, place_attempts=0, place_successes=0, grasp_stages=0,
             place_stages=0, grasp_unreachable=0, place_unreachable=0, regrasps_of_placed=0)
    rejected = {r: 0 for r in RULES}
    tried, p_exec = [], []
    for _ in range(T):
        for b in range(B):
            hold = bool(world.held[b] >= 0)
            kind = "place" if hold else "grasp"
            c[f"{kind}_stages"] += 1
            chosen = None
            for i, (pos, k, p, _path) in enumerate(agent.top_n(world, b, n, rank)):
                R = PLACE_ROTATIONS[k] if hold else rz(float(world.angles[k]))
                why = reach.check(pos, R, reach_rng)
                if not why:
                    chosen = i, pos, k, p
                    break
                rejected[why] += 1
            if chosen is None:
                c[f"{kind}_unreachable"] += 1
            else:
                i, pos, k, p = chosen
                world.focus[b] = pos
                c[f"{kind}_attempts"] += 1
                if hold:
                    r = world.place(b, k, pos)
                    c["place_successes"] += int(r > 0)
                else:
                    r = world.grasp(b, float(world.angles[k]), pos)
                    c["grasp_successes"] += int(world.held[b] >= 0)
                    c["regrasps_of_placed"] += int(r < 0)
                returns[b] += r
                tried.append(i)
                p_exec.append(p)
            # the stage is over, reachable or not: what world.advance does after move-effect
            world.t[b] += 1
            world.level[b] = 0
            world.focus[b] = world.centre
        world.observe()
    grasped, placed = world.grasped.copy(), world.placed()
    stages = c["grasp_stages"] + c["place_stages"]
    unreachable = c["grasp_unreachable"] + c["place_unreachable"]
    return {
        "n": int(n), "rank": rank, "episodes": int(B), "stages": int(stages), **c,
        "grasp_success_rate": _rate(c["grasp_successes"], c["grasp_attempts"]),
        "place_success_rate": _rate(c["place_successes"], c["place_attempts"]),
        "grasped": _spread(grasped), "placed": _spread(placed), "return": _spread(returns),
        "grasped_per_episode": grasped.tolist(), "placed_per_episode": placed.tolist(),
        "task_successes": int((placed == world.world.n_bottles).sum()),
        "task_success_rate": float((placed == world.world.n_bottles).mean()),
        "unreachable_stages": int(unreachable), "stage_failure_fraction": unreachable / stages,
        "grasp_stage_failure_fraction": _rate(c["grasp_unreachable"], c["grasp_stages"]),
        "place_stage_failure_fraction": _rate(c["place_unreachable"], c["place_stages"]),
        "rejected_poses": rejected,
        "tried_index_mean": float(np.mean(tried)) if tried else None,
        "executed_p_mean": float(np.mean(p_exec)) if p_exec else None,
    }


def ur5_rows(c: dict) -> list[dict]:
    """The paper's UR5 table layout for one configuration of :func:`topn_study`, the paper's numbers beside."""
    P = {k: v["value"] for k, v in PAPER_UR5.items()}

    def f2(v):
        return "-" if v is None else f"{v:.2f}"

    def pm(s):
        if s["mean"] is None:
            return "-"
        return f"{s['mean']:.2f} +- {'-' if s['std'] is None else format(s['std'], '.2f')}"

    return [
        {"": "Attempts", "Grasp": str(c["grasp_attempts"]), "Place": str(c["place_attempts"]),
         "paper Grasp": str(P["grasp_attempts"]), "paper Place": str(P["place_attempts"])},
        {"": "Success rate", "Grasp": f2(c["grasp_success_rate"]), "Place": f2(c["place_success_rate"]),
         "paper Grasp": f2(P["grasp_success_rate"]), "paper Place": f2(P["place_success_rate"])},
        {"": "Number of objects (+- sigma)", "Grasp": pm(c["grasped"]), "Place": pm(c["placed"]),
         "paper Grasp": f"{P['grasped_mean']:.2f} +- {P['grasped_std']:.2f}",
         "paper Place": f"{P['placed_mean']:.2f} +- {P['placed_std']:.2f}"},
        {"": f"Task success (t_max = {c['tmax']})", "Grasp": f2(c["task_success_rate"]), "Place": "",
         "paper Grasp": f"{P['task_success_rate']:.2f} (t_max = {P['tmax']})", "paper Place": ""},
    ]


def topn_study(folder, ns=(1, 10, 50, 200), episodes: int = 30, seed: int = 0, reach: Reach = Reach(),
               rank=RANKS, world_settings=None, tmax: int = 4) -> dict:
    """Greedy top-n play of a bottles realization's networks per (n, ranking) on the same seeded scenes.

    ``folder`` is a realization folder (``task.json`` and ``weights.npz`` or ``checkpoint.npz``,
    loaded as :func:`analysis.upright.evaluate` does); ``world_settings`` (``FIELD=VALUE``) replace
    the run's world settings and ``tmax`` its episode length (the paper: 4).  ``seed`` spawns the
    scene stream and the motion-planning stream, both restarted for every (n, ranking).

    Returns ``{"configurations": [...], "ur5_table": rows, "ur5_setting": {n, rank}, "paper": PAPER_UR5,
    ...}``: per configuration the counts of :func:`play_topn` (attempts, successes and success rates
    of grasps and places, bottles grasped and placed per episode as mean +- sample std, task success,
    the fraction of stages with no reachable pose, poses rejected per rule); the UR5-style table is for
    the paper's setting (n = 200, ranking by p) where studied, else the largest n of the first ranking.
    Trains nothing and writes nothing.
    """
    from hsa_full.bottles.world import BottlesBatch

    from .upright import load_trained

    ns, ranks = _ns(ns), _ranks(rank)
    for name, v in (("episodes", episodes), ("tmax", tmax)):
        if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < 1:
            raise ValueError(f"{name} must be an integer >= 1, got {v!r}")
    if not isinstance(reach, Reach):
        raise ValueError(f"reach must be a hsa_full.bottles.reach.Reach, got {type(reach).__name__}")
    cfg, tr, weights, trained = load_trained(folder, seed, world_settings)
    if cfg.domain != "bottles":
        raise ValueError(f"{folder} holds a {cfg.domain} run; top-n with reachability needs a bottles run")
    trained_w = cfg.world_config()
    world = BottlesBatch(int(episodes), cfg.hsa_levels(), dataclasses.replace(trained_w, tmax=int(tmax)))
    scene_ss, reach_ss = np.random.SeedSequence(seed).spawn(2)
    configs = []
    for rk in ranks:
        for n in ns:
            t0 = time.perf_counter()
            c = play_topn(tr.agent, world, n, rk, reach, np.random.default_rng(scene_ss),
                          np.random.default_rng(reach_ss))
            configs.append({**c, "tmax": int(tmax), "seconds": round(time.perf_counter() - t0, 2)})
    paper_n = PAPER_UR5["n"]["value"]
    pick = next((c for c in configs if c["n"] == paper_n and c["rank"] == "p"), None) or \
        max((c for c in configs if c["rank"] == ranks[0]), key=lambda c: c["n"])
    return {"folder": str(Path(folder)), "weights": weights, "trained_episodes": trained,
            "trained_tmax": trained_w.tmax, "tmax": int(tmax), "episodes": int(episodes), "seed": seed,
            "ns": list(ns), "ranks": list(ranks), "reach": dataclasses.asdict(reach),
            "world_settings": list(cfg.world_settings), "levels": cfg.levels,
            "configurations": configs, "ur5_setting": {"n": pick["n"], "rank": pick["rank"]},
            "ur5_table": ur5_rows(pick), "paper": PAPER_UR5}


def check_counts(c: dict, n_bottles: int = 2) -> list[str]:
    """What is inconsistent in one configuration's counts (empty when all holds); used by the tests."""
    bad = []
    T = c["stages"] // c["episodes"]
    if c["grasp_successes"] > c["grasp_attempts"] or c["place_successes"] > c["place_attempts"]:
        bad.append("more successes than attempts")
    if c["grasp_attempts"] + c["grasp_unreachable"] != c["grasp_stages"] or \
            c["place_attempts"] + c["place_unreachable"] != c["place_stages"]:
        bad.append("attempts and unreachable stages do not add up to the stages")
    if c["place_attempts"] > c["grasp_successes"]:
        bad.append("more place attempts than successful grasps")
    if sum(c["grasped_per_episode"]) != c["grasp_successes"]:
        bad.append("bottles grasped do not add up to the successful grasps")
    if sum(c["placed_per_episode"]) != c["place_successes"] - c["regrasps_of_placed"]:
        bad.append("bottles placed != places - re-grasps of placed bottles")
    if any(p > g or p > n_bottles or p < 0 for p, g in zip(c["placed_per_episode"], c["grasped_per_episode"])):
        bad.append("an episode placed more bottles than it grasped (or than there are)")
    if c["grasp_stages"] + c["place_stages"] != c["episodes"] * T:
        bad.append("stages != episodes x tmax")
    f = c["stage_failure_fraction"]
    if not (0.0 <= f <= 1.0 and math.isclose(f, c["unreachable_stages"] / c["stages"])):
        bad.append("stage failure fraction out of range")
    return bad


TESTED = ("clutter", "no clutter", "novel family")


TRAINED = ("no clutter", "clutter")


_FIELDS = {"trained": str, "tested": str, "realization": int, "placed_mean": float, "grasped_mean": float,
           "return_mean": float, "episodes": int}


def realization_ids(realizations: list[int]) -> str:
    """Realization folder names, e.g. ``r0000, r0001`` (a trial may run other seeds than the kept runs)."""
    return ", ".join(f"r{k:04d}" for k in realizations)


def read_cross(path: Path) -> list[dict]:
    """The cross-test records of ``path``, checked; ``ValueError`` naming the file and record otherwise.  Each keeps
    its ``tally``, and its ``folder`` (the realization tested, a path on the machine that ran it) and
    ``trained_episodes`` where it has them (else None); one file may test several variants' realizations, so a
    repeat is the same folder (or, without folders, the same realization) tested twice the same way."""
    recs = read_json(path)
    if not isinstance(recs, list):
        raise ValueError(f"{path}: expected a JSON list of cross-test records, got {type(recs).__name__}")
    out, seen = [], set()
    for i, r in enumerate(recs):
        if not isinstance(r, dict) or not set(_FIELDS) <= set(r):
            keys = sorted(r) if isinstance(r, dict) else type(r).__name__
            raise ValueError(f"{path}: record {i} must have the keys {', '.join(_FIELDS)}; got {keys}")
        for k, kind in _FIELDS.items():
            ok = isinstance(r[k], kind) and not isinstance(r[k], bool) if kind is not float else \
                isinstance(r[k], (int, float)) and not isinstance(r[k], bool)
            if not ok:
                raise ValueError(f"{path}: record {i}: {k} must be {kind.__name__}, got {r[k]!r}")
        if r["trained"] not in TRAINED or r["tested"] not in TESTED:
            raise ValueError(f"{path}: record {i}: trained must be one of {', '.join(TRAINED)} and tested one of "
                             f"{', '.join(TESTED)}; got {r['trained']!r}, {r['tested']!r}")
        if r["episodes"] < 1:
            raise ValueError(f"{path}: record {i}: episodes must be >= 1, got {r['episodes']}")
        folder, trained = r.get("folder"), r.get("trained_episodes")
        if folder is not None and not isinstance(folder, str) or trained is not None and (
                not isinstance(trained, int) or isinstance(trained, bool) or trained < 1):
            raise ValueError(f"{path}: record {i}: folder must be a path and trained_episodes a count >= 1, got "
                             f"{folder!r}, {trained!r}")
        key = (r["trained"], r["tested"], r["realization"], folder)
        if key in seen:
            raise ValueError(f"{path}: record {i} repeats trained {key[0]!r}, tested {key[1]!r}, realization {key[2]}"
                             + (f" of {folder}" if folder else ""))
        seen.add(key)
        tally = r.get("tally")
        if tally is not None and not (isinstance(tally, dict) and all(
                isinstance(tally.get(h), dict) and all(isinstance(v, int) and v >= 0 for v in tally[h].values())
                for h in ("grasp", "place"))):
            raise ValueError(f"{path}: record {i}: tally must map grasp and place to counts >= 0, got {tally!r}")
        out.append({**{k: float(r[k]) if _FIELDS[k] is float else r[k] for k in _FIELDS}, "tally": tally,
                    "folder": folder, "trained_episodes": trained})
    return out


def read_topn(path: Path) -> dict:
    """The top-n study of ``path`` (``investigations.bottles_topn``'s JSON), checked for what its readers use:
    ``episodes`` and ``configurations``, each with a ``rank`` (p or q), ``n`` and ``placed.mean``; ``ValueError``
    naming the file and configuration otherwise."""
    res = read_json(path)
    if not (isinstance(res, dict) and isinstance(res.get("episodes"), int) and isinstance(res.get("configurations"), list)):
        raise ValueError(f"{path} is damaged: expected a JSON object with episodes and a list of configurations")
    for i, c in enumerate(res["configurations"]):
        placed = c.get("placed") if isinstance(c, dict) else None
        if not (isinstance(c, dict) and c.get("rank") in ("p", "q") and isinstance(c.get("n"), int)
                and not isinstance(c.get("n"), bool) and isinstance(placed, dict)
                and isinstance(placed.get("mean"), (int, float)) and not isinstance(placed.get("mean"), bool)):
            raise ValueError(f"{path} is damaged: configuration {i} needs rank p or q, an integer n and placed.mean")
    return res


def cross_groups(recs: list[dict]) -> dict:
    """Per (trained, tested): realizations, episodes and the mean +- std across realizations of each metric."""
    groups: dict = {}
    for r in sorted(recs, key=lambda r: r["realization"]):
        groups.setdefault((r["trained"], r["tested"]), []).append(r)
    return {k: {"trained": k[0], "tested": k[1], "realizations": [r["realization"] for r in v],
                "episodes": [r["episodes"] for r in v],
                **{m: {"per_realization": [r[f"{m}_mean"] for r in v], **across([r[f"{m}_mean"] for r in v])}
                   for m in METRICS}}
            for k, v in groups.items()}
