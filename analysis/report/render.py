"""Rendering: ``REPORT.md``, ``report.html`` (one offline page, the figures embedded as base64) and ``report.json``
written atomically into a results folder (:func:`write_report`).  Nothing depends on the clock, so the same
records give the same files byte for byte."""
from __future__ import annotations

import base64
import html
import os
import time
from pathlib import Path

from .context import CLAIMS, DATA, ROOT
from .judging import STATUSES, build


FILES = ("REPORT.md", "report.html", "report.json")


_RULE_TEXT = {
    "equal": "ours equals the paper's value (lists element by element)",
    "abs": "|ours - paper| <= the claim's tolerance",
    "order": "'on the order of 10^k': within a factor of 10 of 10^k",
    "at_least": "ours >= the paper's value ('over ...')",
    "holds": "the paper's statement (or its negation) is true of ours, read as the claim says",
}


def _md_cell(s) -> str:
    return str(s).replace("|", "\\|").replace("\n", " ")


def render_markdown(rep: dict, out: Path) -> str:
    c = rep["counts"]
    lines = ["# Reproduction report", "",
             f"Every quantitative claim of the paper, typed once from its LaTeX in `{rep['claims']}`, beside ours. "
             f"Ours is computed by `hsa report` (`analysis/report/`) from the saved records in `{rep['data']}/` and the "
             "exact tools (`hsa counts`, `hsa verify`, `hsa design`, `hsa levels`); no number in the *ours* column is "
             "typed by hand, and the status follows from the claim's rule. Regenerate with "
             f"`hsa report --out {Path(os.path.relpath(out, ROOT)).as_posix() if _inside(out) else out}`.", "",
             "| status | claims |", "|---|---|",
             *[f"| {s} | {c[s]} |" for s in STATUSES], f"| all | {len(rep['rows'])} |", "",
             "Rules: " + "; ".join(f"`{k}`: {v}" for k, v in _RULE_TEXT.items()) + ". A claim that needs what this project "
             "lacks (the robot, the paper's hardware) is *not reproducible here*, with ours shown where we have it; a "
             "claim whose records do not exist yet is *no run yet*.", ""]
    for group in dict.fromkeys(r["group"] for r in rep["rows"]):
        lines += [f"## {group}", "", "| claim | paper | ours | status | why | regenerate ours |", "|---|---|---|---|---|---|"]
        for r in (x for x in rep["rows"] if x["group"] == group):
            cmd = f"`{r['command']}`" if r["command"] not in ("", "-") else "-"
            lines.append("| " + " | ".join(_md_cell(x) for x in (
                f"**{r['id']}**: {r['statement']} *({r['section']})*", r["paper_text"], r["ours_text"],
                f"**{r['status']}**", r["reason"], cmd)) + " |")
        lines.append("")
    lines += ["## Figures", "", "Embedded in `report.html` beside this file.", ""]
    for f in rep["figures"]:
        link = f"[{f['rel']}]({Path(os.path.relpath(f['path'], out)).as_posix()})" if f["exists"] else f"{f['rel']} (not drawn)"
        lines.append(f"- {link}: {f['caption']}; {f['records']}. Regenerate: `{f['command']}`")
    return "\n".join(lines).rstrip() + "\n"


def _inside(p: Path) -> bool:
    try:
        Path(p).resolve().relative_to(ROOT)
        return True
    except ValueError:
        return False


_CSS = """body{font-family:sans-serif;max-width:1400px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;width:100%;margin:1em 0;font-size:13px}th,td{border:1px solid #ccc;padding:4px 6px;
vertical-align:top;text-align:left}th{background:#f3f3f3}code{font-size:12px}.s-reproduced{background:#e3f4e3}
.s-differs{background:#fbe3e3}.s-not{background:#eee}.s-no{background:#fff6d6}figure{margin:2em 0}
img{max-width:100%}figcaption{font-size:13px;color:#444}"""


def _cls(status: str) -> str:
    return {"reproduced": "s-reproduced", "differs": "s-differs", "not reproducible here": "s-not",
            "holds beyond the paper": "s-reproduced", "fails beyond the paper": "s-differs"}.get(status, "s-no")


