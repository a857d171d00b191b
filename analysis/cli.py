"""The ``hsa`` command line.  Each subcommand has ``--help``; most have ``--json``.

Bad input ends with one line on stderr naming the problem and exit status 2, before anything is
written.  Set ``HSA_DEBUG=1`` to see the traceback instead.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path
from typing import Callable


class _Parser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors are a single line."""

    def error(self, message: str):  # noqa: D102 - argparse API
        self.exit(2, f"{self.prog}: error: {message}\n")


def _emit(result, as_json: bool, text: Callable[[object], str]) -> None:
    from analysis.results import jsonable
    print(json.dumps(result, indent=2, default=jsonable) if as_json else text(result))


# --------------------------------------------------------------------------------- theory commands
def _cmd_counts(a) -> None:
    from hsa_theory.counts import counts, format_counts
    _emit(counts(a.m, a.n, method=a.method), a.json, format_counts)


def _cmd_verify(a) -> None:
    from hsa_theory.grid import Grid
    from hsa_theory.verify import choose_method, decision_records, format_verdict, verify
    grid = Grid(a.m, a.n)
    method = choose_method(grid, a.method)
    records = decision_records(grid, method)  # shared by every sensor asked for
    out = [verify(a.m, a.n, s, method=method, records=records) for s in dict.fromkeys(a.sensor)]
    _emit(out[0] if len(out) == 1 else out, a.json,
          lambda r: "\n\n".join(format_verdict(x) for x in (r if isinstance(r, list) else [r])))


def _cmd_design(a) -> None:
    from hsa_full.design import design, format_design, paper_examples
    if a.paper:
        _emit(paper_examples(), a.json, lambda rs: "\n\n".join(format_design(r) for r in rs))
        return
    r = design(workspace=a.workspace, precision=a.precision, samples=a.samples,
               orientations=a.orientations, largest_object=a.largest_object)
    _emit(r, a.json, format_design)


def _cmd_reproduce(a) -> None:
    from analysis.reproduce import reproduce
    preset = "paper" if a.paper else "quick"
    m = reproduce(a.out, preset=preset, jobs=a.jobs)
    _emit(m, a.json, lambda r: f"results in {a.out}/: " + ", ".join(
        f for s in r["steps"].values() for f in s["files"]))


