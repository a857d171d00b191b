"""Tabular learners: the world they act in is the theory core's, the updates are the protocol's,
and the learned greedy policy is optimal where exact Q* says so."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from analysis.tabular import approach_to_optimum
from hsa_theory.envs import GroundEnv, HSAEnv
from hsa_theory.grid import HAND, Grid
from hsa_theory.learners import TabularConfig, TabularLearner, initial_value
from hsa_theory.sensors import cell_code, full_masks, octant_code, reduced_masks
from hsa_theory.world import hsa_step, sample_initial

CONFIGS = [dict(variant="standard", sensor="reduced"), dict(variant="standard", sensor="full"),
           dict(variant="standard", sensor="faulty"), dict(variant="lookahead"), dict(variant="deictic"),
           dict(variant="ground")]


def _masks_by_definition(pegs, disks, level, prefix, L):
    """The paper's four grids, straight from their definitions, cell by cell."""
    per = 8 ** (L - level)
    out = [0, 0, 0, 0]
    for a in range(8):
        cells = range((prefix * 8 + a) * per, (prefix * 8 + a + 1) * per)
        pegs_here = [c for c in cells if c in pegs]
        disks_here = [c for c in cells if c in disks]
        bits = (any(c not in disks for c in pegs_here), any(c not in pegs for c in disks_here),
                any(c in disks for c in pegs_here), len(set(pegs_here) | set(disks_here)) < per)
        for i, b in enumerate(bits):
            out[i] |= int(b) << a
    return tuple(out)


@settings(max_examples=200)
@given(st.sampled_from([(2, 1), (2, 3), (2, 4), (4, 2), (4, 4), (4, 8), (8, 3)]), st.integers(0, 2**32 - 1),
       st.integers(0, 12))
def test_full_masks_match_their_definition(size, seed, moves):
    """Includes sizes where octants are small enough to be full (the counting path)."""
    m, n = size
    g = Grid(m, n)
    rng = np.random.default_rng(seed)
    pegs, disks = np.empty(n, np.int64), np.empty(n, np.int64)
    sample_initial(rng, g.n_cells, pegs, disks)
    t, level, prefix = 0, 1, 0
    for _ in range(moves):   # wander, so that pegs get held and placed
        _, t, level, prefix = hsa_step(pegs, disks, t, level, prefix, int(rng.integers(8)), g.L)
    for lv in range(1, g.L + 1):
        for p in {0, int(rng.integers(8 ** (lv - 1)))}:
            got = full_masks(pegs, disks, lv, p, g.L)
            assert got == _masks_by_definition(list(pegs), list(disks), lv, p, g.L)


@pytest.mark.parametrize("kw", CONFIGS, ids=lambda kw: "-".join(kw.values()))
@pytest.mark.parametrize("m,n,tmax", [(4, 2, None), (2, 1, 20)])
def test_traced_episodes_replay_in_the_gymnasium_envs(kw, m, n, tmax):
    """The learners' world is the kernels' world: every traced action, replayed in the
    environment from the traced initial scene, gives the traced rewards (at the paper's horizon
    and at a longer one, past what the ground keys' cell bits alone could hold)."""
    cfg = TabularConfig(**kw, m=m, n=n, episodes=300, epsilon=0.3, tmax=tmax)
    lr = TabularLearner(cfg, seed=11)
    log, tr = lr.run(trace=True)
    env = HSAEnv(m=m, n=n, tmax=tmax) if cfg.variant in ("standard", "lookahead") else GroundEnv(m=m, n=n, tmax=tmax)
    per = (tmax or 2 * n) * (Grid(m, n).L if cfg.variant in ("standard", "lookahead") else 1)
    assert tr.actions.shape[1] == lr.decisions_per_episode == per
    env.reset(seed=0)
    for ep in range(cfg.episodes):
        env.pegs[:], env.disks[:] = tr.pegs[ep], tr.disks[ep]
        env.t, env.level, env.prefix = 0, 1, 0
        rewards = []
        for a in tr.actions[ep]:
            _, r, terminated, _, _ = env.step(int(a))
            rewards.append(r)
        assert terminated
        assert rewards == tr.rewards[ep].tolist()
        assert sum(rewards) == log.returns[ep]
        assert int(np.isin(env.pegs[env.pegs != HAND], env.disks).sum()) == log.placed[ep]


