"""Hardening, second round (issue 46), the readers: the figure scripts, the studies and ``hsa report`` read result
folders through one reader (:func:`analysis.curves.pooled`) that pools one config only and checks every record file
against its realization's marker; the report refuses a ``--data`` that is not a folder, a damaged record and a
second writer; every script's bad option is one line.  Each refusal is one line on stderr and exit status 2, with
the output folder unchanged byte for byte.  The corruption fuzzer damages each record file of a finished
realization in turn, for each domain that has a figure script."""
import contextlib
import importlib
import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from clitools import snapshot as _snapshot
from records import cnn_run

from analysis.report.context import DATA, Context
from analysis.runner import FINISHED

ROOT = Path(__file__).resolve().parents[2]


def _small(fn):
    def small(self, m, n, *a, **k):
        return fn(self, min(m, 4), min(n, 1), *a, **k)
    return small


@pytest.fixture(autouse=True)
def fast(monkeypatch):
    """The report's exact tools at m = 4, n = 1 (seconds instead of a minute): the rows' logic, not their numbers."""
    monkeypatch.setattr(Context, "counts", _small(Context.counts))
    monkeypatch.setattr(Context, "verify", _small(Context.verify))


def _run(module: str, args: list[str], capsys) -> tuple[int, str, str]:
    """``python -m module args`` in this process: (exit status, stdout, stderr)."""
    import matplotlib.pyplot as plt
    main = importlib.import_module(module).main
    try:
        code = main(args)
    except SystemExit as e:
        code = e.code
    finally:
        plt.close("all")   # a refused script leaves its figure open in this process (a real process ends)
    out, err = capsys.readouterr()
    return code, out, err


def _report(data: Path, out: Path, capsys) -> tuple[int, str, str]:
    return _run("analysis.cli", ["report", "--out", str(out), "--data", str(data)], capsys)


def _refused(code: int, err: str, *words: str) -> None:
    assert code == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    for w in words:
        assert w in err, (w, err)


# ---------------------------------------------------------------------------------------- record folders
def bottles_data(data: Path, preset: str = "cpu", realizations=range(3)) -> Path:
    """Finished bottles realizations of ``preset`` with and without clutter, in ``data/bottles``."""
    import dataclasses

    from hsa_full.agents.config import preset as train_preset
    rng = np.random.default_rng(0)
    cfg = train_preset(preset, domain="bottles", variant="standard")
    for extra in ((), ("n_clutter=3",)):
        c = dataclasses.replace(cfg, world_settings=cfg.world_settings + extra)
        for r in realizations:
            cnn_run(data / "bottles", c, preset, r, rng)
    return data / "bottles"


def upright_data(data: Path) -> Path:
    from hsa_full.agents.config import preset
    rng = np.random.default_rng(1)
    for r in range(2):
        cnn_run(data / "upright", preset("cpu", levels="L123"), "cpu", r, rng)
    return data / "upright"


def sixdof_data(data: Path) -> Path:
    from analysis.sixdof import WORLD
    from hsa_full.agents.config import preset
    rng = np.random.default_rng(2)
    cfg = preset("cpu", domain="sixdof", world_settings=(*WORLD, "task=blocks"))
    for r in range(2):
        cnn_run(data / "sixdof", cfg, "cpu", r, rng)
    return data / "sixdof"


def tabular_data(data: Path) -> Path:
    from analysis.runner import run_tasks
    from analysis.tabular import tabular_tasks
    from hsa_theory.learners import TabularConfig
    cfgs = [TabularConfig(m=4, n=1, episodes=1000), TabularConfig(m=4, n=1, episodes=1000, sensor="faulty")]
    run_tasks(tabular_tasks(cfgs, range(2)), data / "tabular", progress=False)
    return data / "tabular"


DOMAINS = {
    "tabular": (tabular_data, "standard-reduced-sarsa", "paper_figs.tabular_faulty", []),
    "upright": (upright_data, "standard-L123-cpu", "paper_figs.upright_levels", ["--segment", "100"]),
    "bottles": (bottles_data, "standard-bottles-cpu", "paper_figs.bottles_curves", ["--segment", "100"]),
    "sixdof": (sixdof_data, "standard-sixdof-rewardsshaped-level1_on_pointstrue-taskblocks-cpu",
               "paper_figs.sixdof_table", None),
}
"""Per domain: the records it writes, the variant damaged, the figure script reading it and its options."""


