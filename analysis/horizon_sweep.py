"""The horizon sweep of ``hsa verify``: where Q*-irrelevance holds and breaks over ``(m, n, tmax)``, as
a table (markdown and JSON), a figure and a terminal summary (the verdicts: :mod:`hsa_theory.horizon`).

>>> from hsa_theory.horizon import sweep_horizon
>>> rows = sweep_horizon([4], [1], [4, 5])
>>> print(table(rows).splitlines()[-1])
| full | 4 | 1 | 5 | | NO | NO | yes | 801 | 1 | 1 | 0 | 13.53% | exhaustive |
>>> print(summary(rows).splitlines()[1])
full  m=4 n=1 (paper tmax 2): holds at tmax 4; breaks at 5 (801 classes)
"""
from __future__ import annotations

from pathlib import Path

from .results import markdown_table, prepare_results_dir, versions, write_figure, write_json, write_text

COLUMNS = ["sensor", "m", "n", "tmax", "paper_horizon", "q_star_irrelevant", "a_star_irrelevant",
           "pi_star_irrelevant", "observation_classes", "epsilon_q", "epsilon_v", "epsilon_pi", "violating_share",
           "method"]
"""Table columns (the rows' keys, their counterexamples aside); timings go to ``config.json`` only, so the
same sweep gives the same table byte for byte."""
HEAD = {"paper_horizon": "tmax = 2n", "q_star_irrelevant": "Q*-irrelevant", "a_star_irrelevant": "a*-irrelevant",
        "pi_star_irrelevant": "pi*-irrelevant", "observation_classes": "classes",
        "violating_share": "states in Q*-violating classes"}
_YES = {True: "yes", False: "NO"}


def _cell(c: str, v) -> str:
    if c == "paper_horizon":
        return "paper" if v else ""
    if isinstance(v, bool):
        return _YES[v]
    if c == "violating_share":
        return f"{v:.2%}"
    return f"{v:,}" if isinstance(v, int) else str(v)


def table(rows: list[dict]) -> str:
    """The sweep as a markdown table, one row per grid and abstraction."""
    shown = [{HEAD.get(c, c): _cell(c, r[c]) for c in COLUMNS} for r in rows]
    return markdown_table(shown, [HEAD.get(c, c) for c in COLUMNS]).replace("|  |", "| |")


def _named(b: dict) -> str:
    """One line naming a first break's Q*-counterexample: the action, its two Q*, the two states' V* and the
    pegs each has left to grasp."""
    ce = b["counterexample"]
    if not ce:
        return ""
    s1, s2 = ce["states"]
    at = f"octant {ce['action']}" if "action" in ce else ce["encoding"]
    return (f"{at}: Q* {ce['q_star_at_action'][0]} vs {ce['q_star_at_action'][1]} at t = {s1['t']}, level "
            f"{s1['level']}, hand {'full' if s1['holding'] else 'empty'}; V* {s1['v_star']} vs {s2['v_star']}, "
            f"pegs left {b['pegs_left'][0]} vs {b['pegs_left'][1]}")


def summary(rows: list[dict]) -> str:
    """Per abstraction and ``(m, n)``: up to which ``tmax`` it holds, and the first that breaks it."""
    from hsa_theory.horizon import first_breaks
    gamma = next((f" at gamma {r['gamma']}" for r in rows if "gamma" in r), "")
    lines = [f"where Q*-irrelevance holds over the horizon{gamma} (exact; --json for every verdict):"]
    for b in first_breaks(rows):
        held = "holds at no tmax swept" if b["holds_up_to"] is None else \
            f"holds at tmax {_span(b['tmax'], b['holds_up_to'])}"
        broke = "never breaks" if b["first_break"] is None else f"breaks at {b['first_break']}"
        classes = next((r["observation_classes"] for r in rows if (r["sensor"], r["m"], r["n"], r["tmax"])
                        == (b["sensor"], b["m"], b["n"], b["first_break"])), None)
        lines.append(f"{b['sensor']}  m={b['m']} n={b['n']} (paper tmax {b['paper_tmax']}): {held}; {broke}"
                     + (f" ({classes:,} classes)" if classes is not None else ""))
    return "\n".join(lines)


def _span(ts: list[int], upto: int) -> str:
    held = [t for t in ts if t <= upto]
    return str(held[0]) if len(held) == 1 else f"{held[0]}..{held[-1]}"


