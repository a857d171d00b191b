"""The precision of the cpu presets: ``auto`` (bfloat16 only where the CPU runs it natively), resolved before records."""
import pytest


def test_emulated_bfloat16_is_announced(monkeypatch):
    """On a CPU without native bfloat16 the cpu presets' precision would slow training ~14x: say so."""
    import warnings as w

    import torch

    from hsa_full.agents import agent as agent_mod
    from hsa_full.agents.config import preset
    monkeypatch.setattr(agent_mod, "bfloat16_is_native", lambda device: False)
    cfg = preset("tiny", precision="bfloat16")
    levels, tmax = cfg.hsa_levels(), 2
    with w.catch_warnings(record=True) as caught:
        w.simplefilter("always")
        agent_mod.make_agent(cfg, levels, tmax, torch.device("cpu"), torch.Generator().manual_seed(0))
        agent_mod.make_agent(preset("tiny"), levels, tmax, torch.device("cpu"), torch.Generator().manual_seed(0))
    msgs = [str(c.message) for c in caught if issubclass(c.category, RuntimeWarning)]
    assert len(msgs) == 1 and "precision=float32" in msgs[0]


def _flags(monkeypatch, flags):
    """Pretend the CPU has exactly ``flags`` (what ``/proc/cpuinfo`` would list)."""
    from hsa_full.agents import agent as agent_mod
    monkeypatch.setattr(agent_mod, "cpu_flags", lambda: set(flags))


@pytest.mark.parametrize("flags,want", [({"avx512f", "avx512bw"}, "float32"), ({"avx512f", "avx512_bf16"}, "bfloat16"),
                                        ({"amx_tile", "amx_bf16"}, "bfloat16"), (set(), "float32")])
def test_auto_is_bfloat16_only_with_native_instructions(monkeypatch, flags, want):
    """AVX-512 alone (oneDNN emulates bfloat16 there) gives float32; AVX-512 BF16 or AMX give bfloat16."""
    from hsa_full.agents.agent import resolve_precision
    from hsa_full.agents.config import preset
    _flags(monkeypatch, flags)
    assert resolve_precision(preset("cpu"), "cpu").precision == want
    assert resolve_precision(preset("cpu", precision="float32"), "cpu").precision == "float32"   # asked for: kept


def test_cpu_presets_ask_for_auto_and_the_others_are_unchanged():
    from hsa_full.agents.config import DOMAINS, preset
    for domain in DOMAINS:
        assert preset("cpu", domain=domain).precision == "auto"
        assert preset("paper", domain=domain).precision == preset("tiny", domain=domain).precision == "float32"


def test_records_hold_the_resolved_precision_and_a_resume_across_it_is_refused(monkeypatch, capsys, tmp_path):
    """A run recorded as bfloat16, resumed with auto where auto means float32: one line, exit 2, nothing written."""
    import json

    from analysis.cli import main
    out = tmp_path / "runs"
    args = ["train", "upright", "--out", str(out), "--preset", "tiny", "--set", "n_episodes=8", "--set", "greedy_from=8",
            "--set", "precision=auto", "--device", "cpu", "--json"]
    _flags(monkeypatch, {"avx512_bf16"})
    assert main(args) == 0
    folder = out / "standard-L123-tiny" / "r0000"
    for name in ("config.json", "task.json"):
        rec = json.loads((folder / name).read_text())
        train = rec["config"]["train"] if name == "config.json" else rec["config"]
        assert train["precision"] == "bfloat16"
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    capsys.readouterr()
    _flags(monkeypatch, {"avx512f"})
    try:
        code = main(args + ["--resume"])
    except SystemExit as e:
        code = e.code
    _, err = capsys.readouterr()
    assert code == 2 and err.count("\n") == 1 and "precision" in err and "bfloat16" in err, err
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before
