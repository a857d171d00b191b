"""6-DoF sensing (hsa_full.sixdof.camera): two cameras, the surfel z-buffer, the two-view cloud, 60 x 60 x 3 crops."""
import math

import numpy as np
import pytest
from scipy.ndimage import binary_erosion, maximum_filter
from scipy.spatial import cKDTree

from hsa_full.objects.sets import voxel_grid
from hsa_full.sixdof.camera import (CAMERAS, NO_RETURN, TABLE, Camera, Cloud, back_project, crop_image, crop_images,
                                    depth_image, sense_scene, without_table)
from hsa_full.sixdof.config import SixdofConfig
from hsa_full.sixdof.objects import boxes
from hsa_full.sixdof.scene import new_scenes, scene_cloud, task_objects


def rz(a: float) -> np.ndarray:
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def hand_scene(placements) -> dict:
    """One scene of objects ``k`` at ``(x, y, z, yaw)``, one slot each, in order."""
    n = len(placements)
    return {"obj": np.arange(n)[None], "present": np.ones((1, n), bool), "rest": np.zeros((1, n), np.int64),
            "rot": np.stack([rz(p[3]) for p in placements])[None], "pos": np.array([p[:3] for p in placements])[None]}


def exact_box_depth(cam: Camera, size, pos, yaw):
    """Depth (camera z) of each pixel's ray on a box (slab test), inf where it misses."""
    T = cam.transform()
    j, i = np.mgrid[0:cam.height, 0:cam.width]
    dc = np.stack([(i + 0.5 - cam.cx) / cam.fx, (j + 0.5 - cam.cy) / cam.fy, np.ones(i.shape)], axis=-1)
    R = rz(yaw)
    o, d = (T[:3, 3] - pos) @ R, (dc @ T[:3, :3].T) @ R
    with np.errstate(divide="ignore", invalid="ignore"):
        t1, t2 = (-np.asarray(size) / 2 - o) / d, (np.asarray(size) / 2 - o) / d
    near, far = np.minimum(t1, t2).max(axis=-1), np.maximum(t1, t2).min(axis=-1)
    return np.where((near <= far) & (far > 0), near, np.inf)


SIZE = np.array([0.05, 0.04, 0.03])
POSE = (0.01, 0.02, 0.015, 0.4)


@pytest.fixture(scope="module")
def box():
    return boxes([SIZE]), hand_scene([POSE])


# ----------------------------------------------------------------------------- cameras
def test_camera_poses_are_the_authors():
    T0, T1 = (c.transform() for c in CAMERAS)
    for T in (T0, T1):
        R = T[:3, :3]
        assert np.allclose(R.T @ R, np.eye(3)) and np.isclose(np.linalg.det(R), 1.0)
        assert np.isclose(np.linalg.norm(T[:3, 3]), 0.70, atol=1e-4)
        assert np.isclose(math.degrees(math.asin(-R[2, 2])), 45.0)        # looking 45 degrees down
        assert np.allclose(np.cross(R[:, 2], T[:3, 3]), 0.0)              # at the origin
        assert R[0, 1] < -0.99                                            # image up (-y) is world +x
    assert np.isclose(T0[:3, 2] @ T1[:3, 2], 0.0)                         # 90 degrees apart
    assert CAMERAS[0].width == CAMERAS[0].height == 128 and CAMERAS[0].fx == 220 and CAMERAS[0].cx == 64


def test_bad_camera_and_sensing_input(box):
    for kw in (dict(width=0), dict(height=2.5), dict(fx=0.0), dict(eye=(0.0, 0.0, 0.0)), dict(eye=(1.0, 0.0, 0.0))):
        with pytest.raises(ValueError):
            Camera(**kw)
    objs, s = box
    for kw in (dict(leaf=-0.001), dict(keep=0.0), dict(cameras=()), dict(radius=0.0)):
        with pytest.raises(ValueError) as e:
            sense_scene(objs, s, 0, **kw)
        assert "\n" not in str(e.value)
    with pytest.raises(ValueError):
        crop_image(np.zeros((1, 3)), np.eye(4), (0.09, -0.1, 0.09))
    with pytest.raises(ValueError):
        crop_images(np.zeros((1, 3)), np.tile(np.eye(4), (2, 1, 1)), [[0.09] * 3, [0.09, 0.0, 0.09]])


