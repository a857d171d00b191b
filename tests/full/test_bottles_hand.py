"""The 6-DoF hand boxes and the authors' point-cloud grasp rule, against hand-built tolerances and slow twins.

Clouds come from a small analytic cylinder sampler defined here (side rings + cap rings, ~2 mm
spacing, outward normals); the closed-form cases are in docs/bottles-grasp.md.
"""
import math

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from hsa_full.core.rotations import rx, ry, rz
from hsa_full.objects import hand
from hsa_full.objects.hand import (CLOSING, CONTACT_WIDTH, FINGER_L, FINGER_R, GRASP_CONE, HAND_BOXES,
                                   MAX_ANTIPODAL_DIST, PALM, antipodal, count_in_closing, hand_collides, to_hand)

TINY = 1e-9
RULE = (GRASP_CONE, CONTACT_WIDTH, MAX_ANTIPODAL_DIST)
NO_TABLE = -10.0
SPACING = 0.002


def cylinder(r, h, spacing=SPACING, phase=0.0):
    """Surface points and outward normals of a cylinder, axis z, centred on the origin.

    Side: rings of ``4k`` points (angle ``phase + 2 pi i / 4k``, so ``phase=0`` puts samples exactly on
    +-x and +-y) every ``spacing`` in z; caps: concentric rings ``spacing`` apart plus the centre.
    """
    nring = 4 * math.ceil(2 * math.pi * r / spacing / 4)
    a = phase + 2 * math.pi * np.arange(nring) / nring
    ring = np.stack([np.cos(a), np.sin(a), np.zeros(nring)], axis=1)
    zs = np.linspace(-h / 2, h / 2, math.ceil(h / spacing) + 1)
    side = (r * ring[None] + zs[:, None, None] * np.array([0.0, 0.0, 1.0])).reshape(-1, 3)
    cap = [np.zeros((1, 3))]
    for rr in np.arange(spacing, r + 1e-12, spacing):
        m = max(6, math.ceil(2 * math.pi * rr / spacing))
        b = 2 * math.pi * np.arange(m) / m
        cap.append(np.stack([rr * np.cos(b), rr * np.sin(b), np.zeros(m)], axis=1))
    cap = np.concatenate(cap)
    pts = np.concatenate([side, cap + [0, 0, h / 2], cap - [0, 0, h / 2]])
    nrm = np.concatenate([np.tile(ring, (len(zs), 1)), np.tile([0.0, 0.0, 1.0], (len(cap), 1)),
                          np.tile([0.0, 0.0, -1.0], (len(cap), 1))])
    return pts, nrm


def place(cloud, Q, t):
    """The cloud rotated by ``Q`` and moved to ``t``."""
    p, n = cloud
    return p @ Q.T + t, n @ Q.T


def ring_step(r, spacing=SPACING):
    return 2 * math.pi / (4 * math.ceil(2 * math.pi * r / spacing / 4))


UPRIGHT = cylinder(0.03, 0.12)
LYING = cylinder(0.03, 0.15)


# --------------------------------------------------------------------------------------------- constants

def test_boxes_and_closing_region_constants():
    assert HAND_BOXES.shape == (3, 2, 3) and HAND_BOXES.dtype == np.float64
    assert np.array_equal(HAND_BOXES, np.stack([PALM, FINGER_L, FINGER_R]))
    assert FINGER_L[0, 1] + FINGER_L[1, 1] == pytest.approx(-CLOSING[1])      # inner finger faces bound y
    assert FINGER_R[0, 1] - FINGER_R[1, 1] == pytest.approx(CLOSING[1])
    assert PALM[0, 2] - PALM[1, 2] == pytest.approx(CLOSING[2])               # palm face bounds +z
    assert FINGER_R[0, 2] - FINGER_R[1, 2] == pytest.approx(-CLOSING[2])      # fingertips at -0.0375
    assert GRASP_CONE == pytest.approx(math.radians(15)) and CONTACT_WIDTH == MAX_ANTIPODAL_DIST == 0.01


