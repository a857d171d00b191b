"""Bottles on coasters: scenes, clouds, height maps, the grasp and place rules at their tolerances, the expert."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hsa_full.core.rotations import ry, rz

from hsa_full.bottles.config import BottlesConfig
from hsa_full.bottles.expert import Expert, nearest_angle
from hsa_full.bottles.scene import cloud_heightmap, new_scenes
from hsa_full.bottles.world import PLACE_ROTATIONS, BottlesBatch, centre_in_hand
from hsa_full.objects import hand
from hsa_full.objects.footprints import box_corners, footprint, footprint_rect, overlap

CFG = BottlesConfig(set_size=4)
BOTTLE, COASTER, COASTER2 = 0, 4, 5          # round bottle (Rb 1.72 cm, H 14.4 cm); coasters r 5.9, 6.0 cm
FAR = (-0.15, -0.15)


def lying(psi: float, xy=(0.0, 0.0), w=None, k=BOTTLE):
    """Rotation and position of bottle ``k`` lying with its axis (neck) along yaw ``psi``, resting on the table."""
    R = rz(psi) @ ry(math.pi / 2)
    bb = (w.objects.bbox[k] if w is not None else None)
    z = -(box_corners(bb) @ R.T)[:, 2].min()
    return R, np.array([xy[0], xy[1], z])


def world_with(slots, cfg=CFG):
    w = BottlesBatch(1, world=cfg)
    w.arrange(0, [s(w) if callable(s) else s for s in slots])
    return w


def coaster(k, xy):
    return lambda w: (k, np.eye(3), [xy[0], xy[1], -w.objects.bbox[k, 2, 0]])


def lying_slot(psi, xy=(0.0, 0.0), k=BOTTLE):
    return lambda w: (k, *lying(psi, xy, w, k))


def body_grasp_centre(w, psi, along=-0.03):
    """Hand centre over the lying bottle's axis ``along`` m from its origin (inside its cylindrical body)."""
    R, p = lying(psi, w=w)
    q = p + along * R[:, 2]
    return np.array([q[0], q[1], max(q[2] + 0.005, 0.0395)])


# ---------------------------------------------------------------------------------------- scenes
def test_scenes_are_seeded_and_follow_the_authors_rules():
    cfg = BottlesConfig(set_size=40, n_clutter=3)
    a, b = new_scenes(np.random.default_rng(5), 100, cfg), new_scenes(np.random.default_rng(5), 100, cfg)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    bottles = a["rot"][:, :2]
    upright = bottles[..., 2, 2] > 0.999
    lying_ = np.abs(bottles[..., 2, 2]) < 1e-9
    assert (upright | lying_).all()                                  # never tilted, never upside down
    assert 0.22 < upright.mean() < 0.45                              # p = 1/3 (200 bottles)
    w = BottlesBatch(100, world=cfg)
    w.scenes = a
    for s in range(100):
        w._cloud(s)
        for k in range(cfg.n_objects):
            if a["present"][s, k]:
                pts = w._points(s, k)[0]
                assert pts[:, 2].min() == pytest.approx(0.0, abs=1e-12)    # resting on the table top
                assert np.abs(a["pos"][s, k, :2]).max() <= 0.18
        assert len(set(a["obj"][s, :2])) == 2 and len(set(a["obj"][s, 2:4])) == 2   # without replacement
    # kept clutter blocks overlap no earlier object's footprint
    o = w.objects
    for s in range(100):
        polys = []
        for k in range(cfg.n_objects):
            yaw = math.atan2(a["rot"][s, k, 1, 0], a["rot"][s, k, 0, 0]) if k >= 4 else None
            if k < 2:     # bottles: the yaw of Rz(r3) Ry Rz(r1) is not recoverable this way; use the sampler's rule
                continue
            rect, _ = footprint(o.bbox[a["obj"][s, k]], a["rot"][s, k], yaw or 0.0)
            poly = footprint_rect(a["pos"][s, k, :2], rect, yaw or 0.0)
            if k >= 4 and a["present"][s, k]:
                assert not any(overlap(poly, q) for q in polys)
            if a["present"][s, k]:
                polys.append(poly)
    assert (~a["present"][:, 4:]).any()                              # some blocks were dropped


