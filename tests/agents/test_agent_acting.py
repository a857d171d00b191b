"""Acting: greedy = first maximum of the Q map, lookahead = argmax of the critic over candidate images,
deictic at any grid, top-n sampling by the paper's p_l."""
import numpy as np
import pytest
import torch

from hsa_full.agents import agent as agent_mod
from hsa_full.agents.agent import GRASP, PLACE, Timers
from hsa_full.agents.config import preset
from hsa_full.agents.train import Trainer
from hsa_full.upright.world import Batch

torch.set_num_threads(1)


def _trainer(**kw) -> Trainer:
    tr = Trainer(preset("tiny", **kw), 11)
    tr.world.reset(np.random.default_rng(0))
    return tr


@pytest.mark.slow
def test_standard_greedy_is_the_first_maximum_of_each_scenes_q_map():
    tr = _trainer()
    w, ag = tr.world, tr.agent
    B = w.n_scenes
    acts, obs = ag.decide(w, np.zeros(B, bool), np.zeros(B, np.int64), Timers())
    q = ag.q_values(0, GRASP, w.images[:, :1])
    assert acts.tolist() == q.argmax(axis=1).tolist() and obs is w.images
    # explorers take the random action they were given
    acts, _ = ag.decide(w, np.ones(B, bool), np.arange(B), Timers())
    assert acts.tolist() == list(range(B))


def test_place_networks_see_the_hand_contents_image():
    tr = _trainer()
    w, ag = tr.world, tr.agent
    w.held[:] = 0  # pretend each scene holds peg 0 and has a hand image
    w.images[:, 1] = np.linspace(0, 1, 64, dtype=np.float32)[None, :, None]
    acts, _ = ag.decide(w, np.zeros(w.n_scenes, bool), np.zeros(w.n_scenes, np.int64), Timers())
    q = ag.q_values(0, PLACE, w.images[:, :2])
    assert acts.tolist() == q.argmax(axis=1).tolist()
    w.images[:, 1] = 0
    assert not np.allclose(ag.q_values(0, PLACE, w.images[:, :2]), q)


def test_lookahead_scores_every_candidate_image_and_keeps_the_chosen_one():
    tr = _trainer(variant="lookahead")
    w, ag = tr.world, tr.agent
    B, n = w.n_scenes, tr.levels.n_cells(0)
    acts, obs = ag.decide(w, np.zeros(B, bool), np.zeros(B, np.int64), Timers())
    imgs = w.render_candidates()  # the world's own candidate images (B, n, P, P)
    vals = ag.q_values(0, GRASP, imgs.reshape(B * n, 1, *imgs.shape[2:])).reshape(B, n)
    assert acts.tolist() == vals.argmax(axis=1).tolist()
    assert np.array_equal(obs[:, 0], imgs[np.arange(B), acts])
    # an explorer's observation is the image at its random candidate
    r = np.full(B, 5)
    acts, obs = ag.decide(w, np.ones(B, bool), r, Timers())
    assert acts.tolist() == [5] * B and np.array_equal(obs[:, 0], imgs[:, 5])


def test_chunked_candidate_scoring_gives_the_same_choice(monkeypatch):
    tr = _trainer(variant="deictic", grid=(8,))
    w, ag = tr.world, tr.agent
    B = w.n_scenes
    a_big, o_big = ag.decide(w, np.zeros(B, bool), np.zeros(B, np.int64), Timers())
    monkeypatch.setattr(agent_mod, "CHUNK", 100)  # 512 candidates in chunks of 100, images not kept
    monkeypatch.setattr(agent_mod, "KEEP", 0)
    a_small, o_small = ag.decide(w, np.zeros(B, bool), np.zeros(B, np.int64), Timers())
    assert a_big.tolist() == a_small.tolist()
    np.testing.assert_array_equal(o_big, o_small)


def test_deictic_grid_is_one_level_of_n_cubed_candidates():
    tr = _trainer(variant="deictic", grid=(6,))
    assert tr.levels.L == 1 and tr.levels.n_cells(0) == 216
    tr.run(max_rounds=1)
    assert tr.records["episode_return"][:8].shape == (8,)


def test_top_n_beam_of_one_is_greedy_and_scores_are_products():
    tr = _trainer()
    w, ag = tr.world, tr.agent
    greedy = []
    probe = Batch(1, tr.levels, tr.cfg.world_config())
    probe.objs[0] = w.objs[0]
    probe.held[:] = -1
    probe.t[:] = 0
    probe.observe()
    for lv in range(tr.levels.L):
        q = ag.q_values(lv, GRASP, probe.images[:, :1])[0]
        greedy.append(int(q.argmax()))
        probe.advance(np.array([greedy[-1]]))
        probe.observe()
    assert list(ag.top_n(w, 0, 1)[0][2]) == greedy  # a beam of one is the greedy descent
    top = ag.top_n(w, 0, 5)
    assert len(top) == 5
    ps = [p for _, p, _ in top]
    assert ps == sorted(ps, reverse=True) and all(0 <= p <= 1 for p in ps)
    assert len({tuple(np.round(pos, 9)) for pos, _, _ in top}) == 5
    np.testing.assert_allclose(top[1][0], tr.levels.leaf_position(top[1][2]))
    # p_L is the product of the clipped, rescaled Q-values along the path (grasp: Q in [-1, 1])
    f, p = np.array(tr.levels.centre), 1.0
    for lv, a in enumerate(top[1][2]):
        img = w.render(np.array([0]), f[None], tr.levels.levels[lv].z)
        q = ag.q_values(lv, GRASP, img[:, None])[0, a]
        p *= np.clip((q + 1) / 2, 0, 1)
        f = f + tr.levels.offsets(lv)[a]
    assert top[1][1] == pytest.approx(p, rel=1e-5)
    with pytest.raises(ValueError, match="n must be >= 1"):
        ag.top_n(w, 0, 0)


def test_top_n_for_lookahead_agents():
    tr = _trainer(variant="lookahead")
    top = tr.agent.top_n(tr.world, 1, 3)
    assert len(top) == 3 and top[0][1] >= top[1][1] >= top[2][1]
