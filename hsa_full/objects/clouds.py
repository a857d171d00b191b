"""Scene clouds: the object set's surface samples moved to each slot's pose (bottles, 6-DoF)."""
from __future__ import annotations

from numba import njit


@njit(cache=True)
def build_cloud(points, normals, start, obj, present, rot, pos, out_p, out_n, out_start) -> int:
    """World cloud of one scene: each present slot's points and normals, in slot order.

    Slot ``k`` owns ``out_p[out_start[k]:out_start[k + 1]]`` (empty when absent); returns the count.
    """
    m = 0
    for k in range(obj.shape[0]):
        out_start[k] = m
        if present[k]:
            o = obj[k]
            R = rot[k]
            for i in range(start[o], start[o + 1]):
                for a in range(3):
                    out_p[m, a] = pos[k, a] + R[a, 0] * points[i, 0] + R[a, 1] * points[i, 1] + R[a, 2] * points[i, 2]
                    out_n[m, a] = R[a, 0] * normals[i, 0] + R[a, 1] * normals[i, 1] + R[a, 2] * normals[i, 2]
                m += 1
    out_start[obj.shape[0]] = m
    return m
