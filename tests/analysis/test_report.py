"""hsa report: every claim has a row, reproduced rows come from records, the report regenerates
byte for byte, and no number in the "ours" column is typed by hand.

The exact tools at the paper's m = 16, n = 3 take seconds; here :class:`analysis.report.Context`
runs them at m = 4, n = 1 instead (``fast``), which changes those rows' numbers, not the logic.
"""
import importlib
import json
import re
import shutil
import tomllib

import numpy as np
import pandas as pd
import pytest

from analysis import report as R

RECORD_PREFIXES = ("tabular_", "upright_", "bottles_", "sixdof_hours", "sixdof_success")
"""Sources that read run records (every other source calls an exact tool, or says it cannot)."""


def _small(fn):
    def small(self, m, n, *a, **k):
        return fn(self, min(m, 4), min(n, 1), *a, **k)
    return small


@pytest.fixture(scope="module")
def fast():
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(R.Context, "counts", _small(R.Context.counts))
        mp.setattr(R.Context, "verify", _small(R.Context.verify))
        yield mp


@pytest.fixture(scope="module")
def rep(fast):
    return R.build()


def _record_source(row_id: str) -> bool:
    c = {c["id"]: c for c in R.load_claims()}[row_id]
    return c["source"].startswith(RECORD_PREFIXES)


def test_every_claim_in_the_file_has_one_row(rep):
    raw = tomllib.loads(R.CLAIMS.read_text())["claims"]
    assert [c["id"] for c in raw] == [r["id"] for r in rep["rows"]]
    assert sum(rep["counts"].values()) == len(raw) >= 80
    assert all(r["status"] in R.STATUSES and r["reason"] and r["section"] for r in rep["rows"])
    assert all(r["command"] for r in rep["rows"])


def test_reproduced_rows_name_their_records_or_tools(rep):
    data = R.DATA.resolve()
    for r in rep["rows"]:
        if r["status"] != "reproduced":
            continue
        assert r["evidence"], r["id"]
        files = [e for e in r["evidence"] if not e.startswith("tool: ")]
        if _record_source(r["id"]):
            assert files, f"{r['id']} reads run records but names none"
        for f in files:
            path = (R.ROOT / f).resolve()
            assert path.is_file() and data in path.parents, (r["id"], f)
        for e in r["evidence"]:
            if e.startswith("tool: "):   # an importable module attribute of ours
                name = re.match(r"tool: ([\w.]+)", e).group(1).split(".")
                for k in range(len(name), 0, -1):
                    try:
                        obj = importlib.import_module(".".join(name[:k]))
                        break
                    except ImportError:
                        continue
                for part in name[k:]:
                    obj = getattr(obj, part)


def test_robot_rows_are_not_reproducible_and_bottles_rows_wait_for_runs(rep):
    rows = {r["id"]: r for r in rep["rows"]}
    for k in ("ur5-attempts", "ur5-success", "bot-3dnet"):
        assert rows[k]["status"] == "not reproducible here" and rows[k]["ours_text"] == "-"
    # the UR5's 6-DoF rows: not reproducible, with our simulated counterpart beside them once it is evaluated
    assert rows["pp-task"]["status"] == "not reproducible here"
    if not (R.DATA / "sixdof" / "sixdof_eval.json").exists():
        assert rows["pp-task"]["ours_text"] == "-"
    if not (R.DATA / "sixdof").exists():
        assert rows["time-6dof"]["status"] == "no run yet"
    assert "58.8" in rows["ur5-success"]["reason"]   # 0.98 x 60, from the paper's own numbers
    if not (R.DATA / "bottles").exists():
        for k in ("time-bottles", "bot-realizations", "bot-cross-no-clutter", "bot-cross-clutter", "bot-topn-p"):
            assert rows[k]["status"] == "no run yet" and "in progress" in rows[k]["reason"]


def _mutate(data, variants_dir):
    """Halve every return, double every wall time and drop realization r0002 of every variant."""
    for v in (p for p in variants_dir.iterdir() if p.is_dir()):
        shutil.rmtree(v / "r0002", ignore_errors=True)
        for d in (p for p in v.iterdir() if p.is_dir()):
            ep = pd.read_parquet(d / "episodes.parquet")
            ep["return"] = ep["return"] * 0.5
            ep.to_parquet(d / "episodes.parquet", index=False)
            s = json.loads((d / "summary.json").read_text())
            s["wall_s"] *= 2
            (d / "summary.json").write_text(json.dumps(s))


