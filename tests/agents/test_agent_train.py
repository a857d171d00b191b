"""Training: targets, epsilon, records, seeds, bit-for-bit resume (also after a real kill), learning."""
import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch

from analysis.upright import train_realization
from hsa_full.agents.agent import Timers
from hsa_full.agents.config import preset
from hsa_full.agents.train import Trainer
from resume import assert_same_run, resumed

torch.set_num_threads(1)
TINY = preset("tiny")


def _same_tables(a: Path, b: Path) -> None:
    for name in ("episodes.parquet", "rounds.parquet"):
        fa, fb = pd.read_parquet(a / name), pd.read_parquet(b / name)
        fa, fb = (f.drop(columns="seconds") for f in (fa, fb))  # wall times differ, nothing else may
        pd.testing.assert_frame_equal(fa, fb, check_exact=True)


def test_same_seed_same_numbers_other_seed_other_numbers():
    a, b, c = Trainer(TINY, 5), Trainer(TINY, 5), Trainer(TINY, 6)
    for t in (a, b, c):
        t.run()
    assert_same_run(a, b)
    assert not np.array_equal(a.records["loss"], c.records["loss"])


def test_records_targets_and_epsilon_follow_the_original():
    tr = Trainer(TINY, 1)
    tr.run(max_rounds=1)
    rec, ag = tr.records, tr.agent
    n = tr.episode
    L, tmax = tr.levels.L, tr.tmax
    # every level and stage adds one experience: lists total n * tmax * L before pruning
    assert rec["database_size"][n - 1] == n * tmax * L
    assert rec["database_size"][:n].tolist() == list(range(tmax * L, n * tmax * L + 1, tmax * L))
    # pruned to max_experiences at the round
    assert all(len(r) <= TINY.max_experiences for lv in ag.replay for r in lv)
    # epsilon = max(eps_min, 1 - |own list| / max), per network
    sizes = np.array([[len(r) for r in lv] for lv in ag.replay])
    np.testing.assert_allclose(ag.epsilons(), np.maximum(TINY.eps_min, 1 - sizes / TINY.max_experiences))
    assert rec["step_epsilon"][0].tolist() == [1.0] * tmax  # empty lists: always explore
    # eps_decay: the floor is reached at its own list length per e.e. status (0 keeps max_experiences)
    ag.cfg = dataclasses.replace(TINY, eps_decay=(7, 0))
    want = np.maximum(TINY.eps_min, 1 - sizes / np.array([7, TINY.max_experiences]))
    np.testing.assert_allclose(ag.epsilons(), want)
    assert ((sizes[:, 0] > 0) & (sizes[:, 0] < TINY.max_experiences)).any()   # the two rules differ there
    # eps_successes: the floor is reached at that many positive targets in the network's own list
    for lv, row in enumerate(ag.replay):           # level lv's grasp list: lv + 1 successes, nothing else
        r = row[0]
        r.set_targets(r.slots(np.arange(len(r))), np.where(np.arange(len(r)) <= lv, 1.0, 0.0))
    assert [lv[0].n_positive() for lv in ag.replay] == list(range(1, L + 1)) and (sizes[:, 0] > L).all()
    ag.cfg = dataclasses.replace(TINY, eps_successes=(3, 0), eps_decay=(7, 0))
    want[:, 0] = np.maximum(TINY.eps_min, 1 - np.arange(1, L + 1) / 3)
    np.testing.assert_allclose(ag.epsilons(), want)
    ag.cfg = TINY
    # MC target with gamma = 0: each stage's reward; returns sum them; targets are rewards in {-1, 0, 1}
    targets = np.concatenate([r.state()["targets"] for lv in ag.replay for r in lv])
    assert set(np.unique(targets)) <= {-1.0, 0.0, 1.0}
    assert rec["episode_return"].min() >= -2 and rec["episode_return"].max() <= 4


def test_each_level_of_a_stage_regresses_that_stages_reward():
    cfg = preset("tiny", n_episodes=4, greedy_from=4, train_every=4, max_experiences=10_000)
    tr = Trainer(cfg, 2)
    tr.play()  # one batch of 4 episodes, no round yet: lists hold everything in order
    ag = tr.agent
    g = [[ag.replay[lv][h].state()["targets"] for h in (0, 1)] for lv in range(tr.levels.L)]
    for h in (0, 1):  # the same stage rows reach every level's list in the same order
        assert all(np.array_equal(g[0][h], g[lv][h]) for lv in range(tr.levels.L))
    total = sum(g[0][h].sum() for h in (0, 1))
    assert total == pytest.approx(tr.records["episode_return"][:4].sum())


