"""hsa report: every claim has a row, reproduced rows come from records, the report regenerates
byte for byte, and no number in the "ours" column is typed by hand.

The exact tools at the paper's m = 16, n = 3 take seconds; here :class:`analysis.report.context.Context`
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
from records import finish, realizations, rewrite_file, set_returns, upright_runs

from analysis.report.claims import load_claims
from analysis.report.context import CLAIMS, DATA, ROOT, SOURCES, Context, Missing
from analysis.report.judging import STATUSES, build, compare, judge
from analysis.report.render import FILES
from analysis.report.sources.upright import PROTOCOL_FOLDER, STAGES_FILE

RECORD_PREFIXES = ("tabular_", "upright_", "bottles_", "sixdof_hours", "sixdof_success")
"""Sources that read run records (every other source calls an exact tool, or says it cannot)."""


EXACT_VERIFY = Context.verify
"""The exact tool itself, kept before the module's ``fast`` fixture shrinks every grid for the whole-report tests."""


def _small(fn):
    def small(self, m, n, *a, **k):
        return fn(self, min(m, 4), min(n, 1), *a, **k)
    return small


@pytest.fixture(scope="module")
def fast():
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(Context, "counts", _small(Context.counts))
        mp.setattr(Context, "verify", _small(Context.verify))
        yield mp


@pytest.fixture(scope="module")
def rep(fast):
    """The report on the committed records (``paper_figs/data``), as ``hsa report`` writes it."""
    return build()


BASE = {"standard-L123-cpu": 3.9, "standard-L12-cpu": 3.8, "standard-L1-cpu": 3.5, "standard-small-cpu": 2.7,
        "standard-large-cpu": 3.9, "lookahead-lookahead-cpu": 3.4}
"""The return our small upright records end on, per variant (the paper's z-d means are 2.69 / 3.91 / 2.83)."""
HOURS = {"standard-L123-cpu": 0.7, "standard-L12-cpu": 0.8, "standard-L1-cpu": 1.4, "standard-small-cpu": 0.7,
         "standard-large-cpu": 0.7, "lookahead-lookahead-cpu": 2.0}
"""Their wall hours per realization (the paper: 1.29 h for L = 3, 2.55 h for L = 1, 3.67 h for lookahead)."""


@pytest.fixture(scope="module")
def upright(tmp_path_factory):
    """A data folder of our own: tiny upright realizations (3 of each variant the report reads), stretched to the
    12,000 episodes the studies compare over (greedy from 10,000), whose returns climb to :data:`BASE` over the first
    5,000 (a little higher for each later realization; L = 1 climbs slowest)."""
    data = tmp_path_factory.mktemp("data")
    upright_runs(data / "upright")
    episode = np.arange(12_000)
    for v, base in BASE.items():
        climb = 12_000 if v == "standard-L1-cpu" else 5_000
        for k, d in enumerate(realizations(data / "upright", v)):
            set_returns(d, base * (0.5 + 0.5 * np.minimum(episode, climb) / climb) + 0.02 * k, greedy_from=10_000)
            s = json.loads((d / "summary.json").read_text())
            s["wall_s"] = 3600 * (HOURS[v] + 0.05 * k)
            rewrite_file(d, "summary.json", json.dumps(s).encode())
    return data


def _record_source(row_id: str) -> bool:
    c = {c["id"]: c for c in load_claims()}[row_id]
    return c["source"].startswith(RECORD_PREFIXES)


@pytest.mark.slow
def test_every_claim_in_the_file_has_one_row(rep):
    raw = tomllib.loads(CLAIMS.read_text())["claims"]
    assert [c["id"] for c in raw] == [r["id"] for r in rep["rows"]]
    assert sum(rep["counts"].values()) == len(raw) >= 80
    assert all(r["status"] in STATUSES and r["reason"] and r["section"] for r in rep["rows"])
    assert all(r["command"] for r in rep["rows"])


@pytest.mark.slow
def test_reproduced_rows_name_their_records_or_tools(rep):
    data = DATA.resolve()
    for r in rep["rows"]:
        if r["status"] != "reproduced":
            continue
        assert r["evidence"], r["id"]
        files = [e for e in r["evidence"] if not e.startswith("tool: ")]
        if _record_source(r["id"]):
            assert files, f"{r['id']} reads run records but names none"
        for f in files:
            path = (ROOT / f).resolve()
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


BOTTLES_ROWS = ("time-bottles", "bot-realizations", "bot-cross-no-clutter", "bot-cross-clutter", "bot-topn-p")