def test_rotation_helpers_and_to_hand():
    for f in (rx, ry, rz):
        Q = f(0.7)
        assert np.allclose(Q @ Q.T, np.eye(3)) and np.linalg.det(Q) == pytest.approx(1.0)
    assert np.allclose(rz(math.pi / 2) @ [1, 0, 0], [0, 1, 0]) and np.allclose(ry(math.pi / 2) @ [0, 0, 1], [1, 0, 0])
    assert np.allclose(rx(math.pi / 2) @ [0, 1, 0], [0, 0, 1])
    rng = np.random.default_rng(0)
    p, c, R = rng.normal(size=(50, 3)), rng.normal(size=3), rz(0.3) @ ry(-1.1) @ rx(2.0)
    assert np.allclose(to_hand(p, R, c), (p - c) @ R)
    assert np.allclose(c + to_hand(p, R, c) @ R.T, p)


# --------------------------------------------------------------------------------------------- 1. collisions

def _face_cases():
    """(hand-frame point, collides) just inside / just outside every face of every box."""
    cases = []
    for b, (centre, half) in enumerate(HAND_BOXES):
        for j in range(3):
            for s in (-1.0, 1.0):
                e = np.zeros(3)
                e[j] = s
                cases.append((centre + (half - TINY) * e, True))
                if b > 0 and j == 2 and s > 0:
                    continue        # a finger's top face adjoins the palm: just above it is inside the palm
                cases.append((centre + (half + TINY) * e, False))
    return cases


POSES = [(np.eye(3), np.zeros(3)), (rz(0.7), np.array([0.1, -0.2, 0.3])), (rz(-2.1), np.array([0.0, 0.05, 0.2])),
         (ry(-math.pi / 2), np.array([-0.3, 0.1, 0.15])), (rz(0.3) @ ry(0.8) @ rx(-0.4), np.array([0.2, 0.2, 0.4]))]


@pytest.mark.parametrize("R,c", POSES)
def test_points_just_inside_and_just_outside_each_box(R, c):
    for q, want in _face_cases():
        assert hand_collides((c + R @ q)[None], R, c, NO_TABLE) == want, (q, want)
    inner = [(0.0, 0.0, 0.0), (0.0, 0.0425 - TINY, 0.0), (0.0, -0.0425 + TINY, 0.0), (0.0, 0.0, 0.0375 - TINY),
             (0.004, 0.04, -0.0374), (0.0, 0.0475, -0.0375 - TINY)]
    assert not hand_collides(c + np.array(inner) @ R.T, R, c, NO_TABLE)       # closing region, under a fingertip
    many = np.concatenate([c + np.array(inner) @ R.T, (c + R @ [0.0, 0.05, 0.0])[None]])
    assert hand_collides(many, R, c, NO_TABLE)                                 # one point in a finger suffices


def test_faces_exactly_touching_are_not_collisions():
    I, o = np.eye(3), np.zeros(3)
    for q in ([0.0, 0.0425, 0.0], [0.0, -0.0525, 0.0], [0.005, 0.0475, 0.0], [0.0, 0.0, 0.0475], [0.0, 0.0, 0.0375],
              [0.0, 0.0475, -0.0375]):
        assert not hand_collides(np.array([q]), I, o, NO_TABLE)


@pytest.mark.parametrize("theta", [0.0, 0.9, -2.5])
def test_top_down_fingertips_against_the_table(theta):
    empty, table = np.zeros((0, 3)), 0.1
    assert not hand_collides(empty, rz(theta), np.array([0.2, 0.0, table + 0.0375 + TINY]), table)
    assert hand_collides(empty, rz(theta), np.array([0.2, 0.0, table + 0.0375 - TINY]), table)


def test_side_approach_against_the_table():
    R, empty = ry(-math.pi / 2), np.zeros((0, 3))          # approach +x world, hand x = world up
    assert np.allclose(R[:, 2], [-1, 0, 0]) and np.allclose(R[:, 0], [0, 0, 1])
    assert not hand_collides(empty, R, np.array([0.0, 0.0, 0.005 + TINY]), 0.0)     # boxes are 1 cm thick
    assert hand_collides(empty, R, np.array([0.0, 0.0, 0.005 - TINY]), 0.0)
    # the palm is behind the centre (world -x): a point 4.25 cm behind it collides, one in front does not
    c = np.array([0.0, 0.0, 0.05])
    assert hand_collides(np.array([[-0.0425, 0.0, 0.05]]), R, c, 0.0)
    assert not hand_collides(np.array([[0.0425, 0.0, 0.05]]), R, c, 0.0)


