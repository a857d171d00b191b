"""Torch loads only where it is used (the docstring examples run in tests/test_doctests.py)."""
import subprocess
import sys


def test_cli_and_agent_config_do_not_import_torch():
    code = ("import sys, analysis.cli, hsa_full, hsa_full.agents, hsa_full.agents.config, hsa_full.agents.replay; "
            "analysis.cli.build_parser(); print('torch' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
