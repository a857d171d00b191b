"""Realizations: seeded tasks run in local worker processes or on a Dask cluster, with atomic
results and resume.

The interface knows nothing of what a task learns (tabular tables here; the CNN agents of
``hsa_full`` reuse it):

* A :class:`Task` is one realization: ``fn`` (``"package.module:function"``), ``config`` (a
  JSON-serialisable dict holding everything that shapes the result), ``variant`` (a path-safe
  label), ``realization`` (an int) and ``units`` (how many progress units it reports, e.g. episodes).
* In a worker the runner calls ``fn(ctx)`` with a :class:`Context`: ``ctx.config``, ``ctx.seed``
  (a ``numpy.random.SeedSequence`` derived from the root seed, the variant and the realization
  only, :func:`seed_for`), ``ctx.dir`` (the realization's own folder) and ``ctx.progress(k)``
  (``k`` more units done).
* ``fn`` writes into ``ctx.dir`` only, atomically (:func:`analysis.results.write_parquet`,
  ``write_json``, ``write_bytes``: a temporary file in the same folder, then a rename), and returns
  a small JSON-serialisable summary.  ``ctx.dir`` outlives an interrupted attempt, so a long task
  can keep checkpoints there and continue from them when it is run again.
* When ``fn`` returns, the runner writes ``ctx.dir / "config.json"``: task, config, seed, versions,
  wall time, summary, and the size and SHA-256 of every file the task left in ``ctx.dir``.  It is
  the *finished marker*: a realization is done iff it exists.
* ``check`` (optional, ``"package.module:function"``) is called as ``check(config, seed, folder)``
  before anything is written, for every realization to run (its folder may not exist yet): it raises
  ``ValueError`` for a config that cannot run (too large for memory, a world that cannot be built) and
  for a folder whose files belong to another task or cannot be continued, so that a refusal never
  leaves a folder behind.

Layout: ``OUT/.hsa-toolkit`` (the ownership marker of :mod:`analysis.results`) and
``OUT/<variant>/r0000/``, ``r0001/``, ...  A variant folder holds **one protocol**: one function,
config and root seed for every realization in it, so that whatever pools them compares like with
like.  Before anything is written, a folder that is not ours is refused, and so is a task whose
folder exists already unless ``resume`` is set, a task whose config or seed differs from a finished
realization of its folder (whichever realization), and a finished realization whose files no
longer hold what its marker records; resuming skips finished realizations and runs unfinished ones
again in their folder, after removing the temporary files an interrupted write left there.  A run
holds a lock on each variant folder it writes (``.lock``), so a
second run into the same folder is refused while the first is going.

``jobs`` local worker processes run the tasks (``jobs=1``: this process); they exit when the
process that started them dies, however it dies.  SIGTERM during a run raises :class:`Terminated` (a
``KeyboardInterrupt``) in the driver, which stops the workers and closes the pool as Ctrl-C does.
``scheduler="tcp://host:port"`` sends the same tasks to a running ``dask.distributed`` cluster
instead, whose workers must import this package and see ``OUT`` at the same path.  A task's
result depends only on its config and seed, so both give the same bits.

>>> import tempfile, pathlib
>>> out = pathlib.Path(tempfile.mkdtemp()) / "runs"
>>> tasks = [Task("analysis.runner:example_task", {"draws": 3}, "demo", r, units=3) for r in range(2)]
>>> report = run_tasks(tasks, out, progress=False)
>>> report["ran"], sorted(p.name for p in (out / "demo").iterdir())
(2, ['r0000', 'r0001'])
>>> run_tasks(tasks, out, resume=True, progress=False)["skipped"]
2
"""
from __future__ import annotations

import importlib
import json
import multiprocessing
import os
import re
import sys
import threading
import time
import zlib
from concurrent import futures as cf
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

import hashlib

import numpy as np

from .results import (check_results_dir, file_digest, folder_lock, prepare_results_dir, read_json, versions,
                      write_json, write_parquet, write_text)

FINISHED = "config.json"
"""The file whose presence marks a realization finished."""
_PROGRESS = ".progress"
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")
_REALIZATION = re.compile(r"^r\d{4,}$")


