"""Scenes of bottles on coasters as pose arrays, their seeded generation and height maps of their clouds.

A batch of ``B`` scenes holds ``N = n_bottles + n_coasters + n_clutter`` object **slots** per scene
(bottles first, then coasters, then clutter blocks):

=========== ======================= ==================================================================
array       dtype, shape            meaning
=========== ======================= ==================================================================
``obj``     int64 (B, N)            object of the merged set (:func:`object_sets`) in the slot
``present`` bool (B, N)             in the scene (not held, not deleted, not a dropped clutter block)
``rot``     float64 (B, N, 3, 3)    object frame -> world rotation
``pos``     float64 (B, N, 3)       world position of the object frame's origin
``link``    int64 (B, N)            a bottle: slot of the coaster it stands on; a coaster: slot of its
                                    bottle; else -1
=========== ======================= ==================================================================

Generation follows the authors' rules (docs/bottles.md): bottles drawn without replacement from
the allowed families, each ``Rz(r3) Ry(r2) Rz(r1)`` with ``r1`` a multiple of 90 degrees, ``r2 = 90``
degrees (lying) with probability ``1 - p_upright`` else 0, ``r3`` uniform; resting with its lowest
point ``spawn_gap`` above the table; then coasters (identity rotation), then clutter blocks (random
yaw).  Positions are uniform in the workspace, redrawn up to ``placement_tries`` times until the
object's footprint overlaps no earlier one (the last draw is kept); a clutter block gets
``clutter_tries`` and is dropped when all overlap.  Footprints are the xy rectangles of the
objects' rotated bounding boxes (the authors used mesh collisions); overlap is the separating-axis
test of two rectangles.

>>> import numpy as np
>>> from hsa_full.bottles.config import BottlesConfig
>>> cfg = BottlesConfig(set_size=8)
>>> s = new_scenes(np.random.default_rng(0), 2, cfg)
>>> s["obj"].shape, bool(s["present"].all())
((2, 4), True)
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from numba import njit

from ..core.rotations import ry, rz
from ..objects.footprints import box_corners, footprint, footprint_rect, overlap
from ..objects.sets import (BLOCK, BOTTLE, COASTER, FAMILIES, SPACING, ObjectSet, block_set, bottle_set, coaster_set,
                            merge)
from .config import BottlesConfig


@lru_cache(maxsize=4)
def _sets(set_size: int, set_seed: int, coaster_radius, coaster_height, block_side) -> ObjectSet:
    return merge(bottle_set(set_size, set_seed, FAMILIES, SPACING),
                 coaster_set(set_size, set_seed, coaster_radius, coaster_height, SPACING),
                 block_set(set_size, set_seed, block_side, SPACING))


def object_sets(cfg: BottlesConfig) -> ObjectSet:
    """The merged object set of a config (bottles of every family, coasters, blocks), cached per process."""
    return _sets(cfg.set_size, cfg.set_seed, tuple(cfg.coaster_radius), tuple(cfg.coaster_height),
                 tuple(cfg.block_side))


def pools(cfg: BottlesConfig, objects: ObjectSet) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Indices of the bottles (of the config's families), coasters and blocks in ``objects``."""
    fam = [FAMILIES.index(f) for f in cfg.families]
    bottles = np.flatnonzero((objects.kind == BOTTLE) & np.isin(objects.family, fam))
    coasters = np.flatnonzero(objects.kind == COASTER)
    blocks = np.flatnonzero(objects.kind == BLOCK)
    for name, p, n in (("bottles", bottles, cfg.n_bottles), ("coasters", coasters, cfg.n_coasters),
                       ("blocks", blocks, cfg.n_clutter)):
        if p.size < n:
            raise ValueError(f"the object set holds {p.size} {name} of the chosen kind, a scene needs {n}; "
                             f"raise set_size")
    return bottles, coasters, blocks


