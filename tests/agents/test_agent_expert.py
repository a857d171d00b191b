"""``expert_episodes``: the scripted expert's episodes fill the lists before learning (DQfD-style), exactly as the
agent's own experiences would be stored, from the realization's seed; such runs are a variant of their own."""
import json

import numpy as np
import pytest
import torch

from hsa_full.agents.config import preset
from hsa_full.agents.train import Trainer
from clitools import run_main as run

torch.set_num_threads(1)


def expert_lists(cfg, seed: int) -> tuple[list, np.ndarray]:
    """What the lists must hold after ``cfg.expert_episodes`` upright expert episodes, played here independently:
    per level and e.e. status the (images, actions, targets) in order, and the episodes' returns."""
    from hsa_full.upright.expert import expert_actions
    rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(5)[4])
    lists = [[([], [], []) for _ in (0, 1)] for _ in range(cfg.hsa_levels().n_levels)]
    returns, left = [], cfg.expert_episodes
    while left:
        w = cfg.make_world(min(cfg.n_scenes, left))
        left -= w.n_scenes
        w.reset(rng)
        ret = np.zeros(w.n_scenes)
        for _ in range(w.world.tmax):
            hold, seen = w.holding.astype(np.int64), []
            for lv in range(len(lists)):
                a = expert_actions(w)
                seen.append((w.images.copy(), a))
                w.advance(a)
                w.observe()
            for lv, (img, a) in enumerate(seen):
                for h in (0, 1):
                    rows = np.flatnonzero(hold == h)
                    lists[lv][h][0].append(img[rows, :h + 1])
                    lists[lv][h][1].append(a[rows])
                    lists[lv][h][2].append(w.rewards[rows])
            ret += w.rewards
        returns.append(ret)
    return [[tuple(np.concatenate(x) for x in lh) for lh in lv] for lv in lists], np.concatenate(returns)


def test_expert_episodes_fill_every_list_as_the_agent_would_store_them():
    cfg = preset("tiny", expert_episodes=6)   # 4 scenes at a time: a batch of 4 and one of 2
    tr = Trainer(cfg, seed=3)
    tr.run(max_rounds=0)                      # seeds the lists, plays nothing
    assert tr.episode == 0 and tr.round == 0
    want, returns = expert_lists(cfg, 3)
    np.testing.assert_array_equal(tr.expert_returns, returns)
    assert returns.sum() > 0                  # the expert places pegs: the lists hold successes
    for lv, level in enumerate(tr.agent.replay):
        assert sum(len(r) for r in level) == cfg.expert_episodes * tr.tmax
        for h, r in enumerate(level):
            st = r.state()
            np.testing.assert_array_equal(st["images"], want[lv][h][0].astype(np.float16))
            np.testing.assert_array_equal(st["actions"], want[lv][h][1])
            np.testing.assert_array_equal(st["targets"], want[lv][h][2])
        assert sum(r.state()["targets"].sum() for r in level) == pytest.approx(returns.sum())


def test_expert_seeded_runs_are_reproducible_from_their_seed():
    def replay(seed):
        tr = Trainer(preset("tiny", expert_episodes=4, n_episodes=8, greedy_from=8), seed=seed)
        tr.run()
        return {k: v for k, v in tr.agent.state().items() if k.startswith(("replay/", "net/"))}
    a, b, c = replay(0), replay(0), replay(1)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    assert not all(np.array_equal(a[k], c[k]) for k in a if a[k].shape == c[k].shape)


def test_bottles_lists_are_seeded_too():
    cfg = preset("tiny", domain="bottles", expert_episodes=4)
    tr = Trainer(cfg, seed=0)
    tr.seed_with_expert()
    assert tr.expert_returns.shape == (4,) and tr.expert_returns.sum() > 0
    for level in tr.agent.replay:
        assert sum(len(r) for r in level) == 4 * tr.tmax
        assert sum(float(r.state()["targets"].sum()) for r in level) == pytest.approx(float(tr.expert_returns.sum()))


@pytest.mark.slow
def test_sixdof_lists_are_seeded_too():
    tr = Trainer(preset("tiny", domain="sixdof", expert_episodes=4), seed=0)
    tr.seed_with_expert()
    for level in tr.agent.replay:
        assert sum(len(r) for r in level) == 4 * tr.tmax
        assert sum(float(r.state()["targets"].sum()) for r in level) == pytest.approx(float(tr.expert_returns.sum()))


TINY = ["--preset", "tiny", "--set", "n_episodes=8", "--set", "greedy_from=8", "--device", "cpu", "--json"]


def test_negative_expert_episodes_exit_2_with_one_line_and_write_nothing(capsys, tmp_path):
    out = tmp_path / "runs"
    code, stdout, err = run(["train", "upright", "--out", str(out), "--set", "expert_episodes=-1"] + TINY, capsys)
    assert code == 2 and "expert_episodes must be an integer >= 0" in err and err.count("\n") == 1 and stdout == ""
    assert not out.exists()


def test_a_domain_without_an_expert_is_refused(monkeypatch, capsys, tmp_path):
    from hsa_full.agents import config
    monkeypatch.setattr(config, "EXPERT_DOMAINS", ("upright",))
    out = tmp_path / "runs"
    code, _, err = run(["train", "bottles", "--out", str(out), "--set", "expert_episodes=2"] + TINY, capsys)
    assert code == 2 and "the bottles domain has none" in err and err.count("\n") == 1 and not out.exists()


def test_expert_seeded_runs_get_their_own_folder_and_record_the_field(capsys, tmp_path):
    out = tmp_path / "runs"
    assert run(["train", "upright", "--out", str(out), "--set", "expert_episodes=4"] + TINY, capsys)[0] == 0
    assert run(["train", "upright", "--out", str(out)] + TINY, capsys)[0] == 0
    seeded = json.loads((out / "standard-L123-expert4-tiny" / "r0000" / "config.json").read_text())
    plain = json.loads((out / "standard-L123-tiny" / "r0000" / "config.json").read_text())
    assert seeded["config"]["train"]["expert_episodes"] == 4
    assert "expert_episodes" not in plain["config"]["train"]   # the paper's protocol records as before the field


def test_lookahead_lists_hold_the_experts_chosen_crops():
    """The critic variants store the chosen candidate's image (action -1); the expert's choices go the same way."""
    tr = Trainer(preset("tiny", variant="lookahead", levels="lookahead", expert_episodes=4), seed=0)
    tr.seed_with_expert()
    assert tr.expert_returns.sum() > 0
    for level in tr.agent.replay:
        st = [r.state() for r in level]
        assert sum(len(s["actions"]) for s in st) == 4 * tr.tmax and all((s["actions"] == -1).all() for s in st)
        assert sum(float(s["targets"].sum()) for s in st) == pytest.approx(float(tr.expert_returns.sum()))
        assert all(s["images"][:, 0].std(axis=(1, 2)).min() > 0 for s in st if len(s["actions"]))   # crops, not blanks
