"""Object sets of 6-DoF pick-place: blocks, procedural mugs, bottles and coasters.

Bottles, coasters and blocks are those of :mod:`hsa_full.objects.sets` (same generators, same
2 mm ring or grid samples, same voxel grid), here in the ranges of the 6-DoF tasks: blocks with
sides 2-7 cm (:data:`BLOCK_SIDE`), coasters with radius 3-4.5 cm and height 7-13 mm.  Mugs are new:
an **open body of revolution** about the object z axis (an outer wall, a flat rim, an inner wall and
an inner bottom, :data:`MUG_FAMILIES` give the outer profile) plus a **handle**, a tube swept along
a half-ellipse in the ``y = 0`` plane on the ``+x`` side, its two ends sunk into the wall.

A :class:`SixdofSet` is the bottles :class:`~hsa_full.objects.sets.ObjectSet` with one more
per-object row, ``shape`` (:data:`N_SHAPE` floats): for a mug ``[t, b, rt, x_0..x_{NH-1},
z_0..z_{NH-1}]`` (wall and bottom thickness, handle tube radius, handle centre line as a polyline
in the object's x-z plane); zeros for the other kinds.  Every object frame has z along the axis
and, like a bottle, a mug has its origin on the axis at mid-height (``bbox`` z is ``[-H/2, H/2]``,
opening toward +z).  ``dims`` of a mug is ``(R, R, H)``, ``R`` the widest outer body radius;
``prof_r`` its outer solid radius ``r_o(z)`` at :data:`~hsa_full.objects.sets.NPROF` heights.

Mug surface samples are the union's boundary: the body's rings (outside and inside of the wall,
the rim, the outer and inner bottom) less those inside the handle, and the handle's rings less
those inside the body, through the same 2 mm voxel grid.  Normals point out of the solid (on the
inner wall toward the axis, on the inner bottom up).  Mug ``k`` is drawn from its own generator
``default_rng([seed, 104, k])`` and gets family ``families[k % len(families)]``.

>>> m = mug_set(2, seed=0)
>>> len(m), [MUG_FAMILIES[f] for f in m.family], m.shape.shape == (2, N_SHAPE)
(2, ['straight', 'barrel'], True)
>>> bool(inside(m.kind[0], m.dims[0], m.bbox[0], m.prof_r[0], m.shape[0], 0.0, 0.0, 0.0))   # the cavity
False
>>> z_bottom = -m.dims[0, 2] / 2 + 0.001                                                      # the base
>>> bool(inside(m.kind[0], m.dims[0], m.bbox[0], m.prof_r[0], m.shape[0], 0.0, 0.0, z_bottom))
True
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Sequence

import numpy as np
from numba import njit

from ..objects import sets as bo
from ..objects.sets import BLOCK, BOTTLE, COASTER, NPROF, ObjectSet, voxel_grid

MUG = 3
"""Object kind of a mug (after the bottles kinds ``BOTTLE, COASTER, BLOCK = 0, 1, 2``)."""
KIND_NAMES = {BOTTLE: "bottle", COASTER: "coaster", BLOCK: "block", MUG: "mug"}
MUG_FAMILIES = ("straight", "barrel")
"""Mug profile families: "straight" (a cylinder or a slight flare to the rim) and "barrel" (a wall that
bulges, widest at mid-height)."""
BOTTLE_FAMILIES = bo.FAMILIES
"""Bottle profile families (those of the bottles domain)."""
MUG_HEIGHT = (0.06, 0.12)
"""Mug height range (m), as the authors' scale range of the 3DNet mugs."""
MUG_RADIUS = (0.025, 0.05)
"""Clip of the widest outer body radius of a mug (m): 5-10 cm across."""
BLOCK_SIDE = (0.02, 0.07)
"""Full side range of a block (m); each side is drawn independently."""
COASTER_RADIUS = (0.03, 0.045)
"""Coaster radius range (m) of the 6-DoF bottles task."""
COASTER_HEIGHT = (0.007, 0.013)
"""Coaster height range (m) of the 6-DoF bottles task."""
NH = 48
"""Vertices of a mug handle's centre polyline in ``shape``."""
N_SHAPE = 3 + 2 * NH
"""Floats per object in ``SixdofSet.shape``."""
_TAG_MUG = 104


