"""Symmetry augmentation is exact: over random scenes, the transformed scene's images are the transformed
images and the world's reward for the transformed action is the original reward (docs/symmetry.md).

Each test plays the same stages twice, in a scene and in its copy moved by a group element about the
workspace centre (the first sensor pose), the copy taking the element's image of every action
(:func:`hsa_full.agents.symmetry.plan`).  Images are compared to float tolerance on every pixel but those a
surface crosses within rounding of a pixel boundary or of a pixel centre (a point there may fall either side,
in one copy and not the other): at most :data:`BOUNDARY` of the pixels may differ.
"""
import math

import numpy as np
import pytest
import torch

from hsa_full.agents.symmetry import GROUPS, matrix, plan, transform_images
from hsa_full.core.levels import level_preset

BOUNDARY = 1e-3
"""Largest fraction of pixels two renderings of one scene may differ in (points within rounding of a boundary)."""


def _moved(img: np.ndarray, e: int, group) -> np.ndarray:
    """Images ``(B, C, P, P)`` moved by ``group[e]`` (the augmentation's own function)."""
    x = torch.from_numpy(np.ascontiguousarray(img))
    return transform_images(x, np.full(x.shape[0], e), group).numpy()


def _assert_same_images(a: np.ndarray, b: np.ndarray, what: str) -> None:
    off = np.abs(a - b) > 1e-6
    assert off.mean() <= BOUNDARY, f"{what}: {int(off.sum())} of {off.size} pixels differ"


def _g3(e) -> np.ndarray:
    """Element ``e`` as a 3 x 3 matrix of world points (z kept)."""
    m = np.eye(3)
    m[:2, :2] = matrix(e)
    return m


# ------------------------------------------------------------------ upright pegs on disks (d2)
def _upright_copy(w, G):
    from hsa_full.upright.scene import X, Y, YAW
    from hsa_full.upright.world import Batch
    c = Batch(w.n_scenes, w.levels, w.world)
    for name in ("objs", "held", "grip", "t", "level", "focus", "images"):
        getattr(c, name)[...] = getattr(w, name)
    xy = c.objs[..., [X, Y]] @ G[:2, :2].T
    c.objs[..., X], c.objs[..., Y] = xy[..., 0], xy[..., 1]
    yaw = c.objs[..., YAW]
    d = np.stack([np.cos(yaw), np.sin(yaw)], -1) @ G[:2, :2].T
    c.objs[..., YAW] = np.arctan2(d[..., 1], d[..., 0])
    c.observe()
    return c


@pytest.mark.parametrize("seed, original", [(0, False), (1, False), (2, True)])
def test_upright_d2_moves_images_and_keeps_rewards(seed, original):
    """Whole episodes (grasps then places), half the scenes led by the expert so that grasps and places succeed,
    the rest at random: every level's image, the hand-contents image (world-aligned at the grasp pose: it moves
    with the scene) and every reward agree; and the copies' rewards are not all zero (the test can fail).  Also
    under the authors' geometry (``world=original``: square footprints, the table drawn at 5 mm)."""
    from hsa_full.upright.config import WorldConfig
    from hsa_full.upright.expert import expert_actions
    from hsa_full.upright.world import Batch
    lv = level_preset("L123")
    p = plan("upright", "d2", lv)
    group = p.group
    rng = np.random.default_rng(seed)
    w = Batch(16, lv, WorldConfig.original() if original else WorldConfig())
    w.reset(rng)
    copies = [(e, _upright_copy(w, _g3(group[e]))) for e in range(1, len(group))]
    rewards = []
    while not w.done.all():
        level = int(w.level[0])
        a = expert_actions(w)
        rand = rng.integers(0, lv.n_cells(level), w.n_scenes)
        a = np.where(np.arange(w.n_scenes) % 2 == 0, a, rand)
        for e, c in copies:
            _assert_same_images(c.images, _moved(w.images, e, group), f"level {level + 1}, element {group[e]}")
        r = w.step(a).copy()
        for e, c in copies:
            rc = c.step(p.maps[level][0][e, a])   # grasp and place maps are one on upright
            np.testing.assert_array_equal(rc, r, err_msg=f"level {level + 1}, element {group[e]}")
        rewards.append(r)
    rewards = np.concatenate(rewards)
    assert (rewards > 0).sum() >= 8 and (rewards == 0).sum() >= 8


