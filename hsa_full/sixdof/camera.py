"""Sensing with occlusion: two depth cameras, the voxelised two-view cloud, and 60 x 60 x 3 crops of it.

**Cameras** (:data:`CAMERAS`, the authors' two): pinhole, 128 x 128 pixels, ``fx = fy = 220``,
``cx = cy = 64``, no noise, each 0.70 m from the origin, 45 degrees above the table, on opposite
sides (``eye = (0, -+0.495, 0.495)``, viewing directions 90 degrees apart), looking at the origin
with the up hint ``+x``.  The camera frame is x right, y down, z forward; pixel ``(row j, column i)``
looks along ``((i + 0.5 - cx) / fx, (j + 0.5 - cy) / fy, 1)``; a depth is the camera-z of the hit.

**Depth images** (:func:`zbuffer`): a numba z-buffer of **surfels**: every surface sample of a
present object is a disc of radius :data:`SURFEL` on its tangent plane, more than the largest
distance from a surface point to its nearest sample, so the discs leave no holes on smooth parts
(docs/sixdof.md gives the rare misses at sharp edges).  A sample whose normal faces away from the
camera is culled; a facing one is projected, and each pixel whose ray meets its disc (within the
object's clip box, :func:`clip_boxes`) takes the ray's exact intersection with the disc's plane
when that is nearer than what the pixel holds.  The table (top at ``table_z``,
``table_half`` = 2.5 m as the authors') is the background: the ray's exact hit of the plane.  A hit
therefore lies on the tangent plane of a sample within :data:`SURFEL` of it: exactly on flat faces,
within ``SURFEL^2 / 2r`` of a curved one of radius r (0.2 mm at r = 1.5 cm, 0.7 mm on a 4 mm
handle tube), never past a block's edge and at most :data:`CLIP` past the other objects' boxes.
Objects hide what lies behind them from that camera, as a real sensor's would.

**The cloud** (:func:`sense_scene`): each camera's hits back-projected to the world (the table's
exactly at ``table_z``, so that rounding does not split it across two layers of cells), those within
``[-keep, keep]^3`` kept (the authors: 1 m, table included), each carrying the normal of the
sample that won its pixel (the table's: +z) and its slot (-1 for the table); both views
together through the bottles voxel grid's rule (2 mm; centroids, mean normals), per slot so that
an object's cell never mixes with the table's.

**Images** (:func:`crop_image`, :func:`crop_images`): :func:`hsa_full.core.sense.sense_many`, which
already takes any 6-DoF pose ``T`` (4 x 4, sensor to world):
``Proj(Crop(Trans(T, C), z))``, 3 channels viewing the crop from its +z, +x and +y sides, 60 x 60,
then the authors' 3 x 3 grey dilation per channel (``grow``).  The point nearest the viewer wins, so
a grasp's sensor frame has z pointing back along the approach (toward the hand), as in the bottles domain.

>>> import numpy as np
>>> from hsa_full.sixdof.config import SixdofConfig
>>> from hsa_full.sixdof.scene import new_scenes, task_objects
>>> cfg = SixdofConfig(set_size=10)
>>> s = new_scenes(np.random.default_rng(0), 1, cfg)
>>> c = sense_scene(task_objects(cfg).objects, s, 0)
>>> seen = set(c.slot[c.slot >= 0].tolist())
>>> c.points.shape[1], bool((c.slot == -1).any()), seen <= set(np.flatnonzero(s["present"][0]).tolist())
(3, True, True)
>>> crop_image(c.points, np.eye(4)).shape
(3, 60, 60)
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Sequence

import numpy as np
from numba import njit

from ..core.sense import check_size, sense_many
from ..objects.sets import BLOCK, ObjectSet

SURFEL = 0.0024
"""Radius of a sample's disc in the z-buffer (m): 1.2 times the 2 mm spacing (the samples' covering radius,
the farthest any surface point lies from its nearest sample, is at most 2.1 mm in the sets)."""
CLIP = 0.001
"""A disc's hit must lie within its object's clip box (:func:`clip_boxes`): the samples' bounding box, grown by
this (m) for every kind but blocks.  The samples' box of a curved object lies up to 0.5 mm inside its surface, a
tangent disc up to ``SURFEL^2 / 2r`` outside it, and the tilted discs of the voxel cells where a rim or an end
disc meets the wall reach past its plane; a block's faces are sampled exactly and clip at 1e-7."""
LEAF = 0.002
"""Voxel leaf of the scene cloud (m), as the authors'."""
NO_RETURN = -2
"""Slot value of a pixel whose ray hits nothing (within the table's extent)."""
TABLE = -1
"""Slot value of the table."""
NEAR_MAX = 0.2
"""Crops no larger than this (m) first gather the points near them (:func:`crop_images`); larger ones scan the cloud."""


