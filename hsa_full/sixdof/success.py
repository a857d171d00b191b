"""Success tests of 6-DoF pick-place at arbitrary hand poses: grasps, places, sparse and shaped rewards.

A hand pose is ``(R, c)`` as in :mod:`hsa_full.objects.hand` (columns of ``R``: hand x, the finger
thickness; hand y, the closing direction; hand z = -approach; ``c`` the hand centre); the hand is
its three boxes.  Every test runs on the scene's **complete** object samples and normals (the stored
2 mm clouds of each object, moved to its pose), as the authors' did, never on the sensed cloud.

**Grasp** (:func:`grasp_test`) at ``(R, c)``:

1. *hand free*: no sample of any present object (every kind, coasters included) strictly inside a
   hand box, and no box corner below the table (:func:`hsa_full.objects.hand.hand_collides`);
2. *target*: with ``target="one"`` (the default) exactly one graspable object (block, mug or bottle;
   coasters are not graspable) has a sample in the closing region; with ``target="nearest"`` (the
   authors' 6-DoF rule) the graspable object whose origin is nearest ``c``;
3. *antipodal* on the target's samples (:func:`hsa_full.objects.hand.antipodal`) with a friction cone
   of 10 degrees for blocks and 15 for mugs and bottles.

The grasp holds the target iff its reward is positive; the object then follows the hand rigidly:
:class:`Grip` stores its pose in the hand frame, ``R^T R_o`` and ``R^T (p_o - c)``.

**Place** (:func:`place_test`) of the held object at hand pose ``(R, c)``: the object's pose is
``(R R_h, c + R p_h)``; the kind of the held object picks the task:

=========== =========================================== ====================================================
held        orientation                                 position
=========== =========================================== ====================================================
block       some block axis within 15 deg of vertical   the vertical through its origin meets another block;
                                                        its bottom along that line at most 1.5 cm above that
                                                        block's top along it
mug         mug z within 20 deg of up                   its lowest sample 0 to 3 cm above the table
bottle      bottle z within 15 deg of up                the vertical through its origin meets a coaster (the
                                                        origin is over the disc); bottom at most 2 cm above it
=========== =========================================== ====================================================

and *collision-free*: the hand (boxes) against every other object and the table, and the held object
against every other object and the table: no held sample moved ``contact`` inward along its normal lies
inside another object (the objects' closed inside tests), no other object's sample moved likewise lies
inside the held object, and none of the held samples so moved lies below the table.  ``contact``
(0.5 mm) is the depth below which two surfaces only touch, so a block resting exactly on another is free.

**Rewards.**  ``rewards="sparse"`` (the paper's): a grasp gives 1 iff hand free, target and antipodal
(good cone) hold; a place gives 1 iff every good condition holds; else 0.  ``rewards="shaped"`` (the
authors' earlier code, docs/sixdof.md): each test has three conditions, each with a *good* and a looser
*half* version; the reward is 0 if any half version fails, else ``(good ones met + 1) / 4`` (0, .25,
.5, .75 or 1).  Grasp conditions: approach (blocks: within 45 / 65 deg of world down; mugs and
bottles: the angle between -approach and the object's z at most 110 / 130 deg), antipodal (10 / 20
deg blocks, 15 / 30 mugs and bottles), collision (hand free / free after backing off 1 cm along
-approach).  Place conditions: orientation (15 / 30, 20 / 40, 15 / 30 deg), position (heights 1.5 / 3
cm, mug bottom in [0, 3] / [-1, 4] cm, 2 / 4 cm), collision (good: hand and object free; half: the
hand free or free backed off 1 cm, and the object free or free raised by 2 cm - mugs: 1 cm along
their own z).

A 4 cm block on the table, grasped from above across its y faces, is held; with the jaws turned 11
degrees off the faces (10-degree cone) it is not:

>>> import numpy as np
>>> from hsa_full.core.rotations import rz
>>> from hsa_full.sixdof.objects import boxes
>>> objs = boxes([[0.04, 0.04, 0.04]])
>>> g = geometry(objs, [0], [np.eye(3)], [[0.0, 0.0, 0.02]])
>>> top = np.array([0.0, 0.0, 0.04])
>>> out = grasp_test(objs, g, rz(0.0), top)
>>> out.slot, out.reward, out.grip.pos.round(3).tolist()
(0, 1.0, [0.0, 0.0, -0.02])
>>> grasp_test(objs, g, rz(np.radians(11.0)), top).reward
0.0
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from ..objects.clouds import build_cloud
from ..objects.hand import antipodal, count_in_closing, hand_collides
from ..objects.sets import BLOCK, BOTTLE, COASTER
from .objects import MUG, KIND_NAMES, SixdofSet, inside, object_cloud

GRASPABLE = (BLOCK, MUG, BOTTLE)
"""Kinds a grasp may hold (coasters are supports only)."""
SUPPORT = {BLOCK: BLOCK, BOTTLE: COASTER}
"""Kind of the object each held kind must be placed on (a mug goes on the table)."""
LINE_STEP = 0.0005
"""Step of the vertical line's march through an object (m); its ends are then refined by bisection."""
GROW = 0.001
"""Bounding boxes of the samples are grown by this before an inside test (m): a curved object's smooth surface
lies up to 0.5 mm outside its samples' box."""
TARGETS = ("one", "nearest")
REWARDS = ("sparse", "shaped")


