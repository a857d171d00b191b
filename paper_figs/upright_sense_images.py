"""Paper figure "Upright pegs on disks" (right half): the images levels 1, 2 and 3 see, from our world.

The paper's panels show one grasp; ours show a grasp stage and a place stage of the ideal (L123)
level list, with the blue sampling region d and the red selected cell, chosen by the scripted expert.

    .venv/bin/python paper_figs/upright_sense_images.py      # writes paper_figs/out/upright_sense_images.png
"""
from __future__ import annotations

from pathlib import Path

from analysis.results import write_figure
from analysis.scripts import parser
from hsa_full.upright.draw import levels_figure


def main(argv: list[str] | None = None) -> dict:
    ap = parser("paper_figs.upright_sense_images", __doc__)
    ap.add_argument("--preset", default="L123")
    ap.add_argument("--seed", type=int, default=8)
    ap.add_argument("--out", default=str(Path(__file__).parent / "out" / "upright_sense_images.png"))
    a = ap.parse_args(argv)
    fig, info = levels_figure(a.preset, seed=a.seed)
    info["path"] = str(write_figure(fig, Path(a.out)))
    print(f"wrote {info['path']} (preset {info['preset']}, seed {info['seed']}, expert rewards {info['rewards']})")
    return info


if __name__ == "__main__":
    main()
