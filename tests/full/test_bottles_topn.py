"""Top-n sampling over the bottles levels (orientation included), the arm's reachability rules at their
boundaries, the top-n study and its script, on a tiny trained run."""
from __future__ import annotations

import doctest
import json
import math

import numpy as np
import pytest
import torch

from analysis.bottles import PAPER_UR5, check_counts, play_topn, topn_study
from analysis.upright import load_trained, train_realization
from hsa_full.agents.agent import GRASP, PLACE, Q_RANGE, Agent, Timers
from hsa_full.agents.config import preset
from hsa_full.agents.train import Trainer
from hsa_full.core.rotations import rx, ry, rz
from hsa_full.bottles.config import BottlesConfig
from hsa_full.bottles.reach import Reach
from hsa_full.objects.footprints import box_corners
from hsa_full.bottles.world import PLACE_ROTATIONS, BottlesBatch
from investigations import bottles_topn

torch.set_num_threads(1)
BOTTLE, COASTER, COASTER2 = 0, 4, 5          # objects of a set of size 4 (tests/full/test_bottles_world.py)
EVERYWHERE = Reach(r_min=0.0, r_max=10.0, z_min=-1.0, z_max=10.0, side_angle_deg=180.0, p_fail=0.0)


@pytest.fixture(scope="module")
def trainer():
    tr = Trainer(preset("tiny", domain="bottles"), 0)
    tr.world.reset(np.random.default_rng(0))
    return tr


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    d = tmp_path_factory.mktemp("topn") / "r"
    train_realization(preset("tiny", domain="bottles"), 0, d)
    return d


def _inputs(world, scene, focus, z, channels):
    x = np.empty((1, len(channels), 48, 48), np.float32)
    for i, c in enumerate(channels):
        x[:, i] = world.render(np.array([scene]), np.asarray(focus)[None], z)[0] if c == 0 else world.images[scene, c]
    return x


def _path_scores(agent, world, scene, path, h):
    """(p_L, Q_L) of one action path, recomputed level by level from the world's renders."""
    lv, f, p, q = agent.levels, np.array(agent.levels.centre), 1.0, None
    q_min, q_max = Q_RANGE[h]
    for level, a in enumerate(path):
        z = lv.levels[level].z if level < lv.L else lv.orientations[0].z
        q = float(agent.q_values(level, h, _inputs(world, scene, f, z, agent.channels[h]))[0, a])
        p *= float(np.clip((q - q_min) / (q_max - q_min), 0, 1))
        if level < lv.L:
            f = f + lv.offsets(level)[a]
    return p, q


def _check_entries(agent, world, scene, top, n, h, rank):
    lv = agent.levels
    assert len(top) == n
    n_orient = lv.orientations[0].n_actions(bool(h))
    assert n_orient == (60 if h == GRASP else 3)
    ps, qs = [], []
    for pos, k, p, path in top:
        assert len(path) == lv.n_levels and path[-1] == k and 0 <= k < n_orient
        assert np.array_equal(pos, lv.leaf_position(path[:lv.L]))          # on the world's lattice
        assert 0.0 <= p <= 1.0
        p_ref, q_ref = _path_scores(agent, world, scene, path, h)
        assert p == pytest.approx(p_ref, rel=1e-4, abs=1e-7)
        ps.append(p)
        qs.append(q_ref)
    key = ps if rank == "p" else qs
    assert all(a >= b - 1e-6 for a, b in zip(key, key[1:])), key
    assert len({path for _, _, _, path in top}) == n                          # distinct action paths


# ---------------------------------------------------------------------------------------- top_n
@pytest.mark.parametrize("rank", ["p", "q"])
def test_top_n_grasp_stage_over_positions_and_60_angles(trainer, rank):
    w, ag = trainer.world, trainer.agent
    assert not w.holding[1]
    _check_entries(ag, w, 1, ag.top_n(w, 1, 6, rank), 6, GRASP, rank)


