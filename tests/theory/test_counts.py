"""Counts: the paper's formulas, and orbit counting checked against explicit enumeration."""
import math

import pytest

from hsa_theory.counts import counts, reachable_ground_states
from hsa_theory.grid import Grid
from hsa_theory.decisions import exhaustive_records


@pytest.mark.parametrize("m,n", [(2, 1), (2, 2), (2, 3), (2, 4), (4, 1), pytest.param(8, 1, marks=pytest.mark.slow)])
def test_orbit_counting_equals_enumeration(m, n):
    g = Grid(m, n)
    _, _, per_t = exhaustive_records(g)
    assert reachable_ground_states(g, per_t=True) == per_t.tolist()
    c = counts(m, n, method="enumerate")
    assert c["enumerated"]["agrees"]
    assert c["reachable_ground_states"] <= c["paper_ground_states"]


@pytest.mark.slow
def test_paper_orders_of_magnitude_for_m16_n3():
    c = counts(16, 3, method="formula")
    assert c["paper_ground_states"] == math.comb(4097, 3) * math.comb(4096, 3) * 6
    assert math.floor(math.log10(c["paper_ground_state_actions"])) == 24   # the paper's "10^24"
    assert math.floor(math.log10(c["paper_abstract_bound"])) == 11         # the paper's "10^11" (states)
    assert math.floor(math.log10(c["paper_abstract_state_actions"])) == 12
    assert "unlike with like" in c["notes"][0]
    assert 0 < c["reachable_observations_reduced"] < c["reachable_observations_full"] < c["paper_abstract_bound"]


def test_small_count_by_hand():
    # m=2, n=1: t=0: 8 disk cells x 7 peg cells; t=1: the same layouts, or the peg in hand
    c = counts(2, 1)
    assert c["reachable_ground_states_per_t"] == [8 * 7, 8 * 7 + 8]


def test_bad_method():
    with pytest.raises(ValueError, match="unknown counting method"):
        counts(2, 1, method="guess")
