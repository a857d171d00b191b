"""Speed of bottles on coasters: height maps of scene clouds, move-effect, and a whole decision.

Run on demand (not a test):  ``.venv/bin/python benchmarks/bench_bottles.py [--out results/bench_bottles.json]``

* ``image_*``: one 48 x 48 height map of a scene cloud (points: the scene's own count, reported),
  for the level-1 crop (36 cm, every point tested) and a level-2 crop (10.5 cm);
* ``grasp_check``: the hand collision, closing-region and antipodal tests of one grasp pose;
* ``stage_50``: one overt stage (4 levels: sense + greedy network call per level, then move-effect)
  for 50 scenes in lockstep with the cpu preset's networks (float32, 1 torch thread), per scene;
* ``episode_50``: a whole 4-stage episode per scene, same setting;
* ``train_step_64_ms``: one Adam step on a minibatch of 64 (float32), the mean of a position level's and
  the orientation level's network, per network ``width`` in ``--widths`` (training is ~93 % of a run);
* ``train_round_s``: one training round of the cpu preset's eight networks (79 minibatches each, lists of
  random images), per ``width`` and per count of networks fitted at once (``--threads``, default 1,2).

Each figure is the median (and minimum) over ``--repeats`` after a warm-up (numba compile time
excluded); the machine's load average is recorded beside them: compare ratios within one run.
"""
from __future__ import annotations

import argparse
import os
import platform
from pathlib import Path

import numpy as np
import torch

from analysis.results import write_json
from bench_sense import per_call_us
from hsa_full.agents.config import preset
from hsa_full.agents.nets import adam, bottles_network
from hsa_full.agents.train import Trainer
from hsa_full.bottles.config import BottlesConfig
from hsa_full.bottles.world import BottlesBatch
from hsa_full.core.rotations import rz


def timed(fn, repeats: int, calls: int = 1) -> list[float]:
    """``[median, min]`` seconds per call (bench_sense's rule)."""
    return [float(x) * 1e-6 for x in per_call_us(fn, calls, repeats)]


def train_step_ms(width: float, repeats: int) -> list[float]:
    """``[median, min]`` ms of one Adam step of 64 samples, averaged over a position and an orientation network."""
    g = torch.Generator().manual_seed(0)
    x, y = torch.rand(64, 2, 48, 48, generator=g), torch.rand(64, generator=g)
    got = []
    for net in (bottles_network(2, 216, samples=6, width=width), bottles_network(2, 60, width=width)):
        opt = adam(net, 3e-4, 0.0)

        def step() -> None:
            loss = ((net(x).reshape(64, -1)[:, 0] - y) ** 2).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
        step()
        got.append(timed(step, repeats))
    return [1e3 * (p + o) / 2 for p, o in zip(*got)]


def train_round_s(width: float, workers: int, repeats: int) -> list[float]:
    """``[median, min]`` s of a cpu-preset training round with ``workers`` networks fitted at once."""
    from hsa_full.agents.agent import Timers
    tr = Trainer(preset("cpu", domain="bottles", width=width, n_episodes=50, greedy_from=0, train_every=50), 0)
    ag, rng = tr.agent, np.random.default_rng(0)
    n = ag.cfg.steps_per_round * ag.cfg.batch_size
    for lists in ag.replay:
        for r in lists:
            s = r.add(rng.random((n,) + r.images.shape[1:], np.float32), np.zeros(n, np.int64))
            r.set_targets(s, rng.random(n, np.float32))
    ag.train_round(rng, Timers(), workers)
    return timed(lambda: ag.train_round(rng, Timers(), workers), repeats)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=11)
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--widths", type=lambda t: [float(x) for x in t.split(",")], default=[1.0, 0.5],
                    help="network widths for train_step_64_ms and train_round_s, comma-separated (default 1,0.5)")
    ap.add_argument("--threads", type=lambda t: [int(x) for x in t.split(",")], default=[1, 2],
                    help="networks fitted at once for train_round_s, comma-separated (default 1,2)")
    a = ap.parse_args()
    torch.set_num_threads(1)
    w = BottlesBatch(50, world=BottlesConfig())
    w.reset(np.random.default_rng(0))
    b = int(np.argmax(w.cloud_count))
    out = {"points_in_scene_cloud": int(w.cloud_count[b]), "median_points": float(np.median(w.cloud_count))}
    img = np.empty((1, 48, 48), np.float32)
    c1 = np.array([w.centre]), np.array([w.crops[0]])
    c2 = np.array([w.centre - [0, 0, 0.06]]), np.array([w.crops[1]])
    out["image_level1_us"] = [t * 1e6 for t in timed(lambda: w.render([b], c1[0], c1[1], out=img), a.repeats, 200)]
    out["image_level2_us"] = [t * 1e6 for t in timed(lambda: w.render([b], c2[0], c2[1], out=img), a.repeats, 200)]
    cand = np.array([w.scenes["pos"][b, 0, 0], w.scenes["pos"][b, 0, 1], 0.05])
    out["grasp_check_us"] = [t * 1e6 for t in timed(lambda: w.grasp_check(b, rz(0.3), cand), a.repeats, 200)]

    tr = Trainer(preset("cpu", domain="bottles", n_episodes=50, greedy_from=0, train_every=50), 0)
    tw, ag = tr.world, tr.agent

    def stage() -> None:
        for lv in range(tr.levels.n_levels):
            acts, _ = ag.decide(tw, np.zeros(tw.n_scenes, bool), np.zeros(tw.n_scenes, np.int64), tr.timers)
            tw.step(acts)

    def episode() -> None:
        tw.reset(np.random.default_rng(1))
        for _ in range(tw.world.tmax):
            stage()

    tw.reset(np.random.default_rng(1))
    out["stage_50_ms_per_scene"] = [t * 1e3 / 50 for t in timed(stage, a.repeats)]
    out["episode_50_ms_per_scene"] = [t * 1e3 / 50 for t in timed(episode, max(3, a.repeats // 3))]
    out["train_step_64_ms"] = {str(wd): train_step_ms(wd, a.repeats) for wd in a.widths}
    out["train_round_s"] = {str(wd): {str(k): train_round_s(wd, k, max(3, a.repeats // 3)) for k in a.threads}
                            for wd in a.widths}
    out["load_average_1min"] = os.getloadavg()[0]
    out["machine"] = {"cpus": os.cpu_count(), "processor": platform.processor() or platform.machine(),
                      "torch": torch.__version__, "torch_threads": torch.get_num_threads()}
    for k, v in out.items():
        print(f"{k}: {v}")
    if a.out:
        write_json(a.out, out)


if __name__ == "__main__":
    main()
