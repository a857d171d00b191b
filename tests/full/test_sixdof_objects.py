"""6-DoF objects (hsa_full.sixdof.objects, .rest): mug geometry, normals, inside test, seeds, resting poses."""
import math

import numpy as np
import pytest
from scipy.spatial import ConvexHull, cKDTree

from hsa_full.objects import sets as bo
from hsa_full.sixdof.objects import (BLOCK, BOTTLE, MUG, MUG_FAMILIES, N_SHAPE, NPROF, SixdofSet, block_set,
                                     bottle_set, coaster_set, extend, inside, inside_points, merge, mug_set,
                                     object_cloud, wall_thickness)
from hsa_full.sixdof.rest import CONTACT, FACE_DOWN, STARTS, is_stable, rest_poses, rest_table, settle, support_margin

FIELDS = ("kind", "family", "points", "normals", "start", "bbox", "com", "dims", "prof_r", "shape")


@pytest.fixture(scope="module")
def mugs():
    return mug_set(16, seed=0)


@pytest.fixture(scope="module")
def blocks():
    return block_set(20, seed=0)


@pytest.fixture(scope="module")
def bottles():
    return bottle_set(8, seed=0)


@pytest.fixture(scope="module")
def coasters():
    return coaster_set(6, seed=0)


def _same(a, b) -> bool:
    return all(np.array_equal(getattr(a, f), getattr(b, f)) for f in FIELDS)


def _args(s, k):
    return s.kind[k], s.dims[k], s.bbox[k], s.prof_r[k], s.shape[k]


def _ro(s, k, z):
    """Outer solid radius of mug ``k`` at object-frame heights ``z``."""
    H = s.dims[k, 2]
    return np.interp(np.asarray(z) + H / 2, np.linspace(0, H, NPROF), s.prof_r[k])


# --------------------------------------------------------------------------------- sets
def test_ranges_kinds_and_families(mugs, blocks, bottles, coasters):
    H, R = mugs.dims[:, 2], mugs.dims[:, 0]
    assert np.all(mugs.kind == MUG) and mugs.shape.shape == (16, N_SHAPE)
    assert np.all((H >= 0.06) & (H <= 0.12)) and np.ptp(H) > 0.03
    assert np.all((R >= 0.025) & (R <= 0.05)) and np.all(mugs.dims[:, 1] == R)
    assert mugs.family.tolist() == [0, 1] * 8
    assert np.all(mugs.prof_r.max(axis=1) <= R + 1e-12)
    assert np.all(blocks.kind == BLOCK) and np.all((blocks.dims >= 0.02) & (blocks.dims <= 0.07))
    assert np.ptp(blocks.dims) > 0.03
    assert np.all((coasters.dims[:, 0] >= 0.03) & (coasters.dims[:, 0] <= 0.045))
    assert np.all((coasters.dims[:, 2] >= 0.007) & (coasters.dims[:, 2] <= 0.013))
    assert np.all(bottles.kind == BOTTLE) and np.all((bottles.dims[:, 2] >= 0.1) & (bottles.dims[:, 2] <= 0.2))
    assert np.all(blocks.shape == 0) and np.all(bottles.shape == 0)
    assert set(mug_set(4, families=("barrel",)).family.tolist()) == {1}


def test_bottles_and_coasters_are_the_bottles_domain_ones():
    a, b = bottle_set(3, seed=2), bo.bottle_set(3, seed=2)
    assert all(np.array_equal(getattr(a, f), getattr(b, f)) for f in FIELDS[:-1])
    assert np.array_equal(block_set(2, side=(0.01, 0.04)).points, bo.block_set(2).points)
    assert np.array_equal(coaster_set(2, radius=(0.04, 0.06), height=(0.005, 0.02)).dims, bo.coaster_set(2).dims)


def test_deterministic_and_independent_of_n():
    a = mug_set(4, seed=3)
    assert _same(a, mug_set(4, seed=3))
    assert _same(mug_set(7, seed=3).subset(range(4)), a)
    assert not np.array_equal(mug_set(4, seed=4).dims, a.dims)
    # mug k's numbers do not depend on the other families: straight mug 0 is the same in a straight-only set
    assert np.array_equal(mug_set(1, seed=3, families=("straight",)).points, a.subset([0]).points)


