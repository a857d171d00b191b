"""The bottles-on-coasters level figure: what it plays and reports, and the script writing its PNG."""
import math

import numpy as np
import pytest

from hsa_full.bottles import draw
from hsa_full.bottles.config import BottlesConfig
from hsa_full.bottles.draw import PLACE_NAMES, hand_outline, levels_figure
from hsa_full.bottles.world import BottlesBatch
from hsa_full.core.levels import level_preset

SMALL = BottlesConfig(set_size=8)


def test_levels_figure_info_matches_the_world():
    fig, info = levels_figure("bottles", seed=3, world=SMALL)
    assert [r["stage"] for r in info["rows"]] == ["grasp", "place"] and info["rewards"] == [1.0, 1.0]
    assert len(fig.axes) >= 12 and info["levels"] == "bottles" and len(info["bottles"]) == 2
    lv = level_preset("bottles")
    g, p = info["grasp"], info["place"]
    for r in (g, p):
        assert len(r["actions"]) == 4 and len(r["positions"]) == 3
        assert np.allclose(lv.leaf_position(r["actions"][:3]), r["ee"]) and np.allclose(r["positions"][-1], r["ee"])
    assert 0 <= g["actions"][3] < 60 and -90 <= g["angle_deg"] <= 90 and g["object"] in (0, 1)
    assert p["rotation"] == p["actions"][3] and p["rotation"] in range(3) and p["rotation_name"] == PLACE_NAMES[p["rotation"]]
    assert p["object"] == g["object"] and p["coaster"] in (2, 3) and (g["t"], p["t"]) == (0, 1)
    # replaying the recorded actions in a fresh world gives the same rewards
    w = BottlesBatch(1, "bottles", SMALL)
    w.reset(np.random.default_rng(3))
    got = [float(w.step(np.array([a]))[0]) for r in (g, p) for a in r["actions"]]
    assert got[3] == g["reward"] and got[7] == p["reward"]
    assert math.isclose(math.degrees(w.angles[g["actions"][3]]), g["angle_deg"])


def test_levels_figure_place_first_and_checks():
    fig, info = levels_figure("bottles404", seed=3, world=SMALL, stage="place")
    assert [r["stage"] for r in info["rows"]] == ["place", "grasp"] and info["rows"][0]["t"] == 1
    assert info["levels"] == "bottles404"
    with pytest.raises(ValueError, match="stage"):
        levels_figure(world=SMALL, stage="both")
    with pytest.raises(ValueError, match="seed"):
        levels_figure(seed=-1, world=SMALL)


def test_hand_outline_of_a_top_down_hand():
    palm, left, right = hand_outline(np.eye(3), np.zeros(3))
    assert np.allclose(np.sort(palm[:, 1])[[0, -1]], [-0.0525, 0.0525]) and np.allclose(np.abs(palm[:, 0]), 0.005)
    assert np.allclose(left[:, 1].mean(), -0.0475) and np.allclose(right[:, 1].mean(), 0.0475)


def test_script_writes_the_png(tmp_path, capsys):
    from paper_figs.bottles_sense_images import main
    info = main(["--out", str(tmp_path), "--seed", "3", "--set-size", "8"])
    png = tmp_path / "bottles_sense_images.png"
    assert info["path"] == str(png) and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [f.name for f in tmp_path.iterdir()] == ["bottles_sense_images.png"]   # no temporary file left
    out = capsys.readouterr().out
    assert "place rotation" in out and "grasp angle" in out
