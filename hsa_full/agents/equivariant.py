"""C4-equivariant Q-map networks of the position levels (``--set network=equivariant``), on e2cnn's steerable
convolutions (Weiler & Cesa, "General E(2)-Equivariant Steerable CNNs", NeurIPS 2019), as in Wang, Walters, Zhu
and Platt, "Equivariant Q Learning in Spatial Action Spaces" (CoRL 2021).

A position level's Q-map ``Q(x, y, z)`` scores a grid centred on the sensor pose; turning the scene by 90 degrees
about the focus turns the sense image and the optimal cell alike, with z in place. This network has that symmetry
built in: for every input ``x``, ``net(rot90(x)) == rot90(net(x))`` over the map's (x, y) axes, to float rounding.

* **Fields.** The input channels (sense image, hand contents) are trivial fields; hidden layers carry regular fields
  of C4 (4 channels each, which a turn permutes cyclically); the output is ``z`` trivial fields, one Q-map channel
  per z cell, as the paper's network's.
* **Layers.** The paper's layers of the domain (:mod:`hsa_full.agents.nets`) with every kernel made odd (7 stays
  7; the bottles tower's 8, 4, 3 and head 2 become 9, 5, 3 and 3) and every convolution stride 1 with symmetric
  "same" zero padding; the paper's strides become max-pooling windows that tile the map
  (:func:`hsa_full.agents.config.equivariant_pools`). A stride-2 convolution on an even size samples the grid
  off-centre, so a turn would move its samples by a pixel; a pooling window that tiles the map turns onto another
  window, and ReLU and max pooling act on each channel alone, so they commute with the permutation of a regular
  field. The last layer, as in the paper's networks, runs in float32 outside any autocast.
* **Size.** Each layer has ``round(FIELDS_PER_CHANNEL[domain] * width * c)`` regular fields where the paper's has ``c``
  channels: about the paper's parameter count (e2cnn's band-limited basis has 72 of the 196 free values of a
  7 x 7 C4-equivariant kernel between two regular fields), at 2.5 (bottles, 6-DoF) to 3.3 (upright) times its
  channels and, at stride 1, twice its resolution in every hidden layer: 18-42 times its multiply-adds at width 1.
* **Cost.** Each convolution expands its kernel from the learnt basis coefficients at every forward pass (float32,
  outside autocast), then is a plain ``conv2d`` of the expanded kernel. Multiply-adds and timings against the
  paper's networks: docs/agents.md ("Equivariant Q-map networks"), ``benchmarks/bench_equivariant.py``.

e2cnn is imported by this module only, which the agent imports only when ``network=equivariant`` is asked for.

>>> import torch
>>> net = equivariant_network("upright", 2, samples=4, image_px=64, width=0.25, generator=torch.Generator().manual_seed(0))
>>> x = torch.randn(1, 2, 64, 64)
>>> y = net(x)
>>> y.shape, bool(torch.allclose(net(torch.rot90(x, 1, (2, 3))), torch.rot90(y, 1, (1, 2)), atol=1e-5))
(torch.Size([1, 4, 4, 4]), True)
"""
from __future__ import annotations

import copy
import math
import warnings

import torch
import torch.nn.functional as F
from e2cnn import gspaces
from e2cnn import nn as enn
from torch import nn

from .config import EQUIVARIANT_POOL_SLOTS, equivariant_pools
from .nets import BOTTLE_LAYERS, CHANNELS, KERNEL, _ChannelsLast

GROUP_ORDER = 4
"""C4: the four turns by 90 degrees."""
FIELDS_PER_CHANNEL = {"upright": 0.8, "bottles": 0.63, "sixdof": 0.63}
"""Regular fields of C4 per channel of the paper's layer, per domain: near the paper's parameter counts (module doc;
the bottles tower's odd kernels 9 and 5 have larger bases than its 8 and 4)."""