def _replay_states(grid, tr, ep):
    """Augmented states ``(pegs, disks, t, level, prefix)`` before each decision of a traced episode."""
    pegs, disks = tr.pegs[ep].copy(), tr.disks[ep].copy()
    t, level, prefix = 0, 1, 0
    out = []
    for a in tr.actions[ep]:
        out.append((pegs.copy(), disks.copy(), t, level, prefix))
        _, t, level, prefix = hsa_step(pegs, disks, t, level, prefix, int(a), grid.L)
    return out


@pytest.mark.parametrize("learner", ["sarsa", "qlearning", "mc"])
def test_first_episode_updates_follow_the_protocol(learner):
    """After one episode from empty tables every visited entry moved once, by alpha, from the
    optimistic ceil((tmax - t)/2) towards its target: reward + (optimistic) next value for the
    TD learners with 0 after the last stage, the return from that decision for MC."""
    g = Grid(4, 2)
    cfg = TabularConfig(learner=learner, sensor="full", m=4, n=2, episodes=1, alpha=0.25)
    lr = TabularLearner(cfg, seed=5)
    log, tr = lr.run(trace=True)
    states = _replay_states(g, tr, 0)
    v0 = [initial_value(s[2], g.tmax) for s in states] + [0.0]
    rew = tr.rewards[0].astype(float)
    for k, (pegs, disks, t, level, prefix) in enumerate(states):
        if learner == "mc":
            target = rew[k:].sum()
        else:
            target = rew[k] + v0[k + 1]
        expect = v0[k] + 0.25 * (target - v0[k])
        vals = lr.action_values(pegs, disks, t, level, prefix)
        assert vals[tr.actions[0, k]] == pytest.approx(expect)
        others = np.delete(vals, tr.actions[0, k])
        assert (others == v0[k]).all()
    assert log.entries_updated[0] == len(states) == 8          # 4 stages x 2 levels, all distinct
    assert log.entries_inserted[0] == 8 * lr.n_states == 64


def test_sarsa_and_qlearning_agree_when_greedy_and_differ_when_exploring():
    def run(learner, eps):
        lr = TabularLearner(TabularConfig(learner=learner, m=4, n=2, episodes=3000, epsilon=eps), seed=3)
        return lr.run().returns
    assert np.array_equal(run("sarsa", 0.0), run("qlearning", 0.0))
    assert not np.array_equal(run("sarsa", 0.2), run("qlearning", 0.2))


@pytest.mark.parametrize("kw", CONFIGS, ids=lambda kw: "-".join(kw.values()))
def test_same_seed_same_bits_whatever_the_chunking(kw):
    cfg = TabularConfig(**kw, m=4, n=2, episodes=2000)
    a = TabularLearner(cfg, seed=9).run()
    lr = TabularLearner(cfg, seed=9)
    parts = [lr.run(700, chunk=123), lr.run(1300, chunk=1000)]
    for name, col in a.columns().items():
        assert np.array_equal(col, np.concatenate([p.columns()[name] for p in parts])), name
    _, tr9 = TabularLearner(cfg, seed=9).run(50, trace=True)
    _, tr10 = TabularLearner(cfg, seed=10).run(50, trace=True)
    assert not np.array_equal(tr9.pegs, tr10.pegs)


def test_tables_grow_without_changing_results():
    """m=16 standard HSA outgrows the initial table many times over."""
    cfg = TabularConfig(episodes=20_000)
    lr = TabularLearner(cfg, seed=1)
    log = lr.run()
    assert lr.n_states > 2 * 16384
    again = TabularLearner(cfg, seed=1).run(chunk=20_000)
    assert np.array_equal(log.entries_inserted, again.entries_inserted)


