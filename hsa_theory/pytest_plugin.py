"""A pytest plugin for property tests of the theory: fixtures and a hypothesis profile.

Installed with the package (entry point group ``pytest11``, name ``hsa_theory.pytest_plugin``), so any
project that installs ``hsa-toolkit`` gets it; ``-p hsa_theory.pytest_plugin`` loads it explicitly
(the two never register it twice: they share the name).

* Hypothesis profile ``hsa``: no deadline, since numba compiles (or loads its cache) on the first call
  of a kernel and that first example would miss any deadline.  It is loaded unless
  ``--hypothesis-profile`` names another.
* Fixtures: ``hsa_grid`` (``Grid(2, 2)``, the smallest grid with a placed peg next to an unplaced one),
  ``hsa_records`` (its exhaustive decision records); all are session-scoped, so they mix with ``@given``,
  ``hsa_oracle`` (:func:`hsa_theory.testing.brute_force_verdict`) and ``hsa_builtin`` (the five built-in
  abstractions as :class:`~hsa_theory.views.Abstraction`, by name).  Override ``hsa_grid`` in a
  ``conftest.py`` (or parametrize it) to move ``hsa_records`` to another grid.

Importing it loads numba (about 0.3 s, once per pytest run).  See ``docs/testing.md`` for a tutorial.
"""
from __future__ import annotations

import pytest

from .grid import Grid
from .testing import brute_force_verdict
from .verify import decision_records
from .views import BUILTIN

PROFILE = "hsa"


def pytest_configure(config) -> None:
    try:   # hypothesis comes with the test extra; without it the fixtures still serve
        from hypothesis import settings
    except ImportError:
        return
    settings.register_profile(PROFILE, deadline=None, print_blob=True)
    if not config.getoption("hypothesis_profile", default=None):
        settings.load_profile(PROFILE)


@pytest.fixture(scope="session")
def hsa_grid():
    """The grid the other fixtures use: ``Grid(2, 2)`` unless overridden."""
    return Grid(2, 2)


@pytest.fixture(scope="session")
def hsa_records(hsa_grid):
    """Exhaustive decision records of ``hsa_grid`` (pass as ``records=`` to ``verify``/``verify_abstraction``)."""
    return decision_records(hsa_grid, "exhaustive")


@pytest.fixture(scope="session")
def hsa_oracle():
    """The brute-force oracle, :func:`hsa_theory.testing.brute_force_verdict`."""
    return brute_force_verdict


@pytest.fixture(scope="session")
def hsa_builtin():
    """The built-in abstractions by name (:data:`hsa_theory.views.BUILTIN`)."""
    return BUILTIN