def test_stage_rewards_and_roles_add_up_to_the_episode():
    tr = Trainer(TINY, 7)
    tr.run()
    rec, n = tr.records, tr.episode
    r, hold = rec["step_reward"][:n], rec["step_holding"][:n]
    np.testing.assert_array_equal(r.sum(axis=1), rec["episode_return"][:n])
    assert set(np.unique(r)) <= {-1.0, 0.0, 1.0} and set(np.unique(hold)) <= {0, 1}
    assert (hold[:, 0] == 0).all()                        # every episode starts with an empty hand
    assert not (hold[:, :-1] & hold[:, 1:]).any()          # a place always empties the hand
    # the hand holds a peg after a grasp exactly when that grasp took one (reward 1 or -1; a miss earns 0)
    took = (hold[:, :-1] == 0) & (r[:, :-1] != 0)
    np.testing.assert_array_equal(took, hold[:, 1:] == 1)
    assert (r[hold == 1] >= 0).all()                       # placing never costs


def test_a_checkpoint_without_the_stage_records_resumes_with_them_marked_unknown():
    part = Trainer(TINY, 3)
    part.run(max_rounds=2)
    state = {k: v for k, v in part.state().items() if k not in ("records/step_reward", "records/step_holding")}
    cont = Trainer(TINY, 3)
    cont.load(state)
    cont.run()
    full = Trainer(TINY, 3)
    full.run()
    e = part.episode
    assert np.isnan(cont.records["step_reward"][:e]).all() and (cont.records["step_holding"][:e] == -1).all()
    np.testing.assert_array_equal(cont.records["step_reward"][e:], full.records["step_reward"][e:])
    np.testing.assert_array_equal(cont.records["episode_return"], full.records["episode_return"])


def test_greedy_episodes_have_zero_epsilon():
    tr = Trainer(TINY, 0)
    tr.run()
    eps = tr.records["step_epsilon"]
    assert np.all(eps[TINY.greedy_from:] == 0) and np.all(eps[: TINY.greedy_from] > 0)


def test_resume_from_a_checkpoint_is_bit_for_bit():
    assert_same_run(*resumed(lambda: Trainer(TINY, 3), rounds=2))


def test_lookahead_resume_is_bit_for_bit():
    cfg = preset("tiny", variant="lookahead", n_episodes=16, greedy_from=12)
    assert_same_run(*resumed(lambda: Trainer(cfg, 4), rounds=1))


@pytest.mark.slow
def test_realization_folder_resume_and_refusals(tmp_path):
    a = train_realization(TINY, [7, 0], tmp_path / "a")
    first, then = [], []
    s = train_realization(TINY, [7, 0], tmp_path / "b", max_rounds=2, progress=first.append)
    assert not s["complete"] and (tmp_path / "b" / "checkpoint.npz").exists()
    b = train_realization(TINY, [7, 0], tmp_path / "b", progress=then.append)
    assert b["complete"] and not (tmp_path / "b" / "checkpoint.npz").exists()
    # progress starts at the episodes a checkpoint restored, so a resumed run's bar ends at the total
    assert first[0] == 0 and then[0] == sum(first) == s["episodes_done"] > 0
    assert sum(then) == TINY.n_episodes
    _same_tables(tmp_path / "a", tmp_path / "b")
    wa, wb = (np.load(tmp_path / x / "weights.npz") for x in "ab")
    assert all(np.array_equal(wa[k], wb[k]) for k in wa.files)
    assert a["final_return_mean"] == b["final_return_mean"]
    # a complete folder returns its summary without work; another config or seed is refused untouched
    before = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "b").iterdir()}
    assert train_realization(TINY, [7, 0], tmp_path / "b") == b
    for cfg, seed, needle in ((preset("tiny", lr=1e-3), [7, 0], "different config"),
                              (TINY, [8, 0], "different seed")):
        with pytest.raises(ValueError, match=needle):
            train_realization(cfg, seed, tmp_path / "b")
    assert {p.name: p.stat().st_mtime_ns for p in (tmp_path / "b").iterdir()} == before


_KILLED_RUN = """
import sys
from analysis.upright import train_realization
from hsa_full.agents.config import preset
train_realization(preset("tiny", n_episodes=400, greedy_from=320, checkpoint_every=2), [9, 1], sys.argv[1], threads=1)
"""


