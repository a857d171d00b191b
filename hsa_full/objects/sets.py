"""Procedural object sets of bottles, coasters and clutter blocks ("Bottles on Coasters"; 6-DoF adds mugs).

The authors scale about 70 3DNet bottle meshes to heights 10-20 cm and store, for each of 1000
objects, a 2 mm voxel-grid surface cloud with normals and its bounding box.  We cannot ship those
meshes, so bottles here are **surfaces of revolution** about the object z axis, drawn from profile
families (:data:`FAMILIES`); coasters are cylinders and blocks are boxes, in the authors' ranges.

Every object lives in its own frame with z up along its axis.  Bottles have their origin on the
axis at mid-height (``bbox`` z is ``[-H/2, H/2]``, neck toward +z); coasters and blocks are centred
at the origin.  Surface samples lie on rings about 2 mm apart along the arc-length parameterised
profile (the bottom and top discs are rings too), with analytic outward normals, and then pass
through a 2 mm voxel grid (centroids; mean normals re-normalised), like PCL's.

Object ``k`` of a set is drawn from its own generator ``default_rng([seed, tag, k])`` (``tag``
differs between bottles, coasters and blocks), so it does not depend on ``n``; bottle ``k`` gets
family ``families[k % len(families)]``.  ``bottle_set(families=("flask",))`` makes only flasks, the
usual held-out "novel objects".  With the defaults (``bottle_set(1000, seed=0)``) a bottle has a
median of ~4,800 points (10-90 %: 2,600-8,300), a coaster ~4,600 and a block ~860; nearest
neighbours are ~2 mm apart.

>>> s = bottle_set(3, seed=0)
>>> len(s), s.points.shape[1], s.prof_r.shape, [FAMILIES[f] for f in s.family]
(3, 3, (3, 64), ['round', 'flask', 'round'])
>>> k = 1; bool(inside(s.kind[k], s.dims[k], s.bbox[k], s.prof_r[k], 0.0, 0.0, 0.0))
True
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np
from numba import njit

BOTTLE, COASTER, BLOCK = 0, 1, 2
"""Object kinds."""
FAMILIES = ("round", "flask")
"""Bottle profile families: "round" (wine/soda: cylinder, smooth shoulder, long narrow neck, lip) and
"flask" (waisted or tapered body, conical shoulder, short wide neck with a cap)."""
NPROF = 64
"""Profile samples per object (``ObjectSet.prof_r``)."""
SPACING = 0.002
"""Surface sample spacing of every object cloud (m), as the authors' 2 mm voxel grid."""

HEIGHT = (0.10, 0.20)
"""Bottle height range (m), as the authors' scale range on unit-height meshes."""
BODY_RADIUS = (0.012, 0.0375)
"""Clip of the bottle body radius (m): a lying bottle (diameter <= 7.5 cm) fits the 8.5 cm jaw."""
NECK_MIN = 0.007
"""Smallest neck radius (m)."""
_TAG = {BOTTLE: 101, COASTER: 102, BLOCK: 103}   # keeps the per-object streams of the three sets apart

Piece = Callable[[np.ndarray], tuple]
"""A profile piece: ``t`` in [0, 1] -> ``(r, z, dr/dt, dz/dt)`` (arrays)."""


