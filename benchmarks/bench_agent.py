"""Benchmark: per-network timings and the cost of one decision (overt stage) per agent.

Run on demand: ``python benchmarks/bench_agent.py [--threads 1] [--deictic 4,8,16,32,64] [--json FILE]``.

* Per network (grasp = 1 channel, place = 2), in float32 (the ``paper`` preset) and under bfloat16
  autocast (the ``cpu`` preset), channels-last as in the agent: forward of 1 image, forward of a
  batch of 50 images (the ``cpu`` preset's acting batch) and one Adam step on a minibatch of 64,
  fastest of repeats (the machine is shared).
* Per decision, one scene, greedy (no exploration), everything an overt stage costs before the
  move-effect: standard HSA renders ``L`` sense images and runs ``L`` Q-map CNNs; lookahead HSA and
  Deictic Image Mapping render one height map per candidate and score them with the critic in
  batches.  Also per scene when 50 scenes act together (the ``cpu`` preset).

The machine is shared: read the numbers as ratios within one run.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np
import torch

from hsa_full.agents.agent import Timers, make_agent
from hsa_full.agents.config import preset
from hsa_full.agents.nets import critic, macs, parameter_count, q_network
from hsa_full.upright.world import Batch


def min_time(fn, repeats: int) -> float:
    """Fastest of ``repeats`` calls after a warm-up call: the least disturbed by other work on a shared machine."""
    fn()
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def networks(repeats: int) -> list[dict]:
    rows = []
    specs = [("L123 level (4^3)", lambda c, w: q_network(c, 4, width=w)),
             ("L12 level 2 (16^3)", lambda c, w: q_network(c, 16, width=w)),
             ("L1 / DQN (64^3)", lambda c, w: q_network(c, 64, width=w)),
             ("lookahead critic", lambda c, w: critic(c, width=w))]
    for name, make in specs:
        for precision in ("float32", "bfloat16"):
            for ch, role in ((1, "grasp"), (2, "place")):
                net = make(ch, 1.0).to(memory_format=torch.channels_last)
                opt = torch.optim.Adam(net.parameters(), 1e-4)
                x1, x50, x64 = (torch.rand(b, ch, 64, 64).contiguous(memory_format=torch.channels_last)
                                for b in (1, 50, 64))
                reps = max(2, repeats // (5 if "L1 " in name else 1))
                cast = lambda: torch.autocast("cpu", dtype=torch.bfloat16, enabled=precision == "bfloat16")  # noqa: E731

                def fwd(x):
                    with torch.inference_mode(), cast():
                        net(x)

                def step():
                    opt.zero_grad()
                    with cast():
                        y = net(x64)
                    y.reshape(64, -1)[:, 0].pow(2).mean().backward()
                    opt.step()
                rows.append({"network": name, "role": role, "precision": precision, "parameters": parameter_count(net),
                             "mmac_per_image": macs(net, ch) / 1e6,
                             "infer_1_ms": 1e3 * min_time(lambda: fwd(x1), reps),
                             "infer_50_ms": 1e3 * min_time(lambda: fwd(x50), reps),
                             "train_step_64_ms": 1e3 * min_time(step, reps)})
                print(f"{name:20s} {role:5s} {precision:8s} {rows[-1]['parameters']:8,d} params "
                      f"{rows[-1]['mmac_per_image']:8.1f} MMAC  infer 1: {rows[-1]['infer_1_ms']:7.2f} ms  "
                      f"infer 50: {rows[-1]['infer_50_ms']:8.1f} ms  train step 64: {rows[-1]['train_step_64_ms']:8.1f} ms",
                      flush=True)
    return rows


def decision(cfg, scenes: int, repeats: int) -> dict:
    """Fastest seconds of one greedy overt stage (all levels, sensing and scoring) for ``scenes`` scenes."""
    levels = cfg.hsa_levels()
    w = Batch(scenes, levels)
    agent = make_agent(cfg, levels, 4, torch.device("cpu"), torch.Generator().manual_seed(0))
    w.reset(np.random.default_rng(0))
    no = np.zeros(scenes, bool)
    zeros = np.zeros(scenes, np.int64)
    timers = Timers()

    def stage():
        w.level[:] = 0
        w.focus[:] = w.centre
        w.observe()
        for _ in range(levels.L):
            t0 = time.perf_counter()
            acts, _ = agent.decide(w, no, zeros, timers)
            t0 = time.perf_counter()
            w.focus[:] += levels.offsets(int(w.level[0]))[acts]
            w.level[:] += 1
            if w.level[0] < levels.L and not agent.renders_own_images:
                w.observe()
                timers.add("sense", t0)
    timers.clear()
    t = min_time(stage, repeats)
    evaluated = sum(levels.n_cells(i) for i in range(levels.L))
    return {"agent": f"{cfg.variant} {cfg.levels}" + (f" grid {cfg.grid[0]}^3" if cfg.grid else ""),
            "scenes": scenes, "values_per_decision": evaluated,
            "images_per_decision": evaluated if agent.renders_own_images else levels.L,
            "ms_per_decision_per_scene": 1e3 * t / scenes}


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--repeats", type=int, default=9)
    p.add_argument("--deictic", default="4,8,16,32,64", help="deictic grids (samples per axis)")
    p.add_argument("--json", default=None, help="also write the numbers to this JSON file")
    a = p.parse_args(argv)
    torch.set_num_threads(a.threads)
    print(f"torch {torch.__version__}, {torch.get_num_threads()} thread(s)")
    out = {"threads": a.threads, "networks": networks(a.repeats), "decisions": []}
    runs = [(preset("cpu", levels=lv), s) for lv in ("L123", "L12", "L1") for s in (1, 50)]
    runs += [(preset("cpu", variant="lookahead"), s) for s in (1, 50)]
    runs += [(preset("cpu", variant="deictic", grid=(int(g),)), 1) for g in a.deictic.split(",")]
    for cfg, scenes in runs:
        big = cfg.grid and cfg.grid[0] >= 32
        r = decision(cfg, scenes, 1 if big else max(2, a.repeats // (3 if cfg.levels == "L1" else 1)))
        out["decisions"].append(r)
        print(f"{r['agent']:32s} {scenes:3d} scene(s): {r['values_per_decision']:8,d} values, "
              f"{r['images_per_decision']:8,d} images per decision: {r['ms_per_decision_per_scene']:10.2f} ms per "
              f"decision per scene", flush=True)
    base = next(r for r in out["decisions"] if r["agent"] == "standard L123" and r["scenes"] == 1)
    for r in out["decisions"]:
        r["vs_standard_L123"] = r["ms_per_decision_per_scene"] / base["ms_per_decision_per_scene"]
    print("relative to standard L123, one scene: " + ", ".join(
        f"{r['agent']} x{r['vs_standard_L123']:.1f}" for r in out["decisions"] if r["scenes"] == 1))
    if a.json:
        with open(a.json, "w") as f:
            json.dump(out, f, indent=2)


if __name__ == "__main__":
    main()
