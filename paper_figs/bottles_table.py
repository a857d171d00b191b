"""Bottles on coasters, our runs beside the paper's numbers: per configuration (no clutter, clutter)
the realizations finished, the greedy-phase means of bottles grasped and placed and of the return
(per realization, and mean +- std across them), wall hours per realization with the load average
and where the time went; the clutter cross-test; the action counts of the level presets.

The paper gives the learning curves as figures only, so, as the authors' MATLAB script prints, our
numbers are means over the greedy episodes (``episode >= greedy_from``).  Its cross-test numbers:
trained without clutter and tested in clutter 1.24 bottles placed, trained (and tested) in clutter
1.55; the 1.55 is set beside the greedy phase of our clutter runs, and beside any cross-test
records given with ``--cross FILE.json``: a JSON list of ``{"trained": "no clutter" | "clutter",
"tested": "clutter" | "no clutter" | "novel family", "realization": int, "placed_mean": float,
"grasped_mean": float, "return_mean": float, "episodes": int}``, one per realization and test.

Every number comes from the runs' files, the cross-test file or :mod:`hsa_full.core.levels` and
:mod:`hsa_full.agents.config`, except the paper's, kept in :data:`PAPER`.

Run: ``python -m paper_figs.bottles_table RUNS [--out DIR] [--preset cpu] [--cross FILE.json]``.
Writes ``bottles_table.md`` and ``.json``.
"""
from __future__ import annotations

import sys
from pathlib import Path

from analysis.bottles import cross_groups, read_cross, realization_ids
from analysis.realizations import METRICS, TIMERS, across, configurations, finished, status
from analysis.results import markdown_table, write_json, write_text
from analysis.upright import threads_text

from .bottles_curves import cli

PAPER = {
    "hours_per_realization": {"value": 8.12, "section": "Application Domains, Table simulationTimes: bottles on "
                              "coasters, mean of 10 or more simulations on an Intel Core i7 + NVIDIA GTX 1080"},
    "realizations": {"value": 10, "section": "Bottles on Coasters, Simulation Results, caption of Fig. "
                     "bottlesOnCoasters-simResult"},
    "clutter_blocks": {"value": 3, "section": "Bottles on Coasters, Simulation Results: 3 rectangular blocks, "
                       "sides 1 to 4 cm"},
    "placed_trained_no_clutter_tested_clutter": {"value": 1.24, "section": "Bottles on Coasters, Simulation Results"},
    "placed_trained_clutter_tested_clutter": {"value": 1.55, "section": "Bottles on Coasters, Simulation Results"},
    "actions_used": {"value": 708, "section": "Bottles on Coasters (\"we use 708 to achieve redundancy\")"},
    "actions_needed": {"value": 404, "section": "Bottles on Coasters (\"HSA only needs 404 actions\")"},
    "actions_dqn_over": {"value": 53_000_000, "section": "Bottles on Coasters (DQN \"would need to evaluate over "
                         "53 million actions\")"},
}
"""The paper's numbers, each with the section it comes from."""


def paper_protocol() -> dict:
    """Episodes and greedy start of the authors' protocol (``hsa_full.agents.config`` preset ``paper``)."""
    from hsa_full.agents.config import preset
    p = preset("paper", domain="bottles")
    return {"n_episodes": p.n_episodes, "greedy_from": p.greedy_from}


def action_counts() -> dict:
    """Q-values per decision of the ``bottles`` levels (the authors' code), of the non-redundant ``bottles404``
    factorisation, and the leaf actions of a flat DQN at the final precision (= bottles404's leaves)."""
    from hsa_full.core.levels import level_preset
    used, needed = level_preset("bottles"), level_preset("bottles404")
    return {"used_grasp": used.outputs_per_decision, "used_place": used.outputs_per_place_decision,
            "needed_grasp": needed.outputs_per_decision, "needed_place": needed.outputs_per_place_decision,
            "dqn": needed.leaf_actions, "leaves_used": used.leaf_actions}