# ------------------------------------------------------------------------------- tolerances
def _deg(name, v, lo=0.0, hi=180.0):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not lo < v <= hi:
        raise ValueError(f"{name} must be an angle in ({lo:g}, {hi:g}] degrees, got {v!r}")


def _length(name, v, lo=0.0):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not v > lo:
        raise ValueError(f"{name} must be a length > {lo:g} (m), got {v!r}")


@dataclass(frozen=True)
class Tolerances:
    """Rules and tolerances of the success tests (module doc); angles in degrees, lengths in metres.

    Each ``*_half`` is the looser version of the condition before it, used by the shaped rewards only.

    >>> Tolerances().cone_block, Tolerances(rewards="shaped").rewards
    (10.0, 'shaped')
    >>> Tolerances(cone=40.0)
    Traceback (most recent call last):
    ...
    ValueError: cone_half (30.0) must be at least cone (40.0)
    >>> Tolerances(target="first")
    Traceback (most recent call last):
    ...
    ValueError: target must be one of one, nearest; got 'first'
    """

    target: str = "one"
    """``"one"``: exactly one graspable object in the closing region; ``"nearest"``: the origin nearest ``c``."""
    rewards: str = "sparse"
    """``"sparse"`` (the paper: grasp 1, place 1) or ``"shaped"`` (the authors' earlier code)."""
    cone_block: float = 10.0
    cone_block_half: float = 20.0
    cone: float = 15.0
    """Friction cone of mugs and bottles."""
    cone_half: float = 30.0
    contact_width: float = 0.01
    """Width of the antipodal rule's extreme-y contact bands."""
    max_antipodal_dist: float = 0.01
    """A left and a right contact must be closer than this in hand (x, z)."""
    approach_block: float = 45.0
    """Blocks (shaped grasp): the approach within this of world down."""
    approach_block_half: float = 65.0
    approach_object: float = 110.0
    """Mugs and bottles (shaped grasp): the angle between -approach and the object's z at most this."""
    approach_object_half: float = 130.0
    backoff: float = 0.01
    """Half collision version: the hand moved this far back along -approach."""
    block_axis: float = 15.0
    block_axis_half: float = 30.0
    block_height: float = 0.015
    block_height_half: float = 0.03
    mug_upright: float = 20.0
    mug_upright_half: float = 40.0
    mug_bottom: tuple[float, float] = (0.0, 0.03)
    """The mug's lowest sample, above the table (m): ``[lo, hi]``."""
    mug_bottom_half: tuple[float, float] = (-0.01, 0.04)
    bottle_upright: float = 15.0
    bottle_upright_half: float = 30.0
    bottle_height: float = 0.02
    bottle_height_half: float = 0.04
    raise_object: float = 0.02
    """Half collision version of a placed block or bottle: raised this far (world up)."""
    raise_mug: float = 0.01
    """Half collision version of a placed mug: moved this far along its own z."""
    contact: float = 0.0005
    """Penetration depth (m) below which the held object only touches another object or the table."""

    def __post_init__(self) -> None:
        if self.target not in TARGETS:
            raise ValueError(f"target must be one of {', '.join(TARGETS)}; got {self.target!r}")
        if self.rewards not in REWARDS:
            raise ValueError(f"rewards must be one of {', '.join(REWARDS)}; got {self.rewards!r}")
        for good, hi in (("cone_block", 90.0), ("cone", 90.0), ("approach_block", 180.0), ("approach_object", 180.0),
                         ("block_axis", 90.0), ("mug_upright", 180.0), ("bottle_upright", 180.0)):
            half = good + "_half"
            _deg(good, getattr(self, good), hi=hi)
            _deg(half, getattr(self, half), hi=hi)
            if getattr(self, half) < getattr(self, good):
                raise ValueError(f"{half} ({getattr(self, half)}) must be at least {good} ({getattr(self, good)})")
            object.__setattr__(self, good, float(getattr(self, good)))
            object.__setattr__(self, half, float(getattr(self, half)))
        for name in ("contact_width", "max_antipodal_dist", "backoff", "raise_object", "raise_mug", "contact"):
            _length(name, getattr(self, name))
            object.__setattr__(self, name, float(getattr(self, name)))
        for good in ("block_height", "bottle_height"):
            half = good + "_half"
            _length(good, getattr(self, good))
            _length(half, getattr(self, half))
            if getattr(self, half) < getattr(self, good):
                raise ValueError(f"{half} ({getattr(self, half)}) must be at least {good} ({getattr(self, good)})")
        for name in ("mug_bottom", "mug_bottom_half"):
            v = getattr(self, name)
            ok = (isinstance(v, (tuple, list)) and len(v) == 2
                  and all(isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) for x in v))
            if not ok or not v[0] <= v[1]:
                raise ValueError(f"{name} must be a range (lo, hi) with lo <= hi (m), got {v!r}")
            object.__setattr__(self, name, (float(v[0]), float(v[1])))
        (a, b), (c, d) = self.mug_bottom, self.mug_bottom_half
        if not (c <= a and b <= d):
            raise ValueError(f"mug_bottom_half {self.mug_bottom_half} must contain mug_bottom {self.mug_bottom}")

    def grasp_cone(self, kind: int, half: bool = False) -> float:
        """Friction cone (rad) of an object kind's antipodal test.

        >>> round(math.degrees(Tolerances().grasp_cone(BLOCK)), 6), round(math.degrees(Tolerances().grasp_cone(MUG)), 6)
        (10.0, 15.0)
        """
        if kind == BLOCK:
            return math.radians(self.cone_block_half if half else self.cone_block)
        return math.radians(self.cone_half if half else self.cone)


