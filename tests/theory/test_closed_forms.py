"""The closed forms of docs/counts.md against explicit enumeration and orbit counting."""
import itertools
import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hsa_theory.closed_forms import ground_states, j_max, observations
from hsa_theory.counts import METHODS, check, counts, observation_counts
from hsa_theory.memory import TooLarge
from hsa_theory.grid import Grid
from hsa_theory.decisions import exhaustive_records, symmetry_records
from hsa_theory.solve import reachable_ground_states, reachable_orbits, type_counts

SENSORS = ("full", "reduced", "faulty")
# grids whose explicit enumeration takes well under a second
ENUMERABLE = [(2, 1), (2, 2), (2, 3), (2, 4), (4, 1)]


@pytest.mark.slow
@settings(max_examples=40, deadline=None)
@given(grid=st.sampled_from(ENUMERABLE), tmax=st.integers(1, 9))
def test_closed_forms_equal_explicit_enumeration(grid, tmax):
    m, n = grid
    rows, _, per_t = exhaustive_records(Grid(m, n, tmax))
    assert ground_states(m, n, tmax, per_t=True) == per_t.tolist()
    enum = observation_counts(rows)
    assert {s: observations(m, n, s, tmax) for s in SENSORS} == enum


@pytest.mark.parametrize("m,n,tmax", [(4, 2, 4), (4, 3, 2), (4, 3, 6), (8, 1, 7), (8, 2, 5), (16, 2, 4),
                                      (4, 4, 2), (4, 5, 1), (8, 3, 3)])
def test_closed_forms_equal_orbit_counting(m, n, tmax):
    # (4, 4, .) and (4, 5, .) have octants of 8 cells <= 2n: the general Hall test, not a product form
    g = Grid(m, n, tmax)
    assert ground_states(m, n, tmax, per_t=True) == reachable_ground_states(g, per_t=True)
    orbit = observation_counts(symmetry_records(g)[0])
    assert {s: observations(m, n, s, tmax) for s in SENSORS} == orbit


@settings(max_examples=30, deadline=None)
@given(m=st.sampled_from([2, 4, 8]), n=st.integers(1, 4), tmax=st.integers(1, 12))
def test_reachability_rule_is_the_orbit_search(m, n, tmax):
    """The closed form's rule (j + h <= n and 2j + h <= t) is what the breadth-first orbit search finds."""
    if 2 * n > m**3:
        return
    reach = reachable_orbits(Grid(m, n, tmax))
    for h, j, t in itertools.product((0, 1), range(n + 1), range(tmax)):
        assert reach[h, j, t] == (j <= j_max(n, h, t)), (h, j, t)


@settings(max_examples=60, deadline=None)
@given(L=st.integers(1, 12), n=st.integers(1, 40), extra=st.integers(0, 5))
def test_late_stages_equal_the_papers_per_stage_formula(L, n, extra):
    """From t = 2n on every peg and disk layout is reachable: C(N, n) C(N + 1, n) states per stage."""
    m = 2**L
    N = m**3
    if 2 * n > N:
        return
    per = ground_states(m, n, 2 * n + 1 + extra, per_t=True)
    assert per[2 * n:] == [math.comb(N, n) * math.comb(N + 1, n)] * (1 + extra)
    assert all(a < b for a, b in zip(per[:2 * n], per[1:2 * n + 1]))   # strictly growing before


@settings(max_examples=20, deadline=None)
@given(n=st.integers(1, 4), tmax=st.integers(1, 10))
def test_one_level_full_and_faulty_sensors_see_the_whole_state(n, tmax):
    """On a 2^3 grid the one focus is the grid and each octant one cell: an observation is the state."""
    assert observations(2, n, "full", tmax) == observations(2, n, "faulty", tmax) == ground_states(2, n, tmax)


def _product_form(m: int, n: int, sensor: str, tmax: int) -> int:
    """docs/counts.md's product forms (one cell per octant; octants larger than 2n cells), written
    independently of the Hall test: per level, sum over how many octants hold each type."""
    g = Grid(m, n, tmax)
    f8 = math.factorial(8)
    total = 0
    for t, h in itertools.product(range(tmax), (0, 1)):
        js = range(j_max(n, h, t) + 1)
        for level in range(1, g.L + 1):
            B, whole = g.cells_per_octant(level), level == 1
            if B == 1:   # a word over the 4 types; the sensor's symbols: reduced merges PD and E
                seen = set()
                for c in itertools.product(range(9), repeat=4):
                    if sum(c) != 8:
                        continue
                    if any(all((c[x] == C[x]) if whole else (c[x] <= C[x]) for x in range(4))
                           for C in (type_counts(g, h, j) for j in js)):
                        seen.add((c[0], c[1], c[2] + c[3]) if sensor == "reduced" else c)
                total += sum(f8 // math.prod(math.factorial(x) for x in c) for c in seen)
            else:        # every octant shows empty space; type X is in k_X octants, chosen independently
                assert B > 2 * n
                ks = [(kU, kD, kP) for kU, kD, kP in itertools.product(range(9), repeat=3)
                      if any(all(k <= C and (not whole or k >= 1 or C == 0) for k, C in zip((kU, kD, kP), Ct[:3]))
                             for Ct in (type_counts(g, h, j) for j in js))]
                if sensor == "full":
                    total += sum(math.comb(8, a) * math.comb(8, b) * math.comb(8, c) for a, b, c in ks)
                elif sensor == "reduced":   # placed pegs unseen: only (k_U, k_D) matter
                    total += sum(math.comb(8, a) * math.comb(8, b) for a, b in {(a, b) for a, b, _ in ks})
                else:
                    raise NotImplementedError(sensor)
    return total


@pytest.mark.parametrize("m,n,tmax", [(2, 3, 5), (4, 1, 3), (4, 2, 4), (4, 3, 6), (16, 3, 6), (64, 2, 4)])
@pytest.mark.parametrize("sensor", ["full", "reduced"])
def test_product_forms_equal_the_general_sum(m, n, tmax, sensor):
    assert _product_form(m, n, sensor, tmax) == observations(m, n, sensor, tmax)


@pytest.mark.slow
def test_closed_method_answers_grids_too_large_to_enumerate():
    with pytest.raises(TooLarge):
        check(256, 12, method="formula")
    c = counts(256, 12, method="closed")
    N = 256**3
    assert c["reachable_ground_states_per_t"][-1] == math.comb(N, 12) * (math.comb(N, 12) - 1 + math.comb(N, 11))
    assert c["reachable_observations_reduced"] < c["reachable_observations_faulty"] < c["reachable_observations_full"]
    assert "agrees" not in c["closed_form"] and c["method"] == "closed forms"


def test_counts_reports_agreement_of_all_three_methods():
    c = counts(4, 1, method="auto", tmax=3)
    assert c["closed_form"]["agrees"] and c["enumerated"]["agrees"]
    assert c["reachable_observations_full"] == 461 == c["enumerated"]["reachable_observations_full"]


def test_cli_choices_are_the_methods():
    from analysis.cli import COUNT_METHODS
    assert COUNT_METHODS == METHODS


def test_bad_sensor():
    with pytest.raises(ValueError, match="unknown sensor"):
        observations(4, 1, "xray")
