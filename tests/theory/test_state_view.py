"""A concrete-state abstraction (``Abstraction(phi, state=True)``): decided state by state, it agrees with the
decision-record verdicts of the same abstraction, and is refused where it cannot be served."""
import json

import numpy as np
import pytest

from hsa_theory import Abstraction, Grid, verify, verify_abstraction
from hsa_theory.grid import cell_xyz
from hsa_theory.sensors import SENSORS, SIGMA
from hsa_theory.solve import foci_per_ground_state, reachable_ground_states
from hsa_theory.testing import brute_force_verdict, decisions
from hsa_theory.views import SAMPLE, StateView


def octant_bits(s: StateView) -> list[int]:
    """Each focus octant's Contents bits, from cell coordinates (not from hsa_theory.views.decision_view)."""
    (cx, cy, cz), side = s.focus_box
    half, L = side // 2, s.m.bit_length() - 1
    bits = [0] * 8
    for c, contents in enumerate(s.cells):
        x, y, z = cell_xyz(c, L)
        if cx <= x < cx + side and cy <= y < cy + side and cz <= z < cz + side:
            bits[4 * (x - cx >= half) + 2 * (y - cy >= half) + (z - cz >= half)] |= contents.bits
    return bits


def state_sensor(name: str) -> Abstraction:
    sig = SIGMA[name]
    return Abstraction(lambda s: (s.holding, s.t, s.level, tuple(int(sig[b]) for b in octant_bits(s))),
                       name=name, state=True)


STATE_LOOKAHEAD = Abstraction(lambda s: (s.holding, s.t, s.level), name="lookahead", state=True,
                              action_key=lambda s, a: int(SIGMA["reduced"][octant_bits(s)[a]]))
AS_STATE_PHI = {**{s: state_sensor(s) for s in SENSORS}, "lookahead": STATE_LOOKAHEAD}
"""The built-in abstractions over the augmented MDP, written over concrete states (Deictic Image Mapping reads
the ground MDP, so it has no concrete-state form here)."""
SAME = ("q_star_irrelevant", "a_star_irrelevant", "pi_star_irrelevant", "model_irrelevant", "q_pi_irrelevant",
        "observation_classes", "reachable_decision_states", "greedy_loss")


def verdicts(v: dict) -> dict:
    out = {k: ({p: v[k][p] for p in ("pairwise", "class")} if isinstance(v[k], dict) and "class" in v[k] else v[k])
           for k in SAME}
    d = v["distance"]
    out["distance"] = {k: d[k] for k in ("epsilon_q", "epsilon_v", "epsilon_pi")}
    return out


@pytest.mark.parametrize("sensor", AS_STATE_PHI)
@pytest.mark.parametrize("m,n", [(2, 1), (2, 2), pytest.param(4, 1, marks=pytest.mark.slow)])
def test_builtin_sensors_as_concrete_state_phis_give_the_named_verdicts(sensor, m, n):
    grid = Grid(m, n)
    named = verify(m, n, sensor, method="exhaustive")
    mine = verify_abstraction(grid, AS_STATE_PHI[sensor]).to_dict()
    assert set(mine) == set(named) and mine["method"] == "exhaustive"
    assert verdicts(mine) == verdicts(named)
    assert mine["distance"]["violating_share"] == pytest.approx(named["distance"]["violating_share"], abs=1e-12)
    # one record per reachable augmented state
    assert mine["distinct_records"] == mine["states_checked"] == reachable_ground_states(grid) * foci_per_ground_state(grid)


@pytest.mark.slow
def test_exact_peg_positions_refine_full_and_are_q_star_irrelevant_a_blind_phi_is_not():
    grid = Grid(4, 1)
    exact = verify_abstraction(grid, Abstraction(lambda s: (s.holding, s.t, s.level, s.focus, s.pegs, s.disks),
                                                 state=True, name="exact"))
    full = verify(4, 1, "full")
    assert exact.q_star_irrelevant and exact.model_irrelevant   # finer than the octants: sees where each cell is
    assert exact.to_dict()["observation_classes"] > full["observation_classes"]
    assert not full["model_irrelevant"]["class"]    # the full sensor does not see positions within an octant
    blind = verify_abstraction(grid, Abstraction(lambda s: 0, state=True)).to_dict()
    assert not blind["q_star_irrelevant"]["class"] and blind["observation_classes"] == 1
    ce = blind["counterexample"]   # the counterexample is the concrete states themselves, Q* recomputed
    assert ce["property"] == "q_star_irrelevant" and ce["q_star_at_action"][0] != ce["q_star_at_action"][1]
    g = blind["greedy_loss"]
    assert 0 < g["worst_state"] <= g["bound"] == 2 * blind["distance"]["epsilon_q"] * grid.tmax * grid.L


