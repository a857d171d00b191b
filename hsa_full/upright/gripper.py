"""The parallel-jaw hand as boxes, its collisions, and the upright grasp and place checks.

The hand (the original's ``basic_gripper_85`` opened to 0.0475 per finger) is three boxes in the
hand frame, which for the upright domains is the world frame translated to the hand centre
``c`` (approach straight down, closing along world y).  As ``[lo, hi]`` per axis (m):

========== ================ =================== =================
box        x                y                   z
========== ================ =================== =================
palm       -0.005 .. 0.005  -0.0525 .. 0.0525   0.0375 .. 0.0475
finger -y  -0.005 .. 0.005  -0.0525 .. -0.0425  -0.0375 .. 0.0375
finger +y  -0.005 .. 0.005  0.0425 .. 0.0525    -0.0375 .. 0.0375
closing    -0.005 .. 0.005  -0.0425 .. 0.0425   -0.0375 .. 0.0375
========== ================ =================== =================

* **Collision**: a box's open interior meets an object's (exact, :func:`hsa_full.upright.shapes.box_overlap`),
  or a fingertip goes below the table top (``c_z - 0.0375 < table_z``).  Touching is not a collision.
* **Grasp** (hand empty) succeeds iff the hand collides with nothing and exactly one peg has its
  top-centre in the closed closing region.  The hand-contents image is taken at ``c`` before the peg
  moves; the peg is recentred (its hand-frame y offset set to 0), carried, and leaves the scene.
  Reward -1 if it stood on a disk (which becomes free), else +1; a failed grasp gives 0, no change.
* **Place** (holding) releases the peg at ``c + grip``.  It succeeds iff an unoccupied disk holds
  the whole footprint strictly (``|xy_peg - xy_disk| < R_disk - r_peg``) and the peg bottom lies in
  ``[disk top - place_below, disk top + place_above]`` (closed).  Success: +1, the peg stays (dropped
  onto the disk top when ``settle``) and the disk is occupied.  Failure: 0 and the peg is deleted,
  as in the original.  There is no collision check on place (as in the original and the paper).

>>> import numpy as np
>>> from hsa_full.upright.scene import object_row, scene
>>> from hsa_full.upright.config import WorldConfig
>>> objs = scene([object_row("cylinder", "peg", 0.0, 0.0, [0.015, 0.06]),
...               object_row("cylinder", "disk", 0.1, 0.0, [0.04, 0.015])])
>>> held, grip, img = np.array([-1]), np.zeros((1, 3)), np.zeros((8, 8), np.float32)
>>> phys = WorldConfig().physics()
>>> move_effect(objs, held, grip, 0, 0.0, 0.0, 0.04, np.array([0.09, 0.09, 0.2375]), phys, img)  # grasp
1
>>> move_effect(objs, held, grip, 0, 0.1, 0.0, 0.06, np.array([0.09, 0.09, 0.2375]), phys, img)  # place
1
"""
from __future__ import annotations

import numpy as np
from numba import njit

from . import shapes
from .heightmap import analytic_heightmap
from .scene import DISK, KIND, LINK, PEG, PRESENT, PRM, ROLE, X, Y, YAW, Z

HAND_BOXES = np.array([
    [-0.005, 0.005, -0.0525, 0.0525, 0.0375, 0.0475],
    [-0.005, 0.005, -0.0525, -0.0425, -0.0375, 0.0375],
    [-0.005, 0.005, 0.0425, 0.0525, -0.0375, 0.0375],
])
"""Palm, finger -y, finger +y: ``[x0, x1, y0, y1, z0, z1]`` in the hand frame (m)."""
CLOSING = np.array([-0.005, 0.005, -0.0425, 0.0425, -0.0375, 0.0375])
"""The closing region between the fingers, same layout."""
FINGER_DEPTH = 0.0375
"""Fingertips are this far below the hand centre."""


