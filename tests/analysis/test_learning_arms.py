"""investigations.learning_arms compares the arms of issue 48 per domain on their own wall clocks, from records only
(hand-written finished realizations, :func:`records.cnn_run`, and 6-DoF held-out test records written here), and
the committed 6-DoF blocks records."""
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from records import cnn_run

from analysis.report.context import EXPERT_NOTE, SYMMETRY_NOTE
from analysis.sixdof import PAPER
from analysis.studies import learning_arms as study
from hsa_full.agents.config import preset
from investigations import learning_arms as la

EPISODES, GREEDY, WINDOW, LAST = 400, 300, 100, 100


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    """``arms/bottles/{bf16,expert-d4}``, ``arms/upright/up-expert`` and kept runs of both domains (3 and 2)."""
    base = tmp_path_factory.mktemp("arms")
    rng = np.random.default_rng(5)
    bottles = preset("cpu", domain="bottles", precision="bfloat16")
    run = lambda out, cfg, r: cnn_run(out, cfg, "cpu", r, rng, EPISODES, GREEDY)
    run(base / "arms" / "bottles" / "bf16", bottles, 0)
    run(base / "arms" / "bottles" / "expert-d4",
        preset("cpu", domain="bottles", precision="bfloat16", expert_episodes=50, symmetry="d4"), 0)
    run(base / "arms" / "upright" / "up-expert", preset("cpu", precision="bfloat16", expert_episodes=20), 0)
    for r in range(3):
        run(base / "kept" / "bottles", preset("cpu", domain="bottles", precision="float32"), r)
    for r in range(2):
        run(base / "kept" / "upright", preset("cpu", precision="bfloat16"), r)
    return base


def _args(root: Path, out: Path) -> list[str]:
    return [str(root / "arms"), "--kept", f"bottles={root / 'kept' / 'bottles'}", "--kept",
            f"upright={root / 'kept' / 'upright'}", "--out", str(out), "--window", str(WINDOW), "--last", str(LAST)]


def _by_hand(d: Path, metric: str) -> dict:
    """What the table must say of one realization, computed here from its files."""
    e, rd = pd.read_parquet(d / "episodes.parquet"), pd.read_parquet(d / "rounds.parquet")
    s = json.loads((d / "summary.json").read_text())
    raw = np.array([e["seconds"].iloc[:i + 1].sum() + rd.loc[rd["episode"] <= i + 1, "seconds"].sum() for i in range(len(e))])
    hours = raw * s["wall_s"] / raw[-1] / 3600
    return {"greedy": {m: e[m].iloc[-LAST:].astype(float).mean() for m in ("placed", "grasped", "return")},
            "wall_h": s["wall_s"] / 3600, "load": np.mean(s["load_average_1min"]),
            "windows": [e[metric].iloc[k:k + WINDOW].astype(float).mean() for k in range(0, GREEDY, WINDOW)],
            "window_hours": [hours[k + WINDOW - 1] for k in range(0, GREEDY, WINDOW)]}


