"""CNN HSA agents on bottles on coasters: networks, inputs, random actions per e.e. status, bit-for-bit resume,
the command line's bad inputs, the clutter cross-test evaluation."""
import json

import numpy as np
import pytest
import torch

from analysis.upright import evaluate, train_realization
from hsa_full.agents.config import BOTTLES_CPU_CHANGES, BOTTLES_PAPER, TrainConfig, preset
from hsa_full.agents.nets import bottles_network, macs, parameter_count
from hsa_full.agents.train import Trainer
from clitools import run_main as run
from resume import assert_same_run, resumed

torch.set_num_threads(1)
TINY = preset("tiny", domain="bottles")


def test_networks_follow_the_papers_table():
    pos, grasp, place = bottles_network(2, 216, 6), bottles_network(2, 60), bottles_network(2, 3)
    assert (parameter_count(pos), parameter_count(grasp), parameter_count(place)) == (112_326, 249_084, 117_699)
    assert pos(torch.zeros(2, 2, 48, 48)).shape == (2, 6, 6, 6)
    assert grasp(torch.zeros(2, 2, 48, 48)).shape == (2, 60)
    # 4 samples per axis (bottles404) have no 4 x 4 conv map after three halvings of 48: a dense head
    assert bottles_network(2, 64, 4)(torch.zeros(1, 2, 48, 48)).shape == (1, 64)
    assert 15e6 < macs(pos, 2, 48) < 16e6                 # ~15.5 M multiply-accumulates per image


def _hand_rows_seen(net: torch.nn.Module, cell: int) -> tuple[int, int]:
    """First and last rows of the second (hand-contents) channel that output cell (cell, cell) depends on."""
    x = torch.randn(1, 2, 48, 48, requires_grad=True)
    net(x)[0, cell, cell].sum().backward()
    rows = torch.nonzero(x.grad[0, 1].abs().sum(dim=1)).flatten()
    return int(rows.min()), int(rows.max())


def test_head_kernel_sets_how_much_of_the_hand_image_a_cell_sees():
    torch.manual_seed(0)
    paper = bottles_network(2, 216, 6)
    # the paper's 2x2 head: 30 rows around the cell, so the edge cells see opposite halves of the hand image
    assert [_hand_rows_seen(paper, c) for c in (0, 2, 5)] == [(0, 24), (11, 40), (35, 47)]
    wide = bottles_network(2, 216, 6, head_kernel=11)
    assert all(_hand_rows_seen(wide, c) == (0, 47) for c in (0, 2, 5))
    assert parameter_count(wide) - parameter_count(paper) == (11 * 11 - 2 * 2) * 64 * 6
    cfg = preset("tiny", domain="bottles", head_kernel=(2, 11))
    ag = Trainer(cfg, 0).agent
    heads = [[net[-2].kernel_size for net in lv] for lv in ag.nets[:3]]
    assert heads == [[(2, 2), (11, 11)]] * 3
    assert ag.nets[3][1][-1].in_features == ag.nets[3][0][-1].in_features   # the orientation level stays dense


def test_presets_and_their_changes():
    paper = preset("paper", domain="bottles")
    assert (paper.n_episodes, paper.train_every, paper.max_experiences, paper.weight_decay, paper.eps_min,
            paper.min_experiences, paper.image_px) == (200_000, 1_000, 50_000, 0.0, 0.03, 2_000, 48)
    cpu = preset("cpu", domain="bottles")
    differ = {k for k, v in cpu.to_dict().items() if v != paper.to_dict()[k]}
    assert differ == set(BOTTLES_CPU_CHANGES)
    assert set(BOTTLES_PAPER) <= set(paper.to_dict())
    for bad, needle in (({"levels": "L123"}, "not one of the bottles domain's"),
                        ({"variant": "lookahead"}, "standard HSA only"),
                        ({"world_settings": ("n_clutter=-1",)}, "n_clutter must be an integer >= 0"),
                        ({"world_settings": ("families=jug",)}, "families must name")):
        with pytest.raises(ValueError, match=needle):
            preset("cpu", domain="bottles", **bad)
    with pytest.raises(ValueError, match="not one of the upright domain's"):
        preset("cpu", levels="bottles")