@dataclass(frozen=True)
class ObjectSet:
    """K objects: kinds, bottle families, concatenated surface clouds and per-object geometry."""
    kind: np.ndarray     # int64 (K,)
    family: np.ndarray   # int64 (K,)  index into FAMILIES for bottles, -1 otherwise
    points: np.ndarray   # float64 (M, 3)
    normals: np.ndarray  # float64 (M, 3)
    start: np.ndarray    # int64 (K + 1,)
    bbox: np.ndarray     # float64 (K, 3, 2)
    com: np.ndarray      # float64 (K, 3)
    dims: np.ndarray     # float64 (K, 3)
    prof_r: np.ndarray   # float64 (K, NPROF)

    def __len__(self) -> int:
        return int(self.kind.shape[0])

    def subset(self, idx) -> "ObjectSet":
        """A new set of the objects ``idx`` (indices or a boolean mask), renumbered in that order."""
        idx = np.asarray(idx)
        idx = np.flatnonzero(idx) if idx.dtype == bool else idx.astype(np.int64).reshape(-1)
        if idx.size and (idx.min() < -len(self) or idx.max() >= len(self)):
            raise ValueError(f"idx: indices must lie in [0, {len(self)})")
        idx = idx % max(len(self), 1)
        parts = [np.arange(self.start[k], self.start[k + 1]) for k in idx]
        rows = np.concatenate(parts) if parts else np.zeros(0, np.int64)
        counts = self.start[idx + 1] - self.start[idx]
        return ObjectSet(self.kind[idx].copy(), self.family[idx].copy(), self.points[rows], self.normals[rows],
                         np.concatenate(([0], np.cumsum(counts))).astype(np.int64), self.bbox[idx].copy(),
                         self.com[idx].copy(), self.dims[idx].copy(), self.prof_r[idx].copy())


# ------------------------------------------------------------------------------- checks
def check_n(n) -> int:
    """``n`` as an object count (an integer >= 1), else a one-line ValueError."""
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise ValueError(f"n: must be an integer >= 1, got {n!r}")
    return int(n)


def check_seed(seed) -> int:
    """``seed`` as a set seed (an integer >= 0), else a one-line ValueError."""
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed: must be an integer >= 0, got {seed!r}")
    return int(seed)


def check_spacing(spacing) -> float:
    """``spacing`` as a sample spacing in m (a positive finite number), else a one-line ValueError."""
    s = float(spacing)
    if not (math.isfinite(s) and s > 0):
        raise ValueError(f"spacing: must be a finite number > 0 (m), got {spacing!r}")
    return s


def _check_range(name: str, rng) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in rng)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: must be a pair (low, high) with 0 < low <= high (m), got {rng!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 < lo <= hi):
        raise ValueError(f"{name}: must be a pair (low, high) with 0 < low <= high (m), got {rng!r}")
    return lo, hi


def _check_families(families) -> tuple[int, ...]:
    fam = (families,) if isinstance(families, str) else tuple(families)
    bad = [f for f in fam if f not in FAMILIES]
    if not fam or bad:
        raise ValueError(f"families: must be a non-empty sequence of {FAMILIES}, got {families!r}")
    return tuple(FAMILIES.index(f) for f in fam)


# ------------------------------------------------------------------------------- profile pieces
def piece_line(r0: float, z0: float, r1: float, z1: float) -> Piece:
    """Straight profile piece from ``(r0, z0)`` to ``(r1, z1)``."""
    def f(t):
        return r0 + (r1 - r0) * t, z0 + (z1 - z0) * t, np.full_like(t, r1 - r0), np.full_like(t, z1 - z0)
    return f


def piece_ellipse(cr: float, cz: float, ar: float, az: float, a0: float, a1: float) -> Piece:
    """Elliptic arc ``(cr + ar cos a, cz + az sin a)``, ``a`` from ``a0`` to ``a1``."""
    def f(t):
        a, da = a0 + (a1 - a0) * t, a1 - a0
        return cr + ar * np.cos(a), cz + az * np.sin(a), -ar * da * np.sin(a), az * da * np.cos(a)
    return f


def piece_graph(z0: float, z1: float, g: Callable, dg: Callable) -> Piece:
    """``r = g(u)`` for ``z = z0 + (z1 - z0) u``; ``dg`` is ``dg/du``."""
    def f(t):
        return g(t), z0 + (z1 - z0) * t, dg(t), np.full_like(t, z1 - z0)
    return f


def _closed(r0: float, c: float, lateral: list, r_top: float, H: float) -> list:
    """Bottom disc, base fillet of radius ``c`` up to ``(r0, c)``, the lateral pieces, top disc."""
    return ([piece_line(0.0, 0.0, r0 - c, 0.0), piece_ellipse(r0 - c, c, c, c, -0.5 * math.pi, 0.0)] + lateral
            + [piece_line(r_top, H, 0.0, H)])