@pytest.mark.slow
def test_killed_run_continues_to_the_same_numbers(tmp_path):
    """A process killed with SIGKILL mid-run continues from its last checkpoint to identical numbers."""
    cfg = preset("tiny", n_episodes=400, greedy_from=320, checkpoint_every=2)
    d = tmp_path / "killed"
    env = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}
    p = subprocess.Popen([sys.executable, "-c", _KILLED_RUN, str(d)], env=env)
    try:
        t0 = time.time()
        while time.time() - t0 < 120:
            s = d / "summary.json"
            if s.exists() and json.loads(s.read_text())["rounds_done"] >= 4:
                break
            time.sleep(0.05)
        else:
            pytest.fail("the run wrote no checkpoint in 120 s")
    finally:
        p.send_signal(signal.SIGKILL)
        p.wait()
    killed_at = json.loads((d / "summary.json").read_text())
    assert not killed_at["complete"] and killed_at["episodes_done"] < cfg.n_episodes
    torch.set_num_threads(1)
    resumed = train_realization(cfg, [9, 1], d, threads=1)
    clean = train_realization(cfg, [9, 1], tmp_path / "clean", threads=1)
    assert resumed["complete"] and resumed["final_return_mean"] == clean["final_return_mean"]
    _same_tables(d, tmp_path / "clean")
    wa, wb = np.load(d / "weights.npz"), np.load(tmp_path / "clean" / "weights.npz")
    assert all(np.array_equal(wa[k], wb[k]) for k in wa.files)


def test_timers_accumulate():
    t = Timers()
    t0 = time.perf_counter()
    t.add("x", t0 - 1.0)
    assert t["x"] >= 1.0


@pytest.mark.slow
def test_learning_beats_the_random_policy_on_a_fixed_seed():
    """A short run (small images, quarter-width networks, lr 1e-3, a crowded scene so that random
    grasps succeed now and then) must end far above the random policy of the same world and seed."""
    world = ("workspace_xy=0.18", "n_pegs=4", "n_disks=1")
    cfg = preset("tiny", n_episodes=1200, greedy_from=1000, train_every=100, n_scenes=50, max_experiences=1500,
                 steps_per_round=20, batch_size=32, image_px=32, lr=1e-3, world_settings=world)
    trained = Trainer(cfg, 0)
    trained.run()
    greedy = trained.records["episode_return"][cfg.greedy_from:].mean()
    rnd = Trainer(preset("tiny", n_episodes=200, greedy_from=200, train_every=200, n_scenes=50, eps_min=1.0,
                         image_px=32, world_settings=world), 0)
    for _ in range(4):
        rnd.play()
    random_return = rnd.records["episode_return"][:200].mean()
    assert rnd.records["step_epsilon"][:200].min() == 1.0
    print(f"greedy {greedy:.3f}, random {random_return:.3f}")
    assert greedy >= 3 * random_return and greedy >= random_return + 0.15, (greedy, random_return)


def test_evaluate_plays_greedy_scenes_from_checkpoint_or_final_weights(tmp_path):
    from analysis.upright import evaluate
    train_realization(TINY, [7, 0], tmp_path / "mid", max_rounds=2)
    mid = evaluate(tmp_path / "mid", scenes=6, seed=3)
    assert mid["weights"] == "checkpoint.npz" and mid["trained_episodes"] == 2 * TINY.train_every
    assert mid["scenes"] == 8  # rounded up to whole batches of n_scenes = 4
    before = {p.name: p.stat().st_mtime_ns for p in (tmp_path / "mid").iterdir()}
    assert evaluate(tmp_path / "mid", scenes=6, seed=3) == mid  # same scenes, same greedy actions
    assert {p.name: p.stat().st_mtime_ns for p in (tmp_path / "mid").iterdir()} == before  # writes nothing
    train_realization(TINY, [7, 0], tmp_path / "end")
    end = evaluate(tmp_path / "end", scenes=8, seed=3)
    assert end["weights"] == "weights.npz" and end["trained_episodes"] == TINY.n_episodes
    # load_weights puts exactly the saved arrays into the networks
    tr = Trainer(TINY, [7, 0])
    with np.load(tmp_path / "end" / "weights.npz") as z:
        tr.agent.load_weights(z)
        assert all(np.array_equal(z[k], v) for k, v in tr.agent.state().items() if k.startswith("net/"))
    with pytest.raises(FileNotFoundError, match="no task.json"):
        evaluate(tmp_path)