def test_top_n_of_one_by_q_is_the_greedy_descent(trainer):
    tr = Trainer(preset("tiny", domain="bottles"), 0)
    w, ag = tr.world, tr.agent
    w.reset(np.random.default_rng(3))
    top = {s: ag.top_n(w, s, 1, "q")[0] for s in range(w.n_scenes)}
    paths = []
    for level in range(tr.levels.n_levels):
        a, _ = ag.decide(w, np.zeros(w.n_scenes, bool), np.zeros(w.n_scenes, np.int64), Timers())
        paths.append(a.copy())
        if level < tr.levels.L:
            w.advance(a)
            w.observe()
    for s in range(w.n_scenes):
        assert top[s][3] == tuple(int(p[s]) for p in paths)
        assert np.array_equal(top[s][0], w.focus[s])


def _lying(psi, w, k=BOTTLE):
    R = rz(psi) @ ry(math.pi / 2)
    z = -(box_corners(w.objects.bbox[k]) @ R.T)[:, 2].min()
    return R, np.array([0.0, 0.0, z])


def _holding_world(levels):
    """One scene holding a lying bottle after a grasp known to succeed (tests/full/test_bottles_world.py)."""
    w = BottlesBatch(1, levels, BottlesConfig(set_size=4))
    psi = 0.3
    slots = [(BOTTLE, *_lying(psi, w)), (1, np.eye(3), [-0.15, -0.15, 0.0931])]
    for k, xy in ((COASTER, (0.1, 0.1)), (COASTER2, (-0.1, 0.1))):
        slots.append((k, np.eye(3), [xy[0], xy[1], -w.objects.bbox[k, 2, 0]]))
    w.arrange(0, slots)
    R, p = _lying(psi, w)
    q = p - 0.03 * R[:, 2]
    assert w.grasp(0, psi, [q[0], q[1], max(q[2] + 0.005, 0.0395)]) == 1.0 and w.holding[0]
    w.observe()
    return w


@pytest.mark.parametrize("rank", ["p", "q"])
def test_top_n_place_stage_chooses_among_the_3_place_rotations(trainer, rank):
    w = _holding_world(trainer.levels)
    assert w.images[0, 1].max() > 0                     # the place networks' second channel
    _check_entries(trainer.agent, w, 0, trainer.agent.top_n(w, 0, 5, rank), 5, PLACE, rank)


def test_top_n_refuses_bad_arguments(trainer):
    with pytest.raises(ValueError, match="n must be >= 1"):
        trainer.agent.top_n(trainer.world, 0, 0)
    with pytest.raises(ValueError, match="rank must be"):
        trainer.agent.top_n(trainer.world, 0, 3, rank="Q")


def test_upright_top_n_doctest_is_unchanged_and_passes():
    doc = Agent.top_n.__doc__
    assert (">>> tr = Trainer(preset(\"tiny\"), 0); tr.world.reset(np.random.default_rng(0))\n"
            "        >>> top = tr.agent.top_n(tr.world, scene=0, n=3)\n"
            "        >>> len(top), len(top[0][2]), top[0][1] >= top[1][1] >= top[2][1]\n"
            "        (3, 3, True)") in doc
    import hsa_full.agents.agent as mod
    test = doctest.DocTestFinder().find(Agent.top_n, "top_n", globs=vars(mod).copy())[0]
    runner = doctest.DocTestRunner()
    runner.run(test)
    assert tuple(runner.summarize(verbose=False)) == (0, 5)


# ---------------------------------------------------------------------------------------- reach
DOWN, SIDE = np.eye(3), PLACE_ROTATIONS[0]


def _at(r, phi_deg, z=0.1, base=(0.0, -0.45)):
    phi = math.radians(phi_deg)
    return [base[0] + r * math.cos(phi), base[1] + r * math.sin(phi), z]


