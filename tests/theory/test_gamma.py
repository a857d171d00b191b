"""A discount gamma < 1: exact scaled values, checked against an independent float solve of the exported
matrices and against the brute-force oracle; gamma = 1 is the undiscounted paper's, unchanged."""
from fractions import Fraction

import numpy as np
import pytest

from hsa_theory import Grid, export_mdp, verify, verify_abstraction
from hsa_theory.solve import cell_types, orbit_of, overt_values, type_q
from hsa_theory.testing import brute_force_verdict, decisions

FULL = lambda v: (v.holding, v.t, v.level, tuple(o.bits for o in v.octants))   # noqa: E731
NO_T = lambda v: (v.holding, v.level, tuple(o.bits for o in v.octants))       # noqa: E731
HAND_ONLY = lambda v: v.holding                                               # noqa: E731
SLOW = pytest.mark.slow


def matrix_q(mdp, gamma: float) -> np.ndarray:
    """Q of every state-action by float backward induction on the exported matrices: the next value is
    discounted on the overt rows only (the sense levels are not), independently of hsa_theory.solve."""
    A = mdp.n_actions
    disc = np.where(mdp.overt_rows(), gamma, 1.0)
    V = np.zeros(mdp.n_states)
    for _ in range(mdp.horizon):
        V = np.where(mdp.terminal, 0.0, (mdp.R + disc * (mdp.P @ V)).reshape(-1, A).max(axis=1))
    return (mdp.R + disc * (mdp.P @ V)).reshape(-1, A)


@pytest.mark.parametrize("gamma", ["0.5", "0.9"])
@pytest.mark.parametrize("m, n, kind", [(2, 1, "ground"), (2, 2, "hsa"), pytest.param(2, 2, "ground", marks=SLOW),
                                        pytest.param(4, 1, "ground", marks=SLOW), pytest.param(4, 1, "hsa", marks=SLOW)])
def test_scaled_q_star_is_the_matrices_discounted_q_star(m, n, kind, gamma):
    """Exact: the solver's scaled integers equal K times the float solve to within 1e-6, while two distinct
    values differ by at least 1 in scaled units (K = 10^tmax at most 10^4 here, so K * Q is at most ~4e4
    and the float solve's rounding, ~1e-16 relative over at most 8 steps, is below 1e-9 in scaled units)."""
    g = Grid(m, n, gamma=gamma)
    K = g.value_scale
    assert K == Fraction(gamma).denominator ** g.tmax
    mdp = export_mdp(g, kind)
    Q = matrix_q(mdp, float(g.gamma))
    tq = type_q(g)
    live = np.flatnonzero(~mdp.terminal)
    for s in live:
        st = mdp.states[s]
        t, pegs, disks = (st[0], st[3], st[4]) if kind == "hsa" else st
        h, j = orbit_of(np.array(pegs), np.array(disks))
        cells = tq[h, j, t][cell_types(g, np.array(pegs), np.array(disks))]   # scaled Q* of every cell
        if kind == "hsa":   # an octant of the focus: its best cell, whatever the level (no discount between levels)
            level, prefix = st[1], st[2]
            per = g.cells_per_octant(level)
            want = cells[prefix * 8 * per:(prefix + 1) * 8 * per].reshape(8, per).max(axis=1)
        else:
            want = cells
        assert np.abs(Q[s] * K - want).max() < 1e-6, (st, Q[s] * K, want)
    assert set(np.rint(Q[mdp.initial].max(axis=1) * K).astype(int)) == {int(overt_values(g)[0, 0, 0])}


def test_gamma_is_read_exactly_and_refused_in_one_line():
    assert Grid(4, 2, gamma="0.9").gamma == Fraction(9, 10) == Grid(4, 2, gamma=0.9).gamma
    assert Grid(4, 2, gamma=1) == Grid(4, 2) and Grid(4, 2).value_scale == 1 and repr(Grid(4, 2)) == "Grid(m=4, n=2, tmax=4)"
    for bad in ("0", "1.01", "-0.5", "x", "nan", "inf", True, "0.123456789"):
        with pytest.raises(ValueError, match="gamma") as e:
            Grid(4, 2, gamma=bad)
        assert "\n" not in str(e.value)
    with pytest.raises(ValueError, match="64-bit"):
        Grid(4, 9, gamma="0.99")   # 100^18 does not fit


