"""Actions per decision against precision: a flat (DQN) action space versus HSA, for the paper's
three continuous domains (upright pegs on disks, bottles on coasters, 6-DoF pick-place).

Every count comes from :func:`hsa_full.core.design.design`: the flat space has ``prod ceil(w / p)``
positions times the product of the orientation samples, and HSA evaluates ``sum_i n_i^3 + sum_j o_j``
outputs per decision, with ``L = ceil(log_n(w / p))`` position levels (section "HSA Parameter
Values").  Top row: the position precision swept from 10 times coarser to 10 times finer than the
paper's, the orientation levels kept as in the paper.  Bottom row: the orientation spacing swept
the same way, the position levels kept as in the paper (upright pegs have no orientation level).
The flat count grows as ``p^-3`` (times ``theta^-k`` for ``k`` orientation levels); HSA's grows by
one level's ``n^3`` each time ``p`` shrinks ``n``-fold, and linearly in ``1 / theta``.

Parameters are the paper's where it gives them; see :data:`DOMAINS` for each one's source, and for
what the paper does not say (6-DoF pick-place: no workspace, precision or samples per axis).

Run: ``python -m paper_figs.extra.action_counts [--out DIR]`` (default: paper_figs/).  Writes
``action_counts.png``, ``action_counts.md`` and ``action_counts.json``; prints the operating points.

>>> [r["hsa"] for r in operating_points() if r["domain"] == "upright"]
[192]
"""
from __future__ import annotations

import math
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analysis.results import check_folder_path, markdown_table, write_figure, write_json, write_text
from analysis.scripts import parser
from hsa_full.core.design import design
from paper_figs import OUT

SPAN = 10.0
"""The sweeps run from ``SPAN`` times coarser to ``SPAN`` times finer than the paper's value."""
TABLE_POINTS = 17
"""Swept values per table (8 per decade); the figure draws :data:`FIGURE_POINTS`."""
FIGURE_POINTS = 401


@dataclass(frozen=True)
class Domain:
    """One domain's action-space parameters at the paper's operating point."""

    key: str
    title: str
    workspace_m: float
    """Workspace edge per axis (a cube), m."""
    precision_m: float
    """Target position precision per axis, m."""
    samples: int
    """Position samples per axis ``n`` of every position level (the paper's uniform rule)."""
    orientations: tuple[int, ...]
    """Orientation samples of each orientation level, after the position levels."""
    orientation_range_deg: float
    """Angle range one orientation level covers, for the spacing ``range / samples``."""
    largest_object_m: float
    source: str
    """Where the numbers come from, and what the paper leaves open."""
    per_level_samples: tuple[int, ...] = ()
    """A second, non-uniform level list the paper counts at its operating point (bottles: 404)."""

    def spacing_deg(self) -> float:
        """The paper's orientation spacing (0 when there is no orientation level)."""
        return self.orientation_range_deg / self.orientations[0] if self.orientations else 0.0


DOMAINS: tuple[Domain, ...] = (
    Domain("upright", "Upright pegs on disks", 0.36, 0.005625, 4, (), 0.0, 0.09,
           # sec. Upright Pegs on Disks, Simulation Results: "5.625 mm precision", 3 levels of 4^3 outputs,
           # "192 versus 262,144"; z_1 = d_1 = 36 cm (fig. pegsOnDisksUpright).  The depth of level 1
           # is 13.75 cm in the authors' files, yet 262,144 = 64^3 counts a 36 cm cube, as here.
           "paper, sec. Upright Pegs on Disks (5.625 mm, 4^3 outputs per level, 36 cm crop, "
           "192 vs 262,144); 36 cm in depth too, as 262,144 = 64^3 implies"),
    Domain("bottles", "Bottles on coasters", 0.36, 0.00375, 6, (60,), 180.0, 0.0,
           # sec. Bottles on Coasters: 3.75 mm and 60 orientations (fig. bottlesOnCoastersCnn), a 6x6x6
           # grid over +-18 cm in x, y and +-90 deg about the approach (fig. hsaExample); "over 53 million"
           # = 96^3 * 60 counts a 36 cm cube (docs/bottles.md, Levels and images).  The paper's "6 deg" target
           # would be 30 samples over +-90 deg; its counts use 60, so the spacing here is 3 deg.
           "paper, sec. Bottles on Coasters (3.75 mm, 60 orientations over +-90 deg, i.e. 3 deg where the "
           "text says 6 deg, 6^3 grid, 708 and 404 vs over 53 million); 36 cm cube as 96^3 x 60 implies "
           "(docs/bottles.md)",
           per_level_samples=(6, 4, 4)),
    Domain("6dof", "6-DoF pick-place", 1.0, 0.001, 10, (360, 360, 360), 360.0, 0.0,
           # sec. 6-DoF Pick-Place gives only L = 6 (3 position levels, 1 per Euler angle): no workspace,
           # precision or samples.  We take the paper's SE(3) pick-place example (sec. Relation to Other
           # Approaches, DQN: 1 m^3, 1 mm, 1 deg per Euler angle, "on the order of 10^17") and n = 10, the
           # smallest n for which L = ceil(log_n(1000)) is the section's 3 (any n in 10..31 gives 3).
           "paper, sec. DQN (1 m^3, 1 mm, 1 deg per Euler angle, ~10^17) with sec. 6-DoF Pick-Place's "
           "L = 6; the paper gives no samples per axis: n = 10 is ours, the smallest with 3 position levels"),
)