def _round(rng: np.random.Generator, H: float, Rb: float, c: float) -> list:
    """Wine/soda bottle: cylinder, cosine or quarter-ellipse shoulder, long narrow neck, lip."""
    nf, hs = rng.uniform(0.28, 0.45), rng.uniform(0.10, 0.20)       # neck + lip, shoulder (fractions of H)
    rn = max(Rb * rng.uniform(0.25, 0.40), NECK_MIN)
    rl, hl = rn + rng.uniform(0.001, 0.003), rng.uniform(0.003, 0.010)
    zb = (1.0 - nf - hs) * H
    zs = zb + hs * H
    if rng.random() < 0.5:
        d = Rb - rn
        shoulder = piece_graph(zb, zs, lambda u: rn + d * 0.5 * (1.0 + np.cos(np.pi * u)),
                          lambda u: -d * 0.5 * np.pi * np.sin(np.pi * u))
    else:
        shoulder = piece_ellipse(rn, zb, Rb - rn, zs - zb, 0.0, 0.5 * math.pi)
    lateral = [piece_line(Rb, c, Rb, zb), shoulder, piece_line(rn, zs, rn, H - hl), piece_line(rn, H - hl, rl, H - hl),
               piece_line(rl, H - hl, rl, H)]
    return _closed(Rb, c, lateral, rl, H)


def _flask(rng: np.random.Generator, H: float, Rb: float, c: float) -> list:
    """Flask/jug: waisted or base-tapered body, conical shoulder, short wide neck, cap."""
    nf, hs = rng.uniform(0.06, 0.12), rng.uniform(0.10, 0.20)       # neck + cap, shoulder (fractions of H)
    rn = max(Rb * rng.uniform(0.45, 0.65), NECK_MIN)
    rc, hc = rn * rng.uniform(1.05, 1.30), nf * H * rng.uniform(0.5, 0.8)
    w = rng.uniform(0.04, 0.10)
    zb = (1.0 - nf - hs) * H
    zs = zb + hs * H
    if rng.random() < 0.5:                                         # waist
        r0 = Rb
        body = piece_graph(c, zb, lambda u: Rb * (1.0 - w * np.sin(np.pi * u) ** 2),
                      lambda u: -Rb * w * np.pi * np.sin(2.0 * np.pi * u))
    else:                                                          # narrower at the base
        r0 = Rb * (1.0 - w)
        body = piece_line(r0, c, Rb, zb)
    lateral = [body, piece_line(Rb, zb, rn, zs), piece_line(rn, zs, rn, H - hc), piece_line(rn, H - hc, rc, H - hc),
               piece_line(rc, H - hc, rc, H)]
    return _closed(r0, c, lateral, rc, H)


_PROFILES = (_round, _flask)


# ------------------------------------------------------------------------------- sampling
def _tables(pieces: list, m: int = 129):
    """Dense samples ``(r, z)`` and cumulative arc length of each piece."""
    t = np.linspace(0.0, 1.0, m)
    out = []
    for f in pieces:
        r, z, _, _ = f(t)
        out.append((r, z, np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(r), np.diff(z)))))))
    return t, out


