"""Paper figure "HSA applied to grasping in the bottles on coasters domain": what each of the 4 levels sees.

Row 1: one grasp stage of the scripted expert in our world (scene, the level 1-4 images with the
blue sampling region d and the red chosen cell, or at level 4 the chosen grasp angle and the hand;
then the hand-contents image of the grasp); row 2: the place stage that follows (level 4 chooses
one of the 3 place hand rotations).  The default seed's scene has one lying and one upright bottle.

    .venv/bin/python paper_figs/bottles_sense_images.py   # writes paper_figs/out/bottles_sense_images.png

Options: ``--out DIR`` (default paper_figs/), ``--seed S``, ``--levels PRESET`` (bottles, bottles404),
``--stage grasp|place`` (the first row's stage), ``--set-size N`` (bottles in the object set, default 1000).
"""
from __future__ import annotations

import sys
from pathlib import Path

DEFAULT_SEED = 2
"""A scene with one lying bottle (grasped first) and one upright bottle; the expert's grasp and place both succeed."""


def main(argv: list[str] | None = None) -> dict:
    import matplotlib
    matplotlib.use("Agg")
    from analysis.results import write_figure
    from analysis.scripts import parser
    from hsa_full.bottles.config import BottlesConfig
    from hsa_full.bottles.draw import levels_figure

    ap = parser("paper_figs.bottles_sense_images", __doc__)
    ap.add_argument("--out", type=Path, default=Path(__file__).parent / "out", help="folder of the figure (default: paper_figs/out/)")
    ap.add_argument("--seed", type=int, default=DEFAULT_SEED, help=f"scene seed (default {DEFAULT_SEED})")
    ap.add_argument("--levels", default="bottles", help="HSA preset: bottles (default) or bottles404")
    ap.add_argument("--stage", default="grasp", choices=("grasp", "place"), help="stage of the first row")
    ap.add_argument("--set-size", type=int, default=1000, help="bottles in the generated object set (default 1000)")
    a = ap.parse_args(argv)
    try:
        fig, info = levels_figure(a.levels, seed=a.seed, world=BottlesConfig(set_size=a.set_size), stage=a.stage)
    except ValueError as e:
        ap.error(str(e))
    info["path"] = str(write_figure(fig, Path(a.out) / "bottles_sense_images.png"))
    print(f"wrote {info['path']} (preset {info['levels']}, seed {info['seed']}, bottles {info['bottles']})")
    for r in info["rows"]:
        cells = ", ".join("(" + ", ".join(f"{v * 100:.2f}" for v in p) + ")" for p in r["positions"])
        pick = (f"grasp angle {r['angle_deg']:+.1f} deg" if r["stage"] == "grasp"
                else f"place rotation {r['rotation']} ({r['rotation_name']})")
        print(f"  t={r['t']} {r['stage']}: actions {r['actions']}, cells {cells} cm, {pick}, reward {r['reward']:+.0f}")
    return info


if __name__ == "__main__":
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    main()
