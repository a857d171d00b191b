"""A scripted expert for 6-DoF pick-place, reading the true scene (not the images).

At the first decision of a grasp stage it plans a grasp and the place that follows, both at **lattice
poses** (what HSA can reach: the nearest cell at each position level, then the nearest angle at each
orientation level, :func:`descend_pose`), each checked by the world's own tests
(:func:`~hsa_full.sixdof.success.grasp_test`, :func:`~hsa_full.sixdof.success.place_test`):

* **grasp** candidates per graspable object, in slot order: top-down hands over the object's centre of
  samples and its origin, 1-3 cm below its top, closing along 12 yaws (blocks: along their horizontal
  faces first); an upright mug also gets rim grasps (the fingers across the wall, away from the handle);
* **place** candidates for the grip a passing grasp gives: the object turned upright (mugs, bottles:
  the least rotation taking its axis to world z; blocks keep their resting orientation), turned by 4 yaws
  about world z, its lowest point 4-8 mm above the support's top (another block's top; a coaster's; the
  table for a mug, at the place it was taken from, then at points around it).

The first grasp with a passing place wins; at the place stage the place is planned again for the grip
actually held.  Each level then takes the cell or angle of the plan.  It is an upper reference for
learners and an end-to-end test that the world's rules can be met from its action lattice.

>>> import numpy as np
>>> from hsa_full.sixdof.config import SixdofConfig
>>> from hsa_full.sixdof.world import SixdofBatch
>>> w = SixdofBatch(2, world=SixdofConfig(set_size=20)); w.reset(np.random.default_rng(0))
>>> ex = Expert(w); ret = np.zeros(2)
>>> while not w.done.all():
...     ret += w.step(ex.actions())
>>> ret.tolist()
[2.0, 2.0]
"""
from __future__ import annotations

import math

import numpy as np

from ..core.expert import PlanningExpert, descend
from ..core.levels import HSALevels
from ..core.rotations import ry, rz
from ..objects.sets import BLOCK, COASTER
from .objects import MUG
from .success import Grip, geometry, grasp_test, place_test
from .world import SixdofBatch

GAPS = (0.004, 0.008)
"""Heights of the held object's lowest point over its support that the place candidates try (m)."""


def nearest_angle(angles: np.ndarray, theta: float, full_turn: bool) -> int:
    """Index of the angle of ``angles`` nearest ``theta`` (modulo 2 pi where the level covers a full turn).

    >>> nearest_angle(np.array([-1.0, 0.5, 2.0]), 0.6, False), nearest_angle(np.array([-3.0, 0.0, 3.0]), 3.2, True)
    (1, 0)
    """
    d = np.asarray(angles, np.float64) - float(theta)
    if full_turn:
        d = (d + math.pi) % (2 * math.pi) - math.pi
    return int(np.argmin(np.abs(d)))


def descend_pose(levels: HSALevels, R: np.ndarray, c: np.ndarray) -> tuple[list[int], np.ndarray, np.ndarray]:
    """The lattice pose nearest the hand pose ``(R, c)``: the action of each level and the pose reached.

    Positions: the nearest cell level by level (:func:`hsa_full.core.expert.descend`).  Orientations, level by level:
    the angle nearest the residual rotation's angle about that level's axis (approach: hand z; binormal: hand y).

    >>> from hsa_full.core.levels import level_preset
    >>> acts, R2, c2 = descend_pose(level_preset("sixdof"), rz(0.3), np.array([0.01, 0.02, 0.05]))
    >>> len(acts), bool(np.abs(R2 - rz(0.3)).max() < 0.06), bool(np.abs(c2 - [0.01, 0.02, 0.05]).max() < 0.002)
    (6, True, True)
    """
    acts, p = descend(levels, c)
    Rc = np.eye(3)
    R = np.asarray(R, np.float64)
    for o in levels.orientations:
        M = Rc.T @ R
        if o.axis == "approach":
            z = M[:, 2]
            if math.hypot(z[0], z[1]) > 1e-6:
                theta = math.atan2(z[1], z[0])                 # turn the approach's tilt into the binormal's plane
                nxt = [q for q in levels.orientations[len(acts) - levels.L + 1:]]
                if not any(q.axis == "binormal" for q in nxt):
                    theta = math.atan2(M[1, 0], M[0, 0])
            else:
                theta = math.atan2(M[1, 0], M[0, 0])
            turn = rz
        else:
            theta = math.atan2(M[0, 2], M[2, 2])
            turn = ry
        A = o.angles()
        k = nearest_angle(A, theta, o.d >= 2 * math.pi - 1e-9)
        acts.append(k)
        Rc = Rc @ turn(float(A[k]))
    return acts, Rc, p


