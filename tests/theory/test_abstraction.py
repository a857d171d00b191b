"""A user's abstraction: the built-in ones written as ``phi`` decide exactly as the named ones."""
import json

import numpy as np
import pytest

import hsa_theory
from hsa_theory import Abstraction, Grid, verify, verify_abstraction
from hsa_theory.verify import ABSTRACTIONS, SIGMA, decision_records
from hsa_theory.views import BadAbstraction, DecisionView, load_abstraction


def sensor_phi(name):
    sig = SIGMA[name]
    return lambda v: (v.holding, v.t, v.level, tuple(int(sig[o.bits]) for o in v.octants))


LOOKAHEAD = Abstraction(lambda v: (v.holding, v.t, v.level),
                        action_key=lambda v, a: v.octants[a].unplaced_peg + 2 * v.octants[a].free_disk,
                        name="lookahead")
DEICTIC = Abstraction(lambda v: (v.holding, v.t), action_key=lambda v, cell: cell.index(True), ground=True,
                      name="deictic")
AS_PHI = {"full": sensor_phi("full"), "reduced": sensor_phi("reduced"), "faulty": sensor_phi("faulty"),
          "lookahead": LOOKAHEAD, "deictic": DEICTIC}


def comparable(v: dict) -> dict:
    """A verdict without its timings, and encodings without their labels (a user's keys are named by repr)."""
    v = json.loads(json.dumps(v))
    v.pop("seconds")
    for ce in [v["counterexample"], *v["counterexamples"].values()]:
        if ce:
            ce.pop("encoding", None)
    return v


@pytest.mark.parametrize("sensor", ABSTRACTIONS)
@pytest.mark.parametrize("m,n", [(2, 1), (2, 2), (4, 1), pytest.param(4, 2, marks=pytest.mark.slow)])
def test_builtin_sensors_written_as_phi_give_identical_records(sensor, m, n, request):
    grid = Grid(m, n)
    rec = request.getfixturevalue("records_4_2") if (m, n) == (4, 2) else decision_records(grid, "exhaustive")
    named = verify(m, n, sensor, method="exhaustive", records=rec)
    mine = verify_abstraction(grid, AS_PHI[sensor], method="exhaustive", records=rec).to_dict()
    assert set(mine) == set(named)
    assert mine.pop("sensor") == getattr(AS_PHI[sensor], "name", "<lambda>")
    named.pop("sensor")
    assert comparable(mine) == comparable(named)


@pytest.mark.slow
def test_builtin_sensors_as_phi_by_symmetry_at_the_paper_grid():
    grid = Grid(16, 3)
    rec = decision_records(grid, "symmetry")
    for sensor in ("full", "reduced", "lookahead"):
        named = comparable(verify(16, 3, sensor, records=rec))
        mine = comparable(verify_abstraction(grid, AS_PHI[sensor], records=rec).to_dict())
        named.pop("sensor"), mine.pop("sensor")
        assert mine == named, sensor


@pytest.mark.slow
def test_phi_is_called_once_per_distinct_view(records_4_2):
    rows = records_4_2[0]
    calls = []

    def phi(v):
        calls.append(v)
        return (v.holding, v.level, tuple(o.bits for o in v.octants))   # no t: merges stages

    v = verify_abstraction(Grid(4, 2), phi, records=records_4_2)
    views = {(int(h), int(t), int(l), tuple(S)) for h, t, l, S in zip(rows.h, rows.t, rows.l, rows.S.tolist())}
    from hsa_theory.views import SAMPLE
    assert len(calls) == len(views) + SAMPLE < len(rows) + SAMPLE
    assert all(isinstance(c, DecisionView) and len(c.octants) == 8 for c in calls)
    assert not v.q_star_irrelevant and v.to_dict()["counterexample"]["property"] == "q_star_irrelevant"


@pytest.mark.slow
def test_issue_findings_full_without_level_holds_merging_octants_breaks(records_4_2):
    no_level = verify_abstraction(Grid(4, 2), lambda v: (v.holding, v.t, tuple(o.bits for o in v.octants)),
                                  records=records_4_2)
    merged = verify_abstraction(Grid(4, 2), lambda v: (v.holding, v.t, v.level,
                                                       (v.octants[0].bits | v.octants[1].bits,) +
                                                       tuple(o.bits for o in v.octants[2:])), records=records_4_2)
    assert no_level.q_star_irrelevant and not merged.q_star_irrelevant


@pytest.mark.parametrize("phi,needle", [
    (lambda v: 1 / 0, "raised ZeroDivisionError"),
    (lambda v: [v.t], "unhashable list"),
    (lambda v, _n=iter(range(10**9)): next(_n), "for the same view"),
    (lambda v: object(), "for the same view"),
])
def test_bad_phi_is_refused_with_one_line(phi, needle):
    with pytest.raises(BadAbstraction) as e:
        verify_abstraction(Grid(2, 2), phi)
    assert needle in str(e.value) and "\n" not in str(e.value)