@dataclass(frozen=True)
class SixdofSet(ObjectSet):
    """An :class:`~hsa_full.objects.sets.ObjectSet` with each object's ``shape`` row (module doc)."""
    shape: np.ndarray    # float64 (K, N_SHAPE)

    def subset(self, idx) -> "SixdofSet":
        """A new set of the objects ``idx`` (indices or a boolean mask), renumbered in that order.

        >>> s = mug_set(3, seed=1)
        >>> s.subset([2, 0]).family.tolist(), bool((s.subset([2]).shape == s.shape[2]).all())
        ([0, 0], True)
        """
        base = ObjectSet.subset(self, idx)
        idx = np.asarray(idx)
        idx = np.flatnonzero(idx) if idx.dtype == bool else idx.astype(np.int64).reshape(-1)
        return SixdofSet(shape=self.shape[idx % max(len(self), 1)].copy(),
                         **{f.name: getattr(base, f.name) for f in fields(ObjectSet)})


def extend(base: ObjectSet) -> SixdofSet:
    """A bottles-domain set (bottles, coasters, blocks) as a :class:`SixdofSet` (``shape`` rows of zeros).

    >>> extend(bo.block_set(2, seed=0)).shape.shape == (2, N_SHAPE)
    True
    """
    if isinstance(base, SixdofSet):
        return base
    if not isinstance(base, ObjectSet):
        raise ValueError("base: give an ObjectSet")
    return SixdofSet(shape=np.zeros((len(base), N_SHAPE)), **{f.name: getattr(base, f.name) for f in fields(ObjectSet)})


def merge(*sets: ObjectSet) -> SixdofSet:
    """One :class:`SixdofSet` holding the objects of ``sets`` (any mix of bottles-domain and 6-DoF sets) in order.

    >>> s = merge(block_set(2), mug_set(1))
    >>> s.kind.tolist(), bool(s.start[-1] == s.points.shape[0])
    ([2, 2, 3], True)
    """
    if not sets or not all(isinstance(s, ObjectSet) for s in sets):
        raise ValueError("sets: give one or more ObjectSet")
    ext = [extend(s) for s in sets]
    base = bo.merge(*[ObjectSet(**{f.name: getattr(s, f.name) for f in fields(ObjectSet)}) for s in ext])
    return SixdofSet(shape=np.concatenate([s.shape for s in ext]),
                     **{f.name: getattr(base, f.name) for f in fields(ObjectSet)})


# ------------------------------------------------------------------------------- the other kinds
def block_set(n: int = 1000, seed: int = 0, side: Sequence[float] = BLOCK_SIDE, spacing: float = 0.002) -> SixdofSet:
    """``n`` boxes with each full side uniform in ``side`` (m): :func:`hsa_full.objects.sets.block_set`.

    >>> b = block_set(50, seed=0)
    >>> bool((b.dims >= 0.02).all() and (b.dims <= 0.07).all())
    True
    """
    return extend(bo.block_set(n, seed, side, spacing))


def boxes(sizes, spacing: float = 0.002) -> SixdofSet:
    """Blocks of the given full sizes ``(K, 3)`` (m), sampled as :func:`block_set`'s: hand-built scenes and tests.

    >>> boxes([[0.05, 0.02, 0.07]]).dims.tolist()
    [[0.05, 0.02, 0.07]]
    """
    sz = np.asarray(sizes, np.float64).reshape(-1, 3)
    if sz.shape[0] < 1 or not np.all(np.isfinite(sz)) or not np.all(sz > 0):
        raise ValueError(f"sizes: must be K >= 1 rows of 3 positive sizes (m), got {np.asarray(sizes).tolist()}")
    spacing = bo.check_spacing(spacing)
    objs = [bo.voxel_grid(*bo.box_faces(v, spacing), spacing) + (np.zeros(3), v.copy(), np.zeros(NPROF)) for v in sz]
    return extend(bo.assemble(BLOCK, [-1] * len(objs), objs))


def bottle_set(n: int = 1000, seed: int = 0, families: Sequence[str] = BOTTLE_FAMILIES,
               spacing: float = 0.002) -> SixdofSet:
    """``n`` procedural bottles (heights 10-20 cm): :func:`hsa_full.objects.sets.bottle_set`.

    >>> bottle_set(2, seed=0, families=("flask",)).family.tolist()
    [1, 1]
    """
    return extend(bo.bottle_set(n, seed, families, spacing))


def coaster_set(n: int = 1000, seed: int = 0, radius: Sequence[float] = COASTER_RADIUS,
                height: Sequence[float] = COASTER_HEIGHT, spacing: float = 0.002) -> SixdofSet:
    """``n`` coasters in the 6-DoF ranges: :func:`hsa_full.objects.sets.coaster_set`.

    >>> c = coaster_set(20, seed=0)
    >>> bool((c.dims[:, 0] >= 0.03).all() and (c.dims[:, 2] <= 0.013).all())
    True
    """
    return extend(bo.coaster_set(n, seed, radius, height, spacing))


