"""Figure "6-DoF pick-place, objects and sensing": the object sets and one sensed scene per task.

Top row: samples of each set side by side at one scale, each an x-z slice (|y| < 1.5 mm) of its
surface cloud in the object frame standing on z = 0: blocks (sides 2-7 cm; the full side view),
mugs of the "straight" and the held-out "barrel" family (the slice shows the wall, the bottom and the
handle), bottles ("round", held-out "flask") and coasters.  Middle row: one scene per task
(``SixdofConfig(task)``, seed ``S``) as the voxelised cloud its two cameras see, coloured by object
(the table grey), with the cameras' directions; bottom row: the two depth images of each scene.

Run: ``python -m paper_figs.sixdof_objects [--out DIR] [--n N] [--seed S]`` (defaults: paper_figs/out/,
24 objects per set, seed 3).  Writes ``sixdof_objects.png`` and prints the numbers it plots.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from analysis.results import write_figure
from hsa_full.objects.sets import FAMILIES
from hsa_full.sixdof.camera import CAMERAS, TABLE, depth_image, sense_scene
from hsa_full.sixdof.config import TASKS, SixdofConfig
from hsa_full.sixdof.objects import MUG_FAMILIES, SixdofSet, block_set, bottle_set, coaster_set, mug_set, object_cloud
from hsa_full.sixdof.scene import new_scenes, task_objects

from ._objects import objects_main

COLORS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink", "tab:olive",
          "tab:cyan", "0.3")


def _lineup(ax, s: SixdofSet, ks, labels, gap: float, slice_y: bool) -> None:
    """Objects ``ks`` standing on z = 0, ``gap`` cm apart, in cm."""
    for j, (k, lab) in enumerate(zip(ks, labels)):
        p, _ = object_cloud(s, k)
        cut = np.abs(p[:, 1]) < 0.0015 if slice_y else np.ones(len(p), bool)
        z0 = s.bbox[k, 2, 0]
        ax.scatter(j * gap + p[cut, 0] * 100, (p[cut, 2] - z0) * 100, s=0.8, lw=0,
                   color=COLORS[j % len(COLORS)] if not slice_y else COLORS[int(s.family[k]) % 2])
        ax.text(j * gap, -0.6, lab, ha="center", va="top", fontsize=6)
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xticks([])
    ax.set_aspect("equal")
    ax.set_xlim(-gap / 2 - 1, (len(ks) - 0.5) * gap + 2)
    ax.set_ylim(-4.0, 21.0)
    ax.tick_params(labelsize=6)


def make(out: Path, n: int = 24, seed: int = 3) -> dict:
    """Draw the figure into ``out/sixdof_objects.png``; returns its numbers."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    if n < 8:
        raise ValueError(f"n: give at least 8 objects per set, got {n}")
    blocks, mugs = block_set(n, 0), mug_set(n, 0)
    bottles, coasters = bottle_set(n, 0), coaster_set(n, 0)
    fig = Figure(figsize=(15.0, 12.5))
    grid = fig.add_gridspec(3, 1, height_ratios=(1.0, 1.5, 1.0), hspace=0.18)
    top = grid[0].subgridspec(1, 4, width_ratios=(1.25, 2.0, 1.35, 0.75), wspace=0.08)
    info: dict = {"n": n, "seed": seed}

    ax = fig.add_subplot(top[0, 0])
    ks = list(range(5))
    _lineup(ax, blocks, ks, [f"{blocks.dims[k, 0] * 100:.1f}x{blocks.dims[k, 1] * 100:.1f}\nx{blocks.dims[k, 2] * 100:.1f}"
                             for k in ks], 8.5, False)
    ax.set_title("blocks (sides 2-7 cm)\nside views, sizes in cm", fontsize=8)
    ax.set_ylabel("z (cm)", fontsize=7)
    ax = fig.add_subplot(top[0, 1])
    ks = list(range(8))
    _lineup(ax, mugs, ks, [f"{MUG_FAMILIES[mugs.family[k]]}\n{mugs.dims[k, 2] * 100:.1f} cm" for k in ks], 12.0, True)
    ax.set_title("mugs: straight (blue), held-out barrel (orange)\nx-z slices |y| < 1.5 mm: wall, bottom, handle",
                 fontsize=8)
    ax = fig.add_subplot(top[0, 2])
    ks = list(range(6))
    _lineup(ax, bottles, ks, [f"{FAMILIES[bottles.family[k]]}\n{bottles.dims[k, 2] * 100:.1f} cm" for k in ks], 8.0, True)
    ax.set_title("bottles: round, held-out flask\n(x-z slices)", fontsize=8)
    ax = fig.add_subplot(top[0, 3])
    ks = list(range(3))
    _lineup(ax, coasters, ks, [f"r {coasters.dims[k, 0] * 100:.1f}\nh {coasters.dims[k, 2] * 100:.1f}" for k in ks], 10.0,
            True)
    ax.set_title("coasters\n(r, h in cm)", fontsize=8)
    for name, s in (("blocks", blocks), ("mugs", mugs), ("bottles", bottles), ("coasters", coasters)):
        info[f"{name}_points_median"] = float(np.median(np.diff(s.start)))
    info["mug_height_cm"] = [float(mugs.dims[:, 2].min() * 100), float(mugs.dims[:, 2].max() * 100)]
    info["mug_wall_mm"] = [float(mugs.shape[:, 0].min() * 1000), float(mugs.shape[:, 0].max() * 1000)]

    mid = grid[1].subgridspec(1, 3, wspace=0.02)
    low = grid[2].subgridspec(1, 6, wspace=0.06)
    for c, task in enumerate(TASKS):
        cfg = SixdofConfig(task=task, set_size=n)
        objs = task_objects(cfg).objects
        s = new_scenes(np.random.default_rng(seed), 1, cfg)
        cloud = sense_scene(objs, s, 0)
        ax = fig.add_subplot(mid[0, c], projection="3d")
        tab = cloud.slot == TABLE
        sel = tab & (np.abs(cloud.points[:, 0]) < 0.2) & (np.abs(cloud.points[:, 1]) < 0.2)
        idx = np.flatnonzero(sel)[::6]
        ax.scatter(*cloud.points[idx].T, s=0.3, color="0.75", lw=0)
        for slot in np.unique(cloud.slot[~tab]):
            q = cloud.points[cloud.slot == slot]
            ax.scatter(*q.T, s=0.8, color=COLORS[slot % len(COLORS)], lw=0)
        for cam in CAMERAS:                                 # the viewing directions, drawn at the box's edge
            e = np.array(cam.eye)
            d = -e / np.linalg.norm(e) * 0.07
            ax.quiver(*(e * 0.4 - d), *d, color="k", lw=1.0, arrow_length_ratio=0.3)
        ax.set_xlim(-0.2, 0.2)
        ax.set_ylim(-0.2, 0.2)
        ax.set_zlim(0.0, 0.2)
        ax.set_box_aspect((1, 1, 0.5))
        ax.view_init(elev=35, azim=-60)
        ax.tick_params(labelsize=5)
        n_obj = int(s["present"][0].sum())
        ax.set_title(f"{task}: {n_obj} objects; two-view cloud of {len(cloud.points):,} points\n"
                     f"({int((~tab).sum()):,} on objects; table thinned 1:6); arrows: camera directions", fontsize=8)
        info[f"{task}_cloud_points"] = int(len(cloud.points))
        info[f"{task}_object_points"] = int((~tab).sum())
        for v, cam in enumerate(CAMERAS):
            dimg, _, _ = depth_image(objs, s, 0, cam)
            a = fig.add_subplot(low[0, 2 * c + v])
            a.imshow(np.where(np.isfinite(dimg), dimg, np.nan), cmap="viridis", vmin=0.5, vmax=0.95)
            a.set_xticks([])
            a.set_yticks([])
            a.set_title(f"{task}, camera {v} depth (0.5-0.95 m)", fontsize=7)
    info["path"] = str(write_figure(fig, Path(out) / "sixdof_objects.png"))
    return info


def main(argv: list[str] | None = None) -> int:
    return objects_main(make, "python -m paper_figs.sixdof_objects", __doc__, 24, "objects per set", 3, "seed of the scenes", argv)


if __name__ == "__main__":
    sys.exit(main())
