"""6-DoF scenes (hsa_full.sixdof.config, .scene): validated config, seeded scenes at rest without overlap."""
import numpy as np
import pytest
from scipy.spatial import ConvexHull

from hsa_full.sixdof.config import COUNT_RANGE, TASKS, SixdofConfig
from hsa_full.sixdof.objects import BLOCK, BOTTLE, COASTER, MUG, MUG_FAMILIES, inside_points
from hsa_full.sixdof.rest import is_stable
from hsa_full.sixdof.scene import new_scenes, object_points, scene_cloud, task_objects

SET = 24


def _cfg(task, **kw):
    return SixdofConfig(task=task, set_size=SET, **kw)


@pytest.fixture(scope="module")
def batches():
    return {task: new_scenes(np.random.default_rng(7), 12, _cfg(task)) for task in TASKS}


# ----------------------------------------------------------------------------- config
def test_config_defaults():
    assert [SixdofConfig(task=t).counts for t in TASKS] == [(2, 10), (1, 5), (1, 3)]
    assert [SixdofConfig(task=t).families for t in TASKS] == [(), ("straight",), ("round",)]
    assert [SixdofConfig(task=t).n_slots for t in TASKS] == [10, 5, 6]
    assert SixdofConfig(task="mugs", families="barrel").families == ("barrel",)
    assert SixdofConfig.original(task="mugs").spawn_gap == 0.005
    with pytest.raises(Exception):
        SixdofConfig().task = "mugs"                                     # frozen


@pytest.mark.parametrize("kw", [
    dict(task="cups"), dict(task="Blocks"), dict(task="blocks", n_max=11), dict(task="blocks", n_min=1),
    dict(task="mugs", n_min=0), dict(task="mugs", n_max=6), dict(task="bottles", n_max=4),
    dict(task="bottles", n_min=3, n_max=2),
    dict(task="mugs", n_max=2.0), dict(task="mugs", n_max=True), dict(task="bottles", n_coasters=0),
    dict(task="bottles", n_coasters=4), dict(task="mugs", families=("jug",)), dict(task="mugs", families=()),
    dict(task="mugs", families=("straight", "straight")), dict(task="bottles", families=("straight",)),
    dict(task="blocks", families=("round",)), dict(set_size=0), dict(set_size=5), dict(set_seed=-1),
    dict(block_side=(0.05, 0.02)), dict(block_side=(0.0, 0.02)), dict(coaster_radius=(0.03,)),
    dict(xy_sigma=0.0), dict(workspace_xy=float("nan")), dict(placement_tries=0), dict(spawn_gap=-0.001),
    dict(table_z=float("inf")),
])
def test_bad_config_raises_a_one_line_value_error(kw):
    with pytest.raises(ValueError) as e:
        SixdofConfig(**kw)
    msg = str(e.value)
    assert msg and "\n" not in msg


def test_too_few_objects_of_the_family_and_bad_n():
    with pytest.raises(ValueError, match="raise set_size"):
        task_objects(SixdofConfig(task="mugs", set_size=6, n_max=5))      # 3 straight mugs of 6
    with pytest.raises(ValueError):
        new_scenes(np.random.default_rng(0), 0, _cfg("blocks"))


def test_crowded_scenes_raise():
    cfg = SixdofConfig(task="blocks", set_size=SET, n_min=10, workspace_xy=0.08, xy_sigma=0.03, scene_tries=2,
                       placement_tries=5)
    with pytest.raises(ValueError, match="could not place"):
        new_scenes(np.random.default_rng(0), 1, cfg)


# ----------------------------------------------------------------------------- scenes
def test_reproducible_from_a_seed(batches):
    for task in TASKS:
        again = new_scenes(np.random.default_rng(7), 12, _cfg(task))
        assert all(np.array_equal(again[f], batches[task][f]) for f in batches[task])
        other = new_scenes(np.random.default_rng(8), 12, _cfg(task))
        assert not np.array_equal(other["pos"], batches[task]["pos"])


def test_counts_kinds_and_families(batches):
    for task in TASKS:
        s, cfg = batches[task], _cfg(task)
        objs = task_objects(cfg).objects
        lo, hi = COUNT_RANGE[task]
        n = s["present"][:, :hi].sum(axis=1)
        assert np.all((n >= lo) & (n <= hi))
        assert np.all(s["present"][:, :hi] == (np.arange(hi) < n[:, None]))        # filled from slot 0
        assert np.all((s["rest"] >= 0) == s["present"])
        for b in range(len(n)):
            k = s["obj"][b, :n[b]]
            assert len(set(k.tolist())) == n[b]                                    # without replacement
            assert np.all(objs.kind[k] == {"blocks": BLOCK, "mugs": MUG, "bottles": BOTTLE}[task])
            if task != "blocks":
                assert np.all(objs.family[k] == 0)                                 # the training family
        if task == "bottles":
            assert np.all(s["present"][:, 3:]) and np.all(objs.kind[s["obj"][:, 3:]] == COASTER)
    many = new_scenes(np.random.default_rng(0), 150, _cfg("blocks"))
    assert set(many["present"].sum(axis=1).tolist()) == set(range(2, 11))
    barrel = new_scenes(np.random.default_rng(0), 6, _cfg("mugs", families=("barrel",)))
    objs = task_objects(_cfg("mugs")).objects
    assert set(objs.family[barrel["obj"][barrel["present"]]].tolist()) == {MUG_FAMILIES.index("barrel")}


