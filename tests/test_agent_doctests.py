"""The examples in the agents' docstrings run as written; torch loads only where it is used."""
import doctest
import importlib
import subprocess
import sys

import pytest


@pytest.mark.parametrize("module", ["hsa_full.agents.config", "hsa_full.agents.nets", "hsa_full.agents.replay",
                                    "hsa_full.agents.agent", "hsa_full.agents.train", "analysis.upright"])
def test_docstring_examples(module):
    result = doctest.testmod(importlib.import_module(module), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0 and result.failed == 0


def test_cli_and_agent_config_do_not_import_torch():
    code = ("import sys, analysis.cli, hsa_full, hsa_full.agents, hsa_full.agents.config, hsa_full.agents.replay; "
            "analysis.cli.build_parser(); print('torch' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