def _figure(domain: str, runs: Path, out: Path, capsys):
    module, opts = DOMAINS[domain][2], DOMAINS[domain][3]
    args = ["table", str(runs), "--out", str(out)] if opts is None else [str(runs), "--out", str(out), *opts]
    return _run(module, args, capsys)


@pytest.fixture(scope="module")
def domains(tmp_path_factory):
    """Each domain's clean records (``<base>/<domain>/data/<domain>``)."""
    base = tmp_path_factory.mktemp("domains")
    return {name: make(base / name / "data") for name, (make, *_rest) in DOMAINS.items()}


# --------------------------------------------------------------------------------------------- row 3
def _bottles_copy(tmp_path: Path) -> Path:
    data = tmp_path / "data"
    shutil.copytree(DATA / "bottles", data / "bottles", ignore=shutil.ignore_patterns("topn", "bottles_cross.json"))
    return data


def _set_lr(d: Path, lr: float, files=("task.json", "config.json")) -> None:
    for name in files:
        rec = json.loads((d / name).read_text())
        (rec["config"] if name == "task.json" else rec["config"]["train"])["lr"] = lr
        (d / name).write_text(json.dumps(rec))


@pytest.mark.parametrize("module", ["paper_figs.bottles_curves", "paper_figs.bottles_table"])
def test_a_realization_of_another_lr_is_refused_by_the_bottles_figures(module, tmp_path, capsys):
    data = _bottles_copy(tmp_path)
    _set_lr(data / "bottles" / "standard-bottles-cpu" / "r0001", 0.01)
    out = tmp_path / "out"
    out.mkdir()
    before = _snapshot(out)
    code, _, err = _run(module, [str(data / "bottles"), "--out", str(out)], capsys)
    _refused(code, err, "r0001", "lr")
    assert _snapshot(out) == before


def test_a_realization_of_another_lr_is_refused_by_the_report(tmp_path, capsys):
    data = _bottles_copy(tmp_path)
    _set_lr(data / "bottles" / "standard-bottles-cpu" / "r0001", 0.01)
    code, _, err = _report(data, tmp_path / "rep", capsys)
    _refused(code, err, "r0001", "lr")
    assert not (tmp_path / "rep").exists()


def test_an_edited_task_json_alone_is_refused(tmp_path, capsys):
    """The marker keeps the protocol; a task.json edited behind it no longer holds what the marker records."""
    data = _bottles_copy(tmp_path)
    _set_lr(data / "bottles" / "standard-bottles-cpu" / "r0002", 0.01, files=("task.json",))
    code, _, err = _run("paper_figs.bottles_table", [str(data / "bottles"), "--out", str(tmp_path / "o")], capsys)
    _refused(code, err, "r0002", "task.json")


def test_the_sixdof_readers_refuse_another_config(domains, tmp_path, capsys):
    runs = tmp_path / "sixdof"
    shutil.copytree(domains["sixdof"], runs)
    _set_lr(runs / DOMAINS["sixdof"][1] / "r0001", 0.01)
    code, _, err = _figure("sixdof", runs, tmp_path / "o", capsys)
    _refused(code, err, "r0001", "lr")


def test_threads_do_not_split_a_folder(tmp_path, capsys):
    """Fitting networks on more threads changes the speed, never the numbers: such realizations pool (the trainers'
    rule, analysis.upright.normalise_config)."""
    data = _bottles_copy(tmp_path)
    d = data / "bottles" / "standard-bottles-cpu" / "r0001"
    rec = json.loads((d / FINISHED).read_text())
    rec["config"]["threads"] = 2
    (d / FINISHED).write_text(json.dumps(rec))
    code, out, err = _run("paper_figs.bottles_curves", [str(data / "bottles"), "--out", str(tmp_path / "o")], capsys)
    assert code == 0, err
    assert "3 finished (r0000, r0001, r0002)" in out


