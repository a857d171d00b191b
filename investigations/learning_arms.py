"""The learning arms of issue 48 at equal wall time on this machine: paper networks in bfloat16 or float32, expert
seeding, D4 augmentation (and any other arm run), per domain, against the issue's targets.

ROOT holds one folder per domain (``bottles``: no clutter; ``bottles-clutter``: trained in 3 clutter blocks,
``--clutter 3``; ``upright``: L123; ``sixdof-blocks``, ``sixdof-mugs``, ``sixdof-bottles``: 6-DoF pick-place of that
task), and in it one folder per arm, each a results folder of one variant (``ROOT/<domain>/<arm>/<variant>/r0000/...``),
as ``hsa train --out`` writes them; runs of another world than the domain folder's (a clutter run among the runs
without clutter, a mugs run among the blocks) are refused.  The kept cpu-preset runs of a domain join as the arm
``kept``: ``--kept DOMAIN=FOLDER`` names a results folder, and the variant read from it is the one the domain's cpu
preset names (``standard-bottles-cpu``, ``standard-bottles-n_clutter3-cpu``, ``standard-L123-cpu``,
``standard-sixdof-rewardsshaped-level1_on_pointstrue-taskblocks-cpu``).  Every realization is put on its own wall
clock (:func:`analysis.realizations.wall_hours`: the records' play and round seconds scaled to the recorded wall
time), so the hours carry the load they ran under (the table gives it).

The table gives per arm what it changed against the domain's cpu preset (precision aside: its own column), the
realizations, episodes, wall hours and load average per realization, the greedy mean of each realization's greedy
phase (``--last N``: its last N episodes; bottles: placed / grasped / return; upright: return; 6-DoF: placed /
grasped / return) beside the target and whether every realization met it, and the hours (and episodes) at which the
training policy's mean over realizations, in windows of ``--window`` episodes, first reached a few levels (bottles
placed 0.25 / 0.5 / 1; upright return 1 / 2 / 3; 6-DoF placed 0.05 / 0.1 / 0.25).  The targets: bottles placed >= 1.6
and grasped >= 1.9 within 2 h; bottles trained in clutter placed >= 1.5 within 2 h; upright L123 return >= 3.85
within 20 min; 6-DoF the UR5's task rate of the paper
(blocks 0.64, mugs 0.76, bottles 0.57) within 3 h, judged on held-out objects: a 6-DoF arm folder (or kept folder)
holding ``sixdof_eval.json`` (``python -m paper_figs.sixdof_table evaluate``'s records) gets its held-out task and
grasp rates and failure tally, matched to its realizations by variant and realization; without one its row says
"no held-out evaluation" and the target is not judged.  A bottles arm (or kept folder) without clutter holding
``bottles_cross.json`` (``python -m investigations.bottles_cross``'s records, or any list of ``read_cross`` records
with folders) gets its clutter cross-test: its networks played greedily in clutter, placed per episode against the
paper's 1.24, judged in a column of its own; without one the column says "not run".  The figure draws those curves per domain against wall hours
(top) and episodes (bottom; load differences do not hide sample efficiency there), the greedy result as a marker
(6-DoF: the held-out task rate as a star), the target and the budget.  Expert-seeded and symmetry-augmented arms
carry the report's labels.

Run: ``python -m investigations.learning_arms paper_figs/data/arms --kept bottles=paper_figs/data/bottles
--kept upright=paper_figs/data/upright --kept sixdof-blocks=paper_figs/data/sixdof --kept sixdof-mugs=paper_figs/data/sixdof [--out DIR] [--window 1000]
[--last N]``.  Writes ``learning_arms.png/.pdf/.md/.json`` into ``--out`` (default ``investigations/out/``).
"""
from __future__ import annotations

import sys
from pathlib import Path

from analysis.figures import save
from analysis.realizations import change_label, plus_minus
from analysis.results import markdown_table
from analysis.scripts import exit_code, parser
from analysis.studies.learning_arms import TARGETS, compare
from investigations import OUT, publish


def _kept(items: list[str]) -> dict[str, Path]:
    out = {}
    for item in items:
        domain, sep, folder = item.partition("=")
        if not sep or not domain or not folder:
            raise ValueError(f"--kept takes DOMAIN=FOLDER, got {item!r}")
        if domain in out:
            raise ValueError(f"--kept names the domain {domain} twice")
        out[domain] = Path(folder)
    return out


