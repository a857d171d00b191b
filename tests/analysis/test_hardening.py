"""Hardening (issue 11): every bad input of every subcommand from one table (one line on stderr, exit 2,
the results folder unchanged byte for byte), no pooling of unlike realizations, memory refusals before
allocating, workers that end with their driver, one line for failures inside tasks, a lock per folder."""
import contextlib
import errno
import importlib.util
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from analysis.cli import main
from clitools import run_cli as _cli, run_main as _main, snapshot as _snapshot

ROOT = Path(__file__).resolve().parents[2]
TAB = ["train", "tabular", "--m", "4", "--n", "1", "--episodes", "1000"]
UP = ["train", "upright", "--preset", "tiny", "--set", "n_episodes=16", "--set", "greedy_from=16", "--device", "cpu"]
TV = "standard-reduced-sarsa"          # the tabular variant folder
UV = "standard-L123-tiny"              # the upright variant folder


# ------------------------------------------------------------------------------------ results to damage
@pytest.fixture(scope="module")
def templates(tmp_path_factory):
    """Folders the bad inputs run against: finished tabular realizations, finished and half-done upright ones."""
    import torch
    torch.set_num_threads(1)
    from analysis.results import prepare_results_dir
    from analysis.runner import run_tasks, seed_for
    from analysis.tabular import tabular_tasks
    from analysis.upright import tasks, train_realization
    from hsa_full.agents.config import preset
    from hsa_theory.learners import TabularConfig
    base = tmp_path_factory.mktemp("templates")
    t = {name: base / name for name in ("empty", "file", "foreign", "dirpng", "tab", "up_done", "up_part")}
    for d in t.values():
        d.mkdir()
    (t["file"] / "FILE").write_text("a file, not a folder\n")
    (t["foreign"] / "foreign").mkdir()
    (t["foreign"] / "foreign" / "notes.txt").write_text("mine\n")
    (t["dirpng"] / "d.png").mkdir()
    run_tasks(tabular_tasks([TabularConfig(m=4, n=1, episodes=1000)], range(2)), t["tab"] / "runs", progress=False)
    cfg = preset("tiny", n_episodes=16, greedy_from=16)
    run_tasks(tasks(cfg, "tiny", [0], device="cpu", threads=1), t["up_done"] / "runs", progress=False)
    task = tasks(cfg, "tiny", [0], device="cpu", threads=1)[0]
    prepare_results_dir(t["up_part"] / "runs")
    train_realization(cfg, seed_for(0, UV, 0), task.folder(t["up_part"] / "runs"), device="cpu", threads=1, max_rounds=1)
    assert (task.folder(t["up_part"] / "runs") / "checkpoint.npz").exists()
    return t


def _write(rel: str, data):
    def damage(d: Path) -> None:
        p = d / rel
        p.write_bytes(data if isinstance(data, bytes) else data.encode())
    return damage


def _truncate(rel: str, keep: int):
    def damage(d: Path) -> None:
        p = d / rel
        p.write_bytes(p.read_bytes()[:keep])
    return damage


def _delete(rel: str):
    return lambda d: (d / rel).unlink()


def _shorter_parquet(rel: str):
    """A valid parquet with the right columns but fewer episodes, put in place of a realization's."""
    def damage(d: Path) -> None:
        p = d / rel
        pd.read_parquet(p).iloc[:100].to_parquet(p, index=False)
    return damage


def _edit_record(rel: str, change):
    def damage(d: Path) -> None:
        p = d / rel
        rec = json.loads(p.read_text())
        change(rec)
        p.write_text(json.dumps(rec))
    return damage


@contextlib.contextmanager
def _locked(d: Path):
    from analysis.results import folder_lock
    with folder_lock(d / "runs" / TV):
        yield


def _immutable(rel: str):
    """Hold ``rel`` immutable (``chattr +i``: not even root may write into it) around the call."""
    @contextlib.contextmanager
    def hold(d: Path):
        p = d / rel
        p.mkdir(exist_ok=True)
        if subprocess.run(["chattr", "+i", str(p)], capture_output=True).returncode != 0:
            pytest.skip("chattr +i is not available here")
        try:
            yield
        finally:
            subprocess.run(["chattr", "-i", str(p)], check=True)
    return hold