@dataclass(frozen=True)
class Task:
    """One realization to run."""

    fn: str
    """The function to call, ``"package.module:function"``; it takes a :class:`Context`."""
    config: dict
    """Everything that shapes the result, JSON-serialisable; recorded and compared on resume."""
    variant: str
    """Label of what is run (letters, digits, ``. _ -``); seeds and folders derive from it."""
    realization: int
    """Index of the realization, >= 0."""
    units: int = 1
    """Progress units the task reports in total (e.g. episodes)."""
    check: str | None = None
    """Optional ``"package.module:function"`` called as ``check(config, seed, folder)`` on an existing,
    realization before anything is written (its folder may not exist); raises ``ValueError`` to refuse it."""

    def folder(self, out: Path) -> Path:
        return Path(out) / self.variant / f"r{self.realization:04d}"


@dataclass
class Context:
    """What a task function gets: its config, seed and folder, and a progress callback."""

    config: dict
    """The task's config."""
    seed: np.random.SeedSequence
    """The realization's seed; derive every random stream from it."""
    dir: Path
    """The realization's folder; write results (and checkpoints) here, atomically."""
    report: Callable[[int], None] = field(default=lambda k: None, repr=False)

    def progress(self, k: int) -> None:
        """Report ``k`` more units done."""
        self.report(int(k))


def seed_for(root_seed: int, variant: str, realization: int) -> np.random.SeedSequence:
    """The seed of one realization: from the root seed, the variant's name and the realization only.

    >>> s = lambda *a: seed_for(*a).generate_state(2).tolist()
    >>> s(0, "demo", 1) == s(0, "demo", 1), s(0, "demo", 1) == s(0, "other", 1), s(0, "demo", 1) == s(1, "demo", 1)
    (True, False, False)
    """
    return np.random.SeedSequence(int(root_seed), spawn_key=(zlib.crc32(variant.encode()), int(realization)))


def _seed_record(ss: np.random.SeedSequence) -> dict:
    return {"entropy": int(ss.entropy), "spawn_key": [int(k) for k in ss.spawn_key]}


class Terminated(KeyboardInterrupt):
    """SIGTERM arrived during :func:`run_tasks`; it ends the run as Ctrl-C does (finished realizations stay)."""

    signum = 15


@contextmanager
def _sigterm_interrupts():
    """While the block runs in the main thread, SIGTERM raises :class:`Terminated` there instead of ending the
    process at once, so the worker pool is closed and its semaphores released."""
    import signal
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum, frame):
        raise Terminated()

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


class TaskError(RuntimeError):
    """A task failed; names the realization.  ``__cause__`` is the task's own exception (raised in a
    worker process or on a Dask worker, and carried back), so a caller can tell the tool's own
    refusals (``ValueError``, ``OSError``) from bugs."""

    def __init__(self, task: "Task", error: BaseException):
        super().__init__(f"realization {task.realization} of {task.variant} failed: {type(error).__name__}: {error}")
        self.task, self.error = task, error


def describe_diff(theirs, mine, prefix: str = "", limit: int = 6) -> list[str]:
    """The fields where two configs differ, dotted into nested dicts: ``["train.lr (0.0001, not 0.001)"]``.

    >>> describe_diff({"a": 1, "t": {"lr": 1e-4, "k": 2}}, {"a": 1, "t": {"lr": 1e-3, "k": 2}})
    ['t.lr (0.0001, not 0.001)']
    """
    if isinstance(theirs, dict) and isinstance(mine, dict):
        out = []
        for k in sorted(set(theirs) | set(mine), key=str):
            a, b = theirs.get(k), mine.get(k)
            if a != b:
                out += describe_diff(a, b, f"{prefix}{k}.", limit)
        if len(out) > limit:
            out = out[:limit] + [f"{len(out) - limit} more"]
        return out
    def short(v) -> str:
        r = repr(v)
        return r if len(r) <= 40 else r[:37] + "..."
    return [f"{prefix.rstrip('.') or 'value'} ({short(theirs)}, not {short(mine)})"]