# --------------------------------------------------------------------------------------------- row 4
@pytest.mark.parametrize("kind", ["missing", "file"])
def test_report_data_must_be_a_folder(kind, tmp_path, capsys):
    data = tmp_path / "no-such-folder"
    if kind == "file":
        data = tmp_path / "records.txt"
        data.write_text("not a folder\n")
    code, _, err = _report(data, tmp_path / "rep", capsys)
    _refused(code, err, "--data", str(data))
    assert not (tmp_path / "rep").exists()


# --------------------------------------------------------------------------------------------- row 5
TOPN = [("list", "[]"), ("text", "not json"), ("no configurations", '{"episodes": 30}'),
        ("bad configuration", '{"episodes": 30, "configurations": [{"rank": "p", "n": 1, "placed": 0.5}]}'),
        ("wrong types", '{"episodes": "30", "configurations": []}')]


@pytest.mark.slow
@pytest.mark.parametrize("name,text", TOPN, ids=[t[0] for t in TOPN])
def test_a_damaged_topn_record_is_named(name, text, tmp_path, capsys):
    data = tmp_path / "data"
    (data / "bottles" / "topn").mkdir(parents=True)
    (data / "bottles" / "topn" / "bottles_topn.json").write_text(text)
    out = tmp_path / "rep"
    out.mkdir()
    before = _snapshot(out)
    code, _, err = _report(data, out, capsys)
    _refused(code, err, "bottles_topn.json")
    assert _snapshot(out) == before


SUMMARY = [("wall_s text", {"wall_s": "long"}), ("timers_s list", {"timers_s": [1, 2]}),
           ("load text", {"load_average_1min": "high"})]


@pytest.mark.parametrize("name,change", SUMMARY, ids=[s[0] for s in SUMMARY])
def test_a_summary_of_wrong_types_is_named(name, change, tmp_path, capsys):
    """A summary.json whose fields have the wrong types (its marker updated with it) is named, not a traceback."""
    from records import rewrite_file
    data = _bottles_copy(tmp_path)
    d = data / "bottles" / "standard-bottles-cpu" / "r0000"
    s = json.loads((d / "summary.json").read_text())
    rewrite_file(d, "summary.json", json.dumps({**s, **change}).encode())
    code, _, err = _report(data, tmp_path / "rep", capsys)
    _refused(code, err, "summary.json")


# -------------------------------------------------------------------------------------------- row 10
def test_bottles_curves_finds_the_tiny_runs(tmp_path, capsys):
    runs = bottles_data(tmp_path / "data", preset="tiny", realizations=range(2))
    assert (runs / "standard-bottles-set_size8-tiny").is_dir()
    code, out, err = _run("paper_figs.bottles_curves", [str(runs), "--preset", "tiny", "--segment", "100",
                                                        "--out", str(tmp_path / "o")], capsys)
    assert code == 0, err
    assert "standard-bottles-set_size8-tiny): 2 finished" in out
    assert "standard-bottles-set_size8-n_clutter3-tiny): 2 finished" in out


# -------------------------------------------------------------------------------------------- row 11
SCRIPTS = sorted(f"{p.parent.relative_to(ROOT).as_posix().replace('/', '.')}.{p.stem}"
                 for folder in ("paper_figs", "paper_figs/extra", "investigations") for p in (ROOT / folder).glob("*.py")
                 if not p.stem.startswith("_") and "\ndef main(" in p.read_text())


def test_the_script_list_is_complete():
    assert len(SCRIPTS) >= 25 and "paper_figs.bottles_curves" in SCRIPTS and "investigations.bottles_topn" in SCRIPTS


@pytest.mark.parametrize("module", SCRIPTS)
def test_a_bad_option_is_one_line(module, capsys):
    code, out, err = _run(module, ["--no-such-option"], capsys)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith(f"python -m {module}: error: "), err


# -------------------------------------------------------------------------------------------- row 18
def test_a_second_report_into_a_folder_being_written_is_refused(tmp_path, capsys):
    from analysis.results import folder_lock, prepare_results_dir
    out = prepare_results_dir(tmp_path / "rep")
    (tmp_path / "empty").mkdir()
    with folder_lock(out):
        before = _snapshot(out)
        code, _, err = _report(tmp_path / "empty", out, capsys)
        assert _snapshot(out) == before
    _refused(code, err, "being written by another hsa run")
    assert not (out / "REPORT.md").exists()