R1 = f"runs/{TV}/r0001"
UD = f"runs/{UV}/r0000"
BIG_MEMORY = "of memory"
CASES = [
    # id, argv, needle, template, damage (a function of the case folder), hold (a context around the call), env
    # ---------------------------------------------------------------- counts
    ("counts-m3", ["counts", "--m", "3"], "power of two"),
    ("counts-m0", ["counts", "--m", "0"], "power of two"),
    ("counts-mx", ["counts", "--m", "x"], "expected grid sides like"),
    ("counts-sweep-letters", ["counts", "--m", "2,x", "--n", "1-2"], "expected grid sides like"),
    ("counts-sweep-reversed", ["counts", "--n", "3-1"], "expected peg counts like"),
    ("counts-sweep-open", ["counts", "--tmax", "2-"], "expected tmax values like"),
    ("counts-sweep-long", ["counts", "--m", "1-100000"], "at most 64"),
    ("counts-sweep-m3", ["counts", "--m", "2,3", "--n", "1", "--out", "res"], "power of two"),
    ("counts-tmax0", ["counts", "--m", "4", "--n", "1", "--tmax", "0"], "tmax (overt stages per episode)"),
    ("counts-sweep-empty", ["counts", "--m", "2", "--n", "5,6"], "no grid of the sweep"),
    ("counts-sweep-memory", ["counts", "--m", "2,1024", "--n", "1,50", "--out", "res"], BIG_MEMORY),
    ("counts-sweep-enumerate", ["counts", "--m", "2,8", "--n", "4", "--method", "enumerate"], "use --method formula"),
    ("counts-learn", ["counts", "--learn", "-5"], "expected an integer >= 0"),
    ("counts-out-file", ["counts", "--m", "2,4", "--out", "FILE"], "exists and is not a folder", "file"),
    ("counts-out-foreign", ["counts", "--out", "foreign"], "not written by hsa-toolkit", "foreign"),
    ("counts-m-huge", ["counts", "--m", "1099511627776"], "at most 2^20"),
    ("counts-n0", ["counts", "--n", "0"], "n must be >= 1"),
    ("counts-too-many-pegs", ["counts", "--m", "2", "--n", "5"], "do not fit"),
    ("counts-method", ["counts", "--method", "bogus"], "invalid choice"),
    ("counts-memory", ["counts", "--m", "1024", "--n", "50"], BIG_MEMORY),
    ("counts-memory-formula", ["counts", "--m", "1024", "--n", "50", "--method", "formula"], BIG_MEMORY),
    ("counts-memory-enumerate", ["counts", "--m", "16", "--n", "10", "--method", "enumerate"], BIG_MEMORY),
    ("counts-enumerate-cost", ["counts", "--m", "8", "--n", "4", "--method", "enumerate"], "use --method formula"),
    ("counts-flag", ["counts", "--bogus"], "unrecognized arguments"),
    # ---------------------------------------------------------------- verify
    ("verify-no-sensor", ["verify"], "required: --sensor"),
    ("verify-sensor", ["verify", "--sensor", "bogus"], "invalid choice"),
    ("verify-m3", ["verify", "--m", "3", "--sensor", "full"], "power of two"),
    ("verify-n0", ["verify", "--m", "4", "--n", "0", "--sensor", "full"], "n must be >= 1"),
    ("verify-memory", ["verify", "--m", "16", "--n", "10", "--sensor", "full"], BIG_MEMORY),
    ("verify-memory-5", ["verify", "--m", "16", "--n", "5", "--sensor", "full", "--sensor", "reduced"], BIG_MEMORY),
    ("verify-m-huge", ["verify", "--m", "1099511627776", "--sensor", "full"], "at most 2^20"),
    ("verify-exhaustive-cost", ["verify", "--m", "8", "--n", "4", "--sensor", "full", "--method", "exhaustive"],
     "use --method symmetry"),
    ("verify-method", ["verify", "--method", "bogus", "--sensor", "full"], "invalid choice"),
    ("verify-budget-env", ["verify", "--m", "16", "--n", "10", "--sensor", "full"], "HSA_MAX_MEMORY_GB must be",
     "empty", None, None, {"HSA_MAX_MEMORY_GB": "lots"}),
    # ---------------------------------------------------------------- design
    ("design-samples1", ["design", "--samples", "1"], "samples per axis"),
    ("design-samples-x", ["design", "--samples", "x"], "comma-separated integers"),
    ("design-workspace-a", ["design", "--workspace", "0,a"], "comma-separated"),
    ("design-workspace-negative", ["design", "--workspace", "-0.36,0.36,0.36"], "workspace must be positive"),
    ("design-workspace-two", ["design", "--workspace", "1,2"], "needs 1 or 3 values"),
    ("design-precision0", ["design", "--precision", "0"], "precision must be positive"),
    ("design-precision-tiny", ["design", "--precision", "1e-300"], "times finer than the workspace"),
    ("design-precision-nan", ["design", "--precision", "nan"], "precision must be positive"),
    ("design-huge-ratio", ["design", "--workspace", "1e308", "--precision", "1e-308"], "times finer"),
    ("design-orientations0", ["design", "--orientations", "0"], "orientation samples must be >= 1"),
    ("design-orientations-huge", ["design", "--orientations", "100000,100000,100000,100000"], "multiply to"),
    ("design-object-negative", ["design", "--largest-object", "-1"], "largest object size"),
    ("design-object-nan", ["design", "--largest-object", "nan"], "largest object size"),
    ("design-paper-workspace", ["design", "--paper", "--workspace", "1"], "--paper computes"),
    ("design-paper-samples", ["design", "--paper", "--samples", "6,4,4"], "takes no --samples"),
    ("design-samples-huge", ["design", "--samples", "1000000,1000000,1000000"], "multiply to"),
    ("design-too-coarse", ["design", "--samples", "4,4", "--precision", "0.001"], "coarser than precision"),
    # ---------------------------------------------------------------- reproduce
    ("reproduce-file", ["reproduce", "--out", "FILE"], "exists and is not a folder", "file"),
    ("reproduce-below-file", ["reproduce", "--out", "FILE/sub"], "which is a file", "file"),
    ("reproduce-foreign", ["reproduce", "--out", "foreign"], "not written by hsa-toolkit", "foreign"),
    ("reproduce-jobs0", ["reproduce", "--jobs", "0", "--out", "res"], "jobs must be >= 1"),
    ("reproduce-both", ["reproduce", "--quick", "--paper"], "not allowed with"),
    # ---------------------------------------------------------------- commands
    ("no-command", [], "name a command"),
    ("train-alone", ["train"], "name what to train: tabular, upright, bottles"),
    ("train-bogus", ["train", "bogus"], "invalid choice"),
    ("command-bogus", ["bogus"], "invalid choice"),
    # ---------------------------------------------------------------- train tabular, fresh folder
    ("tab-no-out", TAB, "required: --out"),
    ("tab-m3", TAB + ["--m", "3", "--out", "runs"], "power of two"),
    ("tab-episodes0", TAB + ["--episodes", "0", "--out", "runs"], "episodes must be"),
    ("tab-episodes-negative", TAB + ["--episodes", "-5", "--out", "runs"], "episodes must be"),
    ("tab-episodes-huge", TAB + ["--episodes", "1099511627776", "--out", "runs"], "at most 2,147,483,647"),
    ("tab-episodes-memory", TAB + ["--episodes", "1000000000", "--out", "runs"], BIG_MEMORY),
    ("tab-alpha0", TAB + ["--alpha", "0", "--out", "runs"], "alpha must be in (0, 1]"),
    ("tab-alpha-nan", TAB + ["--alpha", "nan", "--out", "runs"], "alpha must be in (0, 1]"),
    ("tab-gamma", TAB + ["--gamma", "2", "--out", "runs"], "gamma must be in [0, 1]"),
    ("tab-epsilon", TAB + ["--epsilon", "-0.1", "--out", "runs"], "epsilon must be in [0, 1]"),
    ("tab-variant", TAB + ["--variant", "bogus", "--out", "runs"], "unknown variant"),
    ("tab-sensor-deictic", TAB + ["--variant", "deictic", "--sensor", "full", "--out", "runs"], "standard' only"),
    ("tab-sensor", TAB + ["--sensor", "bogus", "--out", "runs"], "unknown sensor"),
    ("tab-learner", TAB + ["--learner", "bogus", "--out", "runs"], "unknown learner"),
    ("tab-real-reversed", TAB + ["--realizations", "3-1", "--out", "runs"], "expected realizations"),
    ("tab-real-open", TAB + ["--realizations", "0-", "--out", "runs"], "expected realizations"),
    ("tab-real-negative", TAB + ["--realizations", "-1", "--out", "runs"], "expected realizations"),
    ("tab-real-letters", TAB + ["--realizations", "a", "--out", "runs"], "expected realizations"),
    ("tab-real-huge", TAB + ["--realizations", "0-99999999", "--out", "runs"], "names 100,000,000 realizations"),
    ("tab-seed-negative", TAB + ["--seed", "-1", "--out", "runs"], "expected an integer >= 0"),
    ("tab-seed-x", TAB + ["--seed", "x", "--out", "runs"], "expected an integer >= 0"),
    ("tab-jobs0", TAB + ["--jobs", "0", "--out", "runs"], "jobs must be >= 1"),
    ("tab-jobs-negative", TAB + ["--jobs", "-1", "--out", "runs"], "jobs must be >= 1"),
    ("tab-scheduler", TAB + ["--scheduler", "no-port-here", "--out", "runs"], "cannot reach a Dask scheduler"),
    ("tab-out-file", TAB + ["--out", "FILE"], "exists and is not a folder", "file"),
    ("tab-out-below-file", TAB + ["--out", "FILE/sub"], "which is a file", "file"),
    ("tab-out-foreign", TAB + ["--out", "foreign"], "not written by hsa-toolkit", "foreign"),
    ("tab-out-immutable", TAB + ["--out", "ro"], "is not writable", "empty", None, _immutable("ro")),
    # ---------------------------------------------------------------- train tabular, a folder with r0000-r0001
    ("tab-exists", TAB + ["--realizations", "0-1", "--out", "runs"], "exists already; pass --resume", "tab"),
    ("tab-resume-episodes", TAB + ["--realizations", "0-1", "--resume", "--episodes", "2000", "--out", "runs"],
     "different episodes (1000, not 2000)", "tab"),
    ("tab-add-shorter", TAB + ["--realizations", "2", "--episodes", "100", "--out", "runs"],
     "different episodes (1000, not 100)", "tab"),
    ("tab-add-alpha", TAB + ["--realizations", "2", "--alpha", "0.1", "--out", "runs"],
     "different alpha (0.02, not 0.1)", "tab"),
    ("tab-add-gamma", TAB + ["--realizations", "5", "--gamma", "0.9", "--out", "runs"], "different gamma", "tab"),
    ("tab-add-seed", TAB + ["--realizations", "2", "--seed", "1", "--out", "runs"], "different seed (0, not 1)", "tab"),
    ("tab-resume-seed", TAB + ["--realizations", "0-2", "--resume", "--seed", "1", "--out", "runs"],
     "different seed", "tab"),
    ("tab-config-empty", TAB + ["--realizations", "0-2", "--resume", "--out", "runs"],
     f"{R1}/config.json is damaged (no 'task', 'config', 'seed' entries); delete {R1}", "tab",
     _write(f"{R1}/config.json", "{}")),
    ("tab-config-truncated", TAB + ["--realizations", "0-2", "--resume", "--out", "runs"],
     f"{R1}/config.json is damaged", "tab", _truncate(f"{R1}/config.json", 60)),
    ("tab-config-list", TAB + ["--realizations", "0-2", "--resume", "--out", "runs"], "not a JSON object", "tab",
     _write(f"{R1}/config.json", "[]")),
    ("tab-config-binary", TAB + ["--realizations", "0-2", "--resume", "--out", "runs"], "not text", "tab",
     _write(f"{R1}/config.json", b"\xff\xfe\x00")),
    ("tab-config-fn", TAB + ["--realizations", "0-2", "--resume", "--out", "runs"], "task or seed entry is incomplete",
     "tab", _edit_record(f"{R1}/config.json", lambda r: r["task"].update(fn=3))),
    ("tab-parquet-shorter", TAB + ["--realizations", "0-2", "--resume", "--out", "runs"],
     f"{R1}/episodes.parquet does not hold what {R1}/config.json records", "tab", _shorter_parquet(f"{R1}/episodes.parquet")),
    ("tab-parquet-missing", TAB + ["--realizations", "0-1", "--resume", "--out", "runs"],
     f"{R1}/episodes.parquet is missing", "tab", _delete(f"{R1}/episodes.parquet")),
    ("tab-parquet-garbage", TAB + ["--realizations", "0-1", "--resume", "--out", "runs"],
     "does not hold what", "tab", _write(f"{R1}/episodes.parquet", b"PAR1 not really")),
    ("tab-locked", TAB + ["--realizations", "2", "--out", "runs"], "is being written by another hsa run (process",
     "tab", None, _locked),
    ("tab-immutable", TAB + ["--realizations", "0-2", "--resume", "--out", "runs"], "Operation not permitted", "tab",
     None, _immutable(f"runs/{TV}")),
    # ---------------------------------------------------------------- train upright, fresh folder
    ("up-preset", UP + ["--preset", "gpu", "--out", "runs"], "unknown preset 'gpu'"),
    ("up-levels", UP + ["--levels", "L7", "--out", "runs"], "invalid choice"),
    ("up-set-field", UP + ["--set", "colour=red", "--out", "runs"], "--set must be FIELD=VALUE"),
    ("up-set-float", UP + ["--set", "lr=fast", "--out", "runs"], "--set lr: cannot read 'fast' as a number"),
    ("up-set-int", UP + ["--set", "n_episodes=x", "--out", "runs"], "--set n_episodes: cannot read 'x' as an integer"),
    ("up-set-fixed", UP + ["--set", "levels=L1", "--out", "runs"], "--set must be FIELD=VALUE"),
    ("up-set-range", UP + ["--set", "world.peg_height=0.05", "--out", "runs"],
     "world setting peg_height is a range: two numbers lo,hi (e.g. peg_height=0.03,0.1); got '0.05'"),
    ("up-set-world-field", UP + ["--set", "world.bogus=1", "--out", "runs"], "FIELD one of"),
    ("up-set-world-settings", UP + ["--set", "world_settings=tmax=6", "--out", "runs"], "or world.FIELD"),
    ("up-deictic-levels", UP + ["--variant", "deictic", "--levels", "L12", "--out", "runs"], "takes one level"),
    ("up-episodes-memory", UP + ["--set", "n_episodes=1099511627776", "--out", "runs"], BIG_MEMORY),
    ("up-seed", UP + ["--seed", "-1", "--out", "runs"], "expected an integer >= 0"),
    ("up-seed-dry", UP + ["--seed", "-1", "--dry-run", "--out", "runs"], "expected an integer >= 0"),
    ("up-threads", UP + ["--threads", "-1", "--out", "runs"], "--threads must be >= 0"),
    ("up-jobs", UP + ["--jobs", "0", "--out", "runs"], "--jobs >= 1"),
    ("up-device", UP + ["--device", "tpu", "--out", "runs"], "device must be auto, cpu or cuda"),
    ("up-grid", UP + ["--grid", "a", "--out", "runs"], "comma-separated integers"),
    ("up-real-open", UP + ["--realizations", "0-", "--out", "runs"], "expected realizations"),
    ("up-below-file", UP + ["--out", "FILE/sub"], "which is a file", "file"),
    # ---------------------------------------------------------------- train upright, half-done and finished runs
    ("up-part-exists", UP + ["--out", "runs"], "exists already; pass --resume", "up_part"),
    ("up-part-threads", UP + ["--resume", "--threads", "0", "--out", "runs"], "different threads (1, not 0)", "up_part"),
    ("up-part-set", UP + ["--resume", "--set", "lr=0.001", "--out", "runs"], "different config.lr (0.0001, not 0.001)",
     "up_part"),
    ("up-part-dry", UP + ["--resume", "--threads", "0", "--dry-run", "--out", "runs"], "different threads", "up_part"),
    ("up-part-checkpoint", UP + ["--resume", "--out", "runs"],
     f"{UD}/checkpoint.npz is damaged (File is not a zip file); delete it to restart realization r0000", "up_part",
     _truncate(f"{UD}/checkpoint.npz", 100)),
    ("up-part-task", UP + ["--resume", "--out", "runs"], f"{UD}/task.json is damaged", "up_part",
     _truncate(f"{UD}/task.json", 20)),
    ("up-part-summary", UP + ["--resume", "--out", "runs"],
     f"{UD}/summary.json is damaged (Expecting value, line 1 column 1); delete it to continue from {UD}/checkpoint.npz",
     "up_part", _write(f"{UD}/summary.json", "")),
    ("up-done-set", UP + ["--resume", "--set", "lr=0.001", "--out", "runs"],
     f"{UD} was run with a different train.lr (0.0001, not 0.001); a results folder holds one protocol", "up_done"),
    ("up-done-summary", UP + ["--resume", "--out", "runs"], f"{UD}/summary.json does not hold what", "up_done",
     _write(f"{UD}/summary.json", '{"complete": tr')),
    ("up-done-weights", UP + ["--resume", "--out", "runs"], f"{UD}/weights.npz does not hold what", "up_done",
     _truncate(f"{UD}/weights.npz", 10)),
    # ---------------------------------------------------------------- train bottles
    ("bottles-clutter", ["train", "bottles", "--clutter", "-1", "--out", "runs"], "n_clutter must be an integer >= 0"),
    ("bottles-families", ["train", "bottles", "--families", "jug", "--out", "runs"], "families must name"),
    ("bottles-world-int", ["train", "bottles", "--set", "world.n_bottles=x", "--out", "runs"],
     "cannot read 'x' as an integer"),
    ("bottles-grid", ["train", "bottles", "--grid", "4", "--out", "runs"], "unrecognized arguments"),
    ("bottles-seed", ["train", "bottles", "--seed", "-3", "--out", "runs"], "expected an integer >= 0"),
    # ---------------------------------------------------------------- render and levels
    ("render-jpg", ["render", "--out", "x.jpg"], "must end in .png"),
    ("render-sixdof", ["render", "--preset", "sixdof", "--out", "x.png"], "no 6-DoF scene picture yet"),
    ("up-levels-sixdof", UP + ["--levels", "sixdof", "--out", "runs"], "invalid choice"),
    ("render-dir", ["render", "--out", "d.png"], "is a folder", "dirpng"),
    ("render-below-file", ["render", "--out", "FILE/x.png"], "FILE exists and is not a folder", "file"),
    ("render-foreign", ["render", "--out", "foreign/x.png"], "not written by hsa-toolkit", "foreign"),
    ("render-image-px", ["render", "--image-px", "0", "--out", "x.png"], "image size must be >= 1"),
    ("render-preset", ["render", "--preset", "L4", "--out", "x.png"], "unknown HSA preset"),
    ("render-seed", ["render", "--seed", "-1", "--out", "x.png"], "seed must be a non-negative integer"),
    ("render-set-field", ["render", "--set", "colour=red", "--out", "x.png"], "FIELD one of"),
    ("render-set-range", ["render", "--set", "peg_height=0.05", "--out", "x.png"], "is a range: two numbers lo,hi"),
    ("levels-image-px", ["levels", "--image-px", "0"], "image size"),
    ("levels-preset", ["levels", "--preset", "L4"], "unknown HSA preset"),
]
if importlib.util.find_spec("analysis.report") is not None:   # hsa report, where this checkout has it
    CASES += [("report-no-out", ["report"], "required: --out")]


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_every_bad_input_is_one_line_exit_2_and_changes_nothing(case, templates, tmp_path, monkeypatch, capsys):
    name, argv, needle, template, damage, hold, env = (list(case) + ["empty", None, None, None][len(case) - 3:])[:7]
    d = tmp_path / "case"
    shutil.copytree(templates[template], d)
    if damage is not None:
        damage(d)
    monkeypatch.chdir(d)
    monkeypatch.setenv("HSA_MAX_MEMORY_GB", "8")
    for k, v in (env or {}).items():
        monkeypatch.setenv(k, v)
    with (hold(d) if hold else contextlib.nullcontext()):
        before = _snapshot(d)
        code, out, err = _main(argv, capsys)
        after = _snapshot(d)
    assert code == 2, (code, err)
    assert err.count("\n") == 1 and err.endswith("\n") and out == "", err
    assert needle in err, err
    assert "Traceback" not in err
    assert after == before, sorted(set(after) ^ set(before)) or "a file changed"