def _floats(s: str) -> list[float]:
    try:
        v = [float(x) for x in s.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {s!r}") from None
    return v


def _ints(s: str) -> list[int]:
    try:
        v = [int(x) for x in s.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated integers, got {s!r}") from None
    return v


# ------------------------------------------------------------ continuous world (hsa_full; issue 4)
def _cmd_render(a) -> None:
    from hsa_full.config import WorldConfig
    from hsa_full.draw import render_levels_png
    from hsa_full.levels import preset
    levels = preset(a.preset, image_px=a.image_px)
    world = (WorldConfig.original() if a.original else WorldConfig()).with_settings(a.set)
    info = render_levels_png(a.out, levels, seed=a.seed, world=world)
    _emit(info, a.json, lambda r: f"wrote {r['path']}: preset {r['preset']}, seed {r['seed']}, "
                                  f"expert rewards grasp {r['rewards'][0]:+.0f}, place {r['rewards'][1]:+.0f}")


def _cmd_levels(a) -> None:
    from hsa_full.levels import describe, format_levels, preset
    _emit(describe(preset(a.preset, image_px=a.image_px)), a.json, format_levels)


def _add_full_commands(sub) -> None:
    presets = "HSA level list (default L123): L1, L12, L123, small, ideal, large, lookahead or deictic"
    r = sub.add_parser("render", help="picture of a scene and what each HSA level sees (PNG)")
    r.add_argument("--preset", default="L123", help=presets)
    r.add_argument("--seed", type=int, default=8, help="scene seed (default 8)")
    r.add_argument("--image-px", type=int, default=64, help="pixels per image side (default 64)")
    r.add_argument("--original", action="store_true", help="the authors' geometry (square footprints, ...)")
    r.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="change a world setting, e.g. peg_height=0.05,0.08 (repeatable)")
    r.add_argument("--out", default="results/levels.png", help="PNG to write (default results/levels.png)")
    r.add_argument("--json", action="store_true", help="machine-readable output")
    r.set_defaults(func=_cmd_render)
    v = sub.add_parser("levels", help="an HSA level list: z, d, grids, outputs per decision, reach")
    v.add_argument("--preset", default="L123", help=presets)
    v.add_argument("--image-px", type=int, default=64, help="pixels per image side (default 64)")
    v.add_argument("--json", action="store_true", help="machine-readable output")
    v.set_defaults(func=_cmd_levels)
# ----------------------------------------------------------------------- end of hsa_full section


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="hsa", description="hsa-toolkit: hierarchical spatial attention, exact and continuous.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    c = sub.add_parser("counts", help="state and action counts: the paper's formulas next to exact counts")
    c.add_argument("--m", type=int, default=16, help="grid side, a power of two (default 16)")
    c.add_argument("--n", type=int, default=3, help="number of pegs and of disks (default 3)")
    c.add_argument("--method", choices=["auto", "enumerate", "formula"], default="auto",
                   help="exact counts by enumeration, by the orbit-counting method, or auto (default)")
    c.add_argument("--json", action="store_true", help="machine-readable output")
    c.set_defaults(func=_cmd_counts)

    v = sub.add_parser("verify", help="decide Q*-, a*- and pi*-irrelevance of an HSA abstraction")
    v.add_argument("--m", type=int, default=4, help="grid side, a power of two (default 4)")
    v.add_argument("--n", type=int, default=2, help="number of pegs and of disks (default 2)")
    v.add_argument("--sensor", action="append", required=True,
                   choices=["full", "reduced", "faulty", "lookahead", "deictic"],
                   help="abstraction to check; repeat to check several from one solve")
    v.add_argument("--method", choices=["auto", "exhaustive", "symmetry"], default="auto",
                   help="enumerate every reachable state, reduce by symmetry, or auto (default)")
    v.add_argument("--json", action="store_true", help="machine-readable output")
    v.set_defaults(func=_cmd_verify)

    d = sub.add_parser("design", help="HSA parameter calculator (levels, d_i, z_i, actions per decision)")
    d.add_argument("--workspace", type=_floats, default=[0.36, 0.36, 0.36], help="workspace size x,y,z in m")
    d.add_argument("--precision", type=_floats, default=[0.005625], help="e.e. precision per axis in m")
    d.add_argument("--samples", type=_ints, default=[4],
                   help="samples per axis: one value for every level, or one per level")
    d.add_argument("--orientations", type=_ints, default=[],
                   help="orientation samples per orientation level, e.g. 60")
    d.add_argument("--largest-object", type=float, default=0.0, help="size of the largest object in m")
    d.add_argument("--paper", action="store_true", help="reproduce the paper's action counts")
    d.add_argument("--json", action="store_true", help="machine-readable output")
    d.set_defaults(func=_cmd_design)

    r = sub.add_parser("reproduce", help="regenerate the paper's counts, verdicts and curves into a folder")
    g = r.add_mutually_exclusive_group()
    g.add_argument("--quick", action="store_true", help="reduced protocols, a few minutes (default)")
    g.add_argument("--paper", action="store_true", help="the published protocols (hours)")
    r.add_argument("--out", type=Path, default=Path("results"), help="results folder (default results/)")
    r.add_argument("--jobs", type=int, default=2, help="worker processes for realizations (default 2)")
    r.add_argument("--json", action="store_true", help="print the manifest as JSON")
    r.set_defaults(func=_cmd_reproduce)

    _add_full_commands(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        args.func(args)
    except (ValueError, FileExistsError, FileNotFoundError) as e:
        if os.environ.get("HSA_DEBUG"):
            raise
        print(f"hsa {args.command}: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"hsa {args.command}: interrupted; finished results are kept", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
