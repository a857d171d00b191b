"""HSA parameter rules (paper, section "HSA Parameter Values") and the action-count calculator.

Position levels come first.  With ``n`` samples per axis, ``w`` the workspace size and ``p`` the
precision (both per axis, in metres):

* ``L = max_i ceil(log_n(w_i / p_i))``;
* ``d_i = w / n^(i-1)`` (the sampling region of level ``i`` covers one cell of level ``i - 1``);
* ``z_i = max(d_i, largest object)`` elementwise.

Per-level sample counts (``samples=[6, 4, 4]``) generalise the rule: ``d_i = w / prod(n_1..n_{i-1})``.
Orientation levels add one level per angle, each with its number of samples.  A decision of HSA
evaluates ``sum_i n_i^3 + sum_j o_j`` outputs; a flat (DQN) action space needs
``prod_axes ceil(w / p) * prod_j o_j``.

>>> r = design(workspace=[0.36] * 3, precision=[0.005625], samples=[4])
>>> r["levels"], r["hsa_actions_per_decision"], r["flat_actions"]
(3, 192, 262144)
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

_EPS = 1e-9
MAX_RATIO = 1e15
"""Largest ``workspace / precision`` per axis, and largest product of samples (per axis, or of
orientations): beyond it no robot has use for the cells and the counts leave floating point."""


@dataclass(frozen=True)
class PositionLevel:
    """One position-selecting HSA level."""

    z: tuple[float, float, float]
    """Sensor volume (crop) size in m."""
    d: tuple[float, float, float]
    """Sampling region: candidate positions lie within +-d/2 of the current focus centre."""
    samples: int
    """Samples per axis; the level's grid is ``samples^3``."""

    def offsets(self) -> np.ndarray:
        """``(samples^3, 3)`` offsets from the focus centre, cell ``(i, j, k)`` at row ``(i*s + j)*s + k``."""
        s = self.samples
        axis = [(-self.d[a] / 2 + (np.arange(s) + 0.5) * self.d[a] / s) for a in range(3)]
        g = np.stack(np.meshgrid(*axis, indexing="ij"), axis=-1)
        return g.reshape(-1, 3)


def _vec3(x, name: str) -> tuple[float, float, float]:
    v = [float(a) for a in (x if np.ndim(x) else [x])]
    if len(v) == 1:
        v = v * 3
    if len(v) != 3:
        raise ValueError(f"{name} needs 1 or 3 values, got {len(v)}")
    if not all(a > 0 and math.isfinite(a) for a in v):
        raise ValueError(f"{name} must be positive, got {v}")
    return tuple(v)  # type: ignore[return-value]


def position_levels(workspace, precision, samples, largest_object: float = 0.0) -> list[PositionLevel]:
    """Position levels by the paper's rules; ``samples`` is one int (the paper) or one per level.

    >>> [lv.d[0] for lv in position_levels(0.36, 0.005625, 4)]
    [0.36, 0.09, 0.0225]
    """
    w = _vec3(workspace, "workspace")
    p = _vec3(precision, "precision")
    if not (largest_object >= 0 and math.isfinite(largest_object)):
        raise ValueError(f"largest object size must be a number >= 0, got {largest_object}")
    for wi, pi in zip(w, p):
        if wi / pi > MAX_RATIO:
            raise ValueError(f"precision {pi:g} m is more than {MAX_RATIO:.0e} times finer than the workspace "
                             f"{wi:g} m; no HSA level list needs that many cells")
    ns = [int(s) for s in (samples if np.ndim(samples) else [samples])]
    if not ns or any(s < 2 for s in ns):
        raise ValueError(f"samples per axis must be >= 2, got {ns}")
    if math.prod(ns) > MAX_RATIO:
        raise ValueError(f"samples {ns} multiply to {math.prod(ns):.3g} per axis, more than {MAX_RATIO:.0e}")
    if len(ns) == 1:
        n = ns[0]
        L = max(1, max(math.ceil(math.log(wi / pi) / math.log(n) - _EPS) for wi, pi in zip(w, p)))
        ns = [n] * L
    reach = [wi / math.prod(ns) for wi in w]
    if any(r > pi * (1 + 1e-6) for r, pi in zip(reach, p)):
        raise ValueError(f"samples {ns} reach spacing {max(reach):.6g} m, coarser than precision {min(p):.6g} m")
    out, div = [], 1
    for n in ns:
        d = tuple(wi / div for wi in w)
        z = tuple(max(di, largest_object) for di in d)
        out.append(PositionLevel(z=z, d=d, samples=n))
        div *= n
    return out


