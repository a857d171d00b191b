"""investigations.bottles_trials compares trial runs of the bottles preset with the kept runs, from saved records only."""
import numpy as np
import pandas as pd
import pytest
import torch

from analysis.runner import run_tasks
from analysis.upright import tasks
from hsa_full.agents.config import preset
from analysis.studies.bottles_trials import MIN_GAIN
from investigations import bottles_trials as bt

torch.set_num_threads(1)
SHORT = dict(domain="bottles", n_episodes=8, greedy_from=8, train_every=8)
VARIANT = "standard-bottles-set_size8-tiny"   # the tiny preset draws from 8 bottles


@pytest.fixture(scope="module")
def folders(tmp_path_factory):
    root = tmp_path_factory.mktemp("bottles_trials")
    run_tasks(tasks(preset("tiny", **SHORT), "tiny", range(2)), root / "kept", progress=False)
    run_tasks(tasks(preset("tiny", eps_decay=(0, 10), **SHORT), "tiny", range(1)), root / "trials" / "eps10",
              progress=False)
    (root / "trials" / "still-running" / VARIANT).mkdir(parents=True)   # no finished realization: skipped
    run_tasks(tasks(preset("tiny", **dict(SHORT, n_episodes=4, greedy_from=4)), "tiny", range(1)),
              root / "trials" / "short", progress=False)                  # shorter than the horizon: left out
    return root


def _placed(folder, r, lo, hi):
    return pd.read_parquet(folder / VARIANT / f"r{r:04d}" / "episodes.parquet")["placed"].to_numpy()[lo:hi].mean()


def test_trials_are_measured_window_by_window_against_the_kept_runs(folders, tmp_path, capsys):
    r = bt.make(folders / "kept", folders / "trials", tmp_path, episodes=8, variant=VARIANT, window=4)
    conf = r["configurations"]
    assert list(conf) == ["kept", "eps10"] and r["starts"] == [0, 4]
    assert r["left_out"] == {"short": "4 episodes, fewer than the 8 compared"}
    assert conf["eps10"]["change"] == {"eps_decay": [[0, 0], [0, 10]]} and conf["kept"]["realizations"] == [0, 1]
    kept = [np.mean([_placed(folders / "kept", i, s, s + 4) for i in range(2)]) for s in (0, 4)]
    assert conf["kept"]["placed"] == pytest.approx(kept)
    grasped = pd.read_parquet(folders / "kept" / VARIANT / "r0001" / "episodes.parquet")["grasped"].to_numpy()
    assert conf["kept"]["grasped"][0] == pytest.approx(
        np.mean([pd.read_parquet(folders / "kept" / VARIANT / "r0000" / "episodes.parquet")["grasped"].to_numpy()[:4]
                 .mean(), grasped[:4].mean()]))
    trial = _placed(folders / "trials" / "eps10", 0, 4, 8)
    assert conf["eps10"]["placed_gain"] == pytest.approx(trial - kept[1])
    spread = np.std([_placed(folders / "kept", i, 4, 8) for i in range(2)], ddof=1)
    assert conf["eps10"]["helps"] == (trial - kept[1] > max(2 * spread, MIN_GAIN))
    assert ("eps10" in r["helps"]) == conf["eps10"]["helps"]
    for f in ("bottles_trials.png", "bottles_trials.md", "bottles_trials.json"):
        assert (tmp_path / f).stat().st_size > 200
    assert "| eps10 | eps_decay [0, 0] -> [0, 10] | r0000 |" in (tmp_path / "bottles_trials.md").read_text()
    assert "Helps:" in capsys.readouterr().out
    # a trial as the kept runs: the others are compared with it, and it is not compared with itself
    r = bt.make(folders / "trials" / "eps10", folders / "trials", tmp_path / "as_kept", episodes=8, variant=VARIANT,
                window=4)
    assert list(r["configurations"]) == ["kept"] and r["configurations"]["kept"]["realizations"] == [0]


def test_bad_input_is_one_line_and_exit_2(folders, tmp_path, capsys):
    kept, trials = str(folders / "kept"), str(folders / "trials")
    assert bt.main([kept, str(tmp_path / "none"), "--variant", VARIANT, "--episodes", "8", "--window", "4"]) == 2
    assert "is not a folder of trial runs" in capsys.readouterr().err
    assert bt.main([kept, trials, "--variant", VARIANT, "--episodes", "80", "--window", "4", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "fewer than --episodes 80" in err
    assert bt.main([kept, trials, "--variant", VARIANT, "--episodes", "8", "--window", "9", "--out", str(tmp_path)]) == 2
    assert "at least the window" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())                      # nothing written by a refused call
