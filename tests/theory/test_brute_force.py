"""verify_abstraction agrees with the brute-force oracle of hsa_theory.testing on tiny grids."""
import pytest

from hsa_theory import Abstraction, Grid, verify, verify_abstraction
from hsa_theory.testing import brute_force_size, brute_force_verdict, decisions
from hsa_theory.verify import SIGMA


def sensor(name):
    sig = SIGMA[name]
    return lambda v: (v.holding, v.t, v.level, tuple(int(sig[o.bits]) for o in v.octants))


ABSTRACTIONS = {
    "full": sensor("full"), "reduced": sensor("reduced"), "faulty": sensor("faulty"),
    "lookahead": Abstraction(lambda v: (v.holding, v.t, v.level),
                             action_key=lambda v, a: v.octants[a].unplaced_peg + 2 * v.octants[a].free_disk),
    "deictic": Abstraction(lambda v: (v.holding, v.t), action_key=lambda v, c: c.index(True), ground=True),
    # the issue's own: full without the level, without t, and with two octants merged
    "no_level": lambda v: (v.holding, v.t, tuple(o.bits for o in v.octants)),
    "no_t": lambda v: (v.holding, v.level, tuple(o.bits for o in v.octants)),
    "merged": lambda v: (v.holding, v.t, v.level, v.octants[0].bits | v.octants[1].bits,
                         tuple(o.bits for o in v.octants[2:])),
    "pegs_only": Abstraction(lambda v: (v.holding, v.t), action_key=lambda v, a: v.octants[a].unplaced_peg),
    "hand_only": lambda v: v.holding,
}
SLOW = pytest.mark.slow
GRIDS = [Grid(2, 1), Grid(2, 2), pytest.param(Grid(2, 3), marks=SLOW), pytest.param(Grid(4, 1), marks=SLOW),
         pytest.param(Grid(4, 1, tmax=5), marks=SLOW), pytest.param(Grid(2, 2, tmax=7), marks=SLOW)]


@pytest.mark.parametrize("grid", GRIDS, ids=lambda g: f"m{g.m}n{g.n}t{g.tmax}")
def test_verify_abstraction_agrees_with_brute_force(grid):
    states = {ground: list(decisions(grid, ground)) for ground in (False, True)}
    for name, phi in ABSTRACTIONS.items():
        brute = brute_force_verdict(grid, phi, states[getattr(phi, "ground", False)])
        v = verify_abstraction(grid, phi, method="exhaustive").to_dict()
        d = v["distance"]
        assert v["q_star_irrelevant"]["class"] == brute["q_star_irrelevant"], name
        assert v["a_star_irrelevant"] == brute["a_star_irrelevant"], name
        assert v["pi_star_irrelevant"] == brute["pi_star_irrelevant"], name
        assert v["observation_classes"] == brute["observation_classes"], name
        assert v["reachable_decision_states"] == brute["decision_states"], name
        assert [d[k] for k in ("epsilon_q", "epsilon_v", "epsilon_pi")] == \
               [brute[k] for k in ("epsilon_q", "epsilon_v", "epsilon_pi")], name
        for k, share in brute["violating_share"].items():
            assert d["violating_share"][k] == pytest.approx(share, abs=1e-12), (name, k)
        if name in SIGMA or name in ("lookahead", "deictic"):   # and the named sensor says the same
            named = verify(grid.m, grid.n, name, tmax=grid.tmax, method="symmetry")
            nd = named["distance"]
            assert [nd[k] for k in ("epsilon_q", "epsilon_v", "epsilon_pi")] == [d[k] for k in ("epsilon_q", "epsilon_v", "epsilon_pi")]
            assert nd["violating_share"] == pytest.approx(d["violating_share"], abs=1e-12), name
            assert named["pi_star_irrelevant"] == v["pi_star_irrelevant"], name


@pytest.mark.slow
def test_the_oracle_sees_failures():
    """Not vacuous: on these grids the oracle finds each property failing for some abstraction."""
    b = brute_force_verdict(Grid(4, 1, tmax=5), ABSTRACTIONS["full"])
    assert not b["q_star_irrelevant"] and b["pi_star_irrelevant"]["class"] and b["epsilon_q"] == 1
    b = brute_force_verdict(Grid(2, 2), ABSTRACTIONS["hand_only"])
    assert not b["pi_star_irrelevant"]["pairwise"] and b["violating_share"]["pi_star"] > 0


def test_the_oracle_refuses_large_grids():
    assert brute_force_size(Grid(4, 2)) > 5e6
    with pytest.raises(ValueError, match="brute force at m=4, n=2"):
        brute_force_verdict(Grid(4, 2), ABSTRACTIONS["full"])
