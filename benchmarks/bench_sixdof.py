"""Speed of 6-DoF sensing: the two-view cloud of a scene and one 60 x 60 x 3 image of it.

Run on demand (not a test):  ``.venv/bin/python benchmarks/bench_sixdof.py [--out results/bench_sixdof.json]``

Per task (``SixdofConfig(task, set_size=--set-size)``, ``--scenes`` scenes of seed 0):

* ``cloud_ms``: :func:`hsa_full.sixdof.camera.sense_scene`, i.e. two 128 x 128 surfel z-buffers,
  back-projection, the 1 m keep box and the per-slot 2 mm voxel grid; ``depth_ms``: one z-buffer alone;
* ``image_us``: one 60 x 60 x 3 image (:func:`~hsa_full.sixdof.camera.crop_image`, with the 3 x 3
  dilation) of the scene's cloud at a 6-DoF pose (9 cm crop centred on an object point, random
  rotation), and ``image_l1_us`` for the level-1 crop (36 cm cube at the origin, every point tested).

Each figure is ``[median, min]`` over the scenes of per-scene medians of ``--repeats`` calls after a warm-up
(numba compile time excluded); the machine's load average is printed beside them: compare within one run.

Success tests (:mod:`hsa_full.sixdof.success`, on each scene's complete samples; ``--parts success`` alone):

* ``grasp_us``: one :func:`~hsa_full.sixdof.success.grasp_test` with the default (sparse) tolerances, a
  top-down hand of random yaw centred over the scene's first object, 1 cm below its top;
* ``place_us``: one :func:`~hsa_full.sixdof.success.place_test` of that object (held as that hand would
  hold it), moved so that its lowest point is 1 cm above the top of a support (another block, a coaster)
  over that support's origin (mugs: above the table, 10 cm aside), i.e. the support search, both heights
  and both collision directions against the whole scene;
* ``geometry_us``: :func:`~hsa_full.sixdof.success.scene_geometry`, the scene's world samples (once per scene).

One overt stage of the world (:class:`hsa_full.sixdof.world.SixdofBatch` of ``--scenes`` scenes; ``--parts world``):

* ``stage_random_ms``: the 6 decisions of a grasp stage (``advance`` + ``observe``: six 60 x 60 x 3 images per
  scene and the grasp test) with random actions (nearly every grasp fails: no re-sensing), for all scenes together;
* ``stage_expert_ms``: the same with :class:`~hsa_full.sixdof.expert.Expert` actions (its planning not timed), so
  every grasp holds and the scene is sensed again without the object; ``observe_ms`` / ``advance_ms`` split it.
  Medians over ``--repeats`` stages (each from the same reset, not timed).
"""
from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import numpy as np

from analysis.results import write_json
from hsa_full.core.rotations import rz
from hsa_full.sixdof.camera import CAMERAS, crop_image, depth_image, sense_scene
from hsa_full.sixdof.config import TASKS, SixdofConfig
from hsa_full.sixdof.scene import new_scenes, task_objects
from hsa_full.sixdof.success import SUPPORT, Grip, grasp_test, place_test, scene_geometry


def _median_call(fn, repeats: int) -> float:
    """Median seconds of ``repeats`` calls of ``fn`` (after one warm-up call)."""
    fn()
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def _rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _success_times(objs, s: dict, a, rng: np.random.Generator) -> dict:
    """Median grasp-test and place-test times per scene (see the module doc)."""
    grasp_t, place_t, geom_t, held = [], [], [], 0
    for b in range(a.scenes):
        geom_t.append(_median_call(lambda: scene_geometry(objs, s, b), a.repeats))
        g = scene_geometry(objs, s, b)
        slots = np.flatnonzero(g.present)
        k = int(slots[0])
        kind = int(objs.kind[g.obj[k]])
        z = g.points[g.start[k]:g.start[k + 1], 2]
        R = rz(rng.uniform(-np.pi, np.pi))
        c = np.array([g.pos[k, 0], g.pos[k, 1], max(z.max() - 0.01, 0.0376)])
        grasp_t.append(_median_call(lambda: grasp_test(objs, g, R, c), 10 * a.repeats))
        held += grasp_test(objs, g, R, c).slot == k
        grip = Grip(k, int(g.obj[k]), R.T @ g.rot[k], R.T @ (g.pos[k] - c))
        # over a support (another block; a coaster) or, for a mug, 10 cm beside it on the table
        sup = [int(j) for j in slots if j != k and objs.kind[g.obj[j]] == SUPPORT.get(kind, -1)]
        if sup:
            xy, top = g.pos[sup[0], :2], float(g.points[g.start[sup[0]]:g.start[sup[0] + 1], 2].max())
        else:
            xy, top = g.pos[k, :2] + [0.1, 0.0], g.table_z
        c2 = c + np.array([xy[0] - g.pos[k, 0], xy[1] - g.pos[k, 1], top + 0.01 - z.min()])
        place_t.append(_median_call(lambda: place_test(objs, g, grip, R, c2), 10 * a.repeats))
    med = lambda t: [float(np.median(t)) * 1e6, float(np.min(t)) * 1e6]   # noqa: E731
    return {"grasp_us": med(grasp_t), "place_us": med(place_t), "geometry_us": med(geom_t), "grasps_held": int(held)}


