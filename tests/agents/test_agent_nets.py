"""The paper's CNNs: layer table, TF "same" padding, output layout, Keras L2 as Adam weight decay."""
import numpy as np
import pytest
import torch
import torch.nn.functional as F

from hsa_full.agents.config import q_map_halvings
from hsa_full.agents.nets import SameConv2d, adam, critic, l2_penalty, macs, parameter_count, q_network


@pytest.mark.parametrize("n,in_ch,shape,strides", [
    (4, 1, (4, 4, 4), [2, 2, 2, 2, 1]),      # L123 every level, L12 level 1
    (16, 2, (16, 16, 16), [2, 2, 1, 1, 1]),  # L12 level 2
    (64, 2, (64, 64, 64), [1, 1, 1, 1, 1]),  # L1 (DQN): 4^9 outputs
])
def test_q_network_matches_the_layer_table(n, in_ch, shape, strides):
    q = q_network(in_ch, n)
    convs = [m for m in q if isinstance(m, torch.nn.Conv2d)]
    assert [c.stride[0] for c in convs] == strides
    assert [c.out_channels for c in convs] == [32, 64, 32, 32, n]
    assert all(c.kernel_size == (7, 7) for c in convs)
    relus = [i for i, m in enumerate(q) if isinstance(m, torch.nn.ReLU)]
    assert len(relus) == 3  # conv-4 and conv-5 are linear, as in the original
    assert q(torch.zeros(2, in_ch, 64, 64)).shape == (2, *shape)


def test_parameter_and_mac_counts_match_the_originals():
    # docs/upright.md, Networks: about 259k parameters per L123 level, about 353k for L1; 34.6 M / 36.2 M MACs
    assert abs(parameter_count(q_network(1, 4)) - 259_000) < 1_000
    assert abs(parameter_count(q_network(2, 64)) - 353_000) < 2_000
    assert abs(macs(q_network(1, 4), 1) / 1e6 - 34.6) < 0.5
    assert abs(macs(q_network(2, 4), 2) / 1e6 - 36.2) < 0.5
    assert abs(macs(q_network(2, 64), 2) / 1e9 - 1.445) < 0.02


@pytest.mark.parametrize("n,k,s", [(64, 7, 2), (32, 7, 2), (12, 3, 2), (7, 7, 2), (64, 7, 1), (8, 2, 2)])
def test_same_padding_is_tensorflows(n, k, s):
    conv = SameConv2d(1, 1, k, s, torch.Generator().manual_seed(0))
    x = torch.randn(1, 1, n, n)
    out_n = -(-n // s)
    total = max((out_n - 1) * s + k - n, 0)
    before, after = total // 2, total - total // 2  # TF puts the extra pixel after
    want = F.conv2d(F.pad(x, (before, after, before, after)), conv.weight, conv.bias, s)
    got = conv(x)
    assert got.shape[-1] == out_n
    torch.testing.assert_close(got, want)


def test_seven_by_seven_stride_two_on_64_pads_two_then_three():
    assert SameConv2d._pads(64, 7, 2) == (2, 3) and SameConv2d._pads(12, 3, 2) == (0, 1)


def test_output_layout_rows_x_columns_y_channels_z():
    q = q_network(1, 4)
    with torch.no_grad():
        raw = q[:-1](torch.randn(1, 1, 64, 64))  # (1, z, x, y) before the permute
        out = q[-1](raw)
    flat = out.reshape(-1)
    for i, j, k in [(0, 0, 1), (1, 2, 3), (3, 0, 2)]:
        assert flat[(i * 4 + j) * 4 + k] == raw[0, k, i, j]


def test_glorot_init_and_zero_biases():
    conv = q_network(1, 4, generator=torch.Generator().manual_seed(1))[0]
    fan_in, fan_out = 1 * 49, 32 * 49
    limit = np.sqrt(6 / (fan_in + fan_out))
    assert float(conv.weight.detach().abs().max()) <= limit and float(conv.weight.detach().abs().max()) > 0.9 * limit
    assert float(conv.bias.detach().abs().max()) == 0.0


def test_keras_l2_is_adam_weight_decay_two_lambda_on_kernels_only():
    lam = 1e-2
    g = torch.Generator().manual_seed(3)
    a, b = q_network(1, 4, width=0.25, generator=g), None
    b = q_network(1, 4, width=0.25)
    b.load_state_dict(a.state_dict())
    for m in (a, b):  # non-zero biases so that exempting them is visible
        for c in m:
            if isinstance(c, torch.nn.Conv2d):
                torch.nn.init.constant_(c.bias, 0.3)
    x, y = torch.randn(4, 1, 64, 64), torch.randn(4)
    opt_a = adam(a, 1e-3, lam)
    loss = F.mse_loss(a(x).reshape(4, -1)[:, 5], y)
    opt_a.zero_grad(); loss.backward(); opt_a.step()
    opt_b = torch.optim.Adam(b.parameters(), 1e-3, eps=1e-7)
    kernels = [c.weight for c in b if isinstance(c, torch.nn.Conv2d)]
    loss = F.mse_loss(b(x).reshape(4, -1)[:, 5], y) + lam * sum((w ** 2).sum() for w in kernels)
    opt_b.zero_grad(); loss.backward(); opt_b.step()
    for pa, pb in zip(a.parameters(), b.parameters()):
        torch.testing.assert_close(pa, pb)
    assert l2_penalty(b, lam) == pytest.approx(lam * float(sum((w.detach() ** 2).sum() for w in kernels)))


def test_lookahead_critic_is_scalar_and_halves_to_one_pixel():
    c = critic(2)
    convs = [m for m in c if isinstance(m, torch.nn.Conv2d)]
    assert [m.stride[0] for m in convs] == [4, 2, 2, 2, 2] and convs[-1].kernel_size == (2, 2)
    assert c(torch.zeros(3, 2, 64, 64)).shape == (3,)


@pytest.mark.parametrize("px,n", [(64, 6), (64, 128), (64, 3), (48, 4)])
def test_grids_the_cnn_cannot_output_are_refused(px, n):
    with pytest.raises(ValueError, match="do not match"):
        q_map_halvings(px, n)


def test_output_layer_stays_float32_under_bfloat16_autocast():
    q, c = q_network(2, 4), critic(1)
    with torch.autocast("cpu", dtype=torch.bfloat16):
        y, v = q(torch.rand(3, 2, 64, 64)), c(torch.rand(3, 1, 64, 64))
        hidden = q[:-2](torch.rand(3, 2, 64, 64))
    assert y.dtype == torch.float32 and v.dtype == torch.float32 and hidden.dtype == torch.bfloat16
    with torch.no_grad():
        full = q(torch.rand(3, 2, 64, 64) * 0)  # the float32 path is unchanged
    assert full.dtype == torch.float32