@pytest.mark.parametrize("seed", range(5))
def test_tilted_hand_lowest_corner(seed):
    rng = np.random.default_rng(seed)
    R = rz(rng.uniform(-3, 3)) @ ry(rng.uniform(-1.5, 1.5)) @ rx(rng.uniform(-3, 3))
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], float)
    corners = np.concatenate([ctr + signs * half for ctr, half in HAND_BOXES])  # (24, 3) hand frame
    low = (corners @ R.T)[:, 2].min()                                           # lowest corner below the centre
    empty = np.zeros((0, 3))
    assert not hand_collides(empty, R, np.array([0.0, 0.0, -low + TINY]), 0.0)
    assert hand_collides(empty, R, np.array([0.0, 0.0, -low - TINY]), 0.0)


# --------------------------------------------------------------------------------------------- 2. upright cylinder

def test_upright_cylinder_at_mid_height_is_antipodal_for_every_yaw():
    p, n = place(UPRIGHT, np.eye(3), [0.0, 0.0, 0.06])                   # on the table, 12 cm tall
    for theta in np.linspace(-math.pi, math.pi, 13):
        R, c = rz(theta), np.array([0.0, 0.0, 0.06])
        assert count_in_closing(p, R, c) > 0 and antipodal(p, n, R, c, *RULE)
        assert hand_collides(p, R, c, 0.0)                                # ... but the palm sits in the body


@pytest.mark.parametrize("theta", [0.0, 0.5, 2.0])
def test_short_upright_cylinder_full_grasp(theta):
    p, n = place(cylinder(0.03, 0.07), np.eye(3), [0.0, 0.0, 0.035])
    R, c = rz(theta), np.array([0.0, 0.0, 0.04])                          # palm above the top, tips above table
    assert not hand_collides(p, R, c, 0.0) and antipodal(p, n, R, c, *RULE)


D_STAR = CLOSING[0] + 0.03 * math.sin(GRASP_CONE)     # 12.76 mm: offset along hand x where it stops passing


@pytest.mark.parametrize("theta", [0.0, 0.4, -1.3, 2.9])
@pytest.mark.parametrize("d,ok", [(0.0, True), (0.008, True), (-0.008, True), (0.010, True), (-0.010, True),
                                  (D_STAR + 1e-4, False), (-D_STAR - 1e-4, False), (0.016, False), (0.03, False),
                                  (0.036, False)])
def test_upright_offset_along_hand_x(theta, d, ok):
    # True needs a sample at angle asin((|d| - 5 mm)/r) .. 15 deg from the closing direction; at 10 mm that window
    # (9.6 .. 15 deg) is wider than the 3.75 deg ring step, whatever the yaw. Beyond D_STAR no cropped normal is
    # within 15 deg of +-y, whatever the sampling.
    p, n = place(UPRIGHT, np.eye(3), [0.0, 0.0, 0.06])
    R = rz(theta)
    c = np.array([0.0, 0.0, 0.06]) + d * R[:, 0]
    assert antipodal(p, n, R, c, *RULE) == ok


def test_upright_offset_boundary_on_a_dense_ring():
    # 0.1 deg ring steps: the pass/fail flip sits within 0.1 mm below the closed form D_STAR
    r, m = 0.03, 3600
    a = 2 * math.pi * np.arange(m) / m + 0.123
    ring = np.stack([np.cos(a), np.sin(a), np.zeros(m)], axis=1)
    p = np.concatenate([r * ring + [0, 0, z] for z in (-0.01, 0.0, 0.01)])
    n = np.tile(ring, (3, 1))
    R = rz(0.0)
    assert antipodal(p, n, R, np.array([D_STAR - 1e-4, 0.0, 0.0]), *RULE)
    assert not antipodal(p, n, R, np.array([D_STAR + 1e-5, 0.0, 0.0]), *RULE)


