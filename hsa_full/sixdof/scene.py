"""Scenes of 6-DoF pick-place as slot arrays, their seeded generation and complete clouds.

A batch of ``B`` scenes of a :class:`~hsa_full.sixdof.config.SixdofConfig` holds ``S = cfg.n_slots``
object slots per scene: ``n_max`` slots for the task's objects (blocks, mugs or bottles), then, in a
bottles scene, ``n_coasters`` coaster slots.  A scene of ``n < n_max`` objects leaves the last
object slots absent.

=========== ======================= ==================================================================
array       dtype, shape            meaning
=========== ======================= ==================================================================
``obj``     int64 (B, S)            object of the task's set (:func:`task_objects`) in the slot
``present`` bool (B, S)             in the scene
``rest``    int64 (B, S)            which resting pose (:func:`hsa_full.sixdof.rest.rest_poses`), -1 absent
``rot``     float64 (B, S, 3, 3)    object frame -> world rotation: ``Rz(yaw) R_rest``
``pos``     float64 (B, S, 3)       world position of the object frame's origin
=========== ======================= ==================================================================

Generation, per scene: the count ``n ~ U{n_min..n_max}``; ``n`` objects of the config's families
drawn without replacement (then the coasters); each gets a resting pose drawn by its weight, a
uniform yaw, and a centre ``xy ~ N(0, xy_sigma^2)`` per axis truncated to the workspace square,
redrawn up to ``placement_tries`` times until its footprint overlaps none placed before; its lowest
sample rests ``spawn_gap`` above the table.  A footprint is the xy rectangle, in the yaw frame, of the
object's samples in its resting pose; overlap is the bottles domain's separating-axis test.  When an
object cannot be placed the whole scene is drawn again (``scene_tries``), then ValueError.

>>> import numpy as np
>>> from hsa_full.sixdof.config import SixdofConfig
>>> cfg = SixdofConfig(task="bottles", set_size=6)
>>> s = new_scenes(np.random.default_rng(0), 2, cfg)
>>> s["obj"].shape, bool(s["present"][:, 3:].all()), int(s["present"][:, :3].sum(axis=1).min()) >= 1
((2, 6), True, True)
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

from ..core.rotations import rz
from ..objects.clouds import build_cloud
from ..objects.footprints import footprint_rect, overlap
from ..objects.sets import BOTTLE, COASTER, SPACING
from .config import SixdofConfig
from .objects import (BOTTLE_FAMILIES, MUG, MUG_FAMILIES, SixdofSet, block_set, bottle_set, coaster_set, merge, mug_set,
                      object_cloud)
from .rest import rest_poses

class TaskObjects:
    """The object set of a task, the pools scenes draw from, and each object's resting poses (computed once)."""

    def __init__(self, objects: SixdofSet, pool: np.ndarray, coasters: np.ndarray):
        self.objects, self.pool, self.coasters = objects, pool, coasters
        self._rest: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def rest(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Object ``k``'s resting rotations ``(P, 3, 3)``, weights ``(P,)`` and footprints ``(P, 4)``.

        A footprint is ``(lo_x, hi_x, lo_y, hi_y)`` of the rotated samples, before the yaw.
        """
        k = int(k)
        if k not in self._rest:
            R, w = rest_poses(self.objects, k)
            p, _ = object_cloud(self.objects, k)
            rects = []
            for r in R:
                q = p @ r[:2].T
                rects.append([q[:, 0].min(), q[:, 0].max(), q[:, 1].min(), q[:, 1].max()])
            self._rest[k] = (R, w, np.array(rects))
        return self._rest[k]


@lru_cache(maxsize=4)
def _task_objects(task: str, families: tuple, set_size: int, set_seed: int, block_side: tuple,
                  coaster_radius: tuple, coaster_height: tuple) -> TaskObjects:
    if task == "blocks":
        objs = block_set(set_size, set_seed, block_side, SPACING)
        return TaskObjects(objs, np.arange(set_size), np.zeros(0, np.int64))
    if task == "mugs":
        objs = mug_set(set_size, set_seed, MUG_FAMILIES, SPACING)
        fam = [MUG_FAMILIES.index(f) for f in families]
        return TaskObjects(objs, np.flatnonzero((objs.kind == MUG) & np.isin(objs.family, fam)), np.zeros(0, np.int64))
    objs = merge(bottle_set(set_size, set_seed, BOTTLE_FAMILIES, SPACING),
                 coaster_set(set_size, set_seed, coaster_radius, coaster_height, SPACING))
    fam = [BOTTLE_FAMILIES.index(f) for f in families]
    return TaskObjects(objs, np.flatnonzero((objs.kind == BOTTLE) & np.isin(objs.family, fam)),
                       np.flatnonzero(objs.kind == COASTER))


def task_objects(cfg: SixdofConfig) -> TaskObjects:
    """The task's object set (all families; cached per process) and the pools of ``cfg``'s families.

    >>> from hsa_full.sixdof.config import SixdofConfig
    >>> t = task_objects(SixdofConfig(task="mugs", set_size=6, n_max=3))
    >>> len(t.objects), t.pool.tolist()                 # mugs alternate straight, barrel
    (6, [0, 2, 4])
    """
    t = _task_objects(cfg.task, cfg.families, cfg.set_size, cfg.set_seed, cfg.block_side, cfg.coaster_radius,
                      cfg.coaster_height)
    need = cfg.n_max
    if t.pool.size < need or (cfg.task == "bottles" and t.coasters.size < cfg.n_coasters):
        raise ValueError(f"the object set holds {t.pool.size} {cfg.task} of families {cfg.families}, a scene may need "
                         f"{need}; raise set_size")
    return t


def empty_scenes(n: int, cfg: SixdofConfig) -> dict:
    """``n`` scenes with every slot absent."""
    S = cfg.n_slots
    return {"obj": np.zeros((n, S), np.int64), "present": np.zeros((n, S), np.bool_),
            "rest": np.full((n, S), -1, np.int64), "rot": np.tile(np.eye(3), (n, S, 1, 1)), "pos": np.zeros((n, S, 3))}


def _xy(rng: np.random.Generator, cfg: SixdofConfig) -> np.ndarray:
    half = 0.5 * cfg.workspace_xy
    while True:
        xy = rng.normal(0.0, cfg.xy_sigma, 2)
        if abs(xy[0]) <= half and abs(xy[1]) <= half:
            return xy


def _try_scene(rng: np.random.Generator, cfg: SixdofConfig, t: TaskObjects) -> list | None:
    n = int(rng.integers(cfg.n_min, cfg.n_max + 1))
    slots = list(zip(range(n), rng.choice(t.pool, n, replace=False)))
    if cfg.task == "bottles":
        slots += list(zip(range(cfg.n_max, cfg.n_slots), rng.choice(t.coasters, cfg.n_coasters, replace=False)))
    objs = t.objects
    placed, rows = [], []
    for slot, k in slots:
        R, w, rects = t.rest(k)
        j = int(rng.choice(len(w), p=w / w.sum()))
        yaw = rng.uniform(0.0, 2.0 * math.pi)
        rot = rz(yaw) @ R[j]
        p, _ = object_cloud(objs, k)
        z = cfg.table_z + cfg.spawn_gap - (p @ rot[2]).min()
        for _ in range(cfg.placement_tries):
            xy = _xy(rng, cfg)
            poly = footprint_rect(xy, rects[j], yaw)
            if not any(overlap(poly, q) for q in placed):
                break
        else:
            return None
        placed.append(poly)
        rows.append((slot, k, j, rot, (xy[0], xy[1], z)))
    return rows


def sample_scene(rng: np.random.Generator, cfg: SixdofConfig, t: TaskObjects, out: dict, b: int) -> None:
    """Fill ``out[...][b]`` (slot arrays of the module doc) with one new scene drawn from ``rng``."""
    for _ in range(cfg.scene_tries):
        rows = _try_scene(rng, cfg, t)
        if rows is not None:
            break
    else:
        raise ValueError(f"could not place {cfg.task} without overlap in {cfg.scene_tries} scenes; "
                         f"lower n_max or widen workspace_xy / xy_sigma")
    out["present"][b] = False
    out["rest"][b] = -1
    for slot, k, j, rot, pos in rows:
        out["obj"][b, slot], out["present"][b, slot], out["rest"][b, slot] = k, True, j
        out["rot"][b, slot], out["pos"][b, slot] = rot, pos


def new_scenes(rng: np.random.Generator, n: int, cfg: SixdofConfig) -> dict:
    """``n`` scenes (slot arrays of the module doc) drawn in order from ``rng``."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n: must be an integer >= 1, got {n!r}")
    t = task_objects(cfg)
    out = empty_scenes(int(n), cfg)
    for b in range(int(n)):
        sample_scene(rng, cfg, t, out, b)
    return out


