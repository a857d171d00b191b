"""6-DoF success tests (hsa_full/sixdof/success.py) on hand-built scenes, at every tolerance from both sides.

Each case puts objects at exact poses, so the quantity a rule measures (an angle, a height, a distance to a
rim, an overlap) is known in closed form; the case is then built just inside and just outside the rule.
The closed forms are in docs/sixdof.md ("Success tests").
"""
import math

import numpy as np
import pytest

from hsa_full.core.rotations import rx, ry, rz
from hsa_full.objects.sets import BLOCK, BOTTLE, COASTER
from hsa_full.sixdof import success as su
from hsa_full.sixdof.config import SixdofConfig
from hsa_full.sixdof.objects import boxes, bottle_set, coaster_set, merge, mug_set, object_cloud
from hsa_full.sixdof.scene import new_scenes, task_objects
from hsa_full.sixdof.success import (Grip, Tolerances, geometry, grasp_target, grasp_test, hand_free, held_pose,
                                     object_free, penetrates, place_test, reward, scene_geometry, support_under)

I3 = np.eye(3)
SHAPED = Tolerances(rewards="shaped")
D = math.radians


def grip_at(slot, obj, Ro, po, R, c):
    """The grip that puts object ``obj`` at world pose ``(Ro, po)`` when the hand is at ``(R, c)``."""
    R, c = np.asarray(R, float), np.asarray(c, float)
    return Grip(slot, obj, R.T @ np.asarray(Ro, float), R.T @ (np.asarray(po, float) - c))


def lowest_z(objs, o, Ro):
    p, _ = object_cloud(objs, o)
    return float((p @ np.asarray(Ro).T)[:, 2].min())


# ------------------------------------------------------------------------------------------- tolerances

def test_tolerances_defaults_and_one_line_errors():
    t = Tolerances()
    assert (t.target, t.rewards, t.cone_block, t.cone, t.block_axis, t.block_height) == ("one", "sparse", 10, 15, 15,
                                                                                         0.015)
    assert (t.mug_upright, t.mug_bottom, t.bottle_upright, t.bottle_height) == (20, (0.0, 0.03), 15, 0.02)
    bad = [dict(target="all"), dict(rewards="dense"), dict(cone=0.0), dict(cone=95.0, cone_half=95.0),
           dict(cone_block=25.0), dict(block_height=-0.01), dict(block_height=0.05), dict(contact=0.0),
           dict(backoff=float("nan")), dict(mug_bottom=(0.03, 0.0)), dict(mug_bottom=(-0.02, 0.03)),
           dict(mug_bottom_half=(0.0,)), dict(cone=True), dict(raise_mug="1")]
    for kw in bad:
        with pytest.raises(ValueError) as e:
            Tolerances(**kw)
        assert "\n" not in str(e.value) and str(e.value)
    with pytest.raises(ValueError, match="rewards"):
        reward((True,), (True,), "dense")
    with pytest.raises(ValueError, match="target"):
        grasp_target(boxes([[0.02] * 3]), geometry(boxes([[0.02] * 3]), [0], [I3], [[0, 0, 0.01]]), I3, np.zeros(3),
                     "first")
    assert math.degrees(t.grasp_cone(BLOCK, True)) == pytest.approx(20) and \
        math.degrees(t.grasp_cone(BOTTLE, True)) == pytest.approx(30)


def test_geometry_checks_and_layout():
    objs = boxes([[0.02, 0.02, 0.02], [0.03, 0.03, 0.03]])
    g = geometry(objs, [1, 0], [I3, I3], [[0, 0, 0.015], [0.1, 0, 0.01]], present=[True, True])
    n0, n1 = np.diff(objs.start)
    assert g.start.tolist() == [0, n1, n1 + n0] and np.allclose(g.points[:n1].mean(axis=0), [0, 0, 0.015], atol=1e-3)
    with pytest.raises(ValueError, match="obj"):
        geometry(objs, [2], [I3], [[0, 0, 0]])
    with pytest.raises(ValueError, match="present"):
        geometry(objs, [0, 1], [I3, I3], [[0, 0, 0]] * 2, present=[True])


