"""The shape protocol: surface samples, inside test, height-map footprint, rays and box overlap agree."""
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hsa_full import shapes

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
