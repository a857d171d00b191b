"""The shape protocol: surface samples, inside test, height-map footprint, rays and box overlap agree."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hsa_full.upright import shapes

EPS = 1e-7


@st.composite
def shape(draw):
    kind = draw(st.sampled_from([shapes.CYLINDER, shapes.BOX, shapes.REVOLUTION]))
    if kind == shapes.CYLINDER:
        prm = [draw(st.floats(0.005, 0.06)), draw(st.floats(0.005, 0.12))]
    elif kind == shapes.BOX:
        prm = [draw(st.floats(0.005, 0.03)), draw(st.floats(0.005, 0.03)), draw(st.floats(0.005, 0.04))]
    else:
        rb, hh = draw(st.floats(0.015, 0.04)), draw(st.floats(0.10, 0.20))
        zs = hh * draw(st.floats(0.4, 0.7))
        prm = [rb, hh, rb * draw(st.floats(0.3, 0.5)), zs, zs + (hh - zs) * draw(st.floats(0.3, 0.8))]
    return kind, shapes.check_params(kind, prm)


@settings(max_examples=30)
@given(shape())
def test_surface_normals_point_out(s):
    kind, prm = s
    pts, nrm = shapes.surface(kind, prm, 0.004)
    assert np.allclose(np.linalg.norm(nrm, axis=1), 1.0)
    inner, outer = pts - 1e-6 * nrm, pts + 1e-6 * nrm
    assert all(shapes.inside(kind, prm, *p) for p in inner)
    assert not any(shapes.inside(kind, prm, *p) for p in outer)
    hx, hy, h = shapes.half_extents(kind, prm, 0.0)
    assert np.all(np.abs(pts[:, 0]) <= hx + 1e-12) and np.all(np.abs(pts[:, 1]) <= hy + 1e-12)
    assert pts[:, 2].min() >= -1e-12 and pts[:, 2].max() <= h + 1e-12


@settings(max_examples=60)
@given(shape(), st.floats(-1.2, 1.2), st.floats(-1.2, 1.2))
def test_column_top_is_the_height_map_of_the_inside_test(s, u, v):
    kind, prm = s
    r = shapes.radius(kind, prm)
    x, y = u * r, v * r
    top = shapes.column_top(kind, prm, x, y)
    zs = np.linspace(0, shapes.height(kind, prm), 50)
    if top < 0:
        assert not any(shapes.inside(kind, prm, x, y, z) for z in zs)
    else:
        assert all(shapes.inside(kind, prm, x, y, z) for z in zs[zs < top - EPS])
        assert shapes.inside(kind, prm, x, y, top - EPS) and not shapes.inside(kind, prm, x, y, top + EPS)


@settings(max_examples=60)
@given(shape(), st.floats(-1.5, 1.5), st.floats(-1.5, 1.5), st.floats(-0.6, 0.6), st.floats(-0.6, 0.6))
def test_ray_hit_matches_a_fine_march(s, u, v, a, b):
    kind, prm = s
    r, h = shapes.radius(kind, prm), shapes.height(kind, prm)
    o = np.array([u * r, v * r, h + 0.05])
    d = np.array([a, b, -1.0])
    d /= np.linalg.norm(d)
    t = shapes.ray_hit(kind, prm, *o, *d)
    ts = np.linspace(0, 0.5, 5001)
    hits = [tt for tt in ts if shapes.inside(kind, prm, *(o + tt * d))]
    if math.isinf(t):
        assert not hits
    else:
        assert shapes.inside(kind, prm, *(o + (t + 1e-6) * d)) or shapes.inside(kind, prm, *(o + t * d))
        assert not shapes.inside(kind, prm, *(o + (t - 1e-6) * d))
        if hits:
            assert abs(hits[0] - t) <= ts[1] + 1e-9


@settings(max_examples=60)
@given(shape(), st.floats(-0.1, 0.1), st.floats(-0.1, 0.1), st.floats(-0.05, 0.25), st.floats(0.001, 0.06),
       st.floats(0.001, 0.06), st.floats(0.001, 0.06), st.floats(0, 2 * math.pi))
def test_box_overlap_agrees_with_the_inside_test(s, x, y, z, sx, sy, sz, yaw):
    kind, prm = s
    box = (x - sx, x + sx, y - sy, y + sy, z - sz, z + sz)
    hit = shapes.box_overlap(kind, prm, yaw, *box)
    g = [np.linspace(lo, hi, 13)[1:-1] for lo, hi in zip(box[::2], box[1::2])]
    c, sn = math.cos(yaw), math.sin(yaw)
    found = False
    for px in g[0]:
        for py in g[1]:
            lx, ly = c * px + sn * py, -sn * px + c * py
            for pz in g[2]:
                if shapes.inside(kind, prm, lx, ly, pz):
                    found = True
                    break
    if found:                        # a shared point of the open box: the check must see it
        assert hit
    # a tiny box around a point is an overlap exactly when the point is well inside
    p = (x, y, z)
    lx, ly = c * p[0] + sn * p[1], -sn * p[0] + c * p[1]
    near = [shapes.inside(kind, prm, lx + dx, ly + dy, p[2] + dz) for dx in (-1e-6, 1e-6)
            for dy in (-1e-6, 1e-6) for dz in (-1e-6, 1e-6)]
    if all(near) or not any(near):
        tiny = (x - 1e-9, x + 1e-9, y - 1e-9, y + 1e-9, z - 1e-9, z + 1e-9)
        assert shapes.box_overlap(kind, prm, yaw, *tiny) == all(near)


def test_box_overlap_touching_is_not_overlap():
    prm = shapes.check_params(shapes.CYLINDER, [0.02, 0.05])
    assert not shapes.box_overlap(shapes.CYLINDER, prm, 0.0, 0.02, 0.03, -0.01, 0.01, 0.0, 0.05)  # touches the side
    assert shapes.box_overlap(shapes.CYLINDER, prm, 0.0, 0.0199, 0.03, -0.01, 0.01, 0.0, 0.05)
    assert not shapes.box_overlap(shapes.CYLINDER, prm, 0.0, -0.01, 0.01, -0.01, 0.01, 0.05, 0.06)  # rests on top


@pytest.mark.parametrize("kind,prm,msg", [(shapes.CYLINDER, [0.0, 0.05], "radius must be positive"),
                                          (shapes.BOX, [0.01, -1, 0.02], "half width"),
                                          (shapes.REVOLUTION, [0.02, 0.1, 0.03, 0.05, 0.08], "neck radius"),
                                          (7, [1, 1], "unknown shape kind")])
def test_bad_shape_parameters(kind, prm, msg):
    with pytest.raises(ValueError, match=msg):
        shapes.check_params(kind, prm)


def test_bottles_coasters_and_blocks_pass_through_the_same_sensor_camera_and_checks():
    """Other shapes need no change to the height map, the cloud sensor, the camera or the gripper."""
    from hsa_full.core.rotations import transform
    from hsa_full.core.sense import sense
    from hsa_full.upright.camera import DepthCamera, capture
    from hsa_full.upright.gripper import collides, pegs_in_hand, place_target
    from hsa_full.upright.heightmap import analytic_heightmaps
    from hsa_full.upright.scene import object_row, scene, scene_cloud

    bottle = [0.03, 0.15, 0.012, 0.08, 0.12]            # Rb, H, neck, shoulder from 8 to 12 cm
    objs = scene([object_row("revolution", "peg", 0.0, 0.0, bottle),
                  object_row("cylinder", "disk", 0.12, 0.0, [0.05, 0.01]),           # a coaster
                  object_row("box", "clutter", -0.1, 0.08, [0.02, 0.01, 0.03], yaw=0.5)])
    n, W, D, cz = 90, 0.09, 0.30, 0.10
    hm = np.empty((1, n, n), np.float32)
    analytic_heightmaps(objs[None], np.zeros(1, np.int64), np.array([[0, 0, cz]]), np.array([[W, W, D]]), 0.0, False, hm)
    u = -W / 2 + (np.arange(n) + 0.5) * W / n
    row = hm[0, :, n // 2]                               # a line through the bottle's axis
    heights = (row - 0.5) * D + cz
    rho = np.hypot(u, u[n // 2])
    expect = np.array([shapes.column_top(shapes.REVOLUTION, np.array(bottle), x, u[n // 2]) for x in u])
    assert np.allclose(heights[expect >= 0], expect[expect >= 0], atol=1e-6)       # the shoulder profile
    assert heights[rho < 0.012].max() == pytest.approx(0.15, abs=1e-6)
    pts, _, _ = scene_cloud(objs, 0.001, table_half=0.06)
    img = sense(pts, transform(np.eye(3), (0, 0, cz)), (W, W, D), (n, n))[0]
    inner = rho < 0.011
    assert np.allclose(img[inner, n // 2], row[inner], atol=1e-6)                  # cloud sees the cap too
    cam, ids = capture(objs, DepthCamera(pixels=200))
    assert cam[ids == 0, 2].max() == pytest.approx(0.15) and (ids == 2).any()       # camera hits bottle and block
    assert pegs_in_hand(objs, 0.0, 0.0, 0.14) == 0 and not collides(objs, 0.0, 0.0, 0.14, 0.0)
    assert collides(objs, 0.0, 0.0, 0.11, 0.0)                                      # the palm hits the neck
    assert collides(objs, 0.0, 0.03 + 0.0425, 0.1, 0.0)                             # a finger in the body
    assert collides(objs, -0.1, 0.08 - 0.0475, 0.05, 0.0)                           # a finger inside the block
    objs[0, 2] = 0.0                                                                 # bottle in hand
    assert place_target(objs, 0, 0.12, 0.0, 0.015, 0.02, 0.02) == 1                  # fits on the coaster