def test_footprint_overlap_is_the_separating_axis_test():
    sq = footprint_rect(np.zeros(2), np.array([-0.01, 0.01, -0.01, 0.01]), 0.0)
    assert overlap(sq, sq + [0.019, 0.0]) and not overlap(sq, sq + [0.0201, 0.0])
    diamond = footprint_rect(np.array([0.0241, 0.0]), np.array([-0.01, 0.01, -0.01, 0.01]), math.pi / 4)  # reaches x = 0.01
    assert overlap(sq, diamond - [0.001, 0.0]) and not overlap(sq, diamond + [0.0001, 0.0])


def test_bad_configs_raise():
    for changes in ({"n_clutter": -1}, {"families": ("jug",)}, {"n_bottles": 0}, {"coaster_radius": (0.06, 0.04)},
                    {"p_upright": 1.5}, {"families": ()}):
        with pytest.raises(ValueError):
            BottlesConfig(**changes)
    with pytest.raises(ValueError, match="raise set_size"):
        BottlesBatch(1, world=BottlesConfig(set_size=2, n_clutter=3))
    with pytest.raises(ValueError, match="orientation level"):
        BottlesBatch(1, levels="L123")


# ----------------------------------------------------------------------------------- height maps
def test_heightmap_pixels_table_value_dilation_and_yaw():
    P, W, D = 8, 0.08, 0.1
    cloud = np.array([[0.0125, -0.0275, 0.02], [0.5, 0.0, 0.0], [0.0, 0.0, 0.2]])
    out = np.zeros((P, P), np.float32)
    cloud_heightmap(cloud, 3, 0.0, 0.0, 0.0, 0.0, W, D, -0.05, out)
    # the table at the crop's bottom face reads 0; the point at x = 1.25 cm, y = -2.75 cm lands in pixel (5, 1)
    i, j = int((0.0125 + 0.04) / 0.01), int((-0.0275 + 0.04) / 0.01)
    assert (i, j) == (5, 1)
    assert out[i, j] == pytest.approx(0.7)                 # (z + D/2) / D
    assert out[i - 1:i + 2, j - 1:j + 2].min() == pytest.approx(0.7)   # 3 x 3 maximum filter
    assert out[0, 7] == 0.0 and out.max() == pytest.approx(0.7)       # far points are cropped away
    cloud_heightmap(cloud, 3, 0.0, 0.0, 0.0, 0.0, W, D, 0.0, out)
    assert out[0, 7] == pytest.approx(0.5)                 # the table drawn at the crop centre's height
    cloud_heightmap(cloud[:1], 1, 0.0, 0.0, 0.0, math.pi / 2, W, D, -0.05, out)
    # turned by 90 degrees: the crop's x axis is world y, its y axis world -x
    assert out[int((-0.0275 + 0.04) / 0.01), int((-0.0125 + 0.04) / 0.01)] == pytest.approx(0.7)


def test_images_and_time_plane():
    w = BottlesBatch(2, world=CFG)
    w.reset(np.random.default_rng(0))
    assert w.images.shape == (2, 3, 48, 48) and w.images.dtype == np.float32
    times = []
    while not w.done.all():
        times.append(float(w.images[0, 2, 0, 0]))
        w.step(np.zeros(2, np.int64))
    assert times[::4] == [1.0, 0.75, 0.5, 0.25] and times[:4] == [1.0] * 4
    assert w.images[:, 2].max() == 0.0                     # terminal: no time left