def _stage_times(task: str, a) -> dict:
    """Median times of one grasp stage (6 levels) of ``a.scenes`` scenes at once (see the module doc)."""
    from hsa_full.sixdof.expert import Expert
    from hsa_full.sixdof.world import SixdofBatch
    w = SixdofBatch(a.scenes, world=SixdofConfig(task=task, set_size=a.set_size))
    out = {}
    for name in ("random", "expert"):
        tot, obs_t, adv_t, rew = [], [], [], []
        rng = np.random.default_rng(1)
        for rep in range(a.repeats + 1):
            w.reset(np.random.default_rng(0))
            ex = Expert(w)
            t_obs = t_adv = 0.0
            for _ in range(w.levels.n_levels):
                act = ex.actions() if name == "expert" else rng.integers(0, 216, w.n_scenes)
                t0 = time.perf_counter()
                w.advance(act)
                t1 = time.perf_counter()
                w.observe()
                t2 = time.perf_counter()
                t_adv, t_obs = t_adv + t1 - t0, t_obs + t2 - t1
            if rep:                                          # the first stage warms up
                tot.append(t_adv + t_obs)
                obs_t.append(t_obs)
                adv_t.append(t_adv)
                rew.append(float(w.rewards.mean()))
        out[f"stage_{name}_ms"] = float(np.median(tot)) * 1e3
        out[f"stage_{name}_observe_ms"] = float(np.median(obs_t)) * 1e3
        out[f"stage_{name}_advance_ms"] = float(np.median(adv_t)) * 1e3
        out[f"stage_{name}_grasp_rate"] = float(np.mean(rew))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", type=int, default=10)
    ap.add_argument("--repeats", type=int, default=11)
    ap.add_argument("--set-size", type=int, default=100)
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--parts", default="sense,success", help="comma-separated: sense, success, world")
    a = ap.parse_args()
    parts = set(a.parts.split(","))
    if not parts or not parts <= {"sense", "success", "world"}:
        ap.error(f"--parts: give sense, success and/or world, got {a.parts!r}")
    rng = np.random.default_rng(0)
    out: dict = {"load_average_1min_start": os.getloadavg()[0]}
    for task in TASKS:
        cfg = SixdofConfig(task=task, set_size=a.set_size)
        objs = task_objects(cfg).objects
        s = new_scenes(np.random.default_rng(0), a.scenes, cfg)
        out[task] = {"objects_per_scene_mean": float(s["present"].sum(axis=1).mean())}
        if "success" in parts:
            out[task].update(_success_times(objs, s, a, rng))
            print(f"{task:8s} grasp test {out[task]['grasp_us'][0]:7.1f} us (min {out[task]['grasp_us'][1]:.1f}), "
                  f"place test {out[task]['place_us'][0]:7.1f} us (min {out[task]['place_us'][1]:.1f}), scene samples "
                  f"{out[task]['geometry_us'][0]:6.1f} us; grasps held {out[task]['grasps_held']}/{a.scenes}; "
                  f"load {os.getloadavg()[0]:.2f}")
        if "world" in parts:
            out[task].update(_stage_times(task, a))
            o = out[task]
            print(f"{task:8s} one grasp stage (6 levels, {a.scenes} scenes): random {o['stage_random_ms']:7.1f} ms "
                  f"(observe {o['stage_random_observe_ms']:.1f}, advance {o['stage_random_advance_ms']:.1f}), expert "
                  f"{o['stage_expert_ms']:7.1f} ms (observe {o['stage_expert_observe_ms']:.1f}, advance "
                  f"{o['stage_expert_advance_ms']:.1f}; grasps held {o['stage_expert_grasp_rate']:.2f}); "
                  f"load {os.getloadavg()[0]:.2f}")
        if "sense" not in parts:
            continue
        cloud_t, depth_t, img_t, l1_t, pts = [], [], [], [], []
        for b in range(a.scenes):
            cloud_t.append(_median_call(lambda: sense_scene(objs, s, b), a.repeats))
            depth_t.append(_median_call(lambda: depth_image(objs, s, b, CAMERAS[0]), a.repeats))
            c = sense_scene(objs, s, b)
            pts.append(len(c.points))
            T = np.eye(4)
            T[:3, :3] = _rotation(rng)
            T[:3, 3] = c.points[rng.choice(np.flatnonzero(c.slot >= 0))]
            img_t.append(_median_call(lambda: crop_image(c.points, T, 0.09), 10 * a.repeats))
            l1_t.append(_median_call(lambda: crop_image(c.points, np.eye(4), 0.36), 10 * a.repeats))
        out[task].update({"cloud_ms": [float(np.median(cloud_t)) * 1e3, float(np.min(cloud_t)) * 1e3],
                          "depth_ms": [float(np.median(depth_t)) * 1e3, float(np.min(depth_t)) * 1e3],
                          "image_us": [float(np.median(img_t)) * 1e6, float(np.min(img_t)) * 1e6],
                          "image_l1_us": [float(np.median(l1_t)) * 1e6, float(np.min(l1_t)) * 1e6],
                          "cloud_points_median": float(np.median(pts))})
        print(f"{task:8s} two-view cloud {out[task]['cloud_ms'][0]:6.2f} ms (min {out[task]['cloud_ms'][1]:.2f}), "
              f"one depth image {out[task]['depth_ms'][0]:5.2f} ms, 60x60x3 image {out[task]['image_us'][0]:6.1f} us "
              f"(9 cm crop; 36 cm: {out[task]['image_l1_us'][0]:6.1f} us), cloud {out[task]['cloud_points_median']:,.0f} "
              f"points; load {os.getloadavg()[0]:.2f}")
    out["load_average_1min_end"] = os.getloadavg()[0]
    out["machine"] = {"cpus": os.cpu_count(), "processor": platform.processor() or platform.machine()}
    print(f"load average (1 min): {out['load_average_1min_start']:.2f} at the start, "
          f"{out['load_average_1min_end']:.2f} at the end; {os.cpu_count()} CPUs")
    if a.out:
        write_json(a.out, out)


if __name__ == "__main__":
    main()
