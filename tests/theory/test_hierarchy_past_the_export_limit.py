"""Past the explicit limit (m = 4, n = 2) model- and Q^pi-irrelevance are "not decided" by ``hsa verify``; one
witness, computed here from two concrete states, shows both failing there for the full, reduced and faulty
sensors (Q^pi of the uniform policy), though Q* agrees: a focus does not show how many pegs are placed elsewhere."""
import numpy as np

from hsa_theory import Grid, verify
from hsa_theory.solve import q_values
from hsa_theory.views import BUILTIN, decision_view
from hsa_theory.world import move_effect

GRID = Grid(4, 2)   # tmax = 4; level-1 octant of cell c: c >> 3, level-2 octant: c & 7


def play(pegs, disks, cells):
    """The ground state after moving on ``cells`` from a start state, and the rewards."""
    p, d = np.array(pegs, np.int64), np.array(disks, np.int64)
    rewards = [move_effect(p, d, c) for c in cells]
    return p, d, rewards


def v_uniform(pegs, disks, t) -> float:
    """V of the uniform abstract policy at a level-1 decision: 8 octants uniformly at each level is a uniform
    cell; every path of the remaining stages, exactly."""
    if t == GRID.tmax:
        return 0.0
    total = 0.0
    for c in range(GRID.n_cells):
        p = pegs.copy()
        total += move_effect(p, disks, c) + v_uniform(p, disks, t + 1)
    return total / GRID.n_cells


def test_a_witness_that_full_reduced_and_faulty_are_neither_q_pi_nor_model_irrelevant_at_4_2():
    start_pegs, disks = [24, 32], [8, 16]
    a, d, ra = play(start_pegs, disks, [24, 8])    # grasp a peg, place it on a disk: one placed
    b, _, rb = play(start_pegs, disks, [24, 40])   # grasp it, put it down off the disks: none placed
    assert ra == [0, 1] and rb == [0, 0]
    t, level, prefix = 2, 2, 7                     # the focus: the empty level-1 octant 7 (cells 56..63)
    va, vb = (decision_view(GRID, p, d, t, level, prefix) for p in (a, b))
    for name in ("full", "reduced", "faulty", "lookahead"):
        assert BUILTIN[name].phi(va) == BUILTIN[name].phi(vb), name   # one class for every focus sensor
    assert (q_values(GRID, a, d, t, level, prefix) == q_values(GRID, b, d, t, level, prefix)).all()   # Q* agrees
    # Q^pi of the uniform policy at octant 0 (the empty cell 56): V of the next stage, which differs
    qa, qb = v_uniform(a, d, t + 1), v_uniform(b, d, t + 1)
    assert (qa, qb) == (-1 / 64, 0.0)              # a random last move may lift the placed peg off its disk
    # (lookahead's uniform policy over action keys also gives that cell a positive chance: V < 0 = V there too)
    # model: the same action leads to level-1 views of different classes (octant 1: a placed peg vs a free disk)
    na, nb = (decision_view(GRID, p, d, t + 1, 1, 0) for p in (a, b))
    for name in ("full", "reduced", "faulty"):
        assert BUILTIN[name].phi(na) != BUILTIN[name].phi(nb), name
    # and the verify record says it does not decide them there, with the reason
    v = verify(4, 2, "full", method="symmetry")
    assert v["q_pi_irrelevant"]["class"] is None and "state-actions" in v["q_pi_irrelevant"]["reason"]