def test_reward_rule_values():
    T, F = True, False
    assert reward((T, T, T), (T, T, T)) == 1.0 and reward((T, T, F), (T, T, T)) == 0.0
    assert [reward(g, (T, T, T), "shaped") for g in [(T, T, T), (F, T, T), (F, F, T), (F, F, F)]] == [1, .75, .5, .25]
    assert reward((T, T, T), (T, T, F), "shaped") == 0.0


# ------------------------------------------------------------------------------------------- grasps

CUBE = boxes([[0.04, 0.04, 0.04]])
CUBE_G = geometry(CUBE, [0], [I3], [[0.0, 0.0, 0.02]])
TOP = np.array([0.0, 0.0, 0.04])


@pytest.mark.parametrize("yaw", [0.0, 5.0, 9.0, -9.0, 171.0, 189.0])
def test_block_top_grasp_inside_the_10_degree_cone(yaw):
    out = grasp_test(CUBE, CUBE_G, rz(D(yaw)), TOP)
    assert out.slot == 0 and out.reward == 1.0 and out.good[1:] == (True, True)


@pytest.mark.parametrize("yaw", [11.0, -11.0, 15.0, 169.0, 45.0, 90.0 - 9.0 - 3.0])
def test_block_top_grasp_outside_the_10_degree_cone(yaw):
    out = grasp_test(CUBE, CUBE_G, rz(D(yaw)), TOP)
    assert out.slot == -1 and out.reward == 0.0 and out.grip is None and out.good[1] is False
    assert out.target == 0 and out.good[2] is True           # the hand is free: only the cone fails


def test_block_cone_is_the_block_tolerance_and_the_other_faces_count():
    assert grasp_test(CUBE, CUBE_G, rz(D(11.0)), TOP, Tolerances(cone_block=12.0)).reward == 1.0
    assert grasp_test(CUBE, CUBE_G, rz(D(90.0 + 9.0)), TOP).reward == 1.0     # across the x faces
    assert grasp_test(CUBE, CUBE_G, rz(D(90.0 + 11.0)), TOP).reward == 0.0


def _lying_bottle():
    objs = merge(bottle_set(2, seed=0, families=("round",)))
    o = 1                                                   # r = 3.38 cm, H = 18.6 cm, cylindrical body
    r, H = objs.dims[o, 0], objs.dims[o, 2]
    g = geometry(objs, [o], [ry(math.pi / 2)], [[0.0, 0.0, r]])   # axis along world x, base at -x
    body = np.array([-0.2 * H, 0.0, 0.04])                  # over the body, hand centre 6 mm above the axis
    return objs, g, body


@pytest.mark.parametrize("psi,ok", [(0.0, True), (10.0, True), (14.0, True), (-14.0, True), (16.0, False),
                                    (-16.0, False), (30.0, False)])
def test_bottle_grasp_has_the_15_degree_cone(psi, ok):
    objs, g, c = _lying_bottle()
    out = grasp_test(objs, g, rz(D(psi)), c)
    assert (out.reward == 1.0) == ok and (out.slot == 0) == ok
    # the same bottle under the blocks' 10 degrees would fail at 14: the cone is the kind's
    if abs(psi) == 14.0:
        assert grasp_test(objs, g, rz(D(psi)), c, Tolerances(cone=10.0, cone_half=30.0)).reward == 0.0


def test_mug_grasp_uses_the_15_degree_cone():
    m = mug_set(1, seed=0, families=("straight",))
    R_ = m.dims[0, 0]
    # a mug lying on its side with its axis along world x, grasped across the body at mid-height, yaw psi
    g = geometry(m, [0], [ry(math.pi / 2)], [[0.0, 0.0, R_ + 0.03]])   # floating, handle down (object x = world -z)
    c = np.array([0.0, 0.0, R_ + 0.03])
    for psi, ok in ((0.0, True), (8.0, True), (25.0, False)):
        assert (grasp_test(m, g, rz(D(psi)), c).reward == 1.0) == ok, psi


