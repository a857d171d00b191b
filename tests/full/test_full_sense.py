"""Sense images: Trans / Crop / Proj as the paper defines them, the analytic height map, and the camera."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hsa_full.core.rotations import rz, transform
from hsa_full.core.sense import crop, proj, sense, sense_many, trans, untrans
from hsa_full.upright.camera import DepthCamera, capture
from hsa_full.upright.config import WorldConfig
from hsa_full.upright.heightmap import analytic_heightmaps
from hsa_full.upright.scene import new_scenes, object_row, scene, scene_cloud

finite = st.floats(-1.0, 1.0)


@st.composite
def rigid(draw):
    q = np.array([draw(st.floats(-1, 1)) for _ in range(4)])
    if np.linalg.norm(q) < 1e-3:
        q = np.array([1.0, 0, 0, 0])
    w, x, y, z = q / np.linalg.norm(q)
    T = np.eye(4)
    T[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                 [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                 [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
    T[:3, 3] = [draw(finite) for _ in range(3)]
    return T


clouds = st.integers(0, 60).flatmap(lambda n: st.lists(st.tuples(finite, finite, finite), min_size=n, max_size=n))
sizes = st.tuples(st.floats(0.05, 2.0), st.floats(0.05, 2.0), st.floats(0.05, 2.0))


def _pts(c):
    return np.array(c, np.float64).reshape(-1, 3)


@given(rigid(), clouds)
def test_trans_then_inverse_is_identity(T, c):
    p = _pts(c)
    q = trans(T, p)
    assert np.allclose(untrans(T, q), p, atol=1e-12)
    assert np.allclose(np.linalg.norm(q, axis=1), np.linalg.norm(p - T[:3, 3], axis=1))   # rigid


@given(clouds, sizes)
def test_crop_keeps_exactly_the_points_inside(c, z):
    p = _pts(c)
    z = np.array(z)
    kept = crop(p, z)
    inside = np.all(np.abs(p) <= z / 2, axis=1)
    assert np.array_equal(kept, p[inside])


@settings(max_examples=40)
@given(rigid(), clouds, sizes, st.integers(1, 3), st.integers(1, 9), st.integers(1, 9))
def test_fused_sense_is_proj_of_crop_of_trans(T, c, z, n_ch, nx, ny):
    p, z = _pts(c), np.array(z)
    ref = proj(crop(trans(T, p), z), z, nx, ny, n_ch)
    assert np.array_equal(sense(p, T, z, (nx, ny), n_ch), ref)


def test_proj_nearest_to_the_viewer_wins_and_empty_is_zero():
    z = np.array([0.2, 0.2, 0.1])
    p = np.array([[0.0, 0.0, -0.04], [0.0, 0.0, 0.03], [0.09, -0.09, 0.0]])   # two in one pixel, one in a corner
    img = proj(p, z, 4, 4, 3)
    assert img[0, 2, 2] == pytest.approx(0.5 + 0.03 / 0.1)        # top view: the higher point
    assert img[0, 3, 0] == pytest.approx(0.5)                     # a point on the plane through the origin
    assert (img[0] > 0).sum() == 2
    assert img[1, 0, 2] == pytest.approx(0.5 + 0.09 / 0.2)        # view from +x: rows y, cols z, value x
    assert img[1, 2, 0] == img[1, 2, 3] == pytest.approx(0.5)     # the two centre points, side by side in z
    assert img[2, 2, 3] == pytest.approx(0.5 - 0.09 / 0.2)        # view from +y: rows z, cols x, value y


@st.composite
def cylinder_view(draw):
    r, h = draw(st.floats(0.01, 0.05)), draw(st.floats(0.01, 0.10))
    x, y = draw(st.floats(-0.03, 0.03)), draw(st.floats(-0.03, 0.03))
    cz = draw(st.floats(h - 0.05, h + 0.05))
    return r, h, x, y, cz


def _centres(n, w):
    return -w / 2 + (np.arange(n) + 0.5) * w / n


@settings(max_examples=25)
@given(cylinder_view())
def test_a_cylinders_image_has_its_footprint_and_value(c):
    r, h, x, y, cz = c
    W, D, n = 0.16, 0.12, 32
    objs = scene([object_row("cylinder", "peg", x, y, [r, h])])
    pts, _, _ = scene_cloud(objs, 0.0015, table_half=0)
    img = sense(pts, transform(np.eye(3), (0, 0, cz)), (W, W, D), (n, n))[0]
    hm = np.empty((1, n, n), np.float32)
    analytic_heightmaps(objs[None], np.zeros(1, np.int64), np.array([[0, 0, cz]]), np.array([[W, W, D]]), -1.0, False, hm)
    px = W / n
    u = _centres(n, W)
    rho = np.hypot(u[:, None] - x, u[None, :] - y)
    top = min(1.0, max(0.0, 0.5 + (h - cz) / D)) if h <= cz + D / 2 else None
    interior, outside = rho < r - px, rho > r + px
    assert np.all(img[outside] == 0)                                 # no table in this cloud: empty is 0
    assert np.allclose(hm[0][rho <= r], 0.5 + (min(h, cz + D / 2) - cz) / D, atol=1e-6)   # solid column
    assert np.all(hm[0][rho > r] == 0)                               # table far below the crop
    if top is not None:
        assert np.allclose(img[interior], top, atol=1e-6)


@settings(max_examples=10)
@given(st.integers(0, 2**32 - 1), st.sampled_from([(0.36, 0.1375, 0.06875), (0.09, 0.2375, 0.05), (0.09, 0.2375, 0.0)]))
def test_cloud_image_and_analytic_heightmap_agree_where_they_should(seed, crop_):
    """On pixels fully inside one top face, or on bare table, with the surface inside the crop."""
    W, D, cz = crop_
    objs = new_scenes(np.random.default_rng(seed), 1, WorldConfig())[0]
    n = 64
    px = W / n
    cx, cy = (0.0, 0.0) if W > 0.3 else tuple(objs[0, 3:5])
    pts, _, _ = scene_cloud(objs, min(0.002, px / 2.5), table_half=0.25)
    img = sense(pts, transform(np.eye(3), (cx, cy, cz)), (W, W, D), (n, n))[0]
    hm = np.empty((1, n, n), np.float32)
    analytic_heightmaps(objs[None], np.zeros(1, np.int64), np.array([[cx, cy, cz]]), np.array([[W, W, D]]), 0.0, False, hm)
    ux, uy = cx + _centres(n, W), cy + _centres(n, W)
    margin = px * math.sqrt(2) + 1e-4
    on_table = np.ones((n, n), bool)
    one_face = np.zeros((n, n), bool)
    for o in objs:
        rho = np.hypot(ux[:, None] - o[3], uy[None, :] - o[4])
        on_table &= rho > o[7] + margin
        visible = o[8] <= cz + D / 2
        one_face |= (rho < o[7] - margin) & visible
    covered = np.zeros((n, n), int)
    for o in objs:
        covered += np.hypot(ux[:, None] - o[3], uy[None, :] - o[4]) < o[7] + margin
    check = on_table | (one_face & (covered == 1))
    assert check.sum() > n * n // 4
    assert np.allclose(img[check], hm[0][check], atol=1e-6)


def test_solid_heightmap_saturates_where_the_cloud_sees_through():
    """A peg through the crop's top face: the solid reads 1, the surface cloud shows the table beneath."""
    objs = scene([object_row("cylinder", "peg", 0.0, 0.0, [0.03, 0.10])])
    W, D, cz = 0.09, 0.1, 0.0
    pts, _, _ = scene_cloud(objs, 0.001, table_half=0.05)
    img = sense(pts, transform(np.eye(3), (0, 0, cz)), (W, W, D), (16, 16))[0]
    hm = np.empty((1, 16, 16), np.float32)
    analytic_heightmaps(objs[None], np.zeros(1, np.int64), np.array([[0, 0, cz]]), np.array([[W, W, D]]), 0.0, False, hm)
    assert hm[0, 8, 8] == 1.0 and img[8, 8] == pytest.approx(0.5)     # table (z = 0) under the peg in the cloud


