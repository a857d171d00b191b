"""Rigid object shapes: the protocol that the scene, sensor, camera and gripper checks call.

Every shape lives in its own **object frame**: origin at the centre of its base, z up, and it is
posed in the world by a translation ``(x, y, z)`` of that origin plus a rotation ``yaw`` about
world z (every shape of the upright domains rests on its base).  A shape is a kind code plus a
row of :data:`N_PARAMS` floats:

=============== ==== =====================================================================
kind             code parameters (object frame, metres)
=============== ==== =====================================================================
``CYLINDER``     0    radius, height                        (pegs, disks, coasters)
``BOX``          1    half length x, half width y, height  (clutter blocks)
``REVOLUTION``   2    body radius Rb, height H, neck radius rn, shoulder start zs, end ze
                      (bottles: r(z) = Rb below zs, a cosine blend to rn on [zs, ze], rn above)
=============== ==== =====================================================================

The protocol (numba functions dispatching on the kind; the rest of ``hsa_full`` calls only these):

* :func:`surface` - surface samples at a chosen spacing with outward unit normals (numpy);
* :func:`inside` - closed inside test of a point;
* :func:`half_extents` - world-axis bounding box half sizes (x, y) and height;
* :func:`column_top` - **height-map footprint**: the shape fills local z in ``[0, top]`` above
  each local (x, y) of its footprint, ``top < 0`` outside it (true of every shape here: none
  overhangs);
* :func:`ray_hit` - first intersection of a ray (depth camera);
* :func:`box_overlap` - whether the open shape meets an open world-axis-aligned box (gripper).

Adding a shape (a lying bottle, a mug) means a new code, its functions below and a branch in each
dispatcher; nothing in the sensor, the camera or the gripper checks changes.

>>> import numpy as np
>>> peg = np.array([0.01, 0.05, 0, 0, 0])            # r = 1 cm, h = 5 cm
>>> bool(inside(CYLINDER, peg, 0.005, 0.0, 0.049)), float(column_top(CYLINDER, peg, 0.0, 0.009))
(True, 0.05)
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

CYLINDER = 0
BOX = 1
REVOLUTION = 2
KINDS = {"cylinder": CYLINDER, "box": BOX, "revolution": REVOLUTION}
N_PARAMS = 5
"""Parameters per shape row."""

_INF = np.inf


# ----------------------------------------------------------------------------------- helpers
@njit(cache=True)
def to_local(x: float, y: float, z: float, ox: float, oy: float, oz: float, yaw: float):
    """World point -> object frame of an object at ``(ox, oy, oz)`` with ``yaw``."""
    c, s = math.cos(yaw), math.sin(yaw)
    dx, dy = x - ox, y - oy
    return c * dx + s * dy, -s * dx + c * dy, z - oz


@njit(cache=True)
def _circle_meets_rect(r: float, x0: float, x1: float, y0: float, y1: float) -> bool:
    """Open disc of radius ``r`` at the origin meets the open rectangle."""
    if x0 >= x1 or y0 >= y1:
        return False
    qx = min(max(0.0, x0), x1)
    qy = min(max(0.0, y0), y1)
    return qx * qx + qy * qy < r * r


@njit(cache=True)
def revolution_radius(prm: np.ndarray, z: float) -> float:
    """Profile r(z) of a surface of revolution (non-increasing in z)."""
    rb, rn, zs, ze = prm[0], prm[2], prm[3], prm[4]
    if z <= zs:
        return rb
    if z >= ze:
        return rn
    s = (z - zs) / (ze - zs)
    return rb + (rn - rb) * 0.5 * (1.0 - math.cos(math.pi * s))


@njit(cache=True)
def _revolution_slope(prm: np.ndarray, z: float) -> float:
    rb, rn, zs, ze = prm[0], prm[2], prm[3], prm[4]
    if z <= zs or z >= ze:
        return 0.0
    s = (z - zs) / (ze - zs)
    return (rn - rb) * 0.5 * math.pi * math.sin(math.pi * s) / (ze - zs)


# ------------------------------------------------------------------------------ dispatchers
@njit(cache=True)
def inside(kind: int, prm: np.ndarray, lx: float, ly: float, lz: float) -> bool:
    """Closed inside test of a point in the object frame."""
    if kind == CYLINDER:
        return 0.0 <= lz <= prm[1] and lx * lx + ly * ly <= prm[0] * prm[0]
    if kind == BOX:
        return abs(lx) <= prm[0] and abs(ly) <= prm[1] and 0.0 <= lz <= prm[2]
    if kind == REVOLUTION:
        if lz < 0.0 or lz > prm[1]:
            return False
        r = revolution_radius(prm, lz)
        return lx * lx + ly * ly <= r * r
    return False


@njit(cache=True)
def height(kind: int, prm: np.ndarray) -> float:
    """Height of the shape (its top-centre is at local ``(0, 0, height)``)."""
    if kind == CYLINDER:
        return prm[1]
    if kind == BOX:
        return prm[2]
    return prm[1]


@njit(cache=True)
def radius(kind: int, prm: np.ndarray) -> float:
    """Radius of the smallest z-axis cylinder holding the shape's footprint."""
    if kind == CYLINDER:
        return prm[0]
    if kind == BOX:
        return math.hypot(prm[0], prm[1])
    return prm[0]


