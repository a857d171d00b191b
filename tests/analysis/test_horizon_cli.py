"""``hsa verify`` over a sweep of grids: the table, figure and JSON, refusals in one line with nothing written."""
import json

import pytest

from clitools import run_main as run


@pytest.mark.slow
def test_sweep_writes_the_table_the_figure_and_the_json(tmp_path, capsys):
    out = tmp_path / "horizon"
    code, text, _ = run(["verify", "--m", "2,4", "--n", "1", "--tmax", "3-6", "--out", str(out)], capsys)
    assert code == 0
    assert "full  m=4 n=1 (paper tmax 2): holds at tmax 3..4; breaks at 5 (801 classes)" in text
    assert "full  m=2 n=1 (paper tmax 2): holds at tmax 3..6; never breaks" in text
    assert {p.name for p in out.iterdir()} >= {"horizon.md", "horizon.json", "horizon.png", "config.json"}
    md = (out / "horizon.md").read_text()
    assert "| full | 4 | 1 | 5 | | NO | NO | yes | 801 |" in md and md.count("\n| full |") == 8
    doc = json.loads((out / "horizon.json").read_text())
    (b,) = [b for b in doc["first_breaks"] if b["m"] == 4]
    assert b["first_break"] == 5 and len(b["counterexample"]["states"]) == 2
    assert (out / "horizon.png").read_bytes()[:4] == b"\x89PNG"
    # the same sweep again: the same table and JSON, byte for byte (timings only in config.json)
    again = tmp_path / "again"
    run(["verify", "--m", "2,4", "--n", "1", "--tmax", "3-6", "--out", str(again)], capsys)
    assert (again / "horizon.md").read_text().replace("again", "horizon") == md
    assert json.loads((again / "horizon.json").read_text())["rows"] == doc["rows"]


@pytest.mark.slow
def test_sweep_json_without_out(capsys):
    code, text, _ = run(["verify", "--m", "4", "--n", "1", "--tmax", "4,5", "--sensor", "reduced", "--json"], capsys)
    doc = json.loads(text)
    assert code == 0 and [r["tmax"] for r in doc["rows"]] == [4, 5]
    assert {r["sensor"] for r in doc["rows"]} == {"reduced"} and "counterexample" not in doc["rows"][0]


@pytest.mark.parametrize("extra,needle", [
    (["--tmax", "0-3"], "tmax"),
    (["--tmax", "1-64"], "tmax <= 63"),
    (["--tmax", "9-3"], "expected tmax values like"),
    (["--m", "4,16", "--n", "1,10"], "would need about"),
    (["--m", "3,4"], "power of two"),
    (["--sensor", "bogus"], "invalid choice"),
    (["--out", "{file}"], "file"),
    (["--out", "{foreign}"], "not written by hsa-toolkit"),
])
def test_bad_sweeps_one_line_exit_2_nothing_written(extra, needle, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a_file").write_text("x")
    (tmp_path / "foreign").mkdir()
    (tmp_path / "foreign" / "theirs.txt").write_text("x")
    before = sorted(tmp_path.rglob("*"))
    args = ["verify", "--m", "4", "--n", "1", "--tmax", "2,5"]
    code, out, err = run(args + [x.format(file=tmp_path / "a_file", foreign=tmp_path / "foreign") for x in extra]
                         + ([] if "--out" in extra else ["--out", str(tmp_path / "new")]), capsys)
    assert code == 2 and needle in err and err.count("\n") == 1 and out == ""
    assert sorted(tmp_path.rglob("*")) == before


def test_sweep_of_a_users_abstraction(tmp_path, capsys):
    f = tmp_path / "mine.py"
    f.write_text("def no_t(v):\n    return (v.holding, v.level, tuple(o.bits for o in v.octants))\n")
    code, text, _ = run(["verify", "--m", "2", "--n", "1", "--tmax", "2,3", "--abstraction", f"{f}:no_t", "--json"],
                        capsys)
    doc = json.loads(text)
    assert code == 0 and [(r["sensor"], r["tmax"], r["q_star_irrelevant"]) for r in doc["rows"]] == \
        [("no_t", 2, False), ("no_t", 3, False)]
    assert doc["first_breaks"][0]["holds_up_to"] is None
