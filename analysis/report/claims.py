"""The claims file (``paper_figs/claims.toml``, typed once from the paper's LaTeX; its header describes the
fields and the rules): :func:`load_claims` checks every claim against the known sources and rules.

>>> claims = load_claims()
>>> len({c["id"] for c in claims}) == len(claims)
True
"""
from __future__ import annotations

import tomllib
from pathlib import Path

from .context import CLAIMS
from .sources import SOURCES

RULES = ("equal", "abs", "order", "at_least", "holds")
_FIELDS = {"id", "group", "section", "statement", "paper", "paper_text", "unit", "source", "args", "rule", "tol", "needs", "beyond"}


def load_claims(path: Path = CLAIMS) -> list[dict]:
    """The claims of ``path`` (a TOML file), checked: unique ids, known sources and rules."""
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise FileNotFoundError(f"no claims file {path}") from None
    except tomllib.TOMLDecodeError as e:
        raise ValueError(f"{path} is not valid TOML ({e})") from None
    claims = doc.get("claims")
    if not isinstance(claims, list) or not claims:
        raise ValueError(f"{path} holds no [[claims]]")
    seen = set()
    for i, c in enumerate(claims):
        where = f"{path}: claim {i} ({c.get('id', 'no id')})"
        for key in ("id", "group", "section", "statement", "paper", "source", "rule"):
            if key not in c:
                raise ValueError(f"{where} lacks {key!r}")
        if set(c) - _FIELDS:
            raise ValueError(f"{where} has unknown field(s) {', '.join(sorted(set(c) - _FIELDS))}")
        if c["id"] in seen:
            raise ValueError(f"{where} repeats the id {c['id']!r}")
        seen.add(c["id"])
        if c["source"] not in SOURCES:
            raise ValueError(f"{where}: unknown source {c['source']!r}; choose one of {', '.join(SOURCES)}")
        if c["rule"] not in RULES:
            raise ValueError(f"{where}: unknown rule {c['rule']!r}; choose one of {', '.join(RULES)}")
        if c["rule"] == "abs" and not isinstance(c.get("tol"), (int, float)):
            raise ValueError(f"{where}: rule abs needs a numeric tol")
        if not isinstance(c.get("beyond", False), bool):
            raise ValueError(f"{where}: beyond must be true or false")
        if c["rule"] == "holds" and not isinstance(c["paper"], bool):
            raise ValueError(f"{where}: rule holds needs paper = true or false")
    return claims


def load_figures(path: Path = CLAIMS) -> list[dict]:
    return list(tomllib.loads(Path(path).read_text()).get("figures", []))
