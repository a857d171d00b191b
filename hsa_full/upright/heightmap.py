"""The analytic height map of upright objects: the top-down sense image computed from the object table.

The original's shortcut for upright objects: the top-down channel of :func:`hsa_full.core.sense.sense`
computed from the object table (:mod:`hsa_full.upright.scene`) instead of a cloud, each object a solid
column ``[z, z + top(x, y)]`` sampled at pixel centres; a column reaching above the crop reads 1 (the
solid fills the crop to its top face, the original's saturation), the table is a solid below
``image_table_z``.  Both agree on pixels covered by one top face or by bare table inside the crop
(``tests/full/test_full_sense.py``).

Array layouts (all C-contiguous): ``objs (S, N, N_FIELDS)`` float64, ``scene_of (K,)`` int64,
``centres (K, 3)`` and ``sizes (K, 3)`` float64, output ``(K, n_x, n_y)`` float32, row ``i`` = world x.
"""
from __future__ import annotations

import math

from numba import njit

from . import shapes
from .scene import KIND, PRESENT, PRM, X, Y, YAW, Z


@njit(cache=True)
def analytic_heightmap(objs, cx, cy, cz, W, V, D, image_table_z, square, out) -> None:
    """Top-down height map of one scene's object table into ``out (n_x, n_y)`` (see the module doc)."""
    nx, ny = out.shape
    px, py = W / nx, V / ny
    x0, y0 = cx - 0.5 * W, cy - 0.5 * V
    zhi = cz + 0.5 * D
    out[:, :] = min(1.0, max(0.0, 0.5 + (image_table_z - cz) / D))
    for o in range(objs.shape[0]):
        if objs[o, PRESENT] <= 0.0:
            continue
        kind = int(objs[o, KIND])
        prm = objs[o, PRM:PRM + shapes.N_PARAMS]
        ox, oy, oz, yaw = objs[o, X], objs[o, Y], objs[o, Z], objs[o, YAW]
        hx, hy, h = shapes.half_extents(kind, prm, yaw)
        if oz > zhi:
            continue
        i0 = max(0, int(math.ceil((ox - hx - x0) / px - 0.5)))
        i1 = min(nx - 1, int(math.floor((ox + hx - x0) / px - 0.5)))
        j0 = max(0, int(math.ceil((oy - hy - y0) / py - 0.5)))
        j1 = min(ny - 1, int(math.floor((oy + hy - y0) / py - 0.5)))
        c, s = math.cos(yaw), math.sin(yaw)
        for i in range(i0, i1 + 1):
            dx = x0 + (i + 0.5) * px - ox
            for j in range(j0, j1 + 1):
                dy = y0 + (j + 0.5) * py - oy
                if square:
                    top = h
                else:
                    top = shapes.column_top(kind, prm, c * dx + s * dy, -s * dx + c * dy)
                    if top < 0.0:
                        continue
                v = min(1.0, max(0.0, 0.5 + (min(oz + top, zhi) - cz) / D))
                if v > out[i, j]:
                    out[i, j] = v


@njit(cache=True)
def analytic_heightmaps(objs, scene_of, centres, sizes, image_table_z, square, out) -> None:
    """:func:`analytic_heightmap` of many crops, possibly of many scenes: crop ``k`` of scene ``scene_of[k]``.

    ``objs (S, N, N_FIELDS)``, ``centres (K, 3)``, ``sizes (K, 3)``, ``out (K, n_x, n_y)`` float32.
    """
    for k in range(out.shape[0]):
        analytic_heightmap(objs[scene_of[k]], centres[k, 0], centres[k, 1], centres[k, 2],
                  sizes[k, 0], sizes[k, 1], sizes[k, 2], image_table_z, square, out[k])