def test_undiscounted_record_is_the_default_one():
    """gamma = 1 given in any spelling is the default: the same record, with no gamma key (byte-identical
    JSON); the existing tests' expectations hold at the default."""
    strip = lambda r: {k: v for k, v in r.items() if k != "seconds"}   # noqa: E731
    base = strip(verify(2, 2, "reduced"))
    for one in (1, "1", "1.0", Fraction(1)):
        assert strip(verify(2, 2, "reduced", gamma=one)) == base
    assert "gamma" not in base
    r = verify(2, 2, "reduced", gamma="0.5")
    assert r["gamma"] == 0.5 and r["gamma_exact"] == "1/2"


@pytest.mark.parametrize("gamma", ["0.5", "0.9"])
@pytest.mark.parametrize("m, n", [(2, 1), pytest.param(2, 2, marks=SLOW), pytest.param(4, 1, marks=SLOW)])
def test_discounted_verdicts_agree_with_the_brute_force_oracle(m, n, gamma):
    g = Grid(m, n, gamma=gamma)
    states = list(decisions(g))
    for phi in (FULL, NO_T, HAND_ONLY):
        b = brute_force_verdict(g, phi, states)
        for method in ("exhaustive", "symmetry"):
            v = verify_abstraction(g, phi, method=method).to_dict()
            assert v["q_star_irrelevant"]["class"] == b["q_star_irrelevant"]
            assert v["a_star_irrelevant"] == b["a_star_irrelevant"] and v["pi_star_irrelevant"] == b["pi_star_irrelevant"]
            assert v["observation_classes"] == b["observation_classes"]
            d = v["distance"]
            for k in ("epsilon_q", "epsilon_v", "epsilon_pi"):   # the oracle's exact Fraction, rounded once
                assert d[k] == float(b[k]), (k, d[k], b[k])
            for k, share in b["violating_share"].items():
                assert d["violating_share"][k] == pytest.approx(share, abs=1e-12)


@pytest.mark.slow
def test_the_full_sensor_stays_q_star_irrelevant_under_discount():
    """The paper's proof is undiscounted; the exact check says the theorem holds at gamma < 1 too (here
    m = 4, n = 2 at the paper's tmax = 2n; docs/theory.md gives the whole sweep)."""
    for gamma in ("0.5", "0.99"):
        r = verify(4, 2, "full", gamma=gamma, method="symmetry")
        assert r["q_star_irrelevant"]["class"] and r["distance"]["epsilon_q"] == 0
        assert not verify(4, 2, "reduced", gamma=gamma, method="symmetry")["q_star_irrelevant"]["class"]


@pytest.mark.slow
def test_discounted_hierarchy_and_greedy_loss_in_real_units():
    from hsa_theory.mdp import greedy_loss
    from hsa_theory.views import BUILTIN
    g = Grid(2, 2, gamma="0.5")
    for name in ("full", "reduced", "faulty"):
        v = verify(2, 2, name, gamma="0.5")
        if v["model_irrelevant"]["class"]:
            assert v["q_pi_irrelevant"]["class"] and v["q_star_irrelevant"]["class"]
        if v["q_star_irrelevant"]["class"]:
            assert v["pi_star_irrelevant"]["class"]
    assert greedy_loss(g, FULL) == {"worst_state": 0.0, "worst_start": 0.0, "mean_start": 0.0}
    g = Grid(4, 1, 5, gamma="0.5")
    loss = greedy_loss(g, BUILTIN["reduced"])
    eps = verify_abstraction(g, BUILTIN["reduced"]).to_dict()["distance"]["epsilon_q"]
    assert 0 < loss["worst_state"] <= 2 * eps * g.tmax * g.L   # the docs' bound, which discounting only tightens
    # a multiple of gamma's powers: exact in real units
    assert (Fraction(loss["worst_state"]) * g.value_scale).denominator == 1