def _counts(dom: Domain, precision_m: float, orientations: tuple[int, ...], samples=None) -> dict:
    """``design()`` of ``dom`` at one position precision and orientation list, reduced to one table row."""
    r = design(workspace=[dom.workspace_m] * 3, precision=[precision_m],
               samples=list(samples) if samples else dom.samples,
               orientations=orientations, largest_object=dom.largest_object_m)
    return {"domain": dom.key, "precision_mm": precision_m * 1000,
            "orientation_spacing_deg": dom.orientation_range_deg / orientations[0] if orientations else None,
            "orientations": list(orientations), "samples": [lv["samples_per_axis"] for lv in r["position_levels"]],
            "levels": r["levels"], "flat": r["flat_actions"], "hsa": r["hsa_actions_per_decision"]}


def factors(points: int) -> np.ndarray:
    """``points`` log-spaced factors from ``SPAN`` (coarser) to ``1 / SPAN`` (finer); 1 is among them
    when ``points`` is odd."""
    if points < 2:
        raise ValueError(f"a sweep needs at least 2 points, got {points}")
    return np.logspace(math.log10(SPAN), -math.log10(SPAN), points)


def position_sweep(dom: Domain, points: int = TABLE_POINTS) -> list[dict]:
    """Counts over position precisions ``factor x`` the paper's, the paper's orientation levels kept."""
    return [_counts(dom, dom.precision_m * f, dom.orientations) for f in factors(points)]


def orientation_sweep(dom: Domain, points: int = TABLE_POINTS) -> list[dict]:
    """Counts over orientation spacings ``factor x`` the paper's, at the paper's position precision;
    each level samples ``ceil(range / spacing)`` angles.  Empty for a domain without orientation levels."""
    if not dom.orientations:
        return []
    rows = []
    for f in factors(points):
        o = max(1, math.ceil(dom.orientation_range_deg / (dom.spacing_deg() * f) - 1e-9))
        rows.append(_counts(dom, dom.precision_m, (o,) * len(dom.orientations)))
    return rows


def operating_points() -> list[dict]:
    """Each domain's counts at the paper's parameters (bottles also with the per-level samples 6, 4, 4)."""
    rows = []
    for dom in DOMAINS:
        rows.append(_counts(dom, dom.precision_m, dom.orientations))
        if dom.per_level_samples:
            rows.append(_counts(dom, dom.precision_m, dom.orientations, dom.per_level_samples))
    return rows


def _label(r: dict) -> str:
    flat = f"{r['flat']:,}" if r["flat"] < 1e9 else f"{r['flat']:.3g}"
    return f"flat {flat}, HSA {r['hsa']:,} (L = {r['levels']}, n = {'/'.join(map(str, r['samples']))})"


def _panel(ax, rows: list[dict], x: str, marks: list[dict], mark_x: float, xlabel: str) -> None:
    """One log-log panel: flat and HSA counts against ``x``, the paper's operating point marked."""
    xs = [r[x] for r in rows]
    ax.plot(xs, [r["flat"] for r in rows], color="tab:red", label="flat (DQN) actions")
    ax.plot(xs, [r["hsa"] for r in rows], color="tab:blue", label="HSA outputs per decision")
    ax.axvline(mark_x, color="0.5", ls=":", lw=1.0)
    for k, r in enumerate(marks):
        ax.plot([mark_x], [r["flat"]], "o", color="tab:red", ms=5)
        ax.plot([mark_x], [r["hsa"]], "os"[k], color="tab:blue", ms=5, mfc="none" if k else "tab:blue")
        ax.annotate(_label(r), (mark_x, r["hsa"]), xytext=(0.03, 0.93 - 0.07 * k), textcoords="axes fraction",
                    fontsize=6.5, va="top", arrowprops={"arrowstyle": "-", "color": "0.6", "lw": 0.6})
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.invert_xaxis()  # finer to the right
    ax.set_xlabel(xlabel, fontsize=8)
    ax.tick_params(labelsize=7)
    ax.grid(True, which="major", color="0.9", lw=0.6)