# ------------------------------------------------------------------------------- the scene
class Geometry(NamedTuple):
    """One scene's slots and complete world samples (:func:`geometry`); slot ``k`` owns
    ``points[start[k]:start[k + 1]]`` (empty when absent)."""
    obj: np.ndarray       # int64 (S,)
    present: np.ndarray   # bool (S,)
    rot: np.ndarray       # float64 (S, 3, 3)
    pos: np.ndarray       # float64 (S, 3)
    points: np.ndarray    # float64 (M, 3)
    normals: np.ndarray   # float64 (M, 3)
    start: np.ndarray     # int64 (S + 1,)
    table_z: float


def geometry(objects: SixdofSet, obj, rot, pos, present=None, table_z: float = 0.0) -> Geometry:
    """A scene from slot arrays: object indices ``(S,)``, rotations ``(S, 3, 3)``, positions ``(S, 3)``.

    >>> from hsa_full.sixdof.objects import boxes
    >>> g = geometry(boxes([[0.02, 0.02, 0.02]] * 2), [0, 1], [np.eye(3)] * 2, [[0, 0, 0.01], [0.1, 0, 0.01]],
    ...              present=[True, False])
    >>> g.start.tolist() == [0, len(g.points), len(g.points)]
    True
    """
    obj = np.ascontiguousarray(obj, np.int64).reshape(-1)
    S = obj.size
    present = np.ones(S, np.bool_) if present is None else np.ascontiguousarray(present, np.bool_).reshape(-1)
    rot = np.ascontiguousarray(rot, np.float64).reshape(S, 3, 3)
    pos = np.ascontiguousarray(pos, np.float64).reshape(S, 3)
    if present.size != S:
        raise ValueError(f"present: one flag per slot ({S}), got {present.size}")
    if S and (obj.min() < 0 or obj.max() >= len(objects)):
        raise ValueError(f"obj: indices must lie in [0, {len(objects)}), got {obj.tolist()}")
    m = int(sum(objects.start[o + 1] - objects.start[o] for o, p in zip(obj, present) if p))
    pts, nrm, start = np.empty((m, 3)), np.empty((m, 3)), np.empty(S + 1, np.int64)
    build_cloud(objects.points, objects.normals, objects.start, obj, present, rot, pos, pts, nrm, start)
    return Geometry(obj, present, rot, pos, pts, nrm, start, float(table_z))