@dataclass(frozen=True)
class Camera:
    """A pinhole depth camera: intrinsics and where it stands (looking at ``target``, ``up`` hints the image's up)."""

    eye: tuple[float, float, float] = (0.0, -0.495, 0.495)
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (1.0, 0.0, 0.0)
    width: int = 128
    height: int = 128
    fx: float = 220.0
    fy: float = 220.0
    cx: float = 64.0
    cy: float = 64.0

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise ValueError(f"camera {name} must be an integer >= 1 pixel, got {v!r}")
        for name in ("fx", "fy"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"camera {name} must be a positive number, got {v!r}")
        f = np.subtract(self.target, self.eye)
        if not np.all(np.isfinite(f)) or np.linalg.norm(f) < 1e-9 or np.linalg.norm(np.cross(f, self.up)) < 1e-9:
            raise ValueError("camera: target must differ from eye and the view must not be parallel to up")

    def transform(self) -> np.ndarray:
        """Camera to world (4 x 4): columns x right, y down, z forward, and the eye.

        >>> np.round(Camera().transform()[:3, 2], 4).tolist()         # looks down at 45 degrees toward +y
        [0.0, 0.7071, -0.7071]
        """
        z = np.subtract(self.target, self.eye).astype(np.float64)
        z /= np.linalg.norm(z)
        x = np.cross(z, self.up)
        x /= np.linalg.norm(x)
        T = np.eye(4)
        T[:3, 0], T[:3, 1], T[:3, 2], T[:3, 3] = x, np.cross(z, x), z, self.eye
        return T


CAMERAS = (Camera(eye=(0.0, -0.495, 0.495)), Camera(eye=(0.0, 0.495, 0.495)))
"""The authors' two camera poses (0.70 m away, 45 degrees up, on either side of the table)."""


class Cloud(NamedTuple):
    """A sensed cloud: world points (M, 3), unit normals (M, 3) and each point's slot (M,) (-1: the table)."""
    points: np.ndarray
    normals: np.ndarray
    slot: np.ndarray


