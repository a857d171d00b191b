"""The hsa_full commands: pictures written atomically, one-line errors with exit status 2, light imports."""
import json
import subprocess
import sys

import pytest

from analysis.cli import main



def test_render_writes_a_png(tmp_path, capsys):
    out = tmp_path / "figs" / "levels.png"
    assert main(["render", "--preset", "L12", "--seed", "3", "--out", str(out), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and info["levels"] == 2
    assert sorted(p.name for p in out.parent.iterdir()) == [".hsa-toolkit", "levels.png"]   # no temp file left


@pytest.mark.parametrize("preset,world", [("L123", "WorldConfig"), ("bottles", "BottlesConfig")])
def test_render_fields_lists_the_world_config_it_would_draw(preset, world, tmp_path, capsys, monkeypatch):
    """--fields prints every field of the preset's world config, --set applied, and draws nothing."""
    import dataclasses

    from hsa_full.bottles.config import BottlesConfig
    from hsa_full.upright.config import WorldConfig
    cls = {"WorldConfig": WorldConfig, "BottlesConfig": BottlesConfig}[world]
    first = dataclasses.fields(cls)[0].name
    monkeypatch.chdir(tmp_path)
    assert main(["render", "--preset", preset, "--fields", "--set", f"{first}=1"]) == 0
    lines = capsys.readouterr().out.splitlines()[1:]
    assert [x.split(" = ")[0] for x in lines] == [f.name for f in dataclasses.fields(cls)]
    assert lines[0].startswith(f"{first} = 1: ")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("argv,msg", [
    (["render", "--image-px", "0"], "image size must be >= 1 pixel"),
    (["render", "--preset", "L4"], "unknown HSA preset"),
    (["render", "--seed", "-1"], "seed must be a non-negative integer"),
    (["render", "--out", "levels.jpg"], "must end in .png"),
    (["levels", "--image-px", "0"], "image size"),
    (["render", "--set", "peg_radius=0,0.02"], "peg_radius must be a range"),
    (["render", "--set", "disk_height=-0.01,0.02"], "disk_height must be a range"),
    (["render", "--set", "n_pegs=two"], "cannot read 'two'"),
    (["render", "--set", "colour=red"], "FIELD one of"),
])
def test_bad_input_is_one_line_and_exit_2(argv, msg, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    if "--out" not in argv:
        argv = argv + (["--out", str(tmp_path / "x.png")] if argv[0] == "render" else [])
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert msg in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []                                    # nothing written


def test_levels_command(capsys):
    assert main(["levels", "--preset", "L1", "--json"]) == 0
    r = json.loads(capsys.readouterr().out)
    assert r["outputs_per_decision"] == 262144 and r["levels"][0]["samples_per_axis"] == 64
    assert main(["levels", "--preset", "small"]) == 0
    assert "largest hole 33.75 mm" in capsys.readouterr().out


def test_hsa_full_imports_stay_light():
    # gymnasium loads with the package: importing it registers the envs (hsa_full.GYM_IDS)
    code = ("import sys, hsa_full, hsa_full.upright.world, hsa_full.core.levels; "
            "print(sorted(m for m in ('torch', 'matplotlib') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
