"""The horizon sweep: exact verdicts over (m, n, tmax), the first tmax that breaks the theorem, refusals first."""
import pytest

from hsa_theory.horizon import first_breaks, plan, sweep_horizon
from hsa_theory.memory import TooLarge
from hsa_theory.verify import verify


@pytest.mark.slow
def test_the_theorem_holds_at_the_papers_horizon_and_breaks_past_it():
    rows = sweep_horizon([2, 4], [1, 2], range(1, 8), method="symmetry")
    assert all(r["q_star_irrelevant"] for r in rows if r["paper_horizon"])   # the paper's theorem
    got = {(b["m"], b["n"]): (b["holds_up_to"], b["first_break"]) for b in first_breaks(rows)}
    assert got == {(2, 1): (7, None), (2, 2): (7, None), (4, 1): (4, 5), (4, 2): (5, 6)}
    # once broken, broken at every longer horizon swept; and the distances say so
    for r in rows:
        b = got[(r["m"], r["n"])][1]
        assert r["q_star_irrelevant"] == (b is None or r["tmax"] < b)
        assert (r["epsilon_q"] == 0) == r["q_star_irrelevant"] == (r["violating_share"] == 0)


@pytest.mark.slow
def test_the_first_break_carries_its_smallest_counterexample():
    (b,) = first_breaks(sweep_horizon([4], [1], [4, 5, 6]))
    ce = b["counterexample"]
    assert (b["holds_up_to"], b["first_break"]) == (4, 5)
    assert ce["property"] == "q_star_irrelevant" and len(ce["states"]) == 2
    s1, s2 = ce["states"]
    # one class: same time, level and hand; the values differ because one state has no peg left to place
    assert (s1["t"], s1["level"], s1["holding"]) == (s2["t"], s2["level"], s2["holding"])
    assert s1["v_star"] != s2["v_star"] and ce["q_star_at_action"][0] != ce["q_star_at_action"][1]
    # the reason (docs/theory.md): with three stages left, one still has its peg to grasp, the other placed it
    assert b["pegs_left"] == [1, 0] and s1["t"] == 2


def test_rows_are_the_verdicts_of_verify():
    (row,) = sweep_horizon([4], [2], [6], sensors=["reduced"], method="symmetry")
    v = verify(4, 2, "reduced", method="symmetry", tmax=6)
    assert (row["q_star_irrelevant"], row["pi_star_irrelevant"], row["observation_classes"]) == \
        (v["q_star_irrelevant"]["class"], v["pi_star_irrelevant"]["class"], v["observation_classes"])
    assert row["epsilon_q"] == v["distance"]["epsilon_q"] and row["sensor"] == "reduced"


def test_a_users_phi_sweeps_beside_a_sensor():
    def no_t(v):
        return (v.holding, v.level, tuple(o.bits for o in v.octants))
    rows = sweep_horizon([2], [1], [2, 3], sensors=["full"], abstractions=[no_t])
    assert [r["sensor"] for r in rows] == ["full", "no_t", "full", "no_t"]
    assert [r["q_star_irrelevant"] for r in rows] == [True, False, True, False]


@pytest.mark.parametrize("args,needle", [
    (([4], [1], [0]), "tmax"),
    (([4], [1], [64]), "tmax <= 63"),
    (([3], [1], None), "power of two"),
    (([2], [5], None), "no grid of the sweep"),
    (([4, 16], [1, 10], None), "would need about"),
])
def test_bad_sweeps_are_refused_before_any_work(args, needle):
    with pytest.raises(ValueError, match=needle):
        plan(*args)


def test_a_sweep_too_large_for_the_memory_budget_is_refused(monkeypatch):
    import hsa_theory.horizon as horizon
    monkeypatch.setenv("HSA_MAX_MEMORY_GB", "1")
    assert len(plan([2], [1], range(1, 3))) == 2
    monkeypatch.setattr(horizon, "ROW_BYTES", 6 * 10**8)   # every grid fits; the rows of two do not
    assert len(plan([2], [1], [2])) == 1
    with pytest.raises(TooLarge, match="a sweep of 2 grids"):
        plan([2], [1], range(1, 3))


def test_unknown_sensor_refused():
    with pytest.raises(ValueError, match="unknown sensor"):
        sweep_horizon([2], [1], [2], sensors=["bogus"])
