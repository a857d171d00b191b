"""The paper's CNNs for upright pegs on disks (PyTorch), with TensorFlow "same" padding.

**Q-map network** (standard HSA, one per level and e.e. status; paper's layer table,
docs/upright.md, Networks): five 7x7 convolutions with (32, 64, 32, 32, n) output channels; the first three are
followed by ReLU, conv-4 and conv-5 are linear (as in the original).  The first ``k`` of conv-1..4
have stride 2 so that a ``P``-pixel image becomes an ``n x n`` map with ``n`` channels: the
``n^3`` action values of the level, rows x, columns y, channels z (the layout of
:mod:`hsa_full.core.levels`).  ``P = 64``: ``n = 4`` (L123, L12 level 1) -> strides 2,2,2,2; ``n = 16``
(L12 level 2) -> 2,2,1,1; ``n = 64`` (L1, DQN) -> all 1.  Grasp networks see 1 channel (the
sense image), place networks 2 (plus the hand-contents image).

**Lookahead critic** (docs/upright.md, Networks): 7x7/s4 32 ReLU, 7x7/s2 64 ReLU, 7x7/s2 32 ReLU,
7x7/s2 32 linear, then a ``P/32``-sized convolution to one value (2x2/s2 for ``P = 64``).

Initialisation is Keras's: Glorot-uniform kernels, zero biases.  TF "same" padding pads
``max((ceil(n/s) - 1) s + k - n, 0)`` pixels, the extra one at the bottom/right (7x7/s2 on 64 pads
2 before and 3 after); PyTorch's symmetric padding would shift every strided map by a pixel.

>>> import torch
>>> q = q_network(in_channels=2, samples=4)
>>> q(torch.zeros(3, 2, 64, 64)).shape, parameter_count(q)
(torch.Size([3, 4, 4, 4]), 260452)
>>> critic(in_channels=1)(torch.zeros(5, 1, 64, 64)).shape
torch.Size([5])
"""
from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from .config import q_map_halvings

CHANNELS = (32, 64, 32, 32)
"""The paper's channel counts of conv-1 .. conv-4."""
KERNEL = 7


class SameConv2d(nn.Conv2d):
    """``Conv2d`` with TensorFlow's ``padding="same"`` (extra pixel after), Glorot-uniform kernel, zero bias."""

    def __init__(self, cin: int, cout: int, kernel: int, stride: int = 1, generator: torch.Generator | None = None):
        super().__init__(cin, cout, kernel, stride, padding=0)
        nn.init.xavier_uniform_(self.weight, generator=generator)
        nn.init.zeros_(self.bias)

    @staticmethod
    def _pads(n: int, k: int, s: int) -> tuple[int, int]:
        total = max((math.ceil(n / s) - 1) * s + k - n, 0)
        return total // 2, total - total // 2

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        k, s = self.kernel_size[0], self.stride[0]
        top, bottom = self._pads(x.shape[-2], k, s)
        left, right = self._pads(x.shape[-1], k, s)
        if top == bottom and left == right:
            return F.conv2d(x, self.weight, self.bias, s, (top, left))
        return F.conv2d(F.pad(x, (left, right, top, bottom)), self.weight, self.bias, s)


class OutputConv2d(SameConv2d):
    """The last layer, always in float32 (outside any autocast): action values keep full precision, so
    bfloat16 training does not turn near-equal values into ties."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        with torch.autocast(device_type=x.device.type, enabled=False):
            return super().forward(x.float())


def _widths(width: float) -> list[int]:
    return [max(1, round(c * width)) for c in CHANNELS]


def q_network(in_channels: int, samples: int, image_px: int = 64, width: float = 1.0,
              generator: torch.Generator | None = None) -> nn.Sequential:
    """The standard-HSA Q-map CNN of one level: ``(B, in_channels, P, P) -> (B, n, n, n)`` (x, y, z)."""
    k = q_map_halvings(image_px, samples)
    strides = [2] * k + [1] * (4 - k)
    layers: list[nn.Module] = []
    c = in_channels
    for i, (o, s) in enumerate(zip(_widths(width), strides)):
        layers.append(SameConv2d(c, o, KERNEL, s, generator))
        if i < 3:
            layers.append(nn.ReLU())
        c = o
    layers.append(OutputConv2d(c, samples, KERNEL, 1, generator))
    layers.append(_ChannelsLast())
    return nn.Sequential(*layers)


class _ChannelsLast(nn.Module):
    """``(B, z, x, y) -> (B, x, y, z)``: channel ``k`` of the map is the z cell, so the flat index is ``(i n + j) n + k``."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x.permute(0, 2, 3, 1)


class _Flatten(nn.Module):
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x.reshape(x.shape[0])


def critic(in_channels: int, image_px: int = 64, width: float = 1.0,
           generator: torch.Generator | None = None) -> nn.Sequential:
    """The lookahead critic: ``(B, in_channels, P, P) -> (B,)``, one value per candidate image."""
    if image_px % 32:
        raise ValueError(f"the lookahead critic needs images of a multiple of 32 pixels, got {image_px}")
    layers: list[nn.Module] = []
    c = in_channels
    for i, (o, s) in enumerate(zip(_widths(width), (4, 2, 2, 2))):
        layers.append(SameConv2d(c, o, KERNEL, s, generator))
        if i < 3:
            layers.append(nn.ReLU())
        c = o
    last = image_px // 32
    layers += [OutputConv2d(c, 1, last, last, generator), _Flatten()]
    return nn.Sequential(*layers)


