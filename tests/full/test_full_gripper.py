"""Grasp and place checks on hand-built scenes, including cases at the tolerances."""
import numpy as np
import pytest

from hsa_full.upright.config import WorldConfig
from hsa_full.upright.gripper import collides, move_effect, pegs_in_hand
from hsa_full.upright.heightmap import analytic_heightmaps
from hsa_full.upright.scene import LINK, PRESENT, X, Y, Z, object_row, scene

HAND = np.array([0.09, 0.09, 0.2375])
TINY = 1e-9


def peg(x=0.0, y=0.0, r=0.015, h=0.06, z=0.0):
    return object_row("cylinder", "peg", x, y, [r, h], z=z)


def disk(x=0.0, y=0.0, r=0.04, h=0.015):
    return object_row("cylinder", "disk", x, y, [r, h])


def act(objs, c, held=-1, grip=(0, 0, 0), world=WorldConfig()):
    """One move-effect; returns (reward, held row, grip, hand image)."""
    h, g = np.array([held]), np.array([grip], np.float64)
    img = np.full((16, 16), 7.0, np.float32)
    r = move_effect(objs, h, g, 0, *c, HAND, world.physics(), img)
    return r, int(h[0]), g[0], img


def test_grasp_an_unplaced_peg_recentres_and_removes_it():
    objs = scene([peg(0.003, 0.02), disk(0.15, 0.0)])
    before = objs.copy()
    c = (0.0, 0.0, 0.06 - 0.02)
    want = np.empty((1, 16, 16), np.float32)
    analytic_heightmaps(before[None], np.zeros(1, np.int64), np.array([c]), HAND[None], 0.0, False, want)
    r, held, grip, img = act(objs, c)
    assert (r, held) == (1, 0) and objs[0, PRESENT] == 0
    assert grip.tolist() == pytest.approx([0.003, 0.0, -0.04])       # x offset kept, y recentred, z offset kept
    assert np.array_equal(img, want[0]) and img.max() > img.min()    # hand image taken before the peg left


@pytest.mark.parametrize("dz,ok", [(0.0375 - TINY, True), (0.0375 + TINY, False), (-0.0375 + TINY, True),
                                   (-0.0375 - TINY, False)])
def test_top_centre_height_tolerance(dz, ok):
    top = 0.09
    objs = scene([peg(h=top)])
    r, held, _, img = act(objs, (0.0, 0.0, top - dz))                 # top - c_z = dz
    assert (r == 1) == ok and (held == 0) == ok
    if not ok:
        assert objs[0, PRESENT] == 1 and np.all(img == 7.0)          # a failed grasp changes nothing


@pytest.mark.parametrize("dx,ok", [(0.005 - TINY, True), (0.005 + TINY, False), (-0.005 - TINY, False)])
def test_top_centre_thickness_tolerance(dx, ok):
    objs = scene([peg(x=dx, r=0.01)])
    assert (act(objs, (0.0, 0.0, 0.05))[0] == 1) == ok


def test_closing_width_and_finger_contact():
    thin = 1e-4
    assert act(scene([peg(y=0.0424, r=thin)]), (0.0, 0.0, 0.05))[0] == 1
    assert act(scene([peg(y=0.0425 - 0.01, r=0.01)]), (0.0, 0.0, 0.05))[0] == 1          # touches the finger face
    assert act(scene([peg(y=0.0425 - 0.01 + 1e-6, r=0.01)]), (0.0, 0.0, 0.05))[0] == 0   # finger cuts into it


def test_exactly_one_peg_top_in_the_closing_region():
    two = scene([peg(0.0, -0.02, r=0.01), peg(0.0, 0.02, r=0.01)])
    assert pegs_in_hand(two, 0.0, 0.0, 0.05) == -2
    r, held, _, _ = act(two, (0.0, 0.0, 0.05))
    assert (r, held) == (0, -1) and two[:, PRESENT].tolist() == [1, 1]
    only_disk = scene([disk(0.0, 0.0, r=0.03, h=0.02)])
    assert pegs_in_hand(only_disk, 0.0, 0.0, 0.03) == -1 and act(only_disk, (0.0, 0.0, 0.04))[0] == 0


