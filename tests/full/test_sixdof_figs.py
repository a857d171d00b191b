"""The 6-DoF curves and table scripts: synthetic realization folders stand in for long runs, and one tiny
trained realization goes through the greedy tests end to end."""
import json

import numpy as np
import pandas as pd
import pytest
from records import finish

from analysis.results import prepare_results_dir, write_json, write_parquet
from hsa_full.agents.config import TrainConfig, preset
from analysis.sixdof import WORLD, evaluate_runs, variants, worlds_tested
from paper_figs.extra import sixdof_curves
from paper_figs import sixdof_table

N, GREEDY = 2000, 1800


def _realization(runs, task, r, rng, rewards="shaped", finished=True, masked=False):
    mask = ("level1_on_points=true",) if masked else ()
    cfg = preset("cpu", domain="sixdof", n_episodes=N, greedy_from=GREEDY,
                 world_settings=(f"rewards={rewards}", *mask, f"task={task}"))
    variant = (f"standard-sixdof-{'rewardsshaped-' if rewards == 'shaped' else ''}"
               f"{'level1_on_pointstrue-' if masked else ''}task{task}-cpu")
    d = runs / variant / f"r{r:04d}"
    write_json(d / "task.json", {"config": cfg.to_dict(), "device": "cpu", "threads": 1, "seed": r})
    grasped = rng.binomial(1, np.clip(np.arange(N) / N, 0.05, 0.6)).astype(np.int64)
    placed = (grasped * rng.binomial(1, 0.5, N)).astype(np.int64)
    write_parquet(d / "episodes.parquet", pd.DataFrame({
        "episode": np.arange(N, dtype=np.int64), "return": (grasped + placed).astype(np.float32), "placed": placed,
        "grasped": grasped, "seconds": np.full(N, 0.1, np.float32), "database_size": np.arange(N, dtype=np.int64)}))
    write_json(d / "summary.json", {"complete": finished, "episodes_done": N, "wall_s": 3600.0 * (1 + r),
                                    "timers_s": {"train": 3000.0, "wall": 3600.0 * (1 + r)},
                                    "load_average_1min": [1.0, 2.0]})
    if finished:
        finish(d, cfg.to_dict())
    return d


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = prepare_results_dir(tmp_path_factory.mktemp("sixdof") / "runs")
    rng = np.random.default_rng(0)
    for r in range(2):
        _realization(out, "blocks", r, rng)
    _realization(out, "mugs", 0, rng)
    _realization(out, "mugs", 1, rng, finished=False)
    _realization(out, "blocks", 0, rng, rewards="sparse")    # other configurations: not mixed in
    _realization(out, "blocks", 0, rng, masked=True)
    return out


DENSE = ("rewards=shaped",)


def test_the_scripts_read_the_cpu_presets_world_by_default():
    assert WORLD == preset("cpu", domain="sixdof").world_settings
    plain = TrainConfig.from_dict({**preset("cpu", domain="sixdof").to_dict()}).world_config()
    assert plain.rewards == "shaped" and plain.level1_on_points is True


def test_folders_are_found_by_their_configs(runs):
    assert variants(runs) == {"blocks": "standard-sixdof-rewardsshaped-level1_on_pointstrue-taskblocks-cpu"}
    assert variants(runs, world=DENSE) == {"blocks": "standard-sixdof-rewardsshaped-taskblocks-cpu",
                                                         "mugs": "standard-sixdof-rewardsshaped-taskmugs-cpu"}
    assert variants(runs, world=["rewards=sparse"]) == {"blocks": "standard-sixdof-taskblocks-cpu"}
    with pytest.raises(ValueError, match="colour"):
        variants(runs, world=["colour=red"])
    assert variants(runs, preset="paper") == {}


def test_curves_draw_every_task_and_name_what_is_missing(runs, tmp_path, capsys):
    r = sixdof_curves.make(runs, tmp_path, segment=500, world=DENSE)
    assert r["files"] == ["sixdof_curves.png", "sixdof_curves.pdf"]
    assert all((tmp_path / f).stat().st_size > 1000 for f in r["files"])
    out = capsys.readouterr().out
    ep = pd.read_parquet(runs / "standard-sixdof-rewardsshaped-taskblocks-cpu" / "r0001" / "episodes.parquet")
    g = ep[ep["episode"] >= GREEDY]
    assert f"r0001: greedy episodes 1,800-1,999 (200): grasped {g['grasped'].mean():.3f}" in out
    assert "mugs (standard-sixdof-rewardsshaped-taskmugs-cpu): 1 finished (r0000); unfinished: r0001" in out
    assert "bottles (None): no cpu run with rewards=shaped" in out


def _rec(task, tested, r, attempts, grasps, places):
    return {"task": task, "tested": tested, "realization": r, "episodes": attempts, "grasp_attempts": attempts,
            "grasps": grasps, "place_attempts": grasps, "places": places}