def test_upright_quarter_turn_changes_grasp_rewards():
    """Why c4 and d4 are refused on upright pegs: the hand closes along world y, and turning a scene a quarter
    turn (its actions with it) changes the outcome of some expert grasps."""
    from hsa_full.upright.expert import expert_actions
    from hsa_full.upright.world import Batch
    lv = level_preset("L123")
    c4 = GROUPS["c4"]
    from hsa_full.agents.symmetry import cell_map
    maps = cell_map(4, c4)
    w = Batch(32, lv)
    w.reset(np.random.default_rng(3))
    c = _upright_copy(w, _g3(c4[1]))
    for _ in range(lv.L):
        a = expert_actions(w)
        r, rc = w.step(a).copy(), c.step(maps[1, a]).copy()
    assert (r > 0).sum() >= 16 and np.any(rc != r)


# ------------------------------------------------------------------ bottles on coasters (d4, grasp networks)
def _bottles_copy(w, G):
    from hsa_full.bottles.world import BottlesBatch
    c = BottlesBatch(w.n_scenes, w.levels, w.world)
    for k, v in w.scenes.items():
        c.scenes[k][...] = v
    c.scenes["rot"][...] = G @ w.scenes["rot"]     # improper for a reflection: the mirrored scene's points
    c.scenes["pos"][...] = w.scenes["pos"] @ G.T
    for name in ("held", "t", "level", "focus", "images", "grasped", "placed_count"):
        getattr(c, name)[...] = getattr(w, name)
    for b in range(c.n_scenes):
        c._cloud(b)
    c.observe()
    return c


@pytest.mark.parametrize("seed, clutter", [(0, 0), (1, 3)])
def test_bottles_d4_moves_grasp_images_and_keeps_grasp_rewards(seed, clutter):
    """A grasp stage in random scenes (half at the expert's cells and angle, half at random) and in each of the
    7 moved copies: the images of all 4 levels (and the time plane) agree, and so do the rewards, some of them
    successful grasps; at the expert's grasp positions, the grasp outcome of each of the 60 angles agrees with
    that of its image (a map one 3-degree step off fails here).  With and without clutter blocks."""
    from hsa_full.bottles.config import BottlesConfig
    from hsa_full.bottles.expert import Expert
    from hsa_full.bottles.world import BottlesBatch
    from hsa_full.core.rotations import rz
    lv = level_preset("bottles")
    p = plan("bottles", "d4", lv)
    group = p.group
    rng = np.random.default_rng(seed)
    w = BottlesBatch(12, lv, BottlesConfig(set_size=8, n_clutter=clutter))
    w.reset(rng)
    copies = [(e, _bottles_copy(w, _g3(group[e]))) for e in range(1, len(group))]
    expert = Expert(w).actions
    for level in range(lv.n_levels):
        a = expert()
        rand = rng.integers(0, w.n_actions(level)[0], w.n_scenes)
        a = np.where(np.arange(w.n_scenes) % 2 == 0, a, rand)
        for e, c in copies:
            _assert_same_images(c.images[:, [0, 2]], _moved(w.images[:, [0, 2]], e, group),
                                f"level {level + 1}, element {group[e]}")
        if level == lv.L:   # every angle at the expert's grasp positions: which hold, as the angle turns
            held = np.array([[w.grasp_check(b, rz(t), w.focus[b]) >= 0 for t in w.angles] for b in range(0, 12, 2)])
            assert held.any(axis=1).sum() >= 2 and not held.all()
            for e, c in copies:
                moved = [[c.grasp_check(b, rz(c.angles[k]), c.focus[b]) >= 0 for k in p.maps[level][0][e]]
                         for b in range(0, 12, 2)]
                np.testing.assert_array_equal(moved, held, err_msg=f"grasp angles, element {group[e]}")
        r = w.step(a).copy()
        for e, c in copies:
            np.testing.assert_array_equal(c.step(p.maps[level][0][e, a]), r,
                                          err_msg=f"level {level + 1}, element {group[e]}")
    assert (r > 0).sum() >= 3 and (r == 0).sum() >= 3