# ------------------------------------------------------------------------------- mugs
def check_mug_families(families) -> tuple[int, ...]:
    """Indices into :data:`MUG_FAMILIES` of ``families``; ValueError for an unknown or empty choice."""
    fam = (families,) if isinstance(families, str) else tuple(families)
    bad = [f for f in fam if f not in MUG_FAMILIES]
    if not fam or bad:
        raise ValueError(f"families: must be a non-empty sequence of {MUG_FAMILIES}, got {families!r}")
    return tuple(MUG_FAMILIES.index(f) for f in fam)


class _Wall:
    """The outer wall radius ``r(z)`` of a mug, ``z`` from its bottom (0) to its rim (H), and ``dr/dz``."""

    def __init__(self, fam: int, rng: np.random.Generator, H: float, R: float):
        self.fam, self.H, self.R = fam, H, R
        if fam == 0:                                       # straight: linear from Rb at the base to R at the rim
            self.a = R / rng.uniform(1.0, 1.15)
        else:                                              # barrel: R (1 - w (2u - 1)^2)
            self.a = rng.uniform(0.08, 0.16)

    def r(self, z):
        u = np.asarray(z, np.float64) / self.H
        if self.fam == 0:
            return self.a + (self.R - self.a) * u
        return self.R * (1.0 - self.a * (2.0 * u - 1.0) ** 2)

    def dr(self, z):
        u = np.asarray(z, np.float64) / self.H
        if self.fam == 0:
            return np.full_like(u, (self.R - self.a) / self.H)
        return -self.R * self.a * 4.0 * (2.0 * u - 1.0) / self.H


def _mug_body(wall: _Wall, H: float, t: float, b: float, c: float) -> list:
    """Closed profile pieces: bottom disc, base fillet, outer wall, rim, inner wall (down), inner bottom."""
    r0 = float(wall.r(c))
    rH, rb = float(wall.r(H)), float(wall.r(b))
    outer = bo.piece_graph(c, H, lambda u: wall.r(c + (H - c) * u), lambda u: (H - c) * wall.dr(c + (H - c) * u))
    inner = bo.piece_graph(H, b, lambda u: wall.r(H + (b - H) * u) - t, lambda u: (b - H) * wall.dr(H + (b - H) * u))
    return [bo.piece_line(0.0, 0.0, r0 - c, 0.0), bo.piece_ellipse(r0 - c, c, c, c, -0.5 * math.pi, 0.0), outer,
            bo.piece_line(rH, H, rH - t, H), inner, bo.piece_line(rb - t, b, 0.0, b)]


def _handle_curve(theta: np.ndarray, x_hi: float, x_lo: float, a: float, zc: float, cz: float):
    """Handle centre line (x, z) and its derivative: a half-ellipse of reach ``a`` whose ends leave the wall
    horizontally at ``(x_hi, zc + cz)`` (theta = 0) and ``(x_lo, zc - cz)`` (theta = pi)."""
    s, co = np.sin(theta), np.cos(theta)
    x = x_hi + (x_lo - x_hi) * 0.5 * (1.0 - co) + a * s
    z = zc + cz * co
    dx = (x_lo - x_hi) * 0.5 * s + a * co
    dz = -cz * s
    return x, z, dx, dz


def _tube(theta_s: np.ndarray, curve, rt: float, spacing: float):
    """Rings of radius ``rt`` about the centre line at the stations ``theta_s``; outward normals."""
    x, z, dx, dz = curve(theta_s)
    L = np.hypot(dx, dz)
    tx, tz = dx / L, dz / L
    nx, nz = tz, -tx                                        # in-plane normal (perpendicular to the tangent)
    m = max(3, int(math.ceil(2.0 * math.pi * rt / spacing)))
    phi = 2.0 * math.pi * (np.arange(m)[None, :] + 0.5 * (np.arange(theta_s.size)[:, None] % 2)) / m
    c, s = np.cos(phi), np.sin(phi)
    nrm = np.stack([c * nx[:, None], s, c * nz[:, None]], axis=-1).reshape(-1, 3)
    pts = np.stack([np.broadcast_to(x[:, None], c.shape), np.zeros_like(c), np.broadcast_to(z[:, None], c.shape)],
                   axis=-1).reshape(-1, 3) + rt * nrm
    return pts, nrm


