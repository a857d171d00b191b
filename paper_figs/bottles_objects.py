"""Figure "Bottles on Coasters, object set": our procedural bottles and their size distributions.

Left: twelve bottles of ``bottle_set(N, seed)`` side by side at one scale (an x-z slice of each
surface cloud, |y| < 1.5 mm, over the solid profile r(z)), coloured by family.  Right: histograms of
height, diameter and diameter/height of all N bottles by family, with the authors' height range
(3DNet meshes scaled to 10-20 cm) and our body-diameter clip (2.4-7.5 cm) marked.

Run: ``python -m paper_figs.bottles_objects [--out DIR] [--n N] [--seed S]`` (defaults: paper_figs/out/,
1000, 0).  Writes ``bottles_objects.png`` and prints the numbers it plots.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from analysis.results import write_figure
from hsa_full.objects.sets import BODY_RADIUS, FAMILIES, HEIGHT, NPROF, ObjectSet, bottle_set

from ._objects import objects_main

COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red")
SHOWN = 12
"""Bottles drawn on the left (the first ones of the set, so the families alternate)."""


def _lineup(ax, s: ObjectSet, ks, slots: int) -> None:
    """Bottles ``ks`` standing on z = 0, 9 cm apart, in cm, in an axes of ``slots`` places."""
    gap = 9.0
    for j, k in enumerate(ks):
        x0, H = j * gap, s.dims[k, 2]
        z = np.linspace(0.0, H, NPROF) * 100
        r = s.prof_r[k] * 100
        col = COLORS[s.family[k] % len(COLORS)]
        ax.fill_betweenx(z, x0 - r, x0 + r, color=col, alpha=0.18, lw=0)
        p = s.points[s.start[k]:s.start[k + 1]]
        cut = np.abs(p[:, 1]) < 0.0015
        ax.scatter(x0 + p[cut, 0] * 100, (p[cut, 2] + H / 2) * 100, s=1.5, color=col, lw=0)
        ax.text(x0, -1.2, f"{FAMILIES[s.family[k]]}\n{H * 100:.1f} cm", ha="center", va="top", fontsize=7)
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlim(-gap / 2, (slots - 0.5) * gap)
    ax.set_ylim(-4.5, 21.0)
    ax.set_xticks([])
    ax.set_ylabel("z (cm)")


def _hist(ax, values: np.ndarray, family: np.ndarray, bins, xlabel: str) -> None:
    fams = sorted(set(family.tolist()))
    ax.hist([values[family == f] for f in fams], bins=bins, stacked=True,
            color=[COLORS[f % len(COLORS)] for f in fams], label=[FAMILIES[f] for f in fams])
    ax.set_xlabel(xlabel, fontsize=8)
    ax.set_ylabel("bottles", fontsize=8)
    ax.tick_params(labelsize=7)


def make(out: Path, n: int = 1000, seed: int = 0) -> dict:
    """Draw the figure of ``bottle_set(n, seed)`` into ``out/bottles_objects.png``; returns its numbers."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    s = bottle_set(n, seed=seed)
    H, D = s.dims[:, 2] * 100, 2 * s.dims[:, 0] * 100
    fig = Figure(figsize=(12.0, 6.4))
    outer = fig.add_gridspec(1, 2, width_ratios=(2.3, 1.0), wspace=0.12)
    left = outer[0, 0].subgridspec(2, 1, hspace=0.12)
    right = outer[0, 1].subgridspec(3, 1, hspace=0.65)
    shown = list(range(min(SHOWN, len(s))))
    half = (len(shown) + 1) // 2
    for row, ks in enumerate((shown[:half], shown[half:])):
        if ks:
            ax = fig.add_subplot(left[row, 0])
            _lineup(ax, s, ks, half)
    fig.axes[-1].set_xlabel("side by side, 9 cm apart, x to the same scale as z", fontsize=8)
    fig.axes[0].set_title(f"bottle_set({n}, seed={seed}): bottles 0-{len(shown) - 1}, x-z slice |y| < 1.5 mm "
                          "over the solid profile r(z)", fontsize=9)

    a1 = fig.add_subplot(right[0, 0])
    _hist(a1, H, s.family, np.linspace(9, 21, 25), "height H (cm)")
    for v in HEIGHT:
        a1.axvline(v * 100, color="k", ls="--", lw=0.9)
    a1.set_title("dashed: authors' range (3DNet scaled to 10-20 cm)", fontsize=7)
    a1.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, 1.45), ncol=2, frameon=False)
    a2 = fig.add_subplot(right[1, 0])
    lo, hi = 2 * BODY_RADIUS[0] * 100, 2 * BODY_RADIUS[1] * 100
    _hist(a2, D, s.family, np.linspace(lo, hi, 18), "body diameter 2 Rb (cm)")
    for v in (lo, hi):
        a2.axvline(v, color="k", ls="--", lw=0.9)
    a2.set_title("dashed: our clip 2.4-7.5 cm (a lying bottle fits the 8.5 cm jaw)", fontsize=7)
    a2.set_xlim(1.0, 9.0)
    a3 = fig.add_subplot(right[2, 0])
    _hist(a3, D / H, s.family, np.linspace(0.15, 0.5, 25), "diameter / height")

    info = {"n": n, "seed": seed, "height_cm": [float(H.min()), float(np.median(H)), float(H.max())],
            "diameter_cm": [float(D.min()), float(np.median(D)), float(D.max())],
            "clipped_at_7.5cm": int(np.sum(D >= hi - 1e-9)), "clipped_at_2.4cm": int(np.sum(D <= lo + 1e-9)),
            "points_median": float(np.median(np.diff(s.start)))}
    info["path"] = str(write_figure(fig, Path(out) / "bottles_objects.png"))
    return info


def main(argv: list[str] | None = None) -> int:
    return objects_main(make, "python -m paper_figs.bottles_objects", __doc__, 1000, "bottles in the set", 0, "seed of the set", argv)


if __name__ == "__main__":
    sys.exit(main())
