"""The world end to end: seeded scenes, the Gymnasium env against the batched API, episodes, rewards."""
import hashlib
import subprocess
import sys
import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st

from hsa_full.core.levels import level_preset
from hsa_full.upright.config import WorldConfig
from hsa_full.upright.env import UprightPegsEnv
from hsa_full.upright.expert import expert_actions
from hsa_full.upright.scene import DISK, PEG, PRM, ROLE, X, Y, Z, new_scenes
from hsa_full.upright.world import Batch

SCENE_HASH = ("import hashlib, numpy as np; from hsa_full.upright.scene import new_scenes; "
              "from hsa_full.upright.config import WorldConfig; "
              "print(hashlib.sha256(new_scenes(np.random.default_rng(2024), 50, WorldConfig()).tobytes()).hexdigest())")


def test_seeded_scenes_are_identical_across_runs():
    here = hashlib.sha256(new_scenes(np.random.default_rng(2024), 50, WorldConfig()).tobytes()).hexdigest()
    again = subprocess.run([sys.executable, "-c", SCENE_HASH], capture_output=True, text=True, check=True)
    assert again.stdout.strip() == here
    assert not np.array_equal(new_scenes(np.random.default_rng(1), 1, WorldConfig()),
                              new_scenes(np.random.default_rng(2), 1, WorldConfig()))


def test_scenes_follow_the_originals_ranges():
    cfg = WorldConfig()
    objs = new_scenes(np.random.default_rng(0), 2000, cfg)
    pegs, disks = objs[:, :2], objs[:, 2:]
    assert np.all(pegs[..., ROLE] == PEG) and np.all(disks[..., ROLE] == DISK)
    for part, (r, h) in ((pegs, (cfg.peg_radius, cfg.peg_height)), (disks, (cfg.disk_radius, cfg.disk_height))):
        assert r[0] <= part[..., PRM].min() and part[..., PRM].max() <= r[1]
        assert h[0] <= part[..., PRM + 1].min() and part[..., PRM + 1].max() <= h[1]
    assert np.abs(objs[..., [X, Y]]).max() <= 0.18 and np.all(objs[..., Z] == 0.0)
    d = np.hypot(objs[:, :, None, X] - objs[:, None, :, X], objs[:, :, None, Y] - objs[:, None, :, Y])
    rr = objs[:, :, None, PRM] + objs[:, None, :, PRM]
    overlap = ((d < rr) & ~np.eye(4, dtype=bool)).any(axis=(1, 2))
    assert overlap.mean() < 0.002                  # 10 tries each: overlaps only when every try failed
    assert np.all(new_scenes(np.random.default_rng(0), 3, WorldConfig.original())[..., Z] == 0.0025)


@pytest.mark.parametrize("name", ["L1", "L12", "L123", "lookahead"])
def test_gymnasium_check_env(name):
    with warnings.catch_warnings():
        warnings.simplefilter("error")             # check_env's warnings are failures here
        check_env(UprightPegsEnv(name), skip_render_check=True)


@settings(max_examples=8, deadline=None)
@given(st.lists(st.integers(0, 2**31 - 1), min_size=1, max_size=4), st.sampled_from(["L1", "L12", "L123"]),
       st.integers(0, 2**31 - 1), st.booleans())
def test_gym_env_and_batch_give_identical_results(seeds, name, act_seed, original):
    world = WorldConfig.original() if original else WorldConfig()
    envs = [UprightPegsEnv(name, world) for _ in seeds]
    w = Batch(len(seeds), name, world)
    for b, (env, s) in enumerate(zip(envs, seeds)):
        obs, _ = env.reset(seed=s)
        w.reset(np.random.default_rng(s), rows=[b])
        assert np.array_equal(obs["image"], w.images[b])
    rng = np.random.default_rng(act_seed)
    lv = level_preset(name)
    steps = 0
    while not w.done.all():
        # half expert, half random actions, so that grasps and places actually happen
        a = expert_actions(w) if rng.random() < 0.6 else rng.integers(0, lv.max_cells, len(seeds))
        rewards = w.step(a).copy()
        for b, env in enumerate(envs):
            obs, r, term, trunc, info = env.step(int(a[b]))
            assert r == rewards[b] and term == bool(w.done[b]) and not trunc
            assert np.array_equal(obs["image"], w.images[b])
            assert (obs["level"], obs["holding"], obs["t"]) == (w.level[b], int(w.held[b] >= 0), w.t[b])
            assert info["placed"] == w.placed()[b] and np.array_equal(env.batch.objs[0], w.objs[b])
        steps += 1
    assert steps == 4 * lv.L


