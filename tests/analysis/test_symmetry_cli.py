"""``hsa train ... --set symmetry=...`` and ``--set place_symmetry=...``: a group the domain's rules break, or an
unknown one, is refused with one line and exit 2, nothing written; a dry run says which networks the group augments
(docs/symmetry.md)."""
import pytest

from clitools import run_main as _main


@pytest.mark.parametrize("args, needle", [
    (["upright", "--set", "symmetry=d4"], "symmetry=d4 cannot be served on upright: the upright hand closes along world y"),
    (["upright", "--set", "symmetry=c4"], "symmetry=c4 cannot be served on upright"),
    (["sixdof", "--set", "symmetry=d2"], "symmetry=d2 cannot be served on sixdof: the 6-DoF sense images"),
    (["bottles", "--set", "symmetry=d8"], "symmetry must be one of none, d2, c4, d4, got 'd8'"),
    (["upright", "--variant", "deictic", "--set", "symmetry=d2"], "cannot be served on upright: variant deictic"),
    (["upright", "--set", "place_symmetry=half_turn"], "place_symmetry=half_turn cannot be served on upright"),
    (["sixdof", "--set", "place_symmetry=half_turn"], "place_symmetry=half_turn cannot be served on sixdof"),
    (["bottles", "--set", "place_symmetry=quarter"], "place_symmetry must be one of none, half_turn, got 'quarter'"),
])
def test_refusals_are_one_line_and_write_nothing(tmp_path, capsys, args, needle):
    out = tmp_path / "runs"
    code, stdout, err = _main(["train", *args, "--preset", "tiny", "--out", str(out)], capsys)
    assert code == 2, (code, err)
    assert err.count("\n") == 1 and stdout == "" and needle in err, err
    assert not out.exists()


def test_dry_run_names_the_augmented_networks(tmp_path, capsys):
    code, out, err = _main(["train", "bottles", "--preset", "tiny", "--set", "symmetry=d4", "--out",
                            str(tmp_path / "runs"), "--dry-run"], capsys)
    assert code in (0, None), err
    assert out.startswith("standard-bottles-set_size8-d4-tiny:")
    assert "symmetry d4 (8 elements) augments L1 grasp, L2 grasp, L3 grasp, L4 grasp; place networks not augmented" in out
    assert not (tmp_path / "runs").exists()


def test_dry_run_names_the_half_turn(tmp_path, capsys):
    code, out, err = _main(["train", "bottles", "--preset", "tiny", "--set", "symmetry=d2", "--set",
                            "place_symmetry=half_turn", "--out", str(tmp_path / "runs"), "--dry-run"], capsys)
    assert code in (0, None), err
    assert out.startswith("standard-bottles-set_size8-d2-halfturn-tiny:") and "'place_symmetry': 'half_turn'" in out
    assert "symmetry d2 (4 elements) augments L1 grasp" in out
    assert "place_symmetry half_turn augments every place network" in out and "place rotations 0 <-> 2" in out
    assert not (tmp_path / "runs").exists()