def test_target_rules_one_versus_nearest():
    objs = boxes([[0.02, 0.02, 0.04]] * 2)
    g = geometry(objs, [0, 1], [I3, I3], [[0.0, -0.012, 0.02], [0.0, 0.018, 0.02]])
    c = np.array([0.0, 0.0, 0.04])
    one = grasp_test(objs, g, rz(0.0), c)
    near = grasp_test(objs, g, rz(0.0), c, Tolerances(target="nearest"))
    assert one.slot == -1 and one.target == -1 and one.reward == 0.0
    assert near.slot == 0 and near.reward == 1.0           # the authors' rule squeezes both blocks and calls it a grasp
    # one block moved out of the closing region (hand y > 4.25 cm): both rules agree
    g2 = geometry(objs, [0, 1], [I3, I3], [[0.0, -0.012, 0.02], [0.0, 0.07, 0.02]])
    near2 = grasp_test(objs, g2, rz(0.0), c, Tolerances(target="nearest"))
    assert grasp_test(objs, g2, rz(0.0), c).slot == 0 == near2.slot
    # coasters are never a target, whatever the rule
    cs = coaster_set(1)
    g3 = geometry(cs, [0], [I3], [[0.0, 0.0, 0.005]])
    assert grasp_target(cs, g3, rz(0.0), np.array([0.0, 0.0, 0.04]), "nearest") == -1
    # nearest: the nearest origin, even when its points are outside the closing region (then antipodal fails)
    g4 = geometry(objs, [0, 1], [I3, I3], [[0.0, 0.0, 0.02], [0.0, 0.3, 0.02]])
    assert grasp_target(objs, g4, rz(0.0), np.array([0.0, 0.25, 0.04]), "nearest") == 1


def _side_scene(gap_face_y):
    """Block A (3 cm in y) at the origin, neighbour B along +y with its near face at ``gap_face_y``; a hand
    approaching along world +x (``ry(-pi/2)``: hand z = world -x, hand x = world up, closing along world y)."""
    objs = boxes([[0.03, 0.03, 0.06], [0.04, 0.04, 0.06]])
    g = geometry(objs, [0, 1], [I3, I3], [[0.0, 0.0, 0.03], [0.0, gap_face_y + 0.02, 0.03]])
    return objs, g, ry(-math.pi / 2), np.array([0.0, 0.0, 0.03])


def test_side_approach_hand_collides_with_a_neighbour_or_not():
    objs, g, R, c = _side_scene(0.0530)                   # the +y finger's outer face is at hand y = 0.0525
    assert np.allclose(R[:, 2], [-1, 0, 0]) and np.allclose(R[:, 1], [0, 1, 0])
    out = grasp_test(objs, g, R, c)
    assert out.slot == 0 and out.reward == 1.0 and out.good[2]
    objs, g, R, c = _side_scene(0.0520)                   # 0.5 mm inside the finger
    out = grasp_test(objs, g, R, c)
    assert out.slot == -1 and out.reward == 0.0 and out.target == 0 and not out.good[2] and out.good[1]
    assert not hand_free(g, R, c) and hand_free(g, R, c, skip=1)   # it is B the finger hits
    # the table: the side hand is 1 cm thick along world z, so its centre may go down to 5 mm
    objs, g, R, _ = _side_scene(0.0530)
    assert hand_free(g, R, np.array([0.0, 0.0, 0.0051])) and not hand_free(g, R, np.array([0.0, 0.0, 0.0049]))


def test_top_down_hand_collisions_with_the_target_and_the_table():
    assert not grasp_test(CUBE, CUBE_G, rz(0.0), np.array([0.0, 0.0, 0.0])).good[2]        # palm inside the block
    g = geometry(CUBE, [0], [I3], [[0.0, 0.0, 0.02]], table_z=0.0)
    assert hand_free(g, rz(0.0), np.array([0.0, 0.0, 0.0376]))
    assert not hand_free(g, rz(0.0), np.array([0.0, 0.0, 0.0374]))    # fingertips below the table
    wide = boxes([[0.04, 0.086, 0.04]])                    # wider than the open hand: a finger is inside it
    gw = geometry(wide, [0], [I3], [[0.0, 0.0, 0.02]])
    assert not grasp_test(wide, gw, rz(0.0), TOP).good[2]


# ------------------------------------------------------------------------------------------- grip

