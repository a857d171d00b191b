"""Symmetry augmentation in the trainer: the maps are group actions that match the image map, the config field
and its refusals, and runs with it on are reproducible from the seed (the worlds' side: tests/full/test_symmetry_worlds.py)."""
import dataclasses
import itertools
import math

import numpy as np
import pytest
import torch

from hsa_full.agents.config import TrainConfig, preset
from hsa_full.agents.symmetry import GROUPS, angle_map, cell_map, compose, matrix, plan, transform_images
from hsa_full.core.levels import level_preset


def _index(group, e):
    return group.index(e)


@pytest.mark.parametrize("name", ["d2", "c4", "d4"])
def test_action_maps_are_a_group_action(name):
    """Identity, closure and composition (``map[a b] = map[a] o map[b]``) and inverses, for cell grids and angles."""
    group = GROUPS[name]
    for maps in (cell_map(4, group), cell_map(6, group), angle_map(60, math.pi, group), angle_map(120, 2 * math.pi, group)):
        n = maps.shape[1]
        np.testing.assert_array_equal(maps[0], np.arange(n))
        for a, b in itertools.product(range(len(group)), repeat=2):
            ab = compose(group[a], group[b])
            assert ab in group                      # closed
            np.testing.assert_array_equal(maps[_index(group, ab)], maps[a][maps[b]])
        for a in range(len(group)):
            inv = [b for b in range(len(group)) if compose(group[a], group[b]) == (0, 0)]
            assert len(inv) == 1 and np.array_equal(maps[inv[0]][maps[a]], np.arange(n))
        if maps.shape[1] in (64, 216):     # on cells, faithful: no two elements act alike (a half turn leaves
            assert len({tuple(m) for m in maps}) == len(group)   # the 180-degree range of angles as it was)