def scene_geometry(objects: SixdofSet, scenes: dict, b: int, table_z: float = 0.0) -> Geometry:
    """:func:`geometry` of scene ``b`` of :func:`hsa_full.sixdof.scene.new_scenes` (copies of its slots).

    >>> from hsa_full.sixdof.config import SixdofConfig
    >>> from hsa_full.sixdof.scene import new_scenes, task_objects
    >>> cfg = SixdofConfig(set_size=10)
    >>> s = new_scenes(np.random.default_rng(0), 1, cfg)
    >>> g = scene_geometry(task_objects(cfg).objects, s, 0)
    >>> int(g.start[-1]) == len(g.points), g.present.tolist() == s["present"][0].tolist()
    (True, True)
    """
    return geometry(objects, scenes["obj"][b].copy(), scenes["rot"][b].copy(), scenes["pos"][b].copy(),
                    scenes["present"][b].copy(), table_z)


def _radius(objects: SixdofSet, o: int) -> float:
    """Bounding radius about the origin of object ``o``'s solid (m)."""
    return float(np.linalg.norm(np.abs(objects.bbox[o]).max(axis=1))) + GROW


# ------------------------------------------------------------------------------- kernels
@njit(cache=True)
def _inside_world(kind, dims, bbox, prof_r, shape, R, p, x, y, z) -> bool:
    dx, dy, dz = x - p[0], y - p[1], z - p[2]
    qx = R[0, 0] * dx + R[1, 0] * dy + R[2, 0] * dz
    qy = R[0, 1] * dx + R[1, 1] * dy + R[2, 1] * dz
    qz = R[0, 2] * dx + R[1, 2] * dy + R[2, 2] * dz
    return inside(kind, dims, bbox, prof_r, shape, qx, qy, qz)


@njit(cache=True)
def line_span(kind, dims, bbox, prof_r, shape, R, p, x, y, z0, z1, step):
    """Lowest and highest z of the vertical world line through ``(x, y)``, ``z0 <= z <= z1``, inside the object at
    pose ``(R, p)`` (``nan, nan`` if the march at ``step`` finds none).

    The line is marched at ``step``; its first and last inside samples are refined by bisection against their
    outside neighbours, so the ends are exact where the chord is longer than ``step``.
    """
    n = int(math.ceil((z1 - z0) / step)) + 1
    dz = (z1 - z0) / max(n - 1, 1)
    first, last = -1, -1
    for i in range(n):
        if _inside_world(kind, dims, bbox, prof_r, shape, R, p, x, y, z0 + i * dz):
            if first < 0:
                first = i
            last = i
    if first < 0:
        return np.nan, np.nan
    lo, hi = z0 + first * dz, z0 + last * dz
    if first > 0:
        a, b = lo - dz, lo                    # a outside, b inside
        for _ in range(50):
            m = 0.5 * (a + b)
            if _inside_world(kind, dims, bbox, prof_r, shape, R, p, x, y, m):
                b = m
            else:
                a = m
        lo = b
    if last < n - 1:
        a, b = hi, hi + dz                    # a inside, b outside
        for _ in range(50):
            m = 0.5 * (a + b)
            if _inside_world(kind, dims, bbox, prof_r, shape, R, p, x, y, m):
                a = m
            else:
                b = m
        hi = a
    return lo, hi