@pytest.mark.parametrize("kw,episodes,floor", [(dict(variant="standard"), 30_000, 0.95),
                                               (dict(variant="lookahead"), 2_000, 0.99),
                                               (dict(variant="deictic"), 2_000, 0.99),
                                               (dict(variant="ground", m=2), 20_000, 0.99)])
def test_learning_curves_start_low_and_end_near_the_optimum(kw, episodes, floor):
    cfg = TabularConfig(**{"m": 4, "n": 1, **kw}, episodes=episodes)
    log = TabularLearner(cfg, seed=0).run()
    assert log.placed[-500:].mean() >= floor
    if cfg.variant == "standard":   # optimism first: nothing placed while exploring
        assert log.placed[:200].mean() < 0.05


def test_entry_counts():
    for kw in CONFIGS:
        cfg = TabularConfig(**kw, m=4, n=2, episodes=500)
        lr = TabularLearner(cfg, seed=2)
        log = lr.run()
        assert (np.diff(log.entries_updated) >= 0).all() and (np.diff(log.entries_inserted) >= 0).all()
        assert log.entries_updated[-1] <= log.entries_inserted[-1]
        width = {"standard": 8, "lookahead": 4, "deictic": 4}.get(cfg.variant)
        if cfg.variant == "standard":
            assert log.entries_inserted[-1] == 8 * lr.n_states
        elif cfg.variant == "ground":
            assert log.entries_inserted[-1] == 64 * lr.n_states
        else:
            assert log.entries_inserted[-1] <= width * lr.n_states


@pytest.mark.parametrize("variant", ["lookahead", "deictic"])
def test_coded_variants_score_actions_by_their_code(variant):
    """Lookahead scores an octant by its two reduced bits, deictic a cell by its cell_code: cells
    (octants) with equal codes have equal values, and after learning codes differ in value."""
    g = Grid(4, 2)
    lr = TabularLearner(TabularConfig(variant=variant, m=4, n=2, episodes=2000), seed=4)
    lr.run()
    rng = np.random.default_rng(0)
    distinct = 0
    for _ in range(30):
        pegs, disks = np.empty(2, np.int64), np.empty(2, np.int64)
        sample_initial(rng, g.n_cells, pegs, disks)
        if variant == "lookahead":
            gp, gd = reduced_masks(pegs, disks, 1, 0, g.L)
            codes = [octant_code(gp, gd, a) for a in range(8)]
        else:
            codes = [cell_code(pegs, disks, c) for c in range(g.n_cells)]
        vals = lr.action_values(pegs, disks, 0)
        by_code = {}
        for c, v in zip(codes, vals):
            assert by_code.setdefault(c, v) == v
        distinct += len(set(by_code.values())) > 1
    assert distinct > 0


@pytest.mark.parametrize("m,n", [(4, 1), (2, 2)])
def test_learned_greedy_policy_is_optimal_on_the_states_it_visits(m, n):
    """Full sensor: after training, every greedy action of every state a greedy rollout visits is
    optimal by the exact Q*, with the value Q*.  Early on they are not (the check can fail)."""
    early, late = approach_to_optimum(m, n, [1000, 30_000])
    assert early["optimal_share"] < 0.9 and early["max_abs_error"] > 0
    assert late["optimal_share"] == 1.0 and late["max_abs_error"] == 0.0
    assert late["decisions"] == 100 * Grid(m, n).tmax * Grid(m, n).L


@pytest.mark.parametrize("kw,msg", [(dict(variant="tabular"), "unknown variant"),
                                    (dict(sensor="perfect"), "unknown sensor"),
                                    (dict(variant="lookahead", sensor="full"), "standard' only"),
                                    (dict(learner="td"), "unknown learner"), (dict(episodes=0), "episodes"),
                                    (dict(alpha=0.0), "alpha"), (dict(alpha=1.5), "alpha"),
                                    (dict(epsilon=-0.1), "epsilon"), (dict(m=6), "power of two")])
def test_config_rejects_bad_values(kw, msg):
    with pytest.raises(ValueError, match=msg):
        TabularConfig(**kw)


