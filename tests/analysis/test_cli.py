"""The ``hsa`` command line: output, JSON keys, one-line errors with exit 2 and nothing written."""
import json
import os
import subprocess
import sys

import pytest

from analysis.cli import main


def run(args, capsys):
    code = main(args)
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("args,needle", [
    (["counts", "--m", "3"], "power of two"),
    (["counts", "--m", "2", "--n", "5"], "do not fit"),
    (["verify", "--m", "4", "--n", "0", "--sensor", "full"], "n must be >= 1"),
    (["design", "--samples", "1"], "samples per axis"),
    (["design", "--workspace", "0,a"], "comma-separated"),
])
def test_bad_input_one_line_exit_2(args, needle, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    try:
        code, out, err = run(args, capsys)
    except SystemExit as e:  # argparse errors exit from inside the parser
        code, (out, err) = e.code, capsys.readouterr()
    assert code == 2 and needle in err and err.count("\n") == 1 and out == ""
    assert list(tmp_path.iterdir()) == []


def test_unknown_sensor_and_malformed_flags_exit_2(capsys):
    for args in (["verify", "--sensor", "bogus"], ["counts", "--m", "x"], ["verify"]):
        try:
            code = main(args)
        except SystemExit as e:   # argparse errors exit from inside the parser
            code = e.code
        assert code == 2
        assert capsys.readouterr().err.count("\n") == 1


BAD_PHIS = """
def raises(v):
    raise KeyError("boom")
def unhashable(v):
    return {"t": v.t}
_calls = [0]
def drifts(v):
    _calls[0] += 1
    return _calls[0]
"""


@pytest.mark.parametrize("extra,needle", [
    (["--abstraction", "{f}:raises"], "raised KeyError"),
    (["--abstraction", "{f}:unhashable"], "unhashable dict"),
    (["--abstraction", "{f}:drifts"], "for the same view"),
    (["--abstraction", "{d}/missing.py:phi"], "no such file"),
    (["--abstraction", "{f}:nope"], "has no 'nope'"),
    (["--abstraction", "no_such_module_xyz:phi"], "no module named"),
    (["--sensor", "full", "--tmax", "0"], "tmax"),
    (["--sensor", "full", "--tmax", "64"], "tmax <= 63"),
])
@pytest.mark.slow
def test_verify_bad_abstraction_or_tmax_one_line_exit_2(extra, needle, capsys, tmp_path, monkeypatch):
    f = tmp_path / "phis.py"
    f.write_text(BAD_PHIS)
    monkeypatch.chdir(tmp_path)
    before = sorted(tmp_path.rglob("*"))
    code, out, err = run(["verify", "--m", "2", "--n", "1"] + [x.format(f=f, d=tmp_path) for x in extra], capsys)
    assert code == 2 and needle in err and err.count("\n") == 1 and out == ""
    assert sorted(p for p in tmp_path.rglob("*") if "__pycache__" not in p.parts) == before


def test_verify_own_abstraction_beside_a_sensor(capsys, tmp_path):
    f = tmp_path / "mine.py"
    f.write_text("def no_level(v):\n    return (v.holding, v.t, tuple(o.bits for o in v.octants))\n")
    code, out, _ = run(["verify", "--m", "8", "--n", "1", "--sensor", "full", "--abstraction", f"{f}:no_level",
                        "--json"], capsys)
    full, mine = json.loads(out)
    assert code == 0 and mine["sensor"] == "no_level" and set(mine) == set(full)
    assert mine["q_star_irrelevant"]["class"] and mine["observation_classes"] < full["observation_classes"]


def test_verify_json_has_the_promised_keys(capsys):
    code, out, _ = run(["verify", "--m", "2", "--n", "2", "--sensor", "reduced", "--json"], capsys)
    v = json.loads(out)
    assert code == 0
    for k in ("q_star_irrelevant", "a_star_irrelevant", "pi_star_irrelevant"):
        assert set(v[k]) == {"pairwise", "class"}
    assert v["exhaustive"] is True and v["states_checked"] > 0 and v["counterexample"]["states"]


@pytest.mark.slow
def test_verify_all_sensors_at_4_2_from_one_solve(capsys):
    code, out, _ = run(["verify", "--m", "4", "--n", "2", "--json"] +
                       sum([["--sensor", s] for s in ("full", "reduced", "lookahead", "deictic")], []), capsys)
    vs = json.loads(out)
    assert code == 0 and [v["sensor"] for v in vs] == ["full", "reduced", "lookahead", "deictic"]
    assert vs[0]["q_star_irrelevant"]["class"] and not vs[1]["q_star_irrelevant"]["class"]
    assert all(v["exhaustive"] for v in vs)


def test_counts_json_keys(capsys):
    code, out, _ = run(["counts", "--m", "4", "--n", "1", "--json"], capsys)
    c = json.loads(out)
    for k in ("paper_ground_states", "reachable_ground_states", "paper_abstract_bound",
              "reachable_observations_full", "reachable_observations_reduced"):
        assert k in c
    assert c["enumerated"]["agrees"]


def test_design_paper(capsys):
    code, out, _ = run(["design", "--paper"], capsys)
    assert code == 0 and "404" in out and "192" in out and "53,084,160" in out


def test_console_script_help_for_every_subcommand():
    exe = [sys.executable, "-m", "analysis.cli"]
    env = dict(os.environ, PYTHONPATH=os.getcwd())
    top = subprocess.run(exe + ["--help"], capture_output=True, text=True, env=env)
    assert top.returncode == 0
    for cmd in ("counts", "verify", "design", "reproduce"):
        r = subprocess.run(exe + [cmd, "--help"], capture_output=True, text=True, env=env)
        assert r.returncode == 0 and "--json" in r.stdout, cmd


def test_reproduce_refuses_a_foreign_folder(tmp_path, capsys):
    (tmp_path / "theirs.txt").write_text("keep me")
    code, _, err = run(["reproduce", "--quick", "--out", str(tmp_path)], capsys)
    assert code == 2 and "not written by hsa-toolkit" in err
    assert [p.name for p in tmp_path.iterdir()] == ["theirs.txt"]


@pytest.mark.parametrize("extra, needle", [
    (["--gamma", "0"], "in (0, 1]"), (["--gamma", "1.5"], "in (0, 1]"), (["--gamma", "abc"], "a number"),
    (["--gamma", "nan"], "a number"), (["--gamma", "0.123456789"], "denominator"),
    (["--tmax", "1-3", "--gamma", "2"], "in (0, 1]"),   # a sweep refuses it before any work
])
def test_verify_bad_gamma_one_line_exit_2_nothing_written(extra, needle, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    out_dir = tmp_path / "sweep"
    code, out, err = run(["verify", "--m", "2", "--n", "1", "--sensor", "full", "--out", str(out_dir)] + extra, capsys)
    assert code == 2 and needle in err and err.count("\n") == 1 and out == ""
    assert not any(tmp_path.iterdir())


def test_verify_gamma_is_in_the_record_and_the_text(capsys):
    code, out, _ = run(["verify", "--m", "2", "--n", "2", "--sensor", "reduced", "--gamma", "0.5", "--json"], capsys)
    v = json.loads(out)
    assert code == 0 and v["gamma"] == 0.5 and v["gamma_exact"] == "1/2"
    assert v["distance"]["epsilon_q"] == 1.0   # grasping a placed peg: -1 at once, whatever the discount
    code, out, _ = run(["verify", "--m", "2", "--n", "2", "--sensor", "reduced", "--json"], capsys)
    assert code == 0 and "gamma" not in json.loads(out)   # the undiscounted record is as before
    code, out, _ = run(["verify", "--m", "2", "--n", "2", "--sensor", "full", "--gamma", "0.5"], capsys)
    assert code == 0 and "m=2 n=2 gamma=1/2:" in out
