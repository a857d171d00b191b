"""Numba's on-disk cache, keyed by the toolkit's source.

Numba checks only the timestamp of the file that defines a cached function, so a change to a
jitted helper in another file (inlined at compile time) would leave stale machine code in use.
Keying the cache folder on a hash of every source file of ``hsa_theory`` and ``hsa_full`` makes
any edit start a fresh cache.  A user's own ``NUMBA_CACHE_DIR`` wins.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import time
from pathlib import Path

_KEEP = 8  # cache folders of other sources kept beside the current one (other checkouts may use them)
_AGE = 86400  # ... and none younger than a day is removed


def configure() -> None:
    """Point ``numba.config.CACHE_DIR`` at a folder named after the source hash (before any ``@njit``)."""
    import numba
    if os.environ.get("NUMBA_CACHE_DIR") or numba.config.CACHE_DIR:
        return
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    for pkg in ("hsa_theory", "hsa_full"):
        for f in sorted((root / pkg).rglob("*.py")):
            h.update(f.relative_to(root).as_posix().encode())
            h.update(f.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "hsa-toolkit" / "numba"
    here = base / h.hexdigest()[:16]
    try:
        here.mkdir(parents=True, exist_ok=True)
        os.utime(here)
        old = sorted((p for p in base.iterdir() if p.is_dir() and p != here), key=lambda p: p.stat().st_mtime)
        for p in old[:-_KEEP] if len(old) > _KEEP else []:
            if time.time() - p.stat().st_mtime > _AGE:
                shutil.rmtree(p, ignore_errors=True)
    except OSError:  # no writable cache home: numba's default (beside the sources)
        return
    numba.config.CACHE_DIR = str(here)