@njit(cache=True)
def zbuffer(points, normals, start, clip, obj, present, rot, pos, T, fx, fy, cx, cy, radius, table_z, table_half,
            depth, slot, nrm) -> None:
    """One camera's depth image (module doc) into ``depth (H, W)``, ``slot (H, W)`` and ``nrm (H, W, 3)``.

    ``points, normals, start, clip``: the object set's samples and clip boxes (:func:`clip_boxes`);
    ``obj, present, rot, pos``: one scene's slots;
    ``T``: camera to world.  Pixels with no hit hold ``inf`` and :data:`NO_RETURN`.
    """
    Hh, Ww = depth.shape
    ex, ey, ez = T[0, 3], T[1, 3], T[2, 3]
    for j in range(Hh):
        for i in range(Ww):
            a, b = (i + 0.5 - cx) / fx, (j + 0.5 - cy) / fy
            dz = T[2, 0] * a + T[2, 1] * b + T[2, 2]
            depth[j, i], slot[j, i] = np.inf, NO_RETURN
            nrm[j, i, 0], nrm[j, i, 1], nrm[j, i, 2] = 0.0, 0.0, 0.0
            if dz < -1e-12:
                t = (table_z - ez) / dz
                hx = ex + t * (T[0, 0] * a + T[0, 1] * b + T[0, 2])
                hy = ey + t * (T[1, 0] * a + T[1, 1] * b + T[1, 2])
                if t > 0.0 and abs(hx) <= table_half and abs(hy) <= table_half:
                    depth[j, i], slot[j, i], nrm[j, i, 2] = t, TABLE, 1.0
    r2 = radius * radius
    for k in range(obj.shape[0]):
        if not present[k]:
            continue
        o = obj[k]
        R = rot[k]
        bx = clip[o]
        ox, oy, oz = ex - pos[k, 0], ey - pos[k, 1], ez - pos[k, 2]
        for s in range(start[o], start[o + 1]):
            px, py, pz = points[s, 0], points[s, 1], points[s, 2]
            n0 = R[0, 0] * normals[s, 0] + R[0, 1] * normals[s, 1] + R[0, 2] * normals[s, 2]
            n1 = R[1, 0] * normals[s, 0] + R[1, 1] * normals[s, 1] + R[1, 2] * normals[s, 2]
            n2 = R[2, 0] * normals[s, 0] + R[2, 1] * normals[s, 1] + R[2, 2] * normals[s, 2]
            v0 = pos[k, 0] + R[0, 0] * px + R[0, 1] * py + R[0, 2] * pz - ex
            v1 = pos[k, 1] + R[1, 0] * px + R[1, 1] * py + R[1, 2] * pz - ey
            v2 = pos[k, 2] + R[2, 0] * px + R[2, 1] * py + R[2, 2] * pz - ez
            if n0 * v0 + n1 * v1 + n2 * v2 >= 0.0:                  # back face
                continue
            qx = T[0, 0] * v0 + T[1, 0] * v1 + T[2, 0] * v2
            qy = T[0, 1] * v0 + T[1, 1] * v1 + T[2, 1] * v2
            qz = T[0, 2] * v0 + T[1, 2] * v1 + T[2, 2] * v2
            if qz <= 2.0 * radius:
                continue
            mx = T[0, 0] * n0 + T[1, 0] * n1 + T[2, 0] * n2
            my = T[0, 1] * n0 + T[1, 1] * n1 + T[2, 1] * n2
            mz = T[0, 2] * n0 + T[1, 2] * n1 + T[2, 2] * n2
            u, w = fx * qx / qz + cx, fy * qy / qz + cy
            ru, rw = radius * fx / (qz - radius), radius * fy / (qz - radius)
            i0, i1 = max(0, int(math.ceil(u - ru - 0.5))), min(Ww - 1, int(math.floor(u + ru - 0.5)))
            j0, j1 = max(0, int(math.ceil(w - rw - 0.5))), min(Hh - 1, int(math.floor(w + rw - 0.5)))
            plane = mx * qx + my * qy + mz * qz
            for j in range(j0, j1 + 1):
                b = (j + 0.5 - cy) / fy
                for i in range(i0, i1 + 1):
                    a = (i + 0.5 - cx) / fx
                    den = mx * a + my * b + mz
                    if den >= -1e-9:
                        continue
                    t = plane / den
                    if t <= 0.0 or t >= depth[j, i]:
                        continue
                    gx, gy, gz = t * a - qx, t * b - qy, t - qz
                    if gx * gx + gy * gy + gz * gz > r2:
                        continue
                    wx = ox + t * (T[0, 0] * a + T[0, 1] * b + T[0, 2])      # the hit in the object frame
                    wy = oy + t * (T[1, 0] * a + T[1, 1] * b + T[1, 2])
                    wz = oz + t * (T[2, 0] * a + T[2, 1] * b + T[2, 2])
                    lx = R[0, 0] * wx + R[1, 0] * wy + R[2, 0] * wz
                    ly = R[0, 1] * wx + R[1, 1] * wy + R[2, 1] * wz
                    lz = R[0, 2] * wx + R[1, 2] * wy + R[2, 2] * wz
                    if (lx < bx[0, 0] or lx > bx[0, 1] or ly < bx[1, 0] or ly > bx[1, 1] or lz < bx[2, 0]
                            or lz > bx[2, 1]):
                        continue
                    depth[j, i], slot[j, i] = t, k
                    nrm[j, i, 0], nrm[j, i, 1], nrm[j, i, 2] = n0, n1, n2