def test_config_names():
    assert TabularConfig().name == "standard-reduced-sarsa"
    assert TabularConfig(variant="deictic", learner="mc").name == "deictic-mc"


def test_config_horizon_other_than_the_papers_is_named_and_recorded():
    paper = TabularConfig(m=4, n=2, tmax=4)   # 2n: the paper's, spelled one way
    assert paper.tmax is None and paper == TabularConfig(m=4, n=2) and "tmax" not in paper.to_dict()
    longer = TabularConfig(m=4, n=2, tmax=7)
    assert longer.name == "standard-reduced-sarsa-tmax7" and longer.to_dict()["tmax"] == 7
    assert TabularConfig(**longer.to_dict()) == longer and longer.grid.tmax == 7
    with pytest.raises(ValueError, match="tmax"):
        TabularConfig(tmax=0)


@pytest.mark.parametrize("kw", CONFIGS, ids=lambda kw: "-".join(kw.values()))
def test_action_values_read_what_the_learning_kernel_chooses_from(kw):
    """``action_values`` (``_episodes`` with ``peek``) keys states and reads values as learning does: on a
    trained table, every decision of a greedy episode takes a maximum of ``action_values`` at its state
    (within an episode no state's entries change before it is visited: each decision has its own t, level)."""
    import copy

    from hsa_theory.world import move_effect
    g = Grid(2, 1) if kw["variant"] == "ground" else Grid(4, 2)   # ground states recur on the small grid
    lr = TabularLearner(TabularConfig(**kw, m=g.m, n=g.n, episodes=400), seed=4)
    lr.run()
    informative = 0
    for _ in range(30):
        before = copy.deepcopy(lr)
        _, tr = lr.run(1, trace=True)
        if kw["variant"] in ("standard", "lookahead"):
            states = _replay_states(g, tr, 0)
        else:   # one decision per overt stage: the cell
            pegs, disks, states = tr.pegs[0].copy(), tr.disks[0].copy(), []
            for t, a in enumerate(tr.actions[0]):
                states.append((pegs.copy(), disks.copy(), t, 1, 0))
                move_effect(pegs, disks, int(a))
        for k, (pegs, disks, t, level, prefix) in enumerate(states):
            vals = before.action_values(pegs, disks, t, level, prefix)
            assert vals[tr.actions[0, k]] == vals.max()
            informative += int((vals < vals.max()).any())
    assert informative > 0   # not only ties: the values told the actions apart


@pytest.mark.parametrize("kw", CONFIGS, ids=lambda kw: "-".join(kw.values()))
def test_action_values_change_nothing(kw):
    """Reading values goes through the learning kernel (``peek``) but leaves every table, counter and
    the generator as they were, so a run with reads in between gives the same bits as one without."""
    g = Grid(4, 2)
    a, b = (TabularLearner(TabularConfig(**kw, m=g.m, n=g.n, episodes=300), seed=2) for _ in range(2))
    a.run(), b.run()
    rng = np.random.default_rng(0)
    for _ in range(50):   # seen and unseen states alike
        pegs, disks = rng.choice(g.n_cells, g.n, replace=False), rng.choice(g.n_cells, g.n, replace=False)
        vals = a.action_values(pegs, disks, int(rng.integers(g.tmax)), int(rng.integers(1, g.L + 1)), 0)
        assert vals.shape == (8 if kw["variant"] in ("standard", "lookahead") else g.n_cells,)
    for x, y in zip(a._tables, b._tables):
        np.testing.assert_array_equal(x, y)
    la, lb = a.run(200), b.run(200)
    np.testing.assert_array_equal(la.returns, lb.returns)
    np.testing.assert_array_equal(la.entries_inserted, lb.entries_inserted)


def test_action_values_refuse_a_stage_outside_the_episode():
    lr = TabularLearner(TabularConfig(m=4, n=1, episodes=10), seed=0)
    with pytest.raises(ValueError, match=r"t must be in \[0, 2\)"):
        lr.action_values([0], [1], 2)