def test_subset_and_merge_keep_the_shape_rows(mugs, blocks):
    s = merge(blocks, mugs, bo.coaster_set(2))
    assert isinstance(s, SixdofSet) and len(s) == 38 and s.start[-1] == s.points.shape[0]
    assert np.array_equal(s.shape[20:36], mugs.shape) and np.all(s.shape[36:] == 0)
    sub = s.subset([21, 3])
    assert isinstance(sub, SixdofSet) and sub.kind.tolist() == [MUG, BLOCK]
    assert np.array_equal(sub.shape[0], mugs.shape[1])
    assert np.array_equal(object_cloud(sub, 0)[0], object_cloud(mugs, 1)[0])
    assert _same(s.subset(np.arange(len(s)) < 20), extend(blocks))


def test_bad_input():
    for bad in (dict(families=("jug",)), dict(families=()), dict(n=0), dict(seed=-1), dict(spacing=0.0)):
        with pytest.raises(ValueError) as e:
            mug_set(**{"n": 2, **bad})
        assert "\n" not in str(e.value)
    with pytest.raises(ValueError):
        wall_thickness(block_set(1), 0)
    with pytest.raises(ValueError):
        merge()


# --------------------------------------------------------------------------------- mug geometry
def test_bbox_matches_points_and_frame(mugs):
    for k in range(len(mugs)):
        p, _ = object_cloud(mugs, k)
        assert np.array_equal(mugs.bbox[k], np.stack([p.min(axis=0), p.max(axis=0)], axis=1))
    H = mugs.dims[:, 2]
    assert np.allclose(mugs.bbox[:, 2, 0], -H / 2, atol=1e-12) and np.allclose(mugs.bbox[:, 2, 1], H / 2, atol=1e-12)
    assert np.all(mugs.bbox[:, 0, 1] > mugs.dims[:, 0] + 0.015)          # the handle sticks out on +x
    assert np.all(mugs.bbox[:, 0, 0] > -mugs.dims[:, 0] - 1e-9)          # and only there


def test_wall_and_bottom_thickness_measured_on_the_samples(mugs):
    for k in range(len(mugs)):
        p, n = object_cloud(mugs, k)
        t, b = wall_thickness(mugs, k)
        assert 0.003 <= t <= 0.006 and 0.004 <= b <= 0.008
        rho = np.hypot(p[:, 0], p[:, 1])
        band = (np.abs(p[:, 2]) < 0.002) & (p[:, 0] < 0) & (np.abs(n[:, 2]) < 0.3)     # mid-height, off the handle
        outer = band & (n[:, 0] * p[:, 0] + n[:, 1] * p[:, 1] > 0)
        inner = band & (n[:, 0] * p[:, 0] + n[:, 1] * p[:, 1] < 0)
        assert outer.sum() > 20 and inner.sum() > 20
        assert abs(np.median(rho[outer]) - np.median(rho[inner]) - t) < 3e-4
        assert abs(np.median(rho[outer]) - _ro(mugs, k, 0.0)) < 3e-4
        axis = rho < 0.005
        lo = axis & (n[:, 2] < -0.99)
        hi = axis & (n[:, 2] > 0.99) & (p[:, 2] < 0)
        assert lo.sum() > 3 and hi.sum() > 3
        assert np.allclose(p[lo, 2], -mugs.dims[k, 2] / 2) and np.allclose(p[hi, 2] - p[lo, 2].mean(), b)
        # the cavity is open: nothing on the axis above the inner bottom
        assert not np.any(axis & (p[:, 2] > -mugs.dims[k, 2] / 2 + b + 0.002))


def test_handle_present_with_a_finger_gap(mugs):
    for k in range(len(mugs)):
        p, n = object_cloud(mugs, k)
        H, R = mugs.dims[k, 2], mugs.dims[k, 0]
        rt = mugs.shape[k, 2]
        hx, hz = mugs.shape[k, 3:3 + 48], mugs.shape[k, 3 + 48:]
        # samples off the body (above the base fillet, which r_o's 64 samples cut short): the handle's
        out = (np.hypot(p[:, 0], p[:, 1]) > _ro(mugs, k, p[:, 2]) + 1e-4) & (p[:, 2] > -H / 2 + 0.006)
        assert out.sum() > 200
        assert np.all(np.abs(p[out, 1]) <= rt + 0.001)                    # (a voxel at the joint mixes both)
        assert p[out, 2].min() >= -H / 2 + 0.15 * H - rt - 1e-9 and p[out, 2].max() <= -H / 2 + 0.85 * H + rt + 1e-9
        assert abs(p[:, 0].max() - (hx.max() + rt)) < 5e-4
        j = 24                                                              # mid-way along the handle
        args = _args(mugs, k)
        assert inside(*args, hx[j], 0.0, hz[j]) and not inside(*args, hx[j] + rt + 5e-4, 0.0, hz[j])
        gap_x = 0.5 * (_ro(mugs, k, hz[j]) + hx[j] - rt)                    # between the wall and the handle
        assert hx[j] - rt - _ro(mugs, k, hz[j]) > 0.008
        assert not inside(*args, gap_x, 0.0, hz[j])
        d, _ = cKDTree(p).query([gap_x, 0.0, hz[j]])
        assert d > 0.003