def clip_boxes(objects: ObjectSet) -> np.ndarray:
    """The clip box ``(K, 3, 2)`` of each object of a set (object frame; :data:`CLIP`).

    >>> from hsa_full.sixdof.objects import boxes, mug_set
    >>> m = mug_set(1)
    >>> grown = clip_boxes(m)[0, 2, 1] - m.bbox[0, 2, 1]
    >>> float(clip_boxes(boxes([[0.02, 0.02, 0.02]]))[0, 0, 1]), round(float(grown), 6)
    (0.0100001, 0.001)
    """
    grow = np.full((len(objects), 3), 1e-7)
    grow[objects.kind != BLOCK] = CLIP
    return objects.bbox + np.stack([-grow, grow], axis=-1)


def depth_image(objects: ObjectSet, scenes: dict, b: int, camera: Camera = CAMERAS[0], radius: float = SURFEL,
                table_z: float = 0.0, table_half: float = 2.5) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One camera's view of scene ``b``: depth, slot and normal images.

    Depth ``(H, W)`` is the camera z (m; inf: no return), slot ``(H, W)`` the slot hit (:data:`TABLE`,
    :data:`NO_RETURN`), normals ``(H, W, 3)`` those of the winning samples (world frame).

    >>> from hsa_full.sixdof.config import SixdofConfig
    >>> from hsa_full.sixdof.scene import new_scenes, task_objects
    >>> cfg = SixdofConfig(set_size=10)
    >>> s = new_scenes(np.random.default_rng(0), 1, cfg)
    >>> d, slot, _ = depth_image(task_objects(cfg).objects, s, 0)
    >>> d.shape, round(float(d[64, 64]), 3) <= 0.7          # the image centre sees the origin or what stands on it
    ((128, 128), True)
    """
    if not (math.isfinite(radius) and radius > 0):
        raise ValueError(f"radius: must be a positive number (m), got {radius!r}")
    depth = np.empty((camera.height, camera.width))
    slot = np.empty((camera.height, camera.width), np.int64)
    nrm = np.empty((camera.height, camera.width, 3))
    zbuffer(objects.points, objects.normals, objects.start, clip_boxes(objects), np.ascontiguousarray(scenes["obj"][b]),
            np.ascontiguousarray(scenes["present"][b]), np.ascontiguousarray(scenes["rot"][b]),
            np.ascontiguousarray(scenes["pos"][b]), camera.transform(), camera.fx, camera.fy, camera.cx, camera.cy,
            radius, table_z, table_half, depth, slot, nrm)
    return depth, slot, nrm


def back_project(depth: np.ndarray, camera: Camera = CAMERAS[0]) -> tuple[np.ndarray, np.ndarray]:
    """World points ``(M, 3)`` of the finite pixels of a depth image, and their flat pixel indices ``(M,)``.

    >>> cam = Camera(eye=(0.0, 0.0, 1.0), up=(1.0, 0.0, 0.0), width=2, height=2, cx=1.0, cy=1.0)
    >>> p, _ = back_project(np.full((2, 2), 1.0), cam)      # a plane 1 m below the camera: z = 0
    >>> bool(np.allclose(p[:, 2], 0.0))
    True
    """
    T = camera.transform()
    j, i = np.nonzero(np.isfinite(depth))
    d = depth[j, i]
    q = np.stack([(i + 0.5 - camera.cx) / camera.fx * d, (j + 0.5 - camera.cy) / camera.fy * d, d], axis=1)
    return q @ T[:3, :3].T + T[:3, 3], j * depth.shape[1] + i


@njit(cache=True)
def _keys(P, S, n, leaf):
    """Cell keys ``(slot, floor(p / leaf))`` packed in int64, lexicographic in (slot, i, j, k)."""
    lo = np.full(3, 2**62, np.int64)
    hi = np.full(3, -2**62, np.int64)
    ijk = np.empty((n, 3), np.int64)
    for m in range(n):
        for a in range(3):
            v = np.int64(math.floor(P[m, a] / leaf))
            ijk[m, a] = v
            lo[a] = min(lo[a], v)
            hi[a] = max(hi[a], v)
    sy, sz = hi[1] - lo[1] + 1, hi[2] - lo[2] + 1
    sx = hi[0] - lo[0] + 1
    key = np.empty(n, np.int64)
    for m in range(n):
        key[m] = (((S[m] + 2) * sx + ijk[m, 0] - lo[0]) * sy + ijk[m, 1] - lo[1]) * sz + ijk[m, 2] - lo[2]
    return key


@njit(cache=True)
def _voxelise(P, N, S, n, leaf):
    """The bottles voxel grid's rule per slot (cells of ``floor(p / leaf)``; the centroid as the cell's first point
    plus the mean offset; the mean normal re-normalised, the first one where they cancel), cells in key order."""
    key = _keys(P, S, n, leaf)
    order = np.argsort(key, kind="mergesort")                 # stable: a cell's first point comes first
    out_p, out_n, out_s = np.empty((n, 3)), np.empty((n, 3)), np.empty(n, np.int64)
    g = 0
    m = 0
    while m < n:
        f = order[m]
        kf = key[f]
        fx, fy, fz = P[f, 0], P[f, 1], P[f, 2]
        ox = oy = oz = 0.0
        nx, ny, nz = N[f, 0], N[f, 1], N[f, 2]
        e = m + 1
        while e < n and key[order[e]] == kf:
            q = order[e]
            ox += P[q, 0] - fx
            oy += P[q, 1] - fy
            oz += P[q, 2] - fz
            nx += N[q, 0]
            ny += N[q, 1]
            nz += N[q, 2]
            e += 1
        cnt = e - m
        out_p[g, 0], out_p[g, 1], out_p[g, 2] = fx + ox / cnt, fy + oy / cnt, fz + oz / cnt
        L = math.sqrt(nx * nx + ny * ny + nz * nz)
        if L < 1e-9:
            out_n[g, 0], out_n[g, 1], out_n[g, 2] = N[f, 0], N[f, 1], N[f, 2]
        else:
            out_n[g, 0], out_n[g, 1], out_n[g, 2] = nx / L, ny / L, nz / L
        out_s[g] = S[f]
        g += 1
        m = e
    return out_p[:g], out_n[:g], out_s[:g]


@njit(cache=True)
def _sense(points, normals, start, clip, obj, present, rot, pos, poses, intr, sizes, radius, table_z, table_half,
           keep, leaf):
    """The two-view cloud (module doc) in one pass: z-buffers, back-projection, the keep box, the voxel grid."""
    total = 0
    for c in range(poses.shape[0]):
        total += sizes[c, 0] * sizes[c, 1]
    P, N, S = np.empty((total, 3)), np.empty((total, 3)), np.empty(total, np.int64)
    n = 0
    for c in range(poses.shape[0]):
        Hh, Ww = sizes[c, 0], sizes[c, 1]
        depth, slot, nrm = np.empty((Hh, Ww)), np.empty((Hh, Ww), np.int64), np.empty((Hh, Ww, 3))
        T = poses[c]
        fx, fy, cx, cy = intr[c, 0], intr[c, 1], intr[c, 2], intr[c, 3]
        zbuffer(points, normals, start, clip, obj, present, rot, pos, T, fx, fy, cx, cy, radius, table_z, table_half,
                depth, slot, nrm)
        for j in range(Hh):
            for i in range(Ww):
                d = depth[j, i]
                if not math.isfinite(d):
                    continue
                a, b = (i + 0.5 - cx) / fx * d, (j + 0.5 - cy) / fy * d
                x = T[0, 0] * a + T[0, 1] * b + T[0, 2] * d + T[0, 3]
                y = T[1, 0] * a + T[1, 1] * b + T[1, 2] * d + T[1, 3]
                z = T[2, 0] * a + T[2, 1] * b + T[2, 2] * d + T[2, 3]
                if slot[j, i] == TABLE:
                    z = table_z                                   # exactly: the voxel grid's cells then agree
                if abs(x) > keep or abs(y) > keep or abs(z) > keep:
                    continue
                P[n, 0], P[n, 1], P[n, 2] = x, y, z
                N[n, 0], N[n, 1], N[n, 2] = nrm[j, i, 0], nrm[j, i, 1], nrm[j, i, 2]
                S[n] = slot[j, i]
                n += 1
    if leaf > 0.0 and n > 0:
        return _voxelise(P, N, S, n, leaf)
    return P[:n].copy(), N[:n].copy(), S[:n].copy()


def sense_scene(objects: ObjectSet, scenes: dict, b: int, cameras: Sequence[Camera] = CAMERAS, leaf: float = LEAF,
                keep: float = 1.0, radius: float = SURFEL, table_z: float = 0.0, table_half: float = 2.5) -> Cloud:
    """The voxelised cloud that ``cameras`` see of scene ``b`` (module doc); ``leaf = 0`` skips the voxel grid.

    One numba pass: :func:`zbuffer` per camera, the back-projection of :func:`back_project`, then the rule of
    :func:`hsa_full.objects.sets.voxel_grid` per slot (``tests/full/test_sixdof_sensing.py`` checks both
    against those functions); points come ordered by slot (-1 first), then cell.
    """
    if not (math.isfinite(leaf) and leaf >= 0):
        raise ValueError(f"leaf: must be a number >= 0 (m), got {leaf!r}")
    if not (math.isfinite(keep) and keep > 0):
        raise ValueError(f"keep: must be a positive number (m), got {keep!r}")
    if not (math.isfinite(radius) and radius > 0):
        raise ValueError(f"radius: must be a positive number (m), got {radius!r}")
    if not cameras:
        raise ValueError("cameras: give at least one Camera")
    poses = np.stack([c.transform() for c in cameras])
    intr = np.array([[c.fx, c.fy, c.cx, c.cy] for c in cameras], np.float64)
    sizes = np.array([[c.height, c.width] for c in cameras], np.int64)
    p, n, s = _sense(objects.points, objects.normals, objects.start, clip_boxes(objects),
                     np.ascontiguousarray(scenes["obj"][b]), np.ascontiguousarray(scenes["present"][b]),
                     np.ascontiguousarray(scenes["rot"][b]), np.ascontiguousarray(scenes["pos"][b]), poses, intr, sizes,
                     float(radius), float(table_z), float(table_half), float(keep), float(leaf))
    return Cloud(p, n, s)


def without_table(cloud: Cloud, table_z: float = 0.0, above: float = 0.002) -> Cloud:
    """The points more than ``above`` over the table (the authors' hand-image cloud: z >= 2 mm).

    >>> c = Cloud(np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.01]]), np.zeros((2, 3)), np.array([-1, 0]))
    >>> without_table(c).slot.tolist()
    [0]
    """
    keep = cloud.points[:, 2] >= table_z + above
    return Cloud(np.ascontiguousarray(cloud.points[keep]), np.ascontiguousarray(cloud.normals[keep]), cloud.slot[keep])


@njit(cache=True)
def dilate(images: np.ndarray) -> None:
    """In place: each image ``(..., n_x, n_y)`` replaced by its 3 x 3 maximum (at the edges, the window inside).

    Separable: the maximum over each row's 3 neighbours, then over each column's.
    """
    flat = images.reshape(-1, images.shape[-2], images.shape[-1])
    nx, ny = flat.shape[1], flat.shape[2]
    tmp = np.empty((nx, ny), flat.dtype)
    for c in range(flat.shape[0]):
        img = flat[c]
        for i in range(nx):
            for j in range(ny):
                m = img[i, j]
                if j > 0 and img[i, j - 1] > m:
                    m = img[i, j - 1]
                if j + 1 < ny and img[i, j + 1] > m:
                    m = img[i, j + 1]
                tmp[i, j] = m
        for i in range(nx):
            for j in range(ny):
                m = tmp[i, j]
                if i > 0 and tmp[i - 1, j] > m:
                    m = tmp[i - 1, j]
                if i + 1 < nx and tmp[i + 1, j] > m:
                    m = tmp[i + 1, j]
                img[i, j] = m


@njit(cache=True)
def _near(points, poses, sizes):
    """Per crop ``k``, the points within its circumscribed sphere (all that :func:`hsa_full.core.sense.sense_many` could
    keep), concatenated in order, and the crops' ``starts``: a cheap count and a fill pass per crop."""
    K, M = poses.shape[0], points.shape[0]
    r2 = np.empty(K)
    starts = np.zeros(K + 1, np.int64)
    for k in range(K):
        r2[k] = 0.25 * (sizes[k, 0] ** 2 + sizes[k, 1] ** 2 + sizes[k, 2] ** 2) * (1.0 + 1e-9)
        tx, ty, tz = poses[k, 0, 3], poses[k, 1, 3], poses[k, 2, 3]
        m = 0
        for p in range(M):
            dx, dy, dz = points[p, 0] - tx, points[p, 1] - ty, points[p, 2] - tz
            if dx * dx + dy * dy + dz * dz <= r2[k]:
                m += 1
        starts[k + 1] = starts[k] + m
    out = np.empty((starts[K], 3))
    for k in range(K):
        tx, ty, tz = poses[k, 0, 3], poses[k, 1, 3], poses[k, 2, 3]
        m = starts[k]
        for p in range(M):
            dx, dy, dz = points[p, 0] - tx, points[p, 1] - ty, points[p, 2] - tz
            if dx * dx + dy * dy + dz * dz <= r2[k]:
                out[m, 0], out[m, 1], out[m, 2] = points[p, 0], points[p, 1], points[p, 2]
                m += 1
    return out, starts