def surface_rings(pieces: list, spacing: float, z_shift: float = 0.0):
    """Rings every ``spacing`` of arc length along the profile, ``ceil(2 pi r / spacing)`` points each.

    Returns points and outward unit normals (the profile runs from the bottom axis point outward,
    up and back to the top axis point, so the outward normal of tangent ``(dr, dz)`` is ``(dz, -dr)``).
    """
    t, tabs = _tables(pieces)
    keep = [i for i, tab in enumerate(tabs) if tab[2][-1] > 0]
    lengths = np.array([tabs[i][2][-1] for i in keep])
    edges = np.concatenate(([0.0], np.cumsum(lengths)))
    n_ring = int(math.ceil(edges[-1] / spacing)) + 1
    s = np.linspace(0.0, edges[-1], n_ring)
    which = np.clip(np.searchsorted(edges, s, side="right") - 1, 0, len(keep) - 1)
    r, z, dr, dz = (np.empty(n_ring) for _ in range(4))
    for j, i in enumerate(keep):
        sel = which == j
        if sel.any():
            tj = np.interp(s[sel] - edges[j], tabs[i][2], t)
            r[sel], z[sel], dr[sel], dz[sel] = pieces[i](tj)
    r = np.maximum(r, 0.0)
    norm = np.hypot(dr, dz)
    nr, nz = dz / norm, -dr / norm
    count = np.maximum(1, np.ceil(2.0 * np.pi * r / spacing)).astype(np.int64)
    ring = np.repeat(np.arange(n_ring), count)
    first = np.concatenate(([0], np.cumsum(count)[:-1]))
    i = np.arange(ring.size) - first[ring]
    phi = 2.0 * np.pi * (i + 0.5 * (ring % 2)) / count[ring]          # alternate rings half a step apart
    c, sn = np.cos(phi), np.sin(phi)
    pts = np.stack([r[ring] * c, r[ring] * sn, z[ring] + z_shift], axis=1)
    nrm = np.stack([nr[ring] * c, nr[ring] * sn, nz[ring]], axis=1)
    return pts, nrm


def voxel_grid(points: np.ndarray, normals: np.ndarray, leaf: float):
    """PCL-like voxel grid on ``floor(p / leaf)`` cells: centroid per cell, mean normal re-normalised.

    Centroids are computed as the cell's first point plus the mean offset, so a cell of points on one
    plane keeps that coordinate exactly (bounding boxes stay exact).
    """
    ijk = np.floor(points / leaf).astype(np.int64)
    ijk -= ijk.min(axis=0)
    size = ijk.max(axis=0) + 1
    key = (ijk[:, 0] * size[1] + ijk[:, 1]) * size[2] + ijk[:, 2]
    _, first, inv, cnt = np.unique(key, return_index=True, return_inverse=True, return_counts=True)
    inv = inv.reshape(-1)
    g = first.size
    base = points[first]
    off = points - base[inv]
    cen, nsum = np.empty((g, 3)), np.empty((g, 3))
    for j in range(3):
        cen[:, j] = base[:, j] + np.bincount(inv, off[:, j], g) / cnt
        nsum[:, j] = np.bincount(inv, normals[:, j], g)
    length = np.linalg.norm(nsum, axis=1)
    bad = length < 1e-9                                               # opposite normals cancelled
    nsum[bad], length[bad] = normals[first[bad]], 1.0
    return cen, nsum / length[:, None]


def lateral_rz(pieces: list):
    """Dense ``(r, z)`` of the lateral pieces (all but the bottom and top discs), z non-decreasing."""
    _, tabs = _tables(pieces[1:-1])
    return np.concatenate([tb[0] for tb in tabs]), np.concatenate([tb[1] for tb in tabs])


def _solid_com_z(r: np.ndarray, z: np.ndarray) -> float:
    """``int z r^2 dz / int r^2 dz`` by the trapezoid rule on the dense lateral profile."""
    dz, a = np.diff(z), r * r
    vol = np.sum(0.5 * (a[1:] + a[:-1]) * dz)
    mom = np.sum(0.5 * (a[1:] * z[1:] + a[:-1] * z[:-1]) * dz)
    return float(mom / vol)


