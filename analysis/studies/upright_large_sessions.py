"""Our z-d ``large`` realizations one by one beside the paper's mu and sigma (upright pegs on disks, issue 16
item 1): how many fail, the mixture that fits the paper's row, the odds of so few failures (:func:`summarise`).
Its script: ``python -m investigations.upright_large_sessions``."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from analysis.curves import failure_mixtures, finished_realizations, load_episodes
from analysis.realizations import run_config, table
from analysis.realizations import summary as realization_summary
from analysis.upright import LOWEST_RETURN, PAPER_SESSIONS, PAPER_ZD

THRESHOLD = 3.0
"""A realization whose last-window return is below this failed (the issue's line: ideal and large end near 3.9)."""


def sessions(folders: list[Path], variant: str, last: int = 1000) -> list[dict]:
    """One record per finished realization of ``variant`` in ``folders``: its folder, index, precision, mean
    return over the last ``last`` episodes and over the ``last`` under epsilon before its greedy phase (``None``
    without room for them), its :func:`second_grasp_misses`, wall hours, networks fitted at once and the return per episode.
    A realization index found twice is an error: the same seed run twice is one sample, not two."""
    out, seen = [], {}
    for folder in folders:
        folder = Path(folder)
        if not (folder / variant).is_dir():
            raise FileNotFoundError(f"{folder} has no {variant}/ (a results folder of hsa train upright --levels large)")
        done = finished_realizations(folder, variant)
        if not done:
            raise FileNotFoundError(f"{folder / variant} holds no finished realization")
        wide = load_episodes(folder, variant, column="return")
        if len(wide) < last:
            raise ValueError(f"{folder / variant} has {len(wide):,} episodes, fewer than --last {last:,}")
        for d in done:
            r = int(d.name[1:])
            if r in seen:
                raise ValueError(f"realization {r} is in both {seen[r]} and {folder}; keep one of them")
            seen[r] = folder
            ret = wide[r].to_numpy(np.float64)
            cfg = run_config(d)
            g = int(cfg["greedy_from"])
            summary = realization_summary(d)
            if summary.get("wall_s") is None:
                raise ValueError(f"{d / 'summary.json'} is damaged (no wall_s); delete {d} to run it again")
            out.append({"folder": str(folder), "realization": r, "precision": cfg["precision"],
                        "final": float(ret[-last:].mean()), "second_misses": second_grasp_misses(d, g),
                        "epsilon": float(ret[g - last:g].mean()) if last <= g <= len(ret) else None,
                        "hours": float(summary["wall_s"]) / 3600,
                        "fit_threads": int(summary.get("fit_threads") or 1), "returns": ret})
    return sorted(out, key=lambda s: s["realization"])


def second_grasp_misses(d: Path, greedy_from: int) -> float | None:
    """Grasps per greedy episode that took nothing with one peg already on a disk, from a realization's per-stage
    records (``reward_t*``, ``holding_t*`` of ``episodes.parquet``); ``None`` for runs recorded without them."""
    from analysis.upright import misses_by_placed
    ep = table(d, "episodes.parquet")
    tmax = sum(c.startswith("reward_t") for c in ep.columns)
    greedy = ep.iloc[greedy_from:]
    if not tmax or greedy.empty:
        return None
    hold = greedy[[f"holding_t{t}" for t in range(tmax)]].to_numpy()
    if (hold < 0).any():   # some greedy episodes were played before the records existed
        return None
    return misses_by_placed(greedy[[f"reward_t{t}" for t in range(tmax)]].to_numpy(), hold).get(1, 0.0)


def failure_odds(n: int, failed: int, rate: float) -> dict:
    """The chance of ``failed`` or fewer failures in ``n`` sessions at failure rate ``rate``, and the exact 95 %
    (Clopper-Pearson) interval of the rate given ``failed`` of ``n``.

    >>> r = failure_odds(10, 0, 0.3)
    >>> round(r["p_at_most"], 4), [round(x, 3) for x in r["rate_ci"]]
    (0.0282, [0.0, 0.308])
    """
    from scipy.stats import binom, binomtest
    ci = binomtest(failed, n).proportion_ci(0.95, method="exact")
    return {"n": n, "failed": failed, "rate": rate, "p_at_most": float(binom.cdf(failed, n, rate)),
            "rate_ci": [float(ci.low), float(ci.high)]}


def summarise(folders: list[Path], preset: str = "cpu", last: int = 1000, threshold: float = THRESHOLD) -> tuple:
    """``(sessions, result)``: the realizations (:func:`sessions`) and what they say against the paper (the
    failures, the mixture that fits the paper's mu and sigma, the odds of so few failures at its rate, a verdict)."""
    variant = f"standard-large-{preset}"
    got = sessions(folders, variant, last)
    finals = np.array([s["final"] for s in got])
    failed = [s for s in got if s["final"] < threshold]
    ok = finals[finals >= threshold]
    mu, sigma = PAPER_ZD["large"]
    mixture, odds = None, None
    if ok.size and ok.mean() > mu:
        rows = [r for r in failure_mixtures(mu, sigma, PAPER_SESSIONS, float(ok.mean()), LOWEST_RETURN) if r["possible"]]
        mixture = min(rows, key=lambda r: abs(r["sigma"] - sigma)) if rows else None
    if mixture is not None:
        odds = failure_odds(len(got), len(failed), mixture["failed"] / PAPER_SESSIONS)
    n = len(got)
    text = (f"{n} realizations of {variant}: {len(failed)} end below {threshold:g} over their last {last:,} episodes "
            f"(range {finals.min():.3f}-{finals.max():.3f}; mean {finals.mean():.3f}, std across realizations "
            f"{finals.std(ddof=1) if n > 1 else 0.0:.3f}), against the paper's mu {mu} and sigma {sigma} over "
            f"{PAPER_SESSIONS} sessions.")
    if mixture is not None:
        text += (f" The paper's mu and sigma fit {PAPER_SESSIONS - mixture['failed']} sessions ending at ours "
                 f"({ok.mean():.2f}) and {mixture['failed']} failing near {mixture['failure_return']:.2f} (sigma "
                 f"{mixture['sigma']:.2f}). Were ours to fail at that rate ({mixture['failed']} in {PAPER_SESSIONS}), "
                 f"{len(failed)} or fewer failures in {n} would have probability {odds['p_at_most']:.3f}; our failure "
                 f"rate's exact 95 % interval is {odds['rate_ci'][0]:.2f}-{odds['rate_ci'][1]:.2f}.")
    result = {"variant": variant, "last": last, "threshold": threshold, "paper": {"mu": mu, "sigma": sigma,
              "sessions": PAPER_SESSIONS}, "realizations": n, "failed": [s["realization"] for s in failed],
              "finals": {str(s["realization"]): s["final"] for s in got},
              "precision": {str(s["realization"]): s["precision"] for s in got},
              "epsilon": {str(s["realization"]): s["epsilon"] for s in got},
              "second_misses": {str(s["realization"]): s["second_misses"] for s in got},
              "mean": float(finals.mean()), "std": float(finals.std(ddof=1)) if n > 1 else 0.0,
              "success_mean": float(ok.mean()) if ok.size else None, "mixture": mixture, "odds": odds, "verdict": text}
    return got, result