def test_grip_follows_the_hand_rigidly():
    out = grasp_test(CUBE, CUBE_G, rz(D(5.0)), TOP)
    Ro, po = held_pose(out.grip, rz(D(5.0)), TOP)
    assert np.allclose(Ro, I3) and np.allclose(po, [0, 0, 0.02])           # at the grasp pose: where it was
    rng = np.random.default_rng(3)
    for _ in range(5):
        Q = rz(rng.uniform(-3, 3)) @ ry(rng.uniform(-1.5, 1.5)) @ rx(rng.uniform(-3, 3))
        t = rng.normal(size=3)
        Ro, po = held_pose(out.grip, Q @ rz(D(5.0)), Q @ TOP + t)
        assert np.allclose(Ro, Q) and np.allclose(po, Q @ [0, 0, 0.02] + t)    # moves as one rigid body


# ------------------------------------------------------------------------------------------- places: blocks

def _stack(gap, held_size=(0.03, 0.03, 0.03), tilt=None, dx=0.005, extra=None):
    """Support block A (4 x 4 x 3 cm, top at 3 cm) at the origin, held block B (slot 1) with its bottom ``gap``
    above A's top along the vertical through its origin, turned by ``tilt``; hand top-down over B's top."""
    sizes = [[0.04, 0.04, 0.03], list(held_size)] + ([extra[0]] if extra else [])
    objs = boxes(sizes)
    Ro = I3 if tilt is None else tilt
    half_line = su.line_span(BLOCK, objs.dims[1], objs.bbox[1], objs.prof_r[1], objs.shape[1], Ro, np.zeros(3), 0.0,
                             0.0, -0.1, 0.0, 5e-4)[0]       # bottom of B along the vertical through its origin
    po = np.array([dx, 0.003, 0.03 + gap - half_line])
    obj, rot, pos = [0, 1], [I3, Ro], [[0.0, 0.0, 0.015], po]
    if extra:
        obj, rot, pos = obj + [2], rot + [I3], pos + [extra[1]]
    g = geometry(objs, obj, rot, pos, present=[True, False] + ([True] if extra else []))
    c = po + [0.0, 0.0, 0.01]                              # the hand centre 1 cm above B's origin, inside B
    grip = grip_at(1, 1, Ro, po, I3, c)
    return objs, g, grip, I3, c


@pytest.mark.parametrize("gap,ok", [(0.0, True), (0.005, True), (0.014, True), (0.016, False), (0.03, False)])
def test_block_on_block_height_within_1_5_cm(gap, ok):
    objs, g, grip, R, c = _stack(gap)
    out = place_test(objs, g, grip, R, c)
    assert out.height == pytest.approx(gap, abs=1e-9) and out.support == 0
    assert (out.reward == 1.0) == ok and out.good[1] == ok and out.good[2]


@pytest.mark.parametrize("dx,ok", [(0.0195, True), (0.0205, False), (-0.0199, True), (-0.0201, False)])
def test_block_origin_over_the_block_below(dx, ok):
    objs, g, grip, R, c = _stack(0.01, dx=dx)
    out = place_test(objs, g, grip, R, c)
    assert (out.support == 0) == ok and (out.reward == 1.0) == ok
    if not ok:
        assert out.support == -2 and math.isnan(out.height) and not out.good[1] and not out.half[1]


@pytest.mark.parametrize("axis", ["x", "y"])
@pytest.mark.parametrize("deg,ok", [(0.0, True), (14.0, True), (16.0, False), (90.0 - 14.0, True), (90.0 - 16.0, False),
                                    (180.0 - 14.0, True), (45.0, False)])
def test_some_block_axis_within_15_degrees_of_vertical(axis, deg, ok):
    tilt = (rx if axis == "x" else ry)(D(deg))
    objs, g, grip, R, c = _stack(0.012, tilt=tilt)
    out = place_test(objs, g, grip, R, c)
    assert out.good[0] == ok and out.good[2], (deg, out)
    assert (out.reward == 1.0) == ok


def test_held_block_intersecting_the_block_below_or_clear():
    for gap, free in ((-0.002, False), (-0.001, False), (0.0, True), (0.001, True)):
        objs, g, grip, R, c = _stack(gap)
        out = place_test(objs, g, grip, R, c)
        assert out.good[2] == free and (out.reward == 1.0) == free, gap


