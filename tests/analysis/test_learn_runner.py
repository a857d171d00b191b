"""Realizations: seeds, atomic results, resume, refusals, and the same bits locally and on Dask."""
import json
import os

import pytest

from analysis.runner import FINISHED, Task, run_tasks, seed_for
from analysis.tabular import tabular_tasks
from hsa_theory.learners import TabularConfig

SMALL = [TabularConfig(m=4, n=2, episodes=3000), TabularConfig(variant="lookahead", m=4, n=2, episodes=500)]


def _bytes(out):
    return {str(p.relative_to(out)): p.read_bytes() for p in sorted(out.rglob("episodes.parquet"))}


@pytest.mark.slow
def test_same_bits_for_one_job_two_jobs_and_a_dask_cluster(tmp_path):
    from distributed import LocalCluster
    tasks = tabular_tasks(SMALL, range(3))
    run_tasks(tasks, tmp_path / "one", jobs=1, progress=False)
    run_tasks(tasks, tmp_path / "two", jobs=2, progress=False)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=":0") as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        run_tasks(tasks, tmp_path / "dask", scheduler=cluster.scheduler_address, progress=False)
    one = _bytes(tmp_path / "one")
    assert len(one) == 6 and one == _bytes(tmp_path / "two") == _bytes(tmp_path / "dask")
    run_tasks(tasks, tmp_path / "seed1", seed=1, progress=False)
    assert _bytes(tmp_path / "seed1") != one


def test_seeds_come_from_root_variant_and_realization_only():
    state = lambda *a: seed_for(*a).generate_state(4).tolist()  # noqa: E731
    assert state(0, "v", 3) == state(0, "v", 3)
    assert len({str(state(0, "v", 3)), str(state(1, "v", 3)), str(state(0, "w", 3)), str(state(0, "v", 4))}) == 4


def _demo(draws, realizations, variant="demo"):
    return [Task("analysis.runner:example_task", {"draws": d}, variant, r, units=max(d, 0))
            for r, d in zip(realizations, draws)]


def test_finished_marker_records_the_run(tmp_path):
    run_tasks(_demo([5], [0]), tmp_path, seed=7, progress=False)
    rec = json.loads((tmp_path / "demo" / "r0000" / FINISHED).read_text())
    assert rec["config"] == {"draws": 5} and rec["task"]["fn"] == "analysis.runner:example_task"
    assert rec["seed"]["entropy"] == 7 and rec["seed"]["spawn_key"][1] == 0
    assert {"numpy", "numba", "python"} <= set(rec["versions"]) and rec["wall_seconds"] >= 0
    assert set(rec["summary"]) == {"mean"}
    assert sorted(p.name for p in (tmp_path / "demo" / "r0000").iterdir()) == [FINISHED, "draws.parquet"]


def test_a_failing_task_keeps_what_finished_and_resume_completes(tmp_path, monkeypatch):
    import analysis.runner as runner
    real = runner.example_task

    def flaky(ctx):                                 # realization 2 fails (in this process: jobs=1)
        if ctx.dir.name == "r0002":
            raise ZeroDivisionError("boom")
        return real(ctx)

    tasks = _demo([3, 3, 3, 3], range(4))
    monkeypatch.setattr(runner, "example_task", flaky)
    with pytest.raises(RuntimeError, match="realization 2 of demo failed: ZeroDivisionError: boom"):
        run_tasks(tasks, tmp_path, progress=False)
    monkeypatch.setattr(runner, "example_task", real)
    d = tmp_path / "demo"
    assert (d / "r0000" / FINISHED).exists() and (d / "r0001" / FINISHED).exists()
    assert list((d / "r0002").iterdir()) == []      # nothing half-written
    stamp = os.stat(d / "r0000" / FINISHED).st_mtime_ns
    report = run_tasks(tasks, tmp_path, resume=True, progress=False)
    assert (report["ran"], report["skipped"]) == (2, 2)
    assert os.stat(d / "r0000" / FINISHED).st_mtime_ns == stamp
    assert all((d / f"r{r:04d}" / FINISHED).exists() for r in range(4))