def test_the_table_holds_what_the_records_say(root, tmp_path, capsys):
    assert la.main(_args(root, tmp_path)) == 0
    arms = {(a["domain"], a["arm"]): a for a in json.loads((tmp_path / "learning_arms.json").read_text())["arms"]}
    assert set(arms) == {("bottles", "kept"), ("bottles", "bf16"), ("bottles", "expert-d4"), ("upright", "kept"),
                         ("upright", "up-expert")}
    kept = arms[("bottles", "kept")]
    hand = [_by_hand(root / "kept" / "bottles" / "standard-bottles-cpu" / f"r{r:04d}", "placed") for r in range(3)]
    assert kept["realizations"] == [0, 1, 2] and kept["precision"] == ["float32"] and kept["change"] == {}
    assert kept["wall_h"] == pytest.approx([h["wall_h"] for h in hand])
    assert kept["load_mean"] == pytest.approx([h["load"] for h in hand])
    for m in ("placed", "grasped", "return"):
        v = [h["greedy"][m] for h in hand]
        assert kept["greedy"][m]["mean"] == pytest.approx(np.mean(v)) and kept["greedy"][m]["std"] == pytest.approx(np.std(v, ddof=1))
    mean = np.mean([h["windows"] for h in hand], axis=0)
    assert kept["curve"]["placed"] == pytest.approx(mean)
    assert kept["curve"]["hours"] == pytest.approx(np.mean([h["window_hours"] for h in hand], axis=0), rel=1e-5)  # float32 seconds
    for level in (0.25, 0.5, 1.0):   # the first window of the mean curve at or above the level
        hit = [i for i, v in enumerate(mean) if v >= level]
        got = kept["first_reached"][f"placed {level:g}"]
        assert got == (None if not hit else {"hours": pytest.approx(kept["curve"]["hours"][hit[0]], rel=1e-5),
                                              "episodes": (hit[0] + 1) * WINDOW})
    # random episodes (grasped ~ 1.2, placed ~ 0.84) and walls of 3,000-9,000 s: short of the target
    assert not kept["met"] and "placed below 1.6" in kept["short"] and "grasped below 1.9" in kept["short"]
    assert kept["met"] == all(h["wall_h"] <= 2 and h["greedy"]["placed"] >= 1.6 and h["greedy"]["grasped"] >= 1.9 for h in hand)

    d4 = arms[("bottles", "expert-d4")]
    assert d4["change"] == {"expert_episodes": [0, 50], "symmetry": ["none", "d4"]}
    assert d4["label"] == f"{EXPERT_NOTE}; {SYMMETRY_NOTE.format('d4')}" and arms[("bottles", "bf16")]["label"] == ""
    up = arms[("upright", "up-expert")]
    h = _by_hand(root / "arms" / "upright" / "up-expert" / "standard-L123-expert20-cpu" / "r0000", "return")
    assert up["greedy"]["return"]["mean"] == pytest.approx(h["greedy"]["return"]) and up["greedy"]["return"]["std"] is None
    assert up["curve"]["return"] == pytest.approx(h["windows"]) and up["target"] == {"return": 3.85}
    assert up["label"] == EXPERT_NOTE and up["change"] == {"expert_episodes": [0, 20]}
    md = (tmp_path / "learning_arms.md").read_text()
    assert f"| expert-d4 ({EXPERT_NOTE}; {SYMMETRY_NOTE.format('d4')}) | expert_episodes 0 -> 50, symmetry none -> d4 |" in md
    assert "return >= 3.85 within 20 min" in md and "## upright" in md
    assert md in capsys.readouterr().out
    for f in ("learning_arms.png", "learning_arms.pdf"):
        assert (tmp_path / f).stat().st_size > 1000


def test_bad_input_is_one_line_exit_2_and_nothing_written(root, tmp_path, capsys):
    out = tmp_path / "out"
    cases = [([str(tmp_path / "none"), "--out", str(out)], "is not a folder of domain folders"),
             ([*_args(root, out)[:1], "--kept", "bottles", "--out", str(out)], "--kept takes DOMAIN=FOLDER"),
             ([*_args(root, out)[:1], "--kept", f"bottles={tmp_path / 'none'}", "--out", str(out)],
              "no realizations of standard-bottles-cpu"),
             ([*_args(root, out), "--last", "200"], "are not all greedy")]
    (tmp_path / "odd" / "sixdof").mkdir(parents=True)
    cases.append(([str(tmp_path / "odd"), "--out", str(out)], "no target for the domain folder 'sixdof'"))
    for args, words in cases:
        assert la.main(args) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and words in err and "Traceback" not in err, (args, err)
    assert not out.exists()


# ---------------------------------------------------------------- 6-DoF: the sixdof-<task> folders, held-out tests
REPO = Path(__file__).resolve().parents[2]


def _sixdof(task: str = "blocks", **changes):
    base = preset("cpu", domain="sixdof", **changes)
    return type(base).from_dict({**base.to_dict(), "world_settings": [*base.world_settings, f"task={task}"]})


def _test(variant: str, r: int, places: int, tested: str = "held-out objects", task: str = "blocks",
          trained: int = EPISODES, grasps: int = 300) -> dict:
    """One record as ``paper_figs.sixdof_table evaluate`` writes it, its folder on another machine."""
    return {"task": task, "tested": tested, "realization": r, "episodes": 500, "grasp_attempts": 500,
            "grasps": grasps, "place_attempts": grasps, "places": places, "trained_episodes": trained,
            "grasp_tally": {"attempts": 500, "held": grasps, "no_target": 20, "approach_failed": 5,
                            "antipodal_failed": 500 - grasps - 10, "collision_failed": 30},
            "place_tally": {"attempts": grasps, "placed": places, "orientation_failed": grasps - places,
                            "position_failed": 3, "collision_failed": 0},
            "folder": f"/elsewhere/runs/{variant}/r{r:04d}"}