@pytest.mark.parametrize("clear,free", [(0.001, True), (0.0, True), (-0.002, False)])
def test_held_block_against_a_neighbour_from_the_side(clear, free):
    # C: a block standing on A whose -x face is ``clear`` beyond B's +x face (B: 3 cm, origin at x = 0.005)
    x_face = 0.005 + 0.015 + clear
    objs, g, grip, R, c = _stack(0.005, extra=([0.04, 0.04, 0.06], [x_face + 0.02, 0.0, 0.06]))
    out = place_test(objs, g, grip, R, c)
    assert out.good[2] == free and out.support == 0


def test_other_objects_samples_inside_the_held_object_count():
    # a 2 cm cube (floating) entirely inside a held 7 cm block: none of the held samples is inside the cube
    objs = boxes([[0.02, 0.02, 0.02], [0.07, 0.07, 0.07]])
    g = geometry(objs, [0, 1], [I3, I3], [[0.0, 0.0, 0.035], [0.0, 0.0, 0.0]], present=[True, False])
    Ro, po = I3, np.array([0.0, 0.0, 0.0355])
    p, n = object_cloud(objs, 1)
    assert not penetrates(p + po, n, 5e-4, BLOCK, objs.dims[0], objs.bbox[0], objs.prof_r[0], objs.shape[0], I3,
                          np.array([0.0, 0.0, 0.035]), su.GROW)
    assert not object_free(objs, g, 1, Ro, po, 5e-4, skip=1)
    assert object_free(objs, g, 1, Ro, po + [0.1, 0.0, 0.0], 5e-4, skip=1)


def test_held_object_below_the_table_collides():
    objs = boxes([[0.03, 0.03, 0.03]])
    g = geometry(objs, [0], [I3], [[0.5, 0.5, 0.015]])
    assert object_free(objs, g, 0, I3, np.array([0.0, 0.0, 0.015]), 5e-4)          # resting on it
    assert object_free(objs, g, 0, I3, np.array([0.0, 0.0, 0.0146]), 5e-4)         # 0.4 mm in: touching
    assert not object_free(objs, g, 0, I3, np.array([0.0, 0.0, 0.0144]), 5e-4)     # 0.6 mm in


# ------------------------------------------------------------------------------------------- places: mugs

MUGS = mug_set(2, seed=0, families=("straight",))


def _mug_place(Ro, bottom, other=None):
    """The held mug 0 at rotation ``Ro`` with its lowest sample ``bottom`` above the table; the hand far above."""
    o = 0
    po = np.array([0.0, 0.0, bottom - lowest_z(MUGS, o, Ro)])
    objs = MUGS if other is None else merge(MUGS, other[0])
    obj, rot, pos, pres = [0, 1], [I3, I3], [[0.0, 0.0, 0.0], [0.3, 0.0, -MUGS.bbox[1, 2, 0]]], [False, True]
    if other is not None:
        obj, rot, pos, pres = obj + [2], rot + [I3], pos + [other[1]], pres + [True]
    g = geometry(objs, obj, rot, pos, present=pres)
    c = po + [0.0, 0.0, 0.2]
    return objs, g, grip_at(0, o, Ro, po, I3, c), I3, c


@pytest.mark.parametrize("deg,ok", [(0.0, True), (19.0, True), (-19.0, True), (21.0, False), (-21.0, False),
                                    (90.0, False), (180.0, False)])
def test_mug_upright_within_20_degrees(deg, ok):
    for turn in (rx, ry):
        objs, g, grip, R, c = _mug_place(turn(D(deg)), 0.01)
        out = place_test(objs, g, grip, R, c)
        assert out.support == -1 and out.good[0] == ok and out.good[1:] == (True, True)
        assert out.reward == (1.0 if ok else 0.0)
        shaped = place_test(objs, g, grip, R, c, SHAPED).reward
        assert shaped == (1.0 if ok else (0.75 if abs(deg) <= 40 else 0.0))


@pytest.mark.parametrize("bottom,ok,half", [(0.0, True, True), (0.029, True, True), (0.031, False, True),
                                            (0.039, False, True), (0.041, False, False)])
def test_mug_bottom_within_3_cm_of_the_table(bottom, ok, half):
    objs, g, grip, R, c = _mug_place(I3, bottom)
    out = place_test(objs, g, grip, R, c)
    assert out.height == pytest.approx(bottom, abs=1e-12)
    assert out.good[1] == ok and out.half[1] == half and (out.reward == 1.0) == ok


