"""The bfloat16 precision of the cpu presets, where the CPU emulates it."""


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
