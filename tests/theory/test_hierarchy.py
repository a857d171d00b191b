"""Model- and Q^pi-irrelevance (hsa_theory.hierarchy): the built-in verdicts, counterexamples recomputed from the
rules, Q^pi recomputed from the exported matrices, and Li, Walsh & Littman's chain on random abstractions."""
import functools

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from hsa_theory import Grid, verify, verify_abstraction
from hsa_theory.hierarchy import hierarchy_verdicts
from hsa_theory.mdp import export_mdp
from hsa_theory.solve import type_q
from hsa_theory.testing import coarsenings
from hsa_theory.verify import ABSTRACTIONS, decision_records
from hsa_theory.views import BUILTIN, BadAbstraction, decision_view
from hsa_theory.world import hsa_step

# (model, Q^pi) for full, reduced, faulty, lookahead, deictic
TABLE = {(2, 1): "TT TT TT TT TT", (2, 2): "TT FF TT FF FF", (2, 3): "TT FF TT FF FF", (4, 1): "FT FT FT FT TT"}
GRIDS = [pytest.param(m, n, marks=[pytest.mark.slow] if (m, n) in ((2, 3), (4, 1)) else [])
         for m, n in TABLE]
CHAIN = ("model_irrelevant", "q_pi_irrelevant", "q_star_irrelevant", "a_star_irrelevant", "pi_star_irrelevant")


@functools.lru_cache(maxsize=None)
def records(m, n):
    return decision_records(Grid(m, n), "exhaustive")


def chain(record: dict) -> list[bool]:
    return [record[k]["class"] for k in CHAIN]


def assert_chain(flags: list[bool], what) -> None:
    """A stronger property implies every weaker one: no True after a False... read the other way round."""
    for strong, weak, a, b in zip(CHAIN, CHAIN[1:], flags, flags[1:]):
        assert not a or b, f"{what}: {strong} holds but {weak} does not"


@pytest.mark.parametrize("m,n", GRIDS)
def test_builtin_verdicts_and_their_chain(m, n):
    got = []
    for s in ABSTRACTIONS:
        v = verify(m, n, s, method="exhaustive", records=records(m, n))
        got.append("".join("T" if v[k]["class"] else "F" for k in CHAIN[:2]))
        assert_chain(chain(v), (m, n, s))
        for k in CHAIN[:2]:
            assert v[k]["pairwise"] == v[k]["class"]
            assert (v[k]["counterexample"] is None) == v[k]["class"]
    assert " ".join(got) == TABLE[m, n]


def test_model_counterexample_is_real():
    """full at m = 4, n = 1: one class, one octant, successors in two classes (recomputed by the kernels)."""
    g = Grid(4, 1)
    ce = hierarchy_verdicts(g, BUILTIN["full"])["model_irrelevant"]["counterexample"]
    phi = BUILTIN["full"].phi
    nxt = []
    for s in ce["states"]:
        pegs, disks = np.array(s["pegs"]), np.array(s["disks"])
        assert repr(phi(decision_view(g, pegs, disks, s["t"], s["level"], s["prefix"]))) == ce["phi"]
        r, t, level, prefix = hsa_step(pegs, disks, s["t"], s["level"], s["prefix"], s["action"], g.L)
        nxt.append((r, phi(decision_view(g, pegs, disks, t, level, prefix))))
    assert ce["states"][0]["action"] == ce["states"][1]["action"] and nxt[0] != nxt[1]


def uniform_q_pi(g: Grid) -> dict:
    """Q^pi of the uniform policy per decision view, from the exported matrices (not hsa_theory.hierarchy);
    the views must each have one Q^pi (asserted)."""
    mdp = export_mdp(g, "hsa")
    V = np.zeros(mdp.n_states)
    for _ in range(mdp.horizon):
        V = np.where(mdp.terminal, 0.0, (mdp.R + mdp.P @ V).reshape(-1, 8).mean(axis=1))
    Q = (mdp.R + mdp.P @ V).reshape(-1, 8)
    table = {}
    for i in np.flatnonzero(~mdp.terminal):
        t, level, prefix, pegs, disks = mdp.states[i]
        q = tuple(np.round(Q[i], 9).tolist())
        assert table.setdefault(decision_view(g, pegs, disks, t, level, prefix), q) == q
    return table


