"""The bottles figure and table scripts read saved runs only: synthetic realization folders, laid out
as ``hsa train bottles`` writes them, stand in for training."""
import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from records import finish

import analysis.results as results
from analysis.results import prepare_results_dir, write_json, write_parquet
from analysis.runner import FINISHED
from hsa_full.agents.config import preset
from analysis.bottles import read_cross
from analysis.realizations import TIMERS
from paper_figs import bottles_curves, bottles_table

N, GREEDY, UNFINISHED = 3000, 2500, 1500
PLAIN, CLUTTER = "standard-bottles-cpu", "standard-bottles-n_clutter3-cpu"


def _realization(runs, variant, r, clutter, episodes, finished, rng):
    cfg = preset("cpu", domain="bottles", n_episodes=N, greedy_from=GREEDY,
                 world_settings=("n_clutter=3",) if clutter else ())
    d = runs / variant / f"r{r:04d}"
    write_json(d / "task.json", {"config": cfg.to_dict(), "device": "cpu", "threads": 1, "seed": r})
    p = np.clip(np.arange(episodes) / N, 0.05, 0.9)
    grasped = rng.binomial(2, p).astype(np.int8)
    placed = rng.binomial(grasped, 0.7).astype(np.int8)
    ep = pd.DataFrame({"episode": np.arange(episodes, dtype=np.int64), "return": (grasped + placed).astype(np.float32),
                       "placed": placed, "grasped": grasped, "seconds": np.full(episodes, 0.1, np.float32),
                       "database_size": np.arange(episodes, dtype=np.int64) * 4})
    for t in range(4):
        ep[f"epsilon_t{t}"] = np.float32(0.5)
    write_parquet(d / "episodes.parquet", ep)
    wall = float(rng.uniform(3000, 9000))
    timers = {"act": 0.05 * wall, "sense": 0.1 * wall, "world": 0.15 * wall, "replay": 0.02 * wall,
              "train": 0.6 * wall, "train_l1_grasp": 0.1 * wall, "checkpoint": 0.03 * wall, "wall": wall}
    write_json(d / "summary.json", {"complete": finished, "episodes_done": episodes, "timers_s": timers,
                                    "wall_s": round(wall, 1), "device": "cpu", "torch_threads": 1,
                                    "load_average_1min": [float(x) for x in rng.uniform(1, 3, 4).round(2)]})
    if finished:
        finish(d, cfg.to_dict(), episodes)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = prepare_results_dir(tmp_path_factory.mktemp("bottles") / "runs")
    rng = np.random.default_rng(0)
    for r in range(2):
        _realization(out, PLAIN, r, False, N, True, rng)
    _realization(out, CLUTTER, 0, True, N, True, rng)
    _realization(out, CLUTTER, 1, True, UNFINISHED, False, rng)
    return out


def _greedy(runs, variant, r):
    ep = pd.read_parquet(runs / variant / f"r{r:04d}" / "episodes.parquet")
    g = ep[ep["episode"] >= GREEDY]
    return {m: float(g[m].astype(float).mean()) for m in ("grasped", "placed", "return")}


@pytest.fixture
def written(monkeypatch):
    """Paths written through the atomic writer."""
    paths = []
    real = results.write_bytes
    monkeypatch.setattr(results, "write_bytes", lambda p, data: paths.append(p.name) or real(p, data))
    return paths


def test_curves_draw_both_panels_and_print_greedy_means(runs, tmp_path, capsys, written):
    r = bottles_curves.make(runs, tmp_path)
    assert r["files"] == ["bottles_curves.png", "bottles_curves.pdf"] and written == r["files"]
    assert all((tmp_path / f).stat().st_size > 1000 for f in r["files"])
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]
    out = capsys.readouterr().out
    g = _greedy(runs, PLAIN, 1)
    assert (f"r0001: greedy episodes 2,500-2,999 (500): grasped {g['grasped']:.3f}, placed {g['placed']:.3f}, "
            f"return {g['return']:.3f}") in out
    both = [_greedy(runs, PLAIN, i)["placed"] for i in range(2)]
    assert f"placed {np.mean(both):.3f} +- {np.std(both, ddof=1):.3f}" in out
    assert "clutter (standard-bottles-n_clutter3-cpu): 1 finished (r0000); unfinished: r0001 at 1,500 of 3,000 episodes" in out
    assert bottles_curves.main([str(runs), "--out", str(tmp_path), "--segment", "500"]) == 0


