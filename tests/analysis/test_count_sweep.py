"""`hsa counts` over sweeps: tables, the figure and its record, and learner entries."""
import json

import pandas as pd

from analysis.cli import main
from hsa_theory.closed_forms import observations


def test_sweep_writes_tables_figure_and_record(tmp_path, capsys):
    out = tmp_path / "counts"
    assert main(["counts", "--m", "2,4", "--n", "1-2", "--method", "closed", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert {p.name for p in out.iterdir()} == {".hsa-toolkit", "counts.csv", "counts.md", "counts.png", "config.json"}
    frame = pd.read_csv(out / "counts.csv")
    assert list(zip(frame.m, frame.n, frame.tmax)) == [(2, 1, 2), (2, 2, 4), (4, 1, 2), (4, 2, 4)]
    assert frame.reachable_observations_faulty.tolist() == [observations(m, n, "faulty") for m, n in
                                                            [(2, 1), (2, 2), (4, 1), (4, 2)]]
    assert frame.entries_updated.isna().all()               # no learner asked for
    rec = json.loads((out / "config.json").read_text())
    assert rec["command"].startswith("hsa counts --m 2,4 --n 1,2") and rec["versions"]["numpy"]
    assert "10,403" in text                                  # the terminal table: m=4 n=2 reduced observations
    first = (out / "counts.csv").read_bytes()
    assert main(["counts", "--m", "2,4", "--n", "1-2", "--method", "closed", "--out", str(out)]) == 0
    assert (out / "counts.csv").read_bytes() == first        # same sweep, same table


def test_learner_entries_only_where_the_learner_runs(tmp_path, capsys):
    assert main(["counts", "--m", "2", "--n", "1", "--tmax", "2,3", "--learn", "300", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [r["tmax"] for r in rows] == [2, 3]
    a, b = rows
    assert b["entries_updated"] is None                     # tmax != 2n: no learner episodes of that length
    # entries are state-actions of the reduced sensor: at most 8 per observation, and the authors'
    # semantics (inserted on look-up) holds at least what was updated
    assert 0 < a["entries_updated"] <= a["entries_inserted"] <= 8 * a["reachable_observations_reduced"]


def test_one_grid_prints_the_single_report(capsys):
    assert main(["counts", "--m", "2", "--n", "1", "--tmax", "3"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("m=2 n=1 (tmax=3, L=1)") and "closed forms" in out and "agrees" in out
