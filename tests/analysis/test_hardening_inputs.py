"""Hardening, second round (issue 46), inputs: no progress bar off a terminal and the results folder
checked before any work (row 12), one action check for every env (row 14), the 6-DoF tasks' families
(row 15), and error examples that are valid for their own option (row 16).

Each case fails on the commit before the fix (9c8b09d) and passes after it; the guards at the end
passed before too and keep the neighbouring messages as they are."""
import contextlib
import re
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from clitools import run_main as _main, snapshot as _snapshot

ROOT = Path(__file__).resolve().parents[2]


def _one_line_refusal(code, out, err, needle):
    assert code == 2, (code, err)
    assert err.count("\n") == 1 and err.endswith("\n") and out == "", err
    assert needle in err, err


@contextlib.contextmanager
def _immutable(p: Path):
    """``p`` (a folder) immutable around the block: ``chattr +i``, which binds root too."""
    p.mkdir(exist_ok=True)
    if subprocess.run(["chattr", "+i", str(p)], capture_output=True).returncode != 0:
        pytest.skip("chattr +i is not available here")
    try:
        yield p
    finally:
        subprocess.run(["chattr", "-i", str(p)], check=True)


# ------------------------------------------------------------ row 12: progress bars, --out checked first
def test_counts_draws_no_progress_bar_off_a_terminal(tmp_path):
    """stderr a file: nothing on it for a good sweep (a bar would be its redraws, as lines)."""
    import os
    log = tmp_path / "stderr.txt"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    with open(log, "w") as err:
        r = subprocess.run([sys.executable, "-m", "analysis.cli", "counts", "--m", "2,4", "--n", "1",
                            "--method", "closed", "--out", str(tmp_path / "out")],
                           stdout=subprocess.PIPE, stderr=err, text=True, env=env, timeout=600)
    assert r.returncode == 0, log.read_text()
    assert log.read_text() == ""
    assert (tmp_path / "out" / "counts.csv").exists()


def test_every_progress_bar_goes_through_the_one_helper():
    """No module but analysis/progress.py imports tqdm, so no bar can draw off a terminal."""
    users = sorted(str(p.relative_to(ROOT)) for d in ("analysis", "hsa_theory", "hsa_full", "paper_figs", "investigations")
                   for p in (ROOT / d).rglob("*.py") if re.search(r"^\s*(from|import) tqdm", p.read_text(), re.M)
                   and p.relative_to(ROOT).as_posix() != "analysis/progress.py")
    assert users == []
    from analysis.progress import bars_shown
    assert bars_shown(True) is sys.stderr.isatty() and bars_shown(False) is False


def _never(*args, **kwargs):
    raise AssertionError("the work ran before the results folder was checked")


OUT_FIRST = [
    # id, argv, (module, attribute, what replaces it: work that must not run)
    ("counts", ["counts", "--m", "2,4", "--n", "1", "--method", "closed", "--out", "ro"],
     ("analysis.count_sweep", "sweep", _never)),
    ("counts-below", ["counts", "--m", "2,4", "--n", "1", "--method", "closed", "--out", "ro/new"],
     ("analysis.count_sweep", "sweep", _never)),
    ("report", ["report", "--out", "ro"], ("analysis.report.render", "build", _never)),
    ("tabular-below", ["train", "tabular", "--m", "4", "--n", "1", "--episodes", "1000", "--out", "ro/new"],
     ("analysis.runner", "_run", _never)),
    ("reproduce", ["reproduce", "--quick", "--out", "ro"], ("analysis.reproduce", "STEPS", {"any": _never})),
]


@pytest.mark.parametrize("case", OUT_FIRST, ids=[c[0] for c in OUT_FIRST])
def test_an_unwritable_out_is_refused_before_any_work(case, tmp_path, monkeypatch, capsys):
    import importlib
    name, argv, (module, attr, work) = case
    monkeypatch.setattr(importlib.import_module(module), attr, work)
    monkeypatch.chdir(tmp_path)
    with _immutable(tmp_path / "ro"):
        before = _snapshot(tmp_path)
        code, out, err = _main(argv, capsys)
        after = _snapshot(tmp_path)
    _one_line_refusal(code, out, err, "is not writable")
    assert after == before


# --------------------------------------------------------------------- row 14: one action check per env
def _kwargs(env_id: str) -> dict:
    """Small worlds, as tests/full/test_gym_ids.py makes them."""
    if env_id == "hsa/BottlesOnCoasters-v0":
        from hsa_full.bottles.config import BottlesConfig
        return {"world": BottlesConfig(set_size=8)}
    if env_id == "hsa/SixdofPickPlace-v0":
        from hsa_full.sixdof.config import SixdofConfig
        return {"world": SixdofConfig(task="mugs", set_size=12)}
    return {"m": 4} if env_id == "hsa/TabularGroundPegs-v0" else {}


