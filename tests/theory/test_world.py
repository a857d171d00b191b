"""The tabular worlds: grid conventions, move-effect rules, Gymnasium faces against the kernels."""
import warnings

import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st

from hsa_theory.envs import GroundEnv, HSAEnv
from hsa_theory.grid import HAND, Grid, cell_index, cell_xyz, focus_of, octant_of
from hsa_theory.sensors import full_masks
from hsa_theory.world import batch_move_effect, batch_reset, hsa_step, move_effect, placed_count


@pytest.mark.parametrize("m,n,msg", [(3, 1, "power of two"), (1, 1, "power of two"), (4, 0, "n must be"),
                                     (2, 5, "do not fit")])
def test_grid_rejects_bad_sizes(m, n, msg):
    with pytest.raises(ValueError, match=msg):
        Grid(m, n)


@given(st.integers(1, 5).flatmap(lambda L: st.tuples(st.just(L), *[st.integers(0, 2**L - 1)] * 3)))
def test_morton_roundtrip_and_octants(args):
    L, x, y, z = args
    c = cell_index(x, y, z, L)
    assert cell_xyz(c, L) == (x, y, z)
    for level in range(1, L + 1):
        k = L - level  # the bit of each coordinate that splits a level-`level` focus
        assert octant_of(c, level, L) == 4 * ((x >> k) & 1) + 2 * ((y >> k) & 1) + ((z >> k) & 1)
        assert focus_of(c, level, L) == c >> (3 * (L - level + 1))


def test_move_effect_rules():
    pegs, disks = np.array([5, 9]), np.array([9, 20])        # peg 1 is placed on disk 9
    assert move_effect(pegs, disks, 30) == 0 and list(pegs) == [5, 9]      # empty cell, empty hand: no-op
    assert move_effect(pegs, disks, 9) == -1 and list(pegs) == [5, HAND]   # removing a placed peg
    assert move_effect(pegs, disks, 5) == 0 and list(pegs) == [5, HAND]    # holding, cell has a peg: no-op
    assert move_effect(pegs, disks, 20) == 1 and list(pegs) == [5, 20]     # place on unoccupied disk
    assert move_effect(pegs, disks, 5) == 0 and list(pegs) == [HAND, 20]   # grasp unplaced
    assert move_effect(pegs, disks, 33) == 0 and list(pegs) == [33, 20]    # place on empty cell
    assert placed_count(pegs, disks) == 1


def test_hsa_step_walks_the_octree():
    L = 2
    pegs, disks = np.array([cell_index(3, 3, 3, L)]), np.array([0])
    r, t, level, prefix = hsa_step(pegs, disks, 0, 1, 0, 7, L)
    assert (r, t, level, prefix) == (0, 0, 2, 7)
    r, t, level, prefix = hsa_step(pegs, disks, t, level, prefix, 7, L)   # cell 63 = (3, 3, 3): grasp
    assert (r, t, level, prefix) == (0, 1, 1, 0) and pegs[0] == HAND


def test_full_masks_count_empty_cells():
    g = Grid(2, 4)                    # level 1 octants are single cells
    pegs = np.array([0, 1, 2, HAND])
    disks = np.array([1, 3, 4, 5])
    gp, gd, gpd, ge = full_masks(pegs, disks, 1, 0, g.L)
    assert gp == 0b101 and gpd == 0b10 and gd == 0b111000 and ge == 0b11000000


@pytest.mark.parametrize("env", [GroundEnv(4, 2), HSAEnv(4, 2, "full"), HSAEnv(2, 1, "reduced"),
                                 HSAEnv(8, 3, "faulty")])
def test_gymnasium_check_env(env):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        check_env(env, skip_render_check=True)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), m=st.sampled_from([2, 4, 8]), n=st.integers(1, 3))
def test_gym_and_kernel_give_the_same_trajectories(seed, m, n):
    if 2 * n > m**3:
        return
    env = GroundEnv(m, n)
    obs, _ = env.reset(seed=seed)
    pegs, disks = batch_reset(np.random.default_rng(seed), 1, m**3, n)
    t = np.zeros(1, np.int64)
    assert list(obs["disks"]) == list(disks[0]) and list(obs["pegs"]) == list(pegs[0])
    act_rng = np.random.default_rng(seed + 1)
    done = False
    while not done:
        # bias actions towards object cells so grasps and places happen
        cells = np.concatenate([disks[0], pegs[0][pegs[0] >= 0], act_rng.integers(0, m**3, 2)])
        a = int(act_rng.choice(cells))
        obs, r, done, trunc, _ = env.step(a)
        rk = batch_move_effect(pegs, disks, t, np.array([a]))
        held = np.where(pegs[0] == HAND, m**3, pegs[0])
        assert r == rk[0] and list(obs["pegs"]) == list(held) and obs["t"] == t[0] and not trunc
    assert t[0] == 2 * n


def test_hsa_env_observation_matches_kernel():
    env = HSAEnv(4, 2, "full")
    obs, info = env.reset(seed=11)
    rng = np.random.default_rng(0)
    total = 0.0
    for _ in range(env.grid.tmax * env.grid.L):
        gp, gd, gpd, ge = full_masks(info["pegs"], info["disks"], obs["level"] + 1, info["prefix"], env.grid.L)
        for row, mk in zip(obs["grids"], (gp, gd, gpd, ge)):
            assert sum(int(b) << a for a, b in enumerate(row)) == mk
        obs, r, done, _, info = env.step(int(rng.integers(8)))
        total += r
    assert done and -env.grid.n <= total <= env.grid.n