def test_square_footprint_fills_the_bounding_square():
    objs = scene([object_row("cylinder", "disk", 0.0, 0.0, [0.04, 0.02])])
    out = np.empty((2, 32, 32), np.float32)
    args = (objs[None], np.zeros(2, np.int64), np.zeros((2, 3)), np.tile([0.1, 0.1, 0.1], (2, 1)), 0.0)
    analytic_heightmaps(*args, False, out[:1])
    analytic_heightmaps(*args, True, out[1:])
    disc, square = out[0] > 0.5, out[1] > 0.5
    u = _centres(32, 0.1)
    assert np.array_equal(square, (np.abs(u)[:, None] <= 0.04) & (np.abs(u)[None, :] <= 0.04))
    assert np.array_equal(disc, np.hypot(u[:, None], u[None, :]) <= 0.04)
    assert square.sum() > disc.sum()


def test_batched_crops_of_many_scenes_match_single_calls():
    objs = new_scenes(np.random.default_rng(3), 3, WorldConfig())
    clouds = [scene_cloud(o, 0.003)[0] for o in objs]
    starts = np.cumsum([0] + [len(c) for c in clouds]).astype(np.int64)
    pts = np.concatenate(clouds)
    scene_of = np.array([2, 0, 1, 2], np.int64)
    poses = np.stack([transform(rz(0.3 * k), (0.01 * k, -0.02 * k, 0.05)) for k in range(4)])
    sz = np.tile([0.2, 0.15, 0.1], (4, 1))
    out = np.empty((4, 2, 20, 24), np.float32)
    sense_many(pts, starts, scene_of, poses, sz, out)
    for k in range(4):
        assert np.array_equal(out[k], sense(clouds[scene_of[k]], poses[k], sz[k], (20, 24), 2))


