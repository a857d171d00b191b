"""investigations.bottles_budget puts the bottles runs on one wall clock and prices the paper's protocol, from records only."""
import json
import math

import numpy as np
import pandas as pd
import pytest
import torch

from analysis.runner import run_tasks
from analysis.upright import tasks
from hsa_full.agents.config import preset
from analysis.studies.bottles_budget import clock, paper_price
from investigations import bottles_budget as bb

torch.set_num_threads(1)
SHORT = dict(domain="bottles", n_episodes=12, greedy_from=8, train_every=4)
VARIANT = "standard-bottles-set_size8-tiny"


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    root = tmp_path_factory.mktemp("bottles_budget")
    run_tasks(tasks(preset("tiny", width=1.0, **SHORT), "tiny", range(2)), root / "kept", progress=False)
    run_tasks(tasks(preset("tiny", width=0.5, **SHORT), "tiny", range(1)), root / "trials" / "narrow", progress=False)
    (root / "trials" / "narrow" / "bottles_cross.json").write_text(json.dumps([
        {"trained": "no clutter", "tested": "clutter", "realization": 0, "placed_mean": 0.25, "grasped_mean": 1.0,
         "return_mean": 1.0, "episodes": 5},
        {"trained": "no clutter", "tested": "no clutter", "realization": 0, "placed_mean": 0.75, "grasped_mean": 1.0,
         "return_mean": 1.0, "episodes": 5}]))
    return root


def test_the_clock_adds_play_and_round_seconds_and_ends_at_the_wall_time(folders):
    r = folders / "kept" / VARIANT / "r0001"
    rec, c = clock(r)
    assert rec["run"] == "r0001" and rec["finished"]
    e, rounds = pd.read_parquet(r / "episodes.parquet"), pd.read_parquet(r / "rounds.parquet")
    wall = json.loads((r / "summary.json").read_text())["wall_s"]
    raw = [e["seconds"].iloc[:i + 1].sum() + rounds.loc[rounds["episode"] <= i + 1, "seconds"].sum() for i in range(len(e))]
    assert c["hours"].to_numpy() == pytest.approx(np.array(raw) * wall / raw[-1] / 3600)
    assert c["hours"].iloc[-1] == pytest.approx(wall / 3600) and np.all(np.diff(c["hours"]) >= 0)
    assert c["greedy"].sum() == 4 and not c["greedy"].iloc[:8].any()


def test_rows_price_and_files(folders, tmp_path, capsys):
    got = bb.make(folders / "kept", folders / "trials", tmp_path, budget=2.0, window=4, variant=VARIANT)
    rows = got["rows"]
    assert [(r["run"], r["realization"]) for r in rows] == [("preset", 0), ("preset", 1), ("narrow", 0)]
    e = pd.read_parquet(folders / "kept" / VARIANT / "r0000" / "episodes.parquet")
    assert rows[0]["greedy_placed"] == pytest.approx(e["placed"].iloc[8:].mean())
    assert rows[0]["greedy_grasped"] == pytest.approx(e["grasped"].iloc[8:].mean())
    assert rows[0]["placed_by_budget"] == pytest.approx(e["placed"].iloc[4:8].mean())   # second training window
    assert rows[2]["width"] == 0.5 and rows[2]["fresh_placed"] == 0.75 and rows[0]["fresh_placed"] is None
    # the paper's protocol: 200 rounds, 8 networks, lists of min(2,000 r, 50,000) in minibatches of 64
    p = got["paper_protocol"]
    assert p["minibatches"] == 8 * (sum(math.ceil(2000 * r / 64) for r in range(1, 25)) + 176 * 782)
    train = batches = 0.0
    for k in (0, 1):
        d = folders / "kept" / VARIANT / f"r{k:04d}"
        train += json.loads((d / "summary.json").read_text())["timers_s"]["train"]
        rd = pd.read_parquet(d / "rounds.parquet")
        batches += rd[[c for c in rd.columns if c.startswith("batches_")]].to_numpy().sum()
    assert p["seconds_per_minibatch"] == pytest.approx(train / batches)
    assert p["train_hours_both_cores"] == pytest.approx(p["minibatches"] * train / batches / 7200)
    for f in ("bottles_budget.png", "bottles_budget.pdf", "bottles_budget.md", "bottles_budget.json"):
        assert (tmp_path / f).stat().st_size > 200
    assert "| narrow | r0000 | 0.5 |" in (tmp_path / "bottles_budget.md").read_text()
    assert "The paper's protocol here" in capsys.readouterr().out
    with pytest.raises(ValueError, match="not the paper's 1.0"):      # narrower networks do not price the paper's
        paper_price([folders / "trials" / "narrow" / VARIANT / "r0000"])


def test_bad_input_is_one_line_and_exit_2(folders, tmp_path, capsys):
    kept, trials = str(folders / "kept"), str(folders / "trials")
    v = ["--variant", VARIANT, "--out", str(tmp_path)]
    assert bb.main([kept, trials, "--budget", "0", *v]) == 2
    assert "--budget must be > 0" in capsys.readouterr().err
    assert bb.main([kept, str(tmp_path / "none"), *v]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is not a folder of trial runs" in err
    assert bb.main([kept, trials, "--out", str(tmp_path)]) == 2                 # the cpu variant is not there
    assert "no realizations of standard-bottles-cpu" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