def _arm(folder: Path, cfg, realizations=(0,), tests: list | None = None) -> str:
    """Realizations of ``cfg`` in the results folder ``folder`` and, given ``tests`` (records), its evaluation."""
    rng = np.random.default_rng(7)
    for r in realizations:
        d = cnn_run(folder, cfg, "cpu", r, rng, EPISODES, GREEDY)
    if tests is not None:
        (folder / study.EVAL).write_text(json.dumps(tests))
    return d.parent.name


def test_sixdof_targets_and_kept_variant_come_from_the_paper_and_the_cli():
    for task in ("blocks", "mugs", "bottles"):
        t = study.TARGETS[f"sixdof-{task}"]
        assert (t.domain, t.task, t.at_least, t.budget_h) == ("sixdof", task, (PAPER[task]["task"],), 3.0)
    assert study.TARGETS["sixdof-blocks"].at_least == (0.64,)
    # the name `hsa train sixdof --task blocks` gives its folder: the preset's world settings, then the task
    assert study.kept_variant("sixdof-blocks") == "standard-sixdof-rewardsshaped-level1_on_pointstrue-taskblocks-cpu"
    assert study.against_preset("sixdof-mugs", _sixdof("mugs", expert_episodes=10).to_dict()) == {"expert_episodes": (0, 10)}


def test_met_is_judged_on_held_out_objects_not_on_training_greedy(tmp_path, capsys):
    arms = tmp_path / "arms" / "sixdof-blocks"
    v = _arm(arms / "short", _sixdof(expert_episodes=20), tests=[_test("x", 0, 290), _test(
        "standard-sixdof-rewardsshaped-level1_on_pointstrue-taskblocks-expert20-cpu", 0, 250, "training objects"),
        _test("standard-sixdof-rewardsshaped-level1_on_pointstrue-taskblocks-expert20-cpu", 0, 50)])
    _arm(arms / "reaches", _sixdof(lr=1e-4), tests=[_test("standard-sixdof-rewardsshaped-level1_on_pointstrue-taskblocks-cpu", 0, 330, grasps=400)])
    _arm(arms / "untested", _sixdof(lr=2e-4))
    kept = tmp_path / "kept"
    kv = _arm(kept, _sixdof(), (0, 1), [_test(study.kept_variant("sixdof-blocks"), r, p) for r, p in ((0, 5), (1, 9))])
    out = tmp_path / "out"
    assert la.main([str(tmp_path / "arms"), "--kept", f"sixdof-blocks={kept}", "--out", str(out), "--window",
                    str(WINDOW)]) == 0
    got = {a["arm"]: a for a in json.loads((out / "learning_arms.json").read_text())["arms"]}
    short, kept_arm = got["short"], got["kept"]
    assert short["variant"] == v and kept_arm["variant"] == kv
    # random training episodes place ~0.84 per episode, above 0.64; the held-out test places 50 of 500
    assert short["greedy"]["placed"]["mean"] > 0.64 and short["greedy_episodes"] == EPISODES - GREEDY
    h = short["held_out"]
    assert [r["task"] for r in h["per_realization"]] == [0.1] and h["grasp"]["mean"] == pytest.approx(0.6)
    assert short["met"] is False and short["short"] == ["held-out task rate below 0.64"]
    assert h["failures"]["place"] == {"attempts": 300, "placed": 50, "orientation_failed": 250, "position_failed": 3,
                                      "collision_failed": 0}
    assert got["reaches"]["met"] is True and got["reaches"]["held_out"]["task"]["mean"] == pytest.approx(0.66)
    assert got["untested"]["met"] is None and got["untested"]["held_out"] is None
    assert [r["task"] for r in kept_arm["held_out"]["per_realization"]] == [0.01, 0.018]
    assert kept_arm["held_out"]["task"]["mean"] == pytest.approx(0.014) and kept_arm["met"] is False
    md = (out / "learning_arms.md").read_text()
    assert "| no held-out evaluation | not judged (no held-out evaluation) |" in md
    assert "| 0.100 / 0.60 (50 / 500) | no (held-out task rate below 0.64) |" in md
    assert "| 0.014 ± 0.006 / 0.60 ± 0.00 (14 / 1,000) |" in md
    assert "| short | grasps held 300 of 500; " in md and "held-out task rate >= 0.64 within 180 min" in md
    capsys.readouterr()