def test_mug_below_the_table_fails_bottom_and_collision():
    objs, g, grip, R, c = _mug_place(I3, -0.002)
    out = place_test(objs, g, grip, R, c, SHAPED)
    assert not out.good[1] and out.half[1] and not out.good[2] and out.half[2]     # raised 1 cm along its z: free
    assert out.reward == 0.5


@pytest.mark.parametrize("clear,free", [(0.001, True), (-0.002, False)])
def test_held_mug_wall_against_a_block(clear, free):
    # a tall block on the -x side (the handle points +x); the straight mug is widest at its rim, radius R
    R_ = MUGS.dims[0, 0]
    block = boxes([[0.04, 0.04, 0.15]])
    objs, g, grip, R, c = _mug_place(I3, 0.005, other=(block, [-(R_ + clear) - 0.02, 0.0, 0.075]))
    out = place_test(objs, g, grip, R, c)
    assert out.good[2] == free and out.good[:2] == (True, True)


def test_held_mug_handle_counts_in_collisions():
    # a block just beyond the handle's reach on +x is clear; 2 mm into the handle collides
    reach = MUGS.bbox[0, 0, 1]                                 # the handle's outermost sample
    block = boxes([[0.04, 0.04, 0.15]])
    for clear, free in ((0.0015, True), (-0.002, False)):
        objs, g, grip, R, c = _mug_place(I3, 0.005, other=(block, [reach + clear + 0.02, 0.0, 0.075]))
        assert place_test(objs, g, grip, R, c).good[2] == free, clear


# ------------------------------------------------------------------------------------------- places: bottles

BOTTLES = merge(bottle_set(1, seed=0, families=("round",)), coaster_set(1, seed=0))


def _bottle_place(x, gap, tilt=None):
    """Coaster (slot 1) at the origin; the held bottle (slot 0) with its origin at (x, 0), bottom ``gap`` above
    the coaster's top along the vertical through its origin."""
    cr, ch = BOTTLES.dims[1, 0], BOTTLES.dims[1, 2]
    Ro = I3 if tilt is None else tilt
    bottom = su.line_span(BOTTLE, BOTTLES.dims[0], BOTTLES.bbox[0], BOTTLES.prof_r[0], BOTTLES.shape[0], Ro,
                          np.zeros(3), 0.0, 0.0, -0.2, 0.0, 5e-4)[0]
    top = BOTTLES.bbox[1, 2, 1] - BOTTLES.bbox[1, 2, 0]
    po = np.array([x, 0.0, top + gap - bottom])
    g = geometry(BOTTLES, [0, 1], [Ro, I3], [po, [0.0, 0.0, -BOTTLES.bbox[1, 2, 0]]], present=[False, True])
    c = po + [0.0, 0.0, 0.03]
    assert cr > 0.03 and ch > 0.005
    return g, grip_at(0, 0, Ro, po, I3, c), I3, c


@pytest.mark.parametrize("dr,ok", [(-0.01, True), (-0.0003, True), (0.0003, False), (0.01, False)])
def test_bottle_origin_over_the_coaster_disc(dr, ok):
    cr = BOTTLES.dims[1, 0]
    for direction in (1.0, -1.0):
        g, grip, R, c = _bottle_place(direction * (cr + dr), 0.01)
        out = place_test(BOTTLES, g, grip, R, c)
        assert (out.support == 1) == ok and (out.reward == 1.0) == ok
        assert out.support == (1 if ok else -2)


@pytest.mark.parametrize("gap,ok,half", [(0.0, True, True), (0.019, True, True), (0.021, False, True),
                                         (0.039, False, True), (0.041, False, False)])
def test_bottle_height_above_the_coaster_within_2_cm(gap, ok, half):
    g, grip, R, c = _bottle_place(0.005, gap)
    out = place_test(BOTTLES, g, grip, R, c)
    assert out.height == pytest.approx(gap, abs=1e-9) and out.good[1] == ok and out.half[1] == half


