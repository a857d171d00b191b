"""paper_figs.extra.action_counts: design()'s counts at the paper's operating points equal the paper's
published numbers, HSA grows by one level per n-fold finer precision while the flat count grows as
p^-3, and the script writes its three files (or refuses a bad --out in one line)."""
import json
import math

import pytest

from paper_figs.extra import action_counts as ac

# The paper's numbers, typed from its text (sections named), not from the script.
PAPER = {
    ("upright", (4, 4, 4)): (262_144, 192),        # Upright Pegs on Disks: "192 versus 262,144"
    ("bottles", (6, 6, 6)): (53_084_160, 708),     # Bottles on Coasters: "over 53 million" (96^3 x 60), "708"
    ("bottles", (6, 4, 4)): (53_084_160, 404),     # Bottles on Coasters: "HSA only needs 404"
}


def _domain(key: str) -> ac.Domain:
    return next(d for d in ac.DOMAINS if d.key == key)


def test_operating_points_are_the_papers():
    got = {(r["domain"], tuple(r["samples"])): (r["flat"], r["hsa"]) for r in ac.operating_points()}
    for k, v in PAPER.items():
        assert got[k] == v, k
    assert min(v for (_, v) in PAPER.values()) > 0
    (six,) = [r for r in ac.operating_points() if r["domain"] == "6dof"]
    assert round(math.log10(six["flat"])) == 17     # DQN example: "on the order of 10^17"
    assert six["levels"] == 6                       # 6-DoF Pick-Place: L = 6, 3 position + 3 Euler angles
    assert len(six["samples"]) == 3


@pytest.mark.parametrize("key", ["upright", "bottles", "6dof"])
def test_hsa_grows_by_one_level_per_n_fold_precision_flat_as_cube(key):
    dom = _domain(key)
    n, orient = dom.samples, sum(dom.orientations)
    rows = [ac._counts(dom, dom.precision_m / n**k, dom.orientations) for k in range(3)]
    for a, b in zip(rows, rows[1:]):
        assert b["hsa"] - a["hsa"] == n**3                     # one more level of n^3 outputs
        assert b["levels"] == a["levels"] + 1
        assert b["flat"] == a["flat"] * n**3                   # n-fold finer per axis: n^3 more cells
    # across the whole sweep: HSA is n^3 per position level plus the orientation samples, flat is ceil(w/p)^3 x orient
    for r in ac.position_sweep(dom, 33):
        L = max(1, math.ceil(math.log(dom.workspace_m / (r["precision_mm"] / 1000)) / math.log(n) - 1e-9))
        assert r["hsa"] == L * n**3 + orient
        cells = math.ceil(dom.workspace_m * 1000 / r["precision_mm"] - 1e-9)
        assert r["flat"] == cells**3 * math.prod(dom.orientations)
    sweep = ac.position_sweep(dom)
    assert sweep[0]["precision_mm"] > sweep[-1]["precision_mm"]
    assert sweep[-1]["flat"] == 1000 * rows[0]["flat"]         # 10x finer: 10^3 more flat actions
    assert sweep[-1]["hsa"] < 2 * rows[0]["hsa"]               # ... and HSA not even twice as many


def test_orientation_sweep_is_linear_for_hsa_and_power_for_flat():
    dom = _domain("6dof")
    rows = {r["orientations"][0]: r for r in ac.orientation_sweep(dom)}
    assert rows[360]["hsa"] == 3 * 1000 + 3 * 360
    coarse, fine = rows[36], rows[3600]
    assert fine["hsa"] - coarse["hsa"] == 3 * (3600 - 36)
    assert fine["flat"] == coarse["flat"] * 100**3
    assert ac.orientation_sweep(_domain("upright")) == []


def test_script_writes_three_files(tmp_path, capsys):
    out = tmp_path / "figs"
    assert ac.main(["--out", str(out)]) == 0
    assert {p.name for p in out.iterdir()} >= {"action_counts.png", "action_counts.md", "action_counts.json"}
    data = json.loads((out / "action_counts.json").read_text())
    assert {r["hsa"] for r in data["operating_points"]} >= {192, 708, 404}
    assert len(data["position_sweep"]["bottles"]) == ac.TABLE_POINTS
    md = (out / "action_counts.md").read_text()
    assert "262,144" in md and "53,084,160" in md
    assert (out / "action_counts.png").read_bytes()[:4] == b"\x89PNG"
    assert "upright: 5.625 mm, flat 262,144, HSA 192" in capsys.readouterr().out


def test_out_that_is_a_file_is_refused_in_one_line(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    for bad in (f, f / "below"):
        assert ac.main(["--out", str(bad)]) == 2
        err = capsys.readouterr().err.strip()
        assert err.startswith("python -m paper_figs.extra.action_counts: error:") and "\n" not in err
    assert f.read_text() == "x"
