"""Hardening, second round (issue 46), the trainers and the realizations runner: a resume never mislabels a
run (the checkpoint carries its task), a realization is complete only if its files read back, every check
(memory, world) runs before the first write, stale temporaries are removed, SIGTERM ends a run cleanly, and
a corruption fuzzer over each domain's finished realizations.  Style of tests/analysis/test_hardening.py: one
line on stderr, exit 2, the results folder unchanged byte for byte."""
import hashlib
import io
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
from clitools import run_main as _main, snapshot as _snapshot

ROOT = Path(__file__).resolve().parents[2]
QUICK = ["--set", "n_episodes=16", "--set", "greedy_from=16", "--device", "cpu"]
ARGS = {   # a tiny run of each domain, and the variant folder it writes
    "tabular": (["train", "tabular", "--m", "4", "--n", "1", "--episodes", "1000"], "standard-reduced-sarsa"),
    "upright": (["train", "upright", "--preset", "tiny", *QUICK], "standard-L123-tiny"),
    "bottles": (["train", "bottles", "--preset", "tiny", *QUICK], "standard-bottles-set_size8-tiny"),
    "sixdof": (["train", "sixdof", "--task", "blocks", "--preset", "tiny", *QUICK],
               "standard-sixdof-set_size12-taskblocks-tiny"),
}


@pytest.fixture(autouse=True)
def _budget(monkeypatch):
    monkeypatch.setenv("HSA_MAX_MEMORY_GB", "8")   # the memory refusals do not depend on this machine


def _refused(code, err, *words):
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("hsa train"), (code, err)
    for w in words:
        assert w in lines[0], (w, lines[0])


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """Finished results folders of two realizations per domain, made once (``finished(domain)``)."""
    made = {}

    def get(domain: str) -> Path:
        if domain not in made:
            import torch
            torch.set_num_threads(1)
            out = tmp_path_factory.mktemp(domain) / "runs"
            assert main([*ARGS[domain][0], "--realizations", "0-1", "--out", str(out)]) == 0
            made[domain] = out
        return made[domain]
    return get


def _partial(out: Path, domain: str = "bottles", rounds: int = 1) -> Path:
    """A realization of a tiny run stopped after its first checkpoint (as a kill would leave it)."""
    from analysis.results import prepare_results_dir
    from analysis.runner import seed_for
    from analysis.upright import train_realization
    from hsa_full.agents.config import preset
    variant = ARGS[domain][1]
    cfg = preset("tiny", domain=domain, n_episodes=16, greedy_from=16)   # what ARGS[domain] asks for (not sixdof)
    prepare_results_dir(out)
    d = out / variant / "r0000"
    train_realization(cfg, seed_for(0, variant, 0), d, device="cpu", threads=1, max_rounds=rounds)
    assert (d / "checkpoint.npz").exists() and not (d / "config.json").exists()
    return d


# ------------------------------------------------------------------ row 1: the checkpoint carries its task
@pytest.mark.parametrize("change", [["--seed", "5"], ["--set", "lr=0.01"]], ids=["seed", "lr"])
def test_a_resume_without_task_json_is_checked_against_the_checkpoints_task(tmp_path, capsys, change):
    out = tmp_path / "runs"
    d = _partial(out)
    (d / "task.json").unlink()
    before = _snapshot(out)
    code, _, err = _main([*ARGS["bottles"][0], "--out", out, "--resume", *change], capsys)
    _refused(code, err, "checkpoint.npz", "seed" if change[0] == "--seed" else "lr")
    assert _snapshot(out) == before


def test_a_resume_without_task_json_continues_the_same_task(tmp_path, capsys):
    out = tmp_path / "runs"
    d = _partial(out, "upright")
    (d / "task.json").unlink()
    code, _, err = _main([*ARGS["upright"][0], "--out", out, "--resume"], capsys)
    assert code == 0, err
    assert (d / "config.json").exists() and (d / "task.json").exists()


@pytest.mark.parametrize("damage", ["results_without_task", "old_checkpoint_without_task"])
def test_a_folder_whose_task_cannot_be_told_is_refused(tmp_path, capsys, damage):
    out = tmp_path / "runs"
    d = _partial(out, "upright")
    (d / "task.json").unlink()
    if damage == "results_without_task":
        (d / "checkpoint.npz").unlink()
    else:   # a checkpoint written before checkpoints recorded their task
        with np.load(d / "checkpoint.npz") as z:
            arrays = {k: z[k] for k in z.files if k != "task"}
        np.savez(d / "checkpoint.npz", **arrays)
    before = _snapshot(out)
    code, _, err = _main([*ARGS["upright"][0], "--out", out, "--resume"], capsys)
    _refused(code, err, "task.json")
    assert _snapshot(out) == before