@njit(cache=True)
def collides(objs, cx: float, cy: float, cz: float, table_z: float) -> bool:
    """Whether the hand centred at ``c`` collides with the table or any present object."""
    if cz - FINGER_DEPTH < table_z:
        return True
    for o in range(objs.shape[0]):
        if objs[o, PRESENT] <= 0.0:
            continue
        kind = int(objs[o, KIND])
        prm = objs[o, PRM:PRM + shapes.N_PARAMS]
        dx, dy, dz = cx - objs[o, X], cy - objs[o, Y], cz - objs[o, Z]
        for b in range(HAND_BOXES.shape[0]):
            bx = HAND_BOXES[b]
            if shapes.box_overlap(kind, prm, objs[o, YAW], dx + bx[0], dx + bx[1], dy + bx[2], dy + bx[3],
                                  dz + bx[4], dz + bx[5]):
                return True
    return False


@njit(cache=True)
def pegs_in_hand(objs, cx: float, cy: float, cz: float) -> int:
    """Row of the one present peg whose top-centre is in the closing region; -1 none, -2 several."""
    found = -1
    for o in range(objs.shape[0]):
        if objs[o, PRESENT] <= 0.0 or objs[o, ROLE] != PEG:
            continue
        top = objs[o, Z] + shapes.height(int(objs[o, KIND]), objs[o, PRM:PRM + shapes.N_PARAMS])
        dx, dy, dz = objs[o, X] - cx, objs[o, Y] - cy, top - cz
        if CLOSING[0] <= dx <= CLOSING[1] and CLOSING[2] <= dy <= CLOSING[3] and CLOSING[4] <= dz <= CLOSING[5]:
            if found >= 0:
                return -2
            found = o
    return found


@njit(cache=True)
def place_target(objs, peg: int, bx: float, by: float, bz: float, below: float, above: float) -> int:
    """Row of the first unoccupied disk that accepts ``peg`` with its base at ``b``, or -1."""
    rp = shapes.radius(int(objs[peg, KIND]), objs[peg, PRM:PRM + shapes.N_PARAMS])
    for d in range(objs.shape[0]):
        if objs[d, PRESENT] <= 0.0 or objs[d, ROLE] != DISK or objs[d, LINK] >= 0.0:
            continue
        prm = objs[d, PRM:PRM + shapes.N_PARAMS]
        rd = shapes.radius(int(objs[d, KIND]), prm)
        top = objs[d, Z] + shapes.height(int(objs[d, KIND]), prm)
        ex, ey = bx - objs[d, X], by - objs[d, Y]
        if np.sqrt(ex * ex + ey * ey) < rd - rp and top - below <= bz <= top + above:
            return d
    return -1


@njit(cache=True)
def move_effect(objs, held, grip, b: int, cx: float, cy: float, cz: float, hand_crop, phys, hand_image) -> int:
    """Grasp (hand ``held[b]`` empty) or place at hand centre ``c``; updates in place, returns the reward.

    ``objs`` is one scene's table, ``held (B,)`` and ``grip (B, 3)`` the batch's hand state (held
    row or -1; the held peg's base offset from the hand centre), ``hand_image (n_x, n_y)`` float32.
    """
    k = held[b]
    if k < 0:
        if collides(objs, cx, cy, cz, phys.table_z):
            return 0
        k = pegs_in_hand(objs, cx, cy, cz)
        if k < 0:
            return 0
        analytic_heightmap(objs, cx, cy, cz, hand_crop[0], hand_crop[1], hand_crop[2], phys.image_table_z,
                  phys.square, hand_image)
        grip[b, 0], grip[b, 1], grip[b, 2] = objs[k, X] - cx, 0.0, objs[k, Z] - cz
        objs[k, PRESENT] = 0.0
        held[b] = k
        d = int(objs[k, LINK])
        if d >= 0:
            objs[d, LINK] = -1.0
            objs[k, LINK] = -1.0
            return -1
        return 1
    bx, by, bz = cx + grip[b, 0], cy + grip[b, 1], cz + grip[b, 2]
    held[b] = -1
    grip[b, 0], grip[b, 1], grip[b, 2] = 0.0, 0.0, 0.0
    hand_image[:, :] = 0.0
    d = place_target(objs, k, bx, by, bz, phys.place_below, phys.place_above)
    if d < 0:
        return 0
    if phys.settle:
        bz = objs[d, Z] + shapes.height(int(objs[d, KIND]), objs[d, PRM:PRM + shapes.N_PARAMS])
    objs[k, X], objs[k, Y], objs[k, Z] = bx, by, bz
    objs[k, PRESENT] = 1.0
    objs[k, LINK] = d
    objs[d, LINK] = k
    return 1