def test_record_rows_follow_the_records(rep, fast, tmp_path):
    data = tmp_path / "data"
    shutil.copytree(R.DATA / "upright", data / "upright")
    _mutate(data, data / "upright")
    other = {r["id"]: r for r in R.build(data=data)["rows"]}
    upright = [r for r in rep["rows"] if any("/data/upright/" in f"/{e}" for e in r["evidence"])]
    assert len(upright) >= 15
    for r in upright:
        assert other[r["id"]]["ours_text"] != r["ours_text"], r["id"]
    assert other["up-zd-mu-small"]["status"] == "differs"   # 2.68 / 2 no longer near 2.69
    for r in rep["rows"]:   # rows of exact tools do not move with the records
        if r["evidence"] and all(e.startswith("tool: ") for e in r["evidence"]):
            assert other[r["id"]]["ours_text"] == r["ours_text"], r["id"]


def test_no_records_and_no_tools_leave_no_number_in_ours(tmp_path):
    def missing(ctx, **_):
        raise R.Missing("stubbed")
    tools = {k: missing for k in R.SOURCES if not k.startswith(RECORD_PREFIXES) and k not in ("robot", "absent")}
    (tmp_path / "empty").mkdir()
    rep = R.build(data=tmp_path / "empty", sources=tools)
    assert rep["counts"]["reproduced"] == rep["counts"]["differs"] == 0
    for r in rep["rows"]:
        assert not re.search(r"\d", r["ours_text"]), (r["id"], r["ours_text"])
    assert R.SOURCES["theorem"] is not missing   # the stubs are gone after the build


@pytest.mark.slow
def test_report_regenerates_identically(fast, tmp_path):
    from analysis.cli import main
    out = tmp_path / "report"
    assert main(["report", "--out", str(out)]) == 0
    first = {f: (out / f).read_bytes() for f in R.FILES}
    assert main(["report", "--out", str(out), "--json"]) == 0
    assert {f: (out / f).read_bytes() for f in R.FILES} == first
    md, page = first["REPORT.md"].decode(), first["report.html"].decode()
    assert md.count("\n| **") == len(R.load_claims())
    assert page.count("data:image/png;base64,") == sum(f["exists"] for f in R.build()["figures"])
    assert not re.search(r"<(script|link)\b|src=\"(?!data:)", page)   # readable offline: nothing fetched


def test_report_refuses_a_folder_not_its_own(tmp_path, capsys):
    from analysis.cli import main
    (tmp_path / "x.txt").write_text("someone's")
    assert main(["report", "--out", str(tmp_path)]) == 2
    assert "not written by hsa-toolkit" in capsys.readouterr().err


def test_compare_rules():
    assert R.compare("equal", [5.625, 5.625], 5.625)[0]
    assert not R.compare("equal", [64, 3], [64, 3, 1])[0]
    assert R.compare("order", 4.67e16, 1e17)[0] and not R.compare("order", 1.65e12, 1e11)[0]
    assert R.compare("at_least", 53_084_160, 53_000_000)[0] and not R.compare("at_least", 52e6, 53e6)[0]
    assert R.compare("holds", False, False)[0] and not R.compare("holds", True, False)[0]
    assert not R.compare("abs", 3.895, 2.83, 0.1)[0]
    assert R.compare("equal", ["7x7 stride 2 -> 32x32x32 ReLU"], ["7x7 stride 2 -> 32x32x32 ReLU"])[0]


def test_claims_file_checks(tmp_path):
    bad = tmp_path / "claims.toml"
    bad.write_text('[[claims]]\nid = "a"\ngroup = "g"\nsection = "s"\nstatement = "x"\npaper = 1\n'
                   'source = "nope"\nrule = "equal"\n')
    with pytest.raises(ValueError, match="unknown source"):
        R.load_claims(bad)
    bad.write_text('[[claims]]\nid = "a"\ngroup = "g"\nsection = "s"\nstatement = "x"\npaper = 1\n'
                   'source = "optimum"\nrule = "holds"\n')
    with pytest.raises(ValueError, match="holds needs"):
        R.load_claims(bad)