@pytest.mark.parametrize("tests, words", [
    ([_test("V", 0, 5), _test("V", 1, 5)], "tests a realization the arm does not hold (it holds [0])"),
    ([_test("V", 0, 5, "training objects")], "holds no held-out test of realization(s) 0 of V"),
    ([_test("V", 0, 5), _test("V", 0, 6)], "is a second held-out test of that realization"),
    ([_test("V", 0, 5, task="mugs")], "tests the task mugs, not blocks"),
    ([{**_test("V", 0, 5), "realization": 1}], "records realization 1, not its folder's"),
    ([_test("V", 0, 5, trained=EPISODES // 2)], "tests weights after 200 episodes"),
    ([{k: v for k, v in _test("V", 0, 5).items() if k != "folder"}], "names no folder"),
    ([_test("other", 0, 5)], "holds no held-out test of realization(s) 0 of V")])
def test_held_out_records_must_match_the_realizations(tmp_path, capsys, tests, words):
    cfg = _sixdof(expert_episodes=20)
    v = study.kept_variant("sixdof-blocks").replace("-cpu", "-expert20-cpu")
    _arm(tmp_path / "arms" / "sixdof-blocks" / "a", cfg,
         tests=[{**t, "folder": t["folder"].replace("/V/", f"/{v}/")} if "folder" in t else t for t in tests])
    out = tmp_path / "out"
    assert la.main([str(tmp_path / "arms"), "--out", str(out), "--window", str(WINDOW)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words.replace(" V", f" {v}") in err and "Traceback" not in err, err
    assert not out.exists()


def test_a_folder_of_another_task_is_refused(tmp_path, capsys):
    _arm(tmp_path / "arms" / "sixdof-blocks" / "mugs-run", _sixdof("mugs"))
    out = tmp_path / "out"
    assert la.main([str(tmp_path / "arms"), "--out", str(out), "--window", str(WINDOW)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "holds sixdof runs with task mugs, not blocks (domain folder sixdof-blocks)" in err, err
    assert not out.exists()


def test_the_committed_sixdof_records():
    """The expert arm's held-out test places 10 of 500 episodes; the kept runs' file also tests another blocks
    variant, which is left out."""
    ex = study.arm("sixdof-blocks", "expert", REPO / "paper_figs" / "data" / "arms" / "sixdof-blocks" / "expert")
    assert ex["held_out"]["per_realization"] == [{"realization": 0, "episodes": 500, "grasps": 213, "places": 10,
                                                  "task": 0.02, "grasp": 0.426}]
    assert ex["met"] is False and ex["greedy_episodes"] == 500 and ex["label"] == EXPERT_NOTE
    kept = study.arm("sixdof-blocks", "kept", REPO / "paper_figs" / "data" / "sixdof", study.kept_variant("sixdof-blocks"))
    assert [r["places"] for r in kept["held_out"]["per_realization"]] == [4, 7, 6] and kept["precision"] == ["float32"]


# ---------------------------------------------------------------- bottles: in clutter, and the clutter cross-test
def _bottles(clutter: int = 0, **changes):
    base = preset("cpu", domain="bottles", precision="bfloat16", **changes)
    return type(base).from_dict({**base.to_dict(), "world_settings": [*base.world_settings, f"n_clutter={clutter}"]}) \
        if clutter else base


def _cross(variant: str, r: int, placed: float, trained: str = "no clutter", tested: str = "clutter",
           episodes: int | None = EPISODES) -> dict:
    """One record as ``investigations.bottles_cross`` writes it, its folder on another machine."""
    return {"trained": trained, "tested": tested, "realization": r, "placed_mean": placed, "grasped_mean": 1.5,
            "return_mean": placed + 1.5, "episodes": 500, "world_settings": ["n_clutter=3"],
            "folder": f"/elsewhere/{variant}/r{r:04d}", "weights": "weights.npz", "trained_episodes": episodes}


def test_bottles_in_clutter_have_their_own_folder_and_target(tmp_path, capsys):
    assert study.kept_variant("bottles-clutter") == "standard-bottles-n_clutter3-cpu"
    t = study.TARGETS["bottles-clutter"]
    assert (t.domain, t.metrics, t.at_least, t.budget_h, t.cross) == ("bottles", ("placed",), (1.5,), 2.0, None)
    _arm(tmp_path / "arms" / "bottles-clutter" / "e", _bottles(3, expert_episodes=20))
    out = tmp_path / "out"
    assert la.main([str(tmp_path / "arms"), "--out", str(out), "--window", str(WINDOW)]) == 0
    (a,) = json.loads((out / "learning_arms.json").read_text())["arms"]
    assert a["change"] == {"expert_episodes": [0, 20]} and a["target"] == {"placed": 1.5} and a["cross"] is None
    # random episodes place ~0.84 per episode
    assert a["met"] is False and "placed below 1.5" in a["short"] and a["greedy"]["placed"]["mean"] < 1.5
    md = (out / "learning_arms.md").read_text()
    assert "## bottles-clutter" in md and "placed >= 1.5 within 120 min" in md and "cross-test" not in md
    capsys.readouterr()
    # a run trained without clutter in the clutter folder, and one in clutter among the runs without: refused
    for domain, cfg, words in (("bottles-clutter", _bottles(), "with n_clutter 0, not 3 (domain folder bottles-clutter)"),
                               ("bottles", _bottles(3), "with n_clutter 3, not 0 (domain folder bottles)")):
        _arm(tmp_path / domain / domain / "x", cfg)
        assert la.main([str(tmp_path / domain), "--out", str(out / domain), "--window", str(WINDOW)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and words in err, err
        assert not (out / domain).exists()


def test_the_clutter_cross_test_is_judged_per_realization(tmp_path, capsys):
    arms = tmp_path / "arms" / "bottles"
    v = _arm(arms / "short", _bottles(expert_episodes=20), (0, 1))
    other = _arm(arms / "reaches", _bottles(lr=1e-4), (0, 1))
    _arm(arms / "untested", _bottles(lr=2e-4))
    (arms / "short" / study.CROSS).write_text(json.dumps([
        _cross(v, 0, 1.4), _cross(v, 1, 1.0), _cross(v, 0, 1.9, tested="no clutter"), _cross(other, 0, 0.1)]))
    (arms / "reaches" / study.CROSS).write_text(json.dumps([_cross(other, 0, 1.3), _cross(other, 1, 1.24, episodes=None)]))
    out = tmp_path / "out"
    assert la.main([str(tmp_path / "arms"), "--out", str(out), "--window", str(WINDOW)]) == 0
    got = {a["arm"]: a for a in json.loads((out / "learning_arms.json").read_text())["arms"]}
    c = got["short"]["cross"]
    assert [(p["realization"], p["placed"], p["scenes"]) for p in c["per_realization"]] == [(0, 1.4, 500), (1, 1.0, 500)]
    assert c["placed"]["mean"] == pytest.approx(1.2) and c["met"] is False and c["target"] == 1.24
    assert got["reaches"]["cross"]["met"] is True and got["untested"]["cross"] is None
    assert got["short"]["met"] is False   # the greedy target, judged on its own
    md = (out / "learning_arms.md").read_text()
    assert "| cross-test: trained without clutter, placed in clutter (target 1.24) |" in md
    assert "| 1.20 ± 0.28 (500 scenes each): not met |" in md and "| 1.27 ± 0.04 (500 scenes each): met |" in md
    assert "| not run |" in md
    capsys.readouterr()


@pytest.mark.parametrize("recs, words", [
    ([_cross("V", 0, 1.0)], "holds no clutter cross-test of realization(s) 1 of V"),
    ([_cross("V", 0, 1.0), _cross("V", 1, 1.0, episodes=EPISODES // 2)], "tests weights after 200 episodes"),
    ([_cross("V", 0, 1.0), _cross("V", 2, 1.0)], "tests a realization the arm does not hold (it holds [0, 1])"),
    ([_cross("V", 0, 1.0), {**_cross("V", 1, 1.0), "realization": 0}], "records realization 0, not its folder's"),
    ([{k: v for k, v in _cross("V", 0, 1.0).items() if k != "folder"}], "names no folder"),
    ([_cross("V", 0, 1.0), _cross("V", 0, 1.1)], "repeats trained 'no clutter', tested 'clutter', realization 0 of")])
def test_cross_test_records_must_match_the_realizations(tmp_path, capsys, recs, words):
    folder = tmp_path / "arms" / "bottles" / "a"
    v = _arm(folder, _bottles(expert_episodes=20), (0, 1))
    (folder / study.CROSS).write_text(json.dumps([{**r, "folder": r["folder"].replace("/V/", f"/{v}/")} if "folder" in r
                                                  else r for r in recs]))
    out = tmp_path / "out"
    assert la.main([str(tmp_path / "arms"), "--out", str(out), "--window", str(WINDOW)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words.replace(" V", f" {v}") in err and "Traceback" not in err, err
    assert not out.exists()
