"""HSA level lists: the original's grids, the paper's rules and table, index <-> offset, validation."""
import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from hsa_full.core.design import PositionLevel, position_levels
from hsa_full.core.levels import PRESETS, HSALevels, OrientationLevel, level_preset


def test_the_originals_grids():
    l1 = level_preset("L1").coverage()
    assert l1["x"]["max"] == pytest.approx(0.17719, abs=1e-5) and l1["x"]["spacing"] == pytest.approx(0.005625)
    assert l1["z"]["min"] == pytest.approx(0.00107, abs=1e-5) and l1["z"]["max"] == pytest.approx(0.1364, abs=1e-4)
    assert l1["z"]["spacing"] == pytest.approx(0.002148, abs=1e-6)
    l12 = level_preset("L12")
    assert np.unique(l12.offsets(0)[:, 2] + 0.06875).round(4).tolist() == [0.0172, 0.0516, 0.0859, 0.1203]
    assert l12.n_cells(1) == 4096 and np.abs(l12.offsets(1)).max() == pytest.approx(0.0421875)
    l123 = level_preset("L123")
    assert np.unique(np.abs(l123.offsets(1)[:, 0])).tolist() == pytest.approx([0.01125, 0.03375])
    assert np.unique(np.abs(l123.offsets(2)[:, 0])).tolist() == pytest.approx([0.0028125, 0.0084375])
    assert l123.coverage()["z"]["min"] == pytest.approx(-0.025) and l123.coverage()["z"]["max"] == pytest.approx(0.1625)
    assert [level_preset(p).outputs_per_decision for p in ("L1", "L12", "L123")] == [262144, 4160, 192]
    assert {level_preset(p).leaf_actions for p in ("L1", "L12", "L123")} == {4**9}
    assert [lv.z for lv in l123.levels] == [(0.36, 0.36, 0.1375)] + [(0.09, 0.09, 0.2375)] * 2


def test_the_papers_table_of_z_and_d():
    xy = {name: [(lv.z[0], lv.d[0]) for lv in level_preset(name).levels] for name in ("small", "ideal", "large")}
    assert xy["small"] == [(0.36, 0.36), (0.06, 0.06), (0.06, 0.015)]
    assert xy["ideal"] == [(0.36, 0.36), (0.09, 0.09), (0.09, 0.0225)]
    assert xy["large"] == [(0.36, 0.36), (0.12, 0.12), (0.12, 0.03)]
    assert level_preset("ideal") == level_preset("L123")
    small = level_preset("small").coverage()["x"]
    assert small["largest_hole"] > 5 * small["spacing"]            # "small": parts are unreachable
    assert level_preset("large").coverage()["x"]["spacing"] == pytest.approx(0.0075)   # "large": coarser


def test_rules_are_the_design_calculators():
    ruled = HSALevels.from_rules((0.36, 0.36, 0.1375), 0.005625, 4, largest_object=0.09)
    assert list(ruled.levels) == position_levels((0.36, 0.36, 0.1375), 0.005625, 4, 0.09)
    ideal = level_preset("ideal")
    assert [(lv.z[:2], lv.d[:2], lv.samples) for lv in ruled.levels] == \
        [(lv.z[:2], lv.d[:2], lv.samples) for lv in ideal.levels]
    assert ruled.centre == (0.0, 0.0, 0.06875)


@given(st.sampled_from(["L1", "L12", "L123", "small", "large"]).flatmap(
    lambda p: st.tuples(st.just(p), st.integers(0, level_preset(p).L - 1), st.integers(0, 4**9 - 1))))
def test_index_offset_roundtrip(args):
    name, level, a = args
    lv = level_preset(name)
    a %= lv.n_cells(level)
    n = lv.levels[level].samples
    i, j, k = lv.cell_of(level, a)
    assert (i * n + j) * n + k == a
    off = lv.offsets(level)[a]
    assert lv.index_of(level, off) == a
    d = np.array(lv.levels[level].d)
    assert np.allclose(off, -d / 2 + (np.array([i, j, k]) + 0.5) * d / n)