def test_episode_end_and_action_checks():
    env = UprightPegsEnv("L12")
    obs, info = env.reset(seed=5)
    assert info["action_mask"].sum() == 64 and info["action_mask"].size == 4096
    for t in range(8):
        obs, r, term, trunc, info = env.step(4095)
        assert term == (t == 7)
    assert obs["t"] == 4 and obs["level"] == 0
    with pytest.raises(RuntimeError, match="episode is over"):
        env.step(0)
    w = Batch(2, "L123")
    w.reset(np.random.default_rng(0))
    for bad in ([0, 64], [0.5, 1.0], [1, 2, 3]):
        with pytest.raises(ValueError, match="action"):
            w.step(np.array(bad))
    with pytest.raises(ValueError, match="numpy Generator"):
        w.reset(7)
    with pytest.raises(ValueError, match="rows must lie"):
        w.reset(np.random.default_rng(0), rows=[2])
    with pytest.raises(ValueError, match="number of scenes"):
        Batch(0)


def test_expert_reaches_near_four_and_random_does_not():
    for name in ("L1", "L123"):
        w = Batch(60, name)
        w.reset(np.random.default_rng(9))
        ret = np.zeros(60)
        while not w.done.all():
            ret += w.step(expert_actions(w))
        assert ret.mean() > 3.8 and ret.max() == 4 and w.placed().mean() > 1.9
    w = Batch(60, "L123")
    w.reset(np.random.default_rng(9))
    rng, ret = np.random.default_rng(0), np.zeros(60)
    while not w.done.all():
        ret += w.step(rng.integers(0, 64, 60))
    assert ret.mean() < 0.5


def test_focus_follows_the_chosen_cells_and_hand_image_follows_the_hand():
    w = Batch(1, "L123")
    w.reset(np.random.default_rng(8))
    lv = w.levels
    idx = []
    while w.t[0] == 0:
        a = expert_actions(w)
        idx.append(int(a[0]))
        if w.level[0] < lv.L - 1:
            w.step(a)
            assert np.allclose(w.focus[0], np.array(lv.centre) + sum(lv.offsets(k)[i] for k, i in enumerate(idx)))
        else:
            r = w.step(a)[0]
    ee = lv.leaf_position(idx)
    assert r == 1 and w.held[0] >= 0
    want = w.render([0], [ee], lv.hand_crop)                # the peg is gone now: the table where it stood
    assert not np.array_equal(want[0], w.images[0, 1])
    grasped = w.objs[0].copy()
    grasped[w.held[0], 2] = 1.0                             # put it back: the image at grasp time
    v = Batch(1, "L123")
    v.objs[:] = grasped
    assert np.array_equal(v.render([0], [ee], lv.hand_crop)[0], w.images[0, 1])


def test_batch_render_of_many_crops_matches_the_observation():
    w = Batch(3, "L123")
    w.reset(np.random.default_rng(4))
    w.step(np.array([5, 17, 60]))
    imgs = w.render(np.arange(3), w.focus, w.crops[1])
    assert np.array_equal(imgs, w.images[:, 0])
    cands = w.candidates(2)                                 # lookahead: all 64 candidates of scene 2 at once
    out = np.empty((64, 64, 64), np.float32)
    w.render(np.full(64, 2), cands, w.crops[1], out=out)
    assert not np.array_equal(out[0], out[63])
    w.step(np.array([1, 2, 3]))                              # all at level 3 now
    all_c = w.render_candidates()
    assert all_c.shape == (3, 64, 64, 64)
    for b in range(3):
        assert np.array_equal(all_c[b], w.render(np.full(64, b), w.candidates(b), w.crops[2]))
    buf = np.empty((3, 64, 64, 64), np.float32)
    assert w.render_candidates(out=buf) is buf and np.array_equal(buf, all_c)
    with pytest.raises(ValueError, match="scene_of"):
        w.render([5], [[0, 0, 0]], w.crops[1])
    with pytest.raises(ValueError, match="crop size"):
        w.render([0], [[0, 0, 0]], (0.1, 0.0, 0.1))


def test_rgb_array_render():
    env = UprightPegsEnv("L1", render_mode="rgb_array")
    env.reset(seed=1)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3 and frame.std() > 0
    assert UprightPegsEnv("L1").render() is None
    with pytest.raises(ValueError, match="render_mode"):
        UprightPegsEnv("L1", render_mode="human")
