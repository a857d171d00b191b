"""One script per figure or table of the paper (our supplementary figures in :mod:`paper_figs.extra`).

Each draws from saved records (``paper_figs/data/`` or a results folder of ``hsa train``) or from the world
models themselves (the object sets and what each level sees); none trains.  One step plays trained networks:
``python -m paper_figs.sixdof_table evaluate`` (greedy tests of a run's final weights, whose records the table
step then reads).  Every generated file goes to ``paper_figs/out/`` unless ``--out`` says otherwise.  The studies
that go beyond the paper (trials, protocols, greedy play of trained networks) are the scripts of
:mod:`investigations`.
"""
from __future__ import annotations

from pathlib import Path

OUT = Path(__file__).resolve().parent / "out"
"""Where the paper's figures and tables and our supplementary ones are written by default."""