def test_table_numbers_equal_the_parquet_files(runs, tmp_path, written):
    r = bottles_table.make(runs, tmp_path)
    assert sorted(written) == ["bottles_table.json", "bottles_table.md"]
    saved = json.loads((tmp_path / "bottles_table.json").read_text())
    plain, clutter = saved["configurations"]["no clutter"], saved["configurations"]["clutter"]
    assert (plain["finished"], plain["realizations"], clutter["finished"], clutter["realizations"]) == (2, 2, 1, 2)
    assert plain["n_clutter"] == [0] and clutter["n_clutter"] == [3]
    for m in ("grasped", "placed", "return"):
        per = [_greedy(runs, PLAIN, i)[m] for i in range(2)]
        assert [x["greedy"][m] for x in plain["runs"]] == pytest.approx(per)
        assert plain["greedy"][m]["mean"] == pytest.approx(np.mean(per))
        assert plain["greedy"][m]["std"] == pytest.approx(np.std(per, ddof=1))
        assert clutter["greedy"][m] == {"n": 1, "mean": pytest.approx(_greedy(runs, CLUTTER, 0)[m]), "std": None}
    for variant, x in [(PLAIN, x) for x in plain["runs"]] + [(CLUTTER, x) for x in clutter["runs"]]:
        s = json.loads((runs / variant / x["run"] / "summary.json").read_text())
        t = s["timers_s"]
        assert x["wall_s"] == s["wall_s"] and x["load_1min"][:2] == [min(s["load_average_1min"]), max(s["load_average_1min"])]
        assert x["fractions"]["train"] == pytest.approx(t["train"] / t["wall"])
        assert x["fractions"]["other"] == pytest.approx(1 - sum(t[k] for k in TIMERS) / t["wall"])
    hours = [x["wall_s"] / 3600 for x in plain["runs"]]
    assert plain["hours"]["mean"] == pytest.approx(np.mean(hours))
    a = saved["actions"]
    assert (a["used_grasp"], a["used_place"], a["needed_grasp"], a["dqn"]) == (708, 651, 404, 53_084_160)
    md = (tmp_path / "bottles_table.md").read_text()
    g = clutter["greedy"]["placed"]["mean"]
    assert f"| placed, trained and tested in clutter (greedy phase) | {g:.3f} (one realization) | 1.55 |" in md
    assert "| no clutter | clutter | not run yet | - | - | not run yet | - | 1.24 | --cross |" in md
    assert "| realizations finished | 2 of 2 | 1 of 2 |" in md and "r0001 at 1,500 of 3,000 episodes" in md
    assert f"| {np.mean(hours):.2f} +- {np.std(hours, ddof=1):.2f} |" in md.replace("| wall hours per realization ", "")
    assert r["paper"]["hours_per_realization"]["value"] == 8.12 and "8.12 (i7 + GTX 1080, 200,000 episodes)" in md


def test_cross_test_file_is_tabulated_beside_the_paper(runs, tmp_path):
    recs = [{"trained": "no clutter", "tested": "clutter", "realization": i, "placed_mean": p, "grasped_mean": 1.5,
             "return_mean": 2.0, "episodes": 200} for i, p in ((0, 1.1), (1, 1.3))]
    recs.append({"trained": "no clutter", "tested": "novel family", "realization": 0, "placed_mean": 0.9,
                 "grasped_mean": 1.2, "return_mean": 1.8, "episodes": 200})
    f = tmp_path / "cross.json"
    f.write_text(json.dumps(recs))
    assert bottles_table.main([str(runs), "--out", str(tmp_path), "--cross", str(f)]) == 0
    md = (tmp_path / "bottles_table.md").read_text()
    sd = np.std([1.1, 1.3], ddof=1)
    assert f"| no clutter | clutter | r0000, r0001 | 200, 200 | 1.500 +- 0.000 | 1.200 +- {sd:.3f} | 2.000 +- 0.000 | 1.24 | --cross |" in md
    assert "| no clutter | novel family | r0000 | 200 | 1.200 (one realization) | 0.900 (one realization)" in md
    assert f"| placed, trained without clutter, tested in clutter | 1.200 +- {sd:.3f} | 1.24 |" in md
    f.write_text(json.dumps([{**recs[0], "tested": "moon"}]))
    with pytest.raises(ValueError, match="cross.json: record 0"):
        bottles_table.make(runs, tmp_path, cross=f)


def test_a_missing_configuration_is_named_not_crashed(runs, tmp_path, capsys):
    partial = tmp_path / "partial"
    shutil.copytree(runs / PLAIN, partial / PLAIN)
    bottles_curves.make(partial, tmp_path)
    out = capsys.readouterr().out
    assert f"clutter return: not drawn: no realizations of {CLUTTER} in {partial}" in out
    bottles_table.make(partial, tmp_path)
    md = (tmp_path / "bottles_table.md").read_text()
    assert "| realizations finished | 2 of 2 | not run yet |" in md and f"- clutter: no realizations of {CLUTTER}" in md