def read_record(d: Path) -> dict:
    """A realization's finished marker, checked for the entries the runner and the readers use; a
    damaged one raises ``ValueError`` naming it and saying how to run that realization again."""
    path = Path(d) / FINISHED
    again = f"delete {Path(d)} to run that realization again"
    rec = read_json(path, ("task", "config", "seed"), recover=again)
    task, seed = rec["task"], rec["seed"]
    if not (isinstance(task, dict) and isinstance(task.get("fn"), str) and isinstance(task.get("realization"), int)
            and isinstance(seed, dict) and isinstance(seed.get("entropy"), int)):
        raise ValueError(f"{path} is damaged (its task or seed entry is incomplete); {again}")
    return rec


def check_files(d: Path, rec: dict, names=None) -> dict[str, bytes]:
    """Check that the files of a finished realization hold what its marker records (size and SHA-256);
    returns the bytes of ``names`` (all recorded files when None) as read, so a reader parses what was
    checked.  Markers written before files were recorded are taken as they are."""
    d = Path(d)
    files = rec.get("files")
    out = {}
    if files is None:
        return {n: (d / n).read_bytes() for n in (names or []) if (d / n).exists()}
    for name in (files if names is None else names):
        want = files.get(name)
        p = d / name
        if want is None:
            continue
        try:
            data = p.read_bytes()
        except FileNotFoundError:
            raise ValueError(f"{p} is missing though {d / FINISHED} records it; delete {d} to run that realization "
                             f"again") from None
        if len(data) != want.get("bytes"):
            why = f"{len(data):,} bytes, recorded {want.get('bytes')!r}"
        elif hashlib.sha256(data).hexdigest() != want.get("sha256"):
            why = "another SHA-256 than recorded"
        else:
            why = None
        if why:
            raise ValueError(f"{p} does not hold what {d / FINISHED} records ({why}); delete {d} to run that "
                             f"realization again")
        out[name] = data
    return out


def _protocol(fn: str, config: dict, entropy: int) -> dict:
    """What must agree between realizations of one folder.  A task function may carry ``normalise_config``
    (config -> config in today's form, e.g. fields added since a record was written at their defaults), so that
    records made before a new field compare equal to today's tasks."""
    try:
        norm = getattr(_resolve(fn), "normalise_config", None)
    except (ImportError, AttributeError, ValueError):
        norm = None
    config = json.loads(json.dumps(config))
    return {"fn": fn, "config": json.loads(json.dumps(norm(config))) if norm else config, "seed": int(entropy)}


def _mismatch(theirs: dict, mine: dict) -> str:
    """``"config episodes (20000, not 100)"``-style text of how two protocols differ."""
    parts = []
    for k in ("fn", "config", "seed"):
        if theirs[k] != mine[k]:
            parts += describe_diff(theirs[k], mine[k]) if k == "config" else [f"{'seed' if k == 'seed' else 'task'} "
                                                                               f"({theirs[k]!r}, not {mine[k]!r})"]
    return ", ".join(parts)


def example_task(ctx: Context) -> dict:
    """A tiny task showing the interface: ``config["draws"]`` seeded normals into ``draws.parquet``."""
    import pandas as pd
    x = np.random.default_rng(ctx.seed).normal(size=int(ctx.config["draws"]))
    write_parquet(ctx.dir / "draws.parquet", pd.DataFrame({"x": x}))
    ctx.progress(len(x))
    return {"mean": float(x.mean())}


# ------------------------------------------------------------------------------ worker side
class _FileReport:
    """Progress from a worker process: the running count in ``dir/.progress``, at most twice a second."""

    def __init__(self, d: Path):
        self.path, self.done, self.last = d / _PROGRESS, 0, 0.0

    def __call__(self, k: int) -> None:
        self.done += k
        now = time.monotonic()
        if now - self.last >= 0.5:
            self.last = now
            write_text(self.path, str(self.done))


def _resolve(fn: str) -> Callable:
    module, _, name = fn.partition(":")
    return getattr(importlib.import_module(module), name)


