"""6-DoF pick-place, many scenes at once: the batched sense-move-effect MDP with 6 HSA levels.

:class:`SixdofBatch` has the interface of :class:`hsa_full.upright.world.Batch` and
:class:`hsa_full.bottles.world.BottlesBatch` (the agents and the trainer drive any of them), over the slot
arrays of :mod:`hsa_full.sixdof.scene` plus (``B`` scenes, ``P = 60``):

================ ===================== ==============================================================
array            dtype, shape          meaning
================ ===================== ==============================================================
``held``         int64 (B,)            slot of the object in hand, -1 when empty (the e.e. status)
``grip_rot``     float64 (B, 3, 3)     held object's rotation in the hand frame (:class:`~.success.Grip`)
``grip_pos``     float64 (B, 3)        held object's origin in the hand frame
``t``            int64 (B,)            overt stages done; ``t == tmax`` is terminal
``level``        int64 (B,)            current decision, 0-based: 3 position levels, then 3 orientation
``focus``        float64 (B, 3)        crop centre (position levels) / e.e. position (orientation levels)
``hand_rot``     float64 (B, 3, 3)     current hand rotation (columns x, y = closing, z = -approach)
``images``       float32 (B, 6, P, P)  0-2: the current sense image (3 channels); 3-5: the hand-contents
                                       image (3 channels, zeros when empty)
``grasped``      int64 (B,)            successful grasps of the episode
``placed_count`` int64 (B,)            successful places of the episode
``last_rot``     float64 (B, 3, 3)     hand pose of the last move-effect (rotation ...
``last_pos``     float64 (B, 3)        ... and centre), for pictures and tests
================ ===================== ==============================================================

Grasp networks see channels ``(0, 1, 2)``, place networks ``(0, ..., 5)`` (:attr:`SixdofBatch.channels`):
the paper's 3-channel images, and the place networks' hand contents beside them.

**A stage** (docs/sixdof.md, "The world"): it starts with the focus at ``levels.centre`` and the hand
approaching straight down (``hand_rot = I``).  A position level moves the focus to the chosen cell (image:
the crop ``z_l`` of the scene's two-view cloud at the focus in the current hand frame, i.e. looking along
the approach).  Orientation level ``j`` turns the hand about its own axis (``approach``: hand z,
``binormal``: hand y) by the chosen angle: ``hand_rot <- hand_rot @ Rz(a)`` or ``@ Ry(a)`` (image: the
crop at the e.e. position in the current hand frame).  After the last level the move-effect runs at
``(hand_rot, focus)``:

* **grasp** (hand empty): :func:`hsa_full.sixdof.success.grasp_test` on the scene's complete samples;
  held iff its reward is positive; the object then follows the hand rigidly (``grip_rot``, ``grip_pos``),
  leaves the scene, and the scene is sensed again without it; the hand-contents image is the crop
  ``levels.hand_crop`` of the held object's sensed points at the grasp pose (hand frame).  A failed grasp
  changes nothing: the next stage is another grasp (``SixdofConfig.retry``, default) or the episode ends.
* **place** (holding): :func:`hsa_full.sixdof.success.place_test` with the held object at
  :func:`~hsa_full.sixdof.success.held_pose`; on success (every good condition) the object stays there,
  else it is removed from the scene; the hand is empty either way.

The reward of a stage is the test's (sparse by default, ``Tolerances(rewards="shaped")`` for the authors'
shaped ones); 0 at every other decision.

>>> import numpy as np
>>> from hsa_full.sixdof.config import SixdofConfig
>>> w = SixdofBatch(2, world=SixdofConfig(set_size=12))
>>> w.reset(np.random.default_rng(0))
>>> w.images.shape, w.channels[0], [w.n_actions(lv)[0] for lv in range(6)]
((2, 6, 60, 60), (0, 1, 2), [216, 216, 216, 120, 60, 120])
"""
from __future__ import annotations

import numpy as np