def test_depth_camera_sees_tops_and_is_occluded():
    objs = scene([object_row("cylinder", "peg", 0.0, 0.0, [0.02, 0.08]),
                  object_row("cylinder", "disk", 0.1, 0.05, [0.04, 0.015])])
    pts, ids = capture(objs, DepthCamera(pixels=128))
    assert np.allclose(pts[ids == -1, 2], 0.0) and np.all(ids >= -1)
    top = pts[ids == 0]
    assert np.isclose(top[:, 2].max(), 0.08) and np.all(np.hypot(top[:, 0], top[:, 1]) <= 0.02 + 1e-9)
    # the tall peg hides some table just outside its foot (rays are not vertical away from the centre)
    objs2 = scene([object_row("cylinder", "peg", 0.15, 0.0, [0.02, 0.08])])
    p2, i2 = capture(objs2, DepthCamera(pixels=128))
    bare, _ = capture(objs2[:0], DepthCamera(pixels=128))
    window = lambda q: (q[:, 0] > 0.171) & (q[:, 0] < 0.183) & (np.abs(q[:, 1]) < 0.01)  # noqa: E731
    assert window(bare).sum() >= 6 and not window(p2[i2 == -1]).any()
    noisy, _ = capture(objs, DepthCamera(pixels=64, noise=0.002), rng=np.random.default_rng(0))
    again, _ = capture(objs, DepthCamera(pixels=64, noise=0.002), rng=np.random.default_rng(0))
    assert np.array_equal(noisy, again) and not np.array_equal(noisy, capture(objs, DepthCamera(pixels=64))[0])


def test_camera_cloud_image_matches_heightmap_on_top_faces():
    objs = new_scenes(np.random.default_rng(11), 1, WorldConfig())[0]
    pts, _ = capture(objs, DepthCamera(pixels=512))
    n, W, D, cz = 64, 0.36, 0.1375, 0.06875
    img = sense(pts, transform(np.eye(3), (0, 0, cz)), (W, W, D), (n, n))[0]
    hm = np.empty((1, n, n), np.float32)
    analytic_heightmaps(objs[None], np.zeros(1, np.int64), np.array([[0, 0, cz]]), np.array([[W, W, D]]), 0.0, False, hm)
    u = _centres(n, W)
    for o in objs:
        inner = np.hypot(u[:, None] - o[3], u[None, :] - o[4]) < o[7] - 2 * W / n
        assert np.allclose(img[inner], hm[0][inner], atol=1e-6)


@pytest.mark.parametrize("kw,msg", [({"shape": (0, 64)}, "image size"), ({"size": (0.1, 0, 0.1)}, "crop size"),
                                    ({"n_ch": 4}, "n_ch")])
def test_bad_sense_arguments(kw, msg):
    args = {"size": (0.1, 0.1, 0.1), "shape": (8, 8), "n_ch": 1} | kw
    with pytest.raises(ValueError, match=msg):
        sense(np.zeros((1, 3)), np.eye(4), args["size"], args["shape"], args["n_ch"])