@njit(cache=True)
def half_extents(kind: int, prm: np.ndarray, yaw: float):
    """``(hx, hy, h)``: world-axis bounding box half sizes about the origin, and the height."""
    if kind == BOX:
        c, s = abs(math.cos(yaw)), abs(math.sin(yaw))
        return c * prm[0] + s * prm[1], s * prm[0] + c * prm[1], prm[2]
    r = radius(kind, prm)
    return r, r, height(kind, prm)


@njit(cache=True)
def column_top(kind: int, prm: np.ndarray, lx: float, ly: float) -> float:
    """Top of the solid above local ``(lx, ly)`` (it fills ``[0, top]``), or ``-1`` off the footprint."""
    if kind == CYLINDER:
        return prm[1] if lx * lx + ly * ly <= prm[0] * prm[0] else -1.0
    if kind == BOX:
        return prm[2] if abs(lx) <= prm[0] and abs(ly) <= prm[1] else -1.0
    if kind == REVOLUTION:
        rho = math.sqrt(lx * lx + ly * ly)
        rb, hh, rn, zs, ze = prm[0], prm[1], prm[2], prm[3], prm[4]
        if rho <= rn:
            return hh
        if rho > rb:
            return -1.0
        if rb == rn:
            return hh
        # invert the cosine blend: r(z) = rho on the shoulder
        s = math.acos(min(1.0, max(-1.0, 1.0 - 2.0 * (rho - rb) / (rn - rb)))) / math.pi
        return zs + s * (ze - zs)
    return -1.0


@njit(cache=True)
def _slab(o: float, d: float, lo: float, hi: float, t0: float, t1: float):
    if d == 0.0:
        if o < lo or o > hi:
            return 1.0, 0.0
        return t0, t1
    a, b = (lo - o) / d, (hi - o) / d
    if a > b:
        a, b = b, a
    return max(t0, a), min(t1, b)


@njit(cache=True)
def ray_hit(kind: int, prm: np.ndarray, ox: float, oy: float, oz: float,
            dx: float, dy: float, dz: float) -> float:
    """Smallest ``t > 0`` with ``o + t d`` on the surface (object frame), ``inf`` if none."""
    eps = 1e-12
    best = _INF
    if kind == CYLINDER:
        r, h = prm[0], prm[1]
        a = dx * dx + dy * dy
        if a > 0.0:
            b = 2.0 * (ox * dx + oy * dy)
            c = ox * ox + oy * oy - r * r
            disc = b * b - 4.0 * a * c
            if disc >= 0.0:
                sq = math.sqrt(disc)
                for t in ((-b - sq) / (2.0 * a), (-b + sq) / (2.0 * a)):
                    z = oz + t * dz
                    if t > eps and 0.0 <= z <= h and t < best:
                        best = t
        if dz != 0.0:
            for zc in (0.0, h):
                t = (zc - oz) / dz
                if t > eps and t < best:
                    x, y = ox + t * dx, oy + t * dy
                    if x * x + y * y <= r * r:
                        best = t
        return best
    if kind == BOX:
        t0, t1 = _slab(ox, dx, -prm[0], prm[0], -_INF, _INF)
        t0, t1 = _slab(oy, dy, -prm[1], prm[1], t0, t1)
        t0, t1 = _slab(oz, dz, 0.0, prm[2], t0, t1)
        if t0 > t1:
            return _INF
        if t0 > eps:
            return t0
        return t1 if t1 > eps else _INF
    # generic: march through the bounding box with the inside test, then bisect
    rb, hh = prm[0], prm[1]
    t0, t1 = _slab(ox, dx, -rb, rb, 0.0, _INF)
    t0, t1 = _slab(oy, dy, -rb, rb, t0, t1)
    t0, t1 = _slab(oz, dz, 0.0, hh, t0, t1)
    if t0 > t1:
        return _INF
    n = 400
    step = (t1 - t0) / n
    prev = t0
    was_in = inside(kind, prm, ox + t0 * dx, oy + t0 * dy, oz + t0 * dz)
    if was_in and t0 > eps:          # entered through the bounding box face, which is on the surface
        return t0
    for k in range(1, n + 1):
        t = t0 + k * step
        now_in = inside(kind, prm, ox + t * dx, oy + t * dy, oz + t * dz)
        if now_in != was_in:
            lo, hi = prev, t
            for _ in range(40):
                mid = 0.5 * (lo + hi)
                if inside(kind, prm, ox + mid * dx, oy + mid * dy, oz + mid * dz) == was_in:
                    lo = mid
                else:
                    hi = mid
            return hi if hi > eps else _INF
        prev = t
    return _INF