def tally_rows(recs: list[dict]) -> list[dict]:
    """Per (trained, tested): the world's test counts summed over realizations, as shares of the attempts.

    A grasp that held may still be ``too_low`` or ``from_coaster``; a failed one is counted once, by the first test
    it failed (``hsa_full.bottles.world.GRASP_TALLY``, ``PLACE_TALLY``).  The places tried while a bottle already
    stood on a coaster and those of bottles grasped lying get columns of their own (``PLACE_SPLIT_TALLY``; "-" in
    records that predate them).  Records without a tally are left out.
    """
    from hsa_full.bottles.world import GRASP_TALLY, PLACE_SPLIT_TALLY, PLACE_TALLY
    sums: dict = {}
    for r in recs:
        if r.get("tally"):
            key = (r["trained"], r["tested"])
            got = sums.setdefault(key, {"realizations": [], "grasp": dict.fromkeys(GRASP_TALLY, 0),
                                        "place": dict.fromkeys(PLACE_TALLY, 0)})
            got["realizations"].append(r["realization"])
            for h in ("grasp", "place"):
                for k, v in r["tally"][h].items():
                    got[h][k] = got[h].get(k, 0) + v
    rows = []
    for (trained, tested), g in sums.items():
        row = {"trained": trained, "tested": tested, "realizations": realization_ids(g["realizations"])}
        for h, names in (("grasp", GRASP_TALLY), ("place", PLACE_TALLY)):
            n = g[h]["attempts"]
            row[f"{h} attempts"] = f"{n:,}"
            row.update({f"{h}: {k}": f"{g[h][k] / n:.0%}" if n else "-" for k in names[1:]})
        for tried, won in zip(PLACE_SPLIT_TALLY[::2], PLACE_SPLIT_TALLY[1::2]):
            n2 = g["place"].get(tried, 0)
            row[f"{tried.split('_')[0]} places: attempts, placed"] = f"{n2:,}, {g['place'][won] / n2:.0%}" if n2 else "-"
        rows.append(row)
    return rows


def summarize(cfg: dict) -> dict:
    """The numbers of one configuration: greedy means per finished realization and across them, hours, time shares."""
    done = finished(cfg)
    hours = [r["wall_s"] / 3600 for r in done if r["wall_s"] is not None]
    return {"configuration": cfg["configuration"], "variant": cfg["variant"], "missing": cfg["missing"],
            "status": status(cfg) if cfg["runs"] else cfg["missing"], "finished": len(done), "realizations": len(cfg["runs"]),
            "n_clutter": sorted({r["n_clutter"] for r in cfg["runs"] if r["n_clutter"] is not None}),
            "n_episodes": sorted({r["n_episodes"] for r in cfg["runs"] if r["n_episodes"] is not None}),
            "greedy_from": sorted({r["greedy_from"] for r in cfg["runs"] if r["greedy_from"] is not None}),
            "greedy": {m: across([r["greedy"][m] for r in done]) for m in METRICS},
            "greedy_episodes": [r["greedy"]["episodes"] for r in done],
            "devices": sorted({f"{r['device']}, {threads_text(r)}" for r in done if r["device"]}),
            "hours": across(hours), "seconds_per_episode": across([r["wall_s"] / r["episodes_done"] for r in done
                                                                    if r["wall_s"] is not None and r["episodes_done"]]),
            "runs": cfg["runs"]}


def _pm(s: dict, f: str = "{:.3f}") -> str:
    if not s["n"]:
        return "none finished"
    return f.format(s["mean"]) + (f" +- {f.format(s['std'])}" if s["std"] is not None else " (one realization)")


def _list(values) -> str:
    return ", ".join(f"{v:,}" for v in values) or "-"


def _config_rows(cols: dict) -> list[dict]:
    """Rows of the per-configuration table; ``cols`` maps a configuration name to :func:`summarize`'s result."""
    rows = []
    def row(label, value):
        rows.append({"": label, **{n: value(s) for n, s in cols.items()}})
    row("variant folder", lambda s: s["variant"])
    row("realizations finished", lambda s: f"{s['finished']} of {s['realizations']}" if s["realizations"] else "not run yet")
    row("unfinished", lambda s: (s["status"].partition("unfinished: ")[2] or "-") if s["realizations"] else s["missing"])
    row("clutter blocks (task.json)", lambda s: _list(s["n_clutter"]))
    row("episodes per realization", lambda s: _list(s["n_episodes"]))
    row("greedy from episode", lambda s: _list(s["greedy_from"]))
    for m in METRICS:
        row(f"greedy {m}, mean +- std across realizations", lambda s, m=m: _pm(s["greedy"][m]))
    row("wall hours per realization", lambda s: _pm(s["hours"], "{:.2f}"))
    row("seconds per episode", lambda s: _pm(s["seconds_per_episode"], "{:.3f}"))
    return rows