def test_an_empty_scene_is_the_table():
    objs, s = boxes([SIZE]), hand_scene([POSE])
    s["present"][:] = False
    for cam in CAMERAS:
        d, slot, nrm = depth_image(objs, s, 0, cam)
        assert np.all(slot == TABLE) and np.all(np.isfinite(d)) and np.allclose(nrm[..., 2], 1.0)
        p, _ = back_project(d, cam)
        assert np.abs(p[:, 2]).max() < 1e-12
    up = Camera(eye=(0.0, 0.0, 0.5), target=(0.0, 0.0, 0.0), up=(1.0, 0.0, 0.0), width=8, height=8)
    d, slot, _ = depth_image(objs, s, 0, up, table_half=0.01)             # a small table: no return around it
    assert (slot == NO_RETURN).sum() > 0 and np.all(np.isinf(d[slot == NO_RETURN]))
    c = sense_scene(objs, s, 0)
    assert np.all(c.slot == TABLE) and np.abs(c.points[:, 2]).max() < 1e-12


# ----------------------------------------------------------------------------- z-buffer
def test_zbuffer_matches_exact_ray_casting_on_a_box(box):
    objs, s = box
    for cam in CAMERAS:
        d, slot, _ = depth_image(objs, s, 0, cam)
        exact = exact_box_depth(cam, SIZE, np.array(POSE[:3]), POSE[3])
        hit, got = np.isfinite(exact), slot == 0
        assert hit.sum() > 200
        assert not np.any(binary_erosion(hit) & ~got)                    # no hole inside the silhouette
        assert not np.any(got & ~hit)                                    # no disc reaches past the box
        both = hit & got
        err = np.abs(d[both] - exact[both])
        assert np.mean(err < 1e-9) > 0.95 and err.max() < 1e-3           # exact on faces, < 1 mm at edges
        assert np.all((slot == TABLE) | got) and np.sum(hit & ~got) < 0.05 * hit.sum()   # the rest is table


def test_single_box_two_view_cloud_lies_on_its_faces(box):
    objs, s = box
    c = sense_scene(objs, s, 0)
    assert isinstance(c, Cloud) and c.points.shape == c.normals.shape and c.slot.shape == (len(c.points),)
    assert np.allclose(np.linalg.norm(c.normals, axis=1), 1.0)
    on = c.slot == 0
    loc = (c.points[on] - POSE[:3]) @ rz(POSE[3])
    outside = np.linalg.norm(np.maximum(np.abs(loc) - SIZE / 2, 0.0), axis=1)
    depth_in = (SIZE / 2 - np.abs(loc)).min(axis=1)                       # distance to the nearest face, inside
    assert outside.max() < 1e-6 and depth_in.max() < 0.002               # on the faces, within the voxel size
    faces = {(a, sg) for a in range(3) for sg in (-1, 1)
             if np.sum(np.abs(loc[:, a] - sg * SIZE[a] / 2) < 1e-6) > 10}
    assert (2, 1) in faces and (2, -1) not in faces                       # the top, never the bottom
    facing = set()
    for cam in CAMERAS:                                                  # faces some camera sees
        for a in range(3):
            for sg in (-1, 1):
                n = rz(POSE[3])[:, a] * sg
                ctr = np.array(POSE[:3]) + n * SIZE[a] / 2
                if n @ (cam.transform()[:3, 3] - ctr) > 0:
                    facing.add((a, sg))
    assert faces == facing
    table = c.slot == TABLE
    assert np.abs(c.points[table, 2]).max() < 1e-12 and table.sum() > 10000
    under = (c.points[table] - POSE[:3]) @ rz(POSE[3])
    assert not np.any(np.all(np.abs(under[:, :2]) < SIZE[:2] / 2 - 0.002, axis=1))    # hidden under the box
    free = np.abs(np.abs(loc) - SIZE / 2).min(axis=1) < 1e-9              # carried normals: the face's
    n_loc = c.normals[on][free] @ rz(POSE[3])
    assert np.mean(np.abs(n_loc).max(axis=1) > 0.999) > 0.95


def test_occluded_points_are_absent_but_complete_cloud_has_them():
    # a 2 cm cube between two 7 cm walls facing the two cameras: neither sees it
    objs = boxes([[0.07, 0.02, 0.07], [0.07, 0.02, 0.07], [0.02, 0.02, 0.02]])
    s = hand_scene([(0.0, -0.022, 0.035, 0.0), (0.0, 0.022, 0.035, 0.0), (0.0, 0.0, 0.01, 0.0)])
    full, _, fslot = scene_cloud(objs, s, 0)
    c = sense_scene(objs, s, 0)
    top = np.array([0.0, 0.0, 0.02])
    assert np.linalg.norm(full[fslot == 2] - top, axis=1).min() < 0.0015   # in the complete cloud
    assert not np.any(c.slot == 2)                                        # the sensor never sees the cube
    assert np.linalg.norm(c.points - top, axis=1).min() > 0.005
    assert np.any(c.slot == 0) and np.any(c.slot == 1)
    # without the walls, both cameras see it
    alone = hand_scene([(0.0, -0.022, 0.035, 0.0), (0.0, 0.022, 0.035, 0.0), (0.0, 0.0, 0.01, 0.0)])
    alone["present"][0, :2] = False
    assert np.linalg.norm(sense_scene(objs, alone, 0).points - top, axis=1).min() < 0.002


