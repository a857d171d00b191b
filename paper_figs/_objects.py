"""The command line both object-set figures share (``bottles_objects``, ``sixdof_objects``)."""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Callable

from analysis.scripts import Parser
from paper_figs import OUT


def objects_main(make: Callable, prog: str, doc: str, n: int, n_help: str, seed: int, seed_help: str,
                 argv: list[str] | None = None) -> int:
    """``--out DIR --n N --seed S`` -> ``make(out, n, seed)``; a ValueError is one line and exit status 2."""
    p = Parser(prog=prog, description=doc.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=OUT, help="folder of the figure (default: paper_figs/out/)")
    p.add_argument("--n", type=int, default=n, help=f"{n_help} (default {n})")
    p.add_argument("--seed", type=int, default=seed, help=f"{seed_help} (default {seed})")
    a = p.parse_args(argv)
    try:
        info = make(a.out, a.n, a.seed)
    except ValueError as e:
        print(f"{p.prog}: error: {e}", file=sys.stderr)
        return 2
    print(f"wrote {info['path']}: {info}")
    return 0