@pytest.mark.slow
def test_robot_rows_are_not_reproducible_and_bottles_rows_wait_for_runs(rep, fast, upright):
    committed = {r["id"]: r for r in rep["rows"]}
    alone = {r["id"]: r for r in build(data=upright)["rows"]}   # no sixdof/ and no bottles/ records
    for rows in (committed, alone):
        for k in ("ur5-attempts", "ur5-success", "bot-3dnet"):
            assert rows[k]["status"] == "not reproducible here" and rows[k]["ours_text"] == "-"
        # the UR5's 6-DoF rows: not reproducible, with our simulated counterpart beside them once it is evaluated
        assert rows["pp-task"]["status"] == "not reproducible here"
        assert "58.8" in rows["ur5-success"]["reason"]   # 0.98 x 60, from the paper's own numbers
    assert alone["pp-task"]["ours_text"] == "-" and alone["time-6dof"]["status"] == "no run yet"
    for k in BOTTLES_ROWS:
        assert alone[k]["status"] == "no run yet" and "in progress" in alone[k]["reason"], k
    # the committed records hold the 6-DoF evaluation and the bottles runs: those rows are judged
    assert (DATA / "sixdof" / "sixdof_eval.json").exists() and (DATA / "bottles").is_dir()
    assert re.search(r"\d", committed["pp-task"]["ours_text"]) and committed["time-6dof"]["status"] != "no run yet"
    assert all(committed[k]["status"] != "no run yet" for k in BOTTLES_ROWS)


def _mutate(variants_dir):
    """Halve every return, double every wall time and drop realization r0002 of every variant."""
    for v in (p for p in variants_dir.iterdir() if p.is_dir()):
        shutil.rmtree(v / "r0002", ignore_errors=True)
        for d in (p for p in v.iterdir() if p.is_dir()):
            set_returns(d, pd.read_parquet(d / "episodes.parquet")["return"] * 0.5)
            s = json.loads((d / "summary.json").read_text())
            s["wall_s"] *= 2
            rewrite_file(d, "summary.json", json.dumps(s).encode())


@pytest.mark.slow
def test_record_rows_follow_the_records(fast, upright, tmp_path):
    data = tmp_path / "data"
    shutil.copytree(upright / "upright", data / "upright")
    _mutate(data / "upright")
    base = build(data=upright)
    other = {r["id"]: r for r in build(data=data)["rows"]}
    rows = [r for r in base["rows"] if any("/upright/" in f"/{e}" for e in r["evidence"])]
    assert len(rows) >= 15
    for r in rows:
        assert other[r["id"]]["ours_text"] != r["ours_text"], r["id"]
    small = {r["id"]: r for r in base["rows"]}["up-zd-mu-small"]
    assert small["status"] == "reproduced" and other["up-zd-mu-small"]["status"] == "differs"   # 2.7 / 2: not 2.69
    for r in base["rows"]:   # rows of exact tools do not move with the records
        if r["evidence"] and all(e.startswith("tool: ") for e in r["evidence"]):
            assert other[r["id"]]["ours_text"] == r["ours_text"], r["id"]


def test_no_records_and_no_tools_leave_no_number_in_ours(tmp_path):
    def missing(ctx, **_):
        raise Missing("stubbed")
    tools = {k: missing for k in SOURCES if not k.startswith(RECORD_PREFIXES) and k not in ("robot", "absent")}
    (tmp_path / "empty").mkdir()
    rep = build(data=tmp_path / "empty", sources=tools)
    assert rep["counts"]["reproduced"] == rep["counts"]["differs"] == 0
    for r in rep["rows"]:
        assert not re.search(r"\d", r["ours_text"]), (r["id"], r["ours_text"])
    assert SOURCES["theorem"] is not missing   # the stubs are gone after the build


@pytest.mark.slow
def test_report_regenerates_identically(fast, tmp_path):
    from analysis.cli import main
    out = tmp_path / "report"
    assert main(["report", "--out", str(out)]) == 0
    first = {f: (out / f).read_bytes() for f in FILES}
    assert main(["report", "--out", str(out), "--json"]) == 0
    assert {f: (out / f).read_bytes() for f in FILES} == first
    md, page = first["REPORT.md"].decode(), first["report.html"].decode()
    assert md.count("\n| **") == len(load_claims())
    assert page.count("data:image/png;base64,") == sum(f["exists"] for f in build()["figures"])
    assert not re.search(r"<(script|link)\b|src=\"(?!data:)", page)   # readable offline: nothing fetched


