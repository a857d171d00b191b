"""``expert_margin``: DQfD's large-margin loss on the scripted expert's experiences that earned credit."""
import json

import numpy as np
import pytest
import torch

from hsa_full.agents.config import preset
from hsa_full.agents.train import Trainer
from clitools import run_main as run
from resume import assert_same_run, resumed

torch.set_num_threads(1)


def test_expert_experiences_are_flagged_and_the_agents_own_are_not():
    tr = Trainer(preset("tiny", expert_episodes=4, n_episodes=4, greedy_from=4), seed=0)
    tr.seed_with_expert()
    seeded = [[len(r) for r in lv] for lv in tr.agent.replay]
    assert all(r.state()["expert"].all() for lv in tr.agent.replay for r in lv)
    tr.play()                                        # the agent's own episodes join the lists unflagged
    for lv, n in zip(tr.agent.replay, seeded):
        for r, k in zip(lv, n):
            flags = r.state()["expert"]
            assert flags[:k].all() and not flags[k:].any()
    assert sum(len(r) for lv in tr.agent.replay for r in lv) > sum(map(sum, seeded))


def test_the_margin_term_is_dqfds_formula():
    """Against a direct computation: max over actions of Q + m (zero margin at the expert's), minus Q(a_E), summed
    over the flagged rows and divided by the minibatch size."""
    ag = Trainer(preset("tiny", expert_episodes=2, expert_margin=0.5), seed=0).agent
    g = torch.Generator().manual_seed(1)
    y = torch.randn(5, 4, 2, 2, generator=g)         # a Q-map batch: 16 actions each
    a = np.array([3, 0, 15, 7, 7])
    flags = np.array([True, False, True, True, False])
    q = y.reshape(5, -1).numpy()
    want = 0.0
    for i in np.flatnonzero(flags):
        lifted = q[i] + 0.5
        lifted[a[i]] = q[i, a[i]]
        want += lifted.max() - q[i, a[i]]
    got = ag._margin_loss(y, a, flags, 0.5)
    assert float(got) == pytest.approx(want / 5, rel=1e-6) and want > 0
    assert float(ag._margin_loss(y, a, np.zeros(5, bool), 0.5)) == 0.0
    clear = y.clone().reshape(5, -1)
    clear[np.arange(5), a] = clear.max() + 1.0       # every expert action above the rest by more than the margin
    assert float(ag._margin_loss(clear, a, flags, 0.5)) == 0.0


def test_a_round_with_the_margin_raises_the_experts_cells_above_the_rest():
    """Trained on the expert's lists alone, the margin widens the lead of the expert's action over the best other
    action on the expert's own successful experiences; the plain loss does not push the others down."""
    def lead(margin):
        kw = {"expert_margin": margin} if margin else {}
        tr = Trainer(preset("tiny", expert_episodes=8, lr=3e-3, **kw), seed=0)
        tr.seed_with_expert()
        for _ in range(20):
            tr.agent.train_round(np.random.default_rng(0), tr.timers)
        r, net = tr.agent.replay[0][0], tr.agent.nets[0][0]
        st = r.state()
        keep = st["targets"] > 0
        with torch.no_grad():
            q = net(torch.from_numpy(st["images"][keep].astype(np.float32))).reshape(int(keep.sum()), -1).numpy()
        a = st["actions"][keep]
        qa = q[np.arange(a.size), a]
        q[np.arange(a.size), a] = -np.inf
        return float(np.mean(qa - q.max(axis=1)))
    plain, margin = lead(0.0), lead(0.8)   # measured: -0.17 and +0.07
    assert margin > 0 > plain


def test_margin_runs_resume_bit_for_bit_and_get_a_folder_of_their_own(capsys, tmp_path):
    cfg = preset("tiny", expert_episodes=4, expert_margin=0.8)
    full, cont = resumed(lambda: Trainer(cfg, 2), rounds=1)
    assert_same_run(full, cont)
    a = full.agent.state()
    plain = Trainer(preset("tiny", expert_episodes=4), 2)
    plain.run()
    assert not all(np.array_equal(a[k], v) for k, v in plain.agent.state().items() if k.startswith("net/"))

    out = tmp_path / "runs"
    tiny = ["--preset", "tiny", "--set", "n_episodes=8", "--set", "greedy_from=8", "--device", "cpu", "--json"]
    code, _, _ = run(["train", "upright", "--out", str(out), "--set", "expert_episodes=4", "--set", "expert_margin=0.8"]
                     + tiny, capsys)
    assert code == 0
    rec = json.loads((out / "standard-L123-expert4-margin08-tiny" / "r0000" / "config.json").read_text())
    assert rec["config"]["train"]["expert_margin"] == 0.8
    assert "expert_margin" not in preset("tiny", expert_episodes=4).to_dict()


@pytest.mark.parametrize("changes, needle", [
    ({"expert_margin": 0.8}, "expert_margin needs expert_episodes > 0"),
    ({"expert_margin": -0.1, "expert_episodes": 2}, "expert_margin must be a number >= 0"),
    ({"expert_margin": 0.8, "expert_episodes": 2, "variant": "lookahead", "levels": "lookahead"},
     "the lookahead variant's critic scores one image"),
])
def test_config_refuses_a_margin_it_cannot_serve(changes, needle):
    with pytest.raises(ValueError, match=needle):
        preset("tiny", **changes)


def test_a_margin_without_expert_data_exits_2_with_one_line(capsys, tmp_path):
    out = tmp_path / "runs"
    code, stdout, err = run(["train", "upright", "--out", str(out), "--set", "expert_margin=0.8", "--preset", "tiny",
                             "--device", "cpu"], capsys)
    assert code == 2 and "expert_margin needs expert_episodes" in err and err.count("\n") == 1 and stdout == ""
    assert not out.exists()
