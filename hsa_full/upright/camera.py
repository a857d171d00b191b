"""A simulated top-down depth camera: ray casting against the table and the analytic shapes.

It produces the cloud ``C`` of the move-effect system: a pinhole camera at ``(0, 0, height)``
above the table looking straight down, ``pixels x pixels`` rays, each returning the first surface
hit (the table plane or an object, via :func:`hsa_full.upright.shapes.ray_hit`), optionally with Gaussian
noise along the ray.  Objects occlude the table and each other as a real sensor would; the
complete-surface cloud of :func:`hsa_full.upright.scene.scene_cloud` is the occlusion-free alternative.

>>> import numpy as np
>>> from hsa_full.upright.scene import object_row, scene
>>> objs = scene([object_row("cylinder", "peg", 0.0, 0.0, [0.02, 0.05])])
>>> pts, ids = capture(objs, DepthCamera(pixels=32))
>>> pts.shape, round(float(pts[ids == 0, 2].max()), 6)
((1024, 3), 0.05)
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from . import shapes
from .scene import KIND, PRESENT, PRM, X, Y, YAW, Z


@dataclass(frozen=True)
class DepthCamera:
    """Pinhole depth camera looking down at the workspace centre."""

    height: float = 1.0
    """Camera height above the table top (m)."""
    pixels: int = 256
    """Image side; one ray per pixel."""
    half_width: float = 0.25
    """Half of the field of view at the table top (m): the focal length is ``pixels/2 * height / half_width``."""
    noise: float = 0.0
    """Standard deviation of the depth noise along each ray (m)."""

    def __post_init__(self) -> None:
        if not all(math.isfinite(v) and v > 0 for v in (self.height, self.half_width)):
            raise ValueError(f"camera height and half width must be positive, got {self.height}, {self.half_width}")
        if not isinstance(self.pixels, int) or self.pixels < 1:
            raise ValueError(f"camera image size must be >= 1 pixel, got {self.pixels!r}")
        if not (math.isfinite(self.noise) and self.noise >= 0):
            raise ValueError(f"camera noise must be >= 0, got {self.noise}")


@njit(cache=True)
def cast(objs, cam_z: float, pixels: int, half_width: float, table_z: float, noise: float, rng,
         points, ids) -> int:
    """Cast all rays; writes hits to ``points (pixels^2, 3)`` and ``ids`` (object row, -1 table); returns the count."""
    f = 0.5 * pixels * (cam_z - table_z) / half_width
    m = 0
    for i in range(pixels):
        for j in range(pixels):
            dx, dy, dz = (i + 0.5 - 0.5 * pixels) / f, (j + 0.5 - 0.5 * pixels) / f, -1.0
            nrm = math.sqrt(dx * dx + dy * dy + 1.0)
            dx, dy, dz = dx / nrm, dy / nrm, dz / nrm
            best = (table_z - cam_z) / dz
            who = -1
            for o in range(objs.shape[0]):
                if objs[o, PRESENT] <= 0.0:
                    continue
                kind = int(objs[o, KIND])
                prm = objs[o, PRM:PRM + shapes.N_PARAMS]
                yaw = objs[o, YAW]
                ox, oy, oz = shapes.to_local(0.0, 0.0, cam_z, objs[o, X], objs[o, Y], objs[o, Z], yaw)
                c, s = math.cos(yaw), math.sin(yaw)
                t = shapes.ray_hit(kind, prm, ox, oy, oz, c * dx + s * dy, -s * dx + c * dy, dz)
                if t < best:
                    best, who = t, o
            if noise > 0.0:
                best += noise * rng.standard_normal()
            points[m, 0], points[m, 1], points[m, 2] = best * dx, best * dy, cam_z + best * dz
            ids[m] = who
            m += 1
    return m


def capture(objs: np.ndarray, camera: DepthCamera = DepthCamera(), table_z: float = 0.0,
            rng: np.random.Generator | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The cloud one camera shot of a scene sees: ``(points (M, 3), ids (M,))``."""
    if camera.noise > 0 and rng is None:
        raise ValueError("a noisy camera needs an rng (numpy Generator)")
    n = camera.pixels**2
    pts, ids = np.empty((n, 3)), np.empty(n, np.int64)
    m = cast(np.ascontiguousarray(objs, np.float64), table_z + camera.height, camera.pixels, camera.half_width,
             table_z, camera.noise, np.random.default_rng(0) if rng is None else rng, pts, ids)
    return pts[:m], ids[:m]
