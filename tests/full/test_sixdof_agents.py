"""6-DoF pick-place through the common agents, trainer, runner and command line (hsa train sixdof)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from hsa_full.agents.agent import StandardAgent
from hsa_full.agents.config import SIXDOF_CPU_CHANGES, SIXDOF_PAPER, TrainConfig, preset
from hsa_full.agents.train import Trainer
from hsa_full.sixdof.world import SixdofBatch
from clitools import run_main as run


def test_cpu_changes_list_every_field_the_cpu_preset_changes():
    paper, cpu = preset("paper", domain="sixdof"), preset("cpu", domain="sixdof")
    differ = {k for k, v in cpu.to_dict().items() if v != paper.to_dict()[k]}
    assert differ == set(SIXDOF_CPU_CHANGES)
    assert (paper.n_episodes, paper.steps_per_round, paper.levels) == (SIXDOF_PAPER["n_episodes"], 3000, "sixdof")


def test_a_tiny_realization_trains_12_networks_on_6_channel_images():
    tr = Trainer(preset("tiny", domain="sixdof"), 0)
    assert isinstance(tr.world, SixdofBatch) and isinstance(tr.agent, StandardAgent)
    assert len(tr.agent.nets) == 6 and all(len(n) == 2 for n in tr.agent.nets)          # 6 levels x 2 e.e. statuses
    assert tr.agent.channels == ((0, 1, 2), (0, 1, 2, 3, 4, 5))
    tr.run(max_rounds=2)
    rec = tr.records
    assert rec["batches"][:2].sum() > 0 and np.isfinite(rec["loss"][:2]).all()
    assert set(np.unique(rec["episode_return"][:16])) <= {0.0, 1.0, 2.0}


@pytest.mark.parametrize("args,needle", [
    (["--task", "cups"], "task must be one of blocks, mugs, bottles"),
    (["--levels", "bottles"], "invalid choice"),
    (["--set", "variant=lookahead"], "--set must be FIELD=VALUE"),
    (["--set", "world.n_max=40"], "n_max"),
    (["--families", "jug"], "famil"),
])
def test_bad_sixdof_inputs_exit_2_with_one_line_and_write_nothing(args, needle, capsys, tmp_path):
    out = tmp_path / "runs"
    code, stdout, err = run(["train", "sixdof", "--out", str(out)] + args, capsys)
    assert code == 2 and needle in err and err.count("\n") == 1 and stdout == "", err
    assert not out.exists()


def test_cli_runs_and_resumes_a_sixdof_realization(capsys, tmp_path):
    args = ["train", "sixdof", "--preset", "tiny", "--task", "mugs", "--set", "n_episodes=8", "--set", "greedy_from=8",
            "--device", "cpu", "--json", "--out", str(tmp_path)]
    code, out, _ = run(args, capsys)
    assert code == 0
    r = json.loads(out)
    assert r["variant"] == "standard-sixdof-set_size12-taskmugs-tiny" and r["ran"] == 1
    task = json.loads((tmp_path / r["variant"] / "r0000" / "task.json").read_text())
    cfg = TrainConfig.from_dict(task["config"])
    assert cfg.domain == "sixdof" and cfg.world_config().task == "mugs"
    code, out, _ = run(args + ["--resume"], capsys)
    assert code == 0 and json.loads(out)["skipped"] == 1


def test_shaped_rewards_are_a_world_setting(capsys, tmp_path):
    cfg = preset("tiny", domain="sixdof", world_settings=("set_size=12", "rewards=shaped"))
    w = cfg.make_world()
    assert w.tol.rewards == "shaped" and preset("tiny", domain="sixdof").make_world().tol.rewards == "sparse"
    code, _, err = run(["train", "sixdof", "--set", "world.rewards=dense", "--out", str(tmp_path / "r")], capsys)
    assert code == 2 and "rewards must be sparse or shaped" in err


def test_a_world_mask_binds_both_greedy_and_exploring_choices(monkeypatch):
    """Whatever the epsilon, a level whose world returns a mask takes allowed actions only (here: cell 7 or 100)."""
    tr = Trainer(preset("tiny", domain="sixdof", world_settings=("set_size=12", "level1_on_points=true")), 0)
    w = tr.world
    allowed = np.zeros((w.n_scenes, 216), bool)
    allowed[:, [7, 100]] = True
    monkeypatch.setattr(type(w), "action_mask", lambda self: allowed if int(self.level[0]) == 0 else None)
    chosen = []
    real = type(w).advance

    def advance(self, actions):
        if int(self.level[0]) == 0:
            chosen.append(np.array(actions))
        return real(self, actions)
    monkeypatch.setattr(type(w), "advance", advance)
    for eps in (1.0, 0.0):       # every scene exploring, then every scene greedy
        monkeypatch.setattr(type(tr.agent), "epsilons", lambda self, e=eps: np.full((6, 2), e))
        tr.episode = 0
        tr.play()
    got = np.concatenate(chosen)
    assert got.size >= 2 * w.n_scenes and set(np.unique(got)) <= {7, 100}