def figure(rows: list[dict]):
    """Left: per abstraction and ``(m, n)``, a strip over ``tmax``, green where Q*-irrelevance holds and red
    where it breaks, the paper's ``tmax = 2n`` outlined and the first break named.  Right: the smallest
    counterexample at the first break of the smallest grid that breaks, drawn (the two states' pictures)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    from hsa_theory.horizon import first_breaks
    breaks = first_breaks(rows)
    ts = sorted({r["tmax"] for r in rows})
    drawn = next((b for b in breaks if b["counterexample"]), None)
    fig, axes = plt.subplots(1, 2 if drawn else 1, figsize=(13 if drawn else 8, 1.2 + 0.45 * len(breaks)),
                             squeeze=False, gridspec_kw={"width_ratios": [3, 2] if drawn else [1]})
    ax = axes[0][0]
    for y, b in enumerate(breaks):
        for r in (r for r in rows if (r["sensor"], r["m"], r["n"]) == (b["sensor"], b["m"], b["n"])):
            x = ts.index(r["tmax"])
            ax.add_patch(Rectangle((x - 0.45, y - 0.4), 0.9, 0.8, color="tab:green" if r["q_star_irrelevant"] else "tab:red",
                                   alpha=0.8, lw=0))
            if r["paper_horizon"]:
                ax.add_patch(Rectangle((x - 0.45, y - 0.4), 0.9, 0.8, fill=False, lw=2, ec="k"))
        if b["first_break"] is not None:
            ax.text(len(ts) - 0.4, y, f"first break tmax = {b['first_break']}: {_named(b)}",
                    va="center", fontsize=6.5)
    ax.set_xlim(-0.6, len(ts) - 0.5 + (9 if any(b["first_break"] for b in breaks) else 0))
    ax.set_ylim(len(breaks) - 0.5, -0.5)
    ax.set_xticks(range(len(ts)), [str(t) for t in ts])
    ax.set_yticks(range(len(breaks)), [f"{b['sensor']} m={b['m']} n={b['n']}" for b in breaks], fontsize=8)
    ax.set_xlabel("tmax (overt stages per episode); outlined: the paper's tmax = 2n")
    ax.set_title("Q*-irrelevance over the horizon: green holds, red breaks", fontsize=10)
    for s in ax.spines.values():
        s.set_visible(False)
    if drawn:
        ce, tx = drawn["counterexample"], axes[0][1]
        tx.axis("off")
        text = "\n\n".join(f"state {k} (V* = {s['v_star']}):\n{s['picture']}" for k, s in enumerate(ce["states"], 1))
        tx.text(0, 1, f"{drawn['sensor']} m={drawn['m']} n={drawn['n']}, tmax = {drawn['first_break']}: one class, "
                      f"two states\n{_named(drawn)}\n(P peg, o disk, @ peg on a disk)\n\n{text}",
                family="monospace", fontsize=7, va="top")
    fig.tight_layout()
    return fig


def document(rows: list[dict], command: str) -> dict:
    """What ``horizon.json`` holds: the command, the rows (counterexamples aside) and the first breaks with
    their counterexamples."""
    from hsa_theory.horizon import first_breaks
    return {"command": command, "rows": [{k: v for k, v in r.items() if k != "counterexample"} for r in rows],
            "first_breaks": first_breaks(rows)}


def write(rows: list[dict], out: Path, config: dict) -> dict[str, Path]:
    """Write ``horizon.md``, ``horizon.json``, ``horizon.png`` and ``config.json`` into ``out``, atomically
    (file by file)."""
    out = prepare_results_dir(Path(out))
    md = ("# Q*-irrelevance over the horizon\n\nRegenerate: `" + config["command"] + "`. Exact verdicts (class "
          "readings); `tmax = 2n` is the paper's horizon. The first tmax that breaks each grid, with its smallest "
          "counterexample, is in `horizon.json` and drawn in `horizon.png`.\n\n" + summary(rows).split("\n", 1)[1]
          .replace("\n", "  \n") + "\n\n" + table(rows) + "\n")
    paths = {"md": write_text(out / "horizon.md", md),
             "json": write_json(out / "horizon.json", document(rows, config["command"])),
             "png": write_figure(figure(rows), out / "horizon.png")}
    paths["config"] = write_json(out / "config.json", {**config, "versions": versions()})
    return paths
