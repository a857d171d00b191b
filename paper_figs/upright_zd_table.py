"""Paper table "Varying standard HSA parameters z_xy and d_xy" (upright pegs on disks, L = 3):
small / ideal / large level sizes, and the mean and std of the return over the last 1,000
episodes of each realization, ours beside the paper's.  A row gives what each level list allows: the return of
the scripted expert (:func:`hsa_full.upright.expert.expert_returns`), which plans on the true scene at the lattice points
HSA reaches.

The paper's sigma (0.01 for "ideal", whose mean is 3.91) can only be a spread of per-session
means: returns are integers, so a per-episode std at a mean of 3.91 is at least 0.29.  The table
gives both: sigma across realizations (the paper's reading) and the pooled per-episode std, and
says whether the paper's ``large`` mu and sigma fit a few of its sessions failing (:func:`mixture_note`).
"ideal" is the L123 level list; its runs are ``standard-ideal-<preset>``, or ``standard-L123-<preset>``
when those do not exist.

Run: ``python -m paper_figs.upright_zd_table RUNS [--out DIR] [--preset cpu]``.
Writes ``upright_zd_table.md`` and ``.json``.
"""
from __future__ import annotations

import sys
from pathlib import Path

from analysis.curves import failure_mixtures
from analysis.results import markdown_table, write_json, write_text
from analysis.upright import LOWEST_RETURN, PAPER_SESSIONS, PAPER_ZD, curve
from hsa_full.upright.expert import expert_returns
from hsa_full.core.levels import level_preset

from ._upright import main as figure_main

COLUMNS = ("small", "ideal", "large")
EXPERT_SCENES = 500
"""Scenes on which the scripted expert plays each level list (the same scenes for all three)."""


def mixture_note(ours_large: float) -> tuple[str, list[dict]]:
    """Whether the paper's ``large`` mu and sigma fit ``k`` of its sessions failing and the rest ending at
    ours (:func:`analysis.curves.failure_mixtures`), as a sentence and the rows behind it."""
    mu, sigma = PAPER_ZD["large"]
    if ours_large <= mu:
        return f"Ours ({ours_large:.2f}) is not above the paper's large mu {mu}: no failed sessions are needed.", []
    rows = failure_mixtures(mu, sigma, PAPER_SESSIONS, ours_large, LOWEST_RETURN)
    best = min((r for r in rows if r["possible"]), key=lambda r: abs(r["sigma"] - sigma))
    others = ", ".join(f"{r['failed']} failed: f = {r['failure_return']:.2f}, sigma {r['sigma']:.2f}"
                       + ("" if r["possible"] else " (impossible: f < 0)")
                       for r in rows if abs(r["failed"] - best["failed"]) == 1)
    text = (f"Read as spreads across sessions, the paper's large mu {mu} and sigma {sigma} over "
            f"{PAPER_SESSIONS} sessions fit {PAPER_SESSIONS - best['failed']} sessions ending at ours "
            f"({ours_large:.2f}) and {best['failed']} failed ones ending near {best['failure_return']:.2f}: "
            f"sigma {best['sigma']:.2f} (neighbours: {others}).")
    return text, rows


def make(runs: Path, out: Path, preset: str = "cpu", segment: int = 1000) -> dict:
    rows, found = [], {}
    for name in COLUMNS:
        variant = f"standard-{name}-{preset}"
        if name == "ideal" and not (Path(runs) / variant).is_dir():
            variant = f"standard-L123-{preset}"
        try:
            found[name] = curve(runs, variant, segment)[1]
        except FileNotFoundError as e:  # tabulate what is finished, say what is not
            print(f"  {name}: not tabulated: {e}")
    if not found:
        raise FileNotFoundError(f"no finished realization of standard-small/ideal/large-{preset} in {runs}")
    for lv in range(3):
        for what in ("z", "d"):
            r = {"": f"level-{lv + 1}, {what}_xy (cm)"}
            for name in COLUMNS:
                size = getattr(level_preset(name).levels[lv], what)
                r[name] = f"{size[0] * 100:.2f}"
            rows.append(r)
    def ours(label: str, value) -> dict:
        return {"": label, **{n: value(found[n]) if n in found else "not finished" for n in COLUMNS}}

    fmt = "{:.2f}".format
    expert = {n: float(expert_returns(n, EXPERT_SCENES).mean()) for n in COLUMNS}
    rows.append({"": f"scripted expert on the true scene ({EXPERT_SCENES} scenes)", **{n: fmt(expert[n]) for n in COLUMNS}})
    rows.append(ours("mu return, ours", lambda f: fmt(f["final"]["mean"])))
    rows.append({"": "mu return, paper", **{n: fmt(PAPER_ZD[n][0]) for n in COLUMNS}})
    rows.append(ours("sigma across realizations, ours", lambda f: fmt(f["final"]["std"])))
    rows.append({"": "sigma, paper", **{n: fmt(PAPER_ZD[n][1]) for n in COLUMNS}})
    rows.append(ours("sigma per episode (pooled), ours", lambda f: fmt(f["pooled_std"])))
    rows.append(ours("realizations x last episodes, ours", lambda f: f"{f['realizations']} x {f['final']['episodes']}"))
    rows.append(ours("wall time per realization (h), ours", lambda f: fmt(f["hours_mean"])))
    table = markdown_table(rows, [""] + list(COLUMNS))
    note, mixtures = mixture_note(found["large"]["final"]["mean"]) if "large" in found else ("", [])
    out = Path(out)
    write_text(out / "upright_zd_table.md", "Varying z_xy and d_xy, standard HSA, L = 3 (upright pegs on disks)\n\n"
               + table + "\n" + (f"\n{note}\n" if note else ""))
    result = {"columns": {n: found.get(n) for n in COLUMNS}, "paper": PAPER_ZD, "large_mixtures": mixtures,
              "expert": {"scenes": EXPERT_SCENES, **expert},
              "files": ["upright_zd_table.md", "upright_zd_table.json"]}
    write_json(out / "upright_zd_table.json", result)
    print(table + (f"\n\n{note}" if note else ""))
    return result


def main(argv: list[str] | None = None) -> int:
    return figure_main(make, "paper_figs.upright_zd_table", __doc__, argv)


if __name__ == "__main__":
    sys.exit(main())
