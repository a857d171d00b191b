"""Footprints: the xy rectangles of objects' rotated bounding boxes, and their overlap test.

Scene generators (bottles, 6-DoF) keep objects apart with these (the authors used mesh collisions):
an object's footprint is the xy rectangle of its rotated bounding box, and two footprints overlap by
the separating-axis test of two rectangles.

>>> import numpy as np
>>> bbox = np.array([[-0.01, 0.01], [-0.02, 0.02], [0.0, 0.1]])
>>> rect, yaw = footprint(bbox, np.eye(3), 0.0)
>>> rect.tolist()
[-0.01, 0.01, -0.02, 0.02]
>>> a = footprint_rect(np.zeros(2), rect, yaw)
>>> near, touching = footprint_rect(np.array([0.015, 0.0]), rect, yaw), footprint_rect(np.array([0.02, 0.0]), rect, yaw)
>>> overlap(a, near), overlap(a, touching)
(True, False)
"""
from __future__ import annotations

import numpy as np

from ..core.rotations import rz


def box_corners(bbox: np.ndarray) -> np.ndarray:
    """The 8 corners ``(8, 3)`` of a bounding box ``bbox (3, 2)`` (per axis: lo, hi)."""
    return np.array([[bbox[0, i], bbox[1, j], bbox[2, k]] for i in (0, 1) for j in (0, 1) for k in (0, 1)])


def footprint(bbox: np.ndarray, rot: np.ndarray, yaw: float) -> tuple[np.ndarray, float]:
    """The xy rectangle of a rotated bounding box: ``(lo_x, hi_x, lo_y, hi_y)`` in the frame turned by ``yaw``."""
    c = box_corners(bbox) @ rot.T
    local = c[:, :2] @ rz(yaw)[:2, :2]          # rotate by -yaw
    return np.array([local[:, 0].min(), local[:, 0].max(), local[:, 1].min(), local[:, 1].max()]), yaw


def footprint_rect(xy, rect, yaw) -> np.ndarray:
    """World corners (4, 2) of a footprint rectangle of an object at ``xy``."""
    loc = np.array([[rect[0], rect[2]], [rect[1], rect[2]], [rect[1], rect[3]], [rect[0], rect[3]]])
    return loc @ rz(yaw)[:2, :2].T + xy


def overlap(a: np.ndarray, b: np.ndarray) -> bool:
    """Open overlap of two convex polygons (4, 2) by separating axes (touching is no overlap)."""
    for poly in (a, b):
        for i in range(4):
            e = poly[(i + 1) % 4] - poly[i]
            n = np.array([-e[1], e[0]])
            pa, pb = a @ n, b @ n
            if pa.max() <= pb.min() + 1e-12 or pb.max() <= pa.min() + 1e-12:
                return False
    return True