def test_report_refuses_a_folder_not_its_own(tmp_path, capsys):
    from analysis.cli import main
    (tmp_path / "x.txt").write_text("someone's")
    assert main(["report", "--out", str(tmp_path)]) == 2
    assert "not written by hsa-toolkit" in capsys.readouterr().err


def test_compare_rules():
    assert compare("equal", [5.625, 5.625], 5.625)[0]
    assert not compare("equal", [64, 3], [64, 3, 1])[0]
    assert compare("order", 4.67e16, 1e17)[0] and not compare("order", 1.65e12, 1e11)[0]
    assert compare("at_least", 53_084_160, 53_000_000)[0] and not compare("at_least", 52e6, 53e6)[0]
    assert compare("holds", False, False)[0] and not compare("holds", True, False)[0]
    assert not compare("abs", 3.895, 2.83, 0.1)[0]
    assert compare("equal", ["7x7 stride 2 -> 32x32x32 ReLU"], ["7x7 stride 2 -> 32x32x32 ReLU"])[0]


def test_claims_file_checks(tmp_path):
    bad = tmp_path / "claims.toml"
    bad.write_text('[[claims]]\nid = "a"\ngroup = "g"\nsection = "s"\nstatement = "x"\npaper = 1\n'
                   'source = "nope"\nrule = "equal"\n')
    with pytest.raises(ValueError, match="unknown source"):
        load_claims(bad)
    bad.write_text('[[claims]]\nid = "a"\ngroup = "g"\nsection = "s"\nstatement = "x"\npaper = 1\n'
                   'source = "optimum"\nrule = "holds"\n')
    with pytest.raises(ValueError, match="holds needs"):
        load_claims(bad)


# ------------------------------------------------------------------ rows that wait for records, given some
def test_tabular_rows_read_tabular_records(fast, tmp_path):
    from analysis.runner import run_tasks
    from analysis.tabular import tabular_tasks
    from hsa_theory.learners import TabularConfig
    cfgs = [TabularConfig(m=4, n=2, episodes=1000), TabularConfig(m=4, n=2, sensor="faulty", episodes=1000),
            TabularConfig(variant="lookahead", m=4, n=2, episodes=200),
            TabularConfig(variant="deictic", m=4, n=2, episodes=200)]
    run_tasks(tabular_tasks(cfgs, range(2)), tmp_path / "tabular", jobs=1, progress=False)
    rows = {r["id"]: r for r in build(data=tmp_path)["rows"]}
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
    finish(d, config)
    (d / "summary.json").write_text(json.dumps({"episodes_done": cfg.n_episodes, "wall_s": hours * 3600,
                                                "timers_s": {"wall": hours * 3600}}))
    n = cfg.n_episodes
    pd.DataFrame({"episode": np.arange(n), "grasped": np.full(n, 2.0), "placed": np.full(n, placed),
                  "return": np.full(n, 2.0 + placed)}).to_parquet(d / "episodes.parquet", index=False)


def test_bottles_rows_read_bottles_records(fast, upright, tmp_path):
    b = tmp_path / "bottles"
    _bottles_run(b / "standard-bottles-cpu" / "r0000", 0, 1.5, 2.0)
    _bottles_run(b / "standard-bottles-cpu" / "r0001", 0, 1.7, 2.2)
    _bottles_run(b / "standard-bottles-n_clutter3-cpu" / "r0000", 3, 1.4, 2.4)
    (b / "bottles_cross.json").write_text(json.dumps([
        {"trained": "no clutter", "tested": "clutter", "realization": r, "placed_mean": 1.2 + r / 10,
         "grasped_mean": 1.9, "return_mean": 3.0, "episodes": 500} for r in (0, 1)]))
    shutil.copytree(upright / "upright" / "standard-L123-cpu", tmp_path / "upright" / "standard-L123-cpu")
    rows = {r["id"]: r for r in build(data=tmp_path)["rows"]}
    assert rows["bot-realizations"]["ours"] == 2 and rows["bot-realizations"]["status"] == "differs"
    assert rows["bot-cross-no-clutter"]["ours"] == pytest.approx(1.25)
    assert rows["bot-cross-no-clutter"]["status"] == "reproduced"
    assert rows["bot-cross-clutter"]["ours"] == pytest.approx(1.4)   # greedy phase of the clutter runs
    assert rows["bot-clutter-slightly-lower"]["ours"] is True      # 3.4 vs 3.6
    assert rows["bot-below-upright"]["ours"] is True               # 3.6 vs 3.9
    assert rows["time-bottles"]["ours"] == pytest.approx(2.1) and rows["time-bottles"]["status"] == "not reproducible here"
    assert rows["bot-topn-p"]["status"] == "no run yet"
    assert rows["time-bottles-paper-protocol"]["status"] == "no run yet"      # these records hold no rounds
    assert "lack their round records" in rows["time-bottles-paper-protocol"]["reason"]


