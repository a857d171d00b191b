"""Rotations about the world axes and rigid transforms: the one definition every domain uses.

A **pose** is a rotation ``R`` (3 x 3, object or hand frame -> world) and a position ``c`` (3,);
:func:`transform` writes it as the 4 x 4 matrix that sensors and cameras take.

>>> import numpy as np
>>> bool(np.allclose(rz(np.pi / 2) @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]))
True
>>> transform(rz(0.0), [1.0, 2.0, 3.0])[:3, 3].tolist()
[1.0, 2.0, 3.0]
"""
from __future__ import annotations

import math

import numpy as np


def rz(theta: float) -> np.ndarray:
    """Rotation by ``theta`` about z."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def ry(theta: float) -> np.ndarray:
    """Rotation by ``theta`` about y."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rx(theta: float) -> np.ndarray:
    """Rotation by ``theta`` about x."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def transform(R, c) -> np.ndarray:
    """The 4 x 4 rigid transform of the pose ``(R, c)``: rotation ``R``, then translation ``c``."""
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, c
    return T