def _run_rows(cols: dict) -> list[dict]:
    rows = []
    for s in cols.values():
        for r in s["runs"]:
            g, fr, load = r["greedy"], r["fractions"], r["load_1min"]
            rows.append({"configuration": s["configuration"], "run": r["run"],
                         "finished": "yes" if r["finished"] else "no",
                         "episodes": f"{r['episodes_done']:,}" + ("" if r["finished"] or not r["n_episodes"] else f" of {r['n_episodes']:,}"),
                         **{m: f"{g[m]:.3f}" if g and g[m] is not None else "-" for m in METRICS},
                         "greedy episodes": f"{g['episodes']:,}" if g else "-",
                         "wall h": f"{r['wall_s'] / 3600:.2f}" if r["wall_s"] is not None else "-",
                         "load 1 min (min-max, mean)": f"{load[0]:.1f}-{load[1]:.1f}, {load[2]:.1f}" if load else "-",
                         **{k: f"{fr[k]:.0%}" if fr else "-" for k in (*TIMERS, "other")}})
    return rows


def _cross_rows(groups: dict, clutter: dict) -> list[dict]:
    def fmt(g: dict | None, source: str, paper: str, trained: str, tested: str, why: str = "not run yet") -> dict:
        if g is None:
            return {"trained": trained, "tested": tested, "realizations": why, "episodes": "-",
                    "placed": why, "grasped": "-", "return": "-", "paper placed": paper, "source": source}
        return {"trained": trained, "tested": tested,
                "realizations": realization_ids(g["realizations"]),
                "episodes": _list(g["episodes"]), **{m: _pm(g[m]) for m in METRICS}, "paper placed": paper,
                "source": source}
    p124 = f"{PAPER['placed_trained_no_clutter_tested_clutter']['value']:.2f}"
    p155 = f"{PAPER['placed_trained_clutter_tested_clutter']['value']:.2f}"
    rows = [fmt(groups.get(("no clutter", "clutter")), "--cross", p124, "no clutter", "clutter")]
    if ("clutter", "clutter") in groups:
        rows.append(fmt(groups[("clutter", "clutter")], "--cross", p155, "clutter", "clutter"))
    g = clutter["greedy"]
    rows.append(fmt({"realizations": [r["realization"] for r in finished(clutter)],
                     "episodes": clutter["greedy_episodes"], **g} if g["placed"]["n"] else None,
                    "greedy phase of the clutter training runs", p155, "clutter", "clutter (greedy phase)",
                    "no finished realization" if clutter["realizations"] else "not run yet"))
    for k, v in groups.items():
        if k not in (("no clutter", "clutter"), ("clutter", "clutter")):
            rows.append(fmt(v, "--cross", "not in the paper", *k))
    return rows


