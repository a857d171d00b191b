"""investigations.learning_arms compares the arms of issue 48 per domain on their own wall clocks, from records only
(hand-written finished realizations, :func:`records.cnn_run`)."""
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from records import cnn_run

from analysis.report.context import EXPERT_NOTE, SYMMETRY_NOTE
from hsa_full.agents.config import preset
from investigations import learning_arms as la

EPISODES, GREEDY, WINDOW, LAST = 400, 300, 100, 100


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    """``arms/bottles/{bf16,expert-d4}``, ``arms/upright/up-expert`` and kept runs of both domains (3 and 2)."""
    base = tmp_path_factory.mktemp("arms")
    rng = np.random.default_rng(5)
    bottles = preset("cpu", domain="bottles", precision="bfloat16")
    run = lambda out, cfg, r: cnn_run(out, cfg, "cpu", r, rng, EPISODES, GREEDY)
    run(base / "arms" / "bottles" / "bf16", bottles, 0)
    run(base / "arms" / "bottles" / "expert-d4",
        preset("cpu", domain="bottles", precision="bfloat16", expert_episodes=50, symmetry="d4"), 0)
    run(base / "arms" / "upright" / "up-expert", preset("cpu", precision="bfloat16", expert_episodes=20), 0)
    for r in range(3):
        run(base / "kept" / "bottles", preset("cpu", domain="bottles", precision="float32"), r)
    for r in range(2):
        run(base / "kept" / "upright", preset("cpu", precision="bfloat16"), r)
    return base


def _args(root: Path, out: Path) -> list[str]:
    return [str(root / "arms"), "--kept", f"bottles={root / 'kept' / 'bottles'}", "--kept",
            f"upright={root / 'kept' / 'upright'}", "--out", str(out), "--window", str(WINDOW), "--last", str(LAST)]


def _by_hand(d: Path, metric: str) -> dict:
    """What the table must say of one realization, computed here from its files."""
    e, rd = pd.read_parquet(d / "episodes.parquet"), pd.read_parquet(d / "rounds.parquet")
    s = json.loads((d / "summary.json").read_text())
    raw = np.array([e["seconds"].iloc[:i + 1].sum() + rd.loc[rd["episode"] <= i + 1, "seconds"].sum() for i in range(len(e))])
    hours = raw * s["wall_s"] / raw[-1] / 3600
    return {"greedy": {m: e[m].iloc[-LAST:].astype(float).mean() for m in ("placed", "grasped", "return")},
            "wall_h": s["wall_s"] / 3600, "load": np.mean(s["load_average_1min"]),
            "windows": [e[metric].iloc[k:k + WINDOW].astype(float).mean() for k in range(0, GREEDY, WINDOW)],
            "window_hours": [hours[k + WINDOW - 1] for k in range(0, GREEDY, WINDOW)]}


def test_the_table_holds_what_the_records_say(root, tmp_path, capsys):
    assert la.main(_args(root, tmp_path)) == 0
    arms = {(a["domain"], a["arm"]): a for a in json.loads((tmp_path / "learning_arms.json").read_text())["arms"]}
    assert set(arms) == {("bottles", "kept"), ("bottles", "bf16"), ("bottles", "expert-d4"), ("upright", "kept"),
                         ("upright", "up-expert")}
    kept = arms[("bottles", "kept")]
    hand = [_by_hand(root / "kept" / "bottles" / "standard-bottles-cpu" / f"r{r:04d}", "placed") for r in range(3)]
    assert kept["realizations"] == [0, 1, 2] and kept["precision"] == ["float32"] and kept["change"] == {}
    assert kept["wall_h"] == pytest.approx([h["wall_h"] for h in hand])
    assert kept["load_mean"] == pytest.approx([h["load"] for h in hand])
    for m in ("placed", "grasped", "return"):
        v = [h["greedy"][m] for h in hand]
        assert kept["greedy"][m]["mean"] == pytest.approx(np.mean(v)) and kept["greedy"][m]["std"] == pytest.approx(np.std(v, ddof=1))
    mean = np.mean([h["windows"] for h in hand], axis=0)
    assert kept["curve"]["placed"] == pytest.approx(mean)
    assert kept["curve"]["hours"] == pytest.approx(np.mean([h["window_hours"] for h in hand], axis=0), rel=1e-5)  # float32 seconds
    for level in (0.25, 0.5, 1.0):   # the first window of the mean curve at or above the level
        hit = [i for i, v in enumerate(mean) if v >= level]
        got = kept["first_reached"][f"placed {level:g}"]
        assert got == (None if not hit else {"hours": pytest.approx(kept["curve"]["hours"][hit[0]], rel=1e-5),
                                              "episodes": (hit[0] + 1) * WINDOW})
    # random episodes (grasped ~ 1.2, placed ~ 0.84) and walls of 3,000-9,000 s: short of the target
    assert not kept["met"] and "placed below 1.6" in kept["short"] and "grasped below 1.9" in kept["short"]
    assert kept["met"] == all(h["wall_h"] <= 2 and h["greedy"]["placed"] >= 1.6 and h["greedy"]["grasped"] >= 1.9 for h in hand)

    d4 = arms[("bottles", "expert-d4")]
    assert d4["change"] == {"expert_episodes": [0, 50], "symmetry": ["none", "d4"]}
    assert d4["label"] == f"{EXPERT_NOTE}; {SYMMETRY_NOTE.format('d4')}" and arms[("bottles", "bf16")]["label"] == ""
    up = arms[("upright", "up-expert")]
    h = _by_hand(root / "arms" / "upright" / "up-expert" / "standard-L123-expert20-cpu" / "r0000", "return")
    assert up["greedy"]["return"]["mean"] == pytest.approx(h["greedy"]["return"]) and up["greedy"]["return"]["std"] is None
    assert up["curve"]["return"] == pytest.approx(h["windows"]) and up["target"] == {"return": 3.85}
    assert up["label"] == EXPERT_NOTE and up["change"] == {"expert_episodes": [0, 20]}
    md = (tmp_path / "learning_arms.md").read_text()
    assert f"| expert-d4 ({EXPERT_NOTE}; {SYMMETRY_NOTE.format('d4')}) | expert_episodes 0 -> 50, symmetry none -> d4 |" in md
    assert "return >= 3.85 within 20 min" in md and "## upright" in md
    assert md in capsys.readouterr().out
    for f in ("learning_arms.png", "learning_arms.pdf"):
        assert (tmp_path / f).stat().st_size > 1000


def test_bad_input_is_one_line_exit_2_and_nothing_written(root, tmp_path, capsys):
    out = tmp_path / "out"
    cases = [([str(tmp_path / "none"), "--out", str(out)], "is not a folder of domain folders"),
             ([*_args(root, out)[:1], "--kept", "bottles", "--out", str(out)], "--kept takes DOMAIN=FOLDER"),
             ([*_args(root, out)[:1], "--kept", f"bottles={tmp_path / 'none'}", "--out", str(out)],
              "no realizations of standard-bottles-cpu"),
             ([*_args(root, out), "--last", "200"], "are not all greedy")]
    (tmp_path / "odd" / "sixdof").mkdir(parents=True)
    cases.append(([str(tmp_path / "odd"), "--out", str(out)], "no target for the domain folder 'sixdof'"))
    for args, words in cases:
        assert la.main(args) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and words in err and "Traceback" not in err, (args, err)
    assert not out.exists()