@njit(cache=True)
def penetrates(points, normals, depth, kind, dims, bbox, prof_r, shape, R, p, grow) -> bool:
    """Whether some world sample moved ``depth`` inward (``points - depth * normals``) lies inside the object at
    pose ``(R, p)`` (its closed inside test, after a reject by its samples' box grown by ``grow``)."""
    for i in range(points.shape[0]):
        x = points[i, 0] - depth * normals[i, 0]
        y = points[i, 1] - depth * normals[i, 1]
        z = points[i, 2] - depth * normals[i, 2]
        dx, dy, dz = x - p[0], y - p[1], z - p[2]
        qx = R[0, 0] * dx + R[1, 0] * dy + R[2, 0] * dz
        if qx < bbox[0, 0] - grow or qx > bbox[0, 1] + grow:
            continue
        qy = R[0, 1] * dx + R[1, 1] * dy + R[2, 1] * dz
        if qy < bbox[1, 0] - grow or qy > bbox[1, 1] + grow:
            continue
        qz = R[0, 2] * dx + R[1, 2] * dy + R[2, 2] * dz
        if qz < bbox[2, 0] - grow or qz > bbox[2, 1] + grow:
            continue
        if inside(kind, dims, bbox, prof_r, shape, qx, qy, qz):
            return True
    return False


@njit(cache=True)
def lowest(points, normals, depth) -> float:
    """Lowest z of the world samples moved ``depth`` inward (``inf`` for none)."""
    best = np.inf
    for i in range(points.shape[0]):
        z = points[i, 2] - depth * normals[i, 2]
        if z < best:
            best = z
    return best


# ------------------------------------------------------------------------------- collisions
def hand_free(geom: Geometry, R: np.ndarray, c: np.ndarray, skip: int = -1) -> bool:
    """No sample of a present object (but slot ``skip``) strictly inside a hand box, no box corner below the table.

    >>> from hsa_full.core.rotations import rz
    >>> from hsa_full.sixdof.objects import boxes
    >>> g = geometry(boxes([[0.04, 0.04, 0.04]]), [0], [np.eye(3)], [[0.0, 0.0, 0.02]])
    >>> hand_free(g, rz(0.0), np.array([0.0, 0.0, 0.04])), hand_free(g, rz(0.0), np.array([0.0, 0.0, 0.01]))
    (True, False)
    """
    R, c = np.ascontiguousarray(R, np.float64), np.ascontiguousarray(c, np.float64)
    if skip < 0 or not geom.present[skip]:
        return not hand_collides(geom.points, R, c, geom.table_z)
    a, b = geom.start[skip], geom.start[skip + 1]
    z = geom.table_z
    return not (hand_collides(geom.points[:a], R, c, z) or hand_collides(geom.points[b:], R, c, z))


def object_free(objects: SixdofSet, geom: Geometry, o: int, Ro: np.ndarray, po: np.ndarray, contact: float,
                skip: int = -1) -> bool:
    """Object ``o`` at pose ``(Ro, po)`` is clear of the table and of every present object but slot ``skip``.

    Clear: none of its samples moved ``contact`` inward lies below the table or inside another object, and no
    other object's sample moved likewise lies inside it (module doc).

    >>> from hsa_full.sixdof.objects import boxes
    >>> objs = boxes([[0.04, 0.04, 0.04]] * 2)
    >>> g = geometry(objs, [0], [np.eye(3)], [[0.0, 0.0, 0.02]])
    >>> object_free(objs, g, 1, np.eye(3), np.array([0.0, 0.0, 0.06]), 5e-4)     # resting on top: touching
    True
    >>> object_free(objs, g, 1, np.eye(3), np.array([0.0, 0.039, 0.02]), 5e-4)   # 1 mm overlap
    False
    """
    Ro, po = np.ascontiguousarray(Ro, np.float64), np.ascontiguousarray(po, np.float64)
    p, n = object_cloud(objects, o)
    P, N = p @ Ro.T + po, n @ Ro.T
    if lowest(P, N, contact) < geom.table_z:
        return False
    ro = _radius(objects, o)
    ko = int(objects.kind[o])
    for s in np.flatnonzero(geom.present):
        if s == skip:
            continue
        q = int(geom.obj[s])
        if np.linalg.norm(geom.pos[s] - po) > ro + _radius(objects, q):
            continue
        Rs, ps = geom.rot[s], geom.pos[s]
        if penetrates(P, N, contact, int(objects.kind[q]), objects.dims[q], objects.bbox[q], objects.prof_r[q],
                      objects.shape[q], Rs, ps, GROW):
            return False
        a, b = geom.start[s], geom.start[s + 1]
        if penetrates(geom.points[a:b], geom.normals[a:b], contact, ko, objects.dims[o], objects.bbox[o],
                      objects.prof_r[o], objects.shape[o], Ro, po, GROW):
            return False
    return True


