"""Stable resting poses of the 6-DoF objects: a quasi-static topple on the surface samples.

**The rule.** An object rests on a horizontal table when the vertical through its centre of mass
meets its *support polygon*, the convex hull of its surface samples that touch the table (those
within :data:`CONTACT` of the lowest one), and that polygon has an area.  :func:`settle` starts
from an orientation, drops the object onto the table and, while the rule fails, tips it about
the point of the support polygon nearest the centre of mass's foot (about an edge or a vertex),
toward that foot, until the next sample touches; it repeats this until the rule holds.  Tipping
lowers the centre of mass, so it ends.  On the samples the polygon of a curved side is a thin strip
between two sampled lines; the result is the rest of the sampled surface (within a sample's
spacing of the smooth one's).

**The starting orientations** (:func:`rest_poses`), each settled, with the authors' draw
frequencies (one of six axis-aligned "face-down" rotations, uniformly):

============ ======================================================== =========================
kind         starts                                                   weights
============ ======================================================== =========================
block        each of the 6 faces down                                 1/6 each
mug          upright; upside-down (on the rim); on its side, on the    1/6, 1/6, 1/3, 1/3
             wall and the handle, rolled either way
             (:func:`side_start`)
bottle       upright; lying (axis horizontal; it rolls or tips onto     1/5, 4/5
             its widest rings)
coaster      upright                                                  1
============ ======================================================== =========================

Bottles are never upside-down (the authors' rule).  Rotations map the object frame to the world
before the scene's random yaw about world z.

>>> from hsa_full.sixdof.objects import block_set
>>> b = block_set(1)
>>> R, w = rest_poses(b, 0)
>>> R.shape, round(float(w.sum()), 9), bool(all(is_stable(b.points, b.com[0], r) for r in R))
((6, 3, 3), 1.0, True)
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit
from scipy.spatial import ConvexHull

from ..objects.sets import BLOCK, BOTTLE, COASTER
from .objects import MUG, SixdofSet, object_cloud

CONTACT = 1e-7
"""Samples within this of the lowest one touch the table (m)."""
MAX_POSES = 6
"""Most resting poses of one object (a block's six faces)."""


@njit(cache=True)
def hull2d(xy: np.ndarray) -> np.ndarray:
    """Convex hull (counter-clockwise, no collinear vertices) of 2-D points (N, 2): vertex indices."""
    n = xy.shape[0]
    order = np.argsort(xy[:, 1], kind="mergesort")              # lexicographic by (x, y): stable sorts
    order = order[np.argsort(xy[order, 0], kind="mergesort")]
    if n < 3:
        return order.copy()
    h = np.empty(2 * n, np.int64)
    m = 0
    for ii in range(n):                                         # lower chain
        i = order[ii]
        while m >= 2:
            a, b = h[m - 2], h[m - 1]
            cr = (xy[b, 0] - xy[a, 0]) * (xy[i, 1] - xy[a, 1]) - (xy[b, 1] - xy[a, 1]) * (xy[i, 0] - xy[a, 0])
            if cr <= 1e-18:
                m -= 1
            else:
                break
        h[m] = i
        m += 1
    low = m + 1
    for ii in range(n - 2, -1, -1):                             # upper chain
        i = order[ii]
        while m >= low:
            a, b = h[m - 2], h[m - 1]
            cr = (xy[b, 0] - xy[a, 0]) * (xy[i, 1] - xy[a, 1]) - (xy[b, 1] - xy[a, 1]) * (xy[i, 0] - xy[a, 0])
            if cr <= 1e-18:
                m -= 1
            else:
                break
        h[m] = i
        m += 1
    return h[:m - 1].copy()


@njit(cache=True)
def polygon_margin(poly: np.ndarray, cx: float, cy: float):
    """Signed distance of ``(cx, cy)`` inside a convex CCW polygon (negative outside) and the nearest boundary point.

    A polygon of one or two vertices (no area) gives ``-distance`` to it.
    """
    n = poly.shape[0]
    best, qx, qy = 1e30, poly[0, 0], poly[0, 1]
    inside = n >= 3
    for i in range(n):
        ax, ay = poly[i, 0], poly[i, 1]
        bx, by = poly[(i + 1) % n, 0], poly[(i + 1) % n, 1]
        ex, ey = bx - ax, by - ay
        L2 = ex * ex + ey * ey
        s = 0.0 if L2 <= 0.0 else min(1.0, max(0.0, ((cx - ax) * ex + (cy - ay) * ey) / L2))
        px, py = ax + s * ex, ay + s * ey
        d = math.hypot(cx - px, cy - py)
        if d < best:
            best, qx, qy = d, px, py
        if n >= 3 and ex * (cy - ay) - ey * (cx - ax) < 0.0:
            inside = False
    return (best if inside else -best), qx, qy


@njit(cache=True)
def _support(points, R, contact):
    """World-rotated samples ``P`` (lowest at z = 0) and the support polygon (CCW vertices, (m, 2))."""
    n = points.shape[0]
    P = np.empty((n, 3))
    for i in range(n):
        for a in range(3):
            P[i, a] = R[a, 0] * points[i, 0] + R[a, 1] * points[i, 1] + R[a, 2] * points[i, 2]
    z0 = P[:, 2].min()
    P[:, 2] -= z0
    sel = np.flatnonzero(P[:, 2] <= contact)
    xy = np.ascontiguousarray(P[sel, :2])
    h = hull2d(xy)
    return P, xy[h]


@njit(cache=True)
def support_margin(points, com, R, contact=CONTACT) -> float:
    """Signed distance (m) of the centre of mass's foot inside the support polygon of rotation ``R``."""
    _, poly = _support(points, R, contact)
    c0 = R[0, 0] * com[0] + R[0, 1] * com[1] + R[0, 2] * com[2]
    c1 = R[1, 0] * com[0] + R[1, 1] * com[1] + R[1, 2] * com[2]
    return polygon_margin(poly, c0, c1)[0]


def is_stable(points: np.ndarray, com: np.ndarray, R: np.ndarray, contact: float = CONTACT) -> bool:
    """The module's rule: the centre of mass's foot lies in a support polygon with an area (on its edge counts).

    >>> from hsa_full.sixdof.objects import block_set
    >>> b = block_set(1)
    >>> c, s = math.cos(math.pi / 4), math.sin(math.pi / 4)
    >>> on_edge = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    >>> is_stable(b.points, b.com[0], np.eye(3)), is_stable(b.points, b.com[0], on_edge)
    (True, False)
    """
    return bool(support_margin(np.ascontiguousarray(points, np.float64), np.asarray(com, np.float64),
                               np.ascontiguousarray(R, np.float64), contact) >= 0.0)


@njit(cache=True)
def _axis_angle(ax, ay, az, th):
    c, s = math.cos(th), math.sin(th)
    C = 1.0 - c
    return np.array([[c + ax * ax * C, ax * ay * C - az * s, ax * az * C + ay * s],
                     [ay * ax * C + az * s, c + ay * ay * C, ay * az * C - ax * s],
                     [az * ax * C - ay * s, az * ay * C + ax * s, c + az * az * C]])


@njit(cache=True)
def settle(points, com, R0, contact=CONTACT, max_steps=400):
    """Topple from rotation ``R0`` until the rule holds (module doc).

    Returns ``(R, margin, steps)``: the rest, the centre of mass's margin in its support polygon (m) and the
    tips it took; ``steps = -1`` if it found none.
    """
    R = R0.copy()
    for step in range(max_steps):
        P, poly = _support(points, R, contact)
        c = R @ com
        margin, qx, qy = polygon_margin(poly, c[0], c[1])
        if margin >= 0.0 and poly.shape[0] >= 3:
            return R, margin, step
        dx, dy = c[0] - qx, c[1] - qy
        L = math.hypot(dx, dy)
        if L < 1e-12:                        # the foot lies on a support without area: tip across it
            if poly.shape[0] >= 2:
                ex, ey = poly[1, 0] - poly[0, 0], poly[1, 1] - poly[0, 1]
                dx, dy = -ey, ex
            else:
                dx, dy = 1.0, 0.0
            L = math.hypot(dx, dy)
        dx, dy = dx / L, dy / L
        ax, ay = -dy, dx                     # axis z x d: the side toward the foot goes down
        best = 10.0
        for i in range(P.shape[0]):
            rx, ry, rz = P[i, 0] - qx, P[i, 1] - qy, P[i, 2]
            B = ax * ry - ay * rx            # z of (axis x r)
            if B < -1e-12:
                th = math.atan2(rz, -B)
                if th > 1e-12 and th < best:
                    best = th
        if best >= 10.0:
            return R, margin, -1
        R = _axis_angle(ax, ay, 0.0, best) @ R
    return R, -1.0, -1


def _rot(axis: str, a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    if axis == "x":
        return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


FACE_DOWN = {"-z": np.eye(3), "+z": _rot("x", math.pi), "+x": _rot("y", math.pi / 2), "-x": _rot("y", -math.pi / 2),
             "+y": _rot("x", -math.pi / 2), "-y": _rot("x", math.pi / 2)}
"""Rotations that turn the named object axis to world down."""

STARTS = {BLOCK: (("-z", "+z", "+x", "-x", "+y", "-y"), (1 / 6,) * 6),
          MUG: (("-z", "+z", "-y", "+y"), (1 / 6, 1 / 6, 1 / 3, 1 / 3)),
          BOTTLE: (("-z", "+x"), (0.2, 0.8)),
          COASTER: (("-z",), (1.0,))}
"""Per kind: the starting faces (:data:`FACE_DOWN` names) of :func:`rest_poses` and their weights."""
POSE_NAMES = {BLOCK: ("-z down", "+z down", "+x down", "-x down", "+y down", "-y down"),
              MUG: ("upright", "upside-down", "side (-y down)", "side (+y down)"),
              BOTTLE: ("upright", "lying"), COASTER: ("upright",)}
"""Per kind: names of the resting poses of :func:`rest_poses`, in order."""


def side_start(points: np.ndarray, radius: float, sign: float) -> np.ndarray:
    """A mug's start on its side: the rotation that lays the line from the wall to the handle on the table.

    The samples ``points`` (mug frame) are projected along the axis; of the edges of their convex hull
    that join the wall (``rho <= radius``) to the handle, the one whose outward normal has y of sign
    ``sign`` is turned to face down, the axis lying along world x.  :func:`settle` then finishes the rest.
    This skips the roll across the thin strips of the sampled wall, each a (false) rest when the handle
    moves the centre of mass less than a strip's width off the axis.  Where the hull's wall vertex lies a
    strip past the smooth tangent, the settle may still roll back by one strip (a few degrees), so that the
    handle hovers up to a millimetre or two above the table.
    """
    xy = np.ascontiguousarray(points[:, :2])
    h = hull2d(xy)
    handle = np.hypot(xy[h, 0], xy[h, 1]) > radius + 1e-4
    best, normal = -1.0, None
    for i in range(h.size):
        j = (i + 1) % h.size
        if handle[i] == handle[j]:
            continue
        e = xy[h[j]] - xy[h[i]]
        n = np.array([e[1], -e[0]]) / np.hypot(*e)                  # outward (the hull is counter-clockwise)
        if n[1] * sign > best:
            best, normal = n[1] * sign, n
    if normal is None or best <= 0:
        raise RuntimeError("no hull edge joins the wall to the handle")
    down = np.array([normal[0], normal[1], 0.0])
    ez = np.array([0.0, 0.0, 1.0])
    return np.stack([ez, np.cross(-down, ez), -down])             # rows: world x, y, z in mug coordinates


def rest_poses(objs: SixdofSet, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Object ``k``'s resting rotations ``(P, 3, 3)`` (object to world, before yaw) and their weights ``(P,)``.

    Each start of :data:`STARTS` (a mug's sides: :func:`side_start`) is settled on the convex hull's samples.

    >>> from hsa_full.sixdof.objects import mug_set
    >>> m = mug_set(1)
    >>> R, w = rest_poses(m, 0)
    >>> len(R), bool(np.allclose(R[0], np.eye(3))), bool(abs(R[2][2] @ [1.0, 0, 0]) > 0.1)  # rolled onto the handle
    (4, True, True)
    """
    kind = int(objs.kind[k])
    if kind not in STARTS:
        raise ValueError(f"object {k}: unknown kind {kind}")
    p, _ = object_cloud(objs, k)
    p = np.ascontiguousarray(p[ConvexHull(p).vertices])         # the rest depends on the hull's vertices only
    names, w = STARTS[kind]
    out = []
    for nm in names:
        if kind == MUG and nm in ("-y", "+y"):
            R0 = side_start(p, float(objs.dims[k, 0]), -1.0 if nm == "-y" else 1.0)
        else:
            R0 = FACE_DOWN[nm]
        R, margin, steps = settle(p, objs.com[k], R0)
        if steps < 0:
            raise RuntimeError(f"object {k}: no rest found from {nm} down")
        out.append(R)
    return np.stack(out), np.array(w, np.float64)


def rest_table(objs: SixdofSet) -> tuple[np.ndarray, np.ndarray]:
    """:func:`rest_poses` of every object: rotations ``(K, MAX_POSES, 3, 3)`` and weights ``(K, MAX_POSES)`` (0 = none).

    >>> from hsa_full.sixdof.objects import bottle_set
    >>> R, w = rest_table(bottle_set(2))
    >>> R.shape, w[0].tolist()
    ((2, 6, 3, 3), [0.2, 0.8, 0.0, 0.0, 0.0, 0.0])
    """
    K = len(objs)
    R = np.tile(np.eye(3), (K, MAX_POSES, 1, 1))
    W = np.zeros((K, MAX_POSES))
    for k in range(K):
        r, w = rest_poses(objs, k)
        R[k, :len(w)], W[k, :len(w)] = r, w
    return R, W