def execute(task: Task, out: str, root_seed: int, report: Callable[[int], None] | None = None) -> dict:
    """Run one task into its folder and write its finished marker; returns the marker's content."""
    d = task.folder(Path(out))
    d.mkdir(parents=True, exist_ok=True)
    for stale in d.glob(".*.tmp"):   # left by a write that was killed (the run's folder lock is held)
        stale.unlink(missing_ok=True)
    seed = seed_for(root_seed, task.variant, task.realization)
    ctx = Context(config=task.config, seed=seed, dir=d, report=report or _FileReport(d))
    started = datetime.now(timezone.utc).isoformat(timespec="seconds")
    t0 = time.perf_counter()
    summary = _resolve(task.fn)(ctx)
    (d / _PROGRESS).unlink(missing_ok=True)
    files = {p.name: file_digest(p) for p in sorted(d.iterdir())
             if p.is_file() and not p.name.startswith(".") and p.name != FINISHED}
    record = {"task": {k: v for k, v in asdict(task).items() if k != "config"}, "config": task.config,
              "seed": _seed_record(seed), "versions": versions(), "started": started,
              "wall_seconds": round(time.perf_counter() - t0, 3), "summary": summary, "files": files}
    write_json(d / FINISHED, record)
    return record


# ------------------------------------------------------------------------------ driver side
def _check(tasks: list[Task], out: Path, root_seed: int, resume: bool) -> list[Task]:
    """The tasks still to run; refuses bad tasks and folders, writing nothing."""
    if isinstance(root_seed, bool) or not isinstance(root_seed, (int, np.integer)) or root_seed < 0:
        raise ValueError(f"seed must be an integer >= 0, got {root_seed!r}")
    seen = set()
    protocols: dict[str, dict] = {}
    for t in tasks:
        if not _NAME.match(t.variant):
            raise ValueError(f"variant {t.variant!r} is not a usable folder name (letters, digits, . _ -)")
        if isinstance(t.realization, bool) or not isinstance(t.realization, (int, np.integer)) or t.realization < 0:
            raise ValueError(f"realization must be an integer >= 0, got {t.realization!r}")
        if (t.variant, t.realization) in seen:
            raise ValueError(f"realization {t.realization} of {t.variant} is listed twice")
        seen.add((t.variant, t.realization))
        json.dumps(t.config)  # must be recordable
        mine = _protocol(t.fn, t.config, root_seed)
        first = protocols.setdefault(t.variant, mine)
        if first != mine:
            raise ValueError(f"the tasks of {t.variant} differ in {_mismatch(first, mine)}; one variant folder "
                             f"holds one protocol")
    check_results_dir(out)
    for variant, mine in protocols.items():   # the folder's protocol: that of any finished realization
        v = out / variant
        if not v.is_dir():
            continue
        for d in sorted(p for p in v.iterdir() if _REALIZATION.match(p.name) and (p / FINISHED).exists()):
            rec = read_record(d)
            theirs = _protocol(rec["task"]["fn"], rec["config"], rec["seed"]["entropy"])
            if theirs != mine:
                raise ValueError(f"{d} was run with a different {_mismatch(theirs, mine)}; a results folder holds "
                                 f"one protocol: use another results folder")
    todo = []
    for t in tasks:
        d = t.folder(out)
        if d.exists() and not resume:
            raise ValueError(f"{d} exists already; pass --resume to keep finished realizations, or choose "
                             f"another results folder")
        if not (d / FINISHED).exists():
            if t.check is not None:
                _resolve(t.check)(t.config, seed_for(root_seed, t.variant, t.realization), d)
            todo.append(t)
            continue
        rec = read_record(d)
        if rec["seed"] != _seed_record(seed_for(root_seed, t.variant, t.realization)):
            raise ValueError(f"{d} was run with a different seed; use another results folder")
        check_files(d, rec)
    return todo


def plan(tasks: list[Task], out: Path, *, resume: bool = False, seed: int = 0) -> list[Task]:
    """The tasks :func:`run_tasks` would run, after every check it makes before writing (``ValueError``
    for anything it would refuse); writes nothing.  For dry runs."""
    return _check(tasks, Path(out), seed, resume)


@contextmanager
def _naming(t: Task):
    """Re-raise a task's failure as a :class:`TaskError` that names the realization."""
    try:
        yield
    except Exception as e:
        raise TaskError(t, e) from e