@pytest.mark.parametrize("m,n", GRIDS)
def test_coarsest_q_pi_irrelevant_abstraction_is_q_star_irrelevant(m, n):
    """phi = the view's uniform Q^pi: the coarsest Q^pi-irrelevant abstraction of the views.  Every Q^pi-irrelevant
    phi refines it, so its being Q*-irrelevant proves Q^pi => Q* on this grid (LWL's proof needs every policy)."""
    g = Grid(m, n)
    table = uniform_q_pi(g)
    phi = table.__getitem__
    h = hierarchy_verdicts(g, phi)
    assert h["q_pi_irrelevant"]["class"] and not h["model_irrelevant"]["class"]
    assert verify_abstraction(g, phi, method="exhaustive", records=records(m, n)).q_star_irrelevant


def test_q_pi_counterexample_matches_the_matrices():
    g = Grid(2, 2)
    ce = hierarchy_verdicts(g, BUILTIN["reduced"])["q_pi_irrelevant"]["counterexample"]
    table = uniform_q_pi(g)
    q = [table[decision_view(g, s["pegs"], s["disks"], s["t"], s["level"], s["prefix"])][s["action"]]
         for s in ce["states"]]
    assert q[0] != q[1] and q == pytest.approx([s["q_pi"] for s in ce["states"]])


def pi_star(g: Grid):
    """The uniform policy over optimal octants, from the orbit Q* (at m = 2 a view shows every cell)."""
    q = type_q(g)

    def policy(v):
        j = sum(o.placed_peg for o in v.octants)
        best = np.array([max(q[int(v.holding), j, v.t, x] for x in range(4) if o[x]) for o in v.octants])
        on = best == best.max()
        return on / on.sum()
    return policy


def test_q_pi_of_the_optimal_policy_is_q_star():
    """With pi = pi*, Q^pi = Q*: Q^pi-irrelevance then reads as Q*-irrelevance, sensor by sensor."""
    g = Grid(2, 2)
    for s in ("full", "reduced", "faulty"):
        h = hierarchy_verdicts(g, BUILTIN[s], policy=pi_star(g))
        assert h["q_pi_irrelevant"]["policy"] == "policy"
        assert h["q_pi_irrelevant"]["class"] == verify(2, 2, s, records=records(2, 2))["q_star_irrelevant"]["class"], s


@pytest.mark.slow
def test_refusals_are_one_line():
    with pytest.raises(ValueError, match=r"^model- and Q\^pi-irrelevance take the explicit MDP.*over 5e\+06$"):
        hierarchy_verdicts(Grid(4, 2), BUILTIN["full"])
    with pytest.raises(ValueError, match="state abstraction only"):
        hierarchy_verdicts(Grid(2, 1), BUILTIN["lookahead"], policy=lambda v: [1 / 8] * 8)
    with pytest.raises(BadAbstraction, match="8 non-negative probabilities"):
        hierarchy_verdicts(Grid(2, 1), BUILTIN["full"], policy=lambda v: [1, 0])
    v = verify(4, 2, "full", records=records(4, 2))
    assert v["model_irrelevant"]["class"] is None and "state-actions" in v["model_irrelevant"]["reason"]


# ------------------------------------------------------------------ the chain on random abstractions
@settings(max_examples=40)
@given(grid=st.sampled_from([(2, 1), (2, 2)]), phi=coarsenings())
def test_the_hierarchy_holds_on_random_coarsenings(grid, phi):
    g = Grid(*grid)
    v = verify_abstraction(g, phi, method="exhaustive", records=records(*grid)).to_dict()
    assert_chain(chain(v), grid)


@pytest.mark.slow
@settings(max_examples=15)
@given(phi=coarsenings())
def test_the_hierarchy_holds_on_random_coarsenings_at_m4(phi):
    g = Grid(4, 1)
    assert_chain(chain(verify_abstraction(g, phi, method="exhaustive", records=records(4, 1)).to_dict()), (4, 1))


def test_hsa_verify_shows_both_classes(capsys):
    import json

    from analysis.cli import main
    assert main(["verify", "--m", "2", "--n", "2", "--sensor", "reduced", "--json"]) == 0
    v = json.loads(capsys.readouterr().out)
    for k in CHAIN[:2]:
        assert v[k]["class"] is False and v[k]["counterexample"]["states"][0]["picture"]
    assert v["q_pi_irrelevant"]["policy"] == "uniform"
    assert main(["verify", "--m", "4", "--n", "1", "--sensor", "full"]) == 0
    out = capsys.readouterr().out
    assert "model-irrelevant    NO" in out and "Q^pi-irrelevant     yes" in out and "model_irrelevant fails" in out
