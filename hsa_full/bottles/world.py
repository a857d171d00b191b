"""Bottles on coasters, many scenes at once: the batched sense-move-effect MDP with HSA constraints.

:class:`BottlesBatch` has the interface of :class:`hsa_full.upright.world.Batch` (the agents and the
trainer drive either), over the slot arrays of :mod:`hsa_full.bottles.scene` plus:

=============== ===================== ===============================================================
array           dtype, shape          meaning
=============== ===================== ===============================================================
``held``        int64 (B,)            slot of the bottle in hand, -1 when empty (the e.e. status)
``grip_rot``    float64 (B, 3, 3)     held bottle's rotation in the hand frame
``grip_pos``    float64 (B, 3)        held bottle's origin in the hand frame
``t``           int64 (B,)            overt stages done; ``t == tmax`` is terminal
``level``       int64 (B,)            current decision, 0-based: position levels, then orientation
``focus``       float64 (B, 3)        centre of the current crop
``images``      float32 (B, 3, P, P)  0: current sense image; 1: hand-contents image (zeros when
                                      empty); 2: the time plane ``(tmax - t) / tmax``
``grasped``     int64 (B,)            the authors' ``nGraspedObjects`` of the episode so far
``placed_count`` int64 (B,)           the authors' ``nPlacedObjects`` (+1 a place, -1 a grasp of a placed bottle)
=============== ===================== ===============================================================

Grasp networks see channels ``(0, 2)`` (image and time), place networks ``(0, 1)`` (image and
hand contents): :attr:`BottlesBatch.channels`, the authors' inputs.

A decision at a position level moves the focus to the chosen cell; at the orientation level a
grasp stage takes angle ``k`` about the vertical approach axis, a place stage hand rotation ``k`` of
:data:`PLACE_ROTATIONS`, and move-effect runs at the focus (docs/bottles.md):

* **Grasp** succeeds iff the hand collides with no cloud point and not with the table, exactly one
  bottle has points in the closing region, and its points pass the antipodal test.  The hand image
  is the cloud's height map in the hand crop at the grasp pose; the bottle is recentred in the hand
  (the authors' snap, :func:`centre_in_hand`) and leaves the scene.  Reward -1 if it stood on a coaster
  (freed), else 0 if the hand centre is less than ``min_grasp_height`` from its bottom along its axis (still held),
  else +1.  A failed grasp gives 0 and changes nothing.
* **Place** releases the bottle at hand pose ``(R_k, focus)``.  It succeeds iff the bottle is
  upright within ``place_angle_deg``, its origin lies ``place_margin`` inside an unoccupied
  coaster's rim and its bottom within ``place_height_tol`` of that coaster's top: +1, the bottle
  stays (dropped onto the coaster exactly upright when ``settle``).  Otherwise 0 and the bottle is
  deleted.  The hand is empty after a place either way.

>>> import numpy as np
>>> from hsa_full.bottles.config import BottlesConfig
>>> w = BottlesBatch(3, world=BottlesConfig(set_size=8))
>>> w.reset(np.random.default_rng(0))
>>> w.images.shape, w.channels, [w.n_actions(lv) for lv in range(4)]
((3, 3, 48, 48), ((0, 2), (0, 1)), [(216, 216), (216, 216), (216, 216), (60, 3)])
"""
from __future__ import annotations

import math

import numpy as np

from ..core.batch import BatchBase
from ..core.levels import HSALevels, level_preset
from ..core.rotations import rz
from ..objects import hand
from ..objects.clouds import build_cloud
from .config import BottlesConfig
from .scene import cloud_heightmaps, empty_scenes, object_sets, pools, sample_scene

PLACE_ROTATIONS = np.array([
    [[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]],     # Ry(-90 deg): approach +x, hand x = world +z
    np.eye(3),                                                 # top-down
    [[0.0, 0.0, -1.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0]],    # Rx(180 deg) Ry(-90 deg): approach +x, hand x = -z
])
"""The authors' three place hand rotations (columns: hand x, y, z = -approach)."""


