"""The API reference (``python docs/build_api.py``) builds from the docstrings without a warning, and every
public name of ``hsa_theory`` and every public module has its entry."""
import runpy
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_the_api_reference_builds_without_warnings_and_names_the_public_api(tmp_path):
    pytest.importorskip("pdoc", reason="the test extra installs pdoc: pip install -e '.[test]'")
    import hsa_theory
    api = runpy.run_path(str(ROOT / "docs" / "build_api.py"))
    modules, warned = api["build"](tmp_path)
    assert warned == []   # (python docs/build_api.py exits 1 on any)
    front = (tmp_path / "hsa_theory.html").read_text()
    for name in hsa_theory.__all__:
        assert f'id="{name}"' in front or (tmp_path / "hsa_theory" / f"{name}.html").exists(), name
    assert "hsa_theory.horizon" in modules and "hsa_theory._numba_cache" not in modules
    for m in modules[1:]:
        page = tmp_path / "hsa_theory" / f"{m.rsplit('.', 1)[1]}.html"
        assert page.exists(), m
    # a docstring of the front door, rendered
    assert "verify_abstraction" in (tmp_path / "hsa_theory" / "verify.html").read_text()