def test_bottles_hand_image_is_taken_in_the_hand_frame():
    """Why the bottles place networks are not augmented: after the same grasp in a scene and in its quarter-turned
    copy, the hand-contents images are equal, or half turns of each other where the angle map wrapped round the
    180-degree range; they do not turn with the scene."""
    from hsa_full.bottles.config import BottlesConfig
    from hsa_full.bottles.expert import Expert
    from hsa_full.bottles.world import BottlesBatch
    lv = level_preset("bottles")
    p = plan("bottles", "c4", lv)
    w = BottlesBatch(12, lv, BottlesConfig(set_size=8))
    w.reset(np.random.default_rng(5))
    c = _bottles_copy(w, _g3(p.group[1]))
    expert = Expert(w).actions
    for level in range(lv.n_levels):
        a = expert()
        b = p.maps[level][0][1, a]
        r, rc = w.step(a).copy(), c.step(b).copy()
    np.testing.assert_array_equal(r, rc)
    held = np.flatnonzero(w.held >= 0)
    assert held.size >= 3
    wrapped = b < a            # the angle index wrapped: the copy's hand is turned by a half turn
    for s in held:
        want = np.rot90(w.images[s, 1], 2) if wrapped[s] else w.images[s, 1]
        _assert_same_images(c.images[s, 1][None], want[None], f"scene {s}")
        assert not np.allclose(c.images[s, 1], np.rot90(w.images[s, 1], 1)) or math.isclose(w.images[s, 1].std(), 0)


# ------------------------------------------------------------------ bottles place networks (the hand's half turn)
def _grasped_both_ways(seed: int, clutter: int = 0, n: int = 16):
    """Random scenes led by the expert to its grasp cell, grasped at its angle ``theta`` in the world and at
    ``theta + pi`` in a copy (the hand is symmetric under the half turn); the grasp rewards agree.  Returns the two
    worlds and the scenes whose grasp held."""
    from hsa_full.bottles.config import BottlesConfig
    from hsa_full.bottles.expert import Expert
    from hsa_full.bottles.world import BottlesBatch
    lv = level_preset("bottles")
    w = BottlesBatch(n, lv, BottlesConfig(set_size=8, n_clutter=clutter))
    w.reset(np.random.default_rng(seed))
    c = _bottles_copy(w, np.eye(3))
    expert = Expert(w).actions
    for _ in range(lv.L):
        a = expert()
        w.step(a), c.step(a)
    a = expert()
    for b in range(n):
        theta = float(w.angles[a[b]])
        assert w.grasp(b, theta, w.focus[b]) == c.grasp(b, theta + math.pi, c.focus[b]), f"scene {b}"
    np.testing.assert_array_equal(c.held, w.held)
    return w, c, np.flatnonzero(w.held >= 0)


def _place_foci(w, b: int, rng) -> np.ndarray:
    """Place foci of scene ``b``: at every free coaster, the focus that puts the held bottle (under rotation 0's
    offset) over the coaster's centre, 4 mm above its top, and that focus moved by up to 3 cm across and 6 mm up and
    down (across the rim and the height tolerance); and 16 random leaves of the place lattice."""
    from hsa_full.bottles.world import PLACE_ROTATIONS
    s, o = w.scenes, w.objects
    zmin = o.bbox[s["obj"][b, int(w.held[b])], 2, 0]
    out = []
    for j, _, top in w.free_coasters(b):
        centre = np.array([s["pos"][b, j, 0], s["pos"][b, j, 1], top + 0.004 - zmin])
        target = centre - PLACE_ROTATIONS[0] @ w.grip_pos[b]
        for dx in (-0.03, -0.01, 0.0, 0.01, 0.03):
            for dy in (-0.02, 0.0, 0.02):
                for dz in (-0.006, 0.0, 0.006):
                    out.append(target + (dx, dy, dz))
    lv = w.levels
    for _ in range(16):
        out.append(lv.leaf_position([rng.integers(lv.n_cells(level)) for level in range(lv.L)]))
    return np.array(out)


def _outcomes(w, b: int, rotation: int, foci: np.ndarray) -> list[tuple]:
    """The world's place test at each focus: (coaster slot or -1, the tally reason, final rotation, final position)."""
    from hsa_full.bottles.world import PLACE_ROTATIONS
    return [w._place_test(b, PLACE_ROTATIONS[rotation], f) for f in foci]


def _agree(a: list[tuple], b: list[tuple]) -> bool:
    """Same coaster, same reason, same final pose (1e-9) at every focus."""
    return all(x[0] == y[0] and x[3] == y[3] and np.allclose(x[1], y[1], atol=1e-9)
               and np.allclose(x[2], y[2], atol=1e-9) for x, y in zip(a, b))


