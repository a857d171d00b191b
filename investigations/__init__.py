"""One script per study that goes beyond the paper's figures: protocol trials, session-by-session reads of the
runs, the 2-hour budget, and the scripts that play trained networks (``bottles_cross``, ``bottles_topn``,
``upright_large_stages evaluate``).  What a study computes lives in :mod:`analysis.studies` (the report reads the
same functions); a script here adds its command line, figure and tables.  Generated files go to
``investigations/out/`` (:data:`OUT`) unless ``--out`` says otherwise.
"""
from __future__ import annotations

from pathlib import Path

OUT = Path(__file__).resolve().parent / "out"
"""Where the investigations' figures and tables are written by default."""
