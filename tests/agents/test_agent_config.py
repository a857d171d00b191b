"""Training presets and config validation; the replay list's FIFO rules."""
import dataclasses

import numpy as np
import pytest

from hsa_full.agents.config import CPU_CHANGES, PRESET_NAMES, TrainConfig, preset
from hsa_full.agents.replay import Replay


def test_paper_preset_is_the_published_protocol():
    c = preset("paper")
    assert (c.n_episodes, c.greedy_from, c.train_every, c.max_experiences) == (80_000, 75_000, 1_000, 50_000)
    assert (c.batch_size, c.steps_per_round, c.lr, c.weight_decay, c.eps_min) == (64, 0, 1e-4, 1e-4, 0.04)
    assert (c.width, c.n_scenes, c.levels, c.variant) == (1.0, 1, "L123", "standard")
    look = preset("paper", variant="lookahead")
    assert (look.levels, look.weight_decay) == ("lookahead", 1.5e-4)
    lv = look.hsa_levels()
    assert lv.variant == "lookahead" and lv.levels[0].z[0] == 0.9


def test_cpu_changes_list_every_field_that_differs_from_paper():
    paper, cpu = preset("paper"), preset("cpu")
    differ = {f.name for f in dataclasses.fields(TrainConfig) if getattr(paper, f.name) != getattr(cpu, f.name)}
    assert differ == set(CPU_CHANGES)


@pytest.mark.parametrize("levels,grid,outputs", [("L1", (), [64**3]), ("L12", (), [64, 4096]),
                                                 ("L123", (), [64] * 3), ("deictic", (8,), [512])])
def test_levels_and_outputs(levels, grid, outputs):
    variant = "deictic" if levels == "deictic" else "standard"
    lv = preset("cpu", levels=levels, grid=grid, variant=variant).hsa_levels()
    assert [lv.n_cells(i) for i in range(lv.L)] == outputs


@pytest.mark.parametrize("changes,needle", [
    (dict(levels="L123", grid=(4, 4)), "grid has 2 entries for the 3 levels"),
    (dict(levels="L1", grid=(6,)), "do not match the Q-map CNN"),
    (dict(levels="L12", grid=(4, 12)), "do not match"),
    (dict(max_experiences=-5), "max_experiences must be an integer >= 1"),
    (dict(n_episodes=0), "n_episodes must be an integer >= 1"),
    (dict(steps_per_round=-1), "steps_per_round must be an integer >= 0"),
    (dict(batch_size=0), "batch_size"),
    (dict(lr=-1e-3), "lr must be a positive number"),
    (dict(eps_min=1.5), "eps_min"),
    (dict(eps_decay=(100,)), "eps_decay must be two integers"),
    (dict(eps_decay=(-1, 100)), "eps_decay must be two integers"),
    (dict(eps_decay=(0, 2.5)), "eps_decay must be two integers"),
    (dict(eps_successes=(0, -2)), "eps_successes must be two integers >= 0 .* 0 = off"),
    (dict(head_kernel=(2, 11)), "head_kernel applies to the bottles and sixdof networks"),
    (dict(head_kernel=(0, 11)), r"head_kernel must be two integers >= 1 \(grasp, place\)"),
    (dict(levels="L4"), "unknown HSA level preset"),
    (dict(variant="mapping"), "variant must be one of"),
    (dict(variant="lookahead", levels="L1"), "one-level lookahead is variant deictic"),
    (dict(train_every=75), "multiple of n_scenes"),
    (dict(greedy_from=10**6), "beyond n_episodes"),
    (dict(world="mars"), "world must be one of"),
    (dict(precision="fp8"), "precision must be one of"),
    (dict(world_settings=("n_pegs=0",)), "n_pegs must be an integer >= 1"),
])
def test_bad_configs_raise_one_line_value_errors(changes, needle):
    with pytest.raises(ValueError, match=needle) as e:
        preset("cpu", **changes)
    assert "\n" not in str(e.value)


def test_unknown_preset():
    with pytest.raises(ValueError, match="unknown preset 'fast'; choose one of paper, cpu, tiny"):
        preset("fast")
    assert PRESET_NAMES == ("paper", "cpu", "tiny")


def test_config_round_trips_through_a_dict():
    c = preset("cpu", variant="deictic", grid=(8,))
    assert (c.levels, c.weight_decay) == ("deictic", 1.5e-4)   # the lookahead critic's protocol
    assert TrainConfig.from_dict(c.to_dict()) == c
    with pytest.raises(ValueError, match="unknown config fields: colour"):
        TrainConfig.from_dict({**c.to_dict(), "colour": 1})


def test_replay_is_fifo_pruned_only_when_asked():
    r = Replay(capacity=6, max_experiences=4, channels=2, image_px=3)
    for k in range(3):  # 3 batches of 2: the ring wraps
        imgs = np.full((2, 2, 3, 3), k, np.float32)
        s = r.add(imgs, np.array([2 * k, 2 * k + 1]))
        r.set_targets(s, [k, -k])
        if k == 1:
            assert r.prune() == 4 and len(r) == 4
    assert len(r) == 6 and r.prune() == 4
    assert r.actions_in_order().tolist() == [2, 3, 4, 5]
    st = r.state()
    assert st["targets"].tolist() == [1, -1, 2, -2] and st["images"][:, 0, 0, 0].tolist() == [1, 1, 2, 2]
    with pytest.raises(RuntimeError, match="overflow"):
        r.add(np.zeros((3, 2, 3, 3), np.float32), np.zeros(3, np.int64))
    q = Replay(capacity=6, max_experiences=4, channels=2, image_px=3)
    q.load(st)
    assert all(np.array_equal(q.state()[k], st[k]) for k in st)


def test_replay_state_is_views_of_the_compacted_ring_in_logical_order():
    r = Replay(capacity=5, max_experiences=3, channels=1, image_px=2)
    for k in range(3):   # slots 0-1, 2-3, 4-0: after the prunes the kept three wrap (slots 3, 4, 0)
        s = r.add(np.full((2, 1, 2, 2), k, np.float32), np.array([2 * k, 2 * k + 1]))
        r.set_targets(s, [k, k])
        r.prune()
    assert r.start == 3 and r.actions_in_order().tolist() == [3, 4, 5]
    st = r.state()
    assert r.start == 0 and st["actions"].tolist() == [3, 4, 5] and st["images"][:, 0, 0, 0].tolist() == [1, 2, 2]
    assert all(np.shares_memory(st[k], getattr(r, k)) for k in st)   # no copy of the lists for a checkpoint
    s = r.add(np.full((2, 1, 2, 2), 9, np.float32), np.array([6, 7]))   # the compacted ring goes on as before
    assert s.tolist() == [3, 4] and r.prune() == 3 and r.actions_in_order().tolist() == [5, 6, 7]