def render_html(rep: dict, markdown_intro: str) -> str:
    e = html.escape
    c = rep["counts"]
    out = ["<!DOCTYPE html>", "<html><head><meta charset=\"utf-8\"><title>hsa-toolkit reproduction report</title>",
           f"<style>{_CSS}</style></head><body>", "<h1>Reproduction report</h1>",
           f"<p>{e(markdown_intro.replace('`', ''))}</p>",
           "<table><tr><th>status</th><th>claims</th></tr>",
           *[f"<tr class=\"{_cls(s)}\"><td>{e(s)}</td><td>{c[s]}</td></tr>" for s in STATUSES],
           f"<tr><td>all</td><td>{len(rep['rows'])}</td></tr></table>",
           "<p>Rules: " + "; ".join(f"<code>{e(k)}</code>: {e(v)}" for k, v in _RULE_TEXT.items()) + ".</p>"]
    for group in dict.fromkeys(r["group"] for r in rep["rows"]):
        out += [f"<h2>{e(group)}</h2>", "<table><tr><th>claim</th><th>paper</th><th>ours</th><th>status</th><th>why</th>"
                "<th>regenerate ours</th></tr>"]
        for r in (x for x in rep["rows"] if x["group"] == group):
            out.append(f"<tr class=\"{_cls(r['status'])}\"><td><b>{e(r['id'])}</b>: {e(r['statement'])} <i>({e(r['section'])})"
                       f"</i></td><td>{e(r['paper_text'])}</td><td>{e(r['ours_text'])}</td><td><b>{e(r['status'])}</b></td>"
                       f"<td>{e(r['reason'])}</td><td><code>{e(r['command'])}</code></td></tr>")
        out.append("</table>")
    out.append("<h2>Figures</h2>")
    for f in rep["figures"]:
        cap = f"{e(f['caption'])}; {e(f['records'])}. Regenerate: <code>{e(f['command'])}</code>"
        if f["exists"]:
            data = base64.b64encode(Path(f["path"]).read_bytes()).decode()
            out.append(f"<figure><img alt=\"{e(f['rel'])}\" src=\"data:image/png;base64,{data}\"><figcaption>{e(f['rel'])}: "
                       f"{cap}</figcaption></figure>")
        else:
            out.append(f"<p>{e(f['rel'])} (not drawn): {cap}</p>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"


def write_report(out: Path, claims: Path = CLAIMS, data: Path = DATA, sources: dict | None = None) -> dict:
    """Build the report and write :data:`FILES` into the results folder ``out`` (atomically), holding its lock
    (:func:`analysis.results.folder_lock`) from the first read to the last write, so that a second report into the
    same folder meanwhile is refused.  Bad input (``out`` not a results folder, ``data`` not a folder, a damaged
    record) is a ``ValueError`` or ``FileNotFoundError`` before anything is written; a folder made for the lock is
    removed again then."""
    from analysis.results import MARKER, check_results_dir, folder_lock, prepare_results_dir, write_json, write_text
    t0 = time.perf_counter()
    out, data = check_results_dir(Path(out)), Path(data)
    if not data.is_dir():
        raise ValueError(f"--data {data} is {'a file, not' if data.exists() else 'not'} a folder of saved records "
                         f"(default {os.path.relpath(DATA, ROOT)})")
    made = [d for d in (out, *out.parents) if not d.exists()]   # folders made here, innermost first
    marked = (out / MARKER).exists()
    try:
        with folder_lock(prepare_results_dir(out)):
            rep = build(claims, data, sources)
            md = render_markdown(rep, out)
            intro = md.split("\n\n")[1]
            write_text(out / "REPORT.md", md)
            write_text(out / "report.html", render_html(rep, intro))
            write_json(out / "report.json", {k: v for k, v in rep.items() if k != "figures"} |
                       {"figures": [{k: v for k, v in f.items() if k != "path"} for f in rep["figures"]]})
    except BaseException:   # a refusal (or an interruption) before the first file: leave the folder as it was
        if not marked and not any((out / f).exists() for f in FILES):
            (out / MARKER).unlink(missing_ok=True)
        for d in made:
            if d.is_dir() and not any(d.iterdir()):
                d.rmdir()
        raise
    return {"out": str(out), "files": list(FILES), "counts": rep["counts"], "claims": len(rep["rows"]),
            "seconds": round(time.perf_counter() - t0, 1)}