# ------------------------------------------------------------------------------- rewards
def reward(good, half, rewards: str = "sparse") -> float:
    """Sparse: 1 iff every good condition holds.  Shaped: 0 if a half version fails, else ``(good met + 1) / 4``.

    >>> reward((True, True, True), (True, True, True)), reward((True, False, True), (True, True, True))
    (1.0, 0.0)
    >>> [reward(g, (True,) * 3, "shaped") for g in ((1, 1, 1), (1, 0, 1), (0, 0, 1), (0, 0, 0))]
    [1.0, 0.75, 0.5, 0.25]
    >>> reward((True, True, True), (True, False, True), "shaped")
    0.0
    """
    if rewards not in REWARDS:
        raise ValueError(f"rewards must be one of {', '.join(REWARDS)}; got {rewards!r}")
    if rewards == "sparse":
        return 1.0 if all(good) else 0.0
    if not all(half):
        return 0.0
    return (sum(bool(g) for g in good) + 1) / 4.0


# ------------------------------------------------------------------------------- grasp
class Grip(NamedTuple):
    """The held object: its slot, its index in the set, and its pose in the hand frame."""
    slot: int
    obj: int
    rot: np.ndarray   # (3, 3) object -> hand
    pos: np.ndarray   # (3,) object origin in the hand frame


class GraspOutcome(NamedTuple):
    """A grasp test: the slot held (-1: none), the reward, the grip, and the conditions
    ``(approach, antipodal, collision)`` in their good and half versions."""
    slot: int
    reward: float
    grip: Grip | None
    good: tuple
    half: tuple
    target: int
    """The object the conditions were tested on (-1: none)."""


def grasp_target(objects: SixdofSet, geom: Geometry, R: np.ndarray, c: np.ndarray, rule: str = "one") -> int:
    """The slot a grasp at ``(R, c)`` acts on, or -1: ``"one"``: the only graspable object with a sample in the
    closing region; ``"nearest"``: the graspable object whose origin is nearest ``c``.

    >>> from hsa_full.core.rotations import rz
    >>> from hsa_full.sixdof.objects import boxes
    >>> objs = boxes([[0.02, 0.02, 0.04]] * 2)                     # two blocks, 3 cm apart, both in the hand
    >>> g = geometry(objs, [0, 1], [np.eye(3)] * 2, [[0.0, -0.012, 0.02], [0.0, 0.018, 0.02]])
    >>> c = np.array([0.0, 0.0, 0.04])
    >>> grasp_target(objs, g, rz(0.0), c, "one"), grasp_target(objs, g, rz(0.0), c, "nearest")
    (-1, 0)
    """
    if rule not in TARGETS:
        raise ValueError(f"target must be one of {', '.join(TARGETS)}; got {rule!r}")
    R, c = np.ascontiguousarray(R, np.float64), np.ascontiguousarray(c, np.float64)
    slots = [int(s) for s in np.flatnonzero(geom.present) if int(objects.kind[geom.obj[s]]) in GRASPABLE]
    if rule == "nearest":
        if not slots:
            return -1
        d = [float(np.sum((geom.pos[s] - c) ** 2)) for s in slots]
        return slots[int(np.argmin(d))]
    reach = float(np.linalg.norm([0.005, 0.0425, 0.0375]))
    hits = []
    for s in slots:
        if np.linalg.norm(geom.pos[s] - c) > reach + _radius(objects, int(geom.obj[s])):
            continue
        if count_in_closing(geom.points[geom.start[s]:geom.start[s + 1]], R, c) > 0:
            hits.append(s)
            if len(hits) > 1:
                return -1
    return hits[0] if hits else -1


