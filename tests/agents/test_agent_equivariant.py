"""The C4-equivariant Q-map networks (``network=equivariant``): exact equivariance per domain at its real image size,
shapes as the paper's networks, refusals, bfloat16, and a tiny training run reproducible from its seed."""
import dataclasses

import numpy as np
import pytest
import torch

from analysis.results import write_npz
from analysis.upright import variant_name
from hsa_full.agents.config import TrainConfig, equivariant_pools, preset
from hsa_full.agents.nets import adam, bottles_network, parameter_count, q_network
from hsa_full.agents.equivariant import equivariant_network
from hsa_full.agents.train import Trainer
from resume import assert_same_run, resumed

torch.set_num_threads(1)

# (domain, input channels, samples, image px, the paper's network of that level)
LEVELS = [("upright", 1, 4, 64, lambda: q_network(1, 4)),
          ("upright", 2, 16, 64, lambda: q_network(2, 16)),
          ("bottles", 2, 6, 48, lambda: bottles_network(2, 216, 6, 48)),
          ("sixdof", 1, 6, 60, lambda: bottles_network(1, 216, 6, 60)),
          ("sixdof", 2, 6, 60, lambda: bottles_network(2, 216, 6, 60))]


@pytest.mark.slow
@pytest.mark.parametrize("domain, cin, n, px, paper", LEVELS)
def test_turning_the_image_turns_the_q_map_and_keeps_z(domain, cin, n, px, paper):
    net = equivariant_network(domain, cin, n, px, generator=torch.Generator().manual_seed(3))
    x = torch.rand(2, cin, px, px, generator=torch.Generator().manual_seed(4))
    with torch.no_grad():
        q = net(x)
        assert q.shape == (2, n, n, n) and paper()(x).reshape(2, -1).shape == (2, n**3)   # the paper's outputs
        scale = max(1.0, float(q.abs().max()))
        for k in (1, 2, 3):
            turned = net(torch.rot90(x, k, (2, 3)))
            assert float((turned - torch.rot90(q, k, (1, 2))).abs().max()) <= 1e-5 * scale
        # not vacuous: the map is not turn-invariant, and z channels differ (so "z in place" is checked)
        assert float((torch.rot90(q, 1, (1, 2)) - q).abs().max()) > 1e-3 * scale
        assert float((q[..., 0] - q[..., 1]).abs().max()) > 1e-3 * scale
        # a transpose (a reflection, outside C4) is not respected: the test can tell a wrong symmetry apart
        flipped = net(x.transpose(2, 3))
        assert float((flipped - q.transpose(1, 2)).abs().max()) > 1e-3 * scale


@pytest.mark.slow
def test_sizes_are_near_the_papers_at_the_same_width():
    for domain, cin, n, px, paper in LEVELS[:3]:
        ratio = parameter_count(equivariant_network(domain, cin, n, px)) / parameter_count(paper())
        assert 0.8 < ratio < 1.15, (domain, n, ratio)


def test_pools_tile_the_map():
    assert equivariant_pools(64, 4) == (2, 2, 2, 2)
    assert equivariant_pools(64, 16) == (2, 2, 1, 1)
    assert equivariant_pools(48, 6, 3) == (2, 2, 2)
    assert equivariant_pools(48, 4, 3) == (2, 2, 3)
    assert equivariant_pools(64, 2, 3) == (2, 4, 4)   # 2^5 in three poolings
    with pytest.raises(ValueError, match="multiple of the grid"):
        equivariant_pools(50, 4)


def test_same_seed_same_weights_and_global_generator_untouched():
    torch.manual_seed(0)
    before = torch.get_rng_state()
    a, b = (equivariant_network("upright", 2, 4, 64, 0.25, torch.Generator().manual_seed(9)) for _ in range(2))
    assert torch.equal(torch.get_rng_state(), before)
    for (ka, va), (kb, vb) in zip(a.state_dict().items(), b.state_dict().items()):
        assert ka == kb and torch.equal(va, vb)
    c = equivariant_network("upright", 2, 4, 64, 0.25, torch.Generator().manual_seed(10))
    assert not torch.equal(a[0].conv.weights, c[0].conv.weights)


def test_bfloat16_autocast_runs_and_trains_in_float32_weights():
    net = equivariant_network("upright", 2, 4, 64, width=0.25, generator=torch.Generator().manual_seed(0))
    net = net.to(memory_format=torch.channels_last)
    opt = adam(net, 1e-3, 1e-4)
    x = torch.rand(4, 2, 64, 64).contiguous(memory_format=torch.channels_last)
    with torch.no_grad():
        ref = net(x)
    with torch.autocast("cpu", dtype=torch.bfloat16):
        y = net(x)
    assert y.dtype == torch.float32                       # the output layer leaves autocast
    assert float((y.detach() - ref).abs().max()) < 0.05 * max(1.0, float(ref.abs().max()))
    before = [p.detach().clone() for p in net.parameters()]
    y.pow(2).mean().backward()
    opt.step()
    assert all(p.dtype == torch.float32 for p in net.parameters())
    assert all(not torch.equal(p, q) for p, q in zip(net.parameters(), before))   # every parameter is trained