def crop_image(points: np.ndarray, T: np.ndarray, size=0.09, shape: tuple[int, int] = (60, 60), n_ch: int = 3,
               grow: bool = True) -> np.ndarray:
    """The sense image ``(n_ch, 60, 60)`` of a cloud for the crop of sides ``size`` at the 6-DoF pose ``T``.

    :func:`hsa_full.core.sense.sense` (its module doc gives the channels and the pixel values; computed by
    :func:`hsa_full.core.sense.sense_many` on the points near the crop, the same image), then, with
    ``grow``, the authors' 3 x 3 grey dilation of each channel (:func:`dilate`), which fills the gaps of a
    sensed cloud (about 3 mm between points at 0.7 m) in 1.5 mm pixels.

    >>> pts = np.array([[0.0, 0.0, 0.02]])
    >>> img = crop_image(pts, np.eye(4), 0.09)
    >>> float(img[0].max()), int((img[0] > 0).sum())            # 0.5 + 0.02 / 0.09, grown to 3 x 3 pixels
    (0.7222222089767456, 9)
    """
    return crop_images(points, np.asarray(T, np.float64).reshape(1, 4, 4), check_size(size, "crop size"), shape, n_ch,
                       grow)[0]


def crop_images(points: np.ndarray, poses: np.ndarray, sizes, shape: tuple[int, int] = (60, 60),
                n_ch: int = 3, grow: bool = True) -> np.ndarray:
    """:func:`crop_image` of one cloud at ``K`` poses ``(K, 4, 4)`` at once: ``(K, n_ch, 60, 60)``.

    ``sizes``: one crop size (a number or 3) for all, or ``(K, 3)``.

    >>> crop_images(np.zeros((1, 3)), np.tile(np.eye(4), (2, 1, 1)), 0.09).shape
    (2, 3, 60, 60)
    """
    poses = np.ascontiguousarray(poses, np.float64).reshape(-1, 4, 4)
    K = poses.shape[0]
    sz = np.asarray(sizes, np.float64)
    if sz.ndim < 2:
        sz = np.tile(check_size(sz, "crop size"), (K, 1))
    else:
        sz = np.ascontiguousarray(sz.reshape(K, 3))
        for row in sz:
            check_size(row, "crop size")
    nx, ny = (int(v) for v in shape)
    if nx < 1 or ny < 1 or n_ch not in (1, 2, 3):
        raise ValueError(f"images must be at least 1 x 1 pixels with 1-3 channels, got {nx} x {ny} x {n_ch}")
    pts = np.ascontiguousarray(points, np.float64).reshape(-1, 3)
    out = np.empty((K, n_ch, nx, ny), np.float32)
    if sz.max() <= NEAR_MAX:
        near, starts = _near(pts, poses, sz)
        sense_many(near, starts, np.arange(K, dtype=np.int64), poses, sz, out)
    else:
        sense_many(pts, np.array([0, len(pts)], np.int64), np.zeros(K, np.int64), poses, sz, out)
    if grow:
        dilate(out)
    return out
