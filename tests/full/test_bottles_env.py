"""The Gymnasium face of bottles on coasters: check_env, seeding, the expert through the env, arguments."""
import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.utils.passive_env_checker import env_render_passive_checker

from hsa_full.bottles.config import BottlesConfig
from hsa_full.bottles.env import BottlesEnv
from hsa_full.bottles.expert import Expert

SMALL = BottlesConfig(set_size=8)


@pytest.mark.parametrize("levels", ["bottles", "bottles404"])
def test_gymnasium_check_env(levels):
    env = BottlesEnv(levels, SMALL)
    with warnings.catch_warnings():
        warnings.simplefilter("error")             # check_env's warnings are failures here
        check_env(env.unwrapped, skip_render_check=True)
    assert env.action_space.n == 216
    obs, info = env.reset(seed=1)
    assert env.observation_space.contains(obs) and obs["image"].shape == (3, 48, 48)


def test_action_counts_and_modulo():
    env = BottlesEnv(world=SMALL)
    obs, info = env.reset(seed=4)
    twin = BottlesEnv(world=SMALL)
    twin.reset(seed=4)
    seen = []
    for step in range(8):
        n = info["n_actions"]
        seen.append((obs["level"], obs["holding"], n))
        assert info["action_mask"].sum() == n and info["action_mask"][:n].all()
        a = (7 * step + 3) % n
        alias = a + n * ((215 - a) // n)             # the largest index of the space congruent to a (mod n)
        obs, r, term, trunc, info = env.step(alias)  # an index >= n acts as index % n
        obs2, r2, *_ = twin.step(a)
        assert np.array_equal(obs["image"], obs2["image"]) and r == r2
    assert seen[:4] == [(0, 0, 216), (1, 0, 216), (2, 0, 216), (3, 0, 60)]
    with pytest.raises(ValueError, match="action"):
        env.step(216)


def _episode(env, seed, actions):
    obs, info = env.reset(seed=seed)
    frames, total = [obs], 0.0
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        frames.append(obs)
        total += r
        if term:
            break
    return frames, total, term


def test_same_seed_same_episode():
    acts = np.random.default_rng(0).integers(0, 216, 16)
    a, ra, ta = _episode(BottlesEnv(world=SMALL), 11, acts)
    env = BottlesEnv(world=SMALL)
    _episode(env, 5, acts)                          # another episode in between
    b, rb, tb = _episode(env, 11, acts)
    assert ta and tb and ra == rb and len(a) == len(b) == 17
    for x, y in zip(a, b):
        assert np.array_equal(x["image"], y["image"]) and (x["level"], x["holding"], x["t"]) == \
            (y["level"], y["holding"], y["t"])
    c, _, _ = _episode(env, 12, acts)
    assert not np.array_equal(a[0]["image"], c[0]["image"])


def test_expert_through_the_env_scores():
    env = BottlesEnv(world=SMALL)
    obs, info = env.reset(seed=3)
    ex = Expert(env.unwrapped.batch)
    total, steps, term = 0.0, 0, False
    while not term:
        a = int(ex.actions()[0])
        assert 0 <= a < info["n_actions"]
        obs, r, term, trunc, info = env.step(a)
        total += r
        steps += 1
    assert steps == 16 and obs["t"] == 4 and total > 0 and info["placed"] >= 1
    with pytest.raises(RuntimeError, match="episode is over"):
        env.step(0)


def test_rgb_array_render():
    env = BottlesEnv(world=SMALL, render_mode="rgb_array")
    env.reset(seed=2)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env_render_passive_checker(env)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3 and frame.std() > 0
    for _ in range(3):
        env.step(0)
    assert env.render().shape == frame.shape       # the orientation level draws too
    assert BottlesEnv(world=SMALL).render() is None


@pytest.mark.parametrize("kw, match", [
    ({"levels": "L123"}, "bottles on coasters needs"),
    ({"levels": "nope"}, "unknown HSA preset"),
    ({"levels": 3}, "levels must be"),
    ({"world": {"set_size": 8}}, "world must be a BottlesConfig"),
    ({"render_mode": "human"}, "render_mode"),
])
def test_bad_arguments(kw, match):
    kw.setdefault("world", SMALL)
    with pytest.raises(ValueError, match=match):
        BottlesEnv(**kw)
