"""The parallel-jaw hand in any 6-DoF pose, and the authors' point-cloud grasp checks (bottles, 6-DoF).

A hand pose is a rotation ``R`` (3x3; columns = hand x "axis", the finger-thickness direction;
hand y "binormal", the closing direction; hand z = -approach) and a centre ``c`` (3,).  A world
point ``p`` has hand coordinates ``q = R^T (p - c)``.  A top-down grasp with yaw ``theta`` is
``R = rz(theta)`` (:mod:`hsa_full.core.rotations`): hand z is world +z, the hand approaches along
world -z and the fingertips sit 0.0375 below the centre.

The hand is three boxes (centre, half-extents; hand frame, metres):

=========== ======================= =========================
box         centre                  half-extents
=========== ======================= =========================
palm        (0, 0, +0.0425)         (0.005, 0.0525, 0.005)
finger -y   (0, -0.0475, 0)         (0.005, 0.005, 0.0375)
finger +y   (0, +0.0475, 0)         (0.005, 0.005, 0.0375)
closing     (0, 0, 0)               (0.005, 0.0425, 0.0375)
=========== ======================= =========================

* :func:`hand_collides` - a scene point strictly inside a hand box, or a box corner below the table;
* :func:`count_in_closing` - points of one object in the (closed) closing region;
* :func:`antipodal` - the authors' antipodal rule on one object's points and outward normals:
  extreme-y bands of :data:`CONTACT_WIDTH`, normals within :data:`GRASP_CONE` of the closing
  direction, and a left/right contact pair closer than :data:`MAX_ANTIPODAL_DIST` in hand (x, z).

A 6 cm ring grasped from above passes; pushed 2 cm along hand x it does not:

>>> import numpy as np
>>> from hsa_full.core.rotations import rz
>>> a = np.linspace(0.0, 2.0 * np.pi, 96, endpoint=False)
>>> n = np.stack([np.cos(a), np.sin(a), np.zeros_like(a)], axis=1)
>>> pts = 0.03 * n + [0.0, 0.0, 0.05]
>>> R, c = rz(0.3), np.array([0.0, 0.0, 0.05])
>>> bool(hand_collides(pts, R, c, 0.0)), int(count_in_closing(pts, R, c)) > 0
(False, True)
>>> bool(antipodal(pts, n, R, c, GRASP_CONE, CONTACT_WIDTH, MAX_ANTIPODAL_DIST))
True
>>> bool(antipodal(pts, n, R, c + 0.02 * R[:, 0], GRASP_CONE, CONTACT_WIDTH, MAX_ANTIPODAL_DIST))
False
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

PALM = np.array([[0.0, 0.0, 0.0425], [0.005, 0.0525, 0.005]])
"""Palm box: ``[centre, half-extents]`` in the hand frame (m)."""
FINGER_L = np.array([[0.0, -0.0475, 0.0], [0.005, 0.005, 0.0375]])
"""Finger on the -y side (the "left" contacts face it)."""
FINGER_R = np.array([[0.0, 0.0475, 0.0], [0.005, 0.005, 0.0375]])
"""Finger on the +y side."""
HAND_BOXES = np.ascontiguousarray(np.stack([PALM, FINGER_L, FINGER_R]), dtype=np.float64)
"""``(3, 2, 3)``: [palm, finger -y, finger +y][centre, half-extents][x, y, z]."""
CLOSING = np.array([0.005, 0.0425, 0.0375])
"""Half-extents of the closing region (centred on the hand centre; closed box)."""
_LO = np.round(HAND_BOXES[:, 0] - HAND_BOXES[:, 1], 12)
_HI = np.round(HAND_BOXES[:, 0] + HAND_BOXES[:, 1], 12)
# box faces as ``[box][xyz]`` lower/upper bounds, rounded so that they equal the decimal literals
# (e.g. 0.0425, not 0.0475 - 0.005): a point exactly on a face is exactly "touching".

GRASP_CONE = math.radians(15.0)
"""Friction-cone half-angle of the antipodal rule (rad)."""
CONTACT_WIDTH = 0.01
"""Width of the extreme-y contact bands (m)."""
MAX_ANTIPODAL_DIST = 0.01
"""A left and a right contact must be closer than this in the hand (x, z) plane (m)."""


@njit(cache=True)
def to_hand(points: np.ndarray, R: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Hand coordinates ``q = R^T (p - c)`` of world points ``(M, 3)``."""
    m = points.shape[0]
    out = np.empty((m, 3))
    for i in range(m):
        dx, dy, dz = points[i, 0] - c[0], points[i, 1] - c[1], points[i, 2] - c[2]
        for j in range(3):
            out[i, j] = R[0, j] * dx + R[1, j] * dy + R[2, j] * dz
    return out