def _read_progress(d: Path) -> int:
    try:
        return int((d / _PROGRESS).read_text())
    except (FileNotFoundError, ValueError):
        return 0


def run_tasks(tasks: list[Task], out: Path, *, jobs: int = 1, scheduler: str | None = None,
              resume: bool = False, seed: int = 0, progress: bool = True, unit: str = "episodes") -> dict:
    """Run every task not yet finished; returns ``{"ran", "skipped", "seconds"}``.

    ``seed`` is the root seed; progress bars (realizations and ``unit``) go to stderr on a terminal,
    and elsewhere (a log file) a :class:`LogLines` line every 5 minutes.
    Bad tasks, folders or an unreachable scheduler raise ``ValueError`` before anything is written;
    a failing task stops the run (finished realizations stay) with a :class:`TaskError` (a
    ``RuntimeError``) naming it; a variant folder another run is writing is refused.
    """
    from contextlib import ExitStack
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    out = Path(out)
    t0 = time.perf_counter()
    _check(tasks, out, seed, resume)            # everything refusable is refused before the first write
    with _sigterm_interrupts():
        backend = _Dask(scheduler) if scheduler else _Local(jobs) if jobs > 1 else None
        try:
            with ExitStack() as locks:
                prepare_results_dir(out)
                for variant in dict.fromkeys(t.variant for t in tasks):
                    locks.enter_context(folder_lock(out / variant))
                todo = _check(tasks, out, seed, resume)   # again, under the locks: another run may have finished some
                _run(todo, out, seed, backend, progress, unit)
        except BaseException:
            if backend is not None:
                backend.close(abort=True)
                backend = None
            raise
        finally:
            if backend is not None:
                backend.close()
    return {"ran": len(todo), "skipped": len(tasks) - len(todo), "seconds": round(time.perf_counter() - t0, 3)}


class LogLines:
    """Progress for a log file: a plain line on ``stream`` at most every ``every_s`` seconds.

    A run in the background (``nohup hsa train ... > run.log 2>&1 &``) has no terminal for a bar;
    this writes a line such as ``episodes: 5,000 of 30,000 (16.7 %), 0.52 h into this run; about 2.6 h
    left at this rate`` instead.  The rate is that since the previous line (the first window opens at the
    first report), so it follows a run that slows down, and a resumed run, whose first report is the
    units its checkpoint restored, does not count them as done in no time.
    It has the part of tqdm's interface that :func:`run_tasks` uses (``n``, ``update``, a context
    manager).  ``clock`` is injectable for tests.

    >>> import io
    >>> t = iter([0.0, 5.0, 600.0, 900.0])
    >>> s = io.StringIO()
    >>> with LogLines(100, "episodes", every_s=300, stream=s, clock=lambda: next(t)) as bar:
    ...     bar.update(40); bar.update(20); bar.update(20)    # 40 restored, then 20 in 595 s, 20 in 300 s
    >>> print(s.getvalue(), end="")
    episodes: 60 of 100 (60.0 %), 0.17 h into this run; about 0.33 h left at this rate
    episodes: 80 of 100 (80.0 %), 0.25 h into this run; about 0.08 h left at this rate
    """

    def __init__(self, total: int, unit: str, *, every_s: float = 300.0, stream=None, clock=time.monotonic):
        self.total, self.unit, self.every_s, self.n = int(total), unit, float(every_s), 0
        self.stream, self.clock = stream if stream is not None else sys.stderr, clock
        self.t0 = self.last = clock()
        self.mark: tuple[int, float] | None = None   # (units, time) where the rate's window starts

    def update(self, k: int = 1) -> None:
        self.n += int(k)
        now = self.clock()
        if self.mark is None:     # the first report (on a resume: the units restored) opens the first window
            self.mark = (self.n, now)
            return
        n0, t0 = self.mark
        if now - self.last < self.every_s or self.n <= n0 or now <= t0:
            return
        left = (now - t0) * max(self.total - self.n, 0) / (self.n - n0) / 3600
        self.last, self.mark = now, (self.n, now)
        print(f"{self.unit}: {self.n:,} of {self.total:,} ({100 * self.n / max(self.total, 1):.1f} %), "
              f"{(now - self.t0) / 3600:.2f} h into this run; about {left:.2f} h left at this rate",
              file=self.stream, flush=True)

    def __enter__(self) -> "LogLines":
        return self

    def __exit__(self, *exc) -> None:
        return None


