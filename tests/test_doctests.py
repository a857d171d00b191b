"""Every module's docstring examples run as written: one runner that walks the packages.

A module added to any package is picked up without editing a list; a module whose import fails
fails here too.
"""
import doctest
import importlib
import pkgutil

import pytest

PACKAGES = ("hsa_theory", "hsa_full", "analysis", "paper_figs", "investigations")


def _modules() -> list[str]:
    names = []
    for pkg in PACKAGES:
        names.append(pkg)
        names += [m.name for m in pkgutil.walk_packages(importlib.import_module(pkg).__path__, pkg + ".")]
    return names


MODULES = _modules()
SLOW = {"hsa_theory.counts", "hsa_theory.horizon", "analysis.horizon_sweep"}
"""Modules whose examples take seconds (the paper's m = 16, n = 3 orbit count)."""


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in SLOW else n for n in MODULES])
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS, report=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples of {name} fail"


def test_the_walk_finds_the_modules_with_examples():
    # the packages' examples that earlier hand-kept lists ran, and the counts added since
    for name in ("hsa_theory.learners", "hsa_theory.closed_forms", "hsa_full.agents.train", "hsa_full.bottles.env",
                 "analysis.report.claims", "analysis.report.judging", "analysis.count_sweep"):
        assert name in MODULES
    examples = sum(len(t.examples) for n in MODULES for t in doctest.DocTestFinder().find(importlib.import_module(n)))
    assert examples > 250