@pytest.mark.slow
def test_topn_row_reads_the_topn_folder_and_compares_at_the_largest_common_n(rep, tmp_path):
    assert (DATA / "bottles" / "topn" / "bottles_topn.json").exists()   # the kept study is judged, not missing
    assert {r["id"]: r for r in rep["rows"]}["bot-topn-p"]["status"] != "no run yet"
    claims = [c for c in load_claims() if c["id"] == "bot-topn-p"]
    (tmp_path / "bottles" / "topn").mkdir(parents=True)
    for p200, want in ((1.0, True), (0.5, False)):
        confs = [{"rank": r, "n": n, "placed": {"mean": v}}
                 for r, n, v in (("p", 1, 0.2), ("q", 1, 0.9), ("p", 200, p200), ("q", 200, 0.6), ("p", 500, 0.0))]
        (tmp_path / "bottles" / "topn" / "bottles_topn.json").write_text(json.dumps({"episodes": 30, "configurations": confs}))
        row = judge(claims[0], Context(tmp_path, claims))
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
    claims = [c for c in load_claims() if c["id"].startswith("pp-")]
    ctx = Context(tmp_path, claims)
    rows = {c["id"]: judge(c, ctx) for c in claims}
    assert rows["pp-grasp"]["ours"][0] == pytest.approx(0.3) and rows["pp-grasp"]["ours_text"] == "0.30 / - / -"
    assert rows["pp-task"]["ours"][0] == pytest.approx(0.1) and rows["pp-grasps"]["ours"] == [200, 0, 0]
    assert rows["pp-places"]["ours"] == [60, 0, 0]
    assert all(r["status"] == "not reproducible here" and "held-out" in r["reason"] for r in rows.values()
               if r["id"] != "pp-setup")


@pytest.mark.slow
def test_large_row_counts_the_failed_realizations_of_both_folders(rep, fast, upright, tmp_path):
    # the committed records: every finished realization of both folders is counted once, with the greedy
    # stage-by-stage records and the protocol trials' verdict (and its stall line) in the note
    row = {r["id"]: r for r in rep["rows"]}["up-zd-mu-large"]
    summaries = [f for d in ("upright", "upright_large") for f in (DATA / d / "standard-large-cpu").glob("r*/summary.json")]
    done = [f for f in summaries if json.loads(f.read_text()).get("complete")]
    assert f"{len(done)} realizations of standard-large-cpu" in row["reason"] and len(done) > 3
    assert (DATA / "upright_large" / STAGES_FILE).exists() and (DATA / PROTOCOL_FOLDER).is_dir()
    assert "Stage by stage" in row["reason"] and "grasps take nothing" in row["reason"]
    assert "upright_large_stages table" in row["command"]
    assert "Protocol trials (paper_figs/data/upright_protocol/" in row["reason"] and "single out large" in row["reason"]
    assert "upright_large_protocol paper_figs/data/upright_protocol" in row["command"]
    # our own records without a second folder: the note says where more realizations would be
    alone = {r["id"]: r for r in build(data=upright)["rows"]}["up-zd-mu-large"]
    assert f"more realizations (issue 16) are not in {upright / 'upright_large'}/ yet" in alone["reason"]
    data, large = tmp_path / "data", "standard-large-cpu"   # realization 2 moved to the second folder
    shutil.copytree(upright / "upright" / large, data / "upright" / large)
    shutil.copytree(upright / "upright" / large / "r0002", data / "upright_large" / large / "r0002")
    shutil.rmtree(data / "upright" / large / "r0002")
    shutil.copy(upright / "upright" / ".hsa-toolkit", data / "upright_large" / ".hsa-toolkit")  # a folder of ours
    other = {r["id"]: r for r in build(data=data)["rows"]}["up-zd-mu-large"]
    assert "upright_large_sessions" in other["command"] and "3 realizations of standard-large-cpu: 0 end below 3" \
        in other["reason"]
    assert any("upright_large/standard-large-cpu/r0002/" in e for e in other["evidence"])
    assert "Stage by stage" not in other["reason"]   # no stage records in that folder
    assert "Protocol trials" not in other["reason"]   # nor trials