def grasp_test(objects: SixdofSet, geom: Geometry, R: np.ndarray, c: np.ndarray,
               tol: Tolerances = Tolerances()) -> GraspOutcome:
    """The grasp test at hand pose ``(R, c)`` (module doc); the object is held iff the reward is positive."""
    R, c = np.ascontiguousarray(R, np.float64), np.ascontiguousarray(c, np.float64)
    free = hand_free(geom, R, c)
    back = free or hand_free(geom, R, c + tol.backoff * R[:, 2])
    k = grasp_target(objects, geom, R, c, tol.target)
    if k < 0:
        return GraspOutcome(-1, 0.0, None, (False, False, free), (False, False, back), -1)
    o = int(geom.obj[k])
    kind = int(objects.kind[o])
    Ro, po = geom.rot[k], geom.pos[k]
    pts, nrm = geom.points[geom.start[k]:geom.start[k + 1]], geom.normals[geom.start[k]:geom.start[k + 1]]
    anti = antipodal(pts, nrm, R, c, tol.grasp_cone(kind), tol.contact_width, tol.max_antipodal_dist)
    anti_half = anti or antipodal(pts, nrm, R, c, tol.grasp_cone(kind, True), tol.contact_width,
                                  tol.max_antipodal_dist)
    if kind == BLOCK:
        down = R[2, 2]                                  # cos(approach, world down): approach = -R[:, 2]
        ap, ap_half = down >= math.cos(math.radians(tol.approach_block)), \
            down >= math.cos(math.radians(tol.approach_block_half))
    else:
        up = float(R[:, 2] @ Ro[:, 2])                  # cos(-approach, object z)
        ap, ap_half = up >= math.cos(math.radians(tol.approach_object)), \
            up >= math.cos(math.radians(tol.approach_object_half))
    good, half = (bool(ap), bool(anti), bool(free)), (bool(ap_half), bool(anti_half), bool(back))
    if tol.rewards == "sparse":
        r = reward(good[1:], half[1:], "sparse")
    else:
        r = reward(good, half, "shaped")
    if r <= 0.0:
        return GraspOutcome(-1, r, None, good, half, k)
    return GraspOutcome(k, r, Grip(k, o, R.T @ Ro, R.T @ (po - c)), good, half, k)


# ------------------------------------------------------------------------------- place
class PlaceOutcome(NamedTuple):
    """A place test: the support slot (-1 the table, -2 none), the reward, the object's pose at the place, the
    conditions ``(orientation, position, collision)`` in their good and half versions, and the height measured
    (block / bottle: bottom above the support's top along the vertical through the origin; mug: lowest sample
    above the table; nan without a support)."""
    support: int
    reward: float
    rot: np.ndarray
    pos: np.ndarray
    good: tuple
    half: tuple
    height: float


