"""Pictures of bottles-on-coasters scenes and of what each HSA level sees (matplotlib, headless; no file writing).

:func:`levels_figure` is the paper's figure "HSA applied to grasping in the bottles on coasters
domain", from our world and the scripted :class:`~hsa_full.bottles.expert.Expert`: the scene, the
48 x 48 height map each of the 4 levels sees, with the sampling region ``d`` (blue) and the chosen
cell (red cross) or, at level 4, the chosen hand orientation (red), and the hand-contents image of
the grasp; a second row shows the stage that follows.  Pixel values are drawn as heights above the
table in cm (``h = c_z - D/2 + v D`` for a crop of depth ``D`` centred at height ``c_z``), on one
colour scale for every panel; x is to the right and y up, in world cm (the hand-contents image: in
the hand frame).

>>> from hsa_full.bottles.config import BottlesConfig
>>> fig, info = levels_figure(seed=0, world=BottlesConfig(set_size=8))
>>> [r["stage"] for r in info["rows"]], len(info["grasp"]["actions"])
(['grasp', 'place'], 4)
"""
from __future__ import annotations

import math

import numpy as np

from ..core.levels import HSALevels, level_preset
from ..core.rotations import rz
from ..objects import hand
from .config import BottlesConfig
from .expert import Expert
from .world import PLACE_ROTATIONS, BottlesBatch

PLACE_NAMES = ("side, approach +x, hand x up", "top-down", "side, approach +x, hand x down")
"""Short names of :data:`~hsa_full.bottles.world.PLACE_ROTATIONS`."""

CMAP = "viridis"
_BOTTLE_COLOURS = ("#d62728", "#ff7f0e", "#e377c2", "#8c564b", "#bcbd22")


def _figure(w_in: float, h_in: float):
    from matplotlib.figure import Figure
    return Figure(figsize=(w_in, h_in), dpi=100, layout="constrained")


def _cm(v) -> str:
    return " x ".join(f"{x * 100:.4g}" for x in v)


def _pos(v) -> str:
    return "(" + ", ".join(f"{x * 100:.2f}" for x in v) + ")"


