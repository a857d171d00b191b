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
  wall time and summary.  It is the *finished marker*: a realization is done iff it exists.

Layout: ``OUT/.hsa-toolkit`` (the ownership marker of :mod:`analysis.results`) and
``OUT/<variant>/r0000/``, ``r0001/``, ...  Before anything runs, a folder that is not ours is
refused, and so is a task whose folder exists already unless ``resume`` is set; resuming skips
finished realizations (after checking that their recorded task, config and seed are this task's)
and runs unfinished ones again in their folder.

``jobs`` local worker processes run the tasks (``jobs=1``: this process);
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
import re
import sys
import time
import zlib
from concurrent import futures as cf
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

import numpy as np

from .results import prepare_results_dir, versions, write_json, write_parquet, write_text

FINISHED = "config.json"
"""The file whose presence marks a realization finished."""
_PROGRESS = ".progress"
_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]*$")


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

    >>> int(seed_for(0, "demo", 1).generate_state(1)[0]) == int(seed_for(0, "demo", 1).generate_state(1)[0])
    True
    """
    return np.random.SeedSequence(int(root_seed), spawn_key=(zlib.crc32(variant.encode()), int(realization)))


def _seed_record(ss: np.random.SeedSequence) -> dict:
    return {"entropy": int(ss.entropy), "spawn_key": [int(k) for k in ss.spawn_key]}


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
    seed = seed_for(root_seed, task.variant, task.realization)
    ctx = Context(config=task.config, seed=seed, dir=d, report=report or _FileReport(d))
    started = datetime.now(timezone.utc).isoformat(timespec="seconds")
    t0 = time.perf_counter()
    summary = _resolve(task.fn)(ctx)
    record = {"task": {k: v for k, v in asdict(task).items() if k != "config"}, "config": task.config,
              "seed": _seed_record(seed), "versions": versions(), "started": started,
              "wall_seconds": round(time.perf_counter() - t0, 3), "summary": summary}
    write_json(d / FINISHED, record)
    (d / _PROGRESS).unlink(missing_ok=True)
    return record


# ------------------------------------------------------------------------------ driver side
def _check(tasks: list[Task], out: Path, root_seed: int, resume: bool) -> list[Task]:
    """The tasks still to run; refuses bad tasks and folders before anything is written."""
    seen = set()
    for t in tasks:
        if not _NAME.match(t.variant):
            raise ValueError(f"variant {t.variant!r} is not a usable folder name (letters, digits, . _ -)")
        if not isinstance(t.realization, (int, np.integer)) or t.realization < 0:
            raise ValueError(f"realization must be an integer >= 0, got {t.realization!r}")
        if (t.variant, t.realization) in seen:
            raise ValueError(f"realization {t.realization} of {t.variant} is listed twice")
        seen.add((t.variant, t.realization))
        json.dumps(t.config)  # must be recordable
    prepare_results_dir(out)
    todo = []
    for t in tasks:
        d = t.folder(out)
        if not d.exists():
            todo.append(t)
            continue
        if not resume:
            raise ValueError(f"{d} exists already; pass --resume to keep finished realizations, or choose "
                             f"another results folder")
        if not (d / FINISHED).exists():
            todo.append(t)
            continue
        rec = json.loads((d / FINISHED).read_text())
        mine = {"fn": t.fn, "config": json.loads(json.dumps(t.config)),
                "seed": _seed_record(seed_for(root_seed, t.variant, t.realization))}
        theirs = {"fn": rec["task"]["fn"], "config": rec["config"], "seed": rec["seed"]}
        if mine != theirs:
            diff = [k for k in mine if mine[k] != theirs[k]]
            if diff == ["config"]:
                a, b = theirs["config"], mine["config"]
                diff = [f"{k} ({a.get(k)!r}, not {b.get(k)!r})" for k in sorted(set(a) | set(b)) if a.get(k) != b.get(k)]
            raise ValueError(f"{d} was run with a different {', '.join(diff)}; use another results folder")
    return todo


@contextmanager
def _naming(t: Task):
    """Re-raise a task's failure as a ``RuntimeError`` that names the realization."""
    try:
        yield
    except Exception as e:
        raise RuntimeError(f"realization {t.realization} of {t.variant} failed: {type(e).__name__}: {e}") from e


def _read_progress(d: Path) -> int:
    try:
        return int((d / _PROGRESS).read_text())
    except (FileNotFoundError, ValueError):
        return 0


def run_tasks(tasks: list[Task], out: Path, *, jobs: int = 1, scheduler: str | None = None,
              resume: bool = False, seed: int = 0, progress: bool = True, unit: str = "episodes") -> dict:
    """Run every task not yet finished; returns ``{"ran", "skipped", "seconds"}``.

    ``seed`` is the root seed; progress bars (realizations and ``unit``) go to stderr on a terminal.
    A failing task stops the run (finished realizations stay) with a ``RuntimeError`` naming it.
    """
    from tqdm import tqdm
    if jobs < 1:
        raise ValueError(f"jobs must be >= 1, got {jobs}")
    out = Path(out)
    todo = _check(tasks, out, seed, resume)
    t0 = time.perf_counter()
    disable = not (progress and sys.stderr.isatty())
    bar_r = tqdm(total=len(todo), desc="realizations", unit="run", position=0, disable=disable)
    bar_u = tqdm(total=sum(t.units for t in todo), desc=unit, unit="", unit_scale=True, position=1,
                 disable=disable)
    try:
        if scheduler is None and jobs == 1:
            for t in todo:
                with _naming(t):
                    execute(t, str(out), seed, report=bar_u.update)
                bar_r.update(1)
        else:
            _run_pool(todo, out, seed, jobs, scheduler, bar_r, bar_u)
    finally:
        bar_u.close()
        bar_r.close()
    return {"ran": len(todo), "skipped": len(tasks) - len(todo), "seconds": round(time.perf_counter() - t0, 3)}


class _Local:
    """``jobs`` worker processes on this machine."""

    def __init__(self, jobs: int):
        self.pool = cf.ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"))

    def submit(self, task: Task, out: Path, seed: int):
        return self.pool.submit(execute, task, str(out), seed)

    def wait(self, pending: set) -> tuple[set, set]:
        done, pending = cf.wait(pending, timeout=0.25, return_when=cf.FIRST_COMPLETED)
        return set(done), set(pending)

    def close(self) -> None:
        self.pool.shutdown(cancel_futures=True)


class _Dask:
    """A running ``dask.distributed`` cluster; only this client is closed at the end."""

    def __init__(self, address: str):
        import distributed
        self.client = distributed.Client(address, timeout="10s")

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

    def close(self) -> None:
        self.client.close()


def _run_pool(todo, out, seed, jobs, scheduler, bar_r, bar_u) -> None:
    """Submit every task, then poll: collect finished ones, read the running ones' progress files."""
    backend = _Local(jobs) if scheduler is None else _Dask(scheduler)
    try:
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
            bar_u.update(finished_units + live - bar_u.n)
    finally:
        backend.close()
