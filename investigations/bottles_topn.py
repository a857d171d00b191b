"""Top-n sampling with unreachable poses: a bottles realization's greedy play against n, ranking by p and by Q,
and the paper's UR5 table beside ours (this script plays the trained networks: it needs the run's weights).

The arm is :class:`hsa_full.bottles.reach.Reach` with its defaults (a UR5-like reach from a base
behind the workspace, approach limits, 10 % random motion-planning failures); at each overt stage
the top ``n`` poses of :meth:`hsa_full.agents.agent.Agent.top_n` are tried in order and the first
reachable one is executed (:func:`analysis.bottles.topn_study`).  Every number is computed from the
run's weights, except the paper's, kept in :data:`analysis.bottles.PAPER_UR5` with their sections.

Run: ``python -m investigations.bottles_topn RUN_FOLDER --out DIR [--episodes 30] [--ns 1,10,50,200] [--seed 0]``.
Writes ``bottles_topn.md``, ``bottles_topn.json`` and ``bottles_topn.png`` (bottles placed per episode
and the fraction of stages with no reachable pose, against n, for both rankings).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from analysis.bottles import PAPER_UR5, topn_study
from analysis.results import markdown_table, write_figure, write_json, write_text
from analysis.scripts import exit_code, parser

FILES = ("bottles_topn.md", "bottles_topn.json", "bottles_topn.png")
RANK_LABELS = {"p": "ranked by p_L (the paper)", "q": "ranked by raw Q_l (the authors' code)"}


def _f(v, fmt: str = "{:.2f}") -> str:
    return "-" if v is None else fmt.format(v)


def _pm(s: dict) -> str:
    return "-" if s["mean"] is None else f"{s['mean']:.2f} +- {_f(s['std'])}"


def _rows(result: dict) -> list[dict]:
    return [{"ranking": c["rank"], "n": str(c["n"]),
             "grasp attempts": str(c["grasp_attempts"]), "grasp success": _f(c["grasp_success_rate"]),
             "place attempts": str(c["place_attempts"]), "place success": _f(c["place_success_rate"]),
             "grasped / episode": _pm(c["grasped"]), "placed / episode": _pm(c["placed"]),
             "task success": _f(c["task_success_rate"]),
             "stages with no reachable pose": _f(c["stage_failure_fraction"]),
             "grasp / place stages unreachable": f"{_f(c['grasp_stage_failure_fraction'])} / "
                                                 f"{_f(c['place_stage_failure_fraction'])}",
             "poses rejected (near, far, height, approach, planning)": ", ".join(
                 str(c["rejected_poses"][k]) for k in ("near", "far", "height", "approach", "planning")),
             "mean rank of the executed pose": _f(c["tried_index_mean"]),
             "mean p_L executed": _f(c["executed_p_mean"], "{:.3f}"),
             "seconds": _f(c["seconds"], "{:.1f}")}
            for c in result["configurations"]]


def figure(result: dict):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(10, 3.8))
    for rk in result["ranks"]:
        cs = sorted((c for c in result["configurations"] if c["rank"] == rk), key=lambda c: c["n"])
        ns = [c["n"] for c in cs]
        mean = [c["placed"]["mean"] for c in cs]
        se = [(c["placed"]["std"] or 0.0) / math.sqrt(c["episodes"]) for c in cs]
        a.errorbar(ns, mean, yerr=se, marker="o", capsize=3, label=RANK_LABELS[rk])
        b.plot(ns, [c["stage_failure_fraction"] for c in cs], marker="o", label=RANK_LABELS[rk])
    P = {k: v["value"] for k, v in PAPER_UR5.items()}
    a.errorbar([P["n"]], [P["placed_mean"]], yerr=[P["placed_std"] / math.sqrt(P["episodes"])], marker="*",
               markersize=12, color="k", linestyle="none", capsize=3, label=f"paper, UR5 ({P['episodes']} episodes)")
    for ax in (a, b):
        ax.set_xscale("log")
        ax.set_xlabel("n (poses kept per level)")
        ax.grid(alpha=0.3)
    a.set_ylabel(f"bottles placed per episode (t_max = {result['tmax']})")
    a.set_title(f"mean +- standard error, {result['episodes']} episodes", fontsize=9)
    b.set_ylabel("stages with no reachable pose")
    b.set_ylim(bottom=0)
    b.set_title("fraction of all overt stages", fontsize=9)
    a.legend(fontsize=8)
    fig.suptitle(f"Top-n sampling with unreachable poses: {Path(result['folder']).name}", fontsize=10)
    fig.tight_layout()
    return fig


def make(run: Path, out: Path, episodes: int = 30, ns=(1, 10, 50, 200), seed: int = 0) -> dict:
    result = topn_study(run, ns=ns, episodes=episodes, seed=seed)
    setting = result["ur5_setting"]
    reach = ", ".join(f"{k} = {v}" for k, v in result["reach"].items())
    rows = _rows(result)
    paper = [{"quantity": k, "value": str(v["value"]), "section": v["section"]} for k, v in PAPER_UR5.items()]
    text = ["# Top-n sampling with unreachable poses (bottles on coasters)", "",
            f"Run: {result['folder']} ({result['weights']}, {result['trained_episodes']:,} episodes trained, "
            f"levels {result['levels']}, trained with t_max = {result['trained_tmax']}); played with t_max = "
            f"{result['tmax']}, {result['episodes']} greedy episodes per (n, ranking) on the same scenes "
            f"(seed {result['seed']}).", "",
            f"Arm (hsa_full.bottles.reach.Reach): {reach}.", "",
            "## Against n", "",
            "Ranking p keeps the n best (parent, child) pairs by p_l at every level and tries them by p_L; ranking q "
            "keeps them by the level's raw Q_l and tries them by Q_L.  Sample std over episodes.", "",
            markdown_table(rows, list(rows[0])), "",
            f"## Beside the paper's UR5 table (ours: n = {setting['n']}, ranked by {setting['rank']})", "",
            markdown_table(result["ur5_table"], ["", "Grasp", "Place", "paper Grasp", "paper Place"]), "",
            "## The paper's numbers", "", markdown_table(paper, ["quantity", "value", "section"]), ""]
    md = "\n".join(text)
    out = Path(out)
    result = {**result, "files": list(FILES)}
    write_text(out / "bottles_topn.md", md)
    write_json(out / "bottles_topn.json", result)
    fig = figure(result)
    write_figure(fig, out / "bottles_topn.png")
    import matplotlib.pyplot as plt
    plt.close(fig)
    print(md)
    return result


def _ints(text: str) -> tuple[int, ...]:
    try:
        return tuple(int(x) for x in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected integers separated by commas, got {text!r}") from None


def main(argv: list[str] | None = None) -> int:
    p = parser("investigations.bottles_topn", __doc__)
    p.add_argument("run", type=Path, help="a bottles realization folder (task.json, weights.npz or checkpoint.npz)")
    p.add_argument("--out", type=Path, required=True, help="where to write the files")
    p.add_argument("--episodes", type=int, default=30,
                   help="greedy episodes per (n, ranking) (default 30, the paper's)")
    p.add_argument("--ns", type=_ints, default=(1, 10, 50, 200), help="values of n (default 1,10,50,200)")
    p.add_argument("--seed", type=int, default=0, help="seed of the scenes and of the planning failures (default 0)")
    a = p.parse_args(argv)
    return exit_code(p.prog, lambda: make(a.run, a.out, a.episodes, a.ns, a.seed))


if __name__ == "__main__":
    sys.exit(main())
