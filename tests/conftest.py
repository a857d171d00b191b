import os

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
# The hypothesis profile (no deadline: numba compiles on first call) and the hsa_* fixtures come from
# hsa_theory.pytest_plugin, which pyproject's addopts load (and the package's pytest11 entry point, installed).


@pytest.fixture(scope="session")
def records_4_2():
    """Exhaustive decision records of (m, n) = (4, 2), computed once per test session (seconds)."""
    from hsa_theory.grid import Grid
    from hsa_theory.verify import decision_records
    return decision_records(Grid(4, 2), "exhaustive")