def test_nothing_to_read_and_broken_folders_give_one_line(runs, tmp_path, capsys):
    for mod in (bottles_curves, bottles_table):
        assert mod.main([str(tmp_path / "nothing")]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and ("no finished realization" in err or "no realizations" in err)
    broken = tmp_path / "broken"
    shutil.copytree(runs, broken)
    bad = broken / PLAIN / "r0001" / "summary.json"
    bad.write_text('{"complete": tru')
    for mod in (bottles_curves, bottles_table):
        with pytest.raises(ValueError, match="summary.json is not JSON"):
            mod.make(broken, tmp_path)
        assert mod.main([str(broken), "--out", str(tmp_path)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and str(bad) in err


def test_cross_test_records_feed_the_table(tmp_path):
    """bottles_cross plays each finished realization greedily in its world, in clutter and on the novel family."""
    import torch

    from analysis.upright import train_realization
    from hsa_full.agents.config import preset
    from investigations import bottles_cross
    from paper_figs import bottles_table
    torch.set_num_threads(1)
    cfg = preset("tiny", domain="bottles", n_episodes=8, greedy_from=8)
    runs = tmp_path / "runs" / "standard-bottles-set_size8-tiny"   # as hsa train bottles --preset tiny names it
    train_realization(cfg, 0, runs / "r0000")
    finish(runs / "r0000", cfg.to_dict(), 8)   # the runner's marker
    longer = preset("tiny", domain="bottles", n_episodes=3 * cfg.train_every, greedy_from=3 * cfg.train_every)
    train_realization(longer, 1, runs / "r0001", max_rounds=1)   # unfinished
    recs = bottles_cross.cross(tmp_path / "runs", preset="tiny", scenes=4)
    assert [r["tested"] for r in recs] == ["no clutter", "clutter", "novel family"]
    assert {(r["realization"], r["weights"], r["trained_episodes"]) for r in recs} == {(0, "weights.npz", 8)}
    mid = bottles_cross.cross(tmp_path / "runs", preset="tiny", scenes=4, checkpoints=True)
    assert mid[:3] == recs   # the finished realization's records do not change
    assert {(r["realization"], r["weights"], r["trained_episodes"]) for r in mid[3:]} == {
        (1, "checkpoint.npz", longer.train_every)}
    assert recs[1]["world_settings"] == ["set_size=8", "n_clutter=3"]
    assert recs[2]["world_settings"] == ["set_size=8", "families=flask"]
    assert all(r["episodes"] == 4 and r["trained"] == "no clutter" for r in recs)
    # --variant names the folder (an arm's) instead of the preset; the world it was trained in, from its settings
    assert bottles_cross.cross(tmp_path / "runs", preset="cpu", scenes=4, variant=runs.name) == recs
    with pytest.raises(ValueError, match="is not a variant folder of realizations"):
        bottles_cross.cross(tmp_path / "runs", preset="tiny", scenes=4, variant="none")
    data = Path(__file__).resolve().parents[2] / "paper_figs" / "data" / "bottles"
    assert [bottles_cross.trained_in(data / v) for v in ("standard-bottles-cpu", "standard-bottles-n_clutter3-cpu")] == [
        "no clutter", "clutter"]
    path = tmp_path / "cross.json"
    path.write_text(json.dumps(recs))
    assert read_cross(path)[0]["placed_mean"] == recs[0]["placed_mean"]
    # each test's world counts its grasp and place tests: every stage is one attempt, each failure has one cause
    for r in recs:
        g, pl = r["tally"]["grasp"], r["tally"]["place"]
        assert g["attempts"] + pl["attempts"] == 4 * 4
        assert g["held"] + g["collision"] + g["not_one_bottle"] + g["antipodal_failed"] == g["attempts"]
        assert pl["placed"] + pl["tilted"] + pl["off_coaster"] + pl["height_failed"] == pl["attempts"] <= g["held"]
        assert g["too_low"] + g["from_coaster"] <= g["held"]
        for split in ("second", "lying"):
            assert pl[f"{split}_placed"] <= pl[f"{split}_attempts"] <= pl["attempts"]
            assert pl[f"{split}_placed"] <= pl["placed"]
    bottles_table.make(tmp_path / "runs", tmp_path, preset="tiny", cross=path)
    md = (tmp_path / "bottles_table.md").read_text()
    assert "## What the greedy tests' grasps and places ran into" in md
    assert f"| no clutter | novel family | r0000 | {recs[2]['tally']['grasp']['attempts']} |" in md
    assert "| second places: attempts, placed | lying places: attempts, placed |" in md
    path.write_text(json.dumps([{**recs[0], "tally": {"grasp": {"attempts": -1}, "place": {}}}]))
    with pytest.raises(ValueError, match="record 0: tally must map"):
        read_cross(path)
