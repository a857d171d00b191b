"""One script per study that goes beyond the paper's figures: protocol trials, session-by-session reads of the
runs, the 2-hour budget, and the scripts that play trained networks (``bottles_cross``, ``bottles_topn``,
``upright_large_stages evaluate``).  What a study computes lives in :mod:`analysis.studies` (the report reads the
same functions); a script here adds its command line, figure and tables (:func:`publish` writes them).  Generated files go to
``investigations/out/`` (:data:`OUT`) unless ``--out`` says otherwise.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from analysis.results import write_json, write_text

OUT = Path(__file__).resolve().parent / "out"
"""Where the investigations' figures and tables are written by default."""


def publish(out: Path, stem: str, md: list[str], result: dict) -> dict:
    """Write a script's table ``stem.md`` (the lines ``md``) and numbers ``stem.json`` (``result``) into ``out``,
    each atomically, print the table and return ``result``."""
    write_text(Path(out) / f"{stem}.md", "\n".join(md))
    write_json(Path(out) / f"{stem}.json", result)
    print("\n".join(md))
    return result


def horizon_args(p: argparse.ArgumentParser, window: int) -> None:
    """The options of the scripts that compare short runs over their first episodes: --episodes, --preset, --window."""
    p.add_argument("--episodes", type=int, default=10_000, help="horizon compared (default 10000)")
    p.add_argument("--preset", default="cpu", help="protocol preset of the runs (default cpu)")
    p.add_argument("--window", type=int, default=window, help=f"episodes per window and segment (default {window})")