def test_the_table_walks_every_subcommand():
    names = {c[1][0] if c[1] else "" for c in CASES} | {" ".join(c[1][:2]) for c in CASES if c[1][:1] == ["train"]}
    assert {"counts", "verify", "design", "reproduce", "render", "levels", "train tabular", "train upright",
            "train bottles"} <= names
    assert len(CASES) >= 130


# ------------------------------------------------------------------------------------ 1. one protocol per folder
def test_unlike_realizations_are_never_pooled(tmp_path, capsys):
    """The issue's example: a short realization added to a folder, then a resume; now refused, nothing written."""
    out = tmp_path / "X"
    args = ["train", "tabular", "--m", "4", "--n", "2", "--episodes", "2000", "--out", str(out)]
    code, stdout, _ = _main(args + ["--realizations", "0-3", "--json"], capsys)
    first = json.loads(stdout)["final_placed"]
    assert code == 0 and first["realizations"] == 4
    before = _snapshot(out)
    for extra, needle in ((["--episodes", "100", "--realizations", "4"], "different episodes (2000, not 100)"),
                          (["--alpha", "0.5", "--realizations", "4"], "different alpha (0.02, not 0.5)"),
                          (["--gamma", "0.5", "--realizations", "4-5"], "different gamma (1.0, not 0.5)")):
        code, _, err = _main(args + extra, capsys)
        assert code == 2 and needle in err and "one protocol" in err and err.count("\n") == 1
    assert _snapshot(out) == before
    code, stdout, _ = _main(args + ["--realizations", "0-3", "--resume", "--json"], capsys)
    assert code == 0 and json.loads(stdout)["final_placed"] == first