def make(runs: Path, out: Path, preset: str = "cpu", cross: Path | None = None) -> dict:
    cfgs = configurations(runs, preset)
    if all(c["missing"] and not c["runs"] for c in cfgs):
        raise FileNotFoundError(f"no realizations of {' or '.join(c['variant'] for c in cfgs)} in {runs}")
    cross_recs = read_cross(cross) if cross is not None else None
    groups = cross_groups(cross_recs) if cross_recs else {}
    cols = {c["configuration"]: summarize(c) for c in cfgs}
    clutter = cols["clutter"]
    acts, proto = action_counts(), paper_protocol()

    fmt2 = "{:.2f}".format
    ph = PAPER["hours_per_realization"]["value"]
    paper_rows = [
        {"quantity": "wall hours per realization", "ours": " / ".join(f"{n}: {_pm(s['hours'], '{:.2f}')}" + (f" ({'; '.join(s['devices'])})" if s["devices"] else "")
                           for n, s in cols.items()),
         "paper": f"{fmt2(ph)} (i7 + GTX 1080, {proto['n_episodes']:,} episodes)",
         "section": PAPER["hours_per_realization"]["section"]},
        {"quantity": "seconds per episode (training included)",
         "ours": " / ".join(f"{n}: {_pm(s['seconds_per_episode'])}" for n, s in cols.items()),
         "paper": f"{ph * 3600 / proto['n_episodes']:.3f} (= {fmt2(ph)} h / {proto['n_episodes']:,})",
         "section": PAPER["hours_per_realization"]["section"]},
        {"quantity": "episodes per realization (greedy from)",
         "ours": " / ".join(f"{n}: {_list(s['n_episodes'])} ({_list(s['greedy_from'])})" for n, s in cols.items()),
         "paper": f"{proto['n_episodes']:,} ({proto['greedy_from']:,})",
         "section": "the authors' protocol, hsa_full.agents.config preset paper"},
        {"quantity": "realizations finished", "ours": " / ".join(f"{n}: {s['finished']}" for n, s in cols.items()),
         "paper": str(PAPER["realizations"]["value"]), "section": PAPER["realizations"]["section"]},
        {"quantity": "clutter blocks", "ours": _list(clutter["n_clutter"]), "paper": str(PAPER["clutter_blocks"]["value"]),
         "section": PAPER["clutter_blocks"]["section"]},
        {"quantity": "placed, trained and tested in clutter (greedy phase)", "ours": _pm(clutter["greedy"]["placed"]),
         "paper": fmt2(PAPER["placed_trained_clutter_tested_clutter"]["value"]),
         "section": PAPER["placed_trained_clutter_tested_clutter"]["section"]},
        {"quantity": "placed, trained without clutter, tested in clutter",
         "ours": _pm(groups[("no clutter", "clutter")]["placed"]) if ("no clutter", "clutter") in groups else "not run yet",
         "paper": fmt2(PAPER["placed_trained_no_clutter_tested_clutter"]["value"]),
         "section": PAPER["placed_trained_no_clutter_tested_clutter"]["section"]},
        {"quantity": "Q-values per decision used (levels bottles): grasp / place",
         "ours": f"{acts['used_grasp']:,} / {acts['used_place']:,}", "paper": f"{PAPER['actions_used']['value']:,} (grasp)",
         "section": PAPER["actions_used"]["section"]},
        {"quantity": "Q-values per decision needed (levels bottles404, 4 x 4 x 6): grasp / place",
         "ours": f"{acts['needed_grasp']:,} / {acts['needed_place']:,}", "paper": f"{PAPER['actions_needed']['value']:,}",
         "section": PAPER["actions_needed"]["section"]},
        {"quantity": "actions of a flat DQN at 3.75 mm and 60 orientations (bottles404 leaf actions)",
         "ours": f"{acts['dqn']:,}", "paper": f"over {PAPER['actions_dqn_over']['value']:,}",
         "section": PAPER["actions_dqn_over"]["section"]},
    ]
    text = ["Bottles on coasters: our runs beside the paper's numbers", "",
            f"Runs: {Path(runs)}, preset {preset}; greedy-phase means over episodes >= greedy_from of finished "
            "realizations; std is the sample std across realizations.", "",
            "## Per configuration", "", markdown_table(_config_rows(cols), [""] + list(cols)), "",
            "## Per realization (greedy means; wall hours; 1-minute load average at checkpoints; share of the wall time "
            "per activity from summary.json timers_s)", "",
            markdown_table(_run_rows(cols), ["configuration", "run", "finished", "episodes", *METRICS, "greedy episodes",
                                             "wall h", "load 1 min (min-max, mean)", *TIMERS, "other"]) if any(
                s["runs"] for s in cols.values()) else "no realizations", "",
            "## Beside the paper", "", markdown_table(paper_rows, ["quantity", "ours", "paper", "section"]), "",
            "## Clutter cross-test (bottles placed per episode, greedy, mean +- std across realizations)", "",
            f"Cross-test records: {cross if cross is not None else 'none given (--cross FILE.json)'}", "",
            markdown_table(_cross_rows(groups, clutter), ["trained", "tested", "realizations", "episodes", *METRICS,
                                                                "paper placed", "source"]), ""]
    tallies = tally_rows(cross_recs or [])
    if tallies:
        text += ["## What the greedy tests' grasps and places ran into (shares of the attempts, summed over "
                 "realizations; a failure counts once, at the first test it failed)", "",
                 markdown_table(tallies, list(tallies[0])), ""]
    for s in cols.values():
        if s["missing"]:
            text.append(f"- {s['configuration']}: {s['missing']}")
    md = "\n".join(text).rstrip() + "\n"
    out = Path(out)
    result = {"runs": str(runs), "preset": preset, "paper": PAPER, "paper_protocol": proto, "actions": acts,
              "configurations": cols, "cross": {"file": str(cross) if cross is not None else None,
                                                 "records": cross_recs, "groups": list(groups.values())},
              "files": ["bottles_table.md", "bottles_table.json"]}
    write_text(out / "bottles_table.md", md)
    write_json(out / "bottles_table.json", result)
    print(md)
    return result


def main(argv: list[str] | None = None) -> int:
    return cli(make, "paper_figs.bottles_table", __doc__, argv, segment=False, cross=True)


if __name__ == "__main__":
    sys.exit(main())