# ------------------------------------------------------------------ rows that wait for records, given some
def test_tabular_rows_read_tabular_records(fast, tmp_path):
    from analysis.runner import run_tasks
    from analysis.tabular import tabular_tasks
    from hsa_theory.learners import TabularConfig
    cfgs = [TabularConfig(m=4, n=2, episodes=1000), TabularConfig(m=4, n=2, sensor="faulty", episodes=1000),
            TabularConfig(variant="lookahead", m=4, n=2, episodes=200),
            TabularConfig(variant="deictic", m=4, n=2, episodes=200)]
    run_tasks(tabular_tasks(cfgs, range(2)), tmp_path / "tabular", jobs=1, progress=False)
    rows = {r["id"]: r for r in R.build(data=tmp_path)["rows"]}
    for k in ("tab-reduced-optimal", "tab-faulty-below", "tab-lookahead-deictic-faster", "tab-realizations"):
        assert rows[k]["status"] in ("reproduced", "differs"), (k, rows[k]["reason"])
        assert any("tabular/" in e for e in rows[k]["evidence"])
    assert rows["tab-realizations"]["ours"] == [2, 2, 2, 2]
    assert rows["time-tabular"]["status"] == "not reproducible here" and "h" in rows["time-tabular"]["ours_text"]


def _bottles_run(d, clutter: int, placed: float, hours: float):
    from hsa_full.agents.config import preset
    cfg = preset("tiny", domain="bottles")
    config = cfg.to_dict()
    if clutter:
        config["world_settings"] = config["world_settings"] + [f"n_clutter={clutter}"]
    d.mkdir(parents=True)
    (d / "task.json").write_text(json.dumps({"config": config}))
    (d / "config.json").write_text(json.dumps({"config": {"train": config}}))
    (d / "summary.json").write_text(json.dumps({"episodes_done": cfg.n_episodes, "wall_s": hours * 3600,
                                                "timers_s": {"wall": hours * 3600}}))
    n = cfg.n_episodes
    pd.DataFrame({"episode": np.arange(n), "grasped": np.full(n, 2.0), "placed": np.full(n, placed),
                  "return": np.full(n, 2.0 + placed)}).to_parquet(d / "episodes.parquet", index=False)


def test_bottles_rows_read_bottles_records(fast, tmp_path):
    b = tmp_path / "bottles"
    _bottles_run(b / "standard-bottles-cpu" / "r0000", 0, 1.5, 2.0)
    _bottles_run(b / "standard-bottles-cpu" / "r0001", 0, 1.7, 2.2)
    _bottles_run(b / "standard-bottles-n_clutter3-cpu" / "r0000", 3, 1.4, 2.4)
    (b / "bottles_cross.json").write_text(json.dumps([
        {"trained": "no clutter", "tested": "clutter", "realization": r, "placed_mean": 1.2 + r / 10,
         "grasped_mean": 1.9, "return_mean": 3.0, "episodes": 500} for r in (0, 1)]))
    shutil.copytree(R.DATA / "upright" / "standard-L123-cpu", tmp_path / "upright" / "standard-L123-cpu")
    rows = {r["id"]: r for r in R.build(data=tmp_path)["rows"]}
    assert rows["bot-realizations"]["ours"] == 2 and rows["bot-realizations"]["status"] == "differs"
    assert rows["bot-cross-no-clutter"]["ours"] == pytest.approx(1.25)
    assert rows["bot-cross-no-clutter"]["status"] == "reproduced"
    assert rows["bot-cross-clutter"]["ours"] == pytest.approx(1.4)   # greedy phase of the clutter runs
    assert rows["bot-clutter-slightly-lower"]["ours"] is True      # 3.4 vs 3.6
    assert rows["bot-below-upright"]["ours"] is True               # 3.6 vs 3.87
    assert rows["time-bottles"]["ours"] == pytest.approx(2.1) and rows["time-bottles"]["status"] == "not reproducible here"
    assert rows["bot-topn-p"]["status"] == "no run yet"
    assert rows["time-bottles-paper-protocol"]["status"] == "no run yet"      # these records hold no rounds
    assert "lack their round records" in rows["time-bottles-paper-protocol"]["reason"]


