"""How hard is each 6-DoF place level to find by chance?  The scripted expert grasps, then places with its own
choice at the first ``k`` levels and a random one at the rest (level 1 under the world's action mask), for
``k = 0 .. 6``; per ``k``, the share of places with any shaped credit and the share that met every condition.

``k = 0`` is what an untrained place policy meets; the jump between ``k`` and ``k + 1`` says how much level
``k + 1`` alone has to learn.  Nothing is trained: this reads the world's rules only.

Run: ``python -m analysis.sixdof_difficulty [--task blocks] [--batches 4] [--scenes 50] [--out FILE.json]``

>>> rows = place_difficulty("blocks", batches=1, scenes=2, set_size=12)
>>> [r["k"] for r in rows], rows[-1]["placed"] >= rows[0]["placed"]
([0, 1, 2, 3, 4, 5, 6], True)
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np


def place_difficulty(task: str = "blocks", batches: int = 4, scenes: int = 50, seed: int = 0,
                     set_size: int | None = None, level1_on_points: bool = True) -> list[dict]:
    """One row per ``k``: places tried (after an expert grasp that held), shaped credit > 0, placed, mean reward."""
    from hsa_full.sixdof.config import SixdofConfig
    from hsa_full.sixdof.expert import Expert
    from hsa_full.sixdof.world import SixdofBatch
    if batches < 1 or scenes < 1:
        raise ValueError(f"--batches and --scenes must be >= 1, got {batches} and {scenes}")
    extra = {} if set_size is None else {"set_size": set_size}
    w = SixdofBatch(scenes, world=SixdofConfig(task=task, rewards="shaped", level1_on_points=level1_on_points, **extra))
    n_levels, rng, rows = w.levels.n_levels, np.random.default_rng(seed), []
    for k in range(n_levels + 1):
        got = []
        for i in range(batches):
            w.reset(np.random.default_rng([seed, i]))      # the same scenes for every k
            ex = Expert(w)
            for _ in range(n_levels):                       # the grasp stage: the expert's
                w.step(ex.actions())
            held = w.held >= 0
            for lv in range(n_levels):                      # the place stage: expert below k, random from k
                planned = ex.actions()
                mask = w.action_mask()
                if mask is None:
                    rand = rng.integers(0, w.n_actions(lv)[1], scenes)
                else:
                    rand = np.array([rng.choice(np.flatnonzero(m)) for m in mask])
                r = w.step(planned if lv < k else rand).copy()
            placed = w.placed()
            got += [(r[b], placed[b]) for b in np.flatnonzero(held)]
        a = np.asarray(got, np.float64).reshape(-1, 2)
        rows.append({"k": k, "places": int(a.shape[0]), "credit": float(np.mean(a[:, 0] > 0)) if a.size else None,
                     "placed": float(a[:, 1].mean()) if a.size else None,
                     "mean_reward": float(a[:, 0].mean()) if a.size else None})
    return rows


def main(argv: list[str] | None = None) -> int:
    from analysis.results import write_json
    from analysis.scripts import exit_code, parser
    p = parser("analysis.sixdof_difficulty", __doc__)
    p.add_argument("--task", default="blocks", help="blocks, mugs or bottles (default blocks)")
    p.add_argument("--batches", type=int, default=4, help="batches of scenes per k (default 4)")
    p.add_argument("--scenes", type=int, default=50, help="scenes per batch (default 50)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--dense", action="store_true", help="level 1 over every cell (world.level1_on_points=false)")
    p.add_argument("--out", type=Path, default=None, help="JSON file of the rows (default: print only)")
    a = p.parse_args(argv)

    def run() -> None:
        t0 = time.perf_counter()
        rows = place_difficulty(a.task, a.batches, a.scenes, a.seed, level1_on_points=not a.dense)
        def f(v):
            return "-" if v is None else f"{v:.3f}"
        for r in rows:
            print(f"{a.task}: expert at place levels < {r['k']}, random from there: {r['places']} places, "
                  f"credit {f(r['credit'])}, placed {f(r['placed'])}, mean shaped reward {f(r['mean_reward'])}")
        print(f"({time.perf_counter() - t0:.0f} s)")
        if a.out is not None:
            write_json(a.out, {"task": a.task, "batches": a.batches, "scenes": a.scenes, "seed": a.seed,
                               "level1_on_points": not a.dense, "rows": rows})
    return exit_code(p.prog, run)


if __name__ == "__main__":
    sys.exit(main())
