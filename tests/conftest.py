import os

from hypothesis import settings

os.environ.setdefault("MPLBACKEND", "Agg")

# numba functions compile (or load their cache) on first call; timing deadlines would flake on that.
settings.register_profile("hsa", deadline=None, print_blob=True)
settings.load_profile("hsa")
