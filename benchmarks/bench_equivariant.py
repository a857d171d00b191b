"""Benchmark: the C4-equivariant Q-map networks (``--set network=equivariant``) against the paper's, per domain.

Run on demand: ``python benchmarks/bench_equivariant.py [--widths 1.0,0.25] [--repeats 3] [--json FILE]``.

For each position level's place network (2 input channels) at its real image size, the paper's network (width 1,
the paper's protocol) and the equivariant one at each of ``--widths`` side by side: parameters, multiply-adds per image (``hsa_full.agents.nets.macs``: every
convolution, the equivariant ones as the plain convolution of their expanded kernel, and every dense layer; kernel
expansion, activations and pooling not counted), and one Adam step on a minibatch of 64, channels-last as in the
agent, in float32 and under bfloat16 autocast. The networks' steps alternate within one process and each keeps its
fastest of ``repeats`` (after a warm-up step), so the ratios to the paper's step compare like with like on a shared
machine; the load average is printed beside them. ``expand_ms``: forward and backward of the equivariant network's kernel
expansions alone (``R2Conv.expand_parameters``), which it does at every forward pass, a part of its step.
"""
from __future__ import annotations

import argparse
import json
import os
import time

import torch

from hsa_full.agents.equivariant import SteerableConv, equivariant_network
from hsa_full.agents.nets import adam, bottles_network, macs, parameter_count, q_network

SPECS = [("upright L123 level (4^3)", "upright", 4, 64, lambda w: q_network(2, 4, 64, w)),
         ("upright L12 level 2 (16^3)", "upright", 16, 64, lambda w: q_network(2, 16, 64, w)),
         ("bottles position level (6^3)", "bottles", 6, 48, lambda w: bottles_network(2, 216, 6, 48, w)),
         ("6-DoF position level (6^3)", "sixdof", 6, 60, lambda w: bottles_network(2, 216, 6, 60, w))]


def _stepper(net: torch.nn.Module, px: int, precision: str):
    net = net.to(memory_format=torch.channels_last)
    opt = adam(net, 1e-4, 1e-4)
    x = torch.rand(64, 2, px, px, generator=torch.Generator().manual_seed(0)).contiguous(
        memory_format=torch.channels_last)

    def step() -> float:
        t0 = time.perf_counter()
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=precision == "bfloat16"):
            y = net(x)
        loss = y.reshape(64, -1)[:, 0].float().pow(2).mean()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        return time.perf_counter() - t0
    return step


def _expansion(net: torch.nn.Module):
    convs = [m for m in net.modules() if isinstance(m, SteerableConv)]
    probes = [torch.rand(m.out_channels, m.in_channels, *m.kernel_size) for m in convs]

    def expand() -> float:
        t0 = time.perf_counter()
        total = sum((m.conv.expand_parameters()[0] * p).sum() for m, p in zip(convs, probes))
        total.backward()
        return time.perf_counter() - t0
    return expand


def compare(widths: list[float], repeats: int) -> list[dict]:
    """Per level, the paper's network (width 1, the paper's protocol) against the equivariant one at each width."""
    rows = []
    for name, domain, n, px, paper in SPECS:
        nets = {"paper": paper(1.0)}
        nets.update({w: equivariant_network(domain, 2, n, px, w, torch.Generator().manual_seed(0)) for w in widths})
        best = {}
        for precision in ("float32", "bfloat16"):
            steps = {k: _stepper(v, px, precision) for k, v in nets.items()}
            t = {k: float("inf") for k in steps}
            for r in range(repeats + 1):          # round 0 warms up (oneDNN primitives, allocations)
                for k, s in steps.items():
                    dt = s()
                    if r:
                        t[k] = min(t[k], dt)
            best[precision] = t
        load = os.getloadavg()[0]
        for k, net in nets.items():
            row = {"network": name, "kind": "paper" if k == "paper" else "equivariant",
                   "width": 1.0 if k == "paper" else k, "image_px": px, "parameters": parameter_count(net),
                   "mmac_per_image": macs(net, 2, px) / 1e6, "load": load}
            for precision, t in best.items():
                row[f"train_step_64_{precision}_ms"] = 1e3 * t[k]
                row[f"vs_paper_{precision}"] = t[k] / t["paper"]
            if k != "paper":
                expand = _expansion(net)
                row["expand_ms"] = 1e3 * min(expand() for _ in range(repeats + 1))
            rows.append(row)
            print(f"{name:30s} {row['kind']:11s} w {row['width']:5.3f}  {row['parameters']:9,d} params  "
                  f"{row['mmac_per_image']:7.1f} MMAC  step f32 {row['train_step_64_float32_ms']:7.0f} ms "
                  f"(x{row['vs_paper_float32']:.2f})  bf16 {row['train_step_64_bfloat16_ms']:7.0f} ms "
                  f"(x{row['vs_paper_bfloat16']:.2f})" + (f"  expand {row['expand_ms']:5.1f} ms" if k != "paper" else "")
                  + f"  load {load:.1f}", flush=True)
    return rows


def main(argv=None) -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--widths", default="1.0,0.25,0.125",
                   help="widths of the equivariant network, comma-separated (1 = near the paper's parameter count)")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--threads", type=int, default=1)
    p.add_argument("--json", default=None, help="also write the numbers to this JSON file")
    a = p.parse_args(argv)
    torch.set_num_threads(a.threads)
    print(f"torch {torch.__version__}, {torch.get_num_threads()} thread(s), load {os.getloadavg()[0]:.1f}, "
          f"minibatch 64, place networks (2 channels); paper / equivariant", flush=True)
    rows = compare([float(w) for w in a.widths.split(",")], a.repeats)
    if a.json:
        tmp = a.json + ".tmp"
        with open(tmp, "w") as f:
            json.dump({"threads": a.threads, "rows": rows}, f, indent=2)
        os.replace(tmp, a.json)


if __name__ == "__main__":
    main()