@pytest.mark.parametrize("deg,ok", [(0.0, True), (14.0, True), (16.0, False), (-16.0, False)])
def test_bottle_upright_within_15_degrees(deg, ok):
    g, grip, R, c = _bottle_place(0.0, 0.015, tilt=rx(D(deg)))
    out = place_test(BOTTLES, g, grip, R, c)
    assert out.good[0] == ok and out.good[1:] == (True, True) and (out.reward == 1.0) == ok


def test_bottle_only_counts_coasters_and_blocks_only_count_blocks():
    g, grip, R, c = _bottle_place(0.0, 0.01)
    s, z = support_under(BOTTLES, g, BLOCK, 0.0, 0.0, 1.0)
    assert s == -1 and math.isnan(z)
    assert support_under(BOTTLES, g, COASTER, 0.0, 0.0, 1.0)[0] == 1
    with pytest.raises(ValueError, match="cannot be held"):
        place_test(BOTTLES, g, Grip(1, 1, I3, np.zeros(3)), R, c)


# ------------------------------------------------------------------------------------------- shaped rewards

def _shaped_grasp_scene(with_b):
    """Block A (4 x 3 x 6 cm) at the origin; B (4 x 3.3 x 2.6 cm) beside it under the +y finger of the tilted hand."""
    sizes = [[0.04, 0.03, 0.06], [0.04, 0.033, 0.026]]
    objs = boxes(sizes)
    return objs, geometry(objs, [0, 1], [I3, I3], [[0.0, 0.0, 0.03], [-0.028, 0.06, 0.013]], present=[True, with_b])


def test_shaped_grasp_rewards_one_to_zero():
    c = np.array([0.0, 0.0, 0.05])
    objs, free = _shaped_grasp_scene(False)
    objs, hit = _shaped_grasp_scene(True)
    cases = [  # (rotation, geometry, good, half, reward)
        (ry(D(0.0)), free, (True, True, True), (True, True, True), 1.0),
        (ry(D(50.0)), free, (False, True, True), (True, True, True), 0.75),
        (rz(D(15.0)) @ ry(D(50.0)), free, (False, False, True), (True, True, True), 0.5),
        (rz(D(15.0)) @ ry(D(50.0)), hit, (False, False, False), (True, True, True), 0.25),
        (ry(D(70.0)), free, (False, True, True), (False, True, True), 0.0),
        (rz(D(25.0)), free, (True, False, True), (True, False, True), 0.0),
    ]
    for R, g, good, half, r in cases:
        out = grasp_test(objs, g, R, c, SHAPED)
        assert (out.good, out.half, out.reward) == (good, half, r), (R, out)
        assert (out.slot == 0) == (r > 0) and (out.grip is not None) == (r > 0)
        sparse = grasp_test(objs, g, R, c)
        assert sparse.reward == (1.0 if good[1] and good[2] else 0.0)   # the paper's rule ignores the approach
    # the hand that hits B is free after backing off 1 cm along -approach; 2 cm into B it is not
    R = rz(D(15.0)) @ ry(D(50.0))
    assert not hand_free(hit, R, c) and hand_free(hit, R, c + 0.01 * R[:, 2])
    assert grasp_test(objs, hit, R, c - 0.02 * R[:, 2], SHAPED).reward == 0.0


def test_shaped_grasp_approach_for_mugs_and_bottles_is_relative_to_the_object_axis():
    objs, g, c = _lying_bottle()                           # object z = world +x
    for deg, good, half in ((100.0, True, True), (120.0, False, True), (140.0, False, False)):
        # hand z (= -approach) at ``deg`` from the bottle's axis, in the x-z plane
        a = D(deg)
        z = np.array([math.cos(a), 0.0, math.sin(a)])
        y = np.array([0.0, 1.0, 0.0])
        R = np.stack([np.cross(y, z), y, z], axis=1)
        out = grasp_test(objs, g, R, c, Tolerances(rewards="shaped", target="nearest"))
        assert (out.good[0], out.half[0]) == (good, half), deg