def test_config_records_the_network_only_when_not_the_papers():
    paper, eq = preset("cpu", domain="bottles"), preset("cpu", domain="bottles", network="equivariant")
    assert "network" not in paper.to_dict() and eq.to_dict()["network"] == "equivariant"
    assert TrainConfig.from_dict(eq.to_dict()) == eq and TrainConfig.from_dict(paper.to_dict()) == paper
    assert variant_name(paper, "cpu") == "standard-bottles-cpu"
    assert variant_name(eq, "cpu") == "standard-bottles-equivariant-cpu"


@pytest.mark.parametrize("changes, match", [
    (dict(network="steerable"), "network must be one of paper, equivariant"),
    (dict(network="equivariant", variant="lookahead"), "lookahead variant"),
    (dict(network="equivariant", variant="deictic", grid=(4,)), "deictic variant"),
    (dict(network="equivariant", image_px=50), "multiple of the grid"),
    (dict(domain="bottles", levels="bottles", network="equivariant", image_px=44), "multiple of the grid"),
])
def test_what_the_network_cannot_serve_is_refused_with_one_line(changes, match):
    with pytest.raises(ValueError, match=match) as e:
        preset("tiny", **changes)
    assert "\n" not in str(e.value)


def test_a_level_that_does_not_turn_onto_itself_is_refused():
    lv = preset("tiny").hsa_levels()
    skewed = dataclasses.replace(lv, levels=(lv.levels[0], dataclasses.replace(lv.levels[1], z=(0.12, 0.09, 0.2375)),
                                             lv.levels[2]))

    class Skewed(TrainConfig):   # the checks of TrainConfig on a level list no preset has
        def hsa_levels(self):
            return skewed
    Skewed(network="paper")
    with pytest.raises(ValueError, match="level 2: network=equivariant needs a crop and cells square"):
        Skewed(network="equivariant")


@pytest.mark.slow
@pytest.mark.parametrize("domain", ["upright", "bottles"])
def test_a_tiny_run_trains_and_is_reproducible_from_its_seed(domain):
    cfg = preset("tiny", domain=domain, network="equivariant", width=0.1)
    a, b, c = Trainer(cfg, 5), Trainer(cfg, 5), Trainer(cfg, 6)
    for t in (a, b, c):
        t.run()
    assert type(a.agent.nets[0][0][0]).__name__ == "SteerableConv"
    if domain == "bottles":   # the orientation level keeps the paper's dense network
        assert type(a.agent.nets[-1][0][-1]).__name__ == "OutputLinear"
    for k in a.records:
        if k not in ("episode_time", "round_time"):
            assert np.array_equal(a.records[k], b.records[k]), k
    sa, sb = a.agent.state(), b.agent.state()
    assert sa.keys() == sb.keys() and all(np.array_equal(sa[k], sb[k]) for k in sa)
    assert np.isfinite(a.records["loss"]).all() and (a.records["loss"] > 0).any()
    assert not np.array_equal(a.records["loss"], c.records["loss"])


@pytest.mark.slow
def test_resume_from_a_saved_checkpoint_is_bit_for_bit(tmp_path):
    cfg = preset("tiny", domain="bottles", network="equivariant", width=0.1)

    def through_a_file(state):   # the e2cnn basis buffers' names survive a file, as the runner writes it
        write_npz(tmp_path / "state.npz", state)
        with np.load(tmp_path / "state.npz") as f:
            return {k: f[k] for k in f.files}
    assert_same_run(*resumed(lambda: Trainer(cfg, 3), rounds=2, through=through_a_file))


@pytest.mark.parametrize("domain, args, needle", [
    ("upright", ["--set", "network=steerable"], "network must be one of paper, equivariant"),
    ("upright", ["--variant", "lookahead", "--set", "network=equivariant"], "lookahead variant"),
    ("upright", ["--set", "network=equivariant", "--set", "image_px=50"], "multiple of the grid"),
    ("bottles", ["--set", "network=equivariant", "--set", "image_px=44"], "multiple of the grid"),
])
def test_the_cli_refuses_with_exit_2_one_line_and_writes_nothing(domain, args, needle, capsys, tmp_path):
    from analysis.cli import main
    out = tmp_path / "runs"
    try:
        code = main(["train", domain, "--out", str(out), "--preset", "tiny"] + args)
    except SystemExit as e:
        code = e.code
    stdout, err = capsys.readouterr()
    assert code == 2 and needle in err and err.count("\n") == 1 and stdout == ""
    assert not out.exists()


@pytest.mark.slow
def test_the_cli_dry_run_names_the_equivariant_folder(capsys, tmp_path):
    import json

    from analysis.cli import main
    code = main(["train", "sixdof", "--out", str(tmp_path / "r"), "--preset", "cpu", "--set", "network=equivariant",
                 "--dry-run", "--json"])
    r = json.loads(capsys.readouterr()[0])
    assert code == 0 and r["config"]["network"] == "equivariant" and "-equivariant-cpu" in r["variant"]


@pytest.mark.slow
def test_e2cnn_loads_only_when_the_equivariant_network_is_built():
    import subprocess
    import sys
    code = ("import sys, torch, analysis.cli; from hsa_full.agents.config import preset; "
            "from hsa_full.agents.agent import make_agent; analysis.cli.build_parser(); cfg = preset('tiny'); "
            "make_agent(cfg, cfg.hsa_levels(), 4, torch.device('cpu'), torch.Generator()); "
            "print('e2cnn' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