@pytest.mark.parametrize("which", ["mugs", "blocks", "bottles", "coasters"])
def test_normals_unit_and_outward(which, request):
    s = request.getfixturevalue(which)
    assert np.allclose(np.linalg.norm(s.normals, axis=1), 1.0)
    fr = []
    for k in range(len(s)):
        p, n = object_cloud(s, k)
        out = ~inside_points(*_args(s, k), p + 0.001 * n)
        inn = inside_points(*_args(s, k), p - 0.001 * n)
        fr.append((out.mean(), inn.mean()))
    fr = np.array(fr)
    assert fr.min() >= 0.95 and fr.mean() >= 0.99


def test_mug_normals_face_out_of_the_wall(mugs):
    for k in range(0, len(mugs), 3):
        p, n = object_cloud(mugs, k)
        t, _ = wall_thickness(mugs, k)
        rho = np.hypot(p[:, 0], p[:, 1])
        radial = (n[:, 0] * p[:, 0] + n[:, 1] * p[:, 1]) / np.maximum(rho, 1e-12)
        mid = (np.abs(p[:, 2]) < 0.25 * mugs.dims[k, 2]) & (p[:, 0] < 0)
        ro = _ro(mugs, k, p[:, 2])
        on_out, on_in = mid & (np.abs(rho - ro) < 3e-4), mid & (np.abs(rho - ro + t) < 3e-4)
        assert np.median(radial[on_out]) > 0.99 and np.median(radial[on_in]) < -0.99
        rim = p[:, 2] > mugs.dims[k, 2] / 2 - 1e-9
        assert rim.sum() > 10 and np.all(n[rim, 2] > 0.5)


def test_mug_inside_test(mugs):
    for k in range(len(mugs)):
        args = _args(mugs, k)
        H = mugs.dims[k, 2]
        t, b = wall_thickness(mugs, k)
        for z in np.linspace(-H / 2 + b + 1e-4, H / 2 - 1e-4, 9):
            ro = _ro(mugs, k, z)
            assert not inside(*args, 0.0, 0.0, z)                          # cavity
            assert not inside(*args, -(ro - t) + 2e-4, 0.0, z)             # just inside the inner wall
            assert inside(*args, -(ro - t / 2), 0.0, z)                    # in the wall
            assert inside(*args, 0.0, ro - t / 2, z)
            assert not inside(*args, -ro - 2e-4, 0.0, z)                    # outside
        assert inside(*args, 0.0, 0.0, -H / 2 + b / 2) and not inside(*args, 0.0, 0.0, -H / 2 - 1e-6)
        assert not inside(*args, 0.0, -_ro(mugs, k, 0.0) + t / 2, H / 2 + 1e-6)
        assert not inside(*args, 0.0, 0.0, np.nan)


def test_centre_of_mass_matches_monte_carlo(mugs):
    rng = np.random.default_rng(0)
    for k in range(0, len(mugs), 4):
        box = mugs.bbox[k]
        q = rng.uniform(box[:, 0], box[:, 1], size=(300_000, 3))
        solid = q[inside_points(*_args(mugs, k), q)]
        assert np.allclose(solid.mean(axis=0), mugs.com[k], atol=8e-4)
        assert mugs.com[k, 0] > 0 and mugs.com[k, 1] == 0                  # the handle pulls it toward +x


