"""The report's rows on learning within a CPU budget (``budget-*``) read the learning arms' committed records
(``paper_figs/data/arms``) through :func:`analysis.studies.learning_arms.arm`, say per realization what was reached
and in what wall time, carry the protocol labels, and say "no run yet" where an arm has no records."""
import pytest

from analysis.report.claims import load_claims
from analysis.report.context import DATA, EXPERT_NOTE, SYMMETRY_NOTE, Context
from analysis.report.judging import judge
from analysis.studies import learning_arms as study


@pytest.fixture(scope="module")
def rows():
    claims = [c for c in load_claims() if c["id"].startswith("budget-")]
    ctx = Context(DATA, claims)
    return {c["id"]: judge(c, ctx) for c in claims}


def test_the_budget_rows_of_the_committed_arms(rows):
    assert set(rows) == {"budget-upright", "budget-bottles", "budget-bottles-cross", "budget-bottles-clutter",
                         "budget-sixdof-blocks"}
    up = study.arm("upright", "up-expert-d2-lr3-b48-12k", DATA / "arms" / "upright" / "up-expert-d2-lr3-b48-12k")
    r = rows["budget-upright"]
    per = " / ".join(f"{x:.2f}" for x in up["greedy"]["return"]["per_realization"])
    walls = " / ".join(f"{h * 60:.1f}" for h in up["wall_h"])
    assert r["ours"] is up["met"] and len(up["realizations"]) == 3
    assert f"({per}) in {walls} min, 3 realizations" in r["ours_text"]
    assert r["status"] == ("holds" if up["met"] else "fails") + " beyond the paper"
    assert EXPERT_NOTE in r["reason"] and SYMMETRY_NOTE.format("d2") in r["reason"]
    cross = rows["budget-bottles-cross"]
    arm = study.arm("bottles", "expert-d4-55k", DATA / "arms" / "bottles" / "expert-d4-55k")
    assert cross["ours"] == pytest.approx(arm["cross"]["placed"]["mean"])
    assert cross["status"] == ("holds" if arm["cross"]["placed"]["mean"] >= 1.24 else "fails") + " beyond the paper"
    assert any(e.endswith("expert-d4-55k/bottles_cross.json") for e in cross["evidence"])
    six = rows["budget-sixdof-blocks"]
    margin = study.arm("sixdof-blocks", "expert10k-margin", DATA / "arms" / "sixdof-blocks" / "expert10k-margin")
    # its sixdof_eval.json: 145, 110 and 99 of 500 placed by realizations 0, 1 and 2
    assert margin["held_out"]["task"]["mean"] == pytest.approx((145 + 110 + 99) / 1500)
    assert "held-out task rate 0.236" in six["ours_text"] and "3 realizations" in six["ours_text"]
    assert six["status"] == "fails beyond the paper"
    assert EXPERT_NOTE in six["reason"] and "augmented" not in six["reason"]   # the 6-DoF expert arm has no symmetry


def test_an_arm_without_records_is_no_run_yet(tmp_path):
    claims = [c for c in load_claims() if c["id"].startswith("budget-")]
    ctx = Context(tmp_path, claims)
    for c in claims:
        r = judge(c, ctx)
        assert r["status"] == "no run yet" and "no records of the" in r["reason"], r
        assert r["command"].startswith("python -m investigations.learning_arms")


def test_a_met_target_holds(monkeypatch, rows):
    real = study.arm
    monkeypatch.setattr(study, "arm", lambda *a, **k: {**real(*a, **k), "met": True, "short": []})
    claim = next(c for c in load_claims() if c["id"] == "budget-upright")
    r = judge(claim, Context(DATA, [claim]))
    assert r["status"] == "holds beyond the paper" and r["ours_text"].startswith("yes: return ")