def test_collisions_table_fingers_and_palm():
    objs = scene([peg(h=0.03)])
    assert collides(objs, 0.0, 0.0, 0.0375 - TINY, 0.0) and not collides(objs, 0.0, 0.0, 0.0375, 0.0)
    assert act(objs.copy(), (0.0, 0.0, 0.0375 - TINY))[0] == 0          # fingertips below the table
    nb = scene([peg(h=0.05), disk(0.0, 0.0475 + 0.035, r=0.04, h=0.02)])  # a disk under the +y finger
    assert act(nb.copy(), (0.0, 0.0, 0.05))[0] == 0                      # finger bottom at 0.0125 < disk top
    assert act(nb.copy(), (0.0, 0.0, 0.02 + 0.0375 + TINY))[0] == 1      # finger bottom just above the disk top
    assert act(nb.copy(), (0.0, 0.0, 0.02 + 0.0375 - TINY))[0] == 0      # ... just inside it
    tall = scene([peg(h=0.05), peg(0.0, 0.05 + 0.02, r=0.02, h=0.12)])   # a tall peg under the palm's end
    assert act(tall.copy(), (0.0, 0.0, 0.05))[0] == 0


def test_grasping_a_placed_peg_costs_one_and_frees_the_disk():
    objs = scene([peg(0.05, 0.0, z=0.015), disk(0.05, 0.0, r=0.04, h=0.015)])
    assert objs[0, LINK] == 1 and objs[1, LINK] == 0
    r, held, _, _ = act(objs, (0.05, 0.0, 0.075 - 0.02))
    assert (r, held) == (-1, 0) and objs[1, LINK] == -1 and objs[0, LINK] == -1


def _holding(objs, grip=(0.0, 0.0, -0.04)):
    """The scene with peg 0 in hand (removed), as after a grasp."""
    objs[0, PRESENT] = 0.0
    return objs, grip


@pytest.mark.parametrize("off,ok", [(0.04 - 0.015 - 1e-7, True), (0.04 - 0.015 + 1e-7, False)])
def test_place_radius_margin(off, ok):
    objs, grip = _holding(scene([peg(r=0.015), disk(0.1, 0.0, r=0.04)]))
    base = 0.015 + 0.005
    r, held, g, img = act(objs, (0.1 + off, 0.0, base + 0.04), held=0, grip=grip)
    assert (r == 1) == ok and held == -1 and np.all(g == 0) and np.all(img == 0)
    assert objs[0, PRESENT] == (1 if ok else 0)                     # a failed place deletes the peg
    assert objs[1, LINK] == (0 if ok else -1)


@pytest.mark.parametrize("dz,ok", [(-0.01 + TINY, True), (-0.01 - 1e-7, False), (0.02 - TINY, True),
                                   (0.02 + 1e-7, False)])
def test_place_height_tolerance(dz, ok):
    objs, grip = _holding(scene([peg(), disk(0.1, 0.0, h=0.015)]))
    r, *_ = act(objs, (0.1, 0.0, 0.015 + dz + 0.04), held=0, grip=grip)   # bottom = disk top + dz
    assert (r == 1) == ok


def test_place_on_an_occupied_disk_fails():
    objs = scene([peg(), peg(0.1, 0.0, r=0.01, z=0.015), disk(0.1, 0.0, r=0.05, h=0.015)])
    objs, grip = _holding(objs)
    r, *_ = act(objs, (0.1 + 0.03, 0.0, 0.02 + 0.04), held=0, grip=grip)
    assert r == 0 and objs[0, PRESENT] == 0 and objs[2, LINK] == 1


def test_settle_drops_the_peg_onto_the_disk_and_original_leaves_it():
    for world, z in ((WorldConfig(), 0.015), (WorldConfig.original(), 0.015 + 0.012)):
        objs, grip = _holding(scene([peg(), disk(0.1, 0.0, h=0.015)]))
        r, *_ = act(objs, (0.1, 0.01, 0.015 + 0.012 + 0.04), held=0, grip=grip, world=world)
        assert r == 1 and objs[0, Z] == pytest.approx(z) and objs[0, [X, Y]].tolist() == pytest.approx([0.1, 0.01])