def test_one_camera_is_blocked_the_other_is_not():
    # a small block behind a tall one as camera 0 (at -y) sees it; camera 1 (at +y) faces it
    objs = boxes([[0.06, 0.02, 0.07], [0.03, 0.03, 0.02]])
    s = hand_scene([(0.0, 0.0, 0.035, 0.0), (0.0, 0.04, 0.01, 0.0)])
    d0, slot0, _ = depth_image(objs, s, 0, CAMERAS[0])
    d1, slot1, _ = depth_image(objs, s, 0, CAMERAS[1])
    assert np.sum(slot0 == 1) == 0 and np.sum(slot1 == 1) > 30
    s["present"][0, 0] = False
    assert np.sum(depth_image(objs, s, 0, CAMERAS[0])[1] == 1) > 30


def test_scene_clouds_of_each_task_are_seen_surfaces():
    for task in ("blocks", "mugs", "bottles"):
        cfg = SixdofConfig(task=task, set_size=20)
        objs = task_objects(cfg).objects
        s = new_scenes(np.random.default_rng(5), 2, cfg)
        for b in range(2):
            c = sense_scene(objs, s, b)
            assert np.all(np.abs(c.points) <= 1.0)
            full, _, fslot = scene_cloud(objs, s, b)
            tree = cKDTree(full)
            dist, idx = tree.query(c.points[c.slot >= 0])
            assert np.percentile(dist, 99) < 0.002 and dist.max() < 0.004  # on the objects' surfaces
            assert np.mean(fslot[idx] == c.slot[c.slot >= 0]) > 0.99      # of the right object
            # a real sensor's share: a good part of the complete cloud is never seen
            near = cKDTree(c.points[c.slot >= 0]).query(full)[0] < 0.003
            assert 0.1 < near.mean() < 0.85
            again = sense_scene(objs, s, b)
            assert all(np.array_equal(x, y) for x, y in zip(c, again))


def _reference_cloud(objs, s, b, leaf=0.002, keep=1.0):
    """The two-view cloud composed of depth_image, back_project and the bottles voxel grid (per slot)."""
    P, N, S = [], [], []
    for cam in CAMERAS:
        d, slot, nrm = depth_image(objs, s, b, cam)
        p, flat = back_project(d, cam)
        ok = np.all(np.abs(p) <= keep, axis=1)
        P.append(p[ok])
        N.append(nrm.reshape(-1, 3)[flat[ok]])
        S.append(slot.reshape(-1)[flat[ok]])
    p, n, sl = np.concatenate(P), np.concatenate(N), np.concatenate(S)
    p[sl == TABLE, 2] = 0.0
    parts = [voxel_grid(p[sl == k], n[sl == k], leaf) + (k,) for k in np.unique(sl)]
    return (np.concatenate([q[0] for q in parts]), np.concatenate([q[1] for q in parts]),
            np.concatenate([np.full(len(q[0]), q[2]) for q in parts]))


def test_fused_cloud_is_the_composition_of_its_parts():
    for task in ("mugs", "bottles"):
        cfg = SixdofConfig(task=task, set_size=20)
        objs = task_objects(cfg).objects
        s = new_scenes(np.random.default_rng(11), 2, cfg)
        for b in range(2):
            c = sense_scene(objs, s, b)
            p, n, sl = _reference_cloud(objs, s, b)
            # the same cells (but where rounding puts a point on the other side of a cell wall)
            # (the table's hits fall on cell walls such as y = 0.21 m at some pixels)
            assert abs(len(p) - len(c.points)) <= 0.01 * len(p)
            dist, idx = cKDTree(p).query(c.points)
            same = dist < 1e-12
            assert same.mean() > 0.99 and np.all(same[c.slot >= 0]) and np.array_equal(c.slot[same], sl[idx[same]])
            assert np.allclose(c.normals[same], n[idx[same]], rtol=0, atol=1e-12)
            assert np.array_equal(np.unique(c.slot), np.unique(sl)) and np.all(np.diff(c.slot) >= 0)
    objs, s = boxes([SIZE]), hand_scene([POSE])
    c, ref = sense_scene(objs, s, 0, keep=0.1), _reference_cloud(objs, s, 0, keep=0.1)
    assert len(c.points) == len(ref[0]) and np.allclose(c.points, ref[0], rtol=0, atol=1e-15)