def _hull(p: np.ndarray) -> np.ndarray:
    """Convex hull of 2-d points (monotone chain), counter-clockwise."""
    p = np.unique(np.round(p, 12), axis=0)
    if len(p) < 3:
        return p
    p = p[np.lexsort((p[:, 1], p[:, 0]))]

    def half(pts):
        out: list = []
        for q in pts:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (q[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (q[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(q)
        return out[:-1]
    return np.array(half(p) + half(p[::-1]))


def hand_outline(R: np.ndarray, c) -> list[np.ndarray]:
    """Top-view polygons (m) of the hand's palm and fingers at pose ``(R, c)`` (:data:`hand.HAND_BOXES`)."""
    signs = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], np.float64)
    out = []
    for centre, half in hand.HAND_BOXES:
        corners = (centre + signs * half) @ np.asarray(R).T + np.asarray(c)
        out.append(_hull(corners[:, :2]))
    return out


def _draw_hand(ax, R, c, colour="red", lw=1.2) -> None:
    from matplotlib.colors import to_rgba
    from matplotlib.patches import Polygon
    for i, poly in enumerate(hand_outline(R, c)):       # palm outlined, fingers shaded
        ax.add_patch(Polygon(poly * 100, closed=True, facecolor=to_rgba(colour, 0.35 if i else 0.0),
                             edgecolor=colour, lw=lw, zorder=5))


def height_norm(w: BottlesBatch, b: int = 0):
    """One colour scale (cm) for a scene's panels: table height to its tallest point, rounded up."""
    from matplotlib.colors import Normalize
    n = int(w.cloud_count[b])
    top = float(w.cloud[b, :n, 2].max()) if n else w.world.table_z + 0.05
    t0 = w.world.table_z * 100
    return Normalize(t0, t0 + max(2.0, math.ceil((top - w.world.table_z) * 100 / 2) * 2))


def draw_scene(ax, w: BottlesBatch, b: int = 0, norm=None, title: str = "", marks=()) -> None:
    """Top view of scene ``b`` (cm): cloud points coloured by height, coasters' outlines (green when
    occupied), bottle labels, the workspace square; ``marks`` = ``(xy (m), size (m) or None, colour)``
    draws a square of that size (or a cross) at ``xy``."""
    from matplotlib.patches import Circle, Rectangle
    norm = height_norm(w, b) if norm is None else norm
    s, o, cfg = w.scenes, w.objects, w.world
    n = int(w.cloud_count[b])
    pts = w.cloud[b, :n]
    order = np.argsort(pts[:, 2], kind="stable")
    ax.set_facecolor(matplotlib_colour(norm, cfg.table_z * 100))
    ax.scatter(pts[order, 0] * 100, pts[order, 1] * 100, c=pts[order, 2] * 100, cmap=CMAP, norm=norm, s=1.0,
               lw=0, rasterized=True, zorder=2)
    h = cfg.workspace_xy * 50
    ax.add_patch(Rectangle((-h, -h), 2 * h, 2 * h, fill=False, edgecolor="0.3", ls="--", lw=0.8, zorder=1))
    for j in range(cfg.n_bottles, cfg.n_bottles + cfg.n_coasters):
        if not s["present"][b, j]:
            continue
        r, xy = o.dims[s["obj"][b, j], 0], s["pos"][b, j, :2]
        busy = s["link"][b, j] >= 0
        ax.add_patch(Circle(xy * 100, r * 100, fill=False, edgecolor="#2ca02c" if busy else "white",
                            lw=1.4, ls="-" if busy else "--", zorder=3))
        ax.annotate(f"C{j - cfg.n_bottles + 1}", xy * 100 + (0.0, r * 100 + 0.6), ha="center", va="bottom",
                    fontsize=6, color="white", zorder=6)
    for k in range(cfg.n_bottles):
        if not s["present"][b, k]:
            continue
        up = s["rot"][b, k, 2, 2] > math.cos(math.radians(cfg.place_angle_deg))
        own = w.cloud[b, w.cloud_start[b, k]:w.cloud_start[b, k + 1]]
        xy = np.array([own[:, 0].mean(), own[:, 1].max() + 0.004]) * 100 if len(own) else s["pos"][b, k, :2] * 100
        tag = "placed" if s["link"][b, k] >= 0 else ("upright" if up else "lying")
        ax.annotate(f"B{k + 1} {tag}", xy, ha="center", va="bottom", fontsize=6, zorder=6,
                    color=_BOTTLE_COLOURS[k % len(_BOTTLE_COLOURS)],
                    bbox={"boxstyle": "round,pad=0.15", "fc": "white", "ec": "none", "alpha": 0.8})
    for xy, size, colour in marks:
        if size is None:
            ax.plot([xy[0] * 100], [xy[1] * 100], marker="x", color=colour, markersize=7, mew=1.8, zorder=7)
        else:
            ax.add_patch(Rectangle(((xy[0] - size / 2) * 100, (xy[1] - size / 2) * 100), size * 100, size * 100,
                                   fill=False, edgecolor=colour, lw=0.9, zorder=7))
    ax.set_xlim(-h - 1.5, h + 1.5)
    ax.set_ylim(-h - 1.5, h + 1.5)
    ax.set_aspect("equal")
    ax.set_title(title, fontsize=8)
    ax.tick_params(labelsize=6)


def matplotlib_colour(norm, value: float):
    """The colour map's colour of ``value`` under ``norm``."""
    import matplotlib
    return matplotlib.colormaps[CMAP](norm(value))


def image_heights(image: np.ndarray, centre_z: float, depth: float) -> np.ndarray:
    """Pixel values of a crop of depth ``depth`` centred at height ``centre_z`` as heights (m)."""
    return centre_z - depth / 2 + np.asarray(image, np.float64) * depth


def draw_image(ax, image: np.ndarray, centre, size, norm, d=None, samples: int = 0, chosen=None,
               title: str = ""):
    """A sense image as heights (cm) over its crop in world cm; ``d`` the sampling region (blue) with
    ``samples`` cell centres per axis (white dots), ``chosen`` a red cross."""
    from matplotlib.patches import Rectangle
    cx, cy = centre[0] * 100, centre[1] * 100
    hx, hy = size[0] * 50, size[1] * 50
    ext = (cx - hx, cx + hx, cy - hy, cy + hy)
    im = ax.imshow(image_heights(image, centre[2], size[2]).T * 100, origin="lower", extent=ext, cmap=CMAP,
                   norm=norm, interpolation="nearest")
    if d is not None:
        ax.add_patch(Rectangle((cx - d[0] * 50, cy - d[1] * 50), d[0] * 100, d[1] * 100, fill=False,
                               edgecolor="#1f77ff", lw=1.6, zorder=4))
        if samples:
            g = (np.arange(samples) + 0.5) / samples - 0.5
            gx, gy = np.meshgrid(cx + g * d[0] * 100, cy + g * d[1] * 100)
            ax.scatter(gx.ravel(), gy.ravel(), s=3, color="white", lw=0, alpha=0.8, zorder=4)
    if chosen is not None:
        ax.plot([chosen[0] * 100], [chosen[1] * 100], marker="x", color="red", markersize=9, mew=2, zorder=6)
    ax.set_xlim(ext[0], ext[1])
    ax.set_ylim(ext[2], ext[3])
    ax.set_title(title, fontsize=8)
    ax.tick_params(labelsize=6)
    return im


def trace_stage(w: BottlesBatch, expert: Expert, b: int = 0) -> dict:
    """Run one overt stage of scene ``b`` with ``expert``, recording what each level saw and chose."""
    holding = bool(w.held[b] >= 0)
    rec = {"stage": "place" if holding else "grasp", "t": int(w.t[b]), "steps": []}
    if holding:
        rec["hand_image"] = w.images[b, 1].copy()
    for lv in range(w.levels.n_levels):
        step = {"level": lv, "focus": w.focus[b].copy(), "image": w.images[b, 0].copy()}
        a = expert.actions()
        step["action"] = int(a[b])
        if lv < w.levels.L:
            off = w.levels.offsets(lv)
            step["chosen"] = w.focus[b] + off[a[b] % off.shape[0]]
        elif holding:
            k = int(a[b] % len(PLACE_ROTATIONS))
            step["rotation"] = k
            step["grip"] = (w.grip_rot[b].copy(), w.grip_pos[b].copy(), int(w.held[b]))
        else:
            step["angle"] = float(w.angles[a[b] % w.angles.size])
        rec["steps"].append(step)
        r = float(w.step(a)[b])
    rec["reward"] = r
    if holding:
        k = rec["steps"][-1]["grip"][2]
        rec["object"] = k
        rec["coaster"] = int(w.scenes["link"][b, k]) if w.scenes["present"][b, k] else -1
    else:
        rec["object"] = int(w.held[b])
        rec["hand_image"] = w.images[b, 1].copy()
    return rec


def _level_title(w: BottlesBatch, stage: str, step: dict) -> str:
    lv = step["level"]
    if lv < w.levels.L:
        pl = w.levels.levels[lv]
        n = pl.samples
        return (f"{stage}, level {lv + 1}: z = {_cm(pl.z)} cm\n"
                f"d = \u00b1{_cm(np.asarray(pl.d) / 2)} cm, {n}x{n}x{n} cells\n"
                f"chosen {_pos(step['chosen'])} cm")
    ol = w.levels.orientations[lv - w.levels.L]
    head = f"{stage}, level {lv + 1}: z = {_cm(ol.z)} cm\n"
    if stage == "place":
        k = step["rotation"]
        return head + f"{len(PLACE_ROTATIONS)} place rotations\nchosen {k}: {PLACE_NAMES[k]}"
    return head + (f"angle \u00b1{math.degrees(ol.d) / 2:.0f}\u00b0, {ol.samples} samples\n"
                   f"chosen \u03b8 = {math.degrees(step['angle']):+.0f}\u00b0")


def _draw_orientation(ax, w: BottlesBatch, stage: str, step: dict) -> None:
    c = step["focus"]
    if stage == "place":
        k = step["rotation"]
        Rp = PLACE_ROTATIONS[k]
        Rg, pg, slot = step["grip"]
        o = w.scenes["obj"][0, slot]
        pts = w.objects.points[w.objects.start[o]:w.objects.start[o + 1]]
        world = pts @ (Rp @ Rg).T + (c + Rp @ pg)
        ax.scatter(world[::3, 0] * 100, world[::3, 1] * 100, s=1.0, color="white", alpha=0.35, lw=0, zorder=4,
                   rasterized=True)
        _draw_hand(ax, Rp, c)
        ax.text(0.02, 0.01, "white: held bottle at release; red: hand", transform=ax.transAxes, fontsize=6,
                va="bottom", zorder=8, bbox={"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.8})
        return
    theta = step["angle"]
    angles = w.angles
    r = 0.35 * w.crops[-1][0] * 100
    for a in angles:                          # candidate closing directions (hand y) on the upper half circle
        u = np.array([-math.sin(a), math.cos(a)])
        ax.plot(*(np.outer((0.88 * r, r), u) + c[:2] * 100).T, color="white", lw=0.6, alpha=0.7, zorder=4)
    u = np.array([-math.sin(theta), math.cos(theta)])
    ax.plot(*(np.outer((-r, r), u) + c[:2] * 100).T, color="red", lw=1.6, zorder=6)
    _draw_hand(ax, rz(theta), c)
    ax.plot([c[0] * 100], [c[1] * 100], marker="o", mfc="none", color="red", markersize=7, mew=1.4, zorder=6)
    ax.text(0.02, 0.01, f"white: the {angles.size} closing directions; red: chosen, hand", transform=ax.transAxes,
            fontsize=6, va="bottom", zorder=8,
            bbox={"boxstyle": "round,pad=0.1", "fc": "white", "ec": "none", "alpha": 0.8})


def _draw_hand_image(ax, w: BottlesBatch, rec: dict, norm) -> None:
    """Hand-contents image in the hand frame (cm) with the top-down hand outline."""
    hc = w.levels.hand_crop
    last = rec["steps"][-1]
    c = last["focus"]
    hx, hy = hc[0] * 50, hc[1] * 50
    ax.imshow(image_heights(rec["hand_image"], c[2], hc[2]).T * 100, origin="lower", extent=(-hx, hx, -hy, hy),
              cmap=CMAP, norm=norm, interpolation="nearest")
    _draw_hand(ax, np.eye(3), np.zeros(3), colour="red", lw=1.0)
    ax.set_xlabel("hand x (cm)", fontsize=6)
    ax.set_ylabel("hand y = closing (cm)", fontsize=6)
    ax.set_xlim(-hx, hx)
    ax.set_ylim(-hy, hy)
    ax.tick_params(labelsize=6)


def levels_figure(levels: HSALevels | str = "bottles", seed: int = 0, world: BottlesConfig | None = None,
                  stage: str = "grasp"):
    """The paper-style figure of HSA in bottles on coasters, played by the expert; returns ``(figure, info)``.

    Row 1 is the episode's first ``stage`` stage (``"grasp"``: the first grasp, ``"place"``: the
    first place), row 2 the stage that follows it (omitted when the episode ends first).  ``info``:
    ``rows`` (per drawn stage: ``stage``, ``t``, ``actions`` (one index per level), ``positions``
    (the cell chosen at each position level, m), ``ee`` (the e.e. position), ``angle_deg`` of a
    grasp or ``rotation`` / ``rotation_name`` of a place, ``reward``, ``object`` (bottle slot) and,
    for a place, ``coaster`` (its slot, -1 if the place failed)), ``grasp`` / ``place`` (the first
    drawn row of that kind, if any), ``rewards``, ``bottles`` (``"upright"`` / ``"lying"`` per bottle
    at the start), ``levels``, ``seed``, ``stage``.
    """
    if not isinstance(seed, (int, np.integer)) or isinstance(seed, bool) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer, got {seed!r}")
    if stage not in ("grasp", "place"):
        raise ValueError(f"stage must be 'grasp' or 'place', got {stage!r}")
    w = BottlesBatch(1, level_preset(levels) if isinstance(levels, str) else levels, world)
    w.reset(np.random.default_rng(int(seed)))
    ex = Expert(w)
    cos_up = math.cos(math.radians(w.world.place_angle_deg))
    bottles = ["upright" if w.scenes["rot"][0, k, 2, 2] > cos_up else "lying" for k in range(w.world.n_bottles)]
    norm = height_norm(w)
    while not w.done[0] and (w.held[0] >= 0) != (stage == "place"):
        trace_stage(w, ex)                                  # stages before the first one drawn
    if w.done[0]:
        raise ValueError(f"the expert's episode of seed {seed} has no {stage} stage; try another seed")

    n_lv = w.levels.n_levels
    name = w.levels.name or "custom"
    fig = _figure(2.55 * (n_lv + 2) + 0.9, 6.4)
    axes = fig.subplots(2, n_lv + 2, squeeze=False)
    rows = []
    for row in range(2):
        if w.done[0]:
            for ax in axes[row]:
                ax.set_visible(False)
            break
        kind = "place" if w.held[0] >= 0 else "grasp"
        scene_ax = axes[row, 0]
        t0 = int(w.t[0])
        snapshot = _snapshot(w)                             # the scene before the stage, drawn once its
        rec = trace_stage(w, ex)                            # choices are known
        steps = rec["steps"]
        ee = steps[w.levels.L - 1]["chosen"] if w.levels.L else steps[-1]["focus"]
        marks = [(steps[1]["focus"][:2], w.crops[1][0], "#1f77ff"), (ee[:2], w.crops[-1][0], "red"), (ee[:2], None, "red")]
        held = f", B{rec['object'] + 1} in hand" if kind == "place" else ""
        draw_scene(scene_ax, snapshot, 0, norm, f"scene at t = {t0}, before the {kind}{held}\n(blue: level-2 crop, "
                   f"red: level-4 crop and e.e.)", marks)
        for st in steps:
            ax = axes[row, st["level"] + 1]
            if st["level"] < w.levels.L:
                pl = w.levels.levels[st["level"]]
                draw_image(ax, st["image"], st["focus"], pl.z, norm, pl.d, pl.samples, st["chosen"],
                           _level_title(w, kind, st))
            else:
                draw_image(ax, st["image"], st["focus"], w.crops[st["level"]], norm, title=_level_title(w, kind, st))
                _draw_orientation(ax, w, kind, st)
                c, r = st["focus"] * 100, max(w.crops[st["level"]][0] * 50, 5.75)   # room for the whole hand
                ax.set_xlim(c[0] - r, c[0] + r)
                ax.set_ylim(c[1] - r, c[1] + r)
        last = axes[row, n_lv + 1]
        if kind == "grasp" and rec["object"] >= 0:
            _draw_hand_image(last, w, rec, norm)
            last.set_title(f"hand-contents image after the grasp\nz = {_cm(w.levels.hand_crop)} cm, hand frame\n"
                           f"grasp reward {rec['reward']:+.0f} (bottle B{rec['object'] + 1})", fontsize=8)
        else:
            what = (f"bottle B{rec['object'] + 1} on C{rec['coaster'] - w.world.n_bottles + 1}"
                    if kind == "place" and rec["coaster"] >= 0 else "failed")
            draw_scene(last, w, 0, norm, f"scene after the {kind} ({what})\n{kind} reward {rec['reward']:+.0f}")
        info = {"stage": kind, "t": rec["t"], "actions": [s["action"] for s in steps],
                "positions": [s["chosen"].tolist() for s in steps if "chosen" in s], "ee": ee.tolist(),
                "reward": rec["reward"], "object": rec["object"]}
        if kind == "grasp":
            info["angle_deg"] = math.degrees(steps[-1]["angle"])
        else:
            info["rotation"] = steps[-1]["rotation"]
            info["rotation_name"] = PLACE_NAMES[steps[-1]["rotation"]]
            info["coaster"] = rec["coaster"]
        rows.append(info)
    import matplotlib.cm as mcm
    fig.colorbar(mcm.ScalarMappable(norm=norm, cmap=CMAP), ax=axes.ravel().tolist(), shrink=0.55, pad=0.01,
                 label="height above the table (cm)")
    fig.suptitle(f"HSA in bottles on coasters, preset {name}, seed {seed}: what each level sees (expert policy; "
                 f"x, y in cm; pixel values shown as heights)", fontsize=10)
    out = {"levels": name, "seed": int(seed), "stage": stage, "bottles": bottles, "rows": rows,
           "rewards": [r["reward"] for r in rows]}
    for kind in ("grasp", "place"):
        first = [r for r in rows if r["stage"] == kind]
        if first:
            out[kind] = first[0]
    return fig, out


def _snapshot(w: BottlesBatch, b: int = 0):
    """A copy of what :func:`draw_scene` reads of scene ``b``, to draw it as it was before a stage."""
    from types import SimpleNamespace
    n = int(w.cloud_count[b])
    return SimpleNamespace(world=w.world, objects=w.objects, cloud=w.cloud[b:b + 1, :n].copy(),
                           cloud_count=np.array([n]), cloud_start=w.cloud_start[b:b + 1].copy(), scenes={k: v[b:b + 1].copy() for k, v in w.scenes.items()})


def env_frame(w: BottlesBatch, b: int = 0) -> np.ndarray:
    """RGB array ``(H, W, 3)`` uint8 of scene ``b`` and its current sense image (Gymnasium ``rgb_array``)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    fig = _figure(6.4, 3.2)
    FigureCanvasAgg(fig)
    ax = fig.subplots(1, 2)
    norm = height_norm(w, b)
    lv = int(w.level[b])
    draw_scene(ax[0], w, b, norm, f"t = {int(w.t[b])}, {'holding' if w.held[b] >= 0 else 'hand empty'}, "
               f"placed {int(w.placed_count[b])}", [(w.focus[b, :2], w.crops[lv][0], "red")])
    if lv < w.levels.L:
        pl = w.levels.levels[lv]
        draw_image(ax[1], w.images[b, 0], w.focus[b], pl.z, norm, pl.d, title=f"level {lv + 1}: z = {_cm(pl.z)} cm")
    else:
        draw_image(ax[1], w.images[b, 0], w.focus[b], w.crops[lv], norm,
                   title=f"level {lv + 1} (orientation): z = {_cm(w.crops[lv])} cm")
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