from ..core.batch import BatchBase
from ..core.levels import HSALevels, level_preset
from ..core.rotations import ry, rz, transform
from .camera import crop_images, sense_scene
from .config import SixdofConfig
from .scene import empty_scenes, sample_scene, task_objects
from .success import Grip, Tolerances, grasp_test, held_pose, place_test, scene_geometry

_TURN = {"approach": rz, "binormal": ry}


GRASP_TALLY = ("attempts", "held", "no_target", "approach_failed", "antipodal_failed", "collision_failed")
"""What :attr:`SixdofBatch.tally` counts of the grasp tests (the last three: the good conditions, in order)."""
PLACE_TALLY = ("attempts", "placed", "orientation_failed", "position_failed", "collision_failed")
"""What it counts of the place tests."""


class SixdofBatch(BatchBase):
    """``B`` scenes of 6-DoF pick-place under HSA constraints, stepped together (module doc).

    ``levels``: a preset name (default ``"sixdof"``) or :class:`~hsa_full.core.levels.HSALevels` (standard HSA; every
    orientation level chooses angles in both stages); ``world``: a :class:`~hsa_full.sixdof.config.SixdofConfig`
    (task, objects, ``tmax``, ``rewards``); ``tol``: the success tests' :class:`~hsa_full.sixdof.success.Tolerances`
    (default: the defaults with the config's ``rewards``).  Whether a failed grasp leaves the episode running
    is the config's ``retry``.
    """

    channels = ((0, 1, 2), (0, 1, 2, 3, 4, 5))
    """Image channels of the grasp (hand empty) and place (holding) networks' inputs."""

    def __init__(self, n_scenes: int, levels: HSALevels | str = "sixdof", world: SixdofConfig | None = None,
                 tol: Tolerances | None = None):
        if isinstance(n_scenes, bool) or not isinstance(n_scenes, (int, np.integer)) or n_scenes < 1:
            raise ValueError(f"number of scenes must be an integer >= 1, got {n_scenes!r}")
        if not isinstance(levels, (str, HSALevels)):
            raise ValueError(f"levels must be a preset name or HSALevels, got {type(levels).__name__}")
        self.levels = level_preset(levels) if isinstance(levels, str) else levels
        if self.levels.variant != "standard":
            raise ValueError("6-DoF pick-place runs standard HSA only")
        if any(o.place for o in self.levels.orientations):
            raise ValueError("6-DoF pick-place turns the hand by angles in both stages: orientation levels need place=0 "
                             "(preset sixdof)")
        self.world = SixdofConfig() if world is None else world
        if not isinstance(self.world, SixdofConfig):
            raise ValueError(f"world must be a SixdofConfig, got {type(self.world).__name__}")
        self.tol = Tolerances(rewards=self.world.rewards) if tol is None else tol
        if not isinstance(self.tol, Tolerances):
            raise ValueError(f"tol must be a Tolerances, got {type(self.tol).__name__}")
        self.task = task_objects(self.world)
        self.objects = self.task.objects
        B, P = int(n_scenes), self.levels.image_px
        self.scenes = empty_scenes(B, self.world)
        self._hand_state(B)
        self.hand_rot = np.tile(np.eye(3), (B, 1, 1))
        self.last_rot = np.tile(np.eye(3), (B, 1, 1))
        self.last_pos = np.zeros((B, 3))
        self.images = np.zeros((B, 6, P, P), np.float32)
        self.rewards = np.zeros(B)
        self.grasped = np.zeros(B, np.int64)
        self.placed_count = np.zeros(B, np.int64)
        self.clouds: list = [None] * B
        self.tally = {"grasp": dict.fromkeys(GRASP_TALLY, 0), "place": dict.fromkeys(PLACE_TALLY, 0)}
        """Counts over every grasp and place test since the world was made: attempts, successes (``held``:
        the object was taken; ``placed``: every condition held) and each good condition that failed
        (``no_target``: no single graspable object in the closing region, so nothing else was tested)."""
        """Per scene, the two-view :class:`~hsa_full.sixdof.camera.Cloud` of what the scene holds now."""
        self._geom: list = [None] * B
        L = self.levels.L
        self.crops = np.array([lv.z for lv in self.levels.levels] + [o.z for o in self.levels.orientations], np.float64)
        self.angles = [o.angles() for o in self.levels.orientations]
        self.axes = [o.axis for o in self.levels.orientations]
        self._n = [self.levels.n_cells(i) for i in range(L)] + [a.size for a in self.angles]

    # ------------------------------------------------------------------ views
    def placed(self) -> np.ndarray:
        """Objects placed per scene in the episode so far."""
        return self.placed_count.copy()

    def geometry(self, b: int):
        """Scene ``b``'s complete world samples (:func:`~hsa_full.sixdof.success.scene_geometry`; cached)."""
        if self._geom[b] is None:
            self._geom[b] = scene_geometry(self.objects, self.scenes, b, self.world.table_z)
        return self._geom[b]

    def grip(self, b: int) -> Grip | None:
        """The held object of scene ``b`` as a :class:`~hsa_full.sixdof.success.Grip`, or ``None``."""
        k = int(self.held[b])
        if k < 0:
            return None
        return Grip(k, int(self.scenes["obj"][b, k]), self.grip_rot[b].copy(), self.grip_pos[b].copy())

    def held_pose(self, b: int, R=None, c=None) -> tuple[np.ndarray, np.ndarray]:
        """World pose of scene ``b``'s held object with the hand at ``(R, c)`` (default: the current hand pose).

        >>> import numpy as np
        >>> from hsa_full.sixdof.config import SixdofConfig
        >>> w = SixdofBatch(1, world=SixdofConfig(set_size=12)); w.held[0] = 0; w.grip_pos[0] = [0, 0, -0.02]
        >>> w.held_pose(0, np.eye(3), [0.0, 0.0, 0.1])[1].tolist()
        [0.0, 0.0, 0.08]
        """
        g = self.grip(b)
        if g is None:
            raise ValueError(f"scene {b} holds nothing")
        return held_pose(g, self.hand_rot[b] if R is None else R, self.focus[b] if c is None else c)

    def turn(self, j: int, a: int) -> np.ndarray:
        """The rotation (hand frame) of action ``a`` at orientation level ``j`` (0-based among the orientation levels).

        >>> w = SixdofBatch(1, world=SixdofConfig(set_size=12))
        >>> bool(np.allclose(w.turn(1, 0), ry(w.angles[1][0])))
        True
        """
        return _TURN[self.axes[j]](float(self.angles[j][a % self.angles[j].size]))

    # ------------------------------------------------------------------ episodes
    def _new_episode(self, b: int) -> None:
        self.held[b] = -1
        self.t[b] = 0
        self.level[b] = 0
        self.focus[b] = self.centre
        self.hand_rot[b] = np.eye(3)
        self.images[b, 3:] = 0.0
        self.grasped[b] = self.placed_count[b] = 0
        self._sense(b)

    def reset(self, rng: np.random.Generator, rows=None) -> None:
        """New seeded scenes for ``rows`` (default all, drawn in row order) and their first images."""
        for b in self._reset_rows(rng, rows):
            sample_scene(rng, self.world, self.task, self.scenes, int(b))
            self._new_episode(int(b))
        self.observe()

    def arrange(self, b: int, slots) -> None:
        """Build scene ``b`` by hand: one ``(object index, rotation (3, 3), position (3,))`` or ``None`` per slot;
        starts a new episode there and renders it.

        >>> import numpy as np
        >>> w = SixdofBatch(1, world=SixdofConfig(set_size=12))
        >>> w.arrange(0, [(0, np.eye(3), [0.0, 0.0, 0.05])] + [None] * 9)
        >>> int(w.scenes["present"][0].sum()), bool((w.clouds[0].slot == 0).any())
        (1, True)
        """
        s, S = self.scenes, self.world.n_slots
        if len(slots) != S:
            raise ValueError(f"a scene has {S} slots, got {len(slots)}")
        for k, item in enumerate(slots):
            s["present"][b, k] = item is not None
            s["rest"][b, k] = -1
            if item is not None:
                o, R, p = item
                if not 0 <= int(o) < len(self.objects):
                    raise ValueError(f"object index must lie in 0..{len(self.objects) - 1}, got {o}")
                s["obj"][b, k], s["rot"][b, k], s["pos"][b, k] = int(o), np.asarray(R, np.float64), np.asarray(p)
        self._new_episode(b)
        self.observe()

    def action_mask(self) -> np.ndarray | None:
        """With ``world.level1_on_points``, at level 1: ``(B, 216)`` the cells holding a sensed point of the kind the
        stage aims at (config doc); else None (every cell allowed)."""
        if not self.world.level1_on_points or int(self.level[0]) != 0:
            return None
        lv = self.levels.levels[0]
        n, d = lv.samples, np.asarray(lv.d, np.float64)
        cell = d / n
        mask = np.zeros((self.n_scenes, n ** 3), bool)
        z0 = self.world.table_z
        for b in range(self.n_scenes):
            p = self.clouds[b].points
            on_table = self.held[b] >= 0 and self.world.task == "mugs"
            p = p[np.abs(p[:, 2] - z0) <= 0.002] if on_table else p[p[:, 2] > z0 + 0.002]
            ijk = np.floor((p - self.focus[b] + d / 2) / cell).astype(np.int64)
            ijk = ijk[((ijk >= 0) & (ijk < n)).all(axis=1)]
            if ijk.shape[0] == 0:
                mask[b] = True
            elif self.held[b] < 0:     # a grasp: the cells holding the points
                mask[b, ijk[:, 0] * n * n + ijk[:, 1] * n + ijk[:, 2]] = True
            else:                      # a place: every height above them (the hand is above the support)
                cols = np.unique(ijk[:, 0] * n + ijk[:, 1])
                mask[b] = np.isin(np.arange(n ** 3) // n, cols)
        return mask

    def _sense(self, b: int) -> None:
        self._geom[b] = None
        self.clouds[b] = sense_scene(self.objects, self.scenes, b, table_z=self.world.table_z)

    def advance(self, actions) -> np.ndarray:
        """Apply one decision per scene (an index is taken modulo the level's count) without rendering; returns the
        rewards ``(B,)`` (a view, overwritten next step)."""
        a = self._actions(actions)
        self.rewards[:] = 0.0
        L, last = self.levels.L, self.levels.n_levels - 1
        for b in np.flatnonzero(self.t < self.world.tmax):
            lv = int(self.level[b])
            if lv < L:
                off = self.levels.offsets(lv)
                self.focus[b] += off[a[b] % off.shape[0]]
            else:
                self.hand_rot[b] = self.hand_rot[b] @ self.turn(lv - L, int(a[b]))
            if lv < last:
                self.level[b] = lv + 1
                continue
            R, c = self.hand_rot[b].copy(), self.focus[b].copy()
            self.last_rot[b], self.last_pos[b] = R, c
            grasping = self.held[b] < 0
            if grasping:
                self.rewards[b] = self.grasp(int(b), R, c)
            else:
                self.rewards[b] = self.place(int(b), R, c)
            self.t[b] += 1
            if grasping and self.held[b] < 0 and not self.world.retry:
                self.t[b] = self.world.tmax                       # a failed grasp ends the episode
            self.level[b] = 0
            self.focus[b] = self.centre
            self.hand_rot[b] = np.eye(3)
        return self.rewards

    def observe(self) -> None:
        """Render each scene's current sense image into ``images[:, 0:3]``."""
        P = self.levels.image_px
        for b in range(self.n_scenes):
            T = transform(self.hand_rot[b], self.focus[b])
            self.images[b, :3] = crop_images(self.clouds[b].points, T[None], self.crops[self.level[b]], (P, P))[0]

    def step(self, actions) -> np.ndarray:
        """:meth:`advance` then :meth:`observe`; returns the rewards ``(B,)``."""
        self.advance(actions)
        self.observe()
        return self.rewards

    def render(self, scene_of, centres, sizes, out: np.ndarray | None = None, rots=None) -> np.ndarray:
        """3-channel images ``(K, 3, P, P)`` of crops ``k`` of scenes ``scene_of[k]`` at ``centres[k]`` (hand frames
        ``rots[k]``, default top-down) of sizes ``sizes`` (one ``(3,)`` or ``(K, 3)``).

        >>> w = SixdofBatch(1, world=SixdofConfig(set_size=12)); w.reset(np.random.default_rng(0))
        >>> w.render([0, 0], np.zeros((2, 3)), 0.09).shape
        (2, 3, 60, 60)
        """
        scene_of, centres = self._crops(scene_of, centres)
        K, P = centres.shape[0], self.levels.image_px
        rots = np.tile(np.eye(3), (K, 1, 1)) if rots is None else np.asarray(rots, np.float64).reshape(K, 3, 3)
        sizes = np.asarray(sizes, np.float64)
        sizes = np.full(3, float(sizes)) if sizes.size == 1 else sizes
        sizes = np.ascontiguousarray(np.broadcast_to(sizes.reshape(-1, 3), (K, 3)))
        poses = np.tile(np.eye(4), (K, 1, 1))
        poses[:, :3, :3], poses[:, :3, 3] = rots, centres
        dst = np.empty((K, 3, P, P), np.float32) if out is None else out
        for b in np.unique(scene_of):
            m = scene_of == b
            dst[m] = crop_images(self.clouds[b].points, poses[m], sizes[m], (P, P))
        return dst

    # ------------------------------------------------------------------ move-effect
    def grasp(self, b: int, R: np.ndarray, c: np.ndarray) -> float:
        """Move-effect of a grasp in scene ``b`` at hand pose ``(R, c)``; returns the reward (module doc)."""
        out = grasp_test(self.objects, self.geometry(b), R, c, self.tol)
        n = self.tally["grasp"]
        n["attempts"] += 1
        if out.target < 0:
            n["no_target"] += 1
        else:
            for name, ok in zip(GRASP_TALLY[3:], out.good):
                n[name] += not ok
        n["held"] += out.grip is not None
        if out.grip is None:
            return float(out.reward)
        k = out.slot
        cl = self.clouds[b]
        pts = cl.points[cl.slot == k]
        P = self.levels.image_px
        self.images[b, 3:] = crop_images(pts, transform(R, c)[None], self.levels.hand_crop, (P, P))[0]
        self.grip_rot[b], self.grip_pos[b] = out.grip.rot, out.grip.pos
        self.held[b] = k
        self.grasped[b] += 1
        self.scenes["present"][b, k] = False
        self._sense(b)
        return float(out.reward)

    def place(self, b: int, R: np.ndarray, c: np.ndarray) -> float:
        """Move-effect of a place in scene ``b`` at hand pose ``(R, c)``; returns the reward (module doc)."""
        g = self.grip(b)
        out = place_test(self.objects, self.geometry(b), g, R, c, self.tol)
        n = self.tally["place"]
        n["attempts"] += 1
        n["placed"] += all(out.good)
        for name, ok in zip(PLACE_TALLY[2:], out.good):
            n[name] += not ok
        self.held[b] = -1
        self.images[b, 3:] = 0.0
        if all(out.good):
            s = self.scenes
            s["rot"][b, g.slot], s["pos"][b, g.slot], s["present"][b, g.slot] = out.rot, out.pos, True
            s["rest"][b, g.slot] = -1
            self.placed_count[b] += 1
        if self.t[b] + 1 < self.world.tmax:          # the episode goes on: sense what the scene holds now
            self._sense(b)
        else:
            self._geom[b] = None
        return float(out.reward)