# ------------------------------------------------------------------ row 2: complete only if the files read back
@pytest.mark.parametrize("name", ["episodes.parquet", "weights.npz", "rounds.parquet"])
def test_a_finished_run_without_its_marker_and_a_truncated_file_is_refused(tmp_path, capsys, finished, name):
    out = tmp_path / "runs"
    shutil.copytree(finished("upright"), out)
    d = out / ARGS["upright"][1] / "r0000"
    (d / "config.json").unlink()
    data = (d / name).read_bytes()
    (d / name).write_bytes(data[: len(data) // 2])
    before = _snapshot(out)
    code, out_text, err = _main([*ARGS["upright"][0], "--realizations", "0-1", "--out", out, "--resume"], capsys)
    _refused(code, err, "r0000")
    assert _snapshot(out) == before


# ------------------------------------------------------------------ rows 6 and 7: every check before the first write
BAD = [
    ("bottles", ["--set", "image_px=1024"], "memory"),
    ("bottles", ["--set", "image_px=100000"], "memory"),
    ("bottles", ["--set", "max_experiences=1000000000"], "memory"),
    ("upright", ["--set", "max_experiences=100000000"], "memory"),
    ("sixdof", ["--set", "max_experiences=100000000"], "memory"),
    ("sixdof", ["--set", "image_px=1020"], "memory"),
    ("bottles", ["--set", "world.n_bottles=9"], "raise set_size"),
    ("bottles", ["--clutter", "1000000000"], "raise set_size"),
]


@pytest.mark.parametrize("domain, extra, words", BAD, ids=[f"{d}-{' '.join(e)}" for d, e, _ in BAD])
def test_a_run_that_cannot_start_writes_nothing(tmp_path, capsys, domain, extra, words):
    out = tmp_path / "runs"
    code, _, err = _main([*ARGS[domain][0], *extra, "--out", out], capsys)
    _refused(code, err, words)
    assert not out.exists()
    # into a results folder of ours, on a resume too: unchanged byte for byte
    from analysis.results import prepare_results_dir
    prepare_results_dir(out)
    before = _snapshot(out)
    code, _, err = _main([*ARGS[domain][0], *extra, "--out", out, "--resume"], capsys)
    _refused(code, err, words)
    assert _snapshot(out) == before


def test_the_runner_checks_a_new_task_before_making_its_folder(tmp_path):
    from analysis.runner import run_tasks
    from analysis.upright import tasks
    from hsa_full.agents.config import preset
    cfg = preset("tiny", domain="bottles")
    cfg = type(cfg).from_dict({**cfg.to_dict(), "world_settings": [*cfg.world_settings, "n_bottles=9"]})
    with pytest.raises(ValueError, match="raise set_size"):
        run_tasks(tasks(cfg, "tiny", [0], device="cpu"), tmp_path / "runs", progress=False)
    assert not (tmp_path / "runs").exists()


# ------------------------------------------------------------------ row 8: stale temporaries removed
def test_a_resume_removes_the_temporaries_of_a_killed_write(tmp_path, capsys):
    out = tmp_path / "runs"
    d = _partial(out, "upright")
    stale = [d / ".checkpoint.npz.k1ll3d.tmp", d / ".episodes.parquet.x9.tmp"]
    for p in stale:
        p.write_bytes(b"\0" * 1000)
    code, _, err = _main([*ARGS["upright"][0], "--out", out, "--resume"], capsys)
    assert code == 0, err
    assert not any(p.exists() for p in stale) and (d / "config.json").exists()
    assert not list(out.rglob("*.tmp"))


# ------------------------------------------------------------------ row 13: SIGTERM ends a pool run cleanly
_SIGTERM_IN_A_TASK = """
import os, signal, sys, time
from analysis.runner import Task, Terminated, run_tasks
def task(ctx):
    os.kill(os.getpid(), signal.SIGTERM)
    time.sleep(30)
try:
    run_tasks([Task("__main__:task", {}, "demo", 0)], sys.argv[1], progress=False)
except Terminated:
    print(signal.getsignal(signal.SIGTERM) == signal.SIG_DFL)
    sys.exit(143)
"""


def test_sigterm_during_a_run_raises_terminated_and_unlocks(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    r = subprocess.run([sys.executable, "-c", _SIGTERM_IN_A_TASK, str(tmp_path / "runs")], env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 143 and r.stdout.strip() == "True" and r.stderr == "", (r.returncode, r.stdout, r.stderr)
    assert not (tmp_path / "runs" / "demo" / ".lock").exists()


@pytest.mark.slow
def test_sigterm_to_the_driver_with_two_jobs_exits_cleanly_in_one_line(tmp_path):
    out = tmp_path / "runs"
    env = dict(os.environ, PYTHONPATH=str(ROOT), HSA_MAX_MEMORY_GB="8", OMP_NUM_THREADS="1")
    args = ["train", "upright", "--preset", "tiny", "--set", "n_episodes=4000", "--set", "greedy_from=4000",
            "--device", "cpu", "--realizations", "0-1", "--jobs", "2", "--out", str(out)]
    p = subprocess.Popen([sys.executable, "-m", "analysis.cli", *args], env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    v = out / ARGS["upright"][1]
    deadline = time.time() + 240
    while time.time() < deadline and not all((v / f"r{r:04d}" / "checkpoint.npz").exists() for r in (0, 1)):
        time.sleep(0.2)
    assert p.poll() is None, p.communicate()
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=120)
    lines = err.strip().splitlines()
    assert p.returncode == 143 and len(lines) == 1 and "terminated" in lines[0], (p.returncode, err)
    assert "leaked" not in err and not (v / ".lock").exists()


# ------------------------------------------------------------------ the corruption fuzzer, --resume part
# With the runner's marker (config.json) kept, its digests caught every single damage already before issue 46:
# those cases guard it.  With the marker deleted as well (row 2), the files themselves must read back.
def _damage(d: Path, other: Path, name: str, how: str) -> None:
    p = d / name
    if how == "truncate":
        p.write_bytes(p.read_bytes()[: p.stat().st_size // 2])
    elif how == "zero":
        p.write_bytes(b"\0" * p.stat().st_size)
    elif how == "swap":
        a, b = p.read_bytes(), (other / name).read_bytes()
        p.write_bytes(b)
        (other / name).write_bytes(a)
    else:
        p.unlink()


FILES = {"tabular": ["config.json", "episodes.parquet"],
         "upright": ["config.json", "task.json", "summary.json", "episodes.parquet", "rounds.parquet", "weights.npz"]}
FILES["bottles"] = FILES["sixdof"] = FILES["upright"]
HOW = ["truncate", "zero", "swap", "delete"]
QUICK_CASES = {("upright", "episodes.parquet", "truncate"), ("upright", "config.json", "swap"),
               ("tabular", "episodes.parquet", "zero"), ("upright", "weights.npz", "swap")}
CASES = [pytest.param(dom, name, how, marks=() if (dom, name, how) in QUICK_CASES else pytest.mark.slow,
                      id=f"{dom}-{name}-{how}") for dom in ARGS for name in FILES[dom] for how in HOW]


def _resume_ends_in_rerun_or_refusal(out: Path, domain: str, before: dict, original: dict, capsys) -> None:
    """``--resume`` after a damage: one line and exit 2 with the folder unchanged, or exit 0 with every result
    file as the undamaged run left it (a rerun, or the marker written again over intact files)."""
    code, _, err = _main([*ARGS[domain][0], "--realizations", "0-1", "--out", out, "--resume"], capsys)
    if code == 2:
        _refused(code, err)
        assert _snapshot(out) == before
        return
    assert code == 0, err
    now = _snapshot(out)
    timing = ("timers_s", "wall_s", "load_average_1min", "wall_seconds", "started", "summary", "files", "versions")
    untimed = lambda s: {k: v for k, v in json.loads(s).items() if k not in timing}
    for rel, data in original.items():
        if data is None or rel.endswith(".lock"):
            continue
        assert rel in now, f"{rel} missing after the resume"
        if rel.endswith(".parquet"):   # a rerun: the same numbers, other timings
            a, b = (pd.read_parquet(io.BytesIO(x)).drop(columns=["seconds"], errors="ignore") for x in (data, now[rel]))
            pd.testing.assert_frame_equal(a, b)
        elif rel.endswith(".json"):
            assert untimed(now[rel]) == untimed(data), f"{rel} counted though damaged"
            if rel.endswith("config.json"):   # the marker records the files as they are now
                files = json.loads(now[rel])["files"]
                d = out / Path(rel).parent
                assert files == {n: {"bytes": (d / n).stat().st_size, "sha256": hashlib.sha256(
                    (d / n).read_bytes()).hexdigest()} for n in files} and set(files) == set(json.loads(data)["files"])
        else:
            assert now[rel] == data, f"{rel} counted though damaged"


@pytest.mark.parametrize("domain, name, how", CASES)
def test_fuzz_damage_then_resume(tmp_path, capsys, finished, domain, name, how):
    out = tmp_path / "runs"
    shutil.copytree(finished(domain), out)
    original = _snapshot(out)
    v = out / ARGS[domain][1]
    _damage(v / "r0000", v / "r0001", name, how)
    _resume_ends_in_rerun_or_refusal(out, domain, _snapshot(out), original, capsys)


MARKERLESS = [pytest.param(dom, name, how, marks=() if (dom, name, how) == ("bottles", "weights.npz", "truncate")
                           else pytest.mark.slow, id=f"{dom}-{name}-{how}")
              for dom in ARGS for name in FILES[dom] if name != "config.json" for how in ("truncate", "zero", "delete")]


@pytest.mark.parametrize("domain, name, how", MARKERLESS)
def test_fuzz_damage_with_the_marker_deleted_then_resume(tmp_path, capsys, finished, domain, name, how):
    """Row 2's double damage: the runner's marker gone as well, so the files themselves must read back."""
    out = tmp_path / "runs"
    shutil.copytree(finished(domain), out)
    original = _snapshot(out)
    v = out / ARGS[domain][1]
    (v / "r0000" / "config.json").unlink()
    _damage(v / "r0000", v / "r0001", name, how)
    _resume_ends_in_rerun_or_refusal(out, domain, _snapshot(out), original, capsys)