@pytest.mark.parametrize("change,msg", [
    ({"image_px": 0}, "image size must be >= 1"),
    ({"levels": (PositionLevel((0.36, 0.36, 0.1375), (0.3, 0.36, 0.1375), 4),)}, "cannot cover the workspace"),
    ({"levels": (PositionLevel((0.2, 0.36, 0.1375), (0.36, 0.36, 0.1375), 4),)}, "cannot show its sampling region"),
    ({"levels": (PositionLevel((0.36, 0.36, 0.0), (0.36, 0.36, 0.1375), 4),)}, "must be 3 positive"),
    ({"levels": (PositionLevel((0.36,) * 3, (0.36,) * 3, 0),)}, "samples per axis"),
    ({"levels": ()}, "at least one position level"),
    ({"hand_crop": (0.09, -0.09, 0.2)}, "hand-contents crop"),
    ({"variant": "greedy"}, "variant must be one of"),
])
def test_bad_levels(change, msg):
    with pytest.raises(ValueError, match=msg):
        dataclasses.replace(level_preset("L123"), **change)


def test_presets_and_lookahead_semantics():
    assert set(PRESETS) >= {"L1", "L12", "L123", "small", "ideal", "large"}
    with pytest.raises(ValueError, match="unknown HSA preset"):
        level_preset("L4")
    deictic = level_preset("deictic")                        # crops smaller than d are fine for lookahead
    assert deictic.variant == "deictic" and deictic.levels[0].z[0] < deictic.levels[0].d[0]
    with pytest.raises(ValueError, match="cannot show"):
        dataclasses.replace(deictic, variant="standard")
    # the words mean one thing in both halves: deictic is one lookahead level, and one lookahead level is deictic
    with pytest.raises(ValueError, match="exactly one level"):
        dataclasses.replace(deictic, variant="lookahead")
    with pytest.raises(ValueError, match="exactly one level"):
        dataclasses.replace(level_preset("lookahead"), variant="deictic")
    assert level_preset("lookahead").variant == "lookahead" and level_preset("lookahead").L == 3
    with pytest.raises(ValueError, match="cannot cover"):
        dataclasses.replace(level_preset("L1"), workspace=(0.5, 0.36, 0.1375))


def test_orientation_angles_have_no_duplicate_end():
    a = OrientationLevel((0.09, 0.09, 0.475), np.pi, 60).angles()
    assert len(np.unique(a.round(12))) == 60 and a.min() > -np.pi / 2 and a.max() < np.pi / 2
    assert (a[-1] - a[0]) + (a[1] - a[0]) == pytest.approx(np.pi)     # the 60 cover the half-turn evenly


def test_leaf_position_sums_offsets():
    lv = level_preset("L123")
    p = lv.leaf_position([63, 0, 21])
    assert np.allclose(p, np.array(lv.centre) + lv.offsets(0)[63] + lv.offsets(1)[0] + lv.offsets(2)[21])
    with pytest.raises(ValueError, match="action index"):
        lv.leaf_position([64])


def test_sixdof_preset_has_six_levels_one_per_euler_angle():
    from hsa_full.core.levels import ORIENTATION_AXES, OrientationLevel, describe, format_levels, presets_of
    lv = level_preset("sixdof")
    assert presets_of("sixdof") == ("sixdof",) and lv.n_levels == 6 and lv.L == 3 and lv.image_px == 60
    assert [o.axis for o in lv.orientations] == ["approach", "binormal", "approach"]
    assert [o.samples for o in lv.orientations] == [120, 60, 120]
    assert lv.outputs_per_decision == 3 * 6**3 + 300
    assert lv.leaf_actions == 216**3 * 120 * 60 * 120          # non-redundant windows: the flat action count
    cov = lv.coverage()
    assert cov["x"]["largest_hole"] == pytest.approx(0.36 / 216) and cov["z"]["spacing"] == pytest.approx(0.24 / 216)
    text = format_levels(describe(lv))
    assert "about the binormal axis" in text and "948 outputs per decision" in text
    with pytest.raises(ValueError, match="axis must be one of approach, binormal"):
        dataclasses.replace(lv, orientations=(OrientationLevel(z=(0.09,) * 3, d=1.0, samples=4, axis="roll"),))
    assert ORIENTATION_AXES == ("approach", "binormal")