def test_families_differ(mugs):
    for k in range(len(mugs)):
        r = mugs.prof_r[k, 4:]                                              # above the base fillet
        if MUG_FAMILIES[mugs.family[k]] == "straight":
            assert np.all(np.diff(r) >= -1e-12) and r[-1] <= 1.15 * r[0] + 1e-9
        else:
            assert r[len(r) // 2 - 4] > r[0] + 1e-3 and r[len(r) // 2 - 4] > r[-1] + 1e-3


def test_spacing_about_2mm(mugs):
    for k in range(0, len(mugs), 5):
        p, _ = object_cloud(mugs, k)
        d, _ = cKDTree(p).query(p, k=2)
        assert 0.0014 <= np.median(d[:, 1]) <= 0.0026


# --------------------------------------------------------------------------------- resting poses
def _independent_margin(p: np.ndarray, com: np.ndarray, R: np.ndarray) -> float:
    """COM foot inside the support polygon (scipy hull of the touching samples): min of the hull's facet distances."""
    q = p @ R.T
    c = R @ com
    touch = q[q[:, 2] <= q[:, 2].min() + CONTACT, :2]
    h = ConvexHull(touch)
    return float(-(h.equations[:, :2] @ c[:2] + h.equations[:, 2]).max())


@pytest.mark.parametrize("which", ["mugs", "blocks", "bottles", "coasters"])
def test_resting_poses_are_stable(which, request):
    s = request.getfixturevalue(which)
    R, W = rest_table(s)
    for k in range(len(s)):
        names, w = STARTS[int(s.kind[k])]
        assert np.allclose(W[k, :len(w)], w) and np.isclose(W[k].sum(), 1.0) and np.all(W[k, len(w):] == 0)
        p, _ = object_cloud(s, k)
        for j in range(len(w)):
            r = R[k, j]
            assert np.allclose(r @ r.T, np.eye(3)) and np.isclose(np.linalg.det(r), 1.0)
            assert is_stable(p, s.com[k], r)
            assert _independent_margin(p, s.com[k], r) >= -1e-9


def test_rest_poses_are_the_named_ones(mugs, blocks, bottles):
    up = np.array([0.0, 0.0, 1.0])
    for k in range(len(blocks)):
        R, _ = rest_poses(blocks, k)
        downs = np.round(-(R.transpose(0, 2, 1) @ up), 9)                  # object axis that points down
        assert sorted(map(tuple, downs.tolist())) == sorted(map(tuple, (np.eye(3).tolist() + (-np.eye(3)).tolist())))
    for k in range(len(mugs)):
        R, _ = rest_poses(mugs, k)
        assert np.array_equal(R[0], FACE_DOWN["-z"]) and np.array_equal(R[1], FACE_DOWN["+z"])
        p, _ = object_cloud(mugs, k)
        for r in R[2:]:
            axis_up = (r @ [0.0, 0.0, 1.0])[2]
            assert abs(axis_up) < math.sin(math.radians(25))             # on its side
            q = p @ r.T
            h = q[:, 2] - q[:, 2].min()
            handle = (np.hypot(p[:, 0], p[:, 1]) > mugs.dims[k, 0] + 1e-4)
            assert np.any((h <= CONTACT) & ~handle)                         # on the wall,
            assert h[handle].min() < 0.002                                  # and on (or within a strip of) the handle
        assert (R[2] @ [0.0, 1.0, 0.0])[2] > 0.5 and (R[3] @ [0.0, 1.0, 0.0])[2] < -0.5   # rolled either way
    for k in range(len(bottles)):
        R, _ = rest_poses(bottles, k)
        assert np.array_equal(R[0], np.eye(3))
        assert abs((R[1] @ [0.0, 0.0, 1.0])[2]) < math.sin(math.radians(10))   # lying


def test_unstable_poses_are_detected_and_settle(blocks, mugs):
    p, _ = object_cloud(blocks, 0)
    c, s = math.cos(math.pi / 4), math.sin(math.pi / 4)
    on_edge = np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    assert not is_stable(p, blocks.com[0], on_edge)
    R, margin, steps = settle(np.ascontiguousarray(p), blocks.com[0], on_edge)
    assert steps >= 1 and margin > 0 and is_stable(p, blocks.com[0], R)
    assert np.isclose(np.abs(R.T @ [0, 0, 1.0]).max(), 1.0)               # a face down
    tilt = np.array([[1, 0, 0], [0, math.cos(0.3), -math.sin(0.3)], [0, math.sin(0.3), math.cos(0.3)]])
    assert not is_stable(p, blocks.com[0], tilt)
    q, _ = object_cloud(mugs, 0)
    handle_down = FACE_DOWN["+x"]
    assert not is_stable(q, mugs.com[0], handle_down)
    assert support_margin(np.ascontiguousarray(q), mugs.com[0], handle_down) < -0.002
    R, margin, steps = settle(np.ascontiguousarray(q), mugs.com[0], handle_down)
    assert steps > 0 and is_stable(q, mugs.com[0], R)
