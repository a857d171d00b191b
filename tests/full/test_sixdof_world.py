"""The 6-DoF pick-place world, its scripted expert and its Gymnasium env (hsa_full/sixdof/world.py, expert.py, env.py)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hsa_full.bottles.config import BottlesConfig
from hsa_full.core.rotations import ry, rz
from hsa_full.sixdof.config import SixdofConfig
from hsa_full.sixdof.env import SixdofEnv
from hsa_full.sixdof.expert import Expert, descend_pose
from hsa_full.sixdof.success import Tolerances
from hsa_full.sixdof.world import SixdofBatch

SET = 20


def _cfg(task="blocks", **kw):
    return SixdofConfig(task=task, set_size=SET, **kw)


def _play(w, policy):
    ret = np.zeros(w.n_scenes)
    while not w.done.all():
        ret += w.step(policy())
    return ret


@pytest.mark.parametrize("task", ["blocks", "mugs", "bottles"])
def test_expert_reaches_the_rewards(task):
    w = SixdofBatch(3, world=_cfg(task))
    w.reset(np.random.default_rng(7))
    ex = Expert(w)
    ret = _play(w, ex.actions)
    assert ret.mean() >= 1.5, ret
    assert (w.placed() == (ret >= 2)).all()


def test_the_tally_counts_every_test_and_what_failed():
    """The expert's grasps hold and its places succeed; random grasps mostly find nothing between the fingers.
    Over both, the tally agrees with the per-episode counts."""
    w = SixdofBatch(3, world=_cfg("mugs"))
    w.reset(np.random.default_rng(7))
    ex = Expert(w)
    _play(w, ex.actions)
    g, p = w.tally["grasp"], w.tally["place"]
    assert g["held"] == w.grasped.sum() >= 2 and p["attempts"] == g["held"] and p["placed"] == w.placed().sum()
    assert g["attempts"] >= 3 and g["no_target"] + g["antipodal_failed"] + g["collision_failed"] >= g["attempts"] - g["held"]
    before = {k: dict(v) for k, v in w.tally.items()}
    w.reset(np.random.default_rng(1))
    rng = np.random.default_rng(2)
    _play(w, lambda: rng.integers(0, 216, w.n_scenes))
    g = w.tally["grasp"]
    new = {k: g[k] - before["grasp"][k] for k in g}
    assert new["attempts"] >= 3 and new["no_target"] >= new["attempts"] // 2 and new["held"] <= 1
    assert w.tally["place"]["attempts"] == g["held"]


@pytest.mark.parametrize("task", ["blocks", "mugs", "bottles"])
def test_level1_on_points_allows_the_cells_that_hold_points(task):
    """Off: no mask. On: at level 1 of a grasp only cells holding points above the table, always including the
    expert's cell; at a place every height over such points (mugs: over the table, so everything); at level 2 none."""
    assert SixdofBatch(2, world=_cfg(task)).action_mask() is None
    w = SixdofBatch(6, world=_cfg(task, level1_on_points=True))
    w.reset(np.random.default_rng(4))
    ex = Expert(w)
    m, a = w.action_mask(), ex.actions()
    planned = [b for b in range(6) if ex.plans.get(b)]                     # scenes where the expert found a grasp
    assert m.shape == (6, 216) and len(planned) >= 4 and m[planned, a[planned]].all() and (m.sum(1) < 216).all()
    lv, n = w.levels.levels[0], 6
    cell = np.asarray(lv.d) / n
    for b in range(6):
        p = w.clouds[b].points
        p = p[p[:, 2] > w.world.table_z + 0.002]
        for k in np.flatnonzero(m[b])[:20]:
            c = w.focus[b] + w.levels.offsets(0)[k]
            assert (np.abs(p - c) <= cell / 2 + 1e-9).all(axis=1).any()     # the cell holds a point
    w.step(a)
    assert w.action_mask() is None                                          # level 2: every cell
    for _ in range(5):
        w.step(ex.actions())
    held = np.flatnonzero(w.held >= 0)
    m, a = w.action_mask(), ex.actions()
    placing = [b for b in held if ex.plans.get(b)]
    assert held.size and m[placing, a[placing]].all()
    cols = m[held].reshape(held.size, 36, 6)
    assert (cols.all(axis=2) | ~cols.any(axis=2)).all()                     # whole columns
    if task == "mugs":
        assert m[held].mean() > 0.9                                         # the table is nearly everywhere
    _, info = SixdofEnv(world=_cfg(task, level1_on_points=True)).reset(seed=4)
    assert 0 < info["action_mask"].sum() < 216                              # the env's info carries the mask


