"""How much memory a job may plan to take, and the one-line refusal when it would take more.

Jobs whose size follows from their arguments (decision records of ``hsa counts`` and ``hsa verify``,
the episode logs of ``hsa train tabular``) estimate what they would hold *before* allocating
anything and refuse with :class:`TooLarge` when that exceeds :func:`memory_budget`: half of this
machine's memory, at most 8 GB, or ``HSA_MAX_MEMORY_GB`` where set.  On a shared machine a job
that grows until the kernel kills something takes other people's work down with it.

>>> human_bytes(4.4e9), human_bytes(2 * 2**40)
('4.4 GB', '2.2 TB')
"""
from __future__ import annotations

import os

DEFAULT_CAP = 8 * 10**9
"""The budget's upper end unless ``HSA_MAX_MEMORY_GB`` says otherwise."""


class TooLarge(ValueError):
    """A job whose estimated size exceeds the memory budget (raised before anything is allocated)."""


def physical_memory() -> int | None:
    """Bytes of memory of this machine, or None where the OS does not say."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (AttributeError, ValueError, OSError):
        return None


def memory_budget() -> int:
    """Bytes a job may plan to hold: ``HSA_MAX_MEMORY_GB`` (decimal GB) where set, else half of this
    machine's memory and at most 8 GB."""
    env = os.environ.get("HSA_MAX_MEMORY_GB", "").strip()
    if env:
        try:
            gb = float(env)
        except ValueError:
            gb = -1.0
        if not 0 < gb < 1e9:
            raise ValueError(f"HSA_MAX_MEMORY_GB must be a positive number of gigabytes, got {env!r}")
        return int(gb * 1e9)
    total = physical_memory()
    return DEFAULT_CAP if total is None else int(min(DEFAULT_CAP, total // 2))


def human_bytes(b: float) -> str:
    """``4.4 GB``-style size (decimal units)."""
    if b >= 1e21:
        return f"{b:.2g} bytes"
    for unit, scale in (("EB", 1e18), ("PB", 1e15), ("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if b >= scale:
            return f"{b / scale:.2g} {unit}" if b / scale < 10 else f"{b / scale:,.0f} {unit}"
    return f"{b:.0f} B"


def require_memory(needed: float, what: str, detail: str = "", *, at_least: bool = False) -> None:
    """Refuse (:class:`TooLarge`, one line) when ``what`` would need more than the budget.

    ``detail`` says what the estimate counts; ``at_least``: ``needed`` is a lower bound (the
    estimate stopped early).

    >>> try:
    ...     require_memory(3e15, "verifying m=16, n=10", "1.2e+09 decision records")
    ... except TooLarge as e:
    ...     print(e)
    verifying m=16, n=10 would need about 3 PB of memory (1.2e+09 decision records), over the ... allowed (set HSA_MAX_MEMORY_GB to change that)
    """
    budget = memory_budget()
    if needed > budget:
        about = "more than" if at_least else "about"
        raise TooLarge(f"{what} would need {about} {human_bytes(needed)} of memory{f' ({detail})' if detail else ''}, "
                       f"over the {human_bytes(budget)} allowed (set HSA_MAX_MEMORY_GB to change that)")