def test_voxel_grid_and_keep_box(box):
    objs, s = box
    raw = sense_scene(objs, s, 0, leaf=0.0)
    vox = sense_scene(objs, s, 0)
    assert len(vox.points) <= len(raw.points)
    cells = np.unique(np.floor(vox.points[vox.slot == 0] / 0.002).astype(np.int64), axis=0)
    assert len(cells) >= 0.9 * (vox.slot == 0).sum()
    small = sense_scene(objs, s, 0, keep=0.1)
    assert np.all(np.abs(small.points) <= 0.1) and len(small.points) < len(vox.points)
    assert np.all(without_table(vox).slot == 0)


# ----------------------------------------------------------------------------- images
def _reference_image(points, T, size, n=60):
    """Proj(Crop(Trans(T, C), z)) and the 3 x 3 dilation, written out with numpy."""
    q = (points - T[:3, 3]) @ T[:3, :3]
    q = q[np.all(np.abs(q) <= np.asarray(size) / 2, axis=1)]
    out = np.zeros((3, n, n), np.float32)
    for ch, (r, c, a) in enumerate(((0, 1, 2), (1, 2, 0), (2, 0, 1))):
        i = np.clip(((q[:, r] + size[r] / 2) * n / size[r]).astype(int), 0, n - 1)
        j = np.clip(((q[:, c] + size[c] / 2) * n / size[c]).astype(int), 0, n - 1)
        np.maximum.at(out[ch], (i, j), (0.5 + q[:, a] * (1.0 / size[a])).astype(np.float32))
        out[ch] = maximum_filter(out[ch], size=3, mode="nearest")
    return out


def test_image_of_a_known_scene_matches_hand_computed_values():
    objs = boxes([[0.05, 0.05, 0.05]])
    s = hand_scene([(0.0, 0.0, 0.025, 0.0)])
    c = sense_scene(objs, s, 0)
    # sensor 1 cm below the top face, looking down: the top face reads 0.5 + 0.01 / 0.09
    T = np.eye(4)
    T[2, 3] = 0.04
    img = crop_image(c.points, T, 0.09)
    assert img.shape == (3, 60, 60) and img.dtype == np.float32
    inner = slice(14, 46)                                                 # pixels of |x|, |y| < 2.4 cm
    top = img[0, inner, inner]
    assert np.all(top == np.float32(0.5 + 0.01 / 0.09))
    # a 6-DoF pose: the crop's z axis along world -y, its origin 2.5 cm before the -y face, half-way up
    T = np.eye(4)
    T[:3, :3] = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # columns: x, z, -y
    T[:3, 3] = (0.0, -0.05, 0.025)
    img = crop_image(c.points, T, 0.09)
    face = img[0, 16:44, 16:44]                                           # |x|, |z - 2.5 cm| < 2.1 cm
    assert np.all(face == np.float32(0.5 - 0.025 / 0.09))
    # channel 2 views from the crop's +y, world up: the top face (z = 5 cm) reads 0.5 + 0.025 / 0.09 where the
    # crop holds it (rows: crop z from -4.5 cm, i.e. world y from -9.5 cm, to the face's -2.5 cm)
    assert np.all(img[2, 2:11, 16:44] == np.float32(0.5 + 0.025 / 0.09))
    assert np.array_equal(img, _reference_image(c.points, T, np.full(3, 0.09)))


def test_images_at_random_6dof_poses_match_the_reference():
    cfg = SixdofConfig(task="mugs", set_size=10)
    c = sense_scene(task_objects(cfg).objects, new_scenes(np.random.default_rng(3), 1, cfg), 0)
    rng = np.random.default_rng(0)
    poses = []
    for _ in range(6):
        q = rng.normal(size=4)
        w, x, y, z = q / np.linalg.norm(q)
        T = np.eye(4)
        T[:3, :3] = [[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]]
        T[:3, 3] = c.points[rng.integers(len(c.points))] + rng.normal(0, 0.01, 3)
        poses.append(T)
    poses = np.array(poses)
    many = crop_images(c.points, poses, 0.09)
    assert many.shape == (6, 3, 60, 60)
    for k in range(6):
        ref = _reference_image(c.points, poses[k], np.full(3, 0.09))
        assert np.array_equal(many[k], ref) and np.array_equal(crop_image(c.points, poses[k]), ref)
        assert (ref > 0).mean() > 0.05
    sizes = np.array([[0.09, 0.09, 0.09], [0.36, 0.36, 0.36]] * 3)
    assert np.array_equal(crop_images(c.points, poses, sizes)[1],
                          _reference_image(c.points, poses[1], sizes[1]))
    assert np.array_equal(crop_image(c.points, poses[0], grow=False) > 0,
                          crop_images(c.points, poses[:1], 0.09, grow=False)[0] > 0)
