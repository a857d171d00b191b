"""The upright figure scripts regenerate their figures and table from saved runs only."""
import json

import numpy as np
import pytest
import torch

from analysis.runner import run_tasks
from analysis.upright import tasks
from hsa_full.agents.config import preset
from paper_figs import upright_levels, upright_lookahead, upright_zd_table

torch.set_num_threads(1)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("runs")
    short = dict(n_episodes=8, greedy_from=4, train_every=8)
    todo = []
    for levels in ("L123", "L12", "L1", "small", "large"):
        todo += tasks(preset("tiny", levels=levels, **short), "tiny", range(2))
    todo += tasks(preset("tiny", variant="lookahead", **short), "tiny", range(2))
    run_tasks(todo, out, progress=False)
    return out


@pytest.mark.slow
def test_level_and_lookahead_figures(runs, tmp_path, capsys):
    r = upright_levels.make(runs, tmp_path, "tiny", segment=4)
    assert [c["variant"] for c in r["curves"]] == ["standard-L123-tiny", "standard-L12-tiny", "standard-L1-tiny"]
    assert all(c["realizations"] == 2 and c["episodes"] == 8 for c in r["curves"])
    r2 = upright_lookahead.make(runs, tmp_path, "tiny", segment=4)
    assert r2["curves"][1]["variant"] == "lookahead-lookahead-tiny"
    for f in r["files"] + r2["files"]:
        assert (tmp_path / f).stat().st_size > 1000
    out = capsys.readouterr().out
    assert "paper: 1.29 h" in out and "paper: 2.55 h" in out and "paper: 3.67 h" in out


@pytest.mark.slow
def test_zd_table_prints_the_papers_numbers_beside_ours(runs, tmp_path, capsys):
    r = upright_zd_table.make(runs, tmp_path, "tiny", segment=4)
    md = (tmp_path / "upright_zd_table.md").read_text()
    assert "| mu return, paper | 2.69 | 3.91 | 2.83 |" in md and "| sigma, paper | 1.32 | 0.01 | 1.75 |" in md
    assert "| level-3, d_xy (cm) | 1.50 | 2.25 | 3.00 |" in md and "| level-2, z_xy (cm) | 6.00 | 9.00 | 12.00 |" in md
    assert r["columns"]["ideal"]["variant"] == "standard-L123-tiny"  # ideal = L123 when no ideal runs exist
    saved = json.loads((tmp_path / "upright_zd_table.json").read_text())
    assert saved["paper"]["ideal"] == [3.91, 0.01]
    assert "mu return, ours" in capsys.readouterr().out
    # what each list allows: small's holes cost the expert whole stages, large's coarser last level does not
    from hsa_full.upright.expert import expert_returns
    e = saved["expert"]
    assert e["scenes"] == 500 and e["large"] == pytest.approx(expert_returns("large", 500).mean())
    assert e["small"] < 3.5 < e["ideal"] and e["large"] > 3.9
    from hsa_full.upright.expert import random_first_grasp# and how sparse its first positives are at epsilon = 1
    p, se = random_first_grasp("large", 2000)
    assert 0 <= p < 0.05 and se == pytest.approx((p * (1 - p) / 2000) ** 0.5)
    assert f"| scripted expert on the true scene (500 scenes) | {e['small']:.2f} | {e['ideal']:.2f} | {e['large']:.2f} |" in md