def test_readers_refuse_unlike_or_short_realizations(tmp_path, capsys):
    """A folder made inconsistent by hand (a realization of another run copied in, a shorter parquet, an old
    marker without file records) is refused by the curves, the figures and the summary, naming the realization."""
    from analysis.curves import load_episodes
    from analysis.runner import run_tasks
    from analysis.tabular import tabular_tasks
    from hsa_theory.learners import TabularConfig
    from paper_figs import tabular_faulty
    a, b = tmp_path / "a", tmp_path / "b"
    for runs, cfg in ((a, TabularConfig(m=4, n=1, episodes=2000)), (b, TabularConfig(m=4, n=1, episodes=1000))):
        run_tasks(tabular_tasks([cfg, TabularConfig(m=4, n=1, sensor="faulty", episodes=2000)], range(3)), runs,
                  progress=False)
    shutil.rmtree(a / TV / "r0002")
    assert load_episodes(a, TV).shape == (2000, 2)
    shutil.copytree(a / TV / "r0001", a / TV / "r0003")          # the same realization under two names
    with pytest.raises(ValueError, match=f"r0003 holds realization 1 of {TV}, not its own"):
        load_episodes(a, TV)
    shutil.rmtree(a / TV / "r0003")
    shutil.copytree(b / TV / "r0002", a / TV / "r0002")          # another protocol's realization, copied in
    with pytest.raises(ValueError, match="pools unlike realizations: r0002 was run with a different episodes "
                                         r"\(2000, not 1000\)"):
        load_episodes(a, TV)
    assert tabular_faulty.main([str(a), "--out", str(tmp_path / "figs")]) == 2
    err = capsys.readouterr().err
    assert "pools unlike realizations" in err and err.count("\n") == 1 and not (tmp_path / "figs").exists()
    shutil.rmtree(a / TV / "r0002")
    # a shorter parquet under an old-style marker (no file records): the episode count gives it away
    d = a / TV / "r0001"
    rec = json.loads((d / "config.json").read_text())
    del rec["files"]
    (d / "config.json").write_text(json.dumps(rec))
    pd.read_parquet(d / "episodes.parquet").iloc[:500].to_parquet(d / "episodes.parquet", index=False)
    with pytest.raises(ValueError, match="holds 500 episodes, not the 2,000 of its config"):
        load_episodes(a, TV)


