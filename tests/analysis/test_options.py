"""The command line's options come from the configs' fields (analysis.options): help, defaults, --set, --fields."""
from __future__ import annotations

import dataclasses

import pytest

from analysis.cli import TABULAR_OPTIONS, build_parser, main
from analysis.options import field_docs, fields_table, given
from hsa_full.agents.config import TrainConfig, preset
from hsa_full.bottles.config import BottlesConfig
from hsa_full.core.levels import HSALevels
from hsa_full.upright.config import WorldConfig
from hsa_theory.learners import TabularConfig


def _sub(parser, *names):
    for name in names:
        action = next(a for a in parser._actions if a.dest in ("command", "what"))
        parser = action.choices[name]
    return parser


@pytest.mark.parametrize("cls", [TabularConfig, TrainConfig, WorldConfig, BottlesConfig, HSALevels])
def test_every_config_field_is_documented(cls):
    docs = field_docs(cls)
    assert set(docs) == {f.name for f in dataclasses.fields(cls)} and all(len(d) > 5 for d in docs.values())
    assert not any("``" in d or ":class:" in d for d in docs.values())   # made plain for a terminal


def test_train_tabular_has_an_option_per_field_with_its_doc_and_default():
    assert TABULAR_OPTIONS == tuple(f.name for f in dataclasses.fields(TabularConfig))
    p = _sub(build_parser(), "train", "tabular")
    docs = field_docs(TabularConfig)
    by_dest = {a.dest: a for a in p._actions}
    for f in dataclasses.fields(TabularConfig):
        a = by_dest[f.name]
        assert a.default is None and a.help.startswith(docs[f.name])
        if f.default is not None:
            shown = f"{f.default:g}" if isinstance(f.default, float) else str(f.default)
            assert a.help.endswith(f"(default {shown})"), a.help
    # nothing given: the dataclass's own defaults, from the one place they are written
    args = p.parse_args(["--out", "x"])
    assert given(args, TabularConfig) == {} and TabularConfig(**given(args, TabularConfig)) == TabularConfig()
    args = p.parse_args(["--out", "x", "--m", "8", "--alpha", "0.5", "--variant", "lookahead"])
    assert TabularConfig(**given(args, TabularConfig)) == TabularConfig(m=8, alpha=0.5, variant="lookahead")


def test_train_upright_and_bottles_options_carry_the_field_docs():
    p = build_parser()
    up, bottles = _sub(p, "train", "upright"), _sub(p, "train", "bottles")
    helps = {a.dest: a.help for a in up._actions}
    for name in ("variant", "levels", "grid"):
        assert helps[name].startswith(field_docs(TrainConfig)[name])
    bhelps = {a.dest: a for a in bottles._actions}
    assert bhelps["n_clutter"].option_strings == ["--clutter"]
    assert bhelps["n_clutter"].help.startswith(field_docs(BottlesConfig)["n_clutter"])
    assert bhelps["families"].help.endswith("(default round)")


def _config(capsys, args, out):
    code = main(["train", *args, "--dry-run", "--json", "--out", str(out / "runs")])
    out, err = capsys.readouterr()
    assert code == 0, err
    import json
    return TrainConfig.from_dict(json.loads(out)["config"])


def test_set_addresses_world_fields_by_name_typed_by_the_field(capsys, tmp_path):
    cfg = _config(capsys, ["upright", "--preset", "tiny", "--set", "world.tmax=6", "--set", "world.settle=false",
                           "--set", "world.peg_height=0.05,0.08", "--set", "lr=0.001"], tmp_path)
    w = cfg.world_config()
    assert (w.tmax, w.settle, w.peg_height, cfg.lr) == (6, False, (0.05, 0.08), 0.001)
    cfg = _config(capsys, ["bottles", "--preset", "tiny", "--clutter", "2", "--families", "flask",
                           "--set", "world.p_upright=1"], tmp_path)
    w = cfg.world_config()
    assert (w.n_clutter, w.families, w.p_upright) == (2, ("flask",), 1.0)


def test_deictic_is_a_variant_word_of_the_command_line(capsys, tmp_path):
    cfg = _config(capsys, ["upright", "--preset", "tiny", "--variant", "deictic", "--grid", "8"], tmp_path)
    assert (cfg.variant, cfg.levels, cfg.grid) == ("deictic", "deictic", (8,))
    assert cfg.hsa_levels().variant == "deictic" and cfg.hsa_levels().L == 1


def test_fields_lists_every_protocol_and_world_field_under_the_preset(capsys):
    assert main(["train", "upright", "--preset", "cpu", "--fields"]) == 0
    out = capsys.readouterr().out
    cfg = preset("cpu")
    assert fields_table(cfg) in out and fields_table(cfg.world_config(), prefix="world.") in out
    assert "n_episodes = 30000: " in out and "world.tmax = 4: " in out
    assert main(["train", "bottles", "--fields"]) == 0
    assert "world.n_clutter = 0: Clutter blocks" in capsys.readouterr().out


def test_out_is_still_required_to_train(capsys):
    assert main(["train", "upright", "--preset", "tiny"]) == 2
    err = capsys.readouterr().err
    assert "--out is required" in err and err.count("\n") == 1



@pytest.mark.parametrize("argv,absent", [
    (["--help"], ("numba", "hsa_theory", "hsa_full", "scipy", "pandas", "gymnasium", "torch")),
    (["train", "tabular", "--out", "x"], ("hsa_full", "gymnasium", "torch", "scipy.stats")),
])
def test_a_command_line_imports_only_what_its_command_needs(argv, absent):
    """``hsa --help`` starts about as fast as Python: a command's options import its modules only when it is named."""
    import subprocess
    import sys
    code = (f"import sys; from analysis.cli import build_parser; build_parser({argv!r}).format_help(); "
            f"print(sorted(m for m in {absent!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_a_named_command_gets_every_option_and_the_others_none():
    p = build_parser(["train", "tabular", "--out", "x"])
    tabular = {a.dest for a in _sub(p, "train", "tabular")._actions}
    assert set(TABULAR_OPTIONS) | {"realizations", "seed", "out", "jobs", "scheduler", "resume", "json"} < tabular
    assert {a.dest for a in _sub(p, "train", "upright")._actions} == {"help"}
    assert {a.dest for a in _sub(p, "counts")._actions} == {"help"}