# ---------------------------------------------------------------------------------------- grasps
@pytest.mark.parametrize("psi", [0.3, -1.2])
def test_lying_bottle_grasp_within_the_friction_cone(psi):
    w = world_with([lying_slot(psi), (1, np.eye(3), [FAR[0], FAR[1], 0.0931]), coaster(COASTER, (0.1, 0.1)),
                    coaster(COASTER2, (-0.1, 0.1))])
    c = body_grasp_centre(w, psi)
    n0 = int(w.cloud_count[0])
    for err, ok in ((math.radians(12), True), (math.radians(-12), True), (math.radians(18), False),
                    (math.radians(-18), False), (math.pi / 2, False)):
        assert (w.grasp_check(0, rz(psi + err), c) == 0) == ok, err
    assert w.grasp(0, psi, c) == 1.0
    assert w.held[0] == 0 and w.grasped[0] == 1 and not w.scenes["present"][0, 0]
    assert w.cloud_count[0] == n0 - int(np.diff(w.objects.start)[BOTTLE])
    assert w.images[0, 1].max() > w.images[0, 1].min()    # the hand-contents image shows the bottle
    # the snap: axis on hand x, crossing the hand's centre line
    R, p = w.grip_rot[0], w.grip_pos[0]
    assert abs(abs(R[0, 2]) - 1) < 1e-9 and abs(p[1]) < 1e-9


def test_failed_grasps_change_nothing():
    w = world_with([lying_slot(0.0), (1, np.eye(3), [FAR[0], FAR[1], 0.0931]), coaster(COASTER, (0.1, 0.1)),
                    coaster(COASTER2, (-0.1, 0.1))])
    c = body_grasp_centre(w, 0.0)
    before = {k: v.copy() for k, v in w.scenes.items()}
    assert w.grasp(0, 0.0, c - [0, 0, 0.003 + c[2] - 0.0375]) == 0.0   # fingertips below the table
    assert w.grasp(0, 0.0, c + [0.0, 0.03, 0.0]) == 0.0                 # a finger inside the bottle
    assert w.grasp(0, 0.0, [0.1, -0.1, 0.05]) == 0.0                    # nothing in the hand
    assert w.held[0] == -1 and w.grasped[0] == 0
    assert w.tally["grasp"] == {"attempts": 3, "held": 0, "collision": 2, "not_one_bottle": 1, "antipodal_failed": 0,
                                "too_low": 0, "from_coaster": 0}
    assert all(np.array_equal(before[k], w.scenes[k]) for k in before)


def test_exactly_one_bottle_in_the_closing_region():
    # two lying bottles side by side along their axes: a hand across both holds neither
    w = world_with([lying_slot(0.0, (0.0, 0.0)), lying_slot(0.0, (0.0, 0.0366), k=3), coaster(COASTER, (0.1, 0.1)),
                    coaster(COASTER2, (-0.1, 0.1))])
    R = rz(math.pi / 2)
    c = np.array([0.0, 0.0183, 0.04])
    assert hand.count_in_closing(w._points(0, 0)[0], R, c) > 0 and hand.count_in_closing(w._points(0, 1)[0], R, c) > 0
    assert w.grasp_check(0, R, c) == -1


def test_too_low_grasp_holds_the_bottle_for_no_reward():
    w = world_with([lying_slot(0.0), (1, np.eye(3), [FAR[0], FAR[1], 0.0931]), coaster(COASTER, (0.1, 0.1)),
                    coaster(COASTER2, (-0.1, 0.1))])
    zmin = w.objects.bbox[BOTTLE, 2, 0]
    assert w.too_low(0, 0, body_grasp_centre(w, 0.0, along=zmin + 0.0399))
    assert not w.too_low(0, 0, body_grasp_centre(w, 0.0, along=zmin + 0.0401))
    assert w.grasp(0, 0.0, body_grasp_centre(w, 0.0, along=zmin + 0.02)) == 0.0
    assert w.held[0] == 0 and w.grasped[0] == 1
    assert w.tally["grasp"]["held"] == w.tally["grasp"]["too_low"] == 1