def test_refusals_write_nothing(tmp_path):
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    with pytest.raises(ValueError, match="not written by hsa-toolkit"):
        run_tasks(_demo([3], [0]), foreign, progress=False)
    assert [p.name for p in foreign.iterdir()] == ["notes.txt"]

    ours = tmp_path / "ours"
    run_tasks(_demo([3], [0]), ours, progress=False)
    before = sorted(str(p) for p in ours.rglob("*"))
    with pytest.raises(ValueError, match="pass --resume"):
        run_tasks(_demo([3, 3], [0, 1]), ours, progress=False)
    with pytest.raises(ValueError, match=r"different draws \(3, not 4\)"):
        run_tasks(_demo([4, 4], [0, 1]), ours, resume=True, progress=False)
    with pytest.raises(ValueError, match="different seed"):
        run_tasks(_demo([3, 3], [0, 1]), ours, resume=True, seed=1, progress=False)
    with pytest.raises(ValueError, match="listed twice"):
        run_tasks(_demo([3, 3], [1, 1]), ours, progress=False)
    with pytest.raises(ValueError, match="folder name"):
        run_tasks(_demo([3], [1], variant="../up"), ours, progress=False)
    with pytest.raises(ValueError, match="jobs"):
        run_tasks(_demo([3], [1]), ours, jobs=0, progress=False)
    with pytest.raises(ValueError, match="cannot reach a Dask scheduler"):
        run_tasks(_demo([3], [1]), tmp_path / "never", scheduler="no-port-here", progress=False)
    assert not (tmp_path / "never").exists()
    assert sorted(str(p) for p in ours.rglob("*")) == before


def test_log_lines_wait_every_s_between_lines():
    import io
    from analysis.runner import LogLines
    clock, s = iter([0.0, 10.0, 299.0, 301.0, 400.0, 700.0]), io.StringIO()
    bar = LogLines(40, "episodes", every_s=300, stream=s, clock=lambda: next(clock))
    for _ in range(5):
        bar.update(8)
    lines = s.getvalue().splitlines()
    assert bar.n == 40 and len(lines) == 2           # at 301 s and 700 s; 10, 299 and 400 s are too soon
    # the rate starts at the first report (8 at 10 s): 16 more in 291 s, so 16 left take 291 s more
    assert lines[0] == "episodes: 24 of 40 (60.0 %), 0.08 h into this run; about 0.08 h left at this rate"
    assert lines[1].startswith("episodes: 40 of 40 (100.0 %), 0.19 h into this run; about 0.00 h left")


def test_log_lines_do_not_count_restored_units_as_done_in_no_time():
    import io
    from analysis.runner import LogLines
    clock, s = iter([0.0, 2.0, 3602.0]), io.StringIO()
    bar = LogLines(30_000, "episodes", every_s=300, stream=s, clock=lambda: next(clock))
    bar.update(25_000)     # a checkpoint restored 25,000 episodes
    bar.update(2_500)      # an hour for 2,500 more: 2,500 left take another hour, not 0.1 h
    assert s.getvalue() == "episodes: 27,500 of 30,000 (91.7 %), 1.00 h into this run; about 1.00 h left at this rate\n"


def test_a_run_into_a_log_file_writes_progress_lines(tmp_path, monkeypatch, capsys):
    import functools
    import analysis.runner as runner
    monkeypatch.setattr(runner, "LogLines", functools.partial(runner.LogLines, every_s=0.0))
    run_tasks(_demo([4, 4], range(2)), tmp_path / "a", progress=True)   # stderr is captured: not a terminal
    err = capsys.readouterr().err.splitlines()
    assert err and err[-1].startswith("episodes: 8 of 8 (100.0 %)")
    run_tasks(_demo([4, 4], range(2)), tmp_path / "b", progress=False)
    assert capsys.readouterr().err == ""