def test_random_policy_scores_low():
    w = SixdofBatch(6, world=_cfg())
    w.reset(np.random.default_rng(1))
    rng = np.random.default_rng(2)
    ret = _play(w, lambda: rng.integers(0, 216, w.n_scenes))
    assert ret.mean() <= 0.5, ret
    assert w.done.all() and (w.t == 2).all()


def test_reset_reproducible_from_a_seed():
    a, b = SixdofBatch(2, world=_cfg("mugs")), SixdofBatch(2, world=_cfg("mugs"))
    a.reset(np.random.default_rng(5))
    b.reset(np.random.default_rng(5))
    for k in a.scenes:
        assert np.array_equal(a.scenes[k], b.scenes[k])
    assert a.images.tobytes() == b.images.tobytes()
    b.reset(np.random.default_rng(6))
    assert a.images.tobytes() != b.images.tobytes()


def test_images_shape_and_focus():
    w = SixdofBatch(2, world=_cfg())
    w.reset(np.random.default_rng(0))
    assert w.images.shape == (2, 6, 60, 60) and w.images.dtype == np.float32
    assert w.images[:, :3].shape == (2, 3, 60, 60)
    assert (w.images[:, 3:] == 0).all()                           # hand empty
    before = w.images[:, :3].copy()
    w.step(np.array([0, 215]))
    assert not np.allclose(w.focus[0], w.focus[1])
    for b in range(2):
        assert not np.array_equal(before[b], w.images[b, :3])
    assert w.images.min() >= 0.0 and w.images.max() <= 1.0


def test_orientation_levels_turn_the_hand():
    w = SixdofBatch(1, world=_cfg())
    w.reset(np.random.default_rng(0))
    acts, _, _ = descend_pose(w.levels, np.eye(3), w.scenes["pos"][0, 0])      # the e.e. at the first object
    for a in acts[:3]:
        w.step(np.array([a]))
    assert np.array_equal(w.hand_rot[0], np.eye(3)) and w.images[0, :3].max() > 0
    w.step(np.array([60]))                                           # approach: +1.5 degrees about hand z
    assert np.allclose(w.hand_rot[0], rz(math.radians(1.5)))
    img_before = w.images[0, :3].copy()
    w.step(np.array([59]))                                           # binormal: +88.5 degrees about hand y
    c, s = math.cos(math.radians(88.5)), math.sin(math.radians(88.5))
    known = rz(math.radians(1.5)) @ np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    assert np.allclose(w.hand_rot[0], known)
    assert not np.array_equal(img_before, w.images[0, :3])           # the crop turns with the hand
    w.step(np.array([0]))                                            # approach: -178.5 degrees, then the effect
    assert np.allclose(w.last_rot[0], known @ rz(math.radians(-178.5)))
    assert np.array_equal(w.hand_rot[0], np.eye(3)) and w.level[0] == 0 and w.t[0] == 1


def test_held_object_follows_the_hand():
    w = SixdofBatch(1, world=_cfg())
    o = w.objects
    k0, k1 = 0, 1
    R0 = np.eye(3)
    p0 = np.array([0.0, 0.0, -o.bbox[k0, 2, 0]])
    p1 = np.array([0.1, 0.05, -o.bbox[k1, 2, 0]])
    w.arrange(0, [(k0, R0, p0), (k1, rz(0.4), p1)] + [None] * 8)
    ex = Expert(w)
    for _ in range(6):
        r = w.step(ex.actions())
    assert r[0] == 1.0 and w.held[0] >= 0 and w.grasped[0] == 1
    k = int(w.held[0])
    assert not w.scenes["present"][0, k] and not (w.clouds[0].slot == k).any()   # left the scene and the cloud
    assert w.images[0, 3:].max() > 0                                              # hand-contents image
    Rg, cg = w.last_rot[0].copy(), w.last_pos[0].copy()
    Ro, po = w.held_pose(0, Rg, cg)
    assert np.allclose(Ro, w.scenes["rot"][0, k]) and np.allclose(po, w.scenes["pos"][0, k])
    R2, c2 = rz(0.7) @ Rg, cg + [0.01, -0.02, 0.03]                             # any hand pose: rigid motion
    Ro2, po2 = w.held_pose(0, R2, c2)
    assert np.allclose(Ro2, R2 @ Rg.T @ Ro) and np.allclose(po2, c2 + R2 @ Rg.T @ (po - cg))
    for _ in range(6):
        r = w.step(ex.actions())
    assert r[0] == 1.0 and w.held[0] == -1 and w.placed()[0] == 1 and w.done[0]
    Rp, cp = w.last_rot[0], w.last_pos[0]
    assert np.allclose(w.scenes["rot"][0, k], Rp @ w.grip_rot[0])
    assert np.allclose(w.scenes["pos"][0, k], cp + Rp @ w.grip_pos[0])
    assert (w.images[0, 3:] == 0).all()