@pytest.mark.parametrize("r,collides", [(0.045, True), (0.0425 + 5e-4, True), (0.0425 - 5e-4, False), (0.04, False)])
def test_diameter_limit_of_the_open_hand(r, collides):
    # a 9 cm body cannot enter the 8.5 cm gap: the centred hand hits it at every yaw and height
    p, n = place(cylinder(r, 0.07), np.eye(3), [0.0, 0.0, 0.035])
    for theta in np.linspace(0.0, math.pi, 25):
        for cz in (0.04, 0.05):
            R, c = rz(theta), np.array([0.0, 0.0, cz])
            assert hand_collides(p, R, c, 0.0) == collides
            if not collides:
                assert antipodal(p, n, R, c, *RULE)


# --------------------------------------------------------------------------------------------- 3. lying cylinder

@pytest.mark.parametrize("phase", [0.0, 0.5])
@pytest.mark.parametrize("theta", [0.0, 1.0])
@pytest.mark.parametrize("psi,ok", [(0.0, True), (10.0, True), (14.0, True), (-14.0, True), (16.0, False),
                                    (-16.0, False), (30.0, False)])
def test_lying_cylinder_yaw_error(phase, theta, psi, ok):
    # body normals at the extreme hand y have n_y = cos(psi): passes iff |psi| <= 15 deg, less the sampling
    # error: with samples on the +-y generator lines (phase 0) the flip is at 15.00 deg, with them half a ring
    # step (1.875 deg) off it is at 14.89 deg; 14 and 16 deg are clear of both.
    r = 0.03
    cloud = cylinder(r, 0.15, phase=phase * ring_step(r))
    p, n = place(cloud, rz(theta + math.radians(psi)) @ ry(math.pi / 2), [0.0, 0.0, r])
    R, c = rz(theta), np.array([0.0, 0.0, r])
    assert antipodal(p, n, R, c, *RULE) == ok


@pytest.mark.parametrize("phase,lo,hi", [(0.0, 14.99, 15.01), (0.5, 14.88, 14.90)])
def test_lying_cylinder_boundary_location(phase, lo, hi):
    r = 0.03
    cloud = cylinder(r, 0.15, phase=phase * ring_step(r))
    c = np.array([0.0, 0.0, r])
    res = [antipodal(*place(cloud, rz(math.radians(psi)) @ ry(math.pi / 2), c), np.eye(3), c, *RULE)
           for psi in (lo, hi)]
    assert res == [True, False]
    assert math.degrees(math.acos(math.cos(GRASP_CONE) / math.cos(ring_step(r) / 2))) == pytest.approx(14.89, abs=0.01)


# --------------------------------------------------------------------------------------------- 4. twins

def naive_count(p, R, c):
    return int(np.all(np.abs((p - c) @ R) <= CLOSING, axis=1).sum())


def naive_antipodal(p, n, R, c, cone=GRASP_CONE, width=CONTACT_WIDTH, max_dist=MAX_ANTIPODAL_DIST):
    """The rule written literally: crop, extreme-y bands, cone tests, nearest left contact by k-d tree."""
    q, nh = (p - c) @ R, n @ R
    keep = np.all(np.abs(q) <= CLOSING, axis=1)
    if not keep.any():
        return False
    q, nh = q[keep], nh[keep]
    ymin, ymax = q[:, 1].min(), q[:, 1].max()
    left = (q[:, 1] <= ymin + width) & (-nh[:, 1] >= math.cos(cone))
    right = (q[:, 1] >= ymax - width) & (nh[:, 1] >= math.cos(cone))
    if not left.any() or not right.any():
        return False
    dist, _ = cKDTree(q[left][:, [0, 2]]).query(q[right][:, [0, 2]])
    return bool((dist < max_dist).any())


angle = st.floats(-math.pi, math.pi, allow_nan=False)


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), a=angle, b=angle, g=angle, m=st.integers(0, 400))
def test_count_in_closing_matches_numpy(seed, a, b, g, m):
    rng = np.random.default_rng(seed)
    R, c = rz(a) @ ry(b) @ rx(g), rng.uniform(-0.5, 0.5, 3)
    p = c + rng.uniform(-0.06, 0.06, (m, 3))
    assert count_in_closing(p, R, c) == naive_count(p, R, c)