def test_agent_inputs_and_random_actions_per_status():
    tr = Trainer(TINY, 0)
    ag = tr.agent
    assert len(ag.nets) == 4 and ag.channels == ((0, 2), (0, 1))
    assert [r.images.shape[1] for lv in ag.replay for r in lv] == [2] * 8
    tr.run(max_rounds=2)
    # the grasp networks' stored images carry the time plane, constant per image
    r = ag.replay[3][0]
    img = r.images[: len(r)]
    assert np.all(img[:, 1].reshape(len(r), -1).std(axis=1) == 0)
    assert set(np.unique(img[:, 1, 0, 0]).round(2)) <= {1.0, 0.75, 0.5, 0.25}
    assert r.actions[: len(r)].max() < 60
    assert tr.records["loss"].shape == (2 + TINY.rounds - 2, 4, 2) or tr.records["loss"].shape[1:] == (4, 2)
    assert "episode_grasped" in tr.records


def test_bottles_resume_is_bit_for_bit():
    assert_same_run(*resumed(lambda: Trainer(TINY, 5), rounds=2))


def test_min_experiences_skips_thin_networks():
    tr = Trainer(preset("tiny", domain="bottles", min_experiences=10_000, n_episodes=16, greedy_from=16), 0)
    tr.run()
    assert tr.records["batches"].sum() == 0


def test_cross_test_evaluation_replaces_the_world(tmp_path):
    train_realization(TINY, 1, tmp_path / "r")
    plain = evaluate(tmp_path / "r", scenes=8, seed=2)
    clutter = evaluate(tmp_path / "r", scenes=8, seed=2, world_settings=["set_size=8", "n_clutter=3"])
    novel = evaluate(tmp_path / "r", scenes=8, seed=2, world_settings=["set_size=8", "families=flask"])
    assert plain["world_settings"] == ["set_size=8"] and clutter["world_settings"][-1] == "n_clutter=3"
    for r in (plain, clutter, novel):
        assert r["scenes"] == 8 and "grasped_mean" in r and 0 <= r["placed_mean"] <= 2


@pytest.mark.parametrize("args,needle", [
    (["--clutter", "-1"], "n_clutter must be an integer >= 0"),
    (["--families", "jug"], "families must name bottle families"),
    (["--families", "round,round"], "families must name bottle families"),
    (["--levels", "L123"], "invalid choice"),
    (["--set", "world.set_size=0"], "set_size must be an integer >= 1"),
    (["--set", "world.n_bottles=x"], "cannot read 'x' as an integer"),
    (["--preset", "gpu"], "unknown preset 'gpu'"),
])
def test_bad_bottles_inputs_exit_2_with_one_line_and_write_nothing(args, needle, capsys, tmp_path):
    out = tmp_path / "runs"
    code, stdout, err = run(["train", "bottles", "--out", str(out)] + args, capsys)
    assert code == 2 and needle in err and err.count("\n") == 1 and stdout == "", err
    assert not out.exists()


def test_cli_runs_bottles_realizations_into_their_variant_folder(capsys, tmp_path):
    code, out, _ = run(["train", "bottles", "--preset", "tiny", "--clutter", "2", "--set", "n_episodes=8",
                        "--set", "greedy_from=8", "--device", "cpu", "--json", "--out", str(tmp_path)], capsys)
    assert code == 0
    r = json.loads(out)
    assert r["variant"] == "standard-bottles-set_size8-n_clutter2-tiny" and r["ran"] == 1
    task = json.loads((tmp_path / r["variant"] / "r0000" / "task.json").read_text())
    cfg = TrainConfig.from_dict(task["config"])
    assert cfg.domain == "bottles" and cfg.world_config().n_clutter == 2


def test_bottles_networks_fitted_on_threads_give_the_same_numbers():
    serial, threaded = Trainer(TINY, 6), Trainer(TINY, 6, workers=4)
    serial.run()
    threaded.run()
    for k in serial.records:
        if k not in ("episode_time", "round_time"):
            assert np.array_equal(serial.records[k], threaded.records[k]), k
    assert np.count_nonzero(serial.records["batches"][-1]) == 8   # all eight networks fitted in the last round
    sa, sb = serial.agent.state(), threaded.agent.state()
    assert all(np.array_equal(sa[k], sb[k]) for k in sa)