def _frame_y(y: np.ndarray) -> np.ndarray:
    """A top-down hand (z = world up) closing along the horizontal part of ``y``."""
    y = np.array([y[0], y[1], 0.0])
    y /= np.linalg.norm(y)
    z = np.array([0.0, 0.0, 1.0])
    return np.stack([np.cross(y, z), y, z], axis=1)


def _upright(Ro: np.ndarray, prefer: np.ndarray) -> np.ndarray:
    """The least rotation taking the object axis ``Ro[:, 2]`` to world z (Rodrigues); an object upside down turns
    half a turn about the horizontal part of ``prefer`` (the hand's approach, which then stays as it is)."""
    a = Ro[:, 2]
    v = np.cross(a, [0.0, 0.0, 1.0])
    s, cth = np.linalg.norm(v), a[2]
    if s < 1e-3 and cth < 0:
        k = np.array([prefer[0], prefer[1], 0.0])
        k = k / np.linalg.norm(k) if np.linalg.norm(k) > 1e-6 else np.array([1.0, 0.0, 0.0])
        return 2.0 * np.outer(k, k) - np.eye(3)
    if s < 1e-9:
        return np.eye(3)
    k = v / s
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * K + (1 - cth) * K @ K


class Expert(PlanningExpert):
    """Plans per scene and stage on the true scene state, then descends the levels (module doc); a plan is the
    action of every level."""

    def __init__(self, world: SixdofBatch, yaws: int = 12, max_grasps: int = 6):
        if not isinstance(world, SixdofBatch):
            raise ValueError(f"world must be a SixdofBatch, got {type(world).__name__}")
        super().__init__(world)
        self.yaws, self.max_grasps = int(yaws), int(max_grasps)

    # ------------------------------------------------------------------ grasps
    def grasp_candidates(self, b: int, k: int):
        """Hand poses ``(R, c)`` to try on slot ``k`` of scene ``b`` (module doc), best first."""
        w = self.w
        g = w.geometry(b)
        objs = w.objects
        o = int(g.obj[k])
        kind = int(objs.kind[o])
        P = g.points[g.start[k]:g.start[k + 1]]
        Ro, po = g.rot[k], g.pos[k]
        top = float(P[:, 2].max())
        low = w.world.table_z + 0.0375 + 0.001
        ys = []
        if kind == BLOCK:
            ys += [Ro[:, i] for i in np.argsort(np.abs(Ro[2]))[:2]]
        elif abs(Ro[2, 2]) < 0.7:                          # lying: close across the axis, which then turns upright
            ys.append(np.cross([0.0, 0.0, 1.0], Ro[:, 2]))
        ys += [np.array([math.cos(t), math.sin(t), 0.0]) for t in np.arange(self.yaws) * math.pi / self.yaws]
        out = []
        if kind == MUG and Ro[2, 2] > 0.9:
            rim = P[P[:, 2] > top - 0.002]
            r = np.linalg.norm((rim - po)[:, :2], axis=1)
            r_mid = float(np.median(r)) if r.size else 0.0
            hx = -Ro[:, 0]                                   # away from the handle (+x of the mug)
            for ang in (0.0, math.pi / 2, -math.pi / 2, math.pi / 4, -math.pi / 4):
                u = rz(ang) @ hx
                u[2] = 0.0
                u /= np.linalg.norm(u)
                for d in (0.012, 0.02):
                    out.append((_frame_y(u), np.array([po[0] + r_mid * u[0], po[1] + r_mid * u[1], max(top - d, low)])))
        if kind == MUG and abs(Ro[2, 2]) < 0.7:             # lying mug: into the opening, across the wall at its top
            a = Ro[:, 2]
            rim = P[(P - po) @ a > float(((P - po) @ a).max()) - 0.002]
            if rim.size:
                q = rim[np.argmax(rim[:, 2])]
                y = np.array([0.0, 0.0, 1.0])
                z = np.array([a[0], a[1], 0.0]) / np.linalg.norm(a[:2])
                R = np.stack([np.cross(y, z), y, z], axis=1)
                for d in (0.005, 0.0, 0.01):
                    out.append((R, q - np.array([0.0, 0.0, d]) + 0.005 * z))
        centres = [P[:, :2].mean(axis=0), po[:2]]
        for d in (0.015, 0.01, 0.025):
            for xy in centres:
                for y in ys:
                    out.append((_frame_y(y), np.array([xy[0], xy[1], max(top - d, low)])))
        side = []
        if kind != BLOCK:                                  # side grasps: approach horizontal, close across the body
            zlo, zhi = float(P[:, 2].min()), top
            r = float(np.linalg.norm((P - po)[:, :2], axis=1).max()) if abs(Ro[2, 2]) > 0.7 else 0.5 * (zhi - zlo)
            for t in np.arange(8) * math.pi / 4:
                h = np.array([math.cos(t), math.sin(t), 0.0])   # the approach
                for y in (np.array([-h[1], h[0], 0.0]), np.array([0.0, 0.0, 1.0])):
                    z = -h
                    R = np.stack([np.cross(y, z), y, z], axis=1)
                    back = max(0.0, r + 0.003 - 0.0375)
                    for f in (0.5, 0.35, 0.65):
                        q = np.array([po[0], po[1], zlo + f * (zhi - zlo)]) + back * z
                        side.append((R, q))
        return side + out if Ro[2, 2] < -0.7 else out + side

    def _grasp_plan(self, b: int):
        w = self.w
        g = w.geometry(b)
        objs = w.objects
        for k in np.flatnonzero(g.present):
            k = int(k)
            if int(objs.kind[g.obj[k]]) == COASTER:
                continue
            tried = 0
            for R, c in self.grasp_candidates(b, k):
                acts, R2, c2 = descend_pose(w.levels, R, c)
                out = grasp_test(objs, g, R2, c2, w.tol)
                if out.grip is None or out.slot != k:
                    continue
                place = self._place_plan(b, out.grip, R2, c2)
                if place is not None:
                    return acts
                tried += 1
                if tried >= self.max_grasps:
                    break
        return None

    # ------------------------------------------------------------------ places
    def place_candidates(self, b: int, grip: Grip, R_g: np.ndarray, c_g: np.ndarray):
        """Hand poses ``(R, c)`` to try for placing ``grip`` held at grasp pose ``(R_g, c_g)`` (module doc)."""
        w = self.w
        g = w.geometry(b)
        objs = w.objects
        kind = int(objs.kind[grip.obj])
        Ro = R_g @ grip.rot
        po_g = c_g + R_g @ grip.pos
        Q = np.eye(3) if kind == BLOCK else _upright(Ro, R_g[:, 2])
        pts = objs.points[objs.start[grip.obj]:objs.start[grip.obj + 1]]
        spots = []                                          # (x, y, support top z)
        if kind == MUG:
            spots.append((po_g[0], po_g[1], w.world.table_z))
            for r in (0.06, 0.1):
                for a in np.arange(8) * math.pi / 4:
                    spots.append((po_g[0] + r * math.cos(a), po_g[1] + r * math.sin(a), w.world.table_z))
        else:
            want = BLOCK if kind == BLOCK else COASTER
            for j in np.flatnonzero(g.present):
                if j == grip.slot or int(objs.kind[g.obj[j]]) != want:
                    continue
                Pj = g.points[g.start[j]:g.start[j + 1]]
                spots.append((g.pos[j, 0], g.pos[j, 1], float(Pj[:, 2].max())))
        out = []
        for x, y, ztop in spots:
            for psi in (0.0, math.pi / 2, -math.pi / 2, math.pi):
                R = rz(psi) @ Q @ R_g
                Ro2 = R @ grip.rot
                zmin = float((pts @ Ro2[2]).min())
                for gap in GAPS:
                    po = np.array([x, y, ztop + gap - zmin])
                    out.append((R, po - R @ grip.pos))
        return out

    def _place_plan(self, b: int, grip: Grip, R_g: np.ndarray, c_g: np.ndarray):
        w = self.w
        g = w.geometry(b)
        if g.present[grip.slot]:                            # planning before the grasp: the object leaves the scene
            present = g.present.copy()
            present[grip.slot] = False
            g = geometry(w.objects, g.obj, g.rot, g.pos, present, g.table_z)
        for R, c in self.place_candidates(b, grip, R_g, c_g):
            if R[2, 2] < -0.05:                              # the approach would point up: out of reach
                continue
            acts, R2, c2 = descend_pose(w.levels, R, c)
            if all(place_test(w.objects, g, grip, R2, c2, w.tol).good):
                return acts
        return None

    # ------------------------------------------------------------------ actions
    def plan(self, b: int):
        w = self.w
        return self._place_plan(b, w.grip(b), w.last_rot[b], w.last_pos[b]) if w.holding[b] else self._grasp_plan(b)

    def action(self, plan, b: int, level: int) -> int:
        return plan[level]