# ------------------------------------------------------------------------------------ 2. memory refusals
_MEASURE = """
import json, os, subprocess, sys, time
t0 = time.perf_counter()
p = subprocess.Popen(sys.argv[1:], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
out, err = p.stdout.read(), p.stderr.read()
_, status, ru = os.wait4(p.pid, 0)
print(json.dumps({"rc": os.waitstatus_to_exitcode(status), "err": err.decode(), "wall": time.perf_counter() - t0,
                  "cpu": ru.ru_utime + ru.ru_stime, "rss_mb": ru.ru_maxrss / 1024}))
"""


def measured(args) -> dict:
    """Exit code, stderr, wall and CPU seconds and peak resident MB of the command line as a real process,
    started from a small parent (a child forked from this large test process would count its pages)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), HSA_MAX_MEMORY_GB="8")
    r = subprocess.run([sys.executable, "-c", _MEASURE, sys.executable, "-m", "analysis.cli", *args],
                       capture_output=True, text=True, env=env, check=True)
    return json.loads(r.stdout)


@pytest.mark.slow
def test_memory_refusals_are_immediate_and_small(tmp_path):
    """The issue's runaways are refused before allocating: one line naming the size, under a second of CPU
    and under 200 MB resident (the whole process, interpreter and numba included)."""
    cases = [(["counts", "--m", "1024", "--n", "50"], "about 11 PB"),
             (["counts", "--m", "1024", "--n", "50", "--method", "formula"], "about 11 PB"),
             (["verify", "--m", "16", "--n", "10", "--sensor", "full"], "decision records"),
             (["train", "tabular", "--realizations", "0-99999999", "--out", str(tmp_path / "x")],
              "names 100,000,000 realizations")]
    for args, needle in cases:
        r = measured(args)
        assert r["rc"] == 2 and needle in r["err"] and r["err"].count("\n") == 1, (args, r)
        # refused before anything is enumerated: resident memory stays small (times are measured in the
        # issue note, not asserted here: the machine is shared)
        assert r["rss_mb"] < 200, (args, r)
    assert not (tmp_path / "x").exists()


def test_the_records_bound_is_an_upper_bound_and_close():
    from hsa_theory.grid import Grid
    from hsa_theory.decisions import reach_times, records_bound, symmetry_records
    from hsa_theory.solve import reachable_orbits
    for m, n in ((2, 1), (2, 4), (4, 1), (4, 3), (8, 2), (16, 3)):
        g = Grid(m, n)
        reach = reachable_orbits(g)
        assert [[reach_times(g, h, j) for j in range(n + 1)] for h in (0, 1)] == \
               [[int(reach[h, j, :g.tmax].sum()) for j in range(n + 1)] for h in (0, 1)]
    for m, n in ((2, 3), (4, 2), (8, 1), (16, 3)):
        bound, exact = records_bound(Grid(m, n))
        rows = len(symmetry_records(Grid(m, n))[0])
        assert exact and rows <= bound <= 1.1 * rows, (m, n, rows, bound)
    bound, exact = records_bound(Grid(1024, 1000), stop=1e6)   # stops early, a lower bound of the bound
    assert not exact and bound > 1e6


# ------------------------------------------------------------------------------------ 3. no orphan workers
def _children(pid: int) -> list[int]:
    """Live (not zombie) worker processes whose parent is ``pid``."""
    out = []
    for p in Path("/proc").iterdir():
        if not p.name.isdigit():
            continue
        try:
            stat = (p / "stat").read_text()
            cmd = (p / "cmdline").read_bytes()
        except OSError:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if int(fields[1]) == pid and fields[0] != "Z" and b"spawn_main" in cmd:
            out.append(int(p.name))
    return out


def _alive(pids) -> list[int]:
    live = []
    for pid in pids:
        try:
            if Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z":
                live.append(pid)
        except OSError:
            pass
    return live


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")
def test_workers_exit_when_the_driver_is_killed(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    driver = subprocess.Popen([sys.executable, "-m", "analysis.cli", "train", "tabular", "--episodes", "3000000",
                               "--realizations", "0-5", "--jobs", "2", "--out", str(tmp_path / "runs")],
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    workers: list[int] = []
    try:
        deadline = time.monotonic() + 60
        while len(workers) < 2 and time.monotonic() < deadline and driver.poll() is None:
            workers = _children(driver.pid)
            time.sleep(0.05)
        assert len(workers) == 2, "the driver never started its two workers"
        time.sleep(0.5)
        driver.kill()
        driver.wait()
        deadline = time.monotonic() + 3
        while _alive(workers) and time.monotonic() < deadline:
            time.sleep(0.05)
        assert _alive(workers) == []
    finally:
        for pid in _alive(workers):   # only what this test started
            os.kill(pid, signal.SIGKILL)
        if driver.poll() is None:
            driver.kill()


# ------------------------------------------------------------------------------------ 4. one line, wherever it fails
@pytest.mark.slow
def test_ctrl_c_is_one_line_and_130(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    out = tmp_path / "runs"
    # compile (and cache) the kernels first: an interrupt that lands inside numba's compiler, as it can on
    # a fresh clone, is reported by llvmlite's callback, outside our handler (a known gap, see the issue note)
    subprocess.run([sys.executable, "-m", "analysis.cli", "train", "tabular", "--episodes", "300000",
                    "--out", str(tmp_path / "warm")], env=env, capture_output=True, check=True, timeout=300)
    # a shell's background job (`cmd &` without job control) inherits SIGINT ignored, and so would the child: undo it
    p = subprocess.Popen([sys.executable, "-m", "analysis.cli", "train", "tabular", "--episodes", "5000000",
                          "--realizations", "0-3", "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, env=env, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 180
        while not (out / TV / "r0000").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        time.sleep(0.3)
        p.send_signal(signal.SIGINT)
        _, err = p.communicate(timeout=180)   # a loaded machine (a fresh clone compiles while it stops) can take a minute
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 130 and err == "hsa train tabular: interrupted; finished results are kept\n", err


@pytest.mark.slow
def test_a_refusal_inside_a_worker_is_one_line(tmp_path):
    """A realization that fails in a worker process with an OSError (its folder holds a folder where its
    parquet goes) ends in one line naming it, not in a wrapped traceback."""
    from analysis.runner import run_tasks
    from analysis.tabular import tabular_tasks
    from hsa_theory.learners import TabularConfig
    out = tmp_path / "runs"
    run_tasks(tabular_tasks([TabularConfig(m=4, n=1, episodes=1000)], [0]), out, progress=False)
    (out / TV / "r0001" / "episodes.parquet").mkdir(parents=True)
    code, stdout, err = _cli(TAB + ["--realizations", "0-2", "--jobs", "2", "--resume", "--out", str(out)])
    assert code == 2 and err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith(f"hsa train tabular: error: realization 1 of {TV}: Is a directory") and stdout == ""


def test_a_full_disk_is_one_line(tmp_path, monkeypatch, capsys):
    """The disk fills while a realization writes its results (inside the task): one line, exit 2."""
    import analysis.tabular as tabular

    def full(path, frame):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
    monkeypatch.setattr(tabular, "write_parquet", full)
    code, _, err = _main(TAB + ["--out", str(tmp_path / "runs")], capsys)
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith(f"hsa train tabular: error: realization 0 of {TV}: No space left on device: "), err


def test_a_bug_keeps_its_traceback(tmp_path, monkeypatch):
    """Only failures a user can cause become one line; a bug inside a task still shows where it is."""
    import analysis.tabular as tabular

    def broken(ctx):
        raise ZeroDivisionError("a bug")
    monkeypatch.setattr(tabular, "train_realization", broken)
    with pytest.raises(RuntimeError, match="ZeroDivisionError: a bug"):
        main(TAB + ["--out", str(tmp_path / "runs")])


# ------------------------------------------------------------------------------------ 6. what the messages say
def test_a_resumed_finished_upright_run_says_which_fields_differ(templates, tmp_path, capsys):
    shutil.copytree(templates["up_done"], tmp_path / "c")
    code, _, err = _main(UP + ["--resume", "--set", "lr=0.001", "--set", "eps_min=0.1", "--out",
                               str(tmp_path / "c" / "runs")], capsys)
    assert code == 2 and "train.eps_min (0.04, not 0.1), train.lr (0.0001, not 0.001)" in err
    assert len(err) < 400 and "{" not in err


def test_dry_run_reports_what_a_real_run_would_do(templates, tmp_path, capsys):
    shutil.copytree(templates["up_part"], tmp_path / "c")
    code, out, _ = _main(UP + ["--resume", "--dry-run", "--json", "--out", str(tmp_path / "c" / "runs")], capsys)
    assert code == 0 and json.loads(out)["to_run"] == [0]


# ------------------------------------------------------------------------------------ 7. one run per folder
@pytest.mark.slow
def test_a_second_run_into_a_folder_in_use_is_refused(tmp_path):
    """A real second process is refused while this one holds the folder; once released, the run goes."""
    from analysis.results import folder_lock, prepare_results_dir
    out = prepare_results_dir(tmp_path / "runs")
    with folder_lock(out / TV):
        before = _snapshot(out)
        code, _, err = _cli(TAB + ["--out", str(out)])
        assert code == 2 and f"{out / TV} is being written by another hsa run (process {os.getpid()})" in err
        assert _snapshot(out) == before
    code, _, err = _cli(TAB + ["--out", str(out)])
    assert code == 0, err
    assert sorted(p.name for p in (out / TV).iterdir()) == ["r0000"]   # the lock file went with the run


@pytest.mark.slow
def test_exit_codes_of_the_real_process(tmp_path):
    assert _cli(["counts", "--m", "3"])[0] == 2
    code, _, err = _cli(["train"])
    assert code == 2 and err == "hsa train: error: name what to train: tabular, upright, bottles, sixdof (hsa train WHAT --help)\n"
    code, out, _ = _cli(["design", "--workspace=0.36", "--samples", "4"])
    assert code == 0 and "192" in out
    code, _, err = _cli(["train", "tabular", "--m", "3", "--out", str(tmp_path / "r")])
    assert code == 2 and err.startswith("hsa train tabular: error:")


def test_good_inputs_keep_their_bits(tmp_path):
    """Nothing above changes the data of a good run: realizations are the same bits as before (seeded), and
    the finished marker now also records each file's size and SHA-256."""
    from analysis.results import file_digest
    from analysis.runner import FINISHED, run_tasks, seed_for
    from analysis.tabular import tabular_tasks
    from hsa_theory.learners import TabularConfig, TabularLearner
    cfg = TabularConfig(m=4, n=1, episodes=500)
    run_tasks(tabular_tasks([cfg], [3]), tmp_path, seed=5, progress=False)
    d = tmp_path / TV / "r0003"
    log = TabularLearner(cfg, seed_for(5, TV, 3)).run()
    assert np.array_equal(pd.read_parquet(d / "episodes.parquet")["placed"].to_numpy(), log.placed)
    rec = json.loads((d / FINISHED).read_text())
    assert rec["files"] == {"episodes.parquet": file_digest(d / "episodes.parquet")}
