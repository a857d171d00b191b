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

import hashlib
import json
import os
import platform
import sys
import tempfile
from contextlib import contextmanager
from importlib import metadata
from pathlib import Path
from typing import Any

MARKER = ".hsa-toolkit"
LOCK = ".lock"
"""Lock file of a folder being written by a run (:func:`folder_lock`)."""
_UMASK = os.umask(0)
os.umask(_UMASK)


def check_folder_path(path: Path) -> Path:
    """Refuse (``ValueError``) a path that cannot be a folder: a file, or a path below a file."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"results path {path} exists and is not a folder")
    for up in path.parents:
        if up.exists():
            if not up.is_dir():
                raise ValueError(f"results path {path} lies below {up}, which is a file, not a folder")
            break
    return path


def check_results_dir(path: Path) -> Path:
    """Refuse (``ValueError``, writing nothing) a results path that :func:`prepare_results_dir` would not take:
    a file, a path below a file (:func:`check_folder_path`), a folder holding files not written by
    hsa-toolkit, or one we may not write into or create (read-only, immutable, another user's).  Every
    command that writes results calls it before any work, so a bad folder costs no computation."""
    path = check_folder_path(path)
    if path.is_dir() and not (path / MARKER).exists() and any(path.iterdir()):
        raise ValueError(f"results folder {path} holds files not written by hsa-toolkit "
                         f"(no {MARKER} marker); choose another folder")
    up = next((p for p in (path, *path.parents) if p.exists()), None)
    if up is not None and not os.access(up, os.W_OK | os.X_OK):   # (the kernel's answer: mode bits, chattr +i, ro mounts)
        why = "is not writable" if up == path else f"cannot be created: {up} is not writable"
        raise ValueError(f"results folder {path} {why}; choose another folder")
    return path


def prepare_results_dir(path: Path) -> Path:
    """Create ``path`` (with the marker) or accept it if it is ours or empty; refuse anything else."""
    path = check_results_dir(path)
    path.mkdir(parents=True, exist_ok=True)
    if not (path / MARKER).exists():
        write_text(path / MARKER, json.dumps({"written_by": "hsa-toolkit"}) + "\n")
    return path


def write_bytes(path: Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file in the same folder, then rename)."""
    return _write_atomic(path, lambda f: f.write(data))


def write_npz(path: Path, arrays: dict) -> Path:
    """Write named arrays as an uncompressed ``.npz`` at ``path`` atomically, streamed into the temporary file
    (numpy writes each array in chunks), so a checkpoint of many GB needs no second copy of itself in memory."""
    import numpy as np
    return _write_atomic(path, lambda f: np.savez(f, **arrays))


def _write_atomic(path: Path, write) -> Path:
    """Call ``write(f)`` on a temporary file beside ``path``, sync it, then rename it to ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600 files; give the usual permissions
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


@contextmanager
def folder_lock(path: Path):
    """Hold an exclusive lock on the folder ``path`` (created if needed) while the block runs; a second
    run asking for it meanwhile is refused with ``ValueError``.  The lock file (``.lock``, holding the
    pid) is removed at the end; the kernel drops the lock when its process ends, however it ends, so a
    killed run never leaves a folder locked.

    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with folder_lock(d):
    ...     with folder_lock(d):
    ...         pass
    Traceback (most recent call last):
    ValueError: ... is being written by another hsa run (process ...); wait for it to finish, or choose another results folder
    """
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    try:
        import fcntl
    except ImportError:  # no advisory locks on this platform: run unlocked
        yield path
        return
    lock = path / LOCK
    while True:
        f = open(lock, "a+")
        try:
            fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            f.seek(0)
            pid = f.read().strip()
            f.close()
            raise ValueError(f"{path} is being written by another hsa run{f' (process {pid})' if pid.isdigit() else ''}; "
                             f"wait for it to finish, or choose another results folder") from None
        try:   # the file may have been removed by the run that held it between our open and flock
            same = os.stat(lock).st_ino == os.fstat(f.fileno()).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        f.close()
    try:
        f.seek(0)
        f.truncate()
        f.write(f"{os.getpid()}\n")
        f.flush()
        yield path
    finally:
        lock.unlink(missing_ok=True)   # while still holding it
        f.close()


def read_json(path: Path, keys: tuple = (), recover: str = "") -> dict:
    """The JSON object in ``path``; a missing, truncated or incomplete file (``keys`` absent) raises
    ``ValueError`` naming it, followed by ``recover`` (how to get past it)."""
    path = Path(path)
    tail = f"; {recover}" if recover else ""
    try:
        obj = json.loads(path.read_text())
    except FileNotFoundError:
        raise ValueError(f"{path} is missing{tail}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        why = f"{e.msg}, line {e.lineno} column {e.colno}" if isinstance(e, json.JSONDecodeError) else "not text"
        raise ValueError(f"{path} is damaged ({why}){tail}") from None
    if not isinstance(obj, dict):
        raise ValueError(f"{path} is damaged (not a JSON object){tail}")
    missing = [k for k in keys if k not in obj]
    if missing:
        raise ValueError(f"{path} is damaged (no {', '.join(map(repr, missing))} entr{'y' if len(missing) == 1 else 'ies'}){tail}")
    return obj


def file_digest(path: Path) -> dict:
    """``{"bytes": size, "sha256": hex}`` of a file: what a finished marker records of each result file."""
    h = hashlib.sha256()
    size = 0
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
            size += len(block)
    return {"bytes": size, "sha256": h.hexdigest()}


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
    """Write a pandas DataFrame to ``path`` as parquet, atomically (no index column).

    Integer columns (episode numbers, counts that grow by small steps) are delta-encoded and
    everything is zstd-compressed: a tabular realization of 500,000 episodes takes 0.3 MB
    instead of 3.9 MB, so that the paper's records fit in the repository.
    """
    import io

    import pyarrow as pa
    import pyarrow.parquet as pq
    table = pa.Table.from_pandas(frame, preserve_index=False)
    ints = [f.name for f in table.schema if pa.types.is_integer(f.type)]
    buf = io.BytesIO()
    pq.write_table(table, buf, compression="zstd", use_dictionary=[c for c in table.column_names if c not in ints],
                   column_encoding={c: "DELTA_BINARY_PACKED" for c in ints})
    return write_bytes(path, buf.getvalue())