def test_reach_distance_and_height_limits():
    r = Reach(p_fail=0.0)
    assert r.base_xy == (0.0, -0.45) and r.r_max == pytest.approx(0.85 - 0.135)
    for rot in (DOWN, rz(1.0), PLACE_ROTATIONS[1]):
        assert r.rule(_at(r.r_min + 1e-6, 90), rot) == "" and r.rule(_at(r.r_min - 1e-6, 90), rot) == "near"
        assert r.rule(_at(r.r_max - 1e-6, 60), rot) == "" and r.rule(_at(r.r_max + 1e-6, 60), rot) == "far"
        assert r.rule(_at(0.5, 90, r.z_min - 1e-6), rot) == "height" and r.rule(_at(0.5, 90, r.z_min), rot) == ""
        assert r.rule(_at(0.5, 90, r.z_max + 1e-6), rot) == "height"
    # the whole workspace is within reach top-down except a thin strip nearest the base
    assert r.rule([0.18, 0.18, 0.1], DOWN) == r.rule([-0.18, -0.18, 0.1], DOWN) == ""
    assert r.rule([0.0, -0.16, 0.1], DOWN) == "near"
    moved = Reach(base_xy=(0.5, 0.0), p_fail=0.0)
    assert moved.rule([0.5 - moved.r_min - 1e-6, 0.0, 0.1], DOWN) == "" and moved.rule([0.21, 0.0, 0.1], DOWN) == "near"


def test_reach_approach_rules():
    r = Reach(p_fail=0.0)
    for side in (PLACE_ROTATIONS[0], PLACE_ROTATIONS[2]):       # both approach along +x
        assert np.allclose(-side[:, 2], [1, 0, 0])
        assert r.rule(_at(0.5, r.side_angle_deg - 0.01), side) == ""
        assert r.rule(_at(0.5, r.side_angle_deg + 0.01), side) == "approach"
        assert r.rule(_at(0.5, -(r.side_angle_deg - 0.01)), side) == ""          # either side of the radial
        assert r.rule(_at(0.5, 0.0), side) == ""                                # pointing straight away
        assert r.rule(_at(0.5, 179.0), side) == "approach"                      # straight back at the base
    for down in (DOWN, rz(2.5), PLACE_ROTATIONS[1]):
        assert r.rule(_at(0.5, 179.0), down) == ""                              # top-down: always
    up = rx(math.pi)                                                       # approach from below
    assert r.rule(_at(0.5, 90.0), up) == "approach"
    tilted = ry(math.radians(-60))             # approach along +x, 30 degrees below the horizontal
    assert np.allclose(-tilted[:, 2], [math.cos(math.radians(30)), 0, -0.5])
    assert r.rule(_at(0.5, 30.0), tilted) == "" and r.rule(_at(0.5, 120.0), tilted) == "approach"


def test_reach_planning_failures():
    never_fail, always_fail = Reach(p_fail=0.0), Reach(p_fail=1.0)
    rng = np.random.default_rng(1)
    state = rng.bit_generator.state
    assert all(never_fail.reachable(_at(0.5, 90), DOWN, rng) for _ in range(200))
    assert rng.bit_generator.state == state                                     # nothing drawn
    assert not any(always_fail.reachable(_at(0.5, 90), DOWN, rng) for _ in range(200))
    assert always_fail.check(_at(0.5, 90), DOWN, rng) == "planning"
    assert always_fail.check(_at(0.1, 90), DOWN, rng) == "near"                 # geometry first
    r = Reach()
    draws = [r.reachable(_at(0.5, 90), DOWN, np.random.default_rng(7)) for _ in range(3)]
    assert len(set(draws)) == 1                                                 # seeded
    rng = np.random.default_rng(2)
    fails = sum(not r.reachable(_at(0.5, 90), DOWN, rng) for _ in range(4000))
    assert 0.08 < fails / 4000 < 0.12
    with pytest.raises(ValueError, match="numpy Generator"):
        r.reachable(_at(0.5, 90), DOWN, 3)
    with pytest.raises(ValueError, match="a pose is"):
        r.rule([0, 0], DOWN)


@pytest.mark.parametrize("kw", [dict(r_min=-0.1), dict(r_min=0.8), dict(r_max=float("inf")), dict(z_min=1.0, z_max=0.5),
                                dict(side_angle_deg=181.0), dict(p_fail=1.5), dict(p_fail=float("nan")),
                                dict(base_xy=(0.0,)), dict(base_xy=(0.0, float("nan"))), dict(r_max="far")])
def test_reach_refuses_bad_fields_in_one_line(kw):
    with pytest.raises(ValueError) as e:
        Reach(**kw)
    assert "\n" not in str(e.value)


