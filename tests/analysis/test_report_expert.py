"""A report row whose records come from expert-seeded or symmetry-augmented runs says so in its note (never the
paper's protocol)."""
import json

import pytest

from analysis.report.context import SOURCES, Context, Ours
from analysis.report.judging import judge

CLAIM = {"id": "x", "group": "g", "section": "s", "statement": "a return", "paper": 3.0, "rule": "at_least",
         "source": "synthetic_runs"}


@pytest.mark.parametrize("expert_episodes,labelled", [(0, False), (5, True)])
def test_rows_of_expert_seeded_records_are_labelled(monkeypatch, tmp_path, expert_episodes, labelled):
    run = tmp_path / "standard-L123-cpu" / "r0000"
    run.mkdir(parents=True)
    train = {"n_episodes": 8, **({"expert_episodes": expert_episodes} if expert_episodes else {})}
    (run / "config.json").write_text(json.dumps({"config": {"train": train, "device": "cpu"}}))
    (run / "summary.json").write_text("{}")
    monkeypatch.setitem(SOURCES, "synthetic_runs",
                        lambda ctx: Ours(3.5, "3.5", "hsa train ...", [str(run / "summary.json")], note="last 1,000"))
    row = judge(CLAIM, Context(tmp_path))
    assert row["status"] == "reproduced"
    assert ("(expert-seeded, not the paper's protocol; last 1,000)" in row["reason"]) == labelled
    assert labelled or "(last 1,000)" in row["reason"]


@pytest.mark.parametrize("fields,label", [
    ({}, None), ({"symmetry": "d4"}, "d4"), ({"place_symmetry": "half_turn"}, "place half-turn"),
    ({"symmetry": "d4", "place_symmetry": "half_turn"}, "d4 and place half-turn"),
])
def test_rows_of_symmetry_augmented_records_are_labelled(monkeypatch, tmp_path, fields, label):
    run = tmp_path / "standard-bottles-d4-cpu" / "r0000"
    run.mkdir(parents=True)
    train = {"n_episodes": 8, **fields}
    (run / "task.json").write_text(json.dumps({"config": train}))
    (run / "summary.json").write_text("{}")
    monkeypatch.setitem(SOURCES, "synthetic_runs",
                        lambda ctx: Ours(3.5, "3.5", "hsa train ...", [str(run / "summary.json")], note="last 1,000"))
    row = judge(CLAIM, Context(tmp_path))
    if label:
        assert f"({label}-augmented, not the paper's protocol; last 1,000)" in row["reason"]
    else:
        assert "(last 1,000)" in row["reason"] and "augmented" not in row["reason"]