def _mug(seed: int, k: int, fam: int, spacing: float):
    rng = np.random.default_rng([seed, _TAG_MUG, k])
    H = rng.uniform(*MUG_HEIGHT)
    R = float(np.clip(H * rng.uniform(0.35, 0.5), *MUG_RADIUS))
    t, b, c = rng.uniform(0.003, 0.006), rng.uniform(0.004, 0.008), rng.uniform(0.002, 0.004)
    wall = _Wall(fam, rng, H, R)
    rt = rng.uniform(0.004, 0.007)
    z_lo, z_hi = H * rng.uniform(0.15, 0.25), H * rng.uniform(0.75, 0.85)
    reach = rt + rng.uniform(0.012, 0.022)
    x_lo, x_hi = float(wall.r(z_lo)) - 0.5 * t, float(wall.r(z_hi)) - 0.5 * t
    zc, cz = 0.5 * (z_lo + z_hi), 0.5 * (z_hi - z_lo)

    def curve(th):
        return _handle_curve(th, x_hi, x_lo, reach, zc, cz)

    # shape row (object frame: origin at mid-height)
    poly_t = np.linspace(0.0, math.pi, NH)
    hx, hz, _, _ = curve(poly_t)
    zs = np.linspace(0.0, H, NPROF)
    r_o = np.empty(NPROF)
    pieces = _mug_body(wall, H, t, b, c)
    lat_r, lat_z = bo.lateral_rz([pieces[0], pieces[1], pieces[2], bo.piece_line(0.0, H, 0.0, H)])
    r_o[:] = np.interp(zs, lat_z, lat_r)
    shape = np.concatenate(([t, b, rt], hx, hz - 0.5 * H))
    dims = np.array([R, R, H])                              # R: the rim (straight) or mid-height (barrel)

    body_p, body_n = bo.surface_rings(pieces, spacing, -0.5 * H)
    dense = np.linspace(0.0, math.pi, 1025)
    x, z, dx, dz = curve(dense)
    arc = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(x), np.diff(z)))))
    stations = np.interp(np.linspace(0.0, arc[-1], int(math.ceil(arc[-1] / spacing)) + 1), arc, dense)
    tube_p, tube_n = _tube(stations, curve, rt, spacing)
    tube_p[:, 2] -= 0.5 * H
    in_handle = inside_points(MUG, dims, np.zeros((3, 2)), r_o, shape, body_p, 2)
    in_body = inside_points(MUG, dims, np.zeros((3, 2)), r_o, shape, tube_p, 1)
    cut = np.hypot(tube_p[:, 0], tube_p[:, 1]) >= np.interp(tube_p[:, 2] + 0.5 * H, zs, r_o) - 0.5 * t
    pts = np.concatenate([body_p[~in_handle], tube_p[~in_body & cut]])
    nrm = np.concatenate([body_n[~in_handle], tube_n[~in_body & cut]])
    pts, nrm = voxel_grid(pts, nrm, spacing)

    # centre of mass of the uniform solid: the body by rings of dz, the handle's tube outside the wall
    zz = np.linspace(0.0, H, 2001)
    ro = np.interp(zz, lat_z, lat_r)
    area = np.where(zz <= b, ro * ro, ro * ro - np.maximum(ro - t, 0.0) ** 2) * math.pi
    v_body = np.trapezoid(area, zz)
    m_body = np.trapezoid(area * zz, zz)
    mid = 0.5 * (dense[1:] + dense[:-1])
    xm, zm, _, _ = curve(mid)
    out = xm > np.interp(zm, lat_z, lat_r)
    ds = np.diff(arc)[out]
    a_t = math.pi * rt * rt
    v = v_body + a_t * ds.sum()
    com = np.array([a_t * np.sum(xm[out] * ds) / v, 0.0, (m_body + a_t * np.sum(zm[out] * ds)) / v - 0.5 * H])
    return pts, nrm, com, dims, r_o, shape


def mug_set(n: int = 1000, seed: int = 0, families: Sequence[str] = MUG_FAMILIES, spacing: float = 0.002) -> SixdofSet:
    """``n`` procedural mugs; mug ``k`` is of family ``families[k % len(families)]`` (H ~ U[0.06, 0.12] m).

    Per mug: height H; widest outer radius ``R = clip(H U[0.35, 0.5], 2.5, 5 cm)``; wall ``t ~ U[3, 6]`` mm
    (horizontal), bottom ``b ~ U[4, 8]`` mm, base fillet ``U[2, 4]`` mm; handle tube radius ``rt ~ U[4, 7]``
    mm, ends at ``U[0.15, 0.25] H`` and ``U[0.75, 0.85] H``, reach ``rt + U[12, 22]`` mm beyond the wall's
    mid-line (a finger gap of 12-22 mm less the wall's half thickness).

    >>> s = mug_set(4, seed=0, families=("barrel",))
    >>> sorted(set(s.family.tolist())), bool((s.dims[:, 2] >= 0.06).all() and (s.dims[:, 2] <= 0.12).all())
    ([1], True)
    """
    n, seed, spacing = bo.check_n(n), bo.check_seed(seed), bo.check_spacing(spacing)
    fam = check_mug_families(families)
    family = [fam[k % len(fam)] for k in range(n)]
    objs = [_mug(seed, k, family[k], spacing) for k in range(n)]
    base = bo.assemble(MUG, family, [o[:5] for o in objs])
    return SixdofSet(shape=np.stack([o[5] for o in objs]), **{f.name: getattr(base, f.name) for f in fields(ObjectSet)})