# ---------------------------------------------------------------------------------------- the study
def test_topn_study_counts_are_consistent(run):
    r = topn_study(run, ns=(1, 5), episodes=4)
    assert [(c["n"], c["rank"]) for c in r["configurations"]] == [(1, "p"), (5, "p"), (1, "q"), (5, "q")]
    for c in r["configurations"]:
        assert check_counts(c) == [], c
        assert c["stages"] == 16 and c["episodes"] == 4 and c["tmax"] == 4
        for key in ("grasp_success_rate", "place_success_rate", "task_success_rate", "stage_failure_fraction"):
            assert c[key] is None or 0.0 <= c[key] <= 1.0
        assert c["task_successes"] == sum(p == 2 for p in c["placed_per_episode"])
        assert c["grasped"]["mean"] == pytest.approx(np.mean(c["grasped_per_episode"]))
        assert sum(c["rejected_poses"].values()) >= c["unreachable_stages"]
    assert r["ur5_setting"] == {"n": 5, "rank": "p"} and r["paper"] is PAPER_UR5
    assert [row[""] for row in r["ur5_table"]][:3] == ["Attempts", "Success rate", "Number of objects (+- sigma)"]
    assert r["ur5_table"][0]["paper Grasp"] == "60" and r["ur5_table"][2]["paper Place"] == "1.67 +- 0.48"
    again = topn_study(run, ns=(5,), episodes=4, rank="q")["configurations"][0]     # seeded: the same play
    assert {**again, "seconds": 0} == {**r["configurations"][3], "seconds": 0}
    with pytest.raises(ValueError, match="rank"):
        topn_study(run, ns=(1,), episodes=1, rank="pq")
    with pytest.raises(ValueError, match="ns must be"):
        topn_study(run, ns=(0,), episodes=1)


def test_unreachable_stages_do_nothing_and_reachable_play_is_greedy_play(run):
    cfg, tr, _, _ = load_trained(run)
    levels, wcfg = cfg.hsa_levels(), cfg.world_config()
    w = BottlesBatch(4, levels, wcfg)
    c = play_topn(tr.agent, w, 3, "p", Reach(p_fail=1.0), np.random.default_rng(5), np.random.default_rng(0))
    assert c["unreachable_stages"] == c["stages"] == 16 and c["grasp_attempts"] == c["place_attempts"] == 0
    assert w.t.tolist() == [4] * 4 and w.grasped.tolist() == [0] * 4 and c["return"]["mean"] == 0.0
    # with every pose reachable, the top pose by raw Q is the greedy action: the same episodes as world.advance
    c = play_topn(tr.agent, w, 1, "q", EVERYWHERE, np.random.default_rng(5), np.random.default_rng(0))
    g = BottlesBatch(4, levels, wcfg)
    g.reset(np.random.default_rng(5))
    ret = np.zeros(4)
    for _ in range(wcfg.tmax):
        for _level in range(levels.n_levels):
            a, _ = tr.agent.decide(g, np.zeros(4, bool), np.zeros(4, np.int64), Timers())
            ret += g.step(a)
    assert c["grasped_per_episode"] == g.grasped.tolist() and c["placed_per_episode"] == g.placed().tolist()
    assert c["return"]["mean"] == pytest.approx(ret.mean()) and c["unreachable_stages"] == 0


def test_script_writes_its_files(run, tmp_path, capsys):
    out = tmp_path / "figs"
    assert bottles_topn.main([str(run), "--out", str(out), "--episodes", "2", "--ns", "1,3"]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(bottles_topn.FILES)
    res = json.loads((out / "bottles_topn.json").read_text())
    assert len(res["configurations"]) == 4 and res["paper"]["n"]["value"] == 200
    md = (out / "bottles_topn.md").read_text()
    assert "paper Grasp" in md and "1.97 +- 0.18" in md and "Robot Experiments" in md
    assert (out / "bottles_topn.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert bottles_topn.main([str(tmp_path / "none"), "--out", str(out)]) == 2
    assert "error" in capsys.readouterr().err