# ----------------------------------------------------------------------------------- corruption fuzzer
FILES = {"tabular": ("config.json", "episodes.parquet"),
         "upright": ("config.json", "task.json", "summary.json", "episodes.parquet", "rounds.parquet")}
FILES["bottles"] = FILES["sixdof"] = FILES["upright"]
DAMAGES = ("truncate", "zero", "swap", "delete")


def _damage(d: Path, name: str, how: str) -> None:
    p = d / name
    data = p.read_bytes()
    if how == "truncate":
        p.write_bytes(data[: len(data) // 2])
    elif how == "zero":
        p.write_bytes(bytes(len(data)))
    elif how == "swap":   # with the same file of another realization of the folder
        q = d.parent / "r0000" / name
        other = q.read_bytes()
        assert other != data
        q.write_bytes(data)
        p.write_bytes(other)
    else:
        p.unlink()


QUICK = {("tabular", "episodes.parquet", "swap"), ("upright", "summary.json", "swap"),
         ("upright", "rounds.parquet", "truncate"), ("bottles", "summary.json", "swap"), ("bottles", "config.json", "zero"),
         ("sixdof", "task.json", "swap"), ("sixdof", "episodes.parquet", "swap"), ("bottles", "config.json", "delete")}
"""The quick tier's damages: one per domain that start commit 9c8b09d let through, and two it already refused."""
FUZZ = [pytest.param(dom, name, how, marks=() if (dom, name, how) in QUICK else pytest.mark.slow,
                     id=f"{dom}-{name}-{how}")
        for dom in DOMAINS for name in FILES[dom] for how in DAMAGES]


@pytest.fixture(scope="module")
def clean(domains, tmp_path_factory):
    """What the figure script and the report print on each domain's clean records (both exit 0)."""
    out = {}
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(Context, "counts", _small(Context.counts))
        mp.setattr(Context, "verify", _small(Context.verify))
        for dom, runs in domains.items():
            base = tmp_path_factory.mktemp(f"clean_{dom}")
            with _captured() as cap:
                fig = _figure(dom, runs, base / "fig", cap)
                rep = _report(runs.parent, base / "rep", cap)
            assert fig[0] == 0 and rep[0] == 0, (dom, fig, rep)
            out[dom] = {"figure": fig[1], "report": json.loads((base / "rep" / "report.json").read_text())["rows"]}
    return out


@contextlib.contextmanager
def _captured():
    """A capsys stand-in for a module-scoped fixture: stdout and stderr read back by ``readouterr``."""
    import io
    import sys

    class Cap:
        def readouterr(self):
            o, e = sys.stdout.getvalue(), sys.stderr.getvalue()
            sys.stdout.seek(0), sys.stdout.truncate(), sys.stderr.seek(0), sys.stderr.truncate()
            return o, e
    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        yield Cap()


def _rows(rows: list[dict]) -> list:
    return [(r["id"], r["ours_text"], r["status"]) for r in rows]


@pytest.mark.slow
@pytest.mark.parametrize("dom,name,how", FUZZ)
def test_damaged_records_are_refused_or_left_out(dom, name, how, domains, clean, tmp_path, capsys):
    """Each damage of a finished realization's record file ends in a one-line refusal (exit 2), or, where the
    damage unmakes the realization (its marker gone: an unfinished run), in that realization left out: never in
    exit 0 with the damaged file counted."""
    data = tmp_path / "data"
    shutil.copytree(domains[dom].parent, data)
    runs = data / dom
    _damage(runs / DOMAINS[dom][1] / "r0001", name, how)
    fig = _figure(dom, runs, tmp_path / "fig", capsys)
    rep = _report(data, tmp_path / "rep", capsys)
    for code, out, err in (fig, rep):
        assert code in (0, 2), err
        if code == 2:
            _refused(code, err)
    if (name, how) == ("config.json", "delete"):   # an unfinished realization: left out, so the numbers change
        assert fig[0] == 0 and fig[1] != clean[dom]["figure"]
        assert rep[0] == 0
        if dom != "sixdof":   # (the report's 6-DoF rows read the evaluation records, not these)
            assert _rows(json.loads((tmp_path / "rep" / "report.json").read_text())["rows"]) != _rows(clean[dom]["report"])
    else:
        assert fig[0] == 2 and rep[0] == 2, (fig, rep)
