"""The sense action: images ``Proj(Crop(Trans(T_s, C), z))`` of a point cloud, for every domain.

**Point-cloud sensor** (the paper's definition and footnote):

* ``Trans(T_s, C)`` expresses the world points in the sensor frame: ``p' = R^T (p - t)``.
* ``Crop(C', z)`` keeps the points with ``|p'_a| <= z_a / 2`` on every axis (a closed box centred
  at the sensor origin).
* ``Proj`` makes ``n_ch`` orthographic images of ``n_x x n_y`` pixels.  Channel ``c`` has its
  image plane through the sensor origin with unit normal ``e_n`` (the viewer's side) and pixel
  axes ``(e_r, e_c)``: channel 0 looks down (normal +z, rows x, columns y), channel 1 looks
  from +x (rows y, columns z), channel 2 from +y (rows z, columns x).  Pixel ``i`` of an axis of
  extent ``w`` covers ``[-w/2 + i w/n, -w/2 + (i+1) w/n)`` (the last pixel also holds ``+w/2``).
* A pixel's value is the signed point-to-plane distance ``s = p' . e_n`` of the point nearest the
  viewer (the largest ``s``: what a depth camera on that side would see), normalised by the crop
  depth along the normal: ``v = 0.5 + s / z_n``, so ``v`` runs 0..1 over the crop and 0.5 is the
  plane through the sensor origin.  A pixel no point falls on is 0 (the far face).
  The footnote's "point to plane distance, nearest wins" is read with signed distances on the
  viewer's side; unsigned distance to a plane through the origin would make points just above and
  just below the sensor centre indistinguishable, and the paper's images are height maps.

Array layouts (all C-contiguous): ``points (M, 3)`` float64, ``starts (S + 1,)`` int64 (scene
``s`` owns ``points[starts[s]:starts[s + 1]]``), ``scene_of (K,)`` int64, ``poses (K, 4, 4)``
float64 (sensor to world transforms, :func:`hsa_full.core.rotations.transform`), ``sizes (K, 3)``
float64, output ``(K, n_ch, n_x, n_y)`` float32, row ``i`` = first pixel axis.

>>> import numpy as np
>>> pts = np.array([[0.01, 0.0, 0.02], [0.01, 0.0, -0.01], [0.5, 0.0, 0.0]])
>>> img = sense(pts, np.eye(4), (0.08, 0.08, 0.08), shape=(4, 4))
>>> img.shape, float(img[0, 2, 2]), float(img.sum())     # the higher point wins; 0.5 + 0.02/0.08
((1, 4, 4), 0.75, 0.75)
"""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def trans(T: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``Trans(T, C)``: world points expressed in the frame ``T``."""
    out = np.empty_like(points)
    for p in range(points.shape[0]):
        for a in range(3):
            v = 0.0
            for b in range(3):
                v += T[b, a] * (points[p, b] - T[b, 3])
            out[p, a] = v
    return out


@njit(cache=True)
def untrans(T: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Inverse of :func:`trans`: frame-``T`` points back in the world."""
    out = np.empty_like(points)
    for p in range(points.shape[0]):
        for a in range(3):
            v = T[a, 3]
            for b in range(3):
                v += T[a, b] * points[p, b]
            out[p, a] = v
    return out


@njit(cache=True)
def crop(points: np.ndarray, size: np.ndarray) -> np.ndarray:
    """``Crop(C, z)``: the points inside the closed box of sides ``size`` centred at the origin."""
    keep = np.zeros(points.shape[0], np.bool_)
    for p in range(points.shape[0]):
        keep[p] = (abs(points[p, 0]) <= size[0] / 2 and abs(points[p, 1]) <= size[1] / 2
                   and abs(points[p, 2]) <= size[2] / 2)
    return points[keep]


@njit(cache=True, inline="always")
def _splat(img, a, ha, sa, b, hb, sb, s, inv) -> None:
    """A point at pixel coordinates ``(a, b)`` with plane distance ``s`` into ``img``: nearest the viewer wins.

    ``h*`` are half extents, ``s*`` pixels per metre, ``inv`` one over the extent along the normal.
    """
    i = min(max(int((a + ha) * sa), 0), img.shape[0] - 1)
    j = min(max(int((b + hb) * sb), 0), img.shape[1] - 1)
    img[i, j] = max(img[i, j], np.float32(0.5 + s * inv))


@njit(cache=True, inline="always")
def _frame(T, size):
    """Scalars of a sensor pose and crop, hoisted out of the point loops."""
    return (T[0, 0], T[1, 0], T[2, 0], T[0, 1], T[1, 1], T[2, 1], T[0, 2], T[1, 2], T[2, 2],
            T[0, 3], T[1, 3], T[2, 3], 0.5 * size[0], 0.5 * size[1], 0.5 * size[2])


@njit(cache=True, inline="always")
def _crop_point(points, p, f):
    """``Trans`` then ``Crop`` of point ``p``: ``(inside, q0, q1, q2)``."""
    dx, dy, dz = points[p, 0] - f[9], points[p, 1] - f[10], points[p, 2] - f[11]
    q0 = f[0] * dx + f[1] * dy + f[2] * dz
    q1 = f[3] * dx + f[4] * dy + f[5] * dz
    q2 = f[6] * dx + f[7] * dy + f[8] * dz
    return abs(q0) <= f[12] and abs(q1) <= f[13] and abs(q2) <= f[14], q0, q1, q2


@njit(cache=True)
def _project(img, points, lo, hi, f, size, channel) -> None:
    """One image ``img`` of the cropped points ``lo..hi``; the view of ``channel`` (module doc)."""
    nx, ny = img.shape
    ra, ca, na = channel, (channel + 1) % 3, (channel + 2) % 3
    ha, hb = 0.5 * size[ra], 0.5 * size[ca]
    sa, sb, inv = nx / size[ra], ny / size[ca], 1.0 / size[na]
    for p in range(lo, hi):
        ok, q0, q1, q2 = _crop_point(points, p, f)
        if not ok:
            continue
        if channel == 0:
            _splat(img, q0, ha, sa, q1, hb, sb, q2, inv)
        elif channel == 1:
            _splat(img, q1, ha, sa, q2, hb, sb, q0, inv)
        else:
            _splat(img, q2, ha, sa, q0, hb, sb, q1, inv)


@njit(cache=True)
def proj(points: np.ndarray, size: np.ndarray, nx: int, ny: int, n_ch: int) -> np.ndarray:
    """``Proj``: ``n_ch`` orthographic images of cropped sensor-frame points (points outside the crop are ignored)."""
    out = np.zeros((n_ch, nx, ny), np.float32)
    f = _frame(np.eye(4), size)
    for c in range(n_ch):
        _project(out[c], points, 0, points.shape[0], f, size, c)
    return out


@njit(cache=True)
def sense_many(points, starts, scene_of, poses, sizes, out) -> None:
    """Fused ``Proj(Crop(Trans(T_k, C_s), z_k))`` for every crop ``k`` into ``out (K, n_ch, n_x, n_y)``."""
    for k in range(out.shape[0]):
        out[k] = 0.0
        s = scene_of[k]
        f = _frame(poses[k], sizes[k])
        for c in range(out.shape[1]):
            _project(out[k, c], points, starts[s], starts[s + 1], f, sizes[k], c)


def sense(points: np.ndarray, T: np.ndarray, size, shape=(64, 64), n_ch: int = 1) -> np.ndarray:
    """One sense image ``(n_ch, n_x, n_y)`` of a world cloud from the sensor pose ``T`` with crop ``size``."""
    size = check_size(size, "crop size")
    nx, ny = (int(s) for s in shape)
    if nx < 1 or ny < 1:
        raise ValueError(f"image size must be at least 1 x 1 pixels, got {nx} x {ny}")
    if n_ch not in (1, 2, 3):
        raise ValueError(f"n_ch must be 1, 2 or 3, got {n_ch}")
    pts = np.ascontiguousarray(points, np.float64).reshape(-1, 3)
    out = np.empty((1, n_ch, nx, ny), np.float32)
    sense_many(pts, np.array([0, len(pts)], np.int64), np.zeros(1, np.int64),
               np.ascontiguousarray(T, np.float64).reshape(1, 4, 4), size.reshape(1, 3), out)
    return out[0]


def check_size(size, name: str) -> np.ndarray:
    """A validated positive 3-vector (one value means a cube)."""
    v = np.asarray(size, np.float64).ravel()
    if v.size == 1:
        v = np.repeat(v, 3)
    if v.size != 3 or not np.all(np.isfinite(v)) or not np.all(v > 0):
        raise ValueError(f"{name} must be 3 positive sizes, got {np.asarray(size).tolist()}")
    return v
