"""Judging: each claim's rule between ours and the paper's value (:func:`compare`), each row's status
(:func:`judge`: ``no run yet``, ``not reproducible here``, ``reproduced``, ``differs``; a finding of ours that the paper
does not state, a claim with ``beyond = true``, is ``holds beyond the paper`` or ``fails beyond the paper`` instead, so
that it never counts as a reproduced claim), and the whole report's rows, figures and counts (:func:`build`)."""
from __future__ import annotations

from pathlib import Path

from .claims import load_claims, load_figures
from .context import (CLAIMS, DATA, EXPERT_NOTE, FIGURES, SYMMETRY_NOTE, Context, Missing, NotHere, expert_seeded, fmt,
                      symmetry_augmented)
from .sources import SOURCES


STATUSES = ("reproduced", "differs", "not reproducible here", "no run yet", "holds beyond the paper",
            "fails beyond the paper")


def _flat(v) -> list:
    if isinstance(v, (list, tuple)):
        return [y for x in v for y in _flat(x)]
    return [v]


def _shape(v):
    return [_shape(x) for x in v] if isinstance(v, (list, tuple)) else None


def compare(rule: str, ours, paper, tol: float | None = None) -> tuple[bool, str]:
    """Whether ``ours`` meets ``rule`` against ``paper``, and the clause that says so.

    A scalar paper value is compared with every element of a list of ours.

    >>> compare("abs", 3.88, 3.91, 0.1)
    (True, '|ours - paper| = 0.03 <= 0.1')
    >>> compare("order", 1.65e12, 1e11)[0], compare("at_least", 53084160, 53000000)[0]
    (False, True)
    """
    if rule == "holds":
        ok = ours is paper or ours == paper
        return ok, "ours agrees with the paper's statement" if ok else "the paper's statement does not hold for ours"
    o, p = _flat(ours), _flat(paper)
    if len(p) == 1 and len(o) > 1:
        p = p * len(o)
    elif _shape(ours) != _shape(paper) and not (len(o) == len(p) == 1):
        return False, f"ours has {len(o)} values where the paper has {len(p)}"
    if any(isinstance(x, str) for x in o + p):
        ok = o == p
        return ok, "ours equals the paper's" if ok else \
            f"ours differs at {', '.join(str(k + 1) for k, (x, y) in enumerate(zip(o, p)) if x != y)}"
    if rule == "equal":
        t = 1e-9 if tol is None else tol
        ok = all(abs(x - y) <= t * max(1.0, abs(y)) for x, y in zip(o, p))
        return ok, "ours equals the paper's" if ok else "ours differs from the paper's value"
    if rule == "abs":
        d = max(abs(x - y) for x, y in zip(o, p))
        ok = d <= tol
        return ok, f"|ours - paper| = {d:.3g} {'<=' if ok else '>'} {tol:g}"
    if rule == "order":
        ratios = [x / y for x, y in zip(o, p)]
        ok = all(0.1 < r < 10 for r in ratios)
        return ok, f"ours / paper = {', '.join(f'{r:.3g}' for r in ratios)}, {'within' if ok else 'not within'} a factor of 10"
    if rule == "at_least":
        ok = all(x >= y for x, y in zip(o, p))
        return ok, f"ours {'>=' if ok else '<'} the paper's"
    raise ValueError(f"unknown rule {rule!r}")


def judge(claim: dict, ctx: Context) -> dict:
    """One row: the claim, ours from its source, the status by the rules in the module doc."""
    fn = SOURCES[claim["source"]]
    paper_text = claim.get("paper_text") or fmt(claim["paper"])
    row = {"id": claim["id"], "group": claim["group"], "section": claim["section"], "statement": claim["statement"],
           "paper": claim["paper"],
           "paper_text": paper_text + (f" {claim['unit']}" if claim.get("unit") and not claim.get("paper_text") else ""),
           "rule": claim["rule"], "tol": claim.get("tol"), "needs": claim.get("needs"),
           "ours": None, "ours_text": "-", "evidence": [], "command": ""}
    try:
        ours = fn(ctx, **claim.get("args", {}))
    except NotHere as e:
        needs = f"; it needs {claim['needs']}" if claim.get("needs") else ""
        return {**row, "status": "not reproducible here", "reason": e.reason + needs, "command": e.command or "-"}
    except Missing as e:
        return {**row, "status": "no run yet", "ours_text": "no run yet", "reason": e.reason, "command": e.command or "-"}
    row.update(ours=ours.value, ours_text=ours.text, evidence=list(ours.evidence), command=ours.command)
    if expert_seeded(ours.evidence):   # never presented as the paper's protocol
        ours.note = EXPERT_NOTE + (f"; {ours.note}" if ours.note else "")
    group = symmetry_augmented(ours.evidence)
    if group:
        ours.note = SYMMETRY_NOTE.format(group) + (f"; {ours.note}" if ours.note else "")
    note = f" ({ours.note})" if ours.note else ""
    if claim.get("needs"):
        return {**row, "status": "not reproducible here",
                "reason": f"it needs {claim['needs']}" + (f"; ours: {ours.note}" if ours.note else "")}
    ok, why = compare(claim["rule"], ours.value, claim["paper"], claim.get("tol"))
    if claim.get("beyond"):
        return {**row, "status": f"{'holds' if ok else 'fails'} beyond the paper", "reason": why + note}
    return {**row, "status": "reproduced" if ok else "differs", "reason": why + note}


def build(claims_path: Path = CLAIMS, data: Path = DATA, sources: dict | None = None) -> dict:
    """Every claim's row, the figures, and the status counts.  ``sources`` may replace sources by name
    (tests)."""
    claims = load_claims(claims_path)
    ctx = Context(data, claims)
    saved = dict(SOURCES)
    try:
        if sources:
            SOURCES.update(sources)
        rows = [judge(c, ctx) for c in claims]
    finally:
        SOURCES.clear()
        SOURCES.update(saved)
    counts = {s: sum(r["status"] == s for r in rows) for s in STATUSES}
    return {"claims": ctx.rel(Path(claims_path)), "data": ctx.rel(Path(data)), "rows": rows, "counts": counts,
            "figures": _figures(ctx, claims_path)}


def _figures(ctx: Context, claims_path: Path) -> list[dict]:
    out = []
    for f in load_figures(claims_path):
        path = FIGURES / f["path"]
        rec = f.get("records")
        if rec is None:
            records = "drawn without run records"
        elif ctx.runs(rec).is_dir() and any(ctx.runs(rec).iterdir()):
            records = f"drawn from the records in {ctx.rel(ctx.runs(rec))}/"
        else:
            records = (f"its records are not in {ctx.rel(ctx.runs(rec))}/ yet, so the rows above do not use this picture"
                       if path.exists() else f"not drawn yet: no records in {ctx.rel(ctx.runs(rec))}/")
        out.append({"path": str(path), "rel": ctx.rel(path), "exists": path.exists(), "caption": f["caption"],
                    "records": records, "command": f["command"]})
    return out
