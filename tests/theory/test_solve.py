"""Exact Q*: the orbit DP against the explicit DP, the closed form, and an independent brute force."""
import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from brute import brute_q_cells, brute_q_values, random_reachable
from hsa_theory.grid import Grid
from hsa_theory.solve import (binomials, closed_form_value, explicit_values, overt_values, q_cells, q_values,
                              reachable_orbits, unrank_set)

SMALL = [(2, 1), (2, 2), (2, 3), (2, 4), (4, 1)]


def _disk_sets(g: Grid, limit: int | None = None):
    sets = itertools.combinations(range(g.n_cells), g.n)
    return list(itertools.islice(sets, limit))


@pytest.mark.parametrize("m,n", SMALL + [(4, 2)])
def test_orbit_values_equal_explicit_values_on_every_state(m, n):
    g = Grid(m, n)
    W = overt_values(g)
    B = binomials(g.n_cells, n)
    P = np.empty(n + 1, np.int64)
    for disks in _disk_sets(g, limit=3 if (m, n) == (4, 2) else None):
        W0, W1 = explicit_values(g, disks)
        dset = set(disks)
        for h, Wh in ((0, W0), (1, W1)):
            k = n - h
            for r in range(Wh.shape[1]):
                unrank_set(r, k, g.n_cells, B, P)
                j = sum(int(c) in dset for c in P[:k])
                assert (Wh[:, r] == W[h, j, :]).all(), (disks, P[:k], h)


@pytest.mark.parametrize("m,n", SMALL + [(4, 2), (8, 3), (16, 3)])
def test_closed_form_holds_on_reachable_states_only(m, n):
    g = Grid(m, n)
    W, reach = overt_values(g), reachable_orbits(g)
    for h, j, t in zip(*np.nonzero(reach)):
        assert W[h, j, t] == closed_form_value(g, h, t)
    # where it does not hold: unreachable states with more placed pegs than time allows
    broken = [(h, j, t) for h in (0, 1) for j in range(n + 1 - h) for t in range(g.tmax + 1)
              if not reach[h, j, t] and W[h, j, t] != closed_form_value(g, h, t)]
    assert broken
    for h, j, t in broken:
        assert j > (t - h) // 2


def test_closed_form_example():
    g = Grid(4, 2)  # all pegs already on disks at t = 0 (unreachable): nothing left to gain
    assert overt_values(g)[0, 2, 0] == 0 and closed_form_value(g, 0, 0) == 2


@settings(max_examples=40)
@given(seed=st.integers(0, 2**31), mn=st.sampled_from([(2, 1), (2, 2), (2, 3), (4, 1), (4, 2)]))
def test_q_values_match_brute_force(seed, mn):
    g = Grid(*mn)
    pegs, disks, t, level, prefix = random_reachable(g, np.random.default_rng(seed))
    if t >= g.tmax or (mn == (4, 2) and t < 2):  # keep the brute force quick
        return
    assert (q_cells(g, pegs, disks, t) == brute_q_cells(g, pegs, disks, t)).all()
    assert (q_values(g, pegs, disks, t, level, prefix) == brute_q_values(g, pegs, disks, t, level, prefix)).all()


def test_bad_arguments_are_named():
    g = Grid(4, 1)
    with pytest.raises(ValueError, match="overt time"):
        q_cells(g, np.array([1]), np.array([2]), g.tmax)
    with pytest.raises(ValueError, match="focus prefix"):
        q_values(g, np.array([1]), np.array([2]), 0, 2, 8)