def held_pose(grip: Grip, R: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The held object's world pose with the hand at ``(R, c)``: ``(R R_h, c + R p_h)``.

    >>> g = Grip(0, 0, np.eye(3), np.array([0.0, 0.0, -0.02]))
    >>> held_pose(g, np.eye(3), np.array([0.1, 0.0, 0.1]))[1].tolist()
    [0.1, 0.0, 0.08]
    """
    R = np.asarray(R, np.float64)
    return R @ grip.rot, np.asarray(c, np.float64) + R @ grip.pos


def support_under(objects: SixdofSet, geom: Geometry, kind: int, x: float, y: float, below: float,
                  skip: int = -1) -> tuple[int, float]:
    """The present object of ``kind`` (not slot ``skip``) that the vertical through ``(x, y)`` meets highest
    under z = ``below``, and its top along that line: ``(slot, z)``, or ``(-1, nan)``.

    >>> from hsa_full.sixdof.objects import boxes
    >>> g = geometry(boxes([[0.04, 0.04, 0.03]]), [0], [np.eye(3)], [[0.0, 0.0, 0.015]])
    >>> s, z = support_under(boxes([[0.04, 0.04, 0.03]]), g, BLOCK, 0.019, 0.0, 1.0)
    >>> s, round(z, 9), support_under(boxes([[0.04, 0.04, 0.03]]), g, BLOCK, 0.021, 0.0, 1.0)[0]
    (0, 0.03, -1)
    """
    best, top = -1, -np.inf
    for s in np.flatnonzero(geom.present):
        q = int(geom.obj[s])
        if s == skip or int(objects.kind[q]) != kind:
            continue
        r = _radius(objects, q)
        ps = geom.pos[s]
        if (x - ps[0]) ** 2 + (y - ps[1]) ** 2 > r * r or ps[2] - r >= below:
            continue
        lo, hi = line_span(kind, objects.dims[q], objects.bbox[q], objects.prof_r[q], objects.shape[q], geom.rot[s],
                           ps, x, y, ps[2] - r, min(ps[2] + r, below), LINE_STEP)
        if not math.isnan(hi) and hi > top:
            best, top = int(s), hi
    return (best, float(top)) if best >= 0 else (-1, math.nan)


def place_test(objects: SixdofSet, geom: Geometry, grip: Grip, R: np.ndarray, c: np.ndarray,
               tol: Tolerances = Tolerances()) -> PlaceOutcome:
    """The place test of the held object at hand pose ``(R, c)`` (module doc); the held slot is ignored in ``geom``.

    >>> from hsa_full.sixdof.objects import boxes
    >>> objs = boxes([[0.04, 0.04, 0.04]] * 2)
    >>> g = geometry(objs, [0, 1], [np.eye(3)] * 2, [[0.0, 0.0, 0.02], [0.2, 0.0, 0.02]])
    >>> grip = Grip(1, 1, np.eye(3), np.array([0.0, 0.0, -0.02]))       # held by its top face
    >>> out = place_test(objs, g, grip, np.eye(3), np.array([0.005, 0.0, 0.09]))   # 1 cm above block 0
    >>> out.support, out.reward, round(out.height, 9)
    (0, 1.0, 0.01)
    >>> place_test(objs, g, grip, np.eye(3), np.array([0.005, 0.0, 0.096])).reward    # 1.6 cm above
    0.0
    """
    R, c = np.ascontiguousarray(R, np.float64), np.ascontiguousarray(c, np.float64)
    o, skip = int(grip.obj), int(grip.slot)
    kind = int(objects.kind[o])
    if kind not in GRASPABLE:
        raise ValueError(f"a {KIND_NAMES.get(kind, kind)} cannot be held")
    Ro, po = held_pose(grip, R, c)
    Ro, po = np.ascontiguousarray(Ro), np.ascontiguousarray(po)
    up = Ro[2]                                             # world z in object coordinates: Ro^T e_z
    height = math.nan
    if kind == MUG:
        cos_up = up[2]
        ori = (cos_up >= math.cos(math.radians(tol.mug_upright)),
               cos_up >= math.cos(math.radians(tol.mug_upright_half)))
        p, n = object_cloud(objects, o)
        height = float((p @ Ro.T + po)[:, 2].min()) - geom.table_z
        position = (tol.mug_bottom[0] <= height <= tol.mug_bottom[1],
                    tol.mug_bottom_half[0] <= height <= tol.mug_bottom_half[1])
        support = -1
        raised = po + tol.raise_mug * Ro[:, 2]
    else:
        cos_up = float(np.abs(up).max()) if kind == BLOCK else up[2]
        good_deg, half_deg = ((tol.block_axis, tol.block_axis_half) if kind == BLOCK
                              else (tol.bottle_upright, tol.bottle_upright_half))
        ori = (cos_up >= math.cos(math.radians(good_deg)), cos_up >= math.cos(math.radians(half_deg)))
        support, top = support_under(objects, geom, SUPPORT[kind], po[0], po[1], po[2], skip)
        if support >= 0:
            r = _radius(objects, o)
            bottom, _ = line_span(kind, objects.dims[o], objects.bbox[o], objects.prof_r[o], objects.shape[o], Ro, po,
                                  po[0], po[1], po[2] - r, po[2], LINE_STEP)
            height = bottom - top
            lim, lim_half = ((tol.block_height, tol.block_height_half) if kind == BLOCK
                             else (tol.bottle_height, tol.bottle_height_half))
            position = (height <= lim, height <= lim_half)
        else:
            support = -2
            position = (False, False)
        raised = po + np.array([0.0, 0.0, tol.raise_object])
    h_free = hand_free(geom, R, c, skip)
    h_back = h_free or hand_free(geom, R, c + tol.backoff * R[:, 2], skip)
    o_free = object_free(objects, geom, o, Ro, po, tol.contact, skip)
    o_up = o_free or object_free(objects, geom, o, Ro, raised, tol.contact, skip)
    good = (bool(ori[0]), bool(position[0]), bool(h_free and o_free))
    half = (bool(ori[1]), bool(position[1]), bool(h_back and o_up))
    return PlaceOutcome(support, reward(good, half, tol.rewards), Ro, po, good, half, float(height))