GRASP_TALLY = ("attempts", "held", "collision", "not_one_bottle", "antipodal_failed", "too_low", "from_coaster")
"""What :attr:`BottlesBatch.tally` counts of the grasp tests: ``held`` every grasp that took a bottle, of which
``too_low`` (reward 0) and ``from_coaster`` (-1); the failed ones by the first test that failed (docs/bottles.md)."""
PLACE_TALLY = ("attempts", "placed", "tilted", "off_coaster", "height_failed")
"""What it counts of the place tests: a failed place by the first test that failed (axis beyond the place angle;
origin inside no free coaster's rim; bottom too far from the top of each coaster whose rim holds the origin)."""
PLACE_SPLIT_TALLY = ("second_attempts", "second_placed", "lying_attempts", "lying_placed")
"""Also counted under ``"place"``, each with how many succeeded: the places tried while another bottle already stood
on a coaster (a second place must find the free coaster), and the places of bottles that were grasped lying (they
need a side rotation; an upright one the top-down rotation): docs/bottles.md."""


class BottlesBatch(BatchBase):
    """``B`` scenes of bottles on coasters under HSA constraints, stepped together (module doc)."""

    channels = ((0, 2), (0, 1))
    """Image channels of the grasp (hand empty) and place (holding) networks' inputs."""

    def __init__(self, n_scenes: int, levels: HSALevels | str = "bottles", world: BottlesConfig | None = None):
        if not isinstance(n_scenes, (int, np.integer)) or n_scenes < 1:
            raise ValueError(f"number of scenes must be >= 1, got {n_scenes!r}")
        self.levels = level_preset(levels) if isinstance(levels, str) else levels
        if len(self.levels.orientations) != 1 or not self.levels.orientations[0].place:
            raise ValueError("bottles on coasters needs position levels and one orientation level with place "
                             "rotations (presets bottles, bottles404)")
        if self.levels.orientations[0].place != len(PLACE_ROTATIONS):
            raise ValueError(f"bottles place with {len(PLACE_ROTATIONS)} hand rotations, "
                             f"got {self.levels.orientations[0].place}")
        if self.levels.variant != "standard":
            raise ValueError("bottles on coasters runs standard HSA only")
        self.world = BottlesConfig() if world is None else world
        if not isinstance(self.world, BottlesConfig):
            raise ValueError(f"world must be a BottlesConfig, got {type(self.world).__name__}")
        self.objects = object_sets(self.world)
        self._pool = pools(self.world, self.objects)
        B, N, P = int(n_scenes), self.world.n_objects, self.levels.image_px
        self.scenes = empty_scenes(B, self.world)
        self._hand_state(B)
        self.images = np.zeros((B, 3, P, P), np.float32)
        self.rewards = np.zeros(B)
        self.grasped = np.zeros(B, np.int64)
        self.placed_count = np.zeros(B, np.int64)
        o = self.objects
        big = np.sort(np.diff(o.start))[::-1]
        self._max_points = int(big[:N].sum())
        self.cloud = np.zeros((B, self._max_points, 3))
        self.cloud_normals = np.zeros((B, self._max_points, 3))
        self.cloud_start = np.zeros((B, N + 1), np.int64)
        self.cloud_count = np.zeros(B, np.int64)
        self.angles = self.levels.orientations[0].angles()
        self.crops = np.array([lv.z for lv in self.levels.levels] + [self.levels.orientations[0].z], np.float64)
        self._cos_place = math.cos(math.radians(self.world.place_angle_deg))
        self._cone = math.radians(self.world.grasp_cone_deg)
        self.tally = {"grasp": dict.fromkeys(GRASP_TALLY, 0),
                      "place": dict.fromkeys(PLACE_TALLY + PLACE_SPLIT_TALLY, 0)}
        """Counts over every grasp and place since the world was made (:data:`GRASP_TALLY`, :data:`PLACE_TALLY`)."""

    # ------------------------------------------------------------------ views
    def placed(self) -> np.ndarray:
        """Bottles placed per scene (the authors' ``nPlacedObjects``)."""
        return self.placed_count.copy()

    # ------------------------------------------------------------------ episodes
    def reset(self, rng: np.random.Generator, rows=None) -> None:
        """New seeded scenes for ``rows`` (default all, drawn in row order) and their first images."""
        for b in self._reset_rows(rng, rows):
            sample_scene(rng, self.world, self.objects, self._pool, self.scenes, int(b))
            self.held[b] = -1
            self.t[b] = 0
            self.level[b] = 0
            self.focus[b] = self.centre
            self.images[b, 1] = 0.0
            self.grasped[b] = 0
            self.placed_count[b] = 0
            self._cloud(int(b))
        self.observe()

    def arrange(self, b: int, slots, held: int = -1) -> None:
        """Build scene ``b`` by hand: ``slots`` = one ``(object index, rotation (3, 3), position (3,))`` per slot
        (``None`` leaves a slot empty), in slot order; starts a new episode there and renders it.

        >>> import numpy as np
        >>> w = BottlesBatch(1, world=BottlesConfig(set_size=4))
        >>> w.arrange(0, [(0, np.eye(3), [0, 0, 0.2]), (1, np.eye(3), [0.1, 0, 0.2]), (4, np.eye(3), [0, 0.1, 0.01]),
        ...               (5, np.eye(3), [-0.1, 0, 0.01])])
        >>> int(w.cloud_count[0]) == int(np.diff(w.objects.start)[[0, 1, 4, 5]].sum())
        True
        """
        s = self.scenes
        if len(slots) != self.world.n_objects:
            raise ValueError(f"a scene has {self.world.n_objects} slots, got {len(slots)}")
        for k, item in enumerate(slots):
            s["present"][b, k] = item is not None
            s["link"][b, k] = -1
            if item is None:
                continue
            o, R, p = item
            s["obj"][b, k], s["rot"][b, k], s["pos"][b, k] = int(o), np.asarray(R, np.float64), np.asarray(p, np.float64)
        self.held[b], self.t[b], self.level[b] = held, 0, 0
        self.focus[b] = self.centre
        self.images[b, 1] = 0.0
        self.grasped[b] = self.placed_count[b] = 0
        self._cloud(b)
        self.observe()

    def _cloud(self, b: int) -> None:
        s, o = self.scenes, self.objects
        self.cloud_count[b] = build_cloud(o.points, o.normals, o.start, s["obj"][b], s["present"][b], s["rot"][b],
                                          s["pos"][b], self.cloud[b], self.cloud_normals[b], self.cloud_start[b])

    def advance(self, actions) -> np.ndarray:
        """Apply one decision per scene without rendering; returns the rewards ``(B,)`` (a view)."""
        a = self._actions(actions)
        self.rewards[:] = 0.0
        L = self.levels.L
        for b in np.flatnonzero(self.t < self.world.tmax):
            lv = int(self.level[b])
            if lv < L:
                off = self.levels.offsets(lv)
                self.focus[b] += off[a[b] % off.shape[0]]
                self.level[b] = lv + 1
                continue
            if self.held[b] >= 0:
                self.rewards[b] = self.place(int(b), int(a[b] % len(PLACE_ROTATIONS)), self.focus[b])
            else:
                self.rewards[b] = self.grasp(int(b), float(self.angles[a[b] % self.angles.size]), self.focus[b])
            self.t[b] += 1
            self.level[b] = 0
            self.focus[b] = self.centre
        return self.rewards

    def observe(self) -> None:
        """Render each scene's current sense image into ``images[:, 0]`` and its time plane into ``images[:, 2]``."""
        B = self.n_scenes
        self.render(np.arange(B), self.focus, self.crops[self.level], out=self.images[:, 0])
        self.images[:, 2] = ((self.world.tmax - np.minimum(self.t, self.world.tmax)) / self.world.tmax)[:, None, None]

    def step(self, actions) -> np.ndarray:
        """:meth:`advance` then :meth:`observe`."""
        self.advance(actions)
        self.observe()
        return self.rewards

    def render(self, scene_of, centres, sizes, out: np.ndarray | None = None, yaws=None) -> np.ndarray:
        """Height maps ``(K, P, P)`` of crops ``k`` of scenes ``scene_of[k]`` at ``centres[k]`` (turned by ``yaws``)."""
        scene_of, centres = self._crops(scene_of, centres)
        K, P = centres.shape[0], self.levels.image_px
        sizes = np.ascontiguousarray(np.broadcast_to(np.asarray(sizes, np.float64).reshape(-1, 3), (K, 3)))
        yaws = np.zeros(K) if yaws is None else np.ascontiguousarray(np.broadcast_to(yaws, (K,)), np.float64)
        dst = np.empty((K, P, P), np.float32) if (out is None or not out.flags.c_contiguous) else out
        cloud_heightmaps(self.cloud, self.cloud_count, scene_of, centres, yaws, sizes, self.world.image_table_z, dst)
        if out is not None and dst is not out:
            out[...] = dst
            return out
        return dst

    # ------------------------------------------------------------------ move-effect
    def _points(self, b: int, k: int) -> tuple[np.ndarray, np.ndarray]:
        s = self.cloud_start[b]
        return self.cloud[b, s[k]:s[k + 1]], self.cloud_normals[b, s[k]:s[k + 1]]

    def grasp_check(self, b: int, R: np.ndarray, c: np.ndarray) -> int:
        """Slot of the bottle a grasp at hand pose ``(R, c)`` would hold in scene ``b``, or -1 (no change)."""
        return self._grasp_test(b, R, c)[0]

    def _grasp_test(self, b: int, R: np.ndarray, c: np.ndarray) -> tuple[int, str]:
        """``(slot or -1, the first test that failed or "held")`` of :meth:`grasp_check`."""
        cfg, s = self.world, self.scenes
        if hand.hand_collides(self.cloud[b, :self.cloud_count[b]], R, c, cfg.table_z):
            return -1, "collision"
        inside = [k for k in range(cfg.n_bottles)
                  if s["present"][b, k] and hand.count_in_closing(self._points(b, k)[0], R, c) > 0]
        if len(inside) != 1:
            return -1, "not_one_bottle"
        pts, nrm = self._points(b, inside[0])
        if not hand.antipodal(pts, nrm, R, c, self._cone, hand.CONTACT_WIDTH, hand.MAX_ANTIPODAL_DIST):
            return -1, "antipodal_failed"
        return inside[0], "held"

    def too_low(self, b: int, k: int, c: np.ndarray) -> bool:
        """Whether the hand centre ``c`` lies within ``min_grasp_height`` of bottle ``k``'s bottom, along its axis."""
        s = self.scenes
        z = (s["rot"][b, k].T @ (c - s["pos"][b, k]))[2]
        return bool(z - self.objects.bbox[s["obj"][b, k], 2, 0] < self.world.min_grasp_height)

    def grasp(self, b: int, theta: float, c) -> float:
        """Move-effect of a grasp stage in scene ``b`` at hand yaw ``theta`` and centre ``c``; returns the reward."""
        s = self.scenes
        R, c = rz(theta), np.array(c, np.float64)
        k, why = self._grasp_test(b, R, c)
        n = self.tally["grasp"]
        n["attempts"] += 1
        n[why] += 1
        if k < 0:
            return 0.0
        self.grasped[b] += 1
        self.render([b], c[None], self.levels.hand_crop, out=self.images[b, 1][None], yaws=np.array([theta]))
        Ro, po = s["rot"][b, k], s["pos"][b, k]
        low = self.too_low(b, k, c)
        self.grip_rot[b], self.grip_pos[b] = centre_in_hand(R.T @ Ro, R.T @ (po - c), Ro[2, 2] > self._cos_place)
        self.held[b] = k
        s["present"][b, k] = False
        reward = 0.0 if low else 1.0
        n["too_low"] += int(low)
        j = s["link"][b, k]
        n["from_coaster"] += int(j >= 0)
        if j >= 0:
            s["link"][b, j] = s["link"][b, k] = -1
            self.placed_count[b] -= 1
            reward = -1.0
        self._cloud(b)
        return reward

    def place_check(self, b: int, Rp: np.ndarray, c: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
        """Coaster slot that accepts the held bottle released at hand pose ``(Rp, c)`` (or -1), and its pose there."""
        return self._place_test(b, Rp, c)[:3]

    def free_coasters(self, b: int) -> list[tuple[int, float, float]]:
        """``(slot, rim, top)`` of each coaster of scene ``b`` that is present and holds no bottle: the radius a
        released bottle's centre must fall within (the coaster's less ``place_margin``) and the height of its top."""
        cfg, s, o = self.world, self.scenes, self.objects
        out = []
        for j in range(cfg.n_bottles, cfg.n_bottles + cfg.n_coasters):
            if s["present"][b, j] and s["link"][b, j] < 0:
                cj = s["obj"][b, j]
                out.append((j, float(o.dims[cj, 0] - cfg.place_margin), float(s["pos"][b, j, 2] + o.bbox[cj, 2, 1])))
        return out

    def _place_test(self, b: int, Rp: np.ndarray, c: np.ndarray) -> tuple[int, np.ndarray, np.ndarray, str]:
        """:meth:`place_check` and the first test that failed (or ``"placed"``), as :data:`PLACE_TALLY` names them."""
        cfg, s, o = self.world, self.scenes, self.objects
        k = int(self.held[b])
        R = Rp @ self.grip_rot[b]
        p = c + Rp @ self.grip_pos[b]
        if k < 0 or R[2, 2] < self._cos_place:
            return -1, R, p, "tilted"
        bottom = p[2] + o.bbox[s["obj"][b, k], 2, 0]
        why = "off_coaster"
        for j, rim, top in self.free_coasters(b):
            d2 = (p[0] - s["pos"][b, j, 0]) ** 2 + (p[1] - s["pos"][b, j, 1]) ** 2
            if rim > 0 and d2 < rim * rim:
                if abs(bottom - top) > cfg.place_height_tol:
                    why = "height_failed"
                    continue
                if cfg.settle:
                    R = rz(math.atan2(R[1, 0], R[0, 0]))
                    p = np.array([p[0], p[1], top - o.bbox[s["obj"][b, k], 2, 0]])
                return j, R, p, "placed"
        return -1, R, p, why

    def place(self, b: int, rotation: int, c) -> float:
        """Move-effect of a place stage in scene ``b`` with hand rotation ``PLACE_ROTATIONS[rotation]`` at ``c``."""
        s = self.scenes
        k = int(self.held[b])
        j, R, p, why = self._place_test(b, PLACE_ROTATIONS[rotation], np.asarray(c, np.float64))
        n = self.tally["place"]
        n["attempts"] += 1
        n[why] += 1
        for split, yes in (("second", self.placed_count[b] > 0),
                           ("lying", k >= 0 and not self.grip_rot[b, 2, 2] > self._cos_place)):
            n[f"{split}_attempts"] += int(yes)
            n[f"{split}_placed"] += int(yes and j >= 0)
        self.held[b] = -1
        self.images[b, 1] = 0.0
        if j < 0:
            return 0.0   # the bottle is deleted (never returns to the scene)
        s["rot"][b, k], s["pos"][b, k] = R, p
        s["present"][b, k] = True
        s["link"][b, k], s["link"][b, j] = j, k
        self.placed_count[b] += 1
        self._cloud(b)
        return 1.0


def centre_in_hand(rot_h: np.ndarray, pos_h: np.ndarray, upright: bool) -> tuple[np.ndarray, np.ndarray]:
    """The authors' bottle movement as the fingers close, in the hand frame: ``(rotation, origin)``.

    An upright bottle slides along the closing direction to the hand's centre plane (hand y = 0).
    Any other bottle slides along hand y until its axis crosses hand x = y = 0, then turns about the
    hand's z axis until its axis lies in the hand's x-z plane, pointing to +x if it did before.

    >>> import numpy as np
    >>> R, p = centre_in_hand(np.eye(3), np.array([0.0, 0.01, 0.02]), True)
    >>> p.tolist()
    [0.0, 0.0, 0.02]
    """
    R, p = rot_h.copy(), pos_h.copy()
    if upright:
        p[1] = 0.0
        return R, p
    a = R[:, 2]
    if abs(a[0]) > 1e-12:
        p[1] -= p[1] + (-p[0] / a[0]) * a[1]
    else:
        p[1] = 0.0
    target = 0.0 if a[0] >= 0 else math.pi
    phi = target - math.atan2(a[1], a[0])
    T = rz(phi)
    return T @ R, T @ p
