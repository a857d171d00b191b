"""Speed of the continuous world: sense images, the depth camera and whole episodes.

Run on demand (not a test):  ``.venv/bin/python benchmarks/bench_sense.py [--out results/bench_sense.json]``

Each figure is the median over ``--repeats`` timed batches after a warm-up call (so numba compile
time is excluded); the machine and its load are part of the result, so compare ratios within one run.
"""
from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import numpy as np

from analysis.results import write_json
from hsa_full.core.rotations import transform
from hsa_full.core.sense import sense_many
from hsa_full.upright.camera import DepthCamera, capture
from hsa_full.upright.config import WorldConfig
from hsa_full.upright.env import UprightPegsEnv
from hsa_full.upright.expert import expert_actions
from hsa_full.upright.heightmap import analytic_heightmaps
from hsa_full.upright.scene import new_scenes, scene_cloud
from hsa_full.upright.world import Batch


def per_call_us(fn, calls: int, repeats: int) -> np.ndarray:
    """``[median, min]`` microseconds per call over ``repeats`` batches of ``calls``."""
    fn()
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        ts.append((time.perf_counter() - t0) / calls)
    return np.array([np.median(ts), np.min(ts)]) * 1e6


def cloud_of(n_points: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A scene's complete cloud (2 mm surfaces + table) subsampled to exactly ``n_points``."""
    rng = np.random.default_rng(seed)
    objs = new_scenes(rng, 1, WorldConfig())[0]
    pts, _, _ = scene_cloud(objs, 0.0015, table_half=0.18)
    idx = rng.choice(len(pts), n_points, replace=len(pts) < n_points)
    return objs, np.ascontiguousarray(pts[idx])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--points", type=int, default=30_000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--out", default=None, help="write the figures and config as JSON here")
    a = ap.parse_args()

    objs, pts = cloud_of(a.points, a.seed)
    starts = np.array([0, len(pts)], np.int64)
    res: dict = {"config": vars(a) | {"image_px": 64, "machine": platform.machine(), "cpus": os.cpu_count(),
                                      "python": platform.python_version()}, "us": {}}
    us = res["us"]
    crops = {"workspace crop 36x36x13.75 cm": (0.0, 0.0, 0.06875, 0.36, 0.1375),
             "level-2 crop 9x9x23.75 cm": (float(objs[0, 3]), float(objs[0, 4]), 0.05, 0.09, 0.2375)}
    for label, (x, y, z, w, d) in crops.items():
        for K in (1, 64):
            out = np.empty((K, 1, 64, 64), np.float32)
            poses = np.ascontiguousarray(np.broadcast_to(transform(np.eye(3), (x, y, z)), (K, 4, 4)))
            sizes = np.tile([w, w, d], (K, 1))
            so = np.zeros(K, np.int64)
            t = per_call_us(lambda: sense_many(pts, starts, so, poses, sizes, out), max(1, 200 // K), a.repeats)
            us[f"cloud sense, {a.points} points, {label}, batch {K}, per image"] = t / K
            hm = np.empty((K, 64, 64), np.float32)
            cen = np.ascontiguousarray(poses[:, :3, 3])
            o3 = objs[None]
            t = per_call_us(lambda: analytic_heightmaps(o3, so, cen, sizes, 0.0, False, hm), max(1, 2000 // K), a.repeats)
            us[f"analytic height map, {label}, batch {K}, per image"] = t / K
    us["depth camera 256x256 rays, 4 objects"] = per_call_us(lambda: capture(objs, DepthCamera()), 5, a.repeats)

    for name in ("L1", "L12", "L123"):
        env = UprightPegsEnv(name)
        rng = np.random.default_rng(a.seed)
        n_act = env.action_space.n

        def episode():
            env.reset(seed=int(rng.integers(2**31)))
            done = False
            while not done:
                done = env.step(int(rng.integers(n_act)))[2]

        us[f"gym env episode ({name}, random actions, {4 * env.levels.L} steps)"] = per_call_us(episode, 20, a.repeats)
        w = Batch(64, name)

        def batch_episode():
            w.reset(rng)
            while not w.done.all():
                w.step(rng.integers(0, n_act, 64))

        us[f"Batch(64) episode ({name}, random actions), per scene"] = per_call_us(batch_episode, 5, a.repeats) / 64

        def expert_episode():
            w.reset(rng)
            while not w.done.all():
                w.step(expert_actions(w))

        us[f"Batch(64) episode ({name}, scripted expert incl. its planning), per scene"] = \
            per_call_us(expert_episode, 1, 3) / 64

    width = max(map(len, us))
    print(f"{'what':<{width}}  {'median us':>10} {'min us':>10}")
    for k, v in us.items():
        print(f"{k:<{width}}  {v[0]:10.1f} {v[1]:10.1f}")
        us[k] = {"median_us": float(v[0]), "min_us": float(v[1])}
    if a.out:
        write_json(Path(a.out), res)


if __name__ == "__main__":
    main()
