import os

import pytest

from hypothesis import settings

os.environ.setdefault("MPLBACKEND", "Agg")

# numba functions compile (or load their cache) on first call; timing deadlines would flake on that.
settings.register_profile("hsa", deadline=None, print_blob=True)
settings.load_profile("hsa")


@pytest.fixture(scope="session")
def records_4_2():
    """Exhaustive decision records of (m, n) = (4, 2), computed once per test session (seconds)."""
    from hsa_theory.grid import Grid
    from hsa_theory.verify import decision_records
    return decision_records(Grid(4, 2), "exhaustive")
