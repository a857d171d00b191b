"""What every source of the report shares: where the claims, records and figures are, what a source returns
(:class:`Ours`) or raises (:class:`Missing`, :class:`NotHere`), the :class:`Context` of one report (records and
exact-tool results computed once, in memory only), number formatting, and the registry :data:`SOURCES`."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable


ROOT = Path(__file__).resolve().parents[2]
"""The repository root (paths in the report are shown relative to it)."""
CLAIMS = ROOT / "paper_figs" / "claims.toml"
DATA = ROOT / "paper_figs" / "data"
FIGURES = ROOT / "paper_figs" / "out"
"""Where the figures the report embeds are drawn (``paper_figs/out/``)."""


@dataclass
class Ours:
    """What a source computed: ``value`` (what the rule compares), ``text`` (how the row shows it),
    ``note`` (a clause on what it is), ``evidence`` (record files read; ``tool: ...`` for exact-tool
    calls) and the ``command`` that regenerates it."""

    value: object
    text: str
    command: str
    evidence: list[str]
    note: str = ""


class Missing(Exception):
    """The records a source reads do not exist (yet): the row is "no run yet"."""

    def __init__(self, reason: str, command: str = ""):
        super().__init__(reason)
        self.reason, self.command = reason, command


class NotHere(Exception):
    """The claim cannot be reproduced with this project (no robot, no 6-DoF system, no 3DNet)."""

    def __init__(self, reason: str, command: str = ""):
        super().__init__(reason)
        self.reason, self.command = reason, command


class Context:
    """Where the records are, the claims by id, and the exact tools' results computed once per report
    (in memory only)."""

    def __init__(self, data: Path = DATA, claims: list[dict] | None = None):
        self.data = Path(data)
        self.claims = {c["id"]: c for c in (claims or [])}
        self._memo: dict = {}

    def memo(self, key, fn: Callable):
        if key not in self._memo:
            self._memo[key] = fn()
        return self._memo[key]

    # ---- exact tools
    def counts(self, m: int, n: int) -> dict:
        from hsa_theory.counts import counts
        return self.memo(("counts", m, n), lambda: counts(m, n, method="formula"))

    def verify(self, m: int, n: int, sensor: str, method: str = "auto") -> dict:
        from hsa_theory.grid import Grid
        from hsa_theory.verify import choose_method, decision_records, verify
        grid = Grid(m, n)
        method = choose_method(grid, method)
        records = self.memo(("records", m, n, method), lambda: decision_records(grid, method))
        return self.memo(("verify", m, n, sensor, method),
                         lambda: verify(m, n, sensor, method=method, records=records))

    # ---- records
    def rel(self, p: Path) -> str:
        """``p`` relative to the repository root where it lies inside it."""
        p = Path(p)
        try:
            return str(p.resolve().relative_to(ROOT))
        except ValueError:
            return str(p)

    def runs(self, domain: str) -> Path:
        return self.data / domain


def _files(ctx: Context, folders, names=("episodes.parquet", "summary.json", "task.json", "config.json")) -> list[str]:
    return [ctx.rel(d / f) for d in folders for f in names if (d / f).exists()]


EXPERT_NOTE = "expert-seeded, not the paper's protocol"
"""The note of a row whose records come from runs whose lists the scripted expert seeded (``expert_episodes``)."""
SYMMETRY_NOTE = "{}-augmented, not the paper's protocol"
"""The note of a row whose records come from runs trained with symmetry augmentation (``symmetry``)."""


def _train_configs(evidence: list[str]):
    """The training configs of the run folders among the ``evidence`` files: from each folder's ``task.json`` (a
    training config) or ``config.json`` (the runner's, the training config under ``train``).  Folders without
    either, and ``tool: ...`` entries, are not runs."""
    import json
    for d in {(ROOT / e).parent for e in evidence if not e.startswith("tool:")}:
        for name in ("task.json", "config.json"):
            try:
                rec = json.loads((d / name).read_text())
            except (OSError, ValueError):
                continue
            c = rec.get("config") if isinstance(rec, dict) else None
            c = c.get("train", c) if isinstance(c, dict) else None
            if isinstance(c, dict):
                yield c


def expert_seeded(evidence: list[str]) -> bool:
    """Whether any run folder among the ``evidence`` files records ``expert_episodes > 0`` (:func:`_train_configs`)."""
    return any(isinstance(c.get("expert_episodes"), int) and c["expert_episodes"] > 0 for c in _train_configs(evidence))


def symmetry_augmented(evidence: list[str]) -> str | None:
    """The symmetry (``symmetry``, docs/symmetry.md) any run folder among the ``evidence`` files was augmented by,
    ``place half-turn`` added where its place networks were (``place_symmetry``), or None where neither was."""
    for c in _train_configs(evidence):
        parts = [c["symmetry"]] if c.get("symmetry") not in (None, "none") else []
        parts += ["place half-turn"] if c.get("place_symmetry") not in (None, "none") else []
        if parts:
            return " and ".join(parts)
    return None


def fmt(v) -> str:
    """A plain rendering of a number, a list of them or a truth value (no rounding beyond 4 significant
    digits for non-integers)."""
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return f"{v:,}"
    if isinstance(v, float):
        if v != 0 and (abs(v) >= 1e6 or abs(v) < 1e-3):
            return f"{v:.3g}"
        if v == int(v) and abs(v) < 1e6:
            return f"{int(v):,}" if abs(v) >= 1000 else f"{v:g}"
        return f"{v:.4g}"
    if isinstance(v, (list, tuple)):
        return ", ".join(fmt(x) for x in v) if not any(isinstance(x, (list, tuple)) for x in v) else \
            "; ".join(fmt(x) for x in v)
    return str(v)


def _r(x: float, nd: int = 9) -> float:
    return round(float(x), nd)


SOURCES: dict[str, Callable] = {}


def source(fn: Callable) -> Callable:
    SOURCES[fn.__name__] = fn
    return fn