CANDIDATES = [1.5, 1.0, np.float64(2.0), "3", None, np.bool_(True), np.array([1]), np.array(1.0), 1 + 0j,
              -1, np.int64(-1), 2**70, np.uint64(1),                                     # refused
              0, 1, True, np.int64(2), np.int32(1), np.uint8(1), np.array(2), np.array(1, np.int16)]   # taken


def _ids():
    import hsa_full
    return list(hsa_full.GYM_IDS)


@pytest.mark.parametrize("env_id", _ids())
def test_every_env_takes_exactly_what_its_action_space_contains(env_id):
    """``env.step(a)`` runs iff ``env.action_space.contains(a)`` (gymnasium's rule, bools included), and a
    refused action is one line, a ValueError, and changes nothing: the next step is that of a twin."""
    env = gym.make(env_id, **_kwargs(env_id)).unwrapped
    twin = gym.make(env_id, **_kwargs(env_id)).unwrapped
    space = env.action_space
    for a in CANDIDATES:
        env.reset(seed=3)
        if space.contains(a):
            env.step(a)
            continue
        with pytest.raises(ValueError, match=r"^action must (lie in|be an integer in) \d+\.\.\d+") as e:
            env.step(a)
        assert "\n" not in str(e.value)
        obs, r, *_ = env.step(0)
        twin.reset(seed=3)
        obs2, r2, *_ = twin.step(0)
        assert r == r2 and all(np.array_equal(obs[k], obs2[k]) for k in obs)
    assert not space.contains(1.5) and not space.contains("3")


def test_the_action_check_lies_in_the_lowest_layer():
    """One check (hsa_theory.actions, which hsa_full may import), used by the tabular and the batch envs."""
    import inspect

    import hsa_full.core.env as batch_env
    import hsa_theory.envs as tabular_envs
    from hsa_theory.actions import checked_action
    assert batch_env.checked_action is checked_action and tabular_envs.checked_action is checked_action
    for cls in (batch_env.BatchEnv, tabular_envs.GroundEnv, tabular_envs.HSAEnv):
        assert "checked_action(self.action_space, action)" in inspect.getsource(cls.step)


# ------------------------------------------------------------------------------ row 15: sixdof families
SIXDOF = ["train", "sixdof", "--preset", "tiny", "--device", "cpu", "--dry-run", "--out", "runs"]


@pytest.mark.parametrize("extra", [["--families", "round"], ["--set", "world.families=round,flask"]],
                         ids=["option", "set"])
def test_blocks_have_no_families(extra, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code, out, err = _main(SIXDOF + ["--task", "blocks", *extra], capsys)
    _one_line_refusal(code, out, err, "blocks have no families")
    assert list(tmp_path.iterdir()) == []


def test_a_settings_tuple_is_typed_by_its_field_even_when_empty():
    """The cause of row 15: an empty tuple (blocks' families) was read as numbers."""
    from hsa_full.core.settings import apply_settings
    from hsa_full.sixdof.config import SixdofConfig
    cfg = SixdofConfig(task="mugs")
    assert apply_settings(cfg, ["families=barrel"]).families == ("barrel",)
    with pytest.raises(ValueError, match="blocks have no families"):
        SixdofConfig(task="blocks").with_settings(["families=round"])


# ------------------------------------------------------------------- row 16: valid examples in errors
def test_every_counts_sweep_error_gives_a_valid_example(tmp_path, capsys):
    """``--m x`` / ``--n x`` / ``--tmax x``: each example the error shows runs as that option's value."""
    for option in ("--m", "--n", "--tmax"):
        code, out, err = _main(["counts", option, "x"], capsys)
        _one_line_refusal(code, out, err, f"argument {option}: expected")
        examples = re.search(r" like (.+), got 'x'", err).group(1).split(" or ")
        for ex in examples:
            code, out, err = _main(["counts", option, ex, "--method", "closed", "--json"], capsys)
            assert code == 0, (option, ex, err)


# ------------------------------------------------- guards: these passed before the fix and still do
@pytest.mark.parametrize("argv, needle", [
    (SIXDOF + ["--task", "mugs", "--families", "jug"], "families must name mugs families among straight, barrel"),
    (SIXDOF + ["--task", "bottles", "--families", "round,jug"], "families must name bottles families among round, flask"),
    (["train", "bottles", "--preset", "tiny", "--dry-run", "--out", "runs", "--families", "jug"],
     "families must name bottle families among round, flask"),
], ids=["mugs", "sixdof-bottles", "bottles"])
def test_guard_an_unknown_family_is_named_with_the_allowed_ones(argv, needle, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    code, out, err = _main(argv, capsys)
    _one_line_refusal(code, out, err, needle)
    assert "jug" in err and list(tmp_path.iterdir()) == []
