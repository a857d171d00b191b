"""Scenes as arrays: the object table, seeded generation of upright pegs on disks, and clouds.

A scene is a float64 **object table** ``objs[N, N_FIELDS]``, one row per object; a batch of
scenes is ``objs[B, N, N_FIELDS]``.  Columns:

=========== ===== ======================================================================
column      index meaning
=========== ===== ======================================================================
``KIND``    0     shape code (:mod:`hsa_full.upright.shapes`)
``ROLE``    1     ``PEG`` (graspable) 0, ``DISK`` (place target) 1, ``CLUTTER`` 2
``PRESENT`` 2     1 in the scene, 0 held by the hand or deleted by a failed place
``X Y Z``   3-5   world position of the object's base centre (m)
``YAW``     6     rotation about world z (rad)
``PRM``     7-11  shape parameters (``shapes.N_PARAMS``)
``LINK``    12    a peg: row of the disk it stands on; a disk: row of the peg on it; else -1
=========== ===== ======================================================================

Upright pegs on disks: pegs take rows ``0 .. n_pegs-1``, disks the rows after them.  Generation
draws, for each object in row order, its height then its radius (uniform), then up to
``placement_tries`` xy centres uniform in the workspace until its footprint circle overlaps no
earlier object (``distance < r1 + r2``); the last draw is kept when all fail, as in the original.

>>> from hsa_full.upright.config import WorldConfig
>>> import numpy as np
>>> a = new_scenes(np.random.default_rng(7), 3, WorldConfig())
>>> b = new_scenes(np.random.default_rng(7), 3, WorldConfig())
>>> a.shape, bool((a == b).all()), a[0, :, ROLE].tolist()
((3, 4, 13), True, [0.0, 0.0, 1.0, 1.0])
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from . import shapes
from .config import WorldConfig

KIND, ROLE, PRESENT, X, Y, Z, YAW, PRM, LINK = 0, 1, 2, 3, 4, 5, 6, 7, 12
N_FIELDS = 13
PEG, DISK, CLUTTER = 0, 1, 2
ROLES = {"peg": PEG, "disk": DISK, "clutter": CLUTTER}


def object_row(kind: str, role: str, x: float, y: float, params, z: float = 0.0, yaw: float = 0.0) -> np.ndarray:
    """One validated object-table row, for building scenes by hand.

    >>> object_row("cylinder", "peg", 0.1, 0.0, [0.015, 0.05])[[KIND, ROLE, X, PRM, PRM + 1, LINK]].tolist()
    [0.0, 0.0, 0.1, 0.015, 0.05, -1.0]
    """
    if kind not in shapes.KINDS:
        raise ValueError(f"unknown shape {kind!r}; choose one of {', '.join(shapes.KINDS)}")
    if role not in ROLES:
        raise ValueError(f"unknown role {role!r}; choose one of {', '.join(ROLES)}")
    for name, v in (("x", x), ("y", y), ("z", z), ("yaw", yaw)):
        if not math.isfinite(v):
            raise ValueError(f"object {name} must be finite, got {v}")
    row = np.zeros(N_FIELDS)
    row[KIND], row[ROLE], row[PRESENT] = shapes.KINDS[kind], ROLES[role], 1.0
    row[X], row[Y], row[Z], row[YAW] = x, y, z, yaw
    row[PRM:PRM + shapes.N_PARAMS] = shapes.check_params(shapes.KINDS[kind], params)
    row[LINK] = -1.0
    return row


def scene(rows) -> np.ndarray:
    """Stack rows into an object table, linking each peg that stands on a disk.

    A peg is on a disk when its footprint lies inside the disk's and its bottom touches the disk top.
    """
    objs = np.array(np.stack(list(rows)), np.float64)
    link_resting(objs)
    return objs


def link_resting(objs: np.ndarray) -> None:
    """Set ``LINK`` of pegs standing exactly on a disk (and of those disks)."""
    objs[:, LINK] = -1.0
    for i in np.flatnonzero(objs[:, ROLE] == PEG):
        for k in np.flatnonzero((objs[:, ROLE] == DISK) & (objs[:, LINK] < 0)):
            ri = shapes.radius(int(objs[i, KIND]), objs[i, PRM:PRM + 5])
            rk = shapes.radius(int(objs[k, KIND]), objs[k, PRM:PRM + 5])
            top = objs[k, Z] + shapes.height(int(objs[k, KIND]), objs[k, PRM:PRM + 5])
            if math.hypot(objs[i, X] - objs[k, X], objs[i, Y] - objs[k, Y]) + ri < rk and \
                    abs(objs[i, Z] - top) < 1e-9:
                objs[i, LINK], objs[k, LINK] = k, i
                break


@njit(cache=True)
def _draw_object(rng, objs, row, role, r_lo, r_hi, h_lo, h_hi, half, tries, z0):
    h = rng.uniform(h_lo, h_hi)
    r = rng.uniform(r_lo, r_hi)
    x = y = 0.0
    for _ in range(tries):
        x = rng.uniform(-half, half)
        y = rng.uniform(-half, half)
        ok = True
        for k in range(row):
            dx, dy = x - objs[k, X], y - objs[k, Y]
            if math.sqrt(dx * dx + dy * dy) < r + objs[k, PRM]:
                ok = False
                break
        if ok:
            break
    objs[row, :] = 0.0
    objs[row, KIND] = shapes.CYLINDER
    objs[row, ROLE] = role
    objs[row, PRESENT] = 1.0
    objs[row, X], objs[row, Y], objs[row, Z] = x, y, z0
    objs[row, PRM], objs[row, PRM + 1] = r, h
    objs[row, LINK] = -1.0


@njit(cache=True)
def sample_scene(rng, objs, n_pegs, peg_r, peg_h, disk_r, disk_h, half, tries, z0) -> None:
    """Fill one object table ``objs[n_pegs + n_disks, N_FIELDS]`` from ``rng`` (see the module doc)."""
    for row in range(objs.shape[0]):
        if row < n_pegs:
            _draw_object(rng, objs, row, PEG, peg_r[0], peg_r[1], peg_h[0], peg_h[1], half, tries, z0)
        else:
            _draw_object(rng, objs, row, DISK, disk_r[0], disk_r[1], disk_h[0], disk_h[1], half, tries, z0)


@njit(cache=True)
def sample_rows(rng, objs, rows, n_pegs, peg_r, peg_h, disk_r, disk_h, half, tries, z0) -> None:
    """:func:`sample_scene` for ``objs[rows[0]], objs[rows[1]], ...`` in that order."""
    for b in rows:
        sample_scene(rng, objs[b], n_pegs, peg_r, peg_h, disk_r, disk_h, half, tries, z0)


def sampler_args(cfg: WorldConfig) -> tuple:
    """The constant arguments of :func:`sample_rows` for a config."""
    f = lambda v: np.asarray(v, np.float64)  # noqa: E731
    return (cfg.n_pegs, f(cfg.peg_radius), f(cfg.peg_height), f(cfg.disk_radius), f(cfg.disk_height),
            cfg.workspace_xy / 2, cfg.placement_tries, cfg.table_z + cfg.spawn_gap)


def new_scenes(rng: np.random.Generator, n: int, cfg: WorldConfig) -> np.ndarray:
    """``n`` scenes ``(n, n_objects, N_FIELDS)`` drawn in order from ``rng``."""
    objs = np.zeros((n, cfg.n_objects, N_FIELDS))
    sample_rows(rng, objs, np.arange(n, dtype=np.int64), *sampler_args(cfg))
    return objs


def object_cloud(row: np.ndarray, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """World-frame surface samples and normals of one object-table row."""
    p, n = shapes.surface(int(row[KIND]), row[PRM:PRM + shapes.N_PARAMS], spacing)
    c, s = math.cos(row[YAW]), math.sin(row[YAW])
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return p @ rot.T + row[[X, Y, Z]], n @ rot.T


def scene_cloud(objs: np.ndarray, spacing: float, table_half: float = 0.25, table_z: float = 0.0):
    """Complete cloud of a scene: every present object's surface plus the table top on a square grid.

    Returns ``(points (M, 3), normals (M, 3), ids (M,))`` with ``ids`` the object row, -1 for the
    table.  This is the cloud of the bottles domain (union of complete object clouds); the table
    grid stands in for the table pixels that the original added analytically.
    """
    pts, nrm, ids = [], [], []
    for k in np.flatnonzero(objs[:, PRESENT] > 0):
        p, n = object_cloud(objs[k], spacing)
        pts.append(p)
        nrm.append(n)
        ids.append(np.full(len(p), k))
    if table_half > 0:
        g = np.arange(-table_half, table_half + 1e-12, spacing)
        gx, gy = np.meshgrid(g, g, indexing="ij")
        pts.append(np.stack([gx.ravel(), gy.ravel(), np.full(gx.size, table_z)], 1))
        nrm.append(np.tile([0.0, 0.0, 1.0], (gx.size, 1)))
        ids.append(np.full(gx.size, -1))
    return np.concatenate(pts), np.concatenate(nrm), np.concatenate(ids).astype(np.int64)