@njit(cache=True)
def box_overlap(kind: int, prm: np.ndarray, yaw: float,
                x0: float, x1: float, y0: float, y1: float, z0: float, z1: float) -> bool:
    """Open shape meets the open box ``[x0,x1]x[y0,y1]x[z0,z1]`` (world axes, origin at the base)."""
    h = height(kind, prm)
    if not (z0 < h and z1 > 0.0 and z0 < z1):
        return False
    if kind == CYLINDER:
        return _circle_meets_rect(prm[0], x0, x1, y0, y1)
    if kind == REVOLUTION:
        return _circle_meets_rect(revolution_radius(prm, max(z0, 0.0)), x0, x1, y0, y1)
    if kind == BOX:
        # separating axes: world x, world y and the box's own two axes
        a, b = prm[0], prm[1]
        c, s = math.cos(yaw), math.sin(yaw)
        ex, ey = abs(c) * a + abs(s) * b, abs(s) * a + abs(c) * b
        if not (max(-ex, x0) < min(ex, x1) and max(-ey, y0) < min(ey, y1)):
            return False
        for ux, uy, half in ((c, s, a), (-s, c, b)):
            lo, hi = _INF, -_INF
            for px, py in ((x0, y0), (x0, y1), (x1, y0), (x1, y1)):
                p = px * ux + py * uy
                lo, hi = min(lo, p), max(hi, p)
            if not (max(-half, lo) < min(half, hi)):
                return False
        return True
    return False


# ------------------------------------------------------------------------- surface samples
def _disc(radius_: float, spacing: float, z: float, nz: float):
    pts = [np.zeros((1, 3))]
    for rho in np.arange(spacing, radius_ - 0.25 * spacing, spacing):   # the rim ring belongs to the side
        n = max(3, int(round(2 * math.pi * rho / spacing)))
        a = np.arange(n) * 2 * math.pi / n
        pts.append(np.stack([rho * np.cos(a), rho * np.sin(a), np.zeros(n)], 1))
    p = np.concatenate(pts)
    p[:, 2] = z
    nrm = np.zeros_like(p)
    nrm[:, 2] = nz
    return p, nrm


def _grid(u: float, v: float, spacing: float):
    a = np.linspace(-u, u, max(2, int(math.ceil(2 * u / spacing)) + 1))
    b = np.linspace(-v, v, max(2, int(math.ceil(2 * v / spacing)) + 1))
    g = np.stack(np.meshgrid(a, b, indexing="ij"), -1).reshape(-1, 2)
    return g[:, 0], g[:, 1]