def test_records_made_before_a_field_was_added_still_resume(tmp_path):
    """The kept L = 1 records predate min_experiences and eps_decay; a run adding realizations to their folder
    must accept them (the runner compares protocols in today's form) and still refuse a real difference."""
    import shutil

    from analysis.runner import plan
    from analysis.upright import tasks
    src = Path(__file__).resolve().parents[2] / "paper_figs" / "data" / "upright" / "standard-L1-cpu" / "r0000"
    old = json.loads((src / "config.json").read_text())["config"]["train"]
    assert "eps_decay" not in old and "min_experiences" not in old
    from analysis.results import prepare_results_dir
    out = prepare_results_dir(tmp_path / "runs")
    shutil.copytree(src, out / "standard-L1-cpu" / "r0000")
    cfg = preset("cpu", levels="L1", steps_per_round=10)
    todo = plan(tasks(cfg, "cpu", range(2)), out, resume=True)
    assert [t.realization for t in todo] == [1]
    with pytest.raises(ValueError, match="eps_decay"):
        plan(tasks(dataclasses.replace(cfg, eps_decay=(0, 5)), "cpu", range(2)), out, resume=True)


@pytest.mark.slow
def test_networks_fitted_on_threads_give_the_same_numbers(tmp_path):
    """``--threads N`` fits N networks at once: it changes the speed, never the weights or the records."""
    one = train_realization(TINY, [4, 2], tmp_path / "one", threads=1)
    three = train_realization(TINY, [4, 2], tmp_path / "three", threads=3)
    assert (one["fit_threads"], three["fit_threads"]) == (1, 3) and three["torch_threads"] == 1
    _same_tables(tmp_path / "one", tmp_path / "three")
    wa, wb = np.load(tmp_path / "one" / "weights.npz"), np.load(tmp_path / "three" / "weights.npz")
    assert wa.files == wb.files and all(np.array_equal(wa[k], wb[k]) for k in wa.files)
    assert np.count_nonzero(pd.read_parquet(tmp_path / "one" / "rounds.parquet").filter(like="batches_").to_numpy()) > 2


@pytest.mark.slow
def test_a_run_resumes_on_another_thread_count_with_the_same_numbers(tmp_path):
    """A run started on one thread resumes on two (a machine with more cores) and ends where a run on one does;
    torch's own threading (0) gives other numbers, so it is refused."""
    cfg = dataclasses.replace(TINY, checkpoint_every=1)
    from analysis.upright import check_folder
    d = tmp_path / "moved" / "r0000"
    train_realization(cfg, [4, 2], d, threads=1, max_rounds=1)
    with pytest.raises(ValueError, match=r"different threads \(1, not 0\)"):
        train_realization(cfg, [4, 2], d, threads=0)
    # the runner's check before anything is written (hsa train ... --resume --threads 2) agrees
    check_folder({"train": cfg.to_dict(), "threads": 2}, [4, 2], d)
    with pytest.raises(ValueError, match=r"different threads \(1, not 0\)"):
        check_folder({"train": cfg.to_dict(), "threads": 0}, [4, 2], d)
    resumed = train_realization(cfg, [4, 2], d, threads=2)
    clean = train_realization(cfg, [4, 2], tmp_path / "clean", threads=1)
    assert resumed["complete"] and resumed["fit_threads"] == 2
    _same_tables(d, tmp_path / "clean")
    wa, wb = np.load(d / "weights.npz"), np.load(tmp_path / "clean" / "weights.npz")
    assert all(np.array_equal(wa[k], wb[k]) for k in wa.files)


def test_realizations_on_other_thread_counts_pool_as_one_protocol(tmp_path):
    """The thread count is a speed setting: a folder may hold realizations run on 1 and on 2 threads, and the
    readers pool them; torch's own threading (0) and every other field still keep a folder to one protocol."""
    from analysis.curves import load_episodes
    from analysis.runner import run_tasks
    from analysis.upright import tasks
    cfg = dataclasses.replace(TINY, n_episodes=8, greedy_from=4, train_every=8)
    run_tasks(tasks(cfg, "tiny", [0], threads=1), tmp_path, progress=False)
    run_tasks(tasks(cfg, "tiny", [1], threads=2), tmp_path, progress=False)
    v = tmp_path / "standard-L123-tiny"
    assert [json.loads((v / r / "config.json").read_text())["config"]["threads"] for r in ("r0000", "r0001")] == [1, 2]
    assert load_episodes(tmp_path, v.name, "return").shape == (8, 2)
    with pytest.raises(ValueError, match=r"different train.lr \(0.0001, not 0.0003\)"):
        run_tasks(tasks(dataclasses.replace(cfg, lr=3e-4), "tiny", [2], threads=2), tmp_path, progress=False)
    with pytest.raises(ValueError, match=r"different threads \(1, not 0\)"):
        run_tasks(tasks(cfg, "tiny", [2], threads=0), tmp_path, progress=False)
