"""Why lookahead HSA ends lower than standard HSA under the cpu preset (upright pegs on disks, issue 16 item 2):
each candidate cause's change against the kept lookahead runs and whether it separates (:func:`compare`).  Its
script: ``python -m investigations.upright_lookahead_causes``."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from analysis.curves import finished_realizations
from analysis.realizations import change, change_label, first_returns

STANDARD, LOOKAHEAD = "standard-L123", "lookahead-lookahead"
"""The kept 30,000-episode runs compared (variant folder names without their preset)."""


WINDOW = 1000


def _load(runs: Path, variant: str, episodes: int) -> dict:
    wide, cfg = first_returns(runs, variant, episodes)
    return {"variant": variant, "folder": str(runs), "wide": wide, "config": cfg}


def candidates(folder: Path, preset: str = "cpu") -> list[tuple[str, Path, str]]:
    """``(name, results folder, variant)`` for each subfolder of ``folder`` that holds one lookahead variant with a
    finished realization, sorted by name (a subfolder without one is skipped: a run still going)."""
    if not Path(folder).is_dir():
        raise FileNotFoundError(f"{folder} is not a folder of candidate runs")
    found = []
    for sub in sorted(p for p in Path(folder).iterdir() if p.is_dir()):
        variants = [v.name for v in sub.iterdir() if v.is_dir() and v.name.startswith("lookahead-")
                    and v.name.endswith(f"-{preset}") and finished_realizations(sub, v.name)]
        if len(variants) > 1:
            raise ValueError(f"{sub} holds {len(variants)} lookahead configurations ({', '.join(variants)}); "
                             "keep one candidate per subfolder")
        if variants:
            found.append((sub.name, sub, variants[0]))
    if not found:
        raise FileNotFoundError(f"{folder} holds no finished lookahead candidate run")
    return found


def _window_means(wide, lo: int, hi: int) -> dict[int, float]:
    return {int(r): float(wide[r].to_numpy(np.float64)[lo:hi].mean()) for r in wide.columns}


def compare(runs: Path, cands: Path, episodes: int = 10_000, preset: str = "cpu", window: int = WINDOW) -> tuple[dict, dict]:
    """``(configurations, result)``: the kept standard and lookahead runs and every candidate over the first
    ``episodes`` episodes, the last window's numbers and the verdict, without writing anything."""
    if not 1 <= window <= episodes:
        raise ValueError(f"--episodes must be at least the window of {window:,} episodes, got {episodes:,}")
    got = {"standard": _load(runs, f"{STANDARD}-{preset}", episodes),
           "lookahead": _load(runs, f"{LOOKAHEAD}-{preset}", episodes)}
    base = got["lookahead"]["config"]
    for name, folder, variant in candidates(cands, preset):
        g = _load(folder, variant, episodes)
        g["change"] = change(g["config"], base)
        got[name] = g
    lo, hi = episodes - window, episodes
    means = {k: _window_means(g["wide"], lo, hi) for k, g in got.items()}
    controls = {got[k]["config"]["precision"]: k for k in got
                if k not in ("standard", "lookahead") and set(got[k]["change"]) == {"precision"}}
    noise = float(np.std(list(means["lookahead"].values()), ddof=1)) if len(means["lookahead"]) > 1 else None
    rows, out = [], {}
    for k, g in got.items():
        reals = sorted(means[k])
        m = float(np.mean([means[k][r] for r in reals]))
        row = {"configuration": k, "change": change_label(g.get("change", {})) if k not in ("standard", "lookahead")
               else f"kept cpu run ({g['config']['precision']})", "realizations": len(reals),
               f"return {lo:,}-{hi - 1:,}": f"{m:.3f}", "against": "", "change in return": "", "gap closed": ""}
        rec = {"variant": g["variant"], "folder": g["folder"], "realizations": reals, "mean": m,
               "per_realization": {str(r): means[k][r] for r in reals},
               "change": {f: list(v) for f, v in g.get("change", {}).items()}}
        if k not in ("standard", "lookahead"):
            ref = controls.get(g["config"]["precision"])
            ref = "lookahead" if ref in (None, k) else ref
            shared = [r for r in reals if r in means[ref] and r in means["standard"]]
            if not shared:
                raise ValueError(f"candidate {k} has realizations {reals}; none of them is in {ref} and standard")
            delta = float(np.mean([means[k][r] - means[ref][r] for r in shared]))
            gap = float(np.mean([means["standard"][r] - means[ref][r] for r in shared]))
            closed = delta / gap if gap > 0 else None
            separates = (noise is not None and delta > 2 * noise and closed is not None and closed >= 0.5)
            rec.update(reference=ref, shared=shared, delta=delta, gap=gap, closed=closed, separates=separates)
            row.update({"against": ref, "change in return": f"{delta:+.3f}",
                        "gap closed": "n/a" if closed is None else f"{100 * closed:.0f} %"})
        rows.append(row)
        out[k] = rec
    gap_all = out["standard"]["mean"] - out["lookahead"]["mean"]
    tested = [k for k in out if k not in ("standard", "lookahead")]
    causes = [k for k in tested if out[k]["separates"] and k not in controls.values()]
    verdict = (f"Episodes {lo:,}-{hi - 1:,}: standard {out['standard']['mean']:.3f}, lookahead "
               f"{out['lookahead']['mean']:.3f} (gap {gap_all:.3f}; lookahead's realizations spread "
               f"{'n/a' if noise is None else f'{noise:.3f}'} std). "
               + "; ".join(f"{k} ({change_label(got[k]['change'])}): {out[k]['mean']:.3f}, {out[k]['delta']:+.3f} against "
                           f"{out[k]['reference']}" + ("" if out[k]["closed"] is None
                                                       else f", {100 * out[k]['closed']:.0f} % of the gap")
                           for k in tested) + ". ")
    if causes:
        verdict += ("Separates (change above twice the seed spread, at least half the gap): "
                    + ", ".join(f"{k} ({change_label(got[k]['change'])})" for k in causes) + ".")
    else:
        verdict += "No candidate separates (change above twice the seed spread and at least half the gap)."
    result = {"episodes": episodes, "window": [lo, hi], "seed_spread": noise, "gap": gap_all,
              "configurations": out, "causes": causes, "verdict": verdict}
    return got, dict(result, rows=rows)