def test_objects_rest_on_the_table_in_stable_poses(batches):
    for task in TASKS:
        s, cfg = batches[task], _cfg(task)
        t = task_objects(cfg)
        for b in range(s["obj"].shape[0]):
            for slot in np.flatnonzero(s["present"][b]):
                k = s["obj"][b, slot]
                p, _ = object_points(t.objects, s, b, slot)
                assert abs(p[:, 2].min() - cfg.table_z) < 1e-12
                rot = s["rot"][b, slot]
                R, _, _ = t.rest(k)
                Y = rot @ R[s["rest"][b, slot]].T                                  # the yaw: a turn about z
                assert np.allclose(Y[2], [0, 0, 1]) and np.allclose(Y[:, 2], [0, 0, 1])
                assert np.allclose(Y @ Y.T, np.eye(3))
                assert is_stable(t.objects.points[t.objects.start[k]:t.objects.start[k + 1]], t.objects.com[k], rot)
    gap = new_scenes(np.random.default_rng(7), 2, SixdofConfig.original(task="mugs", set_size=SET))
    p, _ = object_points(task_objects(_cfg("mugs")).objects, gap, 0, 0)
    assert abs(p[:, 2].min() - 0.005) < 1e-12


def _sat_disjoint(a: np.ndarray, b: np.ndarray) -> bool:
    """Two convex polygons (CCW hull vertices) are disjoint or touch: some edge normal separates them."""
    for poly in (a, b):
        for i in range(len(poly)):
            e = poly[(i + 1) % len(poly)] - poly[i]
            n = np.array([-e[1], e[0]])
            if (a @ n).max() <= (b @ n).min() + 1e-12 or (b @ n).max() <= (a @ n).min() + 1e-12:
                return True
    return False


def test_footprints_and_solids_do_not_overlap(batches):
    for task in TASKS:
        s, cfg = batches[task], _cfg(task)
        objs = task_objects(cfg).objects
        for b in range(s["obj"].shape[0]):
            slots = np.flatnonzero(s["present"][b])
            world = {j: object_points(objs, s, b, j)[0] for j in slots}
            hulls = {j: world[j][ConvexHull(world[j][:, :2]).vertices, :2] for j in slots}
            for i in slots:
                for j in slots:
                    if i < j:
                        assert _sat_disjoint(hulls[i], hulls[j]), (task, b, i, j)
                    if i != j:                               # no sample of one object inside another
                        k = s["obj"][b, j]
                        loc = (world[i] - s["pos"][b, j]) @ s["rot"][b, j]
                        assert not inside_points(objs.kind[k], objs.dims[k], objs.bbox[k], objs.prof_r[k],
                                                 objs.shape[k], loc).any()


def test_positions_follow_the_truncated_gaussian():
    s = new_scenes(np.random.default_rng(1), 120, _cfg("mugs", n_min=1, n_max=1))
    xy = s["pos"][:, 0, :2]
    assert np.all(np.abs(xy) <= 0.18)
    assert 0.06 < xy.std() < 0.1 and np.all(np.abs(xy.mean(axis=0)) < 0.025)
    yaw = np.arctan2(s["rot"][:, 0, 1, 0], s["rot"][:, 0, 0, 0])
    assert np.ptp(yaw) > 5.0                                                   # yaw uniform over the circle


def test_rest_pose_frequencies():
    s = new_scenes(np.random.default_rng(2), 300, _cfg("mugs", n_min=1, n_max=1))
    f = np.bincount(s["rest"][:, 0], minlength=4) / 300
    assert np.all(np.abs(f - [1 / 6, 1 / 6, 1 / 3, 1 / 3]) < 0.09)
    s = new_scenes(np.random.default_rng(2), 200, _cfg("bottles", n_min=1, n_max=1))
    assert abs(np.mean(s["rest"][:, 0] == 0) - 0.2) < 0.09 and np.all(s["rest"][:, 3:] == 0)


def test_complete_cloud_is_every_present_object(batches):
    s, cfg = batches["bottles"], _cfg("bottles")
    objs = task_objects(cfg).objects
    p, n, slot = scene_cloud(objs, s, 3)
    for j in np.flatnonzero(s["present"][3]):
        q, m = object_points(objs, s, 3, j)
        assert np.allclose(p[slot == j], q, atol=1e-15) and np.allclose(n[slot == j], m)
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0)
