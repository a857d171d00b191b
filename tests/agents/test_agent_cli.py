"""``hsa train upright``: bad configs exit 2 with one line and write nothing; runs go through the runner."""
import json

import pytest
import torch

from clitools import run_main as run

torch.set_num_threads(1)
TINY = ["--preset", "tiny", "--set", "n_episodes=8", "--set", "greedy_from=8", "--device", "cpu"]


@pytest.mark.parametrize("args,needle", [
    (["--preset", "gpu"], "unknown preset 'gpu'"),
    (["--levels", "L123", "--grid", "4,4"], "grid has 2 entries for the 3 levels"),
    (["--levels", "L1", "--grid", "6"], "do not match the Q-map CNN"),
    (["--set", "max_experiences=-1"], "max_experiences must be an integer >= 1"),
    (["--set", "steps_per_round=-3"], "steps_per_round must be an integer >= 0"),
    (["--set", "colour=red"], "--set must be FIELD=VALUE"),
    (["--set", "lr=fast"], "--set lr: cannot read"),
    (["--levels", "L7"], "invalid choice"),
    (["--device", "tpu"], "device must be auto, cpu or cuda"),
    (["--threads", "-1"], "--threads must be >= 0"),
    (["--realizations", "3-1"], "expected realizations like"),
    (["--variant", "mapping"], "invalid choice"),
    (["--variant", "deictic", "--levels", "L123"], "variant deictic takes one level"),
])
def test_bad_configs_exit_2_with_one_line_and_write_nothing(args, needle, capsys, tmp_path):
    out = tmp_path / "runs"
    code, stdout, err = run(["train", "upright", "--out", str(out)] + args, capsys)
    assert code == 2 and needle in err and err.count("\n") == 1 and stdout == ""
    assert not out.exists()


@pytest.mark.skipif(torch.cuda.is_available(), reason="checks the message on a machine without CUDA")
def test_cuda_without_a_gpu_is_refused(capsys, tmp_path):
    code, _, err = run(["train", "upright", "--out", str(tmp_path / "r"), "--device", "cuda"], capsys)
    assert code == 2 and "no CUDA device" in err and not (tmp_path / "r").exists()


def test_dry_run_shows_the_config_and_auto_device(capsys, tmp_path):
    code, out, _ = run(["train", "upright", "--out", str(tmp_path / "r"), "--levels", "L12", "--dry-run", "--json"],
                       capsys)
    r = json.loads(out)
    assert code == 0 and r["variant"] == "standard-L12-cpu" and r["config"]["levels"] == "L12"
    assert r["device"] == ("cuda" if torch.cuda.is_available() else "cpu") and not (tmp_path / "r").exists()


def test_runs_resume_and_refuse_through_the_runner(capsys, tmp_path):
    out = tmp_path / "runs"
    code, stdout, _ = run(["train", "upright", "--out", str(out), "--realizations", "0-1", "--json"] + TINY, capsys)
    r = json.loads(stdout)
    assert code == 0 and r["ran"] == 2 and len(r["runs"]) == 2
    d = out / "standard-L123-tiny"
    for k in ("r0000", "r0001"):
        files = {p.name for p in (d / k).iterdir()}
        assert {"config.json", "summary.json", "episodes.parquet", "rounds.parquet", "weights.npz"} <= files
        assert json.loads((d / k / "summary.json").read_text())["complete"]
    seeds = [json.loads((d / k / "config.json").read_text())["seed"] for k in ("r0000", "r0001")]
    assert seeds[0] != seeds[1]
    # again without --resume: refused, nothing changed; with --resume: both skipped
    before = {p: p.stat().st_mtime_ns for p in d.rglob("*")}
    code, _, err = run(["train", "upright", "--out", str(out), "--realizations", "0-1"] + TINY, capsys)
    assert code == 2 and "pass --resume" in err
    code, stdout, _ = run(["train", "upright", "--out", str(out), "--realizations", "0-1", "--resume", "--json"] + TINY,
                          capsys)
    assert code == 0 and json.loads(stdout)["skipped"] == 2
    assert {p: p.stat().st_mtime_ns for p in d.rglob("*")} == before
    # resuming with another protocol into the same folders is refused
    code, _, err = run(["train", "upright", "--out", str(out), "--realizations", "0", "--resume",
                        "--set", "lr=0.001"] + TINY, capsys)
    assert code == 2 and "was run with a different train" in err and err.count("\n") == 1
