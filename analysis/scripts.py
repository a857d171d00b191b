"""What the scripts of ``paper_figs`` and ``investigations`` (and ``analysis``'s own ``python -m`` tools) share:
an argument parser whose errors are one line (:func:`parser`, like ``hsa``'s), and turning bad input into one line
on stderr and exit status 2 (:func:`exit_code`)."""
from __future__ import annotations

import argparse
import sys
from typing import Callable


class Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors (a bad option, a missing argument) are one line ``PROG: error: ...`` and
    exit status 2, without the usage block; its subcommands' parsers are of this class too."""

    def error(self, message: str):  # noqa: D102 - argparse API
        self.exit(2, f"{self.prog}: error: {' '.join(message.split())}\n")


def parser(module: str, doc: str | None) -> Parser:
    """The parser of the script ``python -m MODULE``, described by the first paragraph of its ``doc``.

    >>> p = parser("demo", "Demo.\\n\\nMore.")
    >>> p.prog, p.description
    ('python -m demo', 'Demo.')
    """
    return Parser(prog=f"python -m {module}", description=(doc or "").split("\n\n")[0])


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