@njit(cache=True)
def hand_collides(points: np.ndarray, R: np.ndarray, c: np.ndarray, table_z: float) -> bool:
    """Whether a point ``(M, 3)`` lies strictly inside a hand box, or a box corner is below ``table_z``.

    ``points`` is the whole scene's cloud (world frame).  Touching a face is not a collision.
    """
    nb = HAND_BOXES.shape[0]
    # lowest corner of each box: centre height minus the half-extents projected on world z
    for b in range(nb):
        zc = c[2]
        reach = 0.0
        for j in range(3):
            zc += R[2, j] * HAND_BOXES[b, 0, j]
            reach += abs(R[2, j]) * HAND_BOXES[b, 1, j]
        if zc - reach < table_z:
            return True
    # the union of the boxes lies in |x| < 0.005, |y| < 0.0525, -0.0375 < z < 0.0475
    for i in range(points.shape[0]):
        dx, dy, dz = points[i, 0] - c[0], points[i, 1] - c[1], points[i, 2] - c[2]
        qx = R[0, 0] * dx + R[1, 0] * dy + R[2, 0] * dz
        if not abs(qx) < 0.005:
            continue
        qy = R[0, 1] * dx + R[1, 1] * dy + R[2, 1] * dz
        if not abs(qy) < 0.0525:
            continue
        qz = R[0, 2] * dx + R[1, 2] * dy + R[2, 2] * dz
        for b in range(nb):
            if (_LO[b, 0] < qx < _HI[b, 0] and _LO[b, 1] < qy < _HI[b, 1] and _LO[b, 2] < qz < _HI[b, 2]):
                return True
    return False


@njit(cache=True)
def count_in_closing(points: np.ndarray, R: np.ndarray, c: np.ndarray) -> int:
    """Number of points ``(M, 3)`` in the closed closing region ``|q| <= CLOSING`` (per axis)."""
    hx, hy, hz = CLOSING[0], CLOSING[1], CLOSING[2]
    n = 0
    for i in range(points.shape[0]):
        dx, dy, dz = points[i, 0] - c[0], points[i, 1] - c[1], points[i, 2] - c[2]
        qx = R[0, 0] * dx + R[1, 0] * dy + R[2, 0] * dz
        if not abs(qx) <= hx:
            continue
        qy = R[0, 1] * dx + R[1, 1] * dy + R[2, 1] * dz
        if not abs(qy) <= hy:
            continue
        qz = R[0, 2] * dx + R[1, 2] * dy + R[2, 2] * dz
        if abs(qz) <= hz:
            n += 1
    return n


@njit(cache=True)
def antipodal(points: np.ndarray, normals: np.ndarray, R: np.ndarray, c: np.ndarray, cone: float,
              width: float, max_dist: float) -> bool:
    """The authors' antipodal test on ONE object's surface points and outward normals (world frame).

    Crop to the closing region; ``ymin``/``ymax`` are the extreme hand-y of the cropped points.
    Left contacts have ``y <= ymin + width`` and ``-n_y >= cos(cone)``, right contacts
    ``y >= ymax - width`` and ``n_y >= cos(cone)`` (``n_y``: hand-y component of the normal).
    True iff some right contact has a left contact closer than ``max_dist`` in hand (x, z).
    """
    m = points.shape[0]
    hx, hy, hz = CLOSING[0], CLOSING[1], CLOSING[2]
    xs = np.empty(m)
    ys = np.empty(m)
    zs = np.empty(m)
    ny = np.empty(m)
    k = 0
    ymin, ymax = np.inf, -np.inf
    for i in range(m):
        dx, dy, dz = points[i, 0] - c[0], points[i, 1] - c[1], points[i, 2] - c[2]
        qx = R[0, 0] * dx + R[1, 0] * dy + R[2, 0] * dz
        if not abs(qx) <= hx:
            continue
        qy = R[0, 1] * dx + R[1, 1] * dy + R[2, 1] * dz
        if not abs(qy) <= hy:
            continue
        qz = R[0, 2] * dx + R[1, 2] * dy + R[2, 2] * dz
        if not abs(qz) <= hz:
            continue
        xs[k], ys[k], zs[k] = qx, qy, qz
        ny[k] = R[0, 1] * normals[i, 0] + R[1, 1] * normals[i, 1] + R[2, 1] * normals[i, 2]
        ymin = min(ymin, qy)
        ymax = max(ymax, qy)
        k += 1
    if k == 0:
        return False
    cos_cone = math.cos(cone)
    lx = np.empty(k)
    lz = np.empty(k)
    nl = 0
    has_right = False
    for i in range(k):
        if ys[i] <= ymin + width and -ny[i] >= cos_cone:
            lx[nl], lz[nl] = xs[i], zs[i]
            nl += 1
        if ys[i] >= ymax - width and ny[i] >= cos_cone:
            has_right = True
    if nl == 0 or not has_right:
        return False
    d2max = max_dist * max_dist
    for i in range(k):
        if ys[i] >= ymax - width and ny[i] >= cos_cone:
            for j in range(nl):
                ex, ez = xs[i] - lx[j], zs[i] - lz[j]
                if ex * ex + ez * ez < d2max:
                    return True
    return False
