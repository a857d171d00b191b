"""Abstraction verdicts: two record generators agree, the theorem holds, counterexamples are real."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from brute import brute_q_cells, brute_q_values, random_reachable
from hsa_theory.grid import Grid
from hsa_theory.decisions import exhaustive_records, hall_feasible, realize, symmetry_records
from hsa_theory.sensors import cell_code, faulty_masks, full_masks, reduced_masks
from hsa_theory.solve import orbit_of, q_values, reachable_orbits, type_counts
from hsa_theory.verify import ABSTRACTIONS, SIGMA, verify

CROSS = [(2, 1), (2, 2), (2, 3), (2, 4), (4, 1), pytest.param(8, 1, marks=pytest.mark.slow)]
MASKS = {"full": full_masks, "reduced": reduced_masks, "faulty": faulty_masks}


def _rows(r):
    return set(map(tuple, np.column_stack([r.h, r.j, r.t, r.l, r.S, r.Q]).tolist()))


def _cells(c):
    return set(map(tuple, np.column_stack([c.h, c.j, c.t, c.present, c.qmin, c.qmax]).tolist()))


@pytest.mark.parametrize("m,n", CROSS + [pytest.param(4, 2, marks=pytest.mark.slow)])
def test_exhaustive_and_symmetry_records_are_the_same_set(m, n, request):
    g = Grid(m, n)
    er, ec, _ = request.getfixturevalue("records_4_2") if (m, n) == (4, 2) else exhaustive_records(g)
    sr, sc, _ = symmetry_records(g)
    assert len(er) == len(sr) > 0
    assert _rows(er) == _rows(sr)
    assert _cells(ec) == _cells(sc)


def _shows(sensor, pegs, disks, t, level, prefix, L):
    h = int((np.asarray(pegs) == -1).any())
    return (h, t, level) + tuple(MASKS[sensor](pegs, disks, level, prefix, L))


def _check_counterexample(m, n, sensor, ce):
    """Recompute the counterexample from its states with the brute-force solver and the sensors."""
    g = Grid(m, n)
    states = ce["states"]
    qs = []
    for s in states:
        pegs, disks = np.array(s["pegs"]), np.array(s["disks"])
        assert reachable_orbits(g)[orbit_of(pegs, disks) + (s["t"],)], "witness must be reachable"
        if sensor == "deictic":
            qs.append(brute_q_cells(g, pegs, disks, s["t"]))
        else:
            qs.append(brute_q_values(g, pegs, disks, s["t"], s["level"], s["prefix"]))
    (s1, s2), (q1, q2) = states, qs
    p1, d1, p2, d2 = (np.array(s1["pegs"]), np.array(s1["disks"]), np.array(s2["pegs"]), np.array(s2["disks"]))
    if sensor in MASKS:
        assert _shows(sensor, p1, d1, s1["t"], s1["level"], s1["prefix"], g.L) == \
            _shows(sensor, p2, d2, s2["t"], s2["level"], s2["prefix"], g.L)
        a = ce["action"]
        assert [q1[a], q2[a]] == ce["q_star_at_action"]
        if ce["property"] == "q_star_irrelevant":
            assert q1[a] != q2[a]
        else:  # a*/pi*: the first state's optimal action is not optimal (or not worth as much) in the second
            assert q1[a] == q1.max() and (q2[a] < q2.max() or q1.max() != q2.max())
    else:
        assert (s1["t"], s1["holding"]) == (s2["t"], s2["holding"])
        a1, a2 = ce["actions"]
        if sensor == "lookahead":
            e1 = tuple(reduced_masks(p1, d1, s1["level"], s1["prefix"], g.L))
            e2 = tuple(reduced_masks(p2, d2, s2["level"], s2["prefix"], g.L))
            assert [(m_ >> a1["octant"]) & 1 for m_ in e1] == [(m_ >> a2["octant"]) & 1 for m_ in e2]
            v1, v2 = q1[a1["octant"]], q2[a2["octant"]]
        else:
            assert cell_code(p1, d1, a1["cell"]) == cell_code(p2, d2, a2["cell"])
            v1, v2 = q1[a1["cell"]], q2[a2["cell"]]
        assert [v1, v2] == ce["q_star_at_action"]
        if ce["property"] == "q_star_irrelevant":
            assert v1 != v2


# one (4, 2) exhaustive run here; the CLI test runs the others
@pytest.mark.parametrize("m,n,sensor", [(m, n, s) for m, n in [(2, 1), (2, 2), (2, 3), (4, 1)] for s in ABSTRACTIONS]
                         + [pytest.param(4, 2, "faulty", marks=pytest.mark.slow)])
def test_verdicts_and_counterexamples(m, n, sensor, request):
    records = request.getfixturevalue("records_4_2") if (m, n) == (4, 2) else None
    v = verify(m, n, sensor, method="exhaustive", records=records)
    s = verify(m, n, sensor, method="symmetry")
    for key in ("q_star_irrelevant", "a_star_irrelevant", "pi_star_irrelevant", "observation_classes"):
        assert v[key] == s[key], key
    assert v["exhaustive"] and not s["exhaustive"]
    assert v["states_checked"] == v["reachable_decision_states"]
    if sensor in ("full", "deictic"):  # the theorem (and its one-level analogue)
        assert v["q_star_irrelevant"] == {"pairwise": True, "class": True}
        assert v["counterexample"] is None
    # Q* implies a*, a* implies pi*; pairwise is implied by class
    for key in ("q_star_irrelevant", "a_star_irrelevant", "pi_star_irrelevant"):
        assert v[key]["pairwise"] or not v[key]["class"]
    assert v["a_star_irrelevant"]["class"] or not v["q_star_irrelevant"]["class"]
    assert v["pi_star_irrelevant"]["class"] or not v["a_star_irrelevant"]["class"]
    for ce in list(v["counterexamples"].values()) + list(s["counterexamples"].values()):
        _check_counterexample(m, n, sensor, ce)


@pytest.mark.parametrize("sensor", ["reduced", "lookahead"])
def test_hiding_placed_pegs_breaks_q_star_as_soon_as_a_peg_can_be_placed(sensor):
    # with n = 1 no peg stands on a disk at a decision time; with n = 2 one can (t = 3)
    assert verify(2, 1, sensor)["q_star_irrelevant"]["pairwise"]
    assert not verify(2, 2, sensor)["q_star_irrelevant"]["pairwise"]


@pytest.mark.slow
def test_paper_configuration_is_decided_by_symmetry():
    v = verify(16, 3, "full")
    assert v["method"] == "symmetry" and not v["exhaustive"] and v["proved"]
    assert v["q_star_irrelevant"]["class"] and v["a_star_irrelevant"]["class"] and v["pi_star_irrelevant"]["class"]
    r = verify(16, 3, "reduced")
    assert not r["q_star_irrelevant"]["pairwise"]
    assert r["counterexample"]["states"][0]["picture"].count("\n") < 20  # drawn around the focus


def test_unknown_sensor_is_named():
    with pytest.raises(ValueError, match="unknown sensor 'bogus'"):
        verify(2, 1, "bogus")


@settings(max_examples=60)
@given(seed=st.integers(0, 2**31), mn=st.sampled_from([(2, 2), (2, 3), (4, 1), (4, 2), (8, 2), (16, 3)]))
def test_equal_full_observations_have_equal_q_star(seed, mn):
    """The theorem on random reachable states: a random state and a differently laid-out state with
    the same full observation (built from its record, possibly with another number of placed pegs)."""
    g = Grid(*mn)
    rng = np.random.default_rng(seed)
    pegs, disks, t, level, prefix = random_reachable(g, rng)
    if t >= g.tmax:
        return
    h, _ = orbit_of(pegs, disks)
    obs = _shows("full", pegs, disks, t, level, prefix, g.L)
    S = [sum(((m_ >> a) & 1) << k for k, m_ in enumerate(obs[3:])) for a in range(8)]
    s = 8 ** (g.L - level)
    reach = reachable_orbits(g)
    js = [j for j in range(g.n + 1 - h) if reach[h, j, t] and
          hall_feasible(np.array(S), type_counts(g, h, j), s, g.n_cells - 8 * s)]
    assert js, "the observed state itself must be realisable"
    j2 = int(rng.choice(js))
    pegs2, disks2, prefix2 = realize(g, h, j2, level, S, rng)
    assert _shows("full", pegs2, disks2, t, level, prefix2, g.L) == obs
    q1 = q_values(g, pegs, disks, t, level, prefix)
    q2 = q_values(g, pegs2, disks2, t, level, prefix2)
    assert (q1 == q2).all()
    if g.n_cells <= 8 or (mn == (4, 1)):
        assert (q1 == brute_q_values(g, pegs2, disks2, t, level, prefix2)).all()


def test_sigma_tables_match_the_sensors():
    g = Grid(2, 4)
    rng = np.random.default_rng(5)
    for _ in range(50):
        pegs, disks, t, level, prefix = random_reachable(g, rng)
        full = full_masks(pegs, disks, level, prefix, g.L)
        S = np.array([sum(((m_ >> a) & 1) << k for k, m_ in enumerate(full)) for a in range(8)])
        for name, fn in MASKS.items():
            got = fn(pegs, disks, level, prefix, g.L)
            want = [sum(((SIGMA[name][S[a]] >> k) & 1) << a for a in range(8)) for k in range(len(got))]
            assert list(got) == want, name


@pytest.mark.slow
def test_full_sensor_beyond_the_papers_horizon():
    """The theorem assumes tmax = 2n.  The full sensor stays Q*-irrelevant a little beyond (m = 4, n = 1
    up to tmax = 4 = 2n + 2; m = 16, n = 3 up to 7 = 2n + 1) and then breaks (the issue's cases)."""
    for t in range(1, 5):
        assert verify(4, 1, "full", tmax=t)["q_star_irrelevant"]["class"], t
    v = verify(4, 1, "full", tmax=5)
    assert not v["q_star_irrelevant"]["class"] and v["pi_star_irrelevant"]["class"]
    assert v["observation_classes"] == 801 and v["tmax"] == 5 and v["distance"]["epsilon_q"] == 1
    assert v["counterexample"]["states"][0]["t"] < 5
    assert "tmax" not in verify(4, 1, "full")   # the paper's horizon is implied
    assert verify(16, 3, "full", tmax=7)["q_star_irrelevant"]["class"]
    assert not verify(16, 3, "full", tmax=8)["q_star_irrelevant"]["class"]


def test_horizon_is_refused_outside_the_records_range():
    with pytest.raises(ValueError, match="tmax <= 63"):
        verify(2, 1, "full", tmax=64)
    with pytest.raises(ValueError, match="tmax"):
        verify(2, 1, "full", tmax=0)
