"""Every relative link in README.md and docs/**/*.md points at a file that exists (and, into a Markdown file, at a
heading that exists), so that the front door and the docs do not rot as files move."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
FENCE = re.compile(r"^(```|~~~)")


def pages() -> list[Path]:
    """README.md and every Markdown page under docs/."""
    return [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]


def links(page: Path) -> list[str]:
    """The link targets of ``page`` outside fenced code blocks."""
    out, fenced = [], False
    for line in page.read_text(encoding="utf-8").splitlines():
        if FENCE.match(line.strip()):
            fenced = not fenced
        elif not fenced:
            out += LINK.findall(line)
    return out


def slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces as hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def anchors(page: Path) -> set[str]:
    """The anchors of every heading of ``page`` outside fenced code blocks."""
    out, fenced = set(), False
    for line in page.read_text(encoding="utf-8").splitlines():
        if FENCE.match(line.strip()):
            fenced = not fenced
        elif not fenced and line.startswith("#"):
            out.add(slug(line.lstrip("#")))
    return out


def broken(page: Path, root: Path = ROOT) -> list[str]:
    """The relative links of ``page`` that resolve to no file, or to no heading of a Markdown file (``root``: the
    repository)."""
    bad = []
    for target in links(page):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):
            continue                                   # http:, mailto:, ...
        path, _, anchor = target.partition("#")
        file = (page.parent / path).resolve() if path else page
        try:
            rel = file.relative_to(root.resolve()).as_posix()
        except ValueError:
            bad.append(f"{target} (outside the repository)")
            continue
        if not file.exists():
            bad.append(f"{target} (no such file)")
        elif anchor and file.suffix == ".md" and anchor not in anchors(file):
            bad.append(f"{target} (no heading #{anchor})")
    return bad


def test_slug_follows_github() -> None:
    assert slug(" 6-DoF pick-place") == "6-dof-pick-place"
    assert slug("Tabular pegs on disks: counts and theory") == "tabular-pegs-on-disks-counts-and-theory"
    assert slug("The `cpu` preset") == "the-cpu-preset"


def test_broken_links_are_found(tmp_path: Path) -> None:
    (tmp_path / "README.md").write_text("# Front door\n", encoding="utf-8")
    (tmp_path / "docs").mkdir()
    page = tmp_path / "docs" / "probe.md"
    page.write_text("# Top\n[a](../README.md#front-door) [b](missing.md) [c](#top) [d](#nowhere) [e](https://x.org)\n"
                    "[g](../README.md#gone) [i](../../outside.md)\n"
                    "```\n[f](also-missing.md)\n```\n", encoding="utf-8")
    assert broken(page, tmp_path) == ["missing.md (no such file)", "#nowhere (no heading #nowhere)",
                                      "../README.md#gone (no heading #gone)", "../../outside.md (outside the repository)"]


@pytest.mark.parametrize("page", pages(), ids=lambda p: p.relative_to(ROOT).as_posix())
def test_relative_links_resolve(page: Path) -> None:
    assert broken(page) == []