def test_grasping_a_placed_bottle_costs_one_and_frees_its_coaster():
    w = world_with([lying_slot(0.0), (1, np.eye(3), [FAR[0], FAR[1], 0.0931]), coaster(COASTER, (0.1, 0.1)),
                    coaster(COASTER2, (-0.1, 0.1))])
    w.scenes["link"][0, [0, 2]] = 2, 0
    w.placed_count[0] = 1
    assert w.grasp(0, 0.0, body_grasp_centre(w, 0.0)) == -1.0
    assert w.scenes["link"][0].tolist() == [-1, -1, -1, -1] and w.placed_count[0] == 0
    assert w.tally["grasp"]["held"] == w.tally["grasp"]["from_coaster"] == 1


# ---------------------------------------------------------------------------------------- places
def _held(psi=0.0):
    w = world_with([lying_slot(psi), (1, np.eye(3), [FAR[0], FAR[1], 0.0931]), coaster(COASTER, (0.1, 0.1)),
                    coaster(COASTER2, (-0.1, 0.1))])
    assert w.grasp(0, psi, body_grasp_centre(w, psi)) == 1.0
    up = [r for r, Rp in enumerate(PLACE_ROTATIONS) if (Rp @ w.grip_rot[0])[2, 2] > 0.999]
    assert len(up) == 1                                   # one side rotation stands this bottle upright
    return w, up[0]


def _release(w, r, dxy=(0.0, 0.0), dz=0.0, j=2):
    """Hand centre releasing the held bottle with its origin at coaster ``j`` + dxy, bottom at its top + dz."""
    o, s = w.objects, w.scenes
    top = s["pos"][0, j, 2] + o.bbox[s["obj"][0, j], 2, 1]
    target = np.array([s["pos"][0, j, 0] + dxy[0], s["pos"][0, j, 1] + dxy[1], top + dz - o.bbox[BOTTLE, 2, 0]])
    return target - PLACE_ROTATIONS[r] @ w.grip_pos[0]


def test_place_upright_on_a_free_coaster_settles_there():
    w, r = _held()
    assert w.place(0, r, _release(w, r, dz=0.015)) == 1.0
    s, o = w.scenes, w.objects
    assert s["present"][0, 0] and s["link"][0, 0] == 2 and s["link"][0, 2] == 0 and w.placed_count[0] == 1
    assert s["rot"][0, 0, 2, 2] == pytest.approx(1.0)
    bottom = s["pos"][0, 0, 2] + o.bbox[BOTTLE, 2, 0]
    assert bottom == pytest.approx(s["pos"][0, 2, 2] + o.bbox[COASTER, 2, 1])   # dropped onto the top
    assert w.held[0] == -1 and w.images[0, 1].max() == 0.0


def test_place_tolerances():
    rim = BottlesBatch(1, world=CFG).objects.dims[COASTER, 0] - 0.02
    for dxy, dz, ok in (((rim - 0.001, 0.0), 0.0, True), ((rim + 0.001, 0.0), 0.0, False),
                        ((0.0, -(rim - 0.001)), 0.0, True), ((0.0, 0.0), 0.0199, True), ((0.0, 0.0), 0.0201, False),
                        ((0.0, 0.0), -0.0199, True), ((0.0, 0.0), -0.0201, False)):
        w, r = _held()
        assert (w.place(0, r, _release(w, r, dxy, dz)) == 1.0) == ok, (dxy, dz)
        assert w.scenes["present"][0, 0] == ok                         # a failed place deletes the bottle
        why = "placed" if ok else ("height_failed" if dxy == (0.0, 0.0) else "off_coaster")
        assert w.tally["place"] == {"attempts": 1, "placed": 0, "tilted": 0, "off_coaster": 0, "height_failed": 0,
                                    "second_attempts": 0, "second_placed": 0, "lying_attempts": 1,
                                    "lying_placed": int(ok), why: 1}