def _revolution_side(prm: np.ndarray, spacing: float):
    hh = float(prm[1])
    fine = np.linspace(0.0, hh, 4001)
    r = np.array([revolution_radius(prm, z) for z in fine])
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(fine), np.diff(r)))])
    zs = np.interp(np.linspace(0.0, arc[-1], max(2, int(math.ceil(arc[-1] / spacing)) + 1)), arc, fine)
    pts, nrm = [], []
    for z in zs:
        rho = revolution_radius(prm, z)
        n = max(3, int(round(2 * math.pi * rho / spacing)))
        a = np.arange(n) * 2 * math.pi / n
        slope = _revolution_slope(prm, z)
        v = np.stack([np.cos(a), np.sin(a), np.full(n, -slope)], 1)
        nrm.append(v / np.linalg.norm(v, axis=1, keepdims=True))
        pts.append(np.stack([rho * np.cos(a), rho * np.sin(a), np.full(n, z)], 1))
    return np.concatenate(pts), np.concatenate(nrm)


def surface(kind: int, prm, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Complete surface samples about ``spacing`` apart and their outward unit normals (object frame).

    >>> p, n = surface(CYLINDER, [0.02, 0.05, 0, 0, 0], 0.005)
    >>> p.shape == n.shape, bool(abs(p[:, 2].max() - 0.05) < 1e-12)
    (True, True)
    """
    prm = np.asarray(prm, np.float64)
    if not spacing > 0:
        raise ValueError(f"surface spacing must be > 0, got {spacing}")
    if kind == CYLINDER:
        r, h = float(prm[0]), float(prm[1])
        top, ntop = _disc(r, spacing, h, 1.0)
        bot, nbot = _disc(r, spacing, 0.0, -1.0)
        n = max(3, int(round(2 * math.pi * r / spacing)))
        a = np.arange(n) * 2 * math.pi / n
        zs = np.linspace(0.0, h, max(2, int(math.ceil(h / spacing)) + 1))
        aa, zz = np.meshgrid(a, zs, indexing="ij")
        side = np.stack([r * np.cos(aa).ravel(), r * np.sin(aa).ravel(), zz.ravel()], 1)
        nside = np.stack([np.cos(aa).ravel(), np.sin(aa).ravel(), np.zeros(aa.size)], 1)
        return np.concatenate([top, bot, side]), np.concatenate([ntop, nbot, nside])
    if kind == BOX:
        a, b, h = float(prm[0]), float(prm[1]), float(prm[2])
        faces = []
        u, v = _grid(a, b, spacing)
        for z, nz in ((h, 1.0), (0.0, -1.0)):
            faces.append((np.stack([u, v, np.full(u.size, z)], 1), (0.0, 0.0, nz)))
        u, v = _grid(b, h / 2, spacing)
        for x, nx in ((a, 1.0), (-a, -1.0)):
            faces.append((np.stack([np.full(u.size, x), u, v + h / 2], 1), (nx, 0.0, 0.0)))
        u, v = _grid(a, h / 2, spacing)
        for y, ny in ((b, 1.0), (-b, -1.0)):
            faces.append((np.stack([u, np.full(u.size, y), v + h / 2], 1), (0.0, ny, 0.0)))
        return (np.concatenate([f for f, _ in faces]),
                np.concatenate([np.tile(nv, (f.shape[0], 1)) for f, nv in faces]))
    if kind == REVOLUTION:
        side, nside = _revolution_side(prm, spacing)
        top, ntop = _disc(float(prm[2]), spacing, float(prm[1]), 1.0)
        bot, nbot = _disc(float(prm[0]), spacing, 0.0, -1.0)
        return np.concatenate([top, bot, side]), np.concatenate([ntop, nbot, nside])
    raise ValueError(f"unknown shape kind {kind}; known: {KINDS}")


def check_params(kind: int, prm) -> np.ndarray:
    """Validated parameter row (``N_PARAMS`` floats); ``ValueError`` names the bad value."""
    p = np.zeros(N_PARAMS)
    v = np.asarray(prm, np.float64).ravel()
    p[: v.size] = v
    need = {CYLINDER: ("radius", "height"), BOX: ("half length", "half width", "height"),
            REVOLUTION: ("body radius", "height", "neck radius", "shoulder start", "shoulder end")}
    if kind not in need:
        raise ValueError(f"unknown shape kind {kind}; known: {KINDS}")
    for name, x in zip(need[kind], p):
        if not (math.isfinite(x) and x > 0):
            raise ValueError(f"shape {name} must be positive, got {x}")
    if kind == REVOLUTION and not (p[2] <= p[0] and p[3] < p[4] <= p[1]):
        raise ValueError(f"bottle profile needs neck radius <= body radius and 0 < zs < ze <= H, got {p.tolist()}")
    return p