@pytest.mark.parametrize("seed, clutter", [(0, 0), (1, 0), (2, 3)])
def test_bottles_half_turn_of_the_hand_keeps_place_rewards(seed, clutter):
    """Grasping at ``theta + pi`` instead of ``theta`` turns the hand-contents image by 180 degrees (the training's own
    move, ``turn_hands``) and the grip by ``Rz(pi)``; then place rotation ``k`` with one grip and its partner with the
    other give the same reward, tally reason and final pose at every focus (coaster centres, their surroundings and
    random leaves), both ways round, lying and upright bottles, some placed and some not.  The identity map on the
    rotations (0 <-> 0, 2 <-> 2) fails the same check, and so does rotation 1 with itself (its exclusion)."""
    from hsa_full.agents.symmetry import place_plan, turn_hands
    from hsa_full.core.rotations import rz
    half = place_plan("bottles", "half_turn", level_preset("bottles"))
    w, c, held = _grasped_both_ways(seed, clutter)
    assert held.size >= 4
    x = torch.from_numpy(w.images[held][:, :2].copy())
    turned = turn_hands(x, np.zeros(held.size, np.int64), np.ones(held.size, bool), half, orientation=False)[0].numpy()
    _assert_same_images(c.images[held][:, :2], turned, "hand-contents images")
    assert any(not np.allclose(w.images[b, 1], np.rot90(w.images[b, 1], 2)) for b in held)   # the turn shows
    np.testing.assert_allclose(c.grip_rot[held], rz(math.pi) @ w.grip_rot[held], atol=1e-9)
    np.testing.assert_allclose(c.grip_pos[held], w.grip_pos[held] @ rz(math.pi).T, atol=1e-9)
    rng = np.random.default_rng(seed)
    placed, lying, mutant_fails, top_down_fails = 0, 0, 0, 0
    for b in held:
        foci = _place_foci(w, b, rng)
        lying += int(w.grip_rot[b, 2, 2] < 0.5)
        for k in (0, 2):
            mine = _outcomes(w, b, k, foci)
            assert _agree(mine, _outcomes(c, b, int(half.partner[k]), foci)), f"scene {b}, rotation {k}"
            mutant_fails += not _agree(mine, _outcomes(c, b, k, foci))
            placed += sum(o[0] >= 0 for o in mine)
        top_down_fails += not _agree(_outcomes(w, b, 1, foci), _outcomes(c, b, 1, foci))
    assert placed >= 4 and lying >= 2, (placed, lying)
    assert mutant_fails >= 2 and top_down_fails >= 1, (mutant_fails, top_down_fails)
    for b in held:   # the place itself, through the world's move-effect and its tally: a placing focus if any
        k = 0 if w.grip_rot[b, 0, 2] > 0 else 2      # rotation 0 stands a bottle up whose axis points along hand +x
        foci = _place_foci(w, b, rng)
        f = next((f for f, o in zip(foci, _outcomes(w, b, k, foci)) if o[0] >= 0), foci[0])
        assert w.place(b, k, f) == c.place(b, int(half.partner[k]), f)
    assert w.tally["place"] == c.tally["place"] and w.tally["place"]["placed"] >= 2, w.tally["place"]


def test_bottles_top_down_place_is_not_half_turn_invariant():
    """Why rotation 1 (top-down) is never moved: an upright bottle's grip keeps its offset along hand x, and the half
    turn moves the released bottle by twice that offset, so a place just inside a coaster's rim with one grip lands
    outside it with the other."""
    from hsa_full.bottles.world import PLACE_ROTATIONS
    w, c, held = _grasped_both_ways(0)
    s, o = w.scenes, w.objects
    found = 0
    for b in held:
        g = w.grip_pos[b]
        if w.grip_rot[b, 2, 2] < 0.99 or math.hypot(g[0], g[1]) < 1e-4:
            continue
        u = g[:2] / math.hypot(g[0], g[1])
        for j, rim, top in w.free_coasters(b):
            p = np.append(s["pos"][b, j, :2] - (rim - math.hypot(g[0], g[1])) * u,
                          top + 0.004 - o.bbox[s["obj"][b, int(w.held[b])], 2, 0])
            f = p - PLACE_ROTATIONS[1] @ g
            mine, other = w.place_check(b, PLACE_ROTATIONS[1], f)[0], c.place_check(b, PLACE_ROTATIONS[1], f)[0]
            assert mine == j and other < 0, (b, j, mine, other)
            found += 1
    assert found >= 1