def wall_thickness(objs: SixdofSet, k: int) -> tuple[float, float]:
    """A mug's wall (horizontal) and bottom thickness (m), as generated.

    >>> t, b = wall_thickness(mug_set(1), 0)
    >>> 0.003 <= t <= 0.006 and 0.004 <= b <= 0.008
    True
    """
    if objs.kind[k] != MUG:
        raise ValueError(f"object {k} is a {KIND_NAMES[int(objs.kind[k])]}, not a mug")
    return float(objs.shape[k, 0]), float(objs.shape[k, 1])


# ------------------------------------------------------------------------------- inside test
@njit(cache=True)
def _radius(prof_r, H, zz) -> float:
    m = prof_r.shape[0]
    u = zz / H * (m - 1)
    i = min(max(int(u), 0), m - 2)
    return prof_r[i] + (u - i) * (prof_r[i + 1] - prof_r[i])


@njit(cache=True)
def mug_inside(dims, prof_r, shape, x, y, z, parts) -> bool:
    """Closed inside test of a mug-frame point: ``parts`` 1 = body, 2 = handle, 3 = either (the mug).

    Body: ``0 <= z + H/2 <= H``, ``rho <= r_o``, and ``rho >= r_o - t`` above the bottom ``b``.  Handle: within
    ``rt`` of the centre polyline and ``rho >= r_o - t/2`` (the tube ends inside the wall).
    """
    H = dims[2]
    zz = z + 0.5 * H
    if not (zz >= 0.0 and zz <= H):
        return False
    ro = _radius(prof_r, H, zz)
    rho2 = x * x + y * y
    t, b, rt = shape[0], shape[1], shape[2]
    if parts & 1:
        if rho2 <= ro * ro and (zz <= b or rho2 >= (ro - t) * (ro - t)):
            return True
    if parts & 2:
        rm = ro - 0.5 * t
        if rho2 >= rm * rm and abs(y) <= rt:
            nh = (shape.shape[0] - 3) // 2
            best = 1e30
            for i in range(nh - 1):
                ax, az = shape[3 + i], shape[3 + nh + i]
                ex, ez = shape[4 + i] - ax, shape[4 + nh + i] - az
                L2 = ex * ex + ez * ez
                s = 0.0 if L2 <= 0.0 else min(1.0, max(0.0, ((x - ax) * ex + (z - az) * ez) / L2))
                dx, dz = x - ax - s * ex, z - az - s * ez
                d2 = dx * dx + y * y + dz * dz
                if d2 < best:
                    best = d2
            if best <= rt * rt:
                return True
    return False


@njit(cache=True)
def inside(kind, dims, bbox, prof_r, shape, x, y, z) -> bool:
    """Closed inside test of an object-frame point for every kind (one object's rows).

    Mugs: :func:`mug_inside` (body or handle); the others: :func:`hsa_full.objects.sets.inside`.
    """
    if kind == MUG:
        return mug_inside(dims, prof_r, shape, x, y, z, 3)
    return bo.inside(kind, dims, bbox, prof_r, x, y, z)


@njit(cache=True)
def inside_points(kind, dims, bbox, prof_r, shape, pts, parts=3):
    """:func:`inside` for each row of ``pts`` (N, 3) (mugs: only ``parts``); boolean (N,)."""
    out = np.empty(pts.shape[0], np.bool_)
    for i in range(pts.shape[0]):
        if kind == MUG:
            out[i] = mug_inside(dims, prof_r, shape, pts[i, 0], pts[i, 1], pts[i, 2], parts)
        else:
            out[i] = bo.inside(kind, dims, bbox, prof_r, pts[i, 0], pts[i, 1], pts[i, 2])
    return out


def object_cloud(objs: ObjectSet, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Object ``k``'s surface samples and normals in its own frame (views into the set's arrays).

    >>> p, n = object_cloud(block_set(1), 0)
    >>> p.shape == n.shape
    True
    """
    a, b = objs.start[k], objs.start[k + 1]
    return objs.points[a:b], objs.normals[a:b]
