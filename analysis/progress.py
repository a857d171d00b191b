"""Progress bars, decided in one place: drawn on a terminal only.

Off a terminal (stderr a log file or a pipe) a tqdm bar would write its redraws there as lines of
control characters that nobody asked for; every bar of the toolkit goes through :func:`bar`, so none does.
A long run in the background gets plain lines instead (:class:`analysis.runner.LogLines`).
"""
from __future__ import annotations

import sys


def bars_shown(progress: bool = True) -> bool:
    """Whether progress bars are drawn: asked for (``progress``) and stderr is a terminal."""
    return bool(progress) and sys.stderr.isatty()


def bar(iterable=None, *, progress: bool = True, **kwargs):
    """A tqdm bar (over ``iterable``, or updated by hand), drawn only where :func:`bars_shown`."""
    from tqdm import tqdm
    return tqdm(iterable, disable=not bars_shown(progress), **kwargs)
