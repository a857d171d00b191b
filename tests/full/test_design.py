"""The HSA parameter calculator reproduces the paper's action counts."""
import math

import numpy as np
import pytest

from hsa_full.core.design import design, paper_examples, position_levels, settings_with_evaluations


def test_upright_pegs_192_versus_262144():
    r = design(workspace=[0.36] * 3, precision=[0.005625], samples=[4])
    assert (r["levels"], r["hsa_actions_per_decision"], r["flat_actions"]) == (3, 192, 262_144)
    assert [lv["d_m"][0] for lv in r["position_levels"]] == pytest.approx([0.36, 0.09, 0.0225])


def test_bottles_53_million_708_and_404():
    flat = design(workspace=[0.36] * 3, precision=[0.00375], samples=[6], orientations=[60])
    assert flat["flat_actions"] == 96**3 * 60 > 53_000_000
    assert flat["hsa_actions_per_decision"] == 708
    r = design(workspace=[0.36] * 3, precision=[0.00375], samples=[6, 4, 4], orientations=[60])
    assert r["hsa_actions_per_decision"] == 404
    assert r["final_spacing_m"] == pytest.approx([0.00375] * 3)
    assert sorted(settings_with_evaluations(404, 96, 60)) == [(4, 4, 6), (4, 6, 4), (6, 4, 4)]


def test_dqn_example_is_of_order_1e17():
    r = paper_examples()[0]
    assert round(math.log10(r["flat_actions"])) == 17


def test_z_is_at_least_the_largest_object():
    lv = position_levels(0.36, 0.005625, 4, largest_object=0.09)
    assert [x.z[0] for x in lv] == pytest.approx([0.36, 0.09, 0.09])
    off = lv[2].offsets()
    assert off.shape == (64, 3) and np.allclose(off.mean(axis=0), 0)
    assert np.ptp(off[:, 0]) == pytest.approx(0.0225 * 3 / 4)


@pytest.mark.parametrize("kw,msg", [({"workspace": [0, 1, 1]}, "positive"), ({"samples": [1]}, ">= 2"),
                                    ({"precision": [0.5], "samples": [2, 2], "workspace": 4}, "coarser"),
                                    ({"orientations": [0]}, "orientation")])
def test_bad_parameters(kw, msg):
    args = {"workspace": [0.36] * 3, "precision": [0.005625], "samples": [4]} | kw
    with pytest.raises(ValueError, match=msg):
        design(**args)


def test_the_sixdof_example_counts_what_the_preset_evaluates():
    from hsa_full.core.levels import level_preset
    r = next(x for x in paper_examples() if x["name"].startswith("6-DoF"))
    lv = level_preset("sixdof")
    assert r["hsa_actions_per_decision"] == lv.outputs_per_decision == 948
    assert r["flat_actions"] == r["leaf_actions"] == lv.leaf_actions
    assert np.allclose([p["d_m"] for p in r["position_levels"]], [x.d for x in lv.levels])