def _spread(v: list[float], f: str = ".2f") -> str:
    """``1.23`` for one value, ``1.23 (1.10-1.31)`` for several."""
    return format(v[0], f) if len(v) == 1 else f"{sum(v) / len(v):{f}} ({min(v):{f}}-{max(v):{f}})"


NO_CROSS = "not run"
"""What a bottles row's cross-test column says where its folder holds no cross-test of its variant."""


NO_TEST = "no held-out evaluation"
"""What a 6-DoF row says where its folder holds no evaluation records (its target is then not judged)."""


def _row(a: dict) -> dict:
    t = TARGETS[a["domain"]]
    g = a["greedy"]
    greedy = " / ".join(plus_minus(g[m]) for m in t.metrics + t.also)
    target = " and ".join(f"{m} >= {v:g}" for m, v in a["target"].items()) + f" within {t.budget_h * 60:g} min"
    diff = {k: tuple(v) for k, v in a["change"].items()}
    loads = [x for x in a["load_mean"] if x is not None]
    reach = lambda r: "not reached" if r is None else f"{r['hours']:.2f} h ({r['episodes']:,})"
    row = {"domain": a["domain"], "arm": a["arm"] + (f" ({a['label']})" if a["label"] else ""),
           "change against the cpu preset": change_label(diff), "precision": ", ".join(a["precision"]),
           "realizations": len(a["realizations"]), "episodes": f"{a['episodes']:,} (greedy {a['greedy_episodes']:,})",
           "wall h": _spread(a["wall_h"]), "load (mean, max)": (f"{_spread(loads)}, {max(a['load_max']):.1f}" if loads else "-"),
           f"greedy {' / '.join(t.metrics + t.also)}": greedy, "target": target}
    if t.task is not None:
        h = a["held_out"]
        row["held-out task / grasp rate (places / episodes)"] = NO_TEST if h is None else (
            f"{plus_minus(h['task'], '.3f')} / {plus_minus(h['grasp'])} ({sum(r['places'] for r in h['per_realization'])} / "
            f"{h['n_grasps']:,})")
    if t.cross is not None:
        c = a["cross"]
        n = sorted({p["scenes"] for p in c["per_realization"]}) if c else []
        row[f"cross-test: trained without clutter, placed in clutter (target {t.cross:g})"] = NO_CROSS if c is None else (
            f"{plus_minus(c['placed'])} ({n[0]:,}{f'-{n[-1]:,}' if len(n) > 1 else ''} scenes each): "
            + ("met" if c["met"] else "not met"))
    row["met"] = f"not judged ({NO_TEST})" if a["met"] is None else "yes" if a["met"] else f"no ({', '.join(a['short'])})"
    return {**row, **{f"{k} (h, episodes)": reach(v) for k, v in a["first_reached"].items()}}


def make(root: Path, out: Path, kept: dict[str, Path] | None = None, window: int = 1_000, last: int | None = None) -> dict:
    arms = compare(root, kept, window, last)
    greedy = "greedy phase" if last is None else f"last {last:,} episodes"
    md = [f"# The learning arms at equal wall time (issue 48)", "",
          f"Greedy: the mean of each realization's {greedy}, then over realizations (± their sample std). "
          f"Reached: the first {window:,}-episode window where the training policy's mean over realizations reached "
          "the level, at its mean wall hours (episodes done). Wall hours and load average as each run recorded "
          "them on this machine. 6-DoF: placed per episode is the task success; the target is judged on the "
          "held-out task rate of the greedy UR5-rule test of each realization's final networks "
          "(`python -m paper_figs.sixdof_table evaluate`, records in the arm's `sixdof_eval.json`). "
          "`python -m investigations.learning_arms`.", ""]
    for domain in sorted({a["domain"] for a in arms}):
        rows = [_row(a) for a in arms if a["domain"] == domain]
        md += [f"## {domain}", "", markdown_table(rows, [c for c in rows[0] if c != "domain"]), ""]
        tested = [a for a in arms if a["domain"] == domain and a.get("held_out")]
        if tested:
            md += ["Held-out failure tally, pooled over realizations (a failed attempt counts every condition it "
                   "failed, so the causes may add up to more than the failures):", "",
                   markdown_table([{"arm": a["arm"], "held-out tally": a["held_out"]["failures"]["text"]} for a in tested],
                                  ["arm", "held-out tally"]), ""]
    _figure(arms, out)
    return publish(out, "learning_arms", md, {"window": window, "last": last, "arms": arms})