def _run(todo: list[Task], out: Path, seed: int, backend, progress: bool, unit: str) -> None:
    from .progress import bar, bars_shown
    bars = bars_shown(progress)
    units = sum(t.units for t in todo)
    lines = progress and not bars   # a log file: a plain line every 5 minutes instead of bars
    with bar(total=len(todo), desc="realizations", unit="run", position=0, progress=bars) as bar_r, \
            (LogLines(units, unit) if lines else
             bar(total=units, desc=unit, unit="", unit_scale=True, position=1, progress=bars)) as bar_u:
        if backend is None:
            for t in todo:
                with _naming(t):
                    execute(t, str(out), seed, report=bar_u.update)
                bar_r.update(1)
        else:
            _run_pool(backend, todo, out, seed, bar_r, bar_u)


def _exit_with_parent(parent: int) -> None:
    """Worker initializer: end this worker when the process that started it dies (``kill -9``
    included), instead of taking queued realizations or idling forever.  On Linux the kernel sends
    SIGKILL at once (``PR_SET_PDEATHSIG``); everywhere a thread polls the parent once a second."""
    try:
        import ctypes
        import signal
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signal.SIGKILL), 0, 0, 0)   # PR_SET_PDEATHSIG = 1
    except (OSError, AttributeError, ValueError):
        pass
    if os.getppid() != parent:  # died before we got here
        os._exit(1)

    def watch() -> None:
        while True:
            time.sleep(1.0)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, name="hsa-parent-watch", daemon=True).start()


class _Local:
    """``jobs`` worker processes on this machine; each ends when this process dies."""

    def __init__(self, jobs: int):
        self.pool = cf.ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"),
                                           initializer=_exit_with_parent, initargs=(os.getpid(),))

    def submit(self, task: Task, out: Path, seed: int):
        return self.pool.submit(execute, task, str(out), seed)

    def wait(self, pending: set) -> tuple[set, set]:
        done, pending = cf.wait(pending, timeout=0.25, return_when=cf.FIRST_COMPLETED)
        return set(done), set(pending)

    def close(self, abort: bool = False) -> None:
        """Wait for the workers to end; ``abort``: stop the running tasks first (their writes are atomic)."""
        if abort:
            for p in list((getattr(self.pool, "_processes", None) or {}).values()):   # no public API before 3.14
                p.terminate()
        self.pool.shutdown(cancel_futures=True)


class _Dask:
    """A running ``dask.distributed`` cluster; only this client is closed at the end."""

    def __init__(self, address: str):
        import distributed
        try:
            self.client = distributed.Client(address, timeout="10s")
        except (OSError, ValueError, TypeError) as e:
            raise ValueError(f"cannot reach a Dask scheduler at {address!r}: {e}") from None

    def submit(self, task: Task, out: Path, seed: int):
        return self.client.submit(execute, task, str(out), seed, pure=False,
                                  key=f"hsa-{task.variant}-r{task.realization:04d}-{time.time_ns()}")

    def wait(self, pending: set) -> tuple[set, set]:
        import distributed
        try:
            done, pending = distributed.wait(list(pending), timeout=0.25, return_when="FIRST_COMPLETED")
        except TimeoutError:
            return set(), pending
        return set(done), set(pending)

    def close(self, abort: bool = False) -> None:
        self.client.close()


def _run_pool(backend, todo, out, seed, bar_r, bar_u) -> None:
    """Submit every task, then poll: collect finished ones, read the running ones' progress files."""
    running = {backend.submit(t, out, seed): t for t in todo}
    pending, finished_units = set(running), 0
    while pending:
        done, pending = backend.wait(pending)
        for f in done:
            t = running[f]
            with _naming(t):
                f.result()
            finished_units += t.units
            bar_r.update(1)
        live = sum(_read_progress(running[f].folder(out)) for f in pending)
        if finished_units + live > bar_u.n:   # no empty updates: a first report opens LogLines' rate window
            bar_u.update(finished_units + live - bar_u.n)