def test_count_in_closing_is_closed_on_the_faces():
    grid = np.array(np.meshgrid(*[[-h - TINY, -h, 0.0, h, h + TINY] for h in CLOSING])).reshape(3, -1).T
    inside = np.all(np.abs(grid) <= CLOSING, axis=1)
    assert count_in_closing(grid, np.eye(3), np.zeros(3)) == inside.sum() == 27
    assert naive_count(grid, np.eye(3), np.zeros(3)) == 27


def _random_pose(rng_or_draw):
    """A hand pose near the upright or lying cylinder (centred on the origin), from five uniforms."""
    yaw, tilt, roll, off, lying = rng_or_draw
    cloud = LYING if lying else UPRIGHT
    Q = ry(math.pi / 2) if lying else np.eye(3)
    R = rz(yaw) @ rx(tilt) @ ry(roll)
    return place(cloud, Q, np.zeros(3)), R, np.asarray(off)


@settings(max_examples=50, deadline=None)
@given(yaw=angle, tilt=st.floats(-0.6, 0.6), roll=st.floats(-0.6, 0.6),
       off=st.tuples(*[st.floats(-0.03, 0.03)] * 3), lying=st.booleans())
def test_antipodal_matches_the_literal_rule(yaw, tilt, roll, off, lying):
    (p, n), R, c = _random_pose((yaw, tilt, roll, off, lying))
    got = antipodal(p, n, R, c, *RULE)
    event(f"antipodal={got}")
    assert got == naive_antipodal(p, n, R, c)


def test_random_poses_give_both_outcomes():
    rng = np.random.default_rng(1)
    res = []
    for _ in range(120):
        draw = (rng.uniform(-math.pi, math.pi), rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6),
                rng.uniform(-0.03, 0.03, 3), bool(rng.integers(2)))
        (p, n), R, c = _random_pose(draw)
        got = antipodal(p, n, R, c, *RULE)
        assert got == naive_antipodal(p, n, R, c)
        res.append(got)
    assert 0.1 < np.mean(res) < 0.9


def test_twin_agrees_with_other_constants():
    (p, n), R, c = _random_pose((0.3, 0.1, -0.2, (0.004, 0.0, 0.01), False))
    for cone, width, dist in [(math.radians(10), 0.01, 0.01), (math.radians(30), 0.005, 0.002), (0.5, 0.02, 0.0)]:
        assert antipodal(p, n, R, c, cone, width, dist) == naive_antipodal(p, n, R, c, cone, width, dist)


# --------------------------------------------------------------------------------------------- 5. degenerate

def test_empty_clouds():
    e, R, c = np.zeros((0, 3)), rz(0.2), np.array([0.0, 0.0, 0.5])
    assert to_hand(e, R, c).shape == (0, 3)
    assert not hand_collides(e, R, c, 0.0) and hand_collides(e, R, c, 1.0)   # the table still counts
    assert count_in_closing(e, R, c) == 0
    assert not antipodal(e, e, R, c, *RULE)


def test_no_points_in_the_region_or_one_sided_contacts():
    p, n = UPRIGHT
    R = rz(0.0)
    assert not antipodal(p, n, R, np.array([0.0, 0.0, 1.0]), *RULE)            # far away: nothing cropped
    one = np.array([[0.0, -0.02, 0.0]]), np.array([[0.0, -1.0, 0.0]])
    assert not antipodal(*one, R, np.zeros(3), *RULE)                          # a left contact, no right one
    pair = np.array([[0.0, -0.02, 0.0], [0.0, 0.02, 0.0]]), np.array([[0.0, -1.0, 0.0], [0.0, 1.0, 0.0]])
    assert antipodal(*pair, R, np.zeros(3), *RULE)
    far = np.array([[0.0, -0.02, -0.006], [0.0, 0.02, 0.006]]), pair[1]        # 1.2 cm apart in z
    assert not antipodal(*far, R, np.zeros(3), *RULE)