@pytest.mark.slow
def test_beyond_the_paper_rows_say_where_the_theorem_breaks_and_how_far_each_sensor_is(rep):
    rows = {r["id"]: r for r in rep["rows"] if r["group"] == "Tabular pegs on disks: beyond the paper"}
    assert {"beyond-horizon-4-1", "beyond-horizon-16-3", "beyond-distance-reduced"} <= set(rows)
    assert all(r["status"] == "holds beyond the paper" for r in rows.values()), {k: r["reason"] for k, r in rows.items()}
    h = rows["beyond-horizon-4-1"]
    assert h["ours_text"].startswith("Q*-irrelevant at t_max = 2..4, not at t_max = 5 (801 classes")
    assert "1 vs 0 pegs left to grasp" in h["reason"] and h["command"] == "hsa verify --m 4 --n 1 --tmax 1-8"
    # the report's fixture shrinks ctx.verify to m = 4, n = 1, where reduced is Q*-irrelevant: distance 0 there
    assert rows["beyond-distance-full"]["ours_text"].startswith("epsilon_q = 0, epsilon_v = 0, epsilon_pi = 0")


def test_distance_rows_check_the_distances_against_the_verdicts():
    from analysis.report.sources.theory import distance
    ctx = Context()
    ctx.verify = lambda m, n, s, method="auto": {   # a verdict whose distance contradicts it
        "q_star_irrelevant": {"class": True}, "pi_star_irrelevant": {"class": True},
        "distance": {"epsilon_q": 1, "epsilon_v": 1, "epsilon_pi": 0,
                     "violating_share": {"q_star": 0.1, "a_star": 0.1, "pi_star": 0.0}},
        "greedy_loss": {"worst_state": None, "reason": "the explicit MDP would have 1.2e+09 state-actions"}}
    row = distance(ctx, 4, 2, "full")
    assert row.value is False and "greedy loss not computed here (the explicit MDP" in row.note


def test_greedy_loss_rows_check_the_loss_against_its_bound(monkeypatch):
    from analysis.report.context import NotHere
    monkeypatch.setattr(Context, "verify", EXACT_VERIFY)   # m = 2, n = 2 itself, whichever fixtures ran before
    from analysis.report.sources.theory import greedy_loss
    real = greedy_loss(Context(), 2, 2, "reduced")   # not Q*-irrelevant (epsilon_q = 1), yet greedy loses nothing
    assert real.value is True and real.text.startswith("greedy loss 0 at worst") and "bound 2 epsilon_q H = 8" in real.text
    ctx = Context()
    ctx.verify = lambda m, n, s, method="auto": {   # a loss over its bound
        "q_star_irrelevant": {"class": False}, "distance": {"epsilon_q": 1},
        "greedy_loss": {"worst_state": 9.0, "worst_start": 9.0, "mean_start": 9.0, "bound": 8, "horizon": 4}}
    assert greedy_loss(ctx, 2, 2, "reduced").value is False
    with pytest.raises(NotHere, match="state abstractions"):
        greedy_loss(Context(), 2, 1, "lookahead")


def test_a_finding_beyond_the_paper_is_never_counted_as_reproduced(tmp_path):
    """Claims with beyond = true (ours, not the paper's) get their own statuses, kept out of "reproduced"."""
    from analysis.report.context import Ours
    claim = {"id": "beyond-x", "group": "g", "section": "s", "statement": "a finding", "paper": True,
             "paper_text": "not in the paper", "source": "probe", "rule": "holds", "beyond": True}
    saved = dict(SOURCES)
    try:
        for value, want in ((True, "holds beyond the paper"), (False, "fails beyond the paper")):
            SOURCES["probe"] = lambda ctx, v=value: Ours(v, str(v), "cmd", [], "")
            assert judge(claim, Context(tmp_path, [claim]))["status"] == want
            assert judge({**claim, "beyond": False}, Context(tmp_path, [claim]))["status"] == (
                "reproduced" if value else "differs")
    finally:
        SOURCES.clear()
        SOURCES.update(saved)
    beyond = [c for c in load_claims() if c["id"].startswith("beyond-")]
    assert beyond and all(c.get("beyond") for c in beyond)
