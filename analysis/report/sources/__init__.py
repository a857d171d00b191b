"""The report's sources, one module per domain; importing this package registers every source in
:data:`SOURCES` (in this order, which the claims file's error messages list)."""
from __future__ import annotations

from ..context import SOURCES
# isort: off  (each module registers its sources on import, in the claims file's order of domains)
from . import design, theory, tabular, upright, bottles, sixdof, arms  # noqa: F401
# isort: on

__all__ = ["SOURCES"]