def test_unknown_names_are_refused_not_answered_by_another_branch(monkeypatch):
    with pytest.raises(ValueError, match="unknown sensor 'mine'"):
        verify(2, 1, "mine")
    # a name registered without a check of its own must not get deictic's (or any) verdict
    monkeypatch.setattr("hsa_theory.verify.ABSTRACTIONS", ABSTRACTIONS + ("mine",))
    with pytest.raises(AssertionError, match="no check for abstraction 'mine'"):
        verify(2, 1, "mine")


def test_package_front_door():
    assert set(hsa_theory.__all__) >= {"Grid", "verify", "verify_abstraction"}
    assert verify(2, 1, "full")["q_star_irrelevant"]["class"] and hsa_theory.verify is verify
    with pytest.raises(AttributeError):
        hsa_theory.nothing_here


def test_load_abstraction(tmp_path):
    f = tmp_path / "mine.py"
    f.write_text("def no_t(v):\n    return (v.holding, v.level, tuple(o.bits for o in v.octants))\nx = 3\n")
    assert load_abstraction(f"{f}:no_t").name == "no_t"
    assert load_abstraction("json:dumps").phi.__module__ == "json"   # module:NAME
    g = tmp_path / "dc.py"   # a file that defines a dataclass (it needs its module registered) and an Abstraction
    g.write_text("from dataclasses import dataclass\nfrom hsa_theory import Abstraction\n@dataclass(frozen=True)\n"
                 "class Obs:\n    t: int\nmine = Abstraction(lambda v: Obs(v.t), name='by_t')\n")
    assert load_abstraction(f"{g}:mine").name == "by_t"
    bad = tmp_path / "bad.py"
    bad.write_text("def phi(v):\n    return (\n")
    with pytest.raises(ValueError, match="cannot load .*SyntaxError"):
        load_abstraction(f"{bad}:phi")
    for spec, needle in ((f"{tmp_path}/gone.py:x", "no such file"), (f"{f}:y", "has no 'y'"),
                         (f"{f}:x", "not a function"), ("no_such_module_xyz:f", "no module named"), ("f", "FILE.py:NAME")):
        with pytest.raises(ValueError, match=needle):
            load_abstraction(spec)


# ----------------------------------------------------------------------------- how far from Q*-irrelevance
@pytest.mark.slow
@pytest.mark.parametrize("sensor", ABSTRACTIONS)
def test_distances_agree_with_the_verdicts(sensor, records_4_2):
    v = verify(4, 2, sensor, method="exhaustive", records=records_4_2)
    d, share = v["distance"], v["distance"]["violating_share"]
    assert (d["epsilon_q"] == 0) == v["q_star_irrelevant"]["class"] == (share["q_star"] == 0)
    assert (d["epsilon_pi"] == 0) == v["pi_star_irrelevant"]["class"] == (share["pi_star"] == 0)
    assert (d["epsilon_pi"] == d["epsilon_v"] == 0) == v["a_star_irrelevant"]["class"] == (share["a_star"] == 0)
    assert 0 <= share["pi_star"] <= share["a_star"] <= 1 and 0 <= share["q_star"] <= 1
    assert d["epsilon_v"] <= d["epsilon_q"] or sensor in ("lookahead", "deictic")


@pytest.mark.slow
def test_record_weights_count_every_reachable_decision_state(records_4_2):
    from hsa_theory.decisions import cell_record_weights, record_weights, symmetry_records
    from hsa_theory.solve import foci_per_ground_state, reachable_ground_states
    for grid, (rows, cells, _) in ((Grid(4, 2), records_4_2), (Grid(16, 3), symmetry_records(Grid(16, 3))),
                                   (Grid(8, 2, tmax=7), symmetry_records(Grid(8, 2, tmax=7)))):
        ground = reachable_ground_states(grid)
        assert record_weights(grid, rows).sum() == pytest.approx(ground * foci_per_ground_state(grid), rel=1e-9)
        assert cell_record_weights(grid, cells).sum() == pytest.approx(ground, rel=1e-9)


@pytest.mark.slow
def test_reduced_and_faulty_are_one_unit_of_q_star_away_at_the_paper_grid():
    # the issue's finding: both have a largest Q* spread of 1 within a class at m = 16, n = 3 ...
    rec = decision_records(Grid(16, 3), "symmetry")
    reduced, faulty = (verify(16, 3, s, records=rec)["distance"] for s in ("reduced", "faulty"))
    assert reduced["epsilon_q"] == faulty["epsilon_q"] == 1
    # ... yet far more of the reduced sensor's decision states lie in classes that break Q*-irrelevance
    assert reduced["violating_share"]["q_star"] > 100 * faulty["violating_share"]["q_star"] > 0