def test_phi_is_called_once_per_state():
    grid = Grid(2, 2)
    calls = []

    def phi(s):
        calls.append(s)
        return (s.holding, s.pegs)

    v = verify_abstraction(grid, Abstraction(phi, state=True))
    states = reachable_ground_states(grid) * foci_per_ground_state(grid)
    # once per state, plus the repeat calls that check phi is a function of its view; model, Q^pi and the
    # greedy loss reuse the answers
    assert len(calls) == states + SAMPLE and len(set(calls)) == states
    assert all(isinstance(c, StateView) for c in calls)
    assert not v.q_star_irrelevant and v.model_irrelevant is False


@pytest.mark.parametrize("kw,grid,needle", [
    ({"method": "symmetry"}, Grid(2, 1), "method exhaustive"),
    ({}, Grid(4, 2), "145,152,000 reachable augmented states, over 500,000"),
])
def test_concrete_state_view_refused_in_one_line(kw, grid, needle):
    with pytest.raises(ValueError, match=needle) as e:
        verify_abstraction(grid, Abstraction(lambda s: s, state=True), **kw)
    assert "\n" not in str(e.value)
    with pytest.raises(ValueError, match="not both"):
        Abstraction(lambda s: s, action_key=lambda s, c: 0, ground=True, state=True)


def test_greedy_loss_block_in_every_record():
    v = verify(2, 2, "reduced")
    g = v["greedy_loss"]
    assert g == {"worst_state": 0.0, "worst_start": 0.0, "mean_start": 0.0, "bound": 2 * 1 * 4, "horizon": 4}
    assert "greedy loss" in str(verify_abstraction(Grid(2, 2), state_sensor("reduced")))
    look = verify(2, 1, "lookahead")["greedy_loss"]
    assert look["worst_state"] is None and "state abstractions" in look["reason"]


def test_cli_takes_a_concrete_state_abstraction_from_a_file(tmp_path, capsys):
    from analysis.cli import main
    f = tmp_path / "mine.py"
    f.write_text("from hsa_theory import Abstraction\n"
                 "exact = Abstraction(lambda s: (s.holding, s.t, s.level, s.focus, s.pegs, s.disks), state=True)\n")
    assert main(["verify", "--m", "2", "--n", "1", "--abstraction", f"{f}:exact", "--json"]) == 0
    v = json.loads(capsys.readouterr().out)
    assert v["sensor"] == "exact" and v["q_star_irrelevant"]["class"] and v["observation_classes"] == 120
    assert main(["verify", "--m", "2", "--n", "1", "--abstraction", f"{f}:exact", "--method", "symmetry"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and "method exhaustive" in err


@pytest.mark.parametrize("grid", [Grid(2, 1), Grid(2, 2), pytest.param(Grid(2, 2, tmax=5), marks=pytest.mark.slow),
                                  pytest.param(Grid(4, 1), marks=pytest.mark.slow)],
                         ids=lambda g: f"m{g.m}n{g.n}t{g.tmax}")
def test_concrete_state_verdicts_agree_with_the_brute_force_oracle(grid):
    states = list(decisions(grid, state=True))
    mine = {**AS_STATE_PHI,
            "exact": Abstraction(lambda s: (s.holding, s.t, s.level, s.focus, s.pegs, s.disks), state=True),
            "pegs_only": Abstraction(lambda s: (s.holding, s.t, s.level, s.pegs), state=True),
            "blind": Abstraction(lambda s: 0, state=True),
            "no_focus": Abstraction(lambda s: (s.holding, s.t, s.level, s.pegs, s.disks), state=True)}
    for name, abst in mine.items():
        brute = brute_force_verdict(grid, abst, states)
        v = verify_abstraction(grid, abst).to_dict()
        assert v["q_star_irrelevant"]["class"] == brute["q_star_irrelevant"], name
        for k in ("a_star_irrelevant", "pi_star_irrelevant", "observation_classes"):
            assert v[k] == brute[k], (name, k)
        assert v["reachable_decision_states"] == brute["decision_states"], name
        assert [v["distance"][k] for k in ("epsilon_q", "epsilon_v", "epsilon_pi")] == \
               [brute[k] for k in ("epsilon_q", "epsilon_v", "epsilon_pi")], name
        assert v["distance"]["violating_share"] == pytest.approx(brute["violating_share"], abs=1e-12), name


@pytest.mark.parametrize("name", ["full", "reduced"])
def test_a_state_view_is_decided_at_gamma_below_one_as_the_named_sensor(name):
    """Under discount the concrete-state records carry the solvers' scaled values: the same verdicts and the same
    distances (in real units) as the named sensor's decision records, and the oracle's verdict."""
    grid = Grid(2, 2, gamma="0.5")
    mine, named = verify_abstraction(grid, AS_STATE_PHI[name]).to_dict(), verify(2, 2, name, gamma="0.5")
    for k in ("q_star_irrelevant", "a_star_irrelevant", "pi_star_irrelevant", "observation_classes"):
        assert mine[k] == named[k], k
    for k in ("epsilon_q", "epsilon_v", "epsilon_pi"):
        assert mine["distance"][k] == named["distance"][k], k
    assert brute_force_verdict(grid, AS_STATE_PHI[name])["q_star_irrelevant"] == (name == "full")