def test_missing_runs_exit_2(tmp_path, capsys):
    assert upright_levels.main([str(tmp_path / "nothing")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no finished realization" in err


@pytest.mark.slow
def test_missing_curves_are_named_not_drawn(runs, tmp_path, capsys):
    import shutil
    partial = tmp_path / "partial"
    shutil.copytree(runs / "standard-L123-tiny", partial / "standard-L123-tiny")
    r = upright_levels.make(partial, tmp_path, "tiny", segment=4)
    assert [c["variant"] for c in r["curves"]] == ["standard-L123-tiny"]
    assert "standard-L1-tiny         not drawn" in capsys.readouterr().out
    z = upright_zd_table.make(partial, tmp_path, "tiny", segment=4)
    md = (tmp_path / "upright_zd_table.md").read_text()
    assert z["columns"]["small"] is None and z["columns"]["ideal"]["realizations"] == 2
    assert "| realizations x last episodes, ours | not finished | 2 x 8 | not finished |" in md


@pytest.mark.slow
def test_runs_table_lists_every_run_with_its_time(runs, tmp_path):
    from paper_figs.extra import upright_runs
    table = upright_runs.make(runs, tmp_path)
    assert table.count("| yes |") == 12 and "standard-L1-tiny | r0001" in table
    assert (tmp_path / "upright_runs.md").exists()


def test_the_papers_large_sigma_fits_three_failed_sessions_of_ten():
    text, rows = upright_zd_table.mixture_note(3.90)
    assert "7 sessions ending at ours (3.90) and 3 failed ones ending near 0.33" in text
    assert [r["possible"] for r in rows[:3]] == [False, False, True]          # 1 or 2 failures need f < 0
    best = rows[2]
    assert abs(best["sigma"] - 1.75) < 0.05 and abs(rows[3]["sigma"] - 1.75) > 0.3
    assert "no failed sessions are needed" in upright_zd_table.mixture_note(2.5)[0]


@pytest.mark.slow
def test_equal_steps_table_compares_like_protocols(runs, tmp_path, capsys):
    import pandas as pd
    from investigations import upright_equal_steps as es
    r = es.make(runs, runs, tmp_path, episodes=8, preset="tiny", window=4)
    conf = r["configurations"]
    assert set(conf) == {"L1", "L3", "L3-10"} and conf["L3"]["window_means"] == conf["L3-10"]["window_means"]
    with_control = es.make(runs, runs, tmp_path, episodes=8, preset="tiny", window=4, control=runs)
    pc = with_control["precision_control"]
    assert pc["episodes"] == 8 and pc["windows"]["0-3"]["control"] == pc["windows"]["0-3"]["L3"]
    assert "Precision control" in with_control["verdict"]
    e = pd.read_parquet(runs / "standard-L1-tiny" / "r0001" / "episodes.parquet")["return"].to_numpy()
    assert conf["L1"]["window_means"]["4-7"][1] == pytest.approx(e[4:8].mean())
    assert conf["L1"]["steps_per_round"] == conf["L3-10"]["steps_per_round"] == 2
    assert "accounts for 0 %" in r["verdict"] or "not behind" in r["verdict"]
    for f in ("upright_equal_steps.png", "upright_equal_steps.md", "upright_equal_steps.json"):
        assert (tmp_path / f).stat().st_size > 200
    assert "L = 3, 2 minibatches / round" in (tmp_path / "upright_equal_steps.md").read_text()
    from analysis.studies.upright_equal_steps import windows
    assert windows(10_000) == [(0, 1000), (5000, 6000), (9000, 10000)]


@pytest.mark.slow
def test_equal_steps_refuses_unequal_budgets(runs, tmp_path, capsys):
    from investigations import upright_equal_steps as es
    steps = tmp_path / "steps"
    run_tasks(tasks(preset("tiny", levels="L123", n_episodes=8, greedy_from=4, train_every=8, steps_per_round=1),
                    "tiny", range(1)), steps, progress=False)
    assert es.main([str(runs), str(steps), "--preset", "tiny", "--episodes", "8", "--window", "4",
                    "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not equal gradient steps" in err
    assert es.main([str(runs), str(steps), "--preset", "tiny", "--episodes", "80", "--window", "4"]) == 2
    assert "fewer than --episodes 80" in capsys.readouterr().err


@pytest.mark.slow
def test_lookahead_causes_measures_each_candidate_against_its_reference(runs, tmp_path, capsys):
    import pandas as pd
    from investigations import upright_lookahead_causes as lc
    short = dict(variant="lookahead", n_episodes=8, greedy_from=4, train_every=8)
    cands = tmp_path / "cands"
    run_tasks(tasks(preset("tiny", steps_per_round=3, **short), "tiny", range(1)), cands / "steps3", progress=False)
    run_tasks(tasks(preset("tiny", levels="lookahead36", **short), "tiny", range(2)), cands / "crop36", progress=False)
    (cands / "still-running").mkdir()                    # a subfolder without a finished run is skipped
    r = lc.make(runs, cands, tmp_path, episodes=8, preset="tiny", window=4)
    conf = r["configurations"]
    assert list(conf) == ["standard", "lookahead", "crop36", "steps3"]
    assert conf["steps3"]["change"] == {"steps_per_round": [2, 3]} and conf["crop36"]["change"] == {
        "levels": ["lookahead", "lookahead36"]}
    ret = lambda v, i: pd.read_parquet(v / f"r{i:04d}" / "episodes.parquet")["return"].to_numpy()[4:8].mean()
    la, st = ret(runs / "lookahead-lookahead-tiny", 0), ret(runs / "standard-L123-tiny", 0)
    s3 = ret(cands / "steps3" / "lookahead-lookahead-tiny", 0)
    assert conf["steps3"]["shared"] == [0] and conf["steps3"]["delta"] == pytest.approx(s3 - la)
    assert conf["steps3"]["gap"] == pytest.approx(st - la)
    assert conf["crop36"]["realizations"] == [0, 1] and conf["crop36"]["reference"] == "lookahead"
    assert "steps3 (steps_per_round 2 -> 3)" in r["verdict"]
    for f in ("upright_lookahead_causes.png", "upright_lookahead_causes.md", "upright_lookahead_causes.json"):
        assert (tmp_path / f).stat().st_size > 200
    # a run in another precision that changes nothing else is the control of the candidates in that precision
    run_tasks(tasks(preset("tiny", precision="bfloat16", **short), "tiny", range(1)), cands / "bf16", progress=False)
    run_tasks(tasks(preset("tiny", precision="bfloat16", steps_per_round=3, **short), "tiny", range(1)),
              cands / "steps3bf16", progress=False)
    r = lc.make(runs, cands, tmp_path, episodes=8, preset="tiny", window=4)
    conf = r["configurations"]
    assert conf["steps3bf16"]["reference"] == "bf16" and conf["bf16"]["reference"] == "lookahead"
    assert conf["steps3"]["reference"] == "lookahead"
    assert lc.main([str(runs), str(tmp_path / "none"), "--preset", "tiny", "--episodes", "8", "--window", "4"]) == 2
    assert "is not a folder of candidate runs" in capsys.readouterr().err


@pytest.mark.slow
def test_large_sessions_pools_folders_and_counts_failures(runs, tmp_path, capsys):
    import pandas as pd
    from investigations import upright_large_sessions as ls
    more = tmp_path / "more"  # realization 2 in another precision: a second folder, as float32 runs beside bf16
    run_tasks(tasks(preset("tiny", levels="large", precision="bfloat16", n_episodes=8, greedy_from=4, train_every=8),
                    "tiny", [2], threads=2), more, progress=False)
    r = ls.make([runs, more], tmp_path, preset="tiny", last=4, threshold=10.0, segment=4)
    rows = [line.split(" | ") for line in (tmp_path / "upright_large_sessions.md").read_text().splitlines()
            if line.startswith("| ") and line[2].isdigit()]
    assert [(row[0], row[-1]) for row in rows] == [("| 0", "1 |"), ("| 1", "1 |"), ("| 2", "2 |")]  # fit threads
    assert r["realizations"] == 3 and r["failed"] == [0, 1, 2] and r["mixture"] is None
    assert r["precision"]["2"] == "bfloat16" and r["precision"]["0"] != "bfloat16"
    e = pd.read_parquet(more / "standard-large-tiny" / "r0002" / "episodes.parquet")["return"].to_numpy()
    assert r["finals"]["2"] == pytest.approx(e[-4:].mean())
    assert r["epsilon"]["2"] == pytest.approx(e[:4].mean())  # greedy_from 4: the 4 episodes before it
    from analysis.upright import misses_by_placed   # runs made today keep each stage's reward: the column is filled
    ep = pd.read_parquet(more / "standard-large-tiny" / "r0002" / "episodes.parquet").iloc[4:]
    want = misses_by_placed(ep[[f"reward_t{t}" for t in range(4)]].to_numpy(), ep[[f"holding_t{t}" for t in range(4)]].to_numpy())
    assert r["second_misses"]["2"] == want.get(1, 0.0)
    assert ls.make([runs], tmp_path, preset="tiny", last=5, threshold=10.0, segment=4)["epsilon"]["0"] is None
    assert ls.make([runs], tmp_path, preset="tiny", last=4, threshold=-1.0, segment=4)["failed"] == []
    for f in ("upright_large_sessions.png", "upright_large_sessions.md", "upright_large_sessions.json"):
        assert (tmp_path / f).stat().st_size > 200
    assert ls.main([str(runs), str(runs), "--preset", "tiny", "--last", "4"]) == 2     # one seed twice
    assert "realization 0 is in both" in capsys.readouterr().err
    assert ls.main([str(tmp_path / "none"), "--preset", "tiny"]) == 2
    assert "has no standard-large-tiny/" in capsys.readouterr().err


@pytest.mark.slow
def test_large_stages_counts_what_each_greedy_stage_earned(runs, tmp_path, capsys):
    from analysis.upright import evaluate
    from analysis.studies import upright_large_stages as stages
    from investigations import upright_large_stages as st
    rec = tmp_path / "stages.json"
    assert st.main(["evaluate", str(runs), "--preset", "tiny", "--scenes", "8", "--out", str(rec)]) == 0
    recs = stages.read_eval(rec)
    assert [r["realization"] for r in recs] == [0, 1]
    e = evaluate(runs / "standard-large-tiny" / "r0001", scenes=8, seed=1)
    assert recs[1]["stages"] == e["stages"] and recs[1]["greedy_return_mean"] == e["greedy_return_mean"]
    s = e["stages"]
    # grasps and places per episode make up the episode's stages, and their rewards its return
    tmax = 4
    assert sum(v for k, v in s.items() if k != "episodes") == pytest.approx(tmax)
    assert sum(float(k.split()[1]) * v for k, v in s.items() if k != "episodes") == pytest.approx(e["greedy_return_mean"])
    # the unrewarded grasps split by pegs already placed add up to evaluate's "grasp 0", and grasp_foci, playing
    # the same scenes, counts the same grasps in its reward-0 groups
    assert sum(stages.misses_by_peg(recs[1]).values()) == pytest.approx(s["grasp 0"])
    for placed, share in recs[1]["misses_by_placed"].items():
        assert recs[1]["foci"][f"{placed} placed, reward 0"]["grasps"] == round(share * e["scenes"])
    assert all(len(g["median_m"]) == 3 for g in recs[1]["foci"].values())
    # every grasp is counted at one level-1 height; the grasps with one free peg include all those made with one
    # peg placed (two pegs per scene), and the ones that took it include those rewarded
    foci, lone = recs[1]["foci"], recs[1]["one_free_peg"]
    assert all(sum(g["level1_z_mm"].values()) == g["grasps"] for g in foci.values())
    one = {k: g["grasps"] for k, g in foci.items() if k.startswith("1 placed")}
    assert sum(lone["grasps"]) >= sum(one.values())
    took = sum(n * t for n, t in zip(lone["grasps"], lone["took"]) if n)
    assert took == pytest.approx(round(took)) and took >= one.get("1 placed, reward 1", 0)
    # evaluating one realization again replaces its record, the other stays
    assert st.main(["evaluate", str(runs / "standard-large-tiny" / "r0000"), "--scenes", "16", "--out", str(rec)]) == 0
    assert [(r["realization"], r["scenes"]) for r in stages.read_eval(rec)] == [(0, 16), (1, 8)]
    r = st.make(rec, tmp_path, lower=10.0)
    assert set(r["modes"]) == {"lower"} and r["modes"]["lower"]["realizations"] == [0, 1]
    assert (tmp_path / "upright_large_stages.png").stat().st_size > 200
    assert "grasp took nothing" in (tmp_path / "upright_large_stages.md").read_text()
    assert sum(e["patterns"].values()) == pytest.approx(1, abs=0.01) and all(len(k.split()) == tmax for k in e["patterns"])
    rec.write_text('{"records": [{"realization": 0}]}')
    assert st.main(["table", str(rec), "--out", str(tmp_path)]) == 2
    assert "record 0 lacks" in capsys.readouterr().err
    assert st.main(["evaluate", str(tmp_path / "none"), "--out", str(rec)]) == 2
    assert "neither a realization folder" in capsys.readouterr().err


def test_shortest_graspable_peg_is_the_lowest_reachable_hand_less_the_closing_region():
    import itertools
    from analysis.upright import shortest_graspable
    from hsa_full.core.levels import level_preset
    for name in ("large", "ideal", "L123"):
        lv = level_preset(name)
        finer = [np.unique(lv.offsets(k)[:, 2]) for k in range(1, lv.L)]
        lowest = min(sum(c) for c in itertools.product(*finer))   # every combination of the finer levels' cells
        got = shortest_graspable(lv, closing_dz=0.0375)
        assert list(got) == sorted(got) and len(got) == 4
        for z1 in np.unique(lv.centre[2] + lv.offsets(0)[:, 2]):
            assert got[int(round(1000 * z1))] == pytest.approx(max(0.0, 1000 * (z1 + lowest - 0.0375)), abs=0.05)
    assert shortest_graspable(level_preset("large"), closing_dz=1.0) == {17: 0.0, 52: 0.0, 86: 0.0, 120: 0.0}


def test_height_summary_compares_the_modes_lone_short_pegs(tmp_path):
    from analysis.studies import upright_large_stages as stages
    from investigations import upright_large_stages as st
    bins = [30, 35, 40, 45, 50, 60, 70, 80, 100]

    def rec(k, final, top_grasps, took):
        return {"realization": k, "final": final, "levels": "large", "greedy_return_mean": final, "misses_by_placed": {},
                "stages": {"episodes": 10, "grasp 0": 0.1, "grasp -1": 0.0, "place 0": 0.0},
                "foci": {"0 placed, reward 1": {"grasps": 10, "median_m": [0.03] * 3,
                                                "level1_z_mm": {"86": 10 - top_grasps, "120": top_grasps}}},
                "one_free_peg": {"bins_mm": bins, "grasps": [4, 0] + [5] * 6, "took": [took, float("nan")] + [1.0] * 6}}
    h = stages.height_summary([rec(0, 3.9, 0, 1.0), rec(1, 3.4, 8, 0.25), rec(2, 3.3, 10, 0.0)])
    assert h["highest_level1_mm"] == 120 and h["short_below_mm"] == 40 and h["shortest_graspable_mm"][120] == 40.6
    assert [(r["top_share"], r["short_took"], r["short_grasps"]) for r in h["rows"]] == [(0.0, 1.0, 4), (0.8, 0.25, 4), (1.0, 0.0, 4)]
    assert "in 90% of the lower mode's grasps (realizations 1, 2) against 0% of the upper mode's" in h["text"]
    assert "under 40 mm is taken in 12% of the lower mode's grasps against 100%" in h["text"]
    path = tmp_path / "recs.json"
    path.write_text(json.dumps({"records": [rec(0, 3.9, 0, 1.0), rec(1, 3.4, 8, 0.25)]}))
    st.make(path, tmp_path, lower=3.6)
    md = (tmp_path / "upright_large_stages.md").read_text()
    assert "| 1 | 0.80 | 0.25 (4) | - | 1.00 (5) |" in md and "120 mm: 40.6 mm" in md
    old = rec(0, 3.9, 0, 1.0)
    del old["one_free_peg"]
    assert stages.height_summary([old]) is None


def test_second_grasp_misses_read_only_fully_recorded_greedy_phases(tmp_path):
    import pandas as pd
    from records import finish

    from analysis.studies.upright_large_sessions import second_grasp_misses
    d = tmp_path / "standard-large-cpu" / "r0000"   # a finished realization (its files unrecorded, as in old runs)
    d.mkdir(parents=True)
    finish(d, {})
    rows = {"return": [2.0, 2.0, 4.0], **{f"reward_t{t}": [1.0, 1.0, 1.0] if t < 2 else [0.0, 0.0, 1.0] for t in range(4)},
            **{f"holding_t{t}": [0, 1, 0, 0][t:t + 1] * 2 + [t % 2] for t in range(4)}}
    pd.DataFrame(rows).to_parquet(d / "episodes.parquet")
    assert second_grasp_misses(d, 0) == pytest.approx(4 / 3)   # two episodes miss the second grasp twice
    assert second_grasp_misses(d, 2) == 0.0
    rows["holding_t0"][0] = -1                                          # played before the records existed
    pd.DataFrame(rows).to_parquet(d / "episodes.parquet")
    assert second_grasp_misses(d, 0) is None and second_grasp_misses(d, 1) == 1.0
    pd.DataFrame({"return": rows["return"]}).to_parquet(d / "episodes.parquet")
    assert second_grasp_misses(d, 0) is None


def test_large_sessions_on_runs_like_the_kept_ones_weighs_the_papers_failure_mixture(tmp_path):
    """Three cpu-preset realizations ending near 3.90, recorded before the trainer kept each stage's reward (as the
    kept bfloat16 runs were): none fails, and the paper's mu and sigma fit 3 failures in 10."""
    from records import realizations, set_returns, upright_runs

    from investigations import upright_large_sessions as ls
    kept = upright_runs(tmp_path / "kept", variants=["standard-large-cpu"])
    for k, d in enumerate(realizations(kept, "standard-large-cpu")):
        set_returns(d, np.full(3000, 3.88 + 0.02 * k), greedy_from=2000, drop_stage_columns=True)
    r = ls.make([kept], tmp_path)
    assert r["realizations"] == 3 and r["failed"] == [] and r["mixture"]["failed"] == 3  # paper: 3 failures in 10
    assert set(r["second_misses"].values()) == {None}   # recorded before the trainer kept each stage's reward
    assert r["odds"]["p_at_most"] == pytest.approx(0.7 ** 3) and r["odds"]["rate_ci"][0] == 0.0


@pytest.mark.slow
def test_large_protocol_trials_compare_ideal_and_large_under_one_change(runs, tmp_path, capsys):
    import pandas as pd
    from analysis.studies import upright_large_protocol as protocol
    from investigations import upright_large_protocol as lp
    from analysis.studies.upright_large_sessions import second_grasp_misses
    short = dict(n_episodes=12, greedy_from=8, train_every=8, steps_per_round=3)
    trials = tmp_path / "trials"
    for levels in ("ideal", "large"):
        run_tasks(tasks(preset("tiny", levels=levels, **short), "tiny", range(2)), trials / "steps3", progress=False)
    run_tasks(tasks(preset("tiny", levels="ideal", **short), "tiny", range(1)), trials / "still-running", progress=False)
    r = lp.make(trials, [runs], tmp_path, preset="tiny", window=4, threshold=10.0)
    (t,) = r["trials"]
    assert t["name"] == "steps3" and t["change"] == {"steps_per_round": [2, 3]} and t["greedy_from"] == 8
    ret = lambda folder, v, i: pd.read_parquet(folder / v / f"r{i:04d}" / "episodes.parquet")["return"].to_numpy()
    for lv, kept in (("ideal", "L123"), ("large", "large")):
        got = t["levels"][lv]
        assert got["realizations"] == [0, 1] and got["stalled"] == [0, 1]      # all below a line of 10
        for i in (0, 1):
            x = ret(trials / "steps3", f"standard-{lv}-tiny", i)
            missed = second_grasp_misses(trials / "steps3" / f"standard-{lv}-tiny" / f"r{i:04d}", 8)
            assert missed is not None and 0 <= missed <= 3
            assert got["per_realization"][str(i)] == {"greedy": pytest.approx(x[8:].mean()),
                                                      "epsilon": pytest.approx(x[4:8].mean()), "second_misses": missed}
        k = [ret(runs, f"standard-{kept}-tiny", i)[4:8].mean() for i in (0, 1)]
        assert got["kept_epsilon"] == pytest.approx(sum(k) / 2) and got["kept_realizations"] == [0, 1]
    i, la = t["levels"]["ideal"], t["levels"]["large"]
    assert t["gap"] == pytest.approx(la["greedy"] - i["greedy"])
    assert t["singles_out"] == (t["gap"] < -2 * max(la["greedy_std"], i["greedy_std"]))   # equal stalls
    # with one realization of an arm the spread is unknown: a gap alone singles out nothing
    one = tmp_path / "one"
    for levels in ("ideal", "large"):
        run_tasks(tasks(preset("tiny", levels=levels, **short), "tiny", range(1)), one / "steps3", progress=False)
    (t1,) = protocol.compare(one, [runs], preset="tiny", window=4, threshold=-1.0)[1]["trials"]
    assert not t1["spread_known"] and t1["singles_out"] == protocol.singles_out(t1["levels"]["ideal"], t1["levels"]["large"])
    assert "only stalls are counted" in protocol.compare(one, [runs], preset="tiny", window=4, threshold=-1.0)[1]["verdict"]
    assert "steps3 (steps_per_round 2 -> 3)" in r["verdict"]
    for f in ("upright_large_protocol.png", "upright_large_protocol.md", "upright_large_protocol.json"):
        assert (tmp_path / f).stat().st_size > 200
    assert lp.make(trials, [runs], tmp_path, preset="tiny", window=4, threshold=-1.0)["trials"][0]["levels"]["large"][
        "stalled"] == []
    # ideal and large of one trial must share their protocol
    run_tasks(tasks(preset("tiny", levels="large", **dict(short, steps_per_round=4)), "tiny", range(1)),
              trials / "unlike", progress=False)
    run_tasks(tasks(preset("tiny", levels="ideal", **short), "tiny", range(1)), trials / "unlike", progress=False)
    assert lp.main([str(trials), str(runs), "--preset", "tiny", "--window", "4"]) == 2
    assert "runs ideal and large under different protocols (steps_per_round 3 -> 4)" in capsys.readouterr().err
    assert lp.main([str(tmp_path / "none"), str(runs), "--preset", "tiny"]) == 2
    assert "is not a folder of trials" in capsys.readouterr().err