def test_table_rates_follow_the_counts_and_sit_beside_the_paper(runs, tmp_path):
    recs = [_rec("blocks", "held-out objects", 0, 100, 40, 10), _rec("blocks", "held-out objects", 1, 100, 60, 30),
            _rec("blocks", "training objects", 0, 100, 50, 25)]
    other = {**_rec("blocks", "held-out objects", 0, 100, 100, 100),     # another configuration's evaluation
             "folder": str(runs / "standard-sixdof-rewardsshaped-level1_on_pointstrue-taskblocks-cpu" / "r0000")}
    write_json(tmp_path / "ev.json", recs + [other])
    res = sixdof_table.table(runs, tmp_path, world=DENSE, evals=tmp_path / "ev.json")
    h = res["tasks"]["blocks"]["tests"]["held-out objects"]
    assert h["grasp"]["mean"] == pytest.approx(0.5) and h["grasp"]["std"] == pytest.approx(np.std([0.4, 0.6], ddof=1))
    assert h["place"]["mean"] == pytest.approx((10 / 40 + 30 / 60) / 2)
    assert h["task"]["mean"] == pytest.approx(0.2) and (h["n_grasps"], h["n_places"]) == (200, 100)
    assert res["tasks"]["blocks"]["hours"]["mean"] == pytest.approx(1.5)      # 1 h and 2 h
    text = (tmp_path / "sixdof_table.md").read_text()
    assert "| blocks | ours, held-out objects | 0.50 +- 0.14 | 0.38 +- 0.18 | 0.20 +- 0.14 | 200 | 100 | 2 |" in text
    assert "| blocks | paper, UR5, novel objects | 0.96 | 0.67 | 0.64 | 50 | 48 | - | 96.54 | 400,000 |" in text
    assert json.loads((tmp_path / "sixdof_table.json").read_text())["paper_hours"] == 96.54


@pytest.mark.parametrize("bad,msg", [
    ([_rec("blocks", "held-out objects", 0, 10, 11, 0)], "places <= place_attempts = grasps <= grasp_attempts"),
    ([{**_rec("blocks", "held-out objects", 0, 10, 5, 2), "place_attempts": 4}], "place_attempts = grasps"),
    ([_rec("cubes", "held-out objects", 0, 10, 5, 2)], "task must be one of blocks, mugs, bottles"),
    ([{"task": "blocks"}], "must have the keys"),
    ({"task": "blocks"}, "expected a JSON list"),
])
def test_bad_evaluation_records_are_one_line_exit_2(bad, msg, runs, tmp_path, capsys):
    write_json(tmp_path / "ev.json", bad)
    assert sixdof_table.main(["table", str(runs), "--eval", str(tmp_path / "ev.json"), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert msg in err and err.count("\n") == 1
    assert not (tmp_path / "sixdof_table.md").exists()


def test_the_tests_play_by_the_ur5_rules_on_held_out_objects():
    for task, family in (("mugs", ("barrel",)), ("bottles", ("flask",))):
        trained = ["rewards=shaped", f"task={task}"]
        for tested, ws in worlds_tested(task, trained).items():
            world = TrainConfig.from_dict({**preset("cpu", domain="sixdof").to_dict(), "world_settings": ws}).world_config()
            assert world.task == task and world.rewards == "sparse" and world.retry is False
            held = world.families if world.families else ()
            assert (tested == "held-out objects") == (tuple(held) == family)
    blocks = worlds_tested("blocks", ["task=blocks"])
    assert blocks["held-out objects"][-1] == "set_seed=1" and not any("set_seed" in s for s in blocks["training objects"])


def test_one_tiny_realization_through_the_greedy_tests(tmp_path):
    """End to end: train a tiny realization, evaluate it by the UR5 rules (one grasp attempt per episode), tabulate."""
    from analysis.upright import train_realization
    runs = prepare_results_dir(tmp_path / "runs")
    cfg = preset("tiny", domain="sixdof", n_episodes=4, greedy_from=4,
                 world_settings=("rewards=shaped", "task=mugs", "set_size=12"))
    d = runs / "standard-sixdof-rewardsshaped-taskmugs-set_size12-tiny" / "r0000"
    train_realization(cfg, 0, d)
    finish(d, cfg.to_dict())
    recs = evaluate_runs(runs, preset="tiny", world=["rewards=shaped", "set_size=12"], scenes=cfg.n_scenes)
    assert [(r["task"], r["tested"]) for r in recs] == [("mugs", "training objects"), ("mugs", "held-out objects")]
    assert all(r["grasp_attempts"] == cfg.n_scenes and r["place_attempts"] == r["grasps"] for r in recs)
    assert "families=barrel" in recs[1]["world_settings"] and "set_size=12" in recs[1]["world_settings"]
    assert all(r["grasp_tally"]["attempts"] == cfg.n_scenes and r["place_tally"]["attempts"] == r["grasps"]
               for r in recs)
    write_json(tmp_path / "ev.json", recs)
    res = sixdof_table.table(runs, tmp_path, preset="tiny", world=["rewards=shaped", "set_size=12"],
                             evals=tmp_path / "ev.json")
    assert res["tasks"]["mugs"]["tests"]["held-out objects"]["n_grasps"] == cfg.n_scenes


def test_the_level1_ablation_draws_both_configurations(runs, tmp_path, capsys):
    from investigations import sixdof_level1
    r = sixdof_level1.make(runs, tmp_path, segment=500)
    assert r["tasks"] == ["blocks", "mugs"] and (tmp_path / "sixdof_level1.png").stat().st_size > 1000
    out = capsys.readouterr().out
    assert "blocks, on points (standard-sixdof-rewardsshaped-level1_on_pointstrue-taskblocks-cpu): 1 finished" in out
    assert "mugs, on points (None): no cpu run with rewards=shaped, level1_on_points=true" in out