def test_place_needs_upright_and_a_free_coaster():
    w, r = _held()
    wrong = [k for k in range(3) if k != r]
    assert w.place(0, wrong[0], _release(w, r)) == 0.0 and not w.scenes["present"][0, 0]
    assert w.tally["place"]["tilted"] == 1
    w, r = _held()
    w.scenes["link"][0, [1, 2]] = 2, 1                                  # coaster 2 holds the other bottle
    w.placed_count[0] = 1
    assert w.place(0, r, _release(w, r)) == 0.0
    assert w.tally["place"]["off_coaster"] == 1                          # an occupied coaster is not a target
    assert (w.tally["place"]["second_attempts"], w.tally["place"]["second_placed"]) == (1, 0)
    w, r = _held()
    w.scenes["link"][0, [1, 2]] = 2, 1
    w.placed_count[0] = 1
    assert w.place(0, r, _release(w, r, j=3)) == 1.0                    # the free coaster takes a second bottle
    assert (w.tally["place"]["second_attempts"], w.tally["place"]["second_placed"]) == (1, 1)
    w, r = _held()
    assert w.place(0, r, _release(w, r, j=3)) == 1.0 and w.scenes["link"][0, 0] == 3   # any free coaster
    w, _ = _held()
    w.grip_rot[0], w.grip_pos[0] = np.eye(3), (0.0, 0.0, -0.05)          # as if grasped upright from above
    assert w.place(0, 1, _release(w, 1)) == 1.0
    assert (w.tally["place"]["lying_attempts"], w.tally["place"]["lying_placed"]) == (0, 0)


def test_snap_closed_forms():
    # a lying bottle at 30 degrees to hand x, 1 cm off the hand centre line: turned onto +x, centred
    a = np.array([math.cos(0.5), math.sin(0.5), 0.0])
    z = np.array([0.0, 0.0, 1.0])
    Rh = np.column_stack([z, np.cross(a, z), a])             # the bottle's z axis is a (right-handed)
    assert np.linalg.det(Rh) == pytest.approx(1.0)
    R, p = centre_in_hand(Rh, np.array([0.004, 0.01, 0.0]), False)
    assert R[:, 2] == pytest.approx([1.0, 0.0, 0.0]) and abs(p[1]) < 1e-12
    R, p = centre_in_hand(Rh @ np.diag([-1.0, 1.0, -1.0]), np.zeros(3), False)   # axis pointing to -x stays on -x
    assert R[:, 2] == pytest.approx([-1.0, 0.0, 0.0])


# ---------------------------------------------------------------------------------------- expert
@pytest.mark.parametrize("clutter, least", [(0, 3.5), (3, 3.0)])
def test_expert_solves_scenes_from_the_action_lattice(clutter, least):
    w = BottlesBatch(16, world=BottlesConfig(set_size=60, n_clutter=clutter))
    w.reset(np.random.default_rng(11))
    ex, ret = Expert(w), np.zeros(16)
    while not w.done.all():
        ret += w.step(ex.actions())
    assert ret.mean() >= least
    assert (w.placed() == ret / 2).all()                     # every grasp it makes is rewarded, then placed


def test_nearest_angle_wraps_half_turns():
    ang = BottlesBatch(1, world=CFG).angles
    assert ang.size == 60 and ang[1] - ang[0] == pytest.approx(math.pi / 60)
    assert nearest_angle(ang, math.pi / 2 - 0.001) in (0, 59) and nearest_angle(ang, math.pi) in (29, 30)


def test_level_presets_count_the_papers_actions():
    from hsa_full.core.levels import describe, format_levels, level_preset
    lv, nr = level_preset("bottles"), level_preset("bottles404")
    assert (lv.outputs_per_decision, lv.outputs_per_place_decision, lv.n_levels, lv.image_px) == (708, 651, 4, 48)
    assert (nr.outputs_per_decision, nr.leaf_actions) == (404, 96 ** 3 * 60) == (404, 53_084_160)
    assert [lv.n_actions(i, h) for i in range(4) for h in (False, True)] == [216] * 6 + [60, 3]
    assert lv.coverage()["x"]["spacing"] == pytest.approx(0.00375) and nr.coverage()["y"]["spacing"] == pytest.approx(0.00375)
    text = format_levels(describe(lv))
    assert "708 outputs per grasp decision, 651 per place decision" in text and "3 fixed hand rotations" in text
