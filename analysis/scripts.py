"""What the scripts of ``paper_figs`` and ``investigations`` (and ``analysis``'s own ``python -m`` tools) share:
turning bad input into one line on stderr and exit status 2."""
from __future__ import annotations

import sys
from typing import Callable


def exit_code(prog: str, fn: Callable[[], object]) -> int:
    """Run a script's work ``fn``: 0 when it returns; a ``ValueError`` or ``FileNotFoundError`` (bad input, a
    broken results folder) becomes one line ``PROG: error: ...`` on stderr and 2.

    >>> exit_code("demo", lambda: int("x"))
    2
    """
    try:
        fn()
    except (FileNotFoundError, ValueError) as e:
        print(f"{prog}: error: {' '.join(str(e).split())}", file=sys.stderr)
        return 2
    return 0