def test_cell_map_matches_the_image_map_on_a_marker():
    """A marker pixel at a cell's block of an image (a 16-pixel image of a 4^3 grid: 4 x 4 pixels per cell) moves
    to the block of the mapped cell; and the cell's world offset moves by the element's matrix."""
    group = GROUPS["d4"]
    maps = cell_map(4, group)
    lv = level_preset("L123")
    off = lv.offsets(0)
    rng = np.random.default_rng(0)
    for a in rng.integers(0, 64, 12):
        i, j, k = a // 16, (a // 4) % 4, a % 4
        img = torch.zeros(len(group), 1, 16, 16)
        img[:, 0, 4 * i + 1, 4 * j + 2] = 1.0     # off the block's centre: a flip would show in the pixel too
        moved = transform_images(img, np.arange(len(group)), group)
        for g, e in enumerate(group):
            b = maps[g, a]
            r, c = np.argwhere(moved[g, 0].numpy() == 1.0)[0]
            assert (r // 4, c // 4, b % 4) == (b // 16, (b // 4) % 4, k)
            np.testing.assert_allclose(off[b, :2], matrix(e) @ off[a, :2], atol=1e-12)
            assert off[b, 2] == off[a, 2]


def test_a_q_map_moved_as_an_image_reads_the_mapped_cell():
    """Equivariance of targets: a Q-map ``(n, n, n)`` moved as an n-channel image holds at cell ``map[a]`` what
    the original held at ``a``: what training on ``(g x, map_g[a], r)`` asks of the network."""
    group = GROUPS["d4"]
    q = torch.randn(1, 6, 6, 6)                  # (1, z, x, y)
    maps = cell_map(6, group)
    for g in range(len(group)):
        moved = transform_images(q, np.array([g]), group)[0].permute(1, 2, 0).reshape(-1)
        np.testing.assert_array_equal(moved[maps[g]].numpy(), q[0].permute(1, 2, 0).reshape(-1).numpy())


def test_plans_of_the_presets():
    """Which networks each domain's presets augment (docs/symmetry.md's table)."""
    for levels in ("L1", "L12", "L123", "small", "ideal", "large"):
        p = plan("upright", "d2", level_preset(levels))
        assert all(m is not None for pair in p.maps for m in pair)
    for levels in ("bottles", "bottles404"):
        for name in ("d2", "c4", "d4"):
            p = plan("bottles", name, level_preset(levels))
            assert [m is not None for m, _ in p.maps] == [True] * 4 and all(m is None for _, m in p.maps)
    assert angle_map(60, math.pi, GROUPS["d2"])[1].tolist() == list(range(60))   # a half turn: the same angle
    assert angle_map(45, math.pi, GROUPS["d4"]) is None and angle_map(45, math.pi, GROUPS["d2"]) is not None
    assert angle_map(60, math.pi / 2, GROUPS["d2"]) is None


def test_a_level_that_does_not_map_onto_itself_refuses_the_whole_run():
    """A level's target depends on the later levels' choices, so one non-square level or one angle grid the group
    does not shift by whole steps refuses the run (one line) instead of augmenting the levels before it."""
    lv = level_preset("L123")
    odd = dataclasses.replace(lv, levels=lv.levels[:2] + (dataclasses.replace(lv.levels[2], d=(0.0225, 0.03, 0.0225)),))
    with pytest.raises(ValueError, match=r"^symmetry=d2 cannot be served on upright: level 3's crop or sampling "):
        plan("upright", "d2", odd)
    b = level_preset("bottles")
    odd = dataclasses.replace(b, orientations=(dataclasses.replace(b.orientations[0], samples=45),))
    with pytest.raises(ValueError, match=r"^symmetry=c4 cannot be served on bottles: the angles of level 4 do not"):
        plan("bottles", "c4", odd)
    assert plan("bottles", "d2", odd).maps[3][0] is not None      # a half turn leaves 45 angles over 180 degrees


@pytest.mark.parametrize("changes, needle", [
    (dict(symmetry="d8"), "symmetry must be one of none, d2, c4, d4, got 'd8'"),
    (dict(symmetry="d4"), "symmetry=d4 cannot be served on upright: the upright hand closes along world y"),
    (dict(symmetry="c4"), "symmetry=c4 cannot be served on upright"),
    (dict(symmetry="d2", domain="sixdof", levels="sixdof"), "symmetry=d2 cannot be served on sixdof: the 6-DoF"),
    (dict(symmetry="d2", variant="lookahead", levels="lookahead"), "symmetry=d2 cannot be served on upright: variant lookahead"),
])
def test_config_refuses_what_it_cannot_serve(changes, needle):
    with pytest.raises(ValueError, match="^" + needle.replace("(", r"\(")) as e:
        TrainConfig(**changes)
    assert "\n" not in str(e.value)


def test_symmetry_is_recorded_only_where_set():
    """The default leaves ``config.json`` as it was; a set group is recorded and read back, and gets its own
    result folder."""
    from analysis.upright import variant_name
    base = preset("cpu")
    assert "symmetry" not in base.to_dict()
    c = preset("cpu", symmetry="d2")
    assert c.to_dict()["symmetry"] == "d2" and TrainConfig.from_dict(c.to_dict()) == c
    assert variant_name(base, "cpu") == "standard-L123-cpu" and variant_name(c, "cpu") == "standard-L123-d2-cpu"
    b = preset("cpu", domain="bottles", symmetry="d4")
    assert variant_name(b, "cpu") == "standard-bottles-d4-cpu"


def _records(cfg, seed=3):
    from hsa_full.agents.train import Trainer
    tr = Trainer(cfg, seed)
    tr.run()
    return tr.records, tr.agent


@pytest.mark.slow
def test_augmented_tiny_runs_are_reproducible_from_the_seed():
    """Same seed, same numbers with augmentation on (upright d2, bottles d4); the weights differ from an
    unaugmented run's, so the option does something."""
    for cfg in (preset("tiny", symmetry="d2"), preset("tiny", domain="bottles", symmetry="d4")):
        (r1, a1), (r2, _) = _records(cfg), _records(cfg)
        for k in r1:
            if not k.endswith("_time"):     # wall times
                np.testing.assert_array_equal(r1[k], r2[k], err_msg=k)
        _, a0 = _records(dataclasses.replace(cfg, symmetry="none"))
        w1 = torch.cat([p.detach().reshape(-1) for p in a1.nets[0][0].parameters()])
        w0 = torch.cat([p.detach().reshape(-1) for p in a0.nets[0][0].parameters()])
        assert not torch.equal(w0, w1)


def test_a_round_fits_each_sample_under_its_drawn_element(monkeypatch):
    """The round draws one element per sample of each augmented network, after its order, and fits the moved
    image with the mapped action: replayed by hand here, with the same draws."""
    from hsa_full.agents import agent as agent_module
    from hsa_full.agents.train import Trainer
    cfg = preset("tiny", symmetry="d2", n_episodes=8, greedy_from=8)
    tr = Trainer(cfg, 0)
    tr.play()
    seen = []
    real = agent_module.transform_images

    def spy(x, e, group):
        seen.append((x.clone(), np.array(e)))
        return real(x, e, group)
    monkeypatch.setattr(agent_module, "transform_images", spy)
    rng = np.random.default_rng(7)
    replay = tr.agent.replay[0][0]
    n = replay.prune()
    mine = np.random.default_rng(7)
    order = replay.slots(mine.permutation(n))
    want = mine.integers(4, size=min(n, 2 * cfg.batch_size))
    tr.agent.train_round(rng, tr.timers)
    x0, e0 = seen[0]
    np.testing.assert_array_equal(x0.numpy(), replay.images[order[:x0.shape[0]]].astype(np.float32))
    np.testing.assert_array_equal(e0, want[:cfg.batch_size])
    assert len(set(e0.tolist())) > 1


def test_an_augmented_run_resumes_bit_for_bit():
    """The elements come from the checkpointed shuffle stream: a resumed d4 bottles run ends where an
    uninterrupted one does."""
    from hsa_full.agents.train import Trainer
    from resume import assert_same_run, resumed
    cfg = preset("tiny", domain="bottles", symmetry="d4")
    assert_same_run(*resumed(lambda: Trainer(cfg, 3), rounds=2))


# ------------------------------------------------------------------ the bottles place networks' half turn
def _half_turn_trainer(seed=0, **changes):
    """A tiny bottles trainer with the place half turn, its lists seeded by the expert (random grasps seldom hold,
    so without it the place lists of a tiny run stay empty)."""
    from hsa_full.agents.train import Trainer
    return Trainer(preset("tiny", domain="bottles", **{"place_symmetry": "half_turn", "expert_episodes": 8, **changes}),
                   seed)


@pytest.mark.parametrize("changes, needle", [
    (dict(place_symmetry="quarter"), "place_symmetry must be one of none, half_turn, got 'quarter'"),
    (dict(place_symmetry="half_turn"),
     "place_symmetry=half_turn cannot be served on upright: it pairs place rotations"),
    (dict(place_symmetry="half_turn", variant="lookahead", levels="lookahead"),
     "place_symmetry=half_turn cannot be served on upright"),
    (dict(place_symmetry="half_turn", domain="sixdof", levels="sixdof"),
     "place_symmetry=half_turn cannot be served on sixdof: it pairs place rotations"),
])
def test_config_refuses_a_place_symmetry_it_cannot_serve(changes, needle):
    with pytest.raises(ValueError, match="^" + needle) as e:
        TrainConfig(**changes)
    assert "\n" not in str(e.value)


def test_place_symmetry_is_recorded_only_where_set():
    """Default configs are written as before; a set one is recorded, read back, and named after the group suffix;
    it goes with any ``symmetry`` of the grasp networks."""
    from analysis.upright import variant_name
    assert "place_symmetry" not in preset("cpu", domain="bottles").to_dict()
    c = preset("cpu", domain="bottles", place_symmetry="half_turn", symmetry="d4")
    assert c.to_dict()["place_symmetry"] == "half_turn" and TrainConfig.from_dict(c.to_dict()) == c
    assert variant_name(c, "cpu") == "standard-bottles-d4-halfturn-cpu"
    assert variant_name(dataclasses.replace(c, symmetry="none"), "cpu") == "standard-bottles-halfturn-cpu"


def test_place_experiences_are_flagged_by_their_stage_rotation():
    """Every level's place experience of a stage carries the stage's flag: set where it placed with rotation 0 or 2
    (the orientation level's action), clear for top-down places; grasp lists are never flagged; without the option
    nothing is flagged."""
    tr = _half_turn_trainer()
    tr.seed_with_expert()
    L = tr.levels.L
    rotations = tr.agent.replay[L][1].actions_in_order()
    want = np.isin(rotations, (0, 2))
    assert want.any() and not want.all()
    for lv in tr.agent.replay:
        np.testing.assert_array_equal(lv[1].state()["turnable"], want)
        assert not lv[0].state()["turnable"].any()
    off = _half_turn_trainer(place_symmetry="none")
    off.seed_with_expert()
    assert not any(r.state()["turnable"].any() for lv in off.agent.replay for r in lv)


def test_a_round_turns_exactly_the_flagged_samples_it_drew(monkeypatch):
    """Replayed by hand with the same draws: each place network's coins come right after its order; the samples
    turned are those with heads and a flag; a turned sample has its hand channel turned 180 degrees, its scene
    channel kept and, at the orientation level only, rotation 0 <-> 2; every other sample is left as it was."""
    from hsa_full.agents import agent as agent_module
    tr = _half_turn_trainer()
    tr.seed_with_expert()
    ag, L, bs = tr.agent, tr.levels.L, tr.cfg.batch_size
    seen = []
    real = agent_module.turn_hands

    def spy(x, a, turn, half, orientation):
        y, b = real(x, a, turn, half, orientation)
        seen.append((x.clone(), a.copy(), turn.copy(), orientation, y.clone(), b.copy()))
        return y, b
    monkeypatch.setattr(agent_module, "turn_hands", spy)
    mine = np.random.default_rng(7)
    want = []
    for lv in range(tr.levels.n_levels):
        for h in (0, 1):
            r = ag.replay[lv][h]
            n = r.prune()
            if n == 0:
                continue
            order = r.slots(mine.permutation(n))
            if h == 1:
                batches = min(-(-n // bs), tr.cfg.steps_per_round)
                coins = mine.integers(2, size=min(n, batches * bs)).astype(bool)
                want.append((lv, order, coins))
    ag.train_round(np.random.default_rng(7), tr.timers)
    assert len(seen) == len(want) == tr.levels.n_levels     # one minibatch per place network in this tiny run
    turned_any = kept_flagged = 0
    for (x, a, turn, orientation, y, b), (lv, order, coins) in zip(seen, want):
        s = order[:bs]
        r = ag.replay[lv][1]
        np.testing.assert_array_equal(turn, coins[:bs] & r.turnable[s])
        np.testing.assert_array_equal(x.numpy(), r.images[s].astype(np.float32))
        assert orientation == (lv == L)
        for i in range(len(s)):
            if turn[i]:
                np.testing.assert_array_equal(y[i, 1].numpy(), np.rot90(x[i, 1].numpy(), 2))
                np.testing.assert_array_equal(y[i, 0].numpy(), x[i, 0].numpy())
                assert b[i] == ({0: 2, 2: 0}[int(a[i])] if lv == L else a[i])
            else:
                np.testing.assert_array_equal(y[i].numpy(), x[i].numpy())
                assert b[i] == a[i]
        turned_any += int(turn.sum())
        kept_flagged += int((r.turnable[s] & ~turn).sum())
        assert not np.array_equal(y.numpy(), x.numpy()) or not turn.any()
    assert turned_any >= 4 and kept_flagged >= 4


def test_a_half_turn_run_reproduces_and_resumes_bit_for_bit():
    """Same seed, same numbers; a run resumed from a checkpoint ends where an uninterrupted one does, and one resumed
    with the flags dropped from its checkpoint does not (the flags must be saved); the place weights differ from a
    run without the option (it does something)."""
    full = _half_turn_trainer(3)
    full.run()
    again = _half_turn_trainer(3)
    again.run()
    for k in full.records:
        if not k.endswith("_time"):
            np.testing.assert_array_equal(full.records[k], again.records[k], err_msg=k)
    part = _half_turn_trainer(3)
    part.run(max_rounds=2)
    state = {k: np.array(v, copy=True) for k, v in part.state().items()}
    a = full.agent.state()

    def resumed(state):
        cont = _half_turn_trainer(3)
        cont.load(state)
        cont.run()
        return cont.agent.state()
    b = resumed(state)
    assert all(np.array_equal(a[k], b[k]) for k in a)
    flagless = resumed({k: v for k, v in state.items() if not k.endswith("/turnable")})
    assert not all(np.array_equal(a[k], flagless[k]) for k in a if k.startswith("net/"))
    off = _half_turn_trainer(3, place_symmetry="none")
    off.run()
    o = off.agent.state()
    assert not all(np.array_equal(a[k], o[k]) for k in a if k.startswith("net/") and "h1/" in k)