# ------------------------------------------------------------------------------- one object
def _bottle(seed: int, k: int, fam: int, spacing: float):
    rng = np.random.default_rng([seed, _TAG[BOTTLE], k])
    H = rng.uniform(*HEIGHT)
    Rb = float(np.clip(H * rng.uniform(0.11, 0.21), *BODY_RADIUS))
    c = rng.uniform(0.002, 0.006)
    pieces = _PROFILES[fam](rng, H, Rb, c)
    pts, nrm = voxel_grid(*surface_rings(pieces, spacing, -0.5 * H), spacing)
    r, z = lateral_rz(pieces)
    prof = np.interp(np.linspace(0.0, H, NPROF), z, r)
    com = np.array([0.0, 0.0, _solid_com_z(r, z) - 0.5 * H])
    return pts, nrm, com, np.array([Rb, Rb, H]), prof


def _coaster(seed: int, k: int, radius, height, spacing: float):
    rng = np.random.default_rng([seed, _TAG[COASTER], k])
    r, h = rng.uniform(*radius), rng.uniform(*height)
    pieces = [piece_line(0.0, 0.0, r, 0.0), piece_line(r, 0.0, r, h), piece_line(r, h, 0.0, h)]
    pts, nrm = voxel_grid(*surface_rings(pieces, spacing, -0.5 * h), spacing)
    return pts, nrm, np.zeros(3), np.array([r, r, h]), np.full(NPROF, r)


def box_faces(size: np.ndarray, spacing: float):
    """Cell-centre grids on the six faces of a box centred at the origin, normals along the face axis."""
    half = 0.5 * size
    pts, nrm = [], []
    for ax in range(3):
        u, v = [i for i in range(3) if i != ax]
        nu, nv = (max(1, int(math.ceil(size[i] / spacing))) for i in (u, v))
        gu, gv = np.meshgrid((np.arange(nu) + 0.5) * size[u] / nu - half[u],
                             (np.arange(nv) + 0.5) * size[v] / nv - half[v], indexing="ij")
        for sgn in (-1.0, 1.0):
            p = np.empty((nu * nv, 3))
            p[:, ax], p[:, u], p[:, v] = sgn * half[ax], gu.ravel(), gv.ravel()
            n = np.zeros((nu * nv, 3))
            n[:, ax] = sgn
            pts.append(p)
            nrm.append(n)
    return np.concatenate(pts), np.concatenate(nrm)


def _block(seed: int, k: int, side, spacing: float):
    rng = np.random.default_rng([seed, _TAG[BLOCK], k])
    size = rng.uniform(*side, size=3)
    pts, nrm = voxel_grid(*box_faces(size, spacing), spacing)
    return pts, nrm, np.zeros(3), size, np.zeros(NPROF)


def assemble(kind: int, family: Sequence[int], objs: list) -> ObjectSet:
    """One :class:`ObjectSet` of ``kind`` from per-object tuples (points, normals, ...), one family each."""
    pts = [o[0] for o in objs]
    counts = np.array([p.shape[0] for p in pts], np.int64)
    bbox = np.stack([np.stack([p.min(axis=0), p.max(axis=0)], axis=1) for p in pts])
    return ObjectSet(kind=np.full(len(objs), kind, np.int64), family=np.asarray(family, np.int64),
                     points=np.concatenate(pts), normals=np.concatenate([o[1] for o in objs]),
                     start=np.concatenate(([0], np.cumsum(counts))).astype(np.int64), bbox=bbox,
                     com=np.stack([o[2] for o in objs]), dims=np.stack([o[3] for o in objs]),
                     prof_r=np.stack([o[4] for o in objs]))


# ------------------------------------------------------------------------------- public sets
def bottle_set(n: int = 1000, seed: int = 0, families: Sequence[str] = FAMILIES,
               spacing: float = 0.002) -> ObjectSet:
    """``n`` bottles; bottle ``k`` is of family ``families[k % len(families)]`` (H ~ U[0.10, 0.20] m)."""
    n, seed, spacing, fam = check_n(n), check_seed(seed), check_spacing(spacing), _check_families(families)
    family = [fam[k % len(fam)] for k in range(n)]
    return assemble(BOTTLE, family, [_bottle(seed, k, family[k], spacing) for k in range(n)])


