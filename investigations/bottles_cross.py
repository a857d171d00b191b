"""The clutter cross-test and the novel-object test of the bottles runs: greedy play, training off (this script
plays trained networks: it needs the runs' weights, not only their records).

For every finished realization of the no-clutter and the clutter configuration, the final networks
play ``--scenes`` fresh scenes greedily (``analysis.upright.evaluate``: epsilon 0, nothing
learned, the same seeded scenes for every realization) in the world they were trained in, in
clutter (3 blocks), and on the held-out bottle family (``flask``). The paper's numbers: trained
without clutter and tested in clutter 1.24 bottles placed per episode, trained in clutter 1.55.

Run: ``python -m investigations.bottles_cross RUNS [--out DIR] [--preset cpu] [--variant NAME] [--scenes 500]
[--checkpoints]``. ``--variant`` tests the realizations of that variant folder of RUNS instead of the preset's two
(an arm of ``investigations.learning_arms``, e.g. ``standard-bottles-expert2000-d4-cpu``), trained in clutter if its
world settings have clutter. Writes ``bottles_cross.json``, the records that ``python -m paper_figs.bottles_table
RUNS --cross DIR/bottles_cross.json`` tabulates beside the paper. ``--checkpoints`` also tests the
unfinished realizations at their last checkpoint (a run's progress on the same scenes, mid-run); every
record names the weights it played (``weights``, ``trained_episodes``), so write those to another
``--out`` than the final tests'.
"""
from __future__ import annotations

import sys
from pathlib import Path

from analysis.realizations import configuration, configurations, run_config
from analysis.results import write_json
from analysis.scripts import exit_code, parser

TESTS = {"no clutter": [], "clutter": ["n_clutter=3"], "novel family": ["families=flask"]}
"""World settings added to (or replacing the clutter of) the trained world, per test."""


def tests_for(world_settings: list[str]) -> dict[str, list[str]]:
    """The world settings of each test for a run trained with ``world_settings``.

    >>> tests_for(["n_clutter=3"])["no clutter"], tests_for([])["clutter"]
    (['n_clutter=0'], ['n_clutter=3'])
    """
    base = [s for s in world_settings if not s.startswith(("n_clutter=", "families="))]
    trained_clutter = [s for s in world_settings if s.startswith("n_clutter=")]
    out = {"no clutter": base + ["n_clutter=0"], "clutter": base + ["n_clutter=3"],
           "novel family": base + trained_clutter + ["families=flask"]}
    return out


def trained_in(folder: Path) -> str:
    """``clutter`` or ``no clutter``: the world a variant folder's realizations were trained in (its first
    realization's world settings; ``ValueError`` for a folder without realizations)."""
    found = sorted(p for p in Path(folder).glob("r[0-9]*") if (p / "task.json").exists()) if Path(folder).is_dir() else []
    if not found:
        raise ValueError(f"{folder} is not a variant folder of realizations")
    n = [int(s.partition("=")[2]) for s in run_config(found[0])["world_settings"] if s.startswith("n_clutter=")]
    return "clutter" if n and n[-1] > 0 else "no clutter"


def cross(runs: Path, preset: str = "cpu", scenes: int = 500, seed: int = 12345,
          checkpoints: bool = False, variant: str | None = None) -> list[dict]:
    """One record per finished realization and test (the format of ``paper_figs.bottles_table --cross``);
    with ``checkpoints`` also per unfinished realization that has a checkpoint, played from it.  ``variant``: that
    variant folder's realizations instead of the preset's two configurations."""
    from analysis.upright import evaluate
    recs = []
    cfgs = configurations(runs, preset) if variant is None else [
        configuration(runs, trained_in(Path(runs) / variant), variant)]
    for cfg in cfgs:
        label = cfg["configuration"]
        for r in cfg["runs"]:
            folder = Path(runs) / cfg["variant"] / r["run"]
            if not (r["finished"] or checkpoints and (folder / "checkpoint.npz").exists()):
                continue
            for tested, ws in tests_for(list(run_config(folder)["world_settings"])).items():
                e = evaluate(folder, scenes=scenes, seed=seed, world_settings=ws)
                recs.append({"trained": label, "tested": tested, "realization": int(folder.name[1:]),
                             "placed_mean": e["placed_mean"], "grasped_mean": e["grasped_mean"],
                             "return_mean": e["greedy_return_mean"], "episodes": e["scenes"],
                             "world_settings": ws, "folder": str(folder), "weights": e["weights"],
                             "trained_episodes": e["trained_episodes"], "tally": e.get("tally")})
                print(f"{label} r{folder.name[1:]} ({e['trained_episodes']:,} episodes) tested {tested}: placed "
                      f"{e['placed_mean']:.3f}, grasped {e['grasped_mean']:.3f}, return {e['greedy_return_mean']:.3f} "
                      f"({e['scenes']} scenes)")
    return recs


def main(argv: list[str] | None = None) -> int:
    p = parser("investigations.bottles_cross", __doc__)
    p.add_argument("runs", type=Path, help="results folder of hsa train bottles")
    p.add_argument("--out", type=Path, default=None, help="where to write bottles_cross.json (default: RUNS)")
    p.add_argument("--preset", default="cpu", help="protocol preset of the runs (default cpu)")
    p.add_argument("--variant", default=None,
                   help="variant folder of RUNS to test (default: the preset's no-clutter and clutter folders)")
    p.add_argument("--scenes", type=int, default=500, help="greedy scenes per realization and test (default 500)")
    p.add_argument("--checkpoints", action="store_true",
                   help="also test unfinished realizations at their last checkpoint")
    a = p.parse_args(argv)
    return exit_code(p.prog, lambda: _cross(a))


def _cross(a) -> None:
    recs = cross(a.runs, a.preset, a.scenes, checkpoints=a.checkpoints, variant=a.variant)
    if not recs:
        raise ValueError(f"{a.runs}: no finished bottles realization to test"
                         + (" and no checkpoint" if a.checkpoints else ""))
    print(f"wrote {write_json((a.out or a.runs) / 'bottles_cross.json', recs)}")

if __name__ == "__main__":
    sys.exit(main())
