"""Benchmark: the cost of symmetry augmentation per training step (``--set symmetry=...``), A/B in one process.

Run on demand: ``python benchmarks/bench_symmetry.py [--rounds 3] [--json FILE]``.

For the networks of the ``cpu`` presets of upright pegs (``d2``) and of bottles (``d4``), float32, one torch
thread: an agent whose lists hold 2,000 random experiences per network (the step cost does not depend on the
list's length), and training rounds of 20 minibatches of 64 per network, alternately without and with
augmentation (the same networks in both arms).  Reports CPU milliseconds per minibatch step (over every network
of a round) and their ratio, with the load average beside them (the machine is shared: read the ratio).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import time

import numpy as np
import torch

from hsa_full.agents.agent import Timers, make_agent
from hsa_full.agents.config import preset


def _agent(cfg):
    levels, world = cfg.hsa_levels(), cfg.world_class()
    ag = make_agent(cfg, levels, cfg.world_config().tmax, torch.device("cpu"), torch.Generator().manual_seed(0),
                    channels=world.channels)
    rng = np.random.default_rng(0)
    for lv in range(levels.n_levels):
        for h in (0, 1):
            r = ag.replay[lv][h]
            n = 2000
            s = r.add(rng.random((n, r.images.shape[1], levels.image_px, levels.image_px), np.float32),
                      rng.integers(0, levels.n_actions(lv, bool(h)), n))
            r.set_targets(s, rng.random(n).astype(np.float32))
    return ag


def bench(domain: str, symmetry: str, rounds: int) -> dict:
    cfg = preset("cpu", domain=domain, precision="float32", min_experiences=0, max_experiences=2000, train_every=50,
                 steps_per_round=20)
    plain = _agent(cfg)
    aug = _agent(dataclasses.replace(cfg, symmetry=symmetry))
    aug.nets, aug.opts = plain.nets, plain.opts       # the same networks in both arms
    cpu = {"none": [], symmetry: []}
    steps = {"none": 0, symmetry: 0}
    rng = np.random.default_rng(1)
    for i in range(2 * rounds + 1):
        name, ag = (("none", plain), (symmetry, aug))[i % 2]
        t0 = time.process_time()
        out = ag.train_round(rng, Timers())
        if i:   # the first round warms up
            cpu[name].append(time.process_time() - t0)
            steps[name] += int(out[..., 2].sum())
    per = {k: sum(v) / steps[k] for k, v in cpu.items()}
    return {"domain": domain, "symmetry": symmetry, "ms_per_step_none": 1e3 * per["none"],
            f"ms_per_step_{symmetry}": 1e3 * per[symmetry], "ratio": per[symmetry] / per["none"],
            "steps_per_arm": steps["none"], "load_avg_1min": os.getloadavg()[0]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3, help="training rounds per arm (default 3)")
    ap.add_argument("--json", default=None, help="also write the rows to this JSON file")
    a = ap.parse_args()
    torch.set_num_threads(1)
    rows = [bench("upright", "d2", a.rounds), bench("bottles", "d4", a.rounds)]
    for r in rows:
        print(f"{r['domain']:8s} symmetry {r['symmetry']}: {r['ms_per_step_none']:.2f} ms per step without, "
              f"{r['ms_per_step_' + r['symmetry']]:.2f} with: ratio {r['ratio']:.3f} "
              f"({r['steps_per_arm']} steps per arm, CPU time, load {r['load_avg_1min']:.1f})")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