class SteerableConv(nn.Module):
    """A stride-1 "same" convolution whose kernel is a learnt combination of e2cnn's C4-steerable basis.

    Parameters: ``conv.weights`` (basis coefficients; the L2 penalty applies) and ``conv.bias`` (one per field that
    holds a trivial component; exempt). The expanded kernel is never stored, so a state dict holds the
    coefficients, the biases and e2cnn's fixed sampled basis.
    """

    def __init__(self, in_type, out_type, kernel: int, generator: torch.Generator | None, output: bool = False):
        super().__init__()
        if kernel % 2 == 0:
            raise ValueError(f"an equivariant 'same' convolution needs an odd kernel, got {kernel}")
        counting = torch.empty(0).device.type == "meta"   # agent.network_parameters: parameter counts only
        with torch.device("cpu"), warnings.catch_warnings():   # e2cnn samples its basis with numpy (no meta)
            warnings.filterwarnings("ignore", "indexing with dtype torch.uint8", UserWarning)  # e2cnn 0.2.3's own
            self.conv = enn.R2Conv(in_type, out_type, kernel, padding=kernel // 2, initialize=False)
        self.conv.train(True)                # drops e2cnn's cached (stale) expanded kernel and bias buffers
        # e2cnn shares one basis module among all layers of the same shape in the process, so one network's
        # .to(memory_format=...) would change another's basis layout and with it the rounding of its kernel:
        # each layer gets its own copy, in the standard layout
        self.conv._basisexpansion = copy.deepcopy(self.conv._basisexpansion)
        for m in self.conv._basisexpansion.modules():
            for name, b in list(m.named_buffers(recurse=False)):
                m.register_buffer(name, b.clone(memory_format=torch.contiguous_format))
        self.in_channels, self.out_channels, self.kernel_size = in_type.size, out_type.size, (kernel, kernel)
        self.output = output
        if not counting:
            self._initialise(generator)

    def _initialise(self, generator: torch.Generator | None) -> None:
        """Basis coefficients drawn from ``generator`` (the run's seed; torch's global generator untouched) by e2cnn's
        generalised He rule, then scaled so that the expanded kernel has the variance of Glorot's rule
        ``2 / (fan_in + fan_out)``, as the paper's Keras layers; zero biases."""
        seed = int(torch.randint(2**62, (1,), generator=generator))
        with torch.random.fork_rng(devices=[]):
            torch.manual_seed(seed)
            enn.init.generalized_he_init(self.conv.weights.data, self.conv.basisexpansion)
        with torch.no_grad():
            w, _ = self.conv.expand_parameters()
            k2 = w.shape[2] * w.shape[3]
            target = (2.0 / (k2 * (w.shape[0] + w.shape[1]))) ** 0.5
            # math.fsum: an exact sum, so the scale does not depend on where the fresh kernel lies in memory (a
            # vectorised reduction's rounding does, and two runs of one seed would differ)
            rms = math.sqrt(math.fsum(v * v for v in w.double().flatten().tolist()) / w.numel())
            self.conv.weights.mul_(target / rms)
        if self.conv.bias is not None:
            nn.init.zeros_(self.conv.bias)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        with torch.autocast(device_type=x.device.type, enabled=False):
            w, b = self.conv.expand_parameters()   # float32 kernel expansion, every call (train and inference)
        if self.output:
            with torch.autocast(device_type=x.device.type, enabled=False):
                return F.conv2d(x.float(), w, b, padding=self.conv.padding)
        return F.conv2d(x, w, b, padding=self.conv.padding)


def _odd(k: int) -> int:
    return k + 1 - k % 2


def equivariant_network(domain: str, in_channels: int, samples: int, image_px: int, width: float = 1.0,
                        generator: torch.Generator | None = None, head_kernel: int = 2) -> nn.Sequential:
    """A position level's C4-equivariant Q-map CNN: ``(B, in_channels, P, P) -> (B, n, n, n)`` (x, y, z), the shape
    of the paper's network of that level (:func:`hsa_full.agents.nets.q_network`, ``bottles_network``).

    ``domain`` picks the layer table: ``upright`` the paper's five 7 x 7 convolutions (ReLU after the first three),
    ``bottles`` and ``sixdof`` the bottles tower (kernels 9, 5, 3, ReLU) and a head of ``head_kernel`` made odd.

    >>> net = equivariant_network("bottles", 2, samples=6, image_px=48, width=0.25)
    >>> net(torch.zeros(3, 2, 48, 48)).shape
    torch.Size([3, 6, 6, 6])
    """
    pools = equivariant_pools(image_px, samples, EQUIVARIANT_POOL_SLOTS[domain])
    if domain == "upright":
        hidden = [(c, KERNEL, i < 3) for i, c in enumerate(CHANNELS)]
        head = KERNEL
    else:
        hidden = [(64, _odd(k), True) for k, _ in BOTTLE_LAYERS]
        head = _odd(head_kernel)
    space = gspaces.Rot2dOnR2(GROUP_ORDER)
    field = enn.FieldType(space, in_channels * [space.trivial_repr])
    layers: list[nn.Module] = []
    for (c, k, relu), pool in zip(hidden, pools):
        out = enn.FieldType(space, max(1, round(FIELDS_PER_CHANNEL[domain] * width * c)) * [space.regular_repr])
        layers.append(SteerableConv(field, out, k, generator))
        if relu:
            layers.append(nn.ReLU())
        if pool > 1:
            layers.append(nn.MaxPool2d(pool))
        field = out
    layers.append(SteerableConv(field, enn.FieldType(space, samples * [space.trivial_repr]), head, generator,
                                output=True))
    layers.append(_ChannelsLast())
    return nn.Sequential(*layers)
