"""Results folders: ownership marker, atomic writes, run metadata.

Every folder the toolkit writes into carries a marker file, so that a folder holding someone
else's files is refused instead of overwritten.  Files are written to a temporary name in the
same folder and renamed into place, so a reader (or an interrupted run) never sees half a file.

>>> import tempfile, pathlib
>>> out = prepare_results_dir(pathlib.Path(tempfile.mkdtemp()) / "results")
>>> p = write_json(out / "a.json", {"x": 1})
>>> p.read_text().strip()
'{\\n  "x": 1\\n}'
"""
from __future__ import annotations

import json
import os
import platform
import sys
import tempfile
from importlib import metadata
from pathlib import Path
from typing import Any

MARKER = ".hsa-toolkit"
_UMASK = os.umask(0)
os.umask(_UMASK)


def prepare_results_dir(path: Path) -> Path:
    """Create ``path`` (with the marker) or accept it if it is ours or empty; refuse anything else."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"results path {path} exists and is not a folder")
    if path.is_dir() and not (path / MARKER).exists() and any(path.iterdir()):
        raise ValueError(f"results folder {path} holds files not written by hsa-toolkit "
                         f"(no {MARKER} marker); choose another folder")
    path.mkdir(parents=True, exist_ok=True)
    if not (path / MARKER).exists():
        write_text(path / MARKER, json.dumps({"written_by": "hsa-toolkit"}) + "\n")
    return path


def write_bytes(path: Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, then rename)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600 files; give the usual permissions
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_text(path: Path, text: str) -> Path:
    return write_bytes(path, text.encode())


def markdown_table(rows: list[dict], columns: list[str], fmt: dict | None = None) -> str:
    """A GitHub-style table of ``rows`` (dicts) over ``columns``; ``fmt`` maps a column to a formatter.

    >>> print(markdown_table([{"a": 1, "b": 2.5}], ["a", "b"], {"b": "{:.1f}".format}))
    | a | b |
    |---|---|
    | 1 | 2.5 |
    """
    fmt = fmt or {}
    out = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for r in rows:
        out.append("| " + " | ".join(fmt.get(c, str)(r[c]) for c in columns) + " |")
    return "\n".join(out)


def write_json(path: Path, obj: Any) -> Path:
    return write_text(path, json.dumps(obj, indent=2, default=jsonable) + "\n")


def write_figure(fig, path: Path) -> Path:
    """Save a matplotlib figure atomically; the format follows the suffix (png, pdf)."""
    import io
    buf = io.BytesIO()
    fig.savefig(buf, format=Path(path).suffix.lstrip("."), dpi=150, bbox_inches="tight")
    return write_bytes(path, buf.getvalue())


def jsonable(o):
    """``json.dumps`` default for numpy scalars and arrays and paths."""
    import numpy as np
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, np.floating):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def versions() -> dict:
    """Python, platform and the versions of the packages that shape results."""
    out = {"python": sys.version.split()[0], "platform": platform.platform()}
    for pkg in ("hsa-toolkit", "numpy", "numba", "scipy", "pandas", "torch", "gymnasium"):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = None
    return out


def write_parquet(path: Path, frame) -> Path:
    """Write a pandas DataFrame to ``path`` as parquet, atomically (no index column)."""
    import io
    buf = io.BytesIO()
    frame.to_parquet(buf, index=False)
    return write_bytes(path, buf.getvalue())