def scene_cloud(objects: SixdofSet, scenes: dict, b: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The complete (occlusion-free) world cloud of scene ``b``: points, normals and each point's slot.

    >>> from hsa_full.sixdof.config import SixdofConfig
    >>> cfg = SixdofConfig(set_size=10)
    >>> s = new_scenes(np.random.default_rng(1), 1, cfg)
    >>> p, n, slot = scene_cloud(task_objects(cfg).objects, s, 0)
    >>> bool(abs(p[:, 2].min()) < 1e-12), sorted(set(slot.tolist())) == np.flatnonzero(s["present"][0]).tolist()
    (True, True)
    """
    obj, present = scenes["obj"][b], scenes["present"][b]
    m = int(sum(objects.start[o + 1] - objects.start[o] for o, p in zip(obj, present) if p))
    pts, nrm, start = np.empty((m, 3)), np.empty((m, 3)), np.empty(obj.shape[0] + 1, np.int64)
    build_cloud(objects.points, objects.normals, objects.start, obj, present, np.ascontiguousarray(scenes["rot"][b]),
                np.ascontiguousarray(scenes["pos"][b]), pts, nrm, start)
    return pts, nrm, np.repeat(np.arange(obj.shape[0]), np.diff(start))


def object_points(objects: SixdofSet, scenes: dict, b: int, slot: int) -> tuple[np.ndarray, np.ndarray]:
    """World points and normals of one slot's object.

    >>> from hsa_full.sixdof.config import SixdofConfig
    >>> cfg = SixdofConfig(set_size=10)
    >>> s = new_scenes(np.random.default_rng(1), 1, cfg)
    >>> p, _ = object_points(task_objects(cfg).objects, s, 0, 0)
    >>> p.shape[1]
    3
    """
    p, n = object_cloud(objects, scenes["obj"][b, slot])
    R = scenes["rot"][b, slot]
    return p @ R.T + scenes["pos"][b, slot], n @ R.T