def sample_scene(rng: np.random.Generator, cfg: BottlesConfig, objects: ObjectSet, pool, out: dict, b: int) -> None:
    """Fill slot arrays ``out[...][b]`` with one new scene drawn from ``rng`` (module doc)."""
    bottles, coasters, blocks = pool
    half = cfg.workspace_xy / 2
    picks = [rng.choice(bottles, cfg.n_bottles, replace=False), rng.choice(coasters, cfg.n_coasters, replace=False),
             rng.choice(blocks, cfg.n_clutter, replace=False) if cfg.n_clutter else np.zeros(0, np.int64)]
    placed: list[np.ndarray] = []
    slot = 0
    for role, ids in enumerate(picks):
        for k in ids:
            if role == 0:
                r1 = rng.integers(0, 4) * math.pi / 2
                r2 = math.pi / 2 if rng.random() >= cfg.p_upright else 0.0
                yaw = rng.uniform(0.0, 2 * math.pi)
                rot = rz(yaw) @ ry(r2) @ rz(r1)
            elif role == 1:
                yaw, rot = 0.0, np.eye(3)
            else:
                yaw = rng.uniform(0.0, 2 * math.pi)
                rot = rz(yaw)
            bbox = objects.bbox[k]
            z = cfg.table_z + cfg.spawn_gap - (box_corners(bbox) @ rot.T)[:, 2].min()
            rect, _ = footprint(bbox, rot, yaw)
            tries = cfg.clutter_tries if role == 2 else cfg.placement_tries
            ok = False
            for _ in range(tries):
                xy = rng.uniform(-half, half, 2)
                poly = footprint_rect(xy, rect, yaw)
                if not any(overlap(poly, q) for q in placed):
                    ok = True
                    break
            keep = ok or role < 2
            if keep:
                placed.append(poly)
            out["obj"][b, slot] = k
            out["present"][b, slot] = keep
            out["rot"][b, slot] = rot
            out["pos"][b, slot] = (xy[0], xy[1], z)
            out["link"][b, slot] = -1
            slot += 1


def empty_scenes(n: int, cfg: BottlesConfig) -> dict:
    N = cfg.n_objects
    return {"obj": np.zeros((n, N), np.int64), "present": np.zeros((n, N), np.bool_),
            "rot": np.tile(np.eye(3), (n, N, 1, 1)), "pos": np.zeros((n, N, 3)), "link": np.full((n, N), -1, np.int64)}


def new_scenes(rng: np.random.Generator, n: int, cfg: BottlesConfig) -> dict:
    """``n`` scenes (slot arrays of the module doc) drawn in order from ``rng``."""
    objects = object_sets(cfg)
    pool = pools(cfg, objects)
    out = empty_scenes(n, cfg)
    for b in range(n):
        sample_scene(rng, cfg, objects, pool, out, b)
    return out


@njit(cache=True)
def cloud_heightmap(cloud, count, cx, cy, cz, yaw, W, D, table_z, out) -> None:
    """Top-down height map of a cloud in a crop ``W x W x D`` at ``(cx, cy, cz)`` turned by ``yaw`` about z.

    The authors' rule with this project's pixel pitch: points in the crop frame with ``|x|, |y| <= W/2``
    and ``|z| <= D/2`` fall in pixel ``floor((x + W/2) P / W)`` (rows x, columns y; clamped); a pixel
    holds the largest ``(z + D/2) / D`` of its points, starting from the table's value
    ``clip((table_z - cz + D/2) / D, 0, 1)``; then a 3 x 3 maximum filter (edges: the window inside).
    """
    P = out.shape[0]
    c, s = math.cos(yaw), math.sin(yaw)
    base = min(1.0, max(0.0, (table_z - cz + D / 2) / D))
    raw = np.full((P, P), base, np.float32)
    hw, hd = W / 2, D / 2
    scale = P / W
    for p in range(count):
        dx, dy, dz = cloud[p, 0] - cx, cloud[p, 1] - cy, cloud[p, 2] - cz
        if dz < -hd or dz > hd:
            continue
        x = c * dx + s * dy
        if x < -hw or x > hw:
            continue
        y = -s * dx + c * dy
        if y < -hw or y > hw:
            continue
        i = min(P - 1, int((x + hw) * scale))
        j = min(P - 1, int((y + hw) * scale))
        v = (dz + hd) / D
        if v > raw[i, j]:
            raw[i, j] = v
    for i in range(P):
        for j in range(P):
            m = raw[i, j]
            for a in range(max(0, i - 1), min(P, i + 2)):
                for b in range(max(0, j - 1), min(P, j + 2)):
                    if raw[a, b] > m:
                        m = raw[a, b]
            out[i, j] = m


@njit(cache=True)
def cloud_heightmaps(clouds, counts, scene_of, centres, yaws, sizes, table_z, out) -> None:
    """:func:`cloud_heightmap` for many crops: crop ``k`` of scene ``scene_of[k]`` into ``out[k]``."""
    for k in range(scene_of.shape[0]):
        b = scene_of[k]
        cloud_heightmap(clouds[b], counts[b], centres[k, 0], centres[k, 1], centres[k, 2], yaws[k], sizes[k, 0],
                  sizes[k, 2], table_z, out[k])
