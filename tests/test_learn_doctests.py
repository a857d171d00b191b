"""The examples in the docstrings of the learning modules run as written."""
import doctest
import importlib

import pytest


@pytest.mark.parametrize("module", ["hsa_theory.tables", "hsa_theory.learners", "hsa_theory.sensors",
                                    "analysis.runner", "analysis.curves", "analysis.tabular", "analysis.results",
                                    "hsa_theory.limits"])
def test_docstring_examples(module):
    result = doctest.testmod(importlib.import_module(module), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0