def design(workspace, precision, samples=4, orientations=(), largest_object: float = 0.0) -> dict:
    """Levels, ``d_i``, ``z_i`` and actions per decision of HSA versus a flat action space."""
    levels = position_levels(workspace, precision, samples, largest_object)
    orients = [int(o) for o in orientations]
    if any(o < 1 for o in orients):
        raise ValueError(f"orientation samples must be >= 1, got {orients}")
    if math.prod(orients) > MAX_RATIO:
        raise ValueError(f"orientation samples {orients} multiply to {math.prod(orients):.3g}, more than {MAX_RATIO:.0e}")
    w = _vec3(workspace, "workspace")
    p = _vec3(precision, "precision")
    flat_pos = math.prod(math.ceil(wi / pi - _EPS) for wi, pi in zip(w, p))
    return {
        "workspace_m": list(w),
        "precision_m": list(p),
        "levels": len(levels) + len(orients),
        "position_levels": [{"samples_per_axis": lv.samples, "d_m": list(lv.d), "z_m": list(lv.z)} for lv in levels],
        "orientation_levels": orients,
        "final_spacing_m": [wi / math.prod(lv.samples for lv in levels) for wi in w],
        "hsa_actions_per_decision": sum(lv.samples**3 for lv in levels) + sum(orients),
        "leaf_actions": math.prod(lv.samples**3 for lv in levels) * math.prod(orients),
        "flat_actions": flat_pos * math.prod(orients),
    }


def settings_with_evaluations(target: int, per_axis: int, orientations: int, max_samples: int = 8) -> list[tuple]:
    """Per-level sample tuples whose product is exactly ``per_axis`` and whose HSA cost is ``target``."""
    found = []
    for L in range(1, 8):
        for ns in itertools.product(range(2, max_samples + 1), repeat=L):
            if math.prod(ns) == per_axis and sum(n**3 for n in ns) + orientations == target:
                found.append(ns)
    return found


def paper_examples() -> list[dict]:
    """The paper's action counts, each recomputed by :func:`design`."""
    ex = []
    r = design(workspace=[1.0] * 3, precision=[0.001], samples=[8], orientations=[360, 360, 360])
    r.update(name="DQN example: 1 m^3 workspace, 1 mm, 1 deg per Euler angle", paper="on the order of 10^17",
             note=f"flat = 1000^3 positions x 360^3 orientations = {r['flat_actions']:.3g}")
    ex.append(r)
    r = design(workspace=[0.36] * 3, precision=[0.005625], samples=[4], largest_object=0.09)
    r.update(name="upright pegs on disks, L = 3 (largest object 9 cm)", paper="192 versus 262,144")
    ex.append(r)
    r = design(workspace=[0.36] * 3, precision=[0.00375], samples=[6], orientations=[60])
    r.update(name="bottles on coasters, paper's rule with n = 6", paper="over 53 million; 708 used")
    ex.append(r)
    r = design(workspace=[0.36] * 3, precision=[0.00375], samples=[6, 4, 4], orientations=[60])
    hits = settings_with_evaluations(404, 96, 60)
    r.update(name="bottles on coasters, per-level samples 6, 4, 4", paper="404",
             note="the settings reaching exactly 3.75 mm (96 per axis) with 60 orientations and 404 "
                  f"evaluations are samples per level {', '.join(str(list(h)) for h in hits)}; "
                  "the uniform rule gives 708")
    ex.append(r)
    reach = (0.36, 0.36, 0.24)   # the sixdof preset's level-1 reach (hsa levels --preset sixdof)
    r = design(workspace=list(reach), precision=[w / 216 for w in reach], samples=[6], orientations=[120, 60, 120])
    r.update(name="6-DoF pick-place, preset sixdof: 3 position levels of 6^3, then 120, 60, 120 angles (3 degrees)",
             paper="L = 6, 3 for position and 1 per Euler angle; no count given",
             note="the same 948 outputs and flat count as hsa levels --preset sixdof")
    ex.append(r)
    return ex


def format_design(r: dict) -> str:
    lines = []
    if "name" in r:
        lines.append(f"{r['name']}  (paper: {r['paper']})")
    for i, lv in enumerate(r["position_levels"], 1):
        d = " x ".join(f"{x * 100:.4g}" for x in lv["d_m"])
        z = " x ".join(f"{x * 100:.4g}" for x in lv["z_m"])
        lines.append(f"  level {i}: {lv['samples_per_axis']}^3 samples, d = {d} cm, z = {z} cm")
    for j, o in enumerate(r["orientation_levels"], len(r["position_levels"]) + 1):
        lines.append(f"  level {j}: {o} orientations")
    sp = ", ".join(f"{x * 1000:.4g}" for x in r["final_spacing_m"])
    lines.append(f"  final spacing {sp} mm; HSA evaluates {r['hsa_actions_per_decision']:,} outputs per decision; "
                 f"flat action space {r['flat_actions']:,} ({r['flat_actions']:.3g})")
    if "note" in r:
        lines.append(f"  {r['note']}")
    return "\n".join(lines)
