"""Procedural bottles, coasters and blocks (hsa_full.objects.sets): ranges, clouds, normals, inside test."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import cKDTree

from hsa_full.objects import sets as O
from hsa_full.objects.sets import (BLOCK, BOTTLE, COASTER, FAMILIES, NPROF, ObjectSet, block_set, bottle_set,
                                   coaster_set, inside, inside_points, merge, neck_fraction)

FIELDS = ("kind", "family", "points", "normals", "start", "bbox", "com", "dims", "prof_r")


@pytest.fixture(scope="module")
def bottles():
    return bottle_set(120, seed=0)


@pytest.fixture(scope="module")
def coasters():
    return coaster_set(20, seed=0)


@pytest.fixture(scope="module")
def blocks():
    return block_set(30, seed=0)


def _cloud(s: ObjectSet, k: int):
    a, b = s.start[k], s.start[k + 1]
    return s.points[a:b], s.normals[a:b]


def _same(a: ObjectSet, b: ObjectSet) -> bool:
    return all(np.array_equal(getattr(a, f), getattr(b, f)) for f in FIELDS)


def test_shapes_and_dtypes(bottles, coasters, blocks):
    s = merge(bottles, coasters, blocks)
    K, M = len(s), s.points.shape[0]
    assert K == 170 and s.start[0] == 0 and s.start[-1] == M and np.all(np.diff(s.start) > 0)
    for f, dt, shape in (("kind", np.int64, (K,)), ("family", np.int64, (K,)), ("points", np.float64, (M, 3)),
                         ("normals", np.float64, (M, 3)), ("start", np.int64, (K + 1,)),
                         ("bbox", np.float64, (K, 3, 2)), ("com", np.float64, (K, 3)),
                         ("dims", np.float64, (K, 3)), ("prof_r", np.float64, (K, NPROF))):
        a = getattr(s, f)
        assert a.dtype == dt and a.shape == shape, f
    assert list(np.unique(s.kind)) == [BOTTLE, COASTER, BLOCK]
    assert np.all(s.kind[:120] == BOTTLE) and np.all(s.kind[120:140] == COASTER) and np.all(s.kind[140:] == BLOCK)
    assert np.all(s.family[120:] == -1) and set(s.family[:120]) == {0, 1}
    assert np.all(s.prof_r[140:] == 0)
    sub = s.subset([125, 3, 160])
    assert len(sub) == 3 and list(sub.kind) == [COASTER, BOTTLE, BLOCK]
    assert np.array_equal(_cloud(sub, 1)[0], _cloud(bottles, 3)[0])
    assert np.array_equal(_cloud(sub, 2)[1], _cloud(blocks, 20)[1])
    assert _same(s.subset(np.arange(K) < 120), bottles)


def test_deterministic_and_independent_of_n():
    a, b = bottle_set(5, seed=3), bottle_set(5, seed=3)
    assert _same(a, b)
    assert _same(bottle_set(9, seed=3).subset(range(5)), a)
    assert not np.array_equal(bottle_set(5, seed=4).dims, a.dims)
    assert _same(coaster_set(6, seed=2).subset(range(3)), coaster_set(3, seed=2))
    assert _same(block_set(6, seed=2).subset([1, 2]), block_set(3, seed=2).subset([1, 2]))
    # the three sets do not share random streams
    u_coaster = (coaster_set(1).dims[0, 0] - 0.04) / 0.02
    u_bottle = (bottle_set(1).dims[0, 2] - 0.10) / 0.10
    assert not np.isclose(u_coaster, u_bottle)


def test_bottle_ranges(bottles):
    H, Rb = bottles.dims[:, 2], bottles.dims[:, 0]
    assert np.all((H >= 0.10) & (H <= 0.20)) and np.ptp(H) > 0.08
    assert np.all(bottles.dims[:, 1] == Rb) and np.all(2 * Rb <= 0.075) and np.all(Rb >= 0.012)
    assert np.all(bottles.prof_r.max(axis=1) <= Rb + 1e-12)       # the body radius is the widest part
    for k in range(len(bottles)):
        p, n = _cloud(bottles, k)
        rho = np.hypot(p[:, 0], p[:, 1])
        assert rho.max() <= Rb[k] + 1e-12
        upper = (p[:, 2] > 0.1 * H[k]) & (np.abs(n[:, 2]) < 0.5)    # lateral points of the upper part
        assert rho[upper].min() >= O.NECK_MIN - 2e-4
        assert bottles.prof_r[k, NPROF // 2:].min() >= O.NECK_MIN


def test_coaster_and_block_ranges(coasters, blocks):
    r, h = coasters.dims[:, 0], coasters.dims[:, 2]
    assert np.all((r >= 0.04) & (r <= 0.06)) and np.all((h >= 0.005) & (h <= 0.02))
    assert np.allclose(coasters.prof_r, r[:, None])
    assert np.all((blocks.dims >= 0.01) & (blocks.dims <= 0.04))
    c = coaster_set(4, seed=1, radius=(0.05, 0.05), height=(0.01, 0.01))
    assert np.allclose(c.dims, [0.05, 0.05, 0.01])


def test_bbox_matches_points(bottles, coasters, blocks):
    for s in (bottles, coasters, blocks):
        for k in range(len(s)):
            p, _ = _cloud(s, k)
            assert np.array_equal(s.bbox[k], np.stack([p.min(axis=0), p.max(axis=0)], axis=1))
    assert np.array_equal(bottles.bbox[:, 2, 1], bottles.dims[:, 2] / 2)
    assert np.array_equal(bottles.bbox[:, 2, 0], -bottles.dims[:, 2] / 2)
    assert np.array_equal(coasters.bbox[:, 2, 1], coasters.dims[:, 2] / 2)
    assert np.allclose(blocks.bbox[:, :, 1], blocks.dims / 2) and np.allclose(blocks.bbox[:, :, 0], -blocks.dims / 2)
    for s in (bottles, coasters):                                  # xy: the widest ring, less a voxel's chord
        assert np.all(s.bbox[:, :2, 1] <= s.dims[:, :2] + 1e-12) and np.all(s.bbox[:, :2, 1] >= s.dims[:, :2] - 5e-4)
        assert np.allclose(s.bbox[:, :2, 0], -s.bbox[:, :2, 1], atol=5e-4)


@pytest.mark.parametrize("which", ["bottles", "coasters", "blocks"])
def test_normals_unit_and_outward(which, request):
    s = request.getfixturevalue(which)
    assert np.allclose(np.linalg.norm(s.normals, axis=1), 1.0)
    fractions = []
    for k in range(len(s)):
        p, n = _cloud(s, k)
        if s.kind[k] == BLOCK:                                     # away from edges: one normal component ~1
            clean = np.abs(n).max(axis=1) > 0.999
        else:                                                      # away from the rims of the end discs
            clean = (np.abs(p[:, 2]) < s.dims[k, 2] / 2 - 0.002) | (np.hypot(p[:, 0], p[:, 1]) < s.prof_r[k, -1] - 0.002)
        args = (s.kind[k], s.dims[k], s.bbox[k], s.prof_r[k])
        out = ~inside_points(*args, p[clean] + 0.001 * n[clean])
        inn = inside_points(*args, p[clean] - 0.001 * n[clean])
        fractions.append((out.mean(), inn.mean()))
    fractions = np.array(fractions)
    assert fractions.min() >= 0.95 and fractions.mean() >= 0.99


def test_bottle_normals_follow_the_profile(bottles):
    for k in range(0, len(bottles), 10):
        p, n = _cloud(bottles, k)
        lateral = np.abs(n[:, 2]) < 0.2
        rho = np.hypot(p[:, 0], p[:, 1])
        radial = (n[:, 0] * p[:, 0] + n[:, 1] * p[:, 1]) / np.maximum(rho, 1e-12)
        assert np.median(radial[lateral]) > 0.99                   # lateral normals point away from the axis


@pytest.mark.parametrize("which", ["bottles", "coasters", "blocks"])
def test_spacing_about_2mm(which, request):
    s = request.getfixturevalue(which)
    for k in range(0, len(s), 5):
        p, _ = _cloud(s, k)
        d, _ = cKDTree(p).query(p, k=2)
        assert 0.0014 <= np.median(d[:, 1]) <= 0.0026
    coarse = bottle_set(2, seed=0, spacing=0.004)
    d, _ = cKDTree(_cloud(coarse, 0)[0]).query(_cloud(coarse, 0)[0], k=2)
    assert 0.0028 <= np.median(d[:, 1]) <= 0.0052


def test_points_lie_on_the_profile(bottles):
    for k in range(0, len(bottles), 7):
        p, n = _cloud(bottles, k)
        z0, z1 = bottles.bbox[k, 2]
        u = (p[:, 2] - z0) / (z1 - z0) * (NPROF - 1)
        r = np.interp(u, np.arange(NPROF), bottles.prof_r[k])
        rho = np.hypot(p[:, 0], p[:, 1])
        lateral = (np.abs(n[:, 2]) < 0.1) & (p[:, 2] > z0 + 0.007) & (p[:, 2] < z1 - 0.012)
        assert np.median(np.abs(rho[lateral] - r[lateral])) < 2e-4


def test_inside_against_the_profile(bottles, coasters, blocks):
    for s in (bottles, coasters):
        for k in range(len(s)):
            args = (s.kind[k], s.dims[k], s.bbox[k], s.prof_r[k])
            z0, z1 = s.bbox[k, 2]
            for z in np.linspace(z0, z1, 17):
                assert inside(*args, 0.0, 0.0, z)
                r = np.interp((z - z0) / (z1 - z0) * (NPROF - 1), np.arange(NPROF), s.prof_r[k])
                assert inside(*args, 0.999 * r / np.sqrt(2), 0.999 * r / np.sqrt(2), z)
                assert not inside(*args, 1.001 * r, 0.0, z)
                assert not inside(*args, 0.0, s.dims[k, 0] + 1e-4, z)
            assert not inside(*args, 0.0, 0.0, z1 + 1e-6) and not inside(*args, 0.0, 0.0, z0 - 1e-6)
            assert not inside(*args, 0.0, 0.0, np.nan)
    for k in range(len(blocks)):
        args = (blocks.kind[k], blocks.dims[k], blocks.bbox[k], blocks.prof_r[k])
        h = blocks.dims[k] / 2
        assert inside(*args, *h) and inside(*args, *-h) and inside(*args, 0.0, 0.0, 0.0)
        for j in range(3):
            q = np.zeros(3)
            q[j] = h[j] + 1e-6
            assert not inside(*args, *q)


@settings(max_examples=60)
@given(k=st.integers(0, 119), fz=st.floats(0.0, 1.0), phi=st.floats(0.0, 2 * np.pi), f=st.floats(0.0, 2.0))
def test_inside_is_radius_below_profile(bottles, k, fz, phi, f):
    z0, z1 = bottles.bbox[k, 2]
    z = z0 + fz * (z1 - z0)
    r = np.interp(fz * (NPROF - 1), np.arange(NPROF), bottles.prof_r[k])
    if abs(f - 1.0) < 1e-6:
        return
    got = inside(bottles.kind[k], bottles.dims[k], bottles.bbox[k], bottles.prof_r[k],
                 f * r * np.cos(phi), f * r * np.sin(phi), z)
    assert got == (f < 1.0)


def test_centres_of_mass(bottles, coasters):
    assert np.array_equal(coasters.com, np.zeros((len(coasters), 3)))
    assert np.all(bottles.com[:, :2] == 0)
    assert np.mean(bottles.com[:, 2] < 0) >= 0.95                  # wide body, narrow neck
    assert np.all(np.abs(bottles.com[:, 2]) < bottles.dims[:, 2] / 2)
    rng = np.random.default_rng(0)                                 # Monte Carlo check through the inside test
    for k in (0, 1, 2, 3):
        lo, hi = bottles.bbox[k, :, 0], bottles.bbox[k, :, 1]
        q = lo + (hi - lo) * rng.random((40000, 3))
        q = q[inside_points(bottles.kind[k], bottles.dims[k], bottles.bbox[k], bottles.prof_r[k], q)]
        assert abs(q[:, 2].mean() - bottles.com[k, 2]) < 0.002


def test_families_present_and_distinguishable(bottles):
    assert list(bottles.family[:4]) == [0, 1, 0, 1] and FAMILIES[:2] == ("round", "flask")
    stat = neck_fraction(bottles)
    rnd, fla = stat[bottles.family == 0], stat[bottles.family == 1]
    assert len(rnd) == len(fla) == 60
    assert np.mean(rnd > 0.3) >= 0.95 and np.mean(fla < 0.3) >= 0.95
    only = bottle_set(6, seed=0, families=("flask",))
    assert np.all(only.family == FAMILIES.index("flask")) and np.all(neck_fraction(only) < 0.3)
    assert np.all(bottle_set(3, seed=0, families="round").family == 0)
    # flasks have wider necks relative to the body
    top = bottles.prof_r[:, -NPROF // 10:].min(axis=1) / bottles.dims[:, 0]
    assert np.median(top[bottles.family == 1]) > np.median(top[bottles.family == 0]) + 0.15


@pytest.mark.parametrize("call, word", [
    (lambda: bottle_set(2, families=("round", "mug")), "families"),
    (lambda: bottle_set(2, families=()), "families"),
    (lambda: bottle_set(0), "n"),
    (lambda: bottle_set(2.5), "n"),
    (lambda: bottle_set(2, seed=-1), "seed"),
    (lambda: bottle_set(2, spacing=0.0), "spacing"),
    (lambda: block_set(2, spacing=-0.002), "spacing"),
    (lambda: coaster_set(2, radius=(0.06, 0.04)), "radius"),
    (lambda: coaster_set(2, height=(0.0, 0.02)), "height"),
    (lambda: coaster_set(2, radius=0.05), "radius"),
    (lambda: block_set(2, side=(-0.01, 0.04)), "side"),
    (lambda: block_set(-3), "n"),
    (lambda: merge(), "sets"),
])
def test_bad_input_raises(call, word):
    with pytest.raises(ValueError, match=word) as e:
        call()
    assert "\n" not in str(e.value)


def test_figure_script(tmp_path):
    from paper_figs import bottles_objects
    assert bottles_objects.main(["--out", str(tmp_path), "--n", "40"]) == 0
    png = tmp_path / "bottles_objects.png"
    assert png.stat().st_size > 10000 and png.read_bytes()[:4] == b"\x89PNG"
