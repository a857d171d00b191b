"""Gymnasium ids: `gymnasium.make` after `import hsa_full`, horizons that match the episodes."""
import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hsa_full
from hsa_full.bottles.config import BottlesConfig
from hsa_full.sixdof.config import SixdofConfig

KWARGS = {"hsa/BottlesOnCoasters-v0": {"world": BottlesConfig(set_size=8)},
          "hsa/SixdofPickPlace-v0": {"world": SixdofConfig(task="mugs", set_size=12)},
          "hsa/TabularGroundPegs-v0": {"m": 4}, "hsa/TabularHSAPegs-v0": {}}


@pytest.mark.parametrize("env_id", list(hsa_full.GYM_IDS))
def test_make_runs_an_episode_to_its_natural_end(env_id):
    env = gym.make(env_id, **KWARGS.get(env_id, {}))
    assert env.spec.max_episode_steps == env.unwrapped.episode_steps
    check_env(env.unwrapped, skip_render_check=True)
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    steps, terminated = 0, False
    while not terminated:
        _, _, terminated, truncated, _ = env.step(int(rng.integers(env.action_space.n)))
        steps += 1
        assert truncated <= terminated      # the time limit is the natural end, never earlier
    assert steps == env.unwrapped.episode_steps


def test_the_limit_follows_the_arguments():
    assert gym.make("hsa/TabularHSAPegs-v0").spec.max_episode_steps == 24          # 6 stages x 4 levels
    assert gym.make("hsa/TabularHSAPegs-v0", m=4, n=5).spec.max_episode_steps == 20   # 10 x 2
    assert gym.make("hsa/UprightPegs-v0", levels="L12").spec.max_episode_steps == 8