class OutputLinear(nn.Linear):
    """A dense output layer, always in float32 (see :class:`OutputConv2d`); Glorot-uniform, zero bias."""

    def __init__(self, cin: int, cout: int, generator: torch.Generator | None = None):
        super().__init__(cin, cout)
        nn.init.xavier_uniform_(self.weight, generator=generator)
        nn.init.zeros_(self.bias)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        with torch.autocast(device_type=x.device.type, enabled=False):
            return super().forward(x.reshape(x.shape[0], -1).float())


BOTTLE_LAYERS = ((8, 2), (4, 2), (3, 2))
"""The bottles network's conv tower (kernel, stride), 64 channels each, ReLU (paper's CNN table)."""


def bottles_network(in_channels: int, outputs: int, samples: int = 0, image_px: int = 48, width: float = 1.0,
                    generator: torch.Generator | None = None, head_kernel: int = 2) -> nn.Sequential:
    """The bottles CNN of one level: three strided convolutions, then the level's head.

    A position level whose ``samples`` per axis equal the tower's map size (6 for 48-pixel images)
    ends in a 2x2 convolution to ``samples`` channels, the ``(B, n, n, n)`` map of the paper's table;
    any other level (an orientation level, or the 4-per-axis levels of ``bottles404``) ends in a
    dense layer from the flattened map to ``outputs`` values.

    ``head_kernel`` is the conv head's kernel. The paper's 2 lets output cell ``i`` see input rows (and columns)
    ``8i - 5 .. 8i + 24`` only, so a place network's values at a cell depend on that part of the hand-contents
    image alone; ``2 n - 1`` (11 on the 6 x 6 map) lets every cell see the whole map (docs/bottles.md, "What a
    position network's cell sees of the hand").

    >>> import torch
    >>> net = bottles_network(2, 216, samples=6)
    >>> net(torch.zeros(1, 2, 48, 48)).shape, parameter_count(net), parameter_count(bottles_network(2, 60))
    (torch.Size([1, 6, 6, 6]), 112326, 249084)
    >>> bottles_network(2, 216, samples=6, head_kernel=11)(torch.zeros(1, 2, 48, 48)).shape
    torch.Size([1, 6, 6, 6])
    """
    c, px = in_channels, image_px
    ch = max(1, round(64 * width))
    layers: list[nn.Module] = []
    for k, st in BOTTLE_LAYERS:
        layers += [SameConv2d(c, ch, k, st, generator), nn.ReLU()]
        c, px = ch, math.ceil(px / st)
    if samples and samples == px and samples ** 3 == outputs:
        layers += [OutputConv2d(c, samples, head_kernel, 1, generator), _ChannelsLast()]
    else:
        layers.append(OutputLinear(c * px * px, outputs, generator))
    return nn.Sequential(*layers)


def parameter_count(net: nn.Module) -> int:
    return sum(p.numel() for p in net.parameters())


def macs(net: nn.Module, in_channels: int, image_px: int = 64) -> int:
    """Multiply-accumulates of one forward pass of one sample: of every convolution (``nn.Conv2d``, or any layer with
    ``in_channels`` and ``kernel_size`` that runs one convolution, such as the equivariant networks' expanded kernels)
    and every dense layer at this input size; kernel expansion, activations and pooling not counted."""
    total = 0
    x = torch.zeros(1, in_channels, image_px, image_px)
    with torch.no_grad():
        for m in net:
            y = m(x)
            if isinstance(m, nn.Conv2d) or hasattr(m, "in_channels") and hasattr(m, "kernel_size"):
                total += y.numel() * m.in_channels * m.kernel_size[0] * m.kernel_size[1]
            elif isinstance(m, nn.Linear):
                total += y.numel() * m.in_features
            x = y
    return total


def kernels_and_biases(net: nn.Module) -> tuple[list[torch.Tensor], list[torch.Tensor]]:
    """Kernels (the L2 penalty applies) and biases (exempt), as in Keras ``kernel_regularizer``: every parameter
    named ``...bias`` is a bias, every other one a kernel (conv and dense weights, the equivariant layers' basis
    coefficients), each in module order."""
    named = list(net.named_parameters())
    return ([p for n, p in named if not n.endswith("bias")], [p for n, p in named if n.endswith("bias")])


def adam(net: nn.Module, lr: float, weight_decay: float) -> torch.optim.Adam:
    """Adam with Keras defaults; L2 ``lambda sum(w^2)`` on kernels is exactly Adam weight decay ``2 lambda``."""
    kern, bias = kernels_and_biases(net)
    return torch.optim.Adam([{"params": kern, "weight_decay": 2.0 * weight_decay},
                             {"params": bias, "weight_decay": 0.0}], lr=lr, betas=(0.9, 0.999), eps=1e-7)


def l2_penalty(net: nn.Module, weight_decay: float) -> float:
    """The Keras L2 term ``lambda sum(w^2)`` over kernels, for the recorded loss."""
    with torch.no_grad():
        return float(weight_decay * sum(float(w.pow(2).sum()) for w in kernels_and_biases(net)[0]))


def resolve_device(device: str) -> torch.device:
    """``auto`` -> CUDA when present, else CPU; ``cpu`` / ``cuda`` as given (``cuda`` must exist).

    >>> resolve_device("cpu").type
    'cpu'
    """
    if device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if device not in ("cpu", "cuda"):
        raise ValueError(f"device must be auto, cpu or cuda, got {device!r}")
    if device == "cuda" and not torch.cuda.is_available():
        raise ValueError("device cuda asked for, but torch sees no CUDA device")
    return torch.device(device)
