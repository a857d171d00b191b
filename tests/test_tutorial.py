"""docs/theory-tutorial.md runs as written: its ```python blocks, in order, in one namespace."""
import re

import pytest
from pathlib import Path

TUTORIAL = Path(__file__).resolve().parents[1] / "docs" / "theory-tutorial.md"


def blocks(text: str) -> list[str]:
    """The bodies of the ```python fences of a markdown text."""
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)


@pytest.mark.slow
def test_the_tutorial_blocks_run_in_order(capsys):
    code = blocks(TUTORIAL.read_text())
    assert len(code) == 7
    namespace: dict = {}
    for k, src in enumerate(code, 1):
        exec(compile(src, f"{TUTORIAL.name}, block {k}", "exec"), namespace)
    out = capsys.readouterr().out
    assert "145,152,000 decision states in 12,459 classes" in out and "breaks at 5" in out and "[1.629]" in out


def test_blocks_finds_every_fence():
    assert blocks("a\n```python\nx = 1\n```\n```bash\nls\n```\n```python\ny = 2\n```\n") == ["x = 1\n", "y = 2\n"]