def test_failed_grasp_retry_or_end():
    for retry, t_after in ((True, 1), (False, 2)):
        w = SixdofBatch(1, world=_cfg().with_settings([f"retry={str(retry).lower()}"]))
        w.reset(np.random.default_rng(0))
        for lv in range(6):
            r = w.step(np.array([0]))                               # a corner of the workspace: nothing to hold
        assert r[0] == 0.0 and w.held[0] == -1 and w.t[0] == t_after


def test_snap_reaches_the_world_pose():
    w = SixdofBatch(1, world=_cfg())
    w.reset(np.random.default_rng(3))
    R = rz(0.5) @ ry(0.7) @ rz(-1.0)
    acts, R2, c2 = descend_pose(w.levels, R, np.array([0.02, -0.03, 0.08]))
    for a in acts:
        w.step(np.array([a]))
    assert np.allclose(w.last_rot[0], R2) and np.allclose(w.last_pos[0], c2)
    assert np.abs(R2 - R).max() < 0.08


def test_shaped_rewards_option():
    worlds = [SixdofBatch(1, world=_cfg(), tol=Tolerances(rewards=r)) for r in ("shaped", "sparse")]
    o = worlds[0].objects
    k = int(np.argmin(o.dims[:, :2].max(axis=1)))                   # the narrowest block of the set
    half = -o.bbox[k, 2, 0]
    c = np.array([0.0, 0.0, max(2 * half - 0.01, 0.0385)])
    R = rz(math.radians(15.0))                                      # jaws 15 degrees off: antipodal only at 20
    got = []
    for w in worlds:
        w.arrange(0, [(k, np.eye(3), [0.0, 0.0, half])] + [None] * 9)
        got.append(w.grasp(0, R, c))
    assert got == [0.75, 0.0]
    assert worlds[0].held[0] == 0 and worlds[1].held[0] == -1          # slot 0 held (shaped: reward > 0)


def test_check_env():
    from gymnasium.utils.env_checker import check_env
    env = SixdofEnv(world=_cfg())
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=4)
    ex = Expert(env.batch)
    total, done = 0.0, False
    while not done:
        obs, r, done, trunc, info = env.step(int(ex.actions()[0]))
        total += r
        assert env.observation_space.contains(obs)
    assert total == 2.0 and info["placed"] == 1
    with pytest.raises(RuntimeError):
        env.step(0)


@pytest.mark.parametrize("make, match", [
    (lambda: SixdofBatch(0), "number of scenes"),
    (lambda: SixdofBatch(1, levels="bottles", world=_cfg()), "place=0"),
    (lambda: SixdofBatch(1, levels=3, world=_cfg()), "levels must be"),
    (lambda: SixdofBatch(1, world=BottlesConfig(set_size=8)), "SixdofConfig"),
    (lambda: SixdofBatch(1, world=_cfg(), tol="sparse"), "Tolerances"),
    (lambda: SixdofConfig(tmax=0), "tmax"),
    (lambda: SixdofEnv(world=_cfg(), render_mode="human"), "render_mode"),
    (lambda: Expert(object()), "SixdofBatch"),
])
def test_bad_input_one_line(make, match):
    with pytest.raises(ValueError, match=match) as e:
        make()
    assert "\n" not in str(e.value)


def test_bad_steps_one_line():
    w = SixdofBatch(2, world=_cfg())
    with pytest.raises(ValueError, match="Generator"):
        w.reset(0)
    w.reset(np.random.default_rng(0))
    for bad, match in ((np.zeros(3, np.int64), "2 integers"), (np.array([0.5, 1.0]), "integers"),
                       (np.array([-1, 0]), ">= 0")):
        with pytest.raises(ValueError, match=match) as e:
            w.step(bad)
        assert "\n" not in str(e.value)
    with pytest.raises(ValueError, match="slots"):
        w.arrange(0, [None])
    with pytest.raises(ValueError, match="holds nothing"):
        w.held_pose(0)
