"""export_mdp: explicit matrices that another solver can use, checked by numpy/scipy backward induction."""
import numpy as np
import pytest

from hsa_theory import Grid, export_mdp
from hsa_theory.mdp import EXPORT_LIMIT, export_size
from hsa_theory.solve import overt_values, q_cells, q_values


def backward_induction(mdp):
    """V* and Q* by undiscounted backward induction on the matrices alone (V = 0 at terminal states)."""
    V = np.zeros(mdp.n_states)
    for _ in range(mdp.horizon):
        Q = (mdp.R + mdp.P @ V).reshape(-1, mdp.n_actions)
        V = np.where(mdp.terminal, 0.0, Q.max(axis=1))
    return V, (mdp.R + mdp.P @ V).reshape(-1, mdp.n_actions)


@pytest.mark.parametrize("grid,kind", [(Grid(2, 1), "ground"), (Grid(2, 2), "ground"), (Grid(2, 3), "hsa"),
                                       (Grid(4, 1), "ground"), (Grid(4, 1), "hsa"),
                                       pytest.param(Grid(4, 1, tmax=5), "hsa", marks=pytest.mark.slow)])
def test_v_star_is_n_from_every_start_and_q_star_matches_the_exact_solver(grid, kind):
    mdp = export_mdp(grid, kind)
    S, A = mdp.n_states, mdp.n_actions
    assert mdp.P.shape == (S * A, S) and mdp.R.shape == (S * A,) and mdp.P.shape[0] == export_size(grid, kind)
    assert np.allclose(np.asarray(mdp.P.sum(axis=1)).ravel(), 1.0)   # every row a distribution
    V, Q = backward_induction(mdp)
    assert set(V[mdp.initial].tolist()) == {float(overt_values(grid)[0, 0, 0])}
    if grid.tmax == 2 * grid.n:
        assert set(V[mdp.initial].tolist()) == {float(grid.n)}   # the paper's V* = n
    assert not mdp.terminal[mdp.initial].any() and (V[mdp.terminal] == 0).all()
    rng = np.random.default_rng(0)
    for i in rng.choice(np.flatnonzero(~mdp.terminal), size=40, replace=False):
        d = mdp.decode(int(i))
        pegs, disks = np.array(d["pegs"], np.int64), np.array(d["disks"], np.int64)
        exact = (q_values(grid, pegs, disks, d["t"], d["level"], d["prefix"]) if kind == "hsa"
                 else q_cells(grid, pegs, disks, d["t"]))
        assert Q[i].tolist() == exact.tolist(), d


def test_refusals_are_one_line():
    with pytest.raises(ValueError, match="unknown kind 'tabular'"):
        export_mdp(Grid(2, 1), "tabular")
    assert export_size(Grid(4, 2), "ground") > EXPORT_LIMIT
    with pytest.raises(ValueError, match="would build .* state-actions, over") as e:
        export_mdp(Grid(4, 2), "ground")
    assert "\n" not in str(e.value)


def full(v):
    return (v.holding, v.t, v.level, tuple(o.bits for o in v.octants))


def test_greedy_loss_is_zero_for_a_q_star_irrelevant_abstraction_and_positive_for_a_blind_one():
    from hsa_theory.mdp import greedy_loss
    for grid in (Grid(2, 2), Grid(4, 1)):
        assert greedy_loss(grid, full) == {"worst_state": 0.0, "worst_start": 0.0, "mean_start": 0.0}
    blind = greedy_loss(Grid(2, 2), lambda v: v.holding)   # sees only the hand: greedy picks by class means
    assert 0 < blind["mean_start"] <= blind["worst_start"] <= blind["worst_state"]
    assert blind["worst_start"] <= 2   # never more than V* = n


@pytest.mark.slow
def test_greedy_loss_of_the_reduced_sensor_past_the_papers_horizon():
    from hsa_theory.mdp import greedy_loss
    from hsa_theory.verify import SIGMA
    reduced = lambda v: (v.holding, v.t, v.level, tuple(int(SIGMA["reduced"][o.bits]) for o in v.octants))
    assert greedy_loss(Grid(4, 1), reduced)["worst_state"] == 0
    assert greedy_loss(Grid(4, 1, tmax=5), reduced) == {"worst_state": 1.0, "worst_start": 1.0, "mean_start": 1.0}
    with pytest.raises(ValueError, match="state abstraction"):
        from hsa_theory import Abstraction
        greedy_loss(Grid(2, 1), Abstraction(full, action_key=lambda v, a: a))


def test_decision_view_of_a_concrete_state_matches_the_records():
    from hsa_theory.verify import decision_records
    from hsa_theory.views import decision_view
    from hsa_theory.decisions import realize
    grid = Grid(4, 2)
    rows = decision_records(grid, "symmetry")[0]
    for r in np.random.default_rng(1).choice(len(rows), 50, replace=False):
        pegs, disks, prefix = realize(grid, int(rows.h[r]), int(rows.j[r]), int(rows.l[r]), rows.S[r])
        v = decision_view(grid, pegs, disks, int(rows.t[r]), int(rows.l[r]), prefix)
        assert [o.bits for o in v.octants] == rows.S[r].tolist() and v.holding == bool(rows.h[r])


@pytest.mark.parametrize("grid", [Grid(2, 2), Grid(2, 3), pytest.param(Grid(4, 1), marks=pytest.mark.slow),
                                  pytest.param(Grid(4, 1, tmax=5), marks=pytest.mark.slow)], ids=str)
def test_greedy_loss_stays_under_the_approximate_abstraction_bound(grid):
    """docs/abstraction-distance.md: V* - V^greedy <= 2 epsilon_q H, H = tmax * L decisions."""
    from hsa_theory import verify_abstraction
    from hsa_theory.mdp import greedy_loss
    from hsa_theory.verify import SIGMA
    for name in ("full", "reduced", "faulty"):
        phi = (lambda sig: lambda v: (v.holding, v.t, v.level, tuple(int(sig[o.bits]) for o in v.octants)))(SIGMA[name])
        eps = verify_abstraction(grid, phi).to_dict()["distance"]["epsilon_q"]
        loss = greedy_loss(grid, phi)
        assert loss["worst_state"] <= 2 * eps * grid.tmax * grid.L, name
        assert (eps == 0) <= (loss["worst_state"] == 0)   # Q*-irrelevant: nothing lost