def _figure(arms: list[dict], out: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    domains = sorted({a["domain"] for a in arms})
    fig, axes = plt.subplots(2, len(domains), figsize=(6.5 * len(domains), 10.5), squeeze=False)
    for j, domain in enumerate(domains):
        t = TARGETS[domain]
        names = sorted({a["arm"] for a in arms if a["domain"] == domain})   # colours distinct within a domain
        colour = {n: plt.get_cmap("tab10" if len(names) <= 10 else "tab20")(i) for i, n in enumerate(names)}
        drawn = t.metrics + t.drawn
        for a in (a for a in arms if a["domain"] == domain):
            c, p = a["curve"], a["greedy_point"]
            name = a["arm"] + (f" ({a['label']})" if a["label"] else "") + f", {len(a['realizations'])} real."
            for i, x in enumerate(("hours", "episodes")):
                ax = axes[i, j]
                for k, m in enumerate(drawn):
                    ax.plot(c[x], c[m], color=colour[a["arm"]], lw=1.4 if k == 0 else 0.9, ls="-" if k == 0 else "--",
                            label=f"{name}" if k == 0 else None)
                    ax.scatter([p[x]], [p[m]], color=colour[a["arm"]], marker="o" if k == 0 else "^", s=30, zorder=3)
                if a.get("held_out"):
                    ax.scatter([p[x]], [a["held_out"]["task"]["mean"]], color=colour[a["arm"]], marker="*", s=90,
                               zorder=4, edgecolors="k", linewidths=0.5)
        for i, x in enumerate(("hours", "episodes")):
            ax = axes[i, j]
            for k, (m, v) in enumerate(zip(t.metrics, t.at_least)):
                what = f"target {m} {v:g} (greedy)" if t.task is None else f"target: held-out task rate {v:g} (UR5)"
                ax.axhline(v, color="tab:green", ls=":" if k == 0 else "-.", lw=1.1, label=what)
            if x == "hours":
                ax.axvline(t.budget_h, color="0.3", ls="--", lw=1, label=f"budget {t.budget_h * 60:g} min")
            what = " (solid) and ".join(drawn) + (" (dashed)" if len(drawn) > 1 else "")
            marks = "greedy result as markers" + ("; held-out task rate as stars" if t.task else "")
            ax.set(xlabel="wall-clock hours (this machine, as recorded)" if x == "hours" else "episodes",
                   ylabel=f"{what} per episode", title=f"{domain}: training policy against {x}\n{marks}"
                   + (f"; budget {t.budget_h * 60:g} min dashed" if x == "hours" else ""))
            ax.title.set_fontsize(9)
            if i == 1:   # one legend per domain, under its lower panel, where it hides no curve
                ax.legend(fontsize=6, frameon=False, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=1)
    fig.suptitle(f"learning arms at equal wall time (issue 48): windows of the training policy, mean over realizations",
                 fontsize=10)
    fig.tight_layout()
    save(fig, out, "learning_arms")
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = parser("investigations.learning_arms", __doc__)
    p.add_argument("root", type=Path, help="folder of domain folders (bottles, bottles-clutter, upright, sixdof-<task>), "
                   "each of arm results folders")
    p.add_argument("--kept", action="append", default=[], metavar="DOMAIN=FOLDER",
                   help="results folder of a domain's kept cpu-preset runs (arm 'kept'); may be repeated")
    p.add_argument("--out", type=Path, default=OUT, help="where to write the figure and table (default: investigations/out/)")
    p.add_argument("--window", type=int, default=1_000, help="episodes per window of the curves (default 1000)")
    p.add_argument("--last", type=int, default=None,
                   help="last (greedy) episodes of the greedy result (default: each realization's greedy phase)")
    a = p.parse_args(argv)
    return exit_code(p.prog, lambda: make(a.root, a.out, _kept(a.kept), a.window, a.last))


if __name__ == "__main__":
    sys.exit(main())