def test_topn_row_reads_the_topn_folder_and_compares_at_the_largest_common_n(rep, tmp_path):
    kept = R.DATA / "bottles" / "topn" / "bottles_topn.json"
    if kept.exists():   # the kept study is judged, not reported missing
        assert {r["id"]: r for r in rep["rows"]}["bot-topn-p"]["status"] != "no run yet"
    claims = [c for c in R.load_claims() if c["id"] == "bot-topn-p"]
    (tmp_path / "bottles" / "topn").mkdir(parents=True)
    for p200, want in ((1.0, True), (0.5, False)):
        confs = [{"rank": r, "n": n, "placed": {"mean": v}}
                 for r, n, v in (("p", 1, 0.2), ("q", 1, 0.9), ("p", 200, p200), ("q", 200, 0.6), ("p", 500, 0.0))]
        (tmp_path / "bottles" / "topn" / "bottles_topn.json").write_text(json.dumps({"episodes": 30, "configurations": confs}))
        row = R.judge(claims[0], R.Context(tmp_path, claims))
        assert row["ours"] is want and "n = 200" in row["ours_text"]   # n = 500 has no Q ranking
        assert row["evidence"][0].endswith("bottles/topn/bottles_topn.json") and "--out" in row["command"]


def test_sixdof_rows_read_the_evaluation_records(tmp_path):
    """pp-* rows show our simulated rates per task from sixdof_eval.json (held-out objects only), still marked
    not reproducible: the paper's are a robot's."""
    recs = [{"task": "blocks", "tested": "held-out objects", "realization": r, "grasp_attempts": 100, "grasps": g,
             "place_attempts": g, "places": p} for r, g, p in ((0, 20, 5), (1, 40, 15))]
    recs.append({"task": "blocks", "tested": "training objects", "realization": 0, "grasp_attempts": 100,
                 "grasps": 90, "place_attempts": 90, "places": 90})
    (tmp_path / "sixdof").mkdir()
    (tmp_path / "sixdof" / "sixdof_eval.json").write_text(json.dumps(recs))
    claims = [c for c in R.load_claims() if c["id"].startswith("pp-")]
    ctx = R.Context(tmp_path, claims)
    rows = {c["id"]: R.judge(c, ctx) for c in claims}
    assert rows["pp-grasp"]["ours"][0] == pytest.approx(0.3) and rows["pp-grasp"]["ours_text"] == "0.30 / - / -"
    assert rows["pp-task"]["ours"][0] == pytest.approx(0.1) and rows["pp-grasps"]["ours"] == [200, 0, 0]
    assert rows["pp-places"]["ours"] == [60, 0, 0]
    assert all(r["status"] == "not reproducible here" and "held-out" in r["reason"] for r in rows.values()
               if r["id"] != "pp-setup")


def test_large_row_counts_the_failed_realizations_of_both_folders(rep, fast, tmp_path):
    row = {r["id"]: r for r in rep["rows"]}["up-zd-mu-large"]
    if not (R.DATA / "upright_large").is_dir():
        assert "more realizations (issue 16) are not in paper_figs/data/upright_large/ yet" in row["reason"]
    else:   # the kept records: every finished realization of both folders is counted once
        summaries = [f for d in ("upright", "upright_large")
                     for f in (R.DATA / d / "standard-large-cpu").glob("r*/summary.json")]
        done = [f for f in summaries if json.loads(f.read_text()).get("complete")]
        assert f"{len(done)} realizations of standard-large-cpu" in row["reason"] and len(done) > 3
        if (R.DATA / "upright_large" / R.STAGES_FILE).exists():   # the greedy stage-by-stage records join the note
            assert "Stage by stage" in row["reason"] and "grasps take nothing" in row["reason"]
            assert "upright_large_stages table" in row["command"]
        if (R.DATA / R.PROTOCOL_FOLDER).is_dir():   # and the protocol trials' verdict, with its stall line
            assert "Protocol trials (paper_figs/data/upright_protocol/" in row["reason"] and "single out large" in row["reason"]
            assert "upright_large_protocol paper_figs/data/upright_protocol" in row["command"]
    data, large = tmp_path / "data", "standard-large-cpu"   # kept realization 2 moved to the second folder
    shutil.copytree(R.DATA / "upright" / large, data / "upright" / large)
    shutil.copytree(R.DATA / "upright" / large / "r0002", data / "upright_large" / large / "r0002")
    shutil.rmtree(data / "upright" / large / "r0002")
    shutil.copy(R.DATA / "upright" / ".hsa-toolkit", data / "upright_large" / ".hsa-toolkit")  # a folder of ours
    other = {r["id"]: r for r in R.build(data=data)["rows"]}["up-zd-mu-large"]
    assert "upright_large_sessions" in other["command"] and "3 realizations of standard-large-cpu: 0 end below 3" \
        in other["reason"]
    assert any("upright_large/standard-large-cpu/r0002/" in e for e in other["evidence"])
    assert "Stage by stage" not in other["reason"]   # no stage records in that folder
    assert "Protocol trials" not in other["reason"]   # nor trials