def make(out: Path) -> dict:
    """Compute the sweeps, draw ``out/action_counts.png`` and write the ``.md`` and ``.json`` tables."""
    out = check_folder_path(out)   # paper_figs/ itself holds our scripts: no marker check
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    points = operating_points()
    fig = Figure(figsize=(13.0, 8.0), layout="constrained")
    axes = fig.subplots(2, len(DOMAINS))
    for j, dom in enumerate(DOMAINS):
        marks = [r for r in points if r["domain"] == dom.key]
        top = axes[0, j]
        _panel(top, position_sweep(dom, FIGURE_POINTS), "precision_mm", marks, dom.precision_m * 1000,
               "position precision p (mm), finer to the right")
        orient = f"orientations {list(dom.orientations)}" if dom.orientations else "no orientation level"
        top.set_title(f"{dom.title}: w = {dom.workspace_m * 100:g} cm, {orient}", fontsize=8.5)
        bottom = axes[1, j]
        rows = orientation_sweep(dom, FIGURE_POINTS)
        if rows:
            _panel(bottom, rows, "orientation_spacing_deg", marks[:1], dom.spacing_deg(),
                   "orientation spacing (deg), finer to the right")
            bottom.set_title(f"{dom.title}: p = {dom.precision_m * 1000:g} mm, "
                             f"{len(dom.orientations)} x {dom.orientation_range_deg:g} deg", fontsize=8.5)
        else:
            bottom.axis("off")  # the free panel holds the sources
            notes = [f"{dom.title}: no orientation level (the paper: gripper orientation is not critical).",
                     "Sources:"] + [f"- {d.title}: {d.source}." for d in DOMAINS]
            bottom.text(0.0, 1.0, "\n".join(textwrap.fill(t, 62, subsequent_indent="  ") for t in notes),
                        ha="left", va="top", fontsize=7.5, transform=bottom.transAxes)
    axes[0, 0].set_ylabel("actions per decision", fontsize=8)
    axes[1, 1].set_ylabel("actions per decision", fontsize=8)
    axes[0, 0].legend(fontsize=7, loc="center right")
    fig.suptitle("Flat action count vs HSA outputs per decision (hsa design); dotted: the paper's operating "
                 "point. 6-DoF: samples per axis n = 10 is ours (the paper gives L = 6 only)", fontsize=9)

    result = {
        "span": SPAN,
        "domains": [{"key": d.key, "title": d.title, "workspace_m": d.workspace_m, "precision_m": d.precision_m,
                     "samples_per_axis": d.samples, "orientations": list(d.orientations),
                     "orientation_range_deg": d.orientation_range_deg, "largest_object_m": d.largest_object_m,
                     "per_level_samples": list(d.per_level_samples), "source": d.source} for d in DOMAINS],
        "operating_points": points,
        "position_sweep": {d.key: position_sweep(d) for d in DOMAINS},
        "orientation_sweep": {d.key: orientation_sweep(d) for d in DOMAINS if d.orientations},
        "files": ["action_counts.png", "action_counts.md", "action_counts.json"],
    }
    write_figure(fig, out / "action_counts.png")
    write_text(out / "action_counts.md", _markdown(result))
    write_json(out / "action_counts.json", result)
    return result


def _markdown(result: dict) -> str:
    """The tables of :func:`make` as Markdown: operating points, then one sweep table per domain."""
    cols = ["precision_mm", "orientation_spacing_deg", "samples", "levels", "flat", "hsa"]
    fmt = {"precision_mm": "{:.4g}".format, "flat": "{:,}".format, "hsa": "{:,}".format,
           "orientation_spacing_deg": lambda v: "-" if v is None else f"{v:.4g}",
           "samples": lambda s: "/".join(map(str, s))}
    parts = ["# Flat action count vs HSA outputs per decision\n",
             "Written by `python -m paper_figs.extra.action_counts`; every count is `hsa_full.core.design.design()`. "
             "`samples`: position samples per axis of each level; `levels`: position plus orientation levels.\n",
             "## Parameters and their sources\n"]
    parts += [f"- **{d['title']}**: {d['source']}." for d in result["domains"]]
    parts += ["", "## The paper's operating points\n",
              markdown_table(result["operating_points"], ["domain"] + cols, fmt), ""]
    for d in result["domains"]:
        parts += [f"## {d['title']}: position precision swept\n",
                  markdown_table(result["position_sweep"][d["key"]], cols, fmt), ""]
        if d["key"] in result["orientation_sweep"]:
            parts += [f"## {d['title']}: orientation spacing swept ({d['orientation_range_deg']:g} deg per level)\n",
                      markdown_table(result["orientation_sweep"][d["key"]], cols, fmt), ""]
    return "\n".join(parts)


def main(argv: list[str] | None = None) -> int:
    p = parser("paper_figs.extra.action_counts", __doc__)
    p.add_argument("--out", type=Path, default=OUT, help="folder of the files (default: paper_figs/out/)")
    a = p.parse_args(argv)
    try:
        result = make(a.out)
    except (ValueError, OSError) as e:
        print(f"{p.prog}: error: {e}", file=sys.stderr)
        return 2
    for r in result["operating_points"]:
        print(f"{r['domain']}: {r['precision_mm']:g} mm, {_label(r)}")
    print(f"wrote {', '.join(str(Path(a.out) / f) for f in result['files'])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