def test_shaped_place_rewards_one_to_zero():
    cases = []
    objs, g, grip, R, c = _stack(0.01)
    cases.append(((objs, g, grip, R, c), 1.0))
    objs, g, grip, R, c = _stack(0.01, tilt=rx(D(20.0)))
    cases.append(((objs, g, grip, R, c), 0.75))
    objs, g, grip, R, c = _stack(0.02, tilt=rx(D(20.0)))
    cases.append(((objs, g, grip, R, c), 0.5))
    objs, g, grip, R, c = _stack(-0.005, tilt=rx(D(20.0)))   # sunk 5 mm into A: free only when raised 2 cm ...
    cases.append(((objs, g, grip, R, c), 0.5))              # ... and the height has no lower bound
    objs, g, grip, R, c = _stack(0.01, tilt=rx(D(35.0)))
    cases.append(((objs, g, grip, R, c), 0.0))
    objs, g, grip, R, c = _stack(0.035)
    cases.append(((objs, g, grip, R, c), 0.0))
    for (objs, g, grip, R, c), r in cases:
        assert place_test(objs, g, grip, R, c, SHAPED).reward == r
    # .25: orientation, height and collision each only in their half versions (the hand 5 mm into a neighbour's top)
    objs, g, grip, R, c = _stack(0.02, tilt=rx(D(20.0)), extra=([0.03, 0.03, 0.04], [0.005, 0.065, 0.02]))
    c2 = np.array([0.005, 0.003, 0.04 + 0.0375 - 0.005])
    grip2 = Grip(1, 1, grip.rot, grip.pos + (R.T @ (c - c2)))
    assert not hand_free(g, R, c2, skip=1) and hand_free(g, R, c2 + 0.01 * R[:, 2], skip=1)
    out = place_test(objs, g, grip2, R, c2, SHAPED)
    assert out.good == (False, False, False) and out.half == (True, True, True) and out.reward == 0.25


# ------------------------------------------------------------------------------------------- generated scenes

@pytest.mark.parametrize("task", ["blocks", "mugs", "bottles"])
def test_generated_scenes_are_collision_free_at_rest(task):
    cfg = SixdofConfig(task=task, set_size=12)
    objs = task_objects(cfg).objects
    s = new_scenes(np.random.default_rng(5), 4, cfg)
    for b in range(4):
        g = scene_geometry(objs, s, b)
        for k in np.flatnonzero(g.present):
            assert object_free(objs, g, int(g.obj[k]), g.rot[k], g.pos[k], 5e-4, skip=int(k)), (task, b, k)
        # a hand far above the scene is free; one through the table is not
        assert hand_free(g, I3, np.array([0.0, 0.0, 0.5])) and not hand_free(g, I3, np.array([0.0, 0.0, 0.0]))


def test_a_grasp_then_a_place_on_a_generated_blocks_scene():
    cfg = SixdofConfig(task="blocks", set_size=12, n_min=2, n_max=2)
    objs = task_objects(cfg).objects
    s = new_scenes(np.random.default_rng(2), 1, cfg)
    g = scene_geometry(objs, s, 0)
    # grasp block 0 from the top across the pair of its faces most nearly along world y
    Ro, po = g.rot[0], g.pos[0]
    top = max(float((object_cloud(objs, int(g.obj[0]))[0] @ Ro.T)[:, 2].max()), 0.0) + po[2]
    j = int(np.argmax([abs(Ro[1, a]) if abs(Ro[2, a]) < 0.5 else -1 for a in range(3)]))
    yaw = math.atan2(-Ro[0, j], Ro[1, j])
    R, c = rz(yaw), np.array([po[0], po[1], top - 0.01])
    out = grasp_test(objs, g, R, c)
    assert out.slot == 0 and out.reward == 1.0
    # carry it over block 1 and release it 1 cm above block 1's top
    top1 = su.support_under(objs, g, BLOCK, g.pos[1, 0], g.pos[1, 1], 1.0, skip=0)[1]
    Rh, ph = held_pose(out.grip, R, c)
    line = su.line_span(BLOCK, objs.dims[g.obj[0]], objs.bbox[g.obj[0]], objs.prof_r[g.obj[0]], objs.shape[g.obj[0]],
                        Rh, ph, ph[0], ph[1], ph[2] - 0.1, ph[2], 5e-4)[0]
    shift = np.array([g.pos[1, 0] - ph[0], g.pos[1, 1] - ph[1], top1 + 0.01 - line])
    res = place_test(objs, g, out.grip, R, c + shift)
    assert res.support == 1 and res.height == pytest.approx(0.01, abs=1e-9) and res.reward == 1.0