def coaster_set(n: int = 1000, seed: int = 0, radius: Sequence[float] = (0.04, 0.06),
                height: Sequence[float] = (0.005, 0.020), spacing: float = 0.002) -> ObjectSet:
    """``n`` vertical cylinders, radius and height uniform in the given ranges (m), centred at the origin."""
    n, seed, spacing = check_n(n), check_seed(seed), check_spacing(spacing)
    radius, height = _check_range("radius", radius), _check_range("height", height)
    return assemble(COASTER, [-1] * n, [_coaster(seed, k, radius, height, spacing) for k in range(n)])


def block_set(n: int = 1000, seed: int = 0, side: Sequence[float] = (0.01, 0.04),
              spacing: float = 0.002) -> ObjectSet:
    """``n`` boxes, each full side length uniform in ``side`` (m) independently, centred at the origin."""
    n, seed, spacing, side = check_n(n), check_seed(seed), check_spacing(spacing), _check_range("side", side)
    return assemble(BLOCK, [-1] * n, [_block(seed, k, side, spacing) for k in range(n)])


def merge(*sets: ObjectSet) -> ObjectSet:
    """One set holding the objects of ``sets`` in argument order."""
    if not sets or not all(isinstance(s, ObjectSet) for s in sets):
        raise ValueError("sets: give one or more ObjectSet")
    offsets = np.cumsum([0] + [s.points.shape[0] for s in sets])
    start = np.concatenate([[0]] + [s.start[1:] + o for s, o in zip(sets, offsets)]).astype(np.int64)
    cat = {f: np.concatenate([getattr(s, f) for s in sets])
           for f in ("kind", "family", "points", "normals", "bbox", "com", "dims", "prof_r")}
    return ObjectSet(start=start, **cat)


def neck_fraction(objs: ObjectSet) -> np.ndarray:
    """Per object: the fraction of the height above the last profile sample with ``r >= 0.9 max r``.

    A shape statistic that tells the families apart: "round" bottles > 0.3 (long neck, rounded
    shoulder), "flask" < 0.3; 0 for coasters; undefined (0) for blocks.
    """
    p = objs.prof_r
    top = p.max(axis=1, keepdims=True)
    wide = p >= 0.9 * top
    last = p.shape[1] - 1 - np.argmax(wide[:, ::-1], axis=1)
    out = (p.shape[1] - 1 - last) / (p.shape[1] - 1)
    return np.where(top[:, 0] > 0, out, 0.0)


# ------------------------------------------------------------------------------- inside test
@njit(cache=True)
def inside(kind, dims, bbox, prof_r, x, y, z) -> bool:
    """Closed inside test of an object-frame point; ``dims``, ``bbox``, ``prof_r`` are one object's rows.

    Blocks: ``|x|, |y|, |z| <= dims / 2``.  Bottles and coasters: ``z`` within the box's z range and
    ``sqrt(x^2 + y^2) <= r(z)``, ``r`` linear between the ``prof_r`` samples.
    """
    if kind == BLOCK:
        return abs(x) <= 0.5 * dims[0] and abs(y) <= 0.5 * dims[1] and abs(z) <= 0.5 * dims[2]
    if kind != BOTTLE and kind != COASTER:
        return False
    z0, z1 = bbox[2, 0], bbox[2, 1]
    if not (z >= z0 and z <= z1 and z1 > z0):
        return False
    m = prof_r.shape[0]
    u = (z - z0) / (z1 - z0) * (m - 1)
    i = min(int(u), m - 2)
    r = prof_r[i] + (u - i) * (prof_r[i + 1] - prof_r[i])
    return x * x + y * y <= r * r


@njit(cache=True)
def inside_points(kind, dims, bbox, prof_r, pts):
    """:func:`inside` for each row of ``pts`` (N, 3); boolean (N,)."""
    out = np.empty(pts.shape[0], np.bool_)
    for i in range(pts.shape[0]):
        out[i] = inside(kind, dims, bbox, prof_r, pts[i, 0], pts[i, 1], pts[i, 2])
    return out
