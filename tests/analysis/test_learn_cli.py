"""``hsa train tabular``: runs, resumes, and refuses bad input with one line and exit 2."""
import json

import pytest

from analysis.cli import main


def test_train_tabular_runs_and_reports(tmp_path, capsys):
    out = tmp_path / "runs"
    args = ["train", "tabular", "--m", "4", "--n", "1", "--episodes", "3000", "--realizations", "0-2", "--out", str(out)]
    assert main(args + ["--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["variant"] == "standard-reduced-sarsa" and (r["ran"], r["skipped"]) == (3, 0)
    assert r["final_placed"]["realizations"] == 3 and 0 <= r["final_placed"]["mean"] <= 1
    assert sorted(p.name for p in (out / "standard-reduced-sarsa").iterdir()) == ["r0000", "r0001", "r0002"]
    assert main(args[:-4] + ["--realizations", "0-3", "--out", str(out), "--resume"]) == 0
    assert "1 realizations run, 3 already finished" in capsys.readouterr().out


@pytest.mark.parametrize("extra,msg", [(["--episodes", "0"], "episodes must be"),
                                       (["--alpha", "0"], "alpha must be in (0, 1]"),
                                       (["--alpha", "1.5"], "alpha must be in (0, 1]"),
                                       (["--variant", "tabular"], "unknown variant"),
                                       (["--variant", "deictic", "--sensor", "full"], "standard' only"),
                                       (["--realizations", "3-1"], "expected realizations"),
                                       (["--jobs", "0"], "jobs must be")])
def test_bad_input_is_one_line_exit_2_and_writes_nothing(tmp_path, capsys, extra, msg):
    out = tmp_path / "runs"
    try:
        rc = main(["train", "tabular", "--m", "4", "--n", "1", "--out", str(out)] + extra)
    except SystemExit as e:   # argparse's own errors
        rc = e.code
    assert rc == 2
    err = capsys.readouterr().err
    assert msg in err and err.count("\n") == 1
    assert not out.exists()


def test_a_folder_that_is_not_ours_is_refused(tmp_path, capsys):
    (tmp_path / "thesis.tex").write_text("x")
    assert main(["train", "tabular", "--m", "4", "--n", "1", "--out", str(tmp_path)]) == 2
    assert "not written by hsa-toolkit" in capsys.readouterr().err
    assert [p.name for p in tmp_path.iterdir()] == ["thesis.tex"]

