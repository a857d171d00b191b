"""hsa_theory.testing's strategies, the pytest plugin and docs/testing.md (whose python blocks run here)."""
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import find, given, settings, strategies as st

import hsa_theory.pytest_plugin as plugin
from hsa_theory import Grid
from hsa_theory.solve import orbit_of, reachable_orbits
from hsa_theory.testing import (HAND, AugmentedState, augmented_states, ground_states, ground_values, grids, octant_permutations,
                                permute)
from hsa_theory.views import decision_view

ROOT = Path(__file__).resolve().parents[2]


@settings(max_examples=60)
@given(st.data())
def test_ground_states_are_reachable(data):
    """Every drawn state is reachable, by the oracle's own forward search from the start states."""
    g = data.draw(grids(max_cells=8, max_n=2, tmax=(1, 5)))
    s = data.draw(ground_states(g))
    assert len(s.pegs) == len(s.disks) == g.n and len(set(s.disks)) == g.n and 0 <= s.t < g.tmax
    assert s.pegs in ground_values(g, frozenset(s.disks))[s.t]


@pytest.mark.parametrize("m,n", [(2, 2), pytest.param(4, 2, marks=pytest.mark.slow), pytest.param(16, 3, marks=pytest.mark.slow)])
def test_every_reachable_orbit_can_be_drawn(m, n):
    g = Grid(m, n)
    reach = reachable_orbits(g)
    for h in (0, 1):
        for j in range(n + 1 - h):
            for t in range(g.tmax):
                if reach[h, j, t]:
                    s = find(ground_states(g), lambda s: s.t == t and orbit_of(np.array(s.pegs), np.array(s.disks))
                             == (h, j), settings=settings(database=None, max_examples=2000))
                    assert s.holding == bool(h)


@settings(max_examples=30)
@given(st.data())
def test_augmented_states_name_their_focus_by_the_chain(data):
    g = Grid(8, 1)
    s = data.draw(augmented_states(g))
    assert len(s.chain) == s.level - 1 and 0 <= s.prefix < g.n_foci(s.level)
    assert s.prefix == sum(a * 8 ** k for k, a in enumerate(reversed(s.chain)))


@settings(max_examples=30)
@given(st.data())
def test_octant_permutations_fix_the_octants(data):
    g = Grid(4, 1)
    s = data.draw(augmented_states(g))
    perm = data.draw(octant_permutations(g, s.level, s.prefix))
    assert sorted(perm.tolist()) == list(range(g.n_cells))
    per = g.cells_per_octant(s.level)
    block = np.arange(g.n_cells) // per - s.prefix * 8        # octant of the focus, or outside it
    block = np.where((block >= 0) & (block < 8), block, -1)
    assert (block[perm] == block).all()
    moved = permute(s, perm)
    assert moved.t == s.t and (HAND in moved.pegs) == s.holding


def test_a_permutation_across_octants_changes_the_view():
    """The invariance the tutorial tests is not vacuous: moving a peg into another octant changes the view."""
    g = Grid(4, 1)
    s = AugmentedState(pegs=(0,), disks=(63,), t=0, level=1, prefix=0, chain=())
    perm = np.arange(g.n_cells)
    perm[[0, 8]] = [8, 0]                                   # cell 0 (octant 0) <-> cell 8 (octant 1)
    moved = permute(s, perm)
    assert moved.pegs == (8,)
    assert decision_view(g, moved.pegs, moved.disks, 0, 1, 0) != decision_view(g, s.pegs, s.disks, 0, 1, 0)


def test_strategies_refuse_an_empty_range():
    with pytest.raises(ValueError, match="no grid has at most 4 cells"):
        grids(max_cells=4)


def test_the_plugin_is_declared_and_registered_once(request):
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert meta["project"]["entry-points"]["pytest11"] == {"hsa_theory.pytest_plugin": "hsa_theory.pytest_plugin"}
    pm = request.config.pluginmanager
    assert pm.get_plugin("hsa_theory.pytest_plugin") is plugin
    assert sum(p is plugin for p in pm.get_plugins()) == 1
    from hypothesis import settings as current
    assert current.default.deadline is None


def test_the_fixtures(hsa_grid, hsa_records, hsa_oracle, hsa_builtin):
    assert hsa_grid == Grid(2, 2) and len(hsa_records[0]) > 0
    assert hsa_oracle(hsa_grid, hsa_builtin["full"])["q_star_irrelevant"]


def tutorial_blocks() -> list[str]:
    return re.findall(r"^```python\n(.*?)^```", (ROOT / "docs" / "testing.md").read_text(), re.S | re.M)


@pytest.mark.slow
def test_the_tutorial_runs(tmp_path):
    """Each python block of docs/testing.md is a test module; pytest runs them with the plugin, as a user would."""
    blocks = tutorial_blocks()
    assert len(blocks) >= 4
    for k, code in enumerate(blocks):
        (tmp_path / f"test_tutorial_{k}.py").write_text(code)
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "hsa_theory.pytest_plugin", "-p", "no:cacheprovider",
                        str(tmp_path)], cwd=tmp_path, capture_output=True, text=True, timeout=900,
                       env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    assert f"{len(blocks)} passed" in r.stdout


def test_the_hierarchy_page_examples_run():
    import doctest
    r = doctest.testfile(str(ROOT / "docs" / "hierarchy.md"), module_relative=False, report=False)
    assert r.attempted >= 4 and r.failed == 0
