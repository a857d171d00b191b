"""Pictures of scenes and of what each HSA level sees (matplotlib figures, headless; no file writing here).

:func:`levels_figure` is the paper's level figure: one overt stage of grasping and one of placing,
driven by the scripted expert; each level's sense image with the sampling region ``d`` (blue) and
the selected cell (red cross; its height in the title).  Images are drawn with world x to the right
and world y up, values on a fixed 0..1 scale.

>>> fig, info = levels_figure("L123", seed=0)
>>> len(fig.axes) > 8, info["rewards"]
(True, [1.0, 1.0])
"""
from __future__ import annotations

import numpy as np

from . import shapes
from ..core.levels import HSALevels, level_preset
from .config import WorldConfig
from .expert import expert_actions
from .scene import DISK, KIND, LINK, PEG, PRESENT, PRM, ROLE, X, Y, Z
from .world import Batch

_PEG_COLOURS = ("#e6550d", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#bcbd22")


def _figure(w_in: float, h_in: float):
    from matplotlib.figure import Figure
    return Figure(figsize=(w_in, h_in), dpi=100, layout="constrained")


def draw_scene(ax, objs: np.ndarray, workspace: float = 0.36, title: str = "") -> None:
    """Top view of an object table: disks blue, pegs warm colours, heights in cm; placed pegs ringed green."""
    from matplotlib.patches import Circle, Rectangle
    h = workspace / 2
    ax.add_patch(Rectangle((-h, -h), workspace, workspace, facecolor="#f2f2f2", edgecolor="#999999", lw=0.8))
    for o in np.argsort(objs[:, ROLE] != DISK, kind="stable"):   # disks first, pegs on top
        if objs[o, PRESENT] <= 0:
            continue
        kind, prm = int(objs[o, KIND]), objs[o, PRM:PRM + shapes.N_PARAMS]
        r, top = shapes.radius(kind, prm), objs[o, Z] + shapes.height(kind, prm)
        if objs[o, ROLE] == PEG:
            colour = _PEG_COLOURS[o % len(_PEG_COLOURS)]
            ring = "#2ca02c" if objs[o, LINK] >= 0 else "black"
            ax.add_patch(Circle((objs[o, X], objs[o, Y]), r, facecolor=colour, edgecolor=ring, lw=1.5, zorder=3))
        else:
            ax.add_patch(Circle((objs[o, X], objs[o, Y]), r, facecolor="#9ecae1", edgecolor="#3182bd", lw=1, zorder=2))
        ax.annotate(f"{top * 100:.1f}", (objs[o, X] + 0.7 * r, objs[o, Y] + 0.7 * r), ha="left", va="bottom",
                    fontsize=7, zorder=4, bbox={"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.8})
    ax.set_xlim(-h - 0.01, h + 0.01)
    ax.set_ylim(-h - 0.01, h + 0.01)
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=8)
    ax.tick_params(labelsize=6)


def draw_image(ax, image: np.ndarray, centre, size, d=None, chosen=None, title: str = ""):
    """A top-down sense image in world coordinates; ``d`` draws the sampling region, ``chosen`` a red cross."""
    from matplotlib.patches import Rectangle
    cx, cy = centre[0], centre[1]
    ext = (cx - size[0] / 2, cx + size[0] / 2, cy - size[1] / 2, cy + size[1] / 2)
    im = ax.imshow(image.T, origin="lower", extent=ext, cmap="viridis", vmin=0.0, vmax=1.0, interpolation="nearest")
    if d is not None:
        ax.add_patch(Rectangle((cx - d[0] / 2, cy - d[1] / 2), d[0], d[1], fill=False, edgecolor="#1f77ff", lw=1.5))
    if chosen is not None:
        ax.plot([chosen[0]], [chosen[1]], marker="x", color="red", markersize=9, mew=2)
    ax.set_xlim(ext[0], ext[1])
    ax.set_ylim(ext[2], ext[3])
    ax.set_title(title, fontsize=8)
    ax.tick_params(labelsize=6)
    return im


def trace_stage(w: Batch, b: int = 0) -> tuple[list[dict], float]:
    """Run one overt stage of scene ``b`` with the expert, recording what each level saw and chose."""
    rec = []
    for lv in range(w.levels.L):
        focus, image = w.focus[b].copy(), w.images[b, 0].copy()
        a = expert_actions(w)
        chosen = focus + w.levels.offsets(lv)[a[b]]
        rec.append({"level": lv, "focus": focus, "image": image, "chosen": chosen, "action": int(a[b])})
        r = w.step(a)[b]
    return rec, float(r)


def levels_figure(levels: HSALevels | str = "L123", seed: int = 0, world: WorldConfig | None = None):
    """The paper-style level figure of one grasp and one place stage; returns ``(figure, info)``."""
    if not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    w = Batch(1, level_preset(levels) if isinstance(levels, str) else levels, world)
    w.reset(np.random.default_rng(seed))
    L, ws = w.levels.L, w.world.workspace_xy
    name = w.levels.name or "custom"
    fig = _figure(2.4 * (L + 2) + 0.8, 5.6)
    axes = fig.subplots(2, L + 2, squeeze=False)
    rewards, im = [], None
    for row, stage in enumerate(("grasp", "place")):
        draw_scene(axes[row, 0], w.objs[0], ws, f"scene before {stage}\n(top heights in cm)")
        rec, r = trace_stage(w)
        rewards.append(r)
        for k in rec:
            lv = w.levels.levels[k["level"]]
            im = draw_image(axes[row, k["level"] + 1], k["image"], k["focus"], lv.z, lv.d, k["chosen"],
                            f"{stage}, level {k['level'] + 1}\nz = {lv.z[0] * 100:.3g} cm, d = {lv.d[0] * 100:.3g} cm"
                            f"\ncell height {k['chosen'][2] * 100:.2f} cm")
        last = axes[row, L + 1]
        if stage == "grasp":
            hc = w.levels.hand_crop
            draw_image(last, w.images[0, 1], rec[-1]["chosen"], hc,
                       title=f"hand-contents image\nz = {hc[0] * 100:.3g} cm at the grasp\n(grasp reward {r:+.0f})")
        else:
            draw_scene(last, w.objs[0], ws, f"after place\n(place reward {r:+.0f})")
    fig.colorbar(im, ax=axes[:, 1:L + 1].ravel().tolist(), shrink=0.6, label="image value")
    fig.suptitle(f"HSA preset {name}, seed {seed}: what each level sees (expert policy)", fontsize=10)
    return fig, {"preset": name, "seed": seed, "rewards": rewards, "levels": L}


def env_frame(w: Batch, b: int = 0) -> np.ndarray:
    """RGB array ``(H, W, 3)`` uint8 of scene ``b`` and its current sense image (Gymnasium ``rgb_array``)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    fig = _figure(6.0, 3.0)
    FigureCanvasAgg(fig)
    ax = fig.subplots(1, 2)
    draw_scene(ax[0], w.objs[b], w.world.workspace_xy, f"t = {int(w.t[b])}, holding = {bool(w.held[b] >= 0)}")
    lv = w.levels.levels[int(w.level[b])]
    draw_image(ax[1], w.images[b, 0], w.focus[b], lv.z, lv.d, title=f"level {int(w.level[b]) + 1}")
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
